#!/usr/bin/env python3
"""Tests of `dexphase suite` as a user runs it (docs/suites.md): a tiny suite over
scenes/grasp_cube.yaml with one case that passes and one that is made to fail; the exit
code, the failure report (expectation, values, run folder), results.json, JUnit XML;
--shard partitions, --filter globs, sweep expansion, bad suite files; names that cannot
become folder names, folders in --out the suite did not make, the cap on grid sweeps,
option ranges, and SIGINT/SIGTERM stopping a running suite (real child processes).

Usage: suite_cli_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE
"""
import functools
import json
import os
import re
import resource
import signal
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, expect, expect_exit  # noqa: E402,F401

DEXPHASE = SOURCE = WORK = ""


def run(*args):
    return cli_harness.run(DEXPHASE, args, 280)


@functools.lru_cache(maxsize=None)
def sanitized(binary):
    """True when `binary` is built with a sanitizer (which reserves terabytes of address
    space, so that it cannot run under an address-space limit)."""
    marks = (b"__asan_init", b"__tsan_init", b"__msan_init")
    tail = b""
    with open(binary, "rb") as f:
        while chunk := f.read(1 << 22):
            block = tail + chunk
            if any(m in block for m in marks):
                return True
            tail = block[-16:]
    return False


def run_limited(*args, memory=2 << 30):
    """`run` with the address space capped, so that a runaway expansion fails quickly
    instead of filling the machine's memory (not under a sanitizer: said so, and run as is)."""
    if sanitized(DEXPHASE):
        print("note: a sanitizer build; run without the address-space limit")
        return run(*args)

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    return cli_harness.run(DEXPHASE, args, 280, preexec_fn=limit)


def write(name, text):
    path = os.path.join(WORK, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def tiny_suite():
    """Two short runs of the grasp: one passes, one expects the cube to float (it cannot)."""
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    return write("tiny.suite.yaml", f"""
name: tiny
defaults:
  scene: {scene}
  set: {{task.phases.Hold.timeout_s: 0.2}}
  expect:
    outcome: success
    entered: [Close, Hold]
    never_entered: [Relax]
cases:
  - name: grasp_holds
    expect:
      commits: [{{event: trajectory_done, from: Close, to: Hold, within_s: 1.5}}]
      signals:
        gt_object.object.z: {{min: 0.015}}
  - name: cube_floats
    expect:
      signals:
        gt_object.object.z: {{min: 0.5, from_s: 0.5}}
""")


def sweep_suite():
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    return write("sweep.suite.yaml", f"""
name: sweeps
defaults:
  scene: {scene}
cases:
  - name: single
  - name: grid
    sweep:
      grid:
        objects.object.mass: [0.05, 0.075]
        task.phases.Hold.timeout_s: [0.1, 0.2, 0.3]
  - name: random
    sweep:
      random: {{seed: 7, count: 4, ranges: {{objects.object.friction: [0.5, 0.9]}}}}
""")


def list_cases(*args, allow_empty=False):
    p = run("suite", *args, "--list")
    if allow_empty and p.returncode == 2 and "no case" in p.stderr:
        return [], p  # an empty shard: --list exits 2 as the run does
    expect(p.returncode == 0, f"--list exits 0, got {p.returncode}", p)
    return [line.split()[0] for line in p.stdout.splitlines() if line.strip()], p


def case_failing_case_report():
    out = os.path.join(WORK, "tiny")
    p = run("suite", tiny_suite(), "--jobs", "2", "--out", out)
    expect(p.returncode == 1, f"a failing case makes the suite exit 1, got {p.returncode}", p)
    # the failed expectation, with its values and where its run folder is
    m = re.search(r"expectation `signals\.gt_object\.object\.z\.min >= 0\.5 over t in \[0\.5, end\] s` failed: "
                  r"min gt_object\.object\.z = ([0-9.e-]+) at t = ([0-9.]+) s, not >= 0\.5", p.stdout)
    expect(m, "the failure names the expectation and the values found", p)
    expect(0.01 < float(m.group(1)) < 0.03, f"the cube's height is reported ({m.group(1)} m)", p)
    expect(f"run folder: {os.path.join(out, 'cube_floats')}" in p.stdout, "the failure names the run folder", p)
    expect(re.search(r"tiny\.suite\.yaml:\d+:\d+: expectation", p.stdout), "the failure names FILE:LINE:COL", p)
    expect(re.search(r"^pass\s+grasp_holds\s", p.stdout, re.M), "the table shows the passing case", p)
    expect(re.search(r"^FAIL\s+cube_floats\s", p.stdout, re.M), "the table shows the failing case", p)
    expect("1 passed, 1 failed" in p.stdout, "the closing count line", p)
    with open(os.path.join(out, "results.json")) as f:
        results = json.load(f)
    status = {c["name"]: c["status"] for c in results["cases"]}
    expect(status == {"grasp_holds": "pass", "cube_floats": "fail"}, f"results.json statuses: {status}")
    expect(results["passed"] == 1 and results["failed"] == 1, "results.json counts")
    for c in results["cases"]:
        expect(os.path.isfile(os.path.join(c["run_dir"], "summary.json")), "each case has its own run folder")
        expect(all("expectation" in k and "ok" in k and "detail" in k for k in c["checks"]), "checks are listed")
        # a forked case judged itself: its folder's checks.json holds what results.json reports
        with open(os.path.join(c["run_dir"], "checks.json")) as f:
            own = json.load(f)
        expect(own == c["checks"], f"{c['name']}: checks.json is the case's checks in results.json")
    passing = next(c for c in results["cases"] if c["name"] == "grasp_holds")
    expect(all(k["ok"] for k in passing["checks"]) and len(passing["checks"]) == 6,
           f"the passing case ran 6 checks: {passing['checks']}")


def case_shard_partition():
    path = sweep_suite()
    every, _ = list_cases(path)
    expect(len(every) == 11, f"1 + 6 + 4 cases, got {every}")
    for n in (1, 2, 3, 4, 11, 13):
        shards = [list_cases(path, "--shard", f"{i}/{n}", allow_empty=n > 11)[0] for i in range(1, n + 1)]
        flat = [c for s in shards for c in s]
        expect(sorted(flat) == sorted(every) and len(flat) == len(set(flat)),
               f"--shard I/{n} covers every case exactly once: {shards}")
        sizes = [len(s) for s in shards]
        expect(max(sizes) - min(sizes) <= 1, f"shards of {n} are balanced: {sizes}")
        again = [list_cases(path, "--shard", f"{i}/{n}", allow_empty=n > 11)[0] for i in range(1, n + 1)]
        expect(again == shards, "the partition is the same on every call")
    for bad in ("0/2", "3/2", "1/0", "x", "1/2/3"):
        p = run("suite", path, "--shard", bad, "--list")
        expect(p.returncode == 2 and "--shard" in p.stderr, f"--shard {bad} is refused with exit 2", p)


def case_filter_glob():
    path = sweep_suite()
    grid, _ = list_cases(path, "--filter", "grid.*")
    expect(grid == [f"grid.{i}" for i in range(6)], f"--filter grid.* selects the grid points: {grid}")
    one, _ = list_cases(path, "--filter", "random.?")
    expect(len(one) == 4, f"? matches one character: {one}")
    sel, _ = list_cases(path, "--filter", "*[0-1]")
    expect(sel == ["grid.0", "grid.1", "random.0", "random.1"], f"sets: {sel}")
    both, _ = list_cases(path, "--filter", "grid.*", "--shard", "2/2")
    expect(both == ["grid.1", "grid.3", "grid.5"], f"--filter before --shard: {both}")
    p = run("suite", path, "--filter", "nothing*")
    expect(p.returncode == 2 and "no case" in p.stderr, "a filter that leaves nothing exits 2", p)
    p = run("suite", path, "--filter", "nothing*", "--list")
    expect(p.returncode == 2, "--list with a filter that leaves nothing exits 2, as the run does", p)
    expect("no case of" in p.stderr and "after --filter nothing*" in p.stderr, "--list says why", p)
    expect(p.stdout == "", "--list prints no case", p)
    p = run("suite", path, "--filter", "grid.*", "--shard", "7/7", "--list")
    expect(p.returncode == 2 and "in shard 7/7" in p.stderr, "an empty shard exits 2 with --list too", p)


def case_junit_well_formed():
    out = os.path.join(WORK, "junit")
    junit = os.path.join(WORK, "junit", "report.xml")
    p = run("suite", tiny_suite(), "--jobs", "2", "--out", out, "--junit", junit)
    expect(p.returncode == 1, "exit 1 with a failing case", p)
    root = ET.parse(junit).getroot()
    expect(root.tag == "testsuites", f"root element testsuites, got {root.tag}")
    suites = root.findall("testsuite")
    expect(len(suites) == 1, "one testsuite")
    s = suites[0]
    expect(s.get("tests") == "2" and s.get("failures") == "1", f"counts: {s.attrib}")
    cases = {c.get("name"): c for c in s.findall("testcase")}
    expect(set(cases) == {"grasp_holds", "cube_floats"}, f"testcases: {list(cases)}")
    expect(cases["grasp_holds"].find("failure") is None, "the passing case has no failure")
    failure = cases["cube_floats"].find("failure")
    expect(failure is not None and "gt_object.object.z" in failure.get("message"), "the failure's message")
    expect(os.path.join(out, "cube_floats") in failure.text, "the failure's text names the run folder")
    for c in cases.values():
        expect(float(c.get("time")) > 0, "each testcase has its time")


def case_bad_suite_file():
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    path = write("bad.suite.yaml", f"""
cases:
  - name: a
    scene: {scene}
    expect:
      outcome: sucess
      signals:
        gt_penetration.max: {{maximum: 0.001}}
  - name: a
    scene: {scene}
  - name: b
    scene: missing.yaml
    sweep: {{grid: {{objects.object.mass: 0.1}}}}
""")
    p = run("suite", path)
    expect(p.returncode == 2, f"a bad suite file exits 2, got {p.returncode}", p)
    for pattern in [r"bad\.suite\.yaml:6:\d+: error: cases\.a\.expect\.outcome: .*success",
                    r"bad\.suite\.yaml:8:\d+: error: cases\.a\.expect\.signals\.gt_penetration\.max\.maximum: unknown key",
                    r"error: cases\.a: case name `a` given twice",
                    r"error: cases\.b\.scene: no such scene file: .*missing\.yaml",
                    r"error: cases\.b\.sweep\.grid\.objects\.object\.mass: expected a non-empty list"]:
        expect(re.search(pattern, p.stderr), f"stderr matches {pattern}", p)
    # a case whose scene does not load is a failed case that says so
    out = os.path.join(WORK, "unloadable")
    path = write("unloadable.suite.yaml", f"""
cases:
  - name: typo
    scene: {scene}
    set: {{objects.objet.mass: 1}}
    expect: {{outcome: success}}
""")
    p = run("suite", path, "--out", out)
    expect(p.returncode == 1, "a case whose scene is refused fails the suite", p)
    expect(re.search(r"expectation `the scene loads` failed: `dexphase run` refused its input \(exit 2\): .*objects\.objet",
                     p.stdout), "the report quotes the loader's error", p)


def case_check_suite_file():
    """`dexphase check` on a suite file checks the suite and every case's scene with its
    overrides, instead of reading the suite as a scene."""
    p = run("check", tiny_suite())
    expect(p.returncode == 0, f"a good suite checks with exit 0, got {p.returncode}", p)
    expect(re.search(r"tiny\.suite\.yaml: ok: suite tiny, 2 cases on 1 scene", p.stdout), "the one-line summary", p)
    expect("unknown key" not in p.stderr and "task" not in p.stderr, "no scene keys asked of the suite", p)
    p = run("check", sweep_suite())
    expect(p.returncode == 0 and re.search(r"ok: suite sweeps, 11 cases", p.stdout),
           "sweeps are expanded (1 + 6 + 4 cases)", p)
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    path = write("check_typo.suite.yaml", f"""
cases:
  - name: fine
    scene: {scene}
  - name: typo
    scene: {scene}
    set: {{objects.objet.mass: 1}}
""")
    p = run("check", path)
    expect(p.returncode == 2, f"a case whose scene is refused exits 2, got {p.returncode}", p)
    expect(re.search(r"check_typo\.suite\.yaml:5:\d+: case typo: its scene does not load", p.stderr),
           "the case is named where the suite declares it", p)
    expect("objects.objet" in p.stderr, "the loader's error is quoted", p)
    expect(re.search(r"1 case of 2 with errors", p.stderr), "the count of bad cases", p)
    p = run("check", write("check_bad.suite.yaml", "cases:\n  - name: a\n    scene: missing.yaml\n"))
    expect(p.returncode == 2 and re.search(r"error: cases\.a\.scene: no such scene file", p.stderr),
           "the suite's own errors, FILE:LINE:COL", p)


def case_sweep_expansion():
    path = sweep_suite()
    p = run("suite", path, "--list")
    lines = p.stdout.splitlines()
    expect(lines[0].split() == ["single"], f"a case without sweep: {lines[0]}")
    grid = [line.split()[1:] for line in lines[1:7]]
    expect(grid[0] == ["objects.object.mass=0.05", "task.phases.Hold.timeout_s=0.1"] and
           grid[5] == ["objects.object.mass=0.075", "task.phases.Hold.timeout_s=0.3"], f"the grid, first key outermost: {grid}")
    values = [float(line.split()[1].split("=")[1]) for line in lines[7:11]]
    expect(all(0.5 <= v <= 0.9 for v in values) and len(set(values)) == 4, f"random values in range: {values}")
    again = run("suite", path, "--list").stdout
    expect(again == p.stdout, "the same seed gives the same points")
    other = write("sweep2.suite.yaml", open(path).read().replace("seed: 7", "seed: 8"))
    values2 = [float(line.split()[1].split("=")[1]) for line in run("suite", other, "--list").stdout.splitlines()[7:11]]
    expect(values2 != values, "another seed gives other points")


def case_help_suite():
    p = run("suite", "--help")
    expect(p.returncode == 0, "--help exits 0", p)
    for opt in ("--jobs", "--shard", "--filter", "--junit", "--out", "--list"):
        expect(opt in p.stdout, f"--help shows {opt}", p)


def quick_suite(name, cases, suite_name="quick"):
    """Cases of very short grasp runs (50 ms) without expectations: each passes when its run ends."""
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    items = "".join(f"  - name: {c}\n" for c in cases)
    return write(name, f"""
name: {suite_name}
defaults: {{scene: {scene}, duration_s: 0.05}}
cases:
{items}""")


def case_unsafe_names():
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    bad = ["..", ".", ".hidden", "a/b", "x;rm", "a b", "<tag>", "-rf", "\u00e9t\u00e9", "\\x01ctl", "results.json"]
    lines = ["cases:"]
    for name in bad:
        lines.append(f'  - name: "{name}"')
        lines.append(f"    scene: {scene}")
    lines.append("  - name: fine_Name-1.2+x")
    lines.append(f"    scene: {scene}")
    path = write("names.suite.yaml", "\n".join(lines) + "\n")
    p = run("suite", path, "--list")
    expect(p.returncode == 2, f"unsafe case names are refused with exit 2, got {p.returncode}", p)
    for k, name in enumerate(bad):
        line = 2 + 2 * k
        expect(re.search(rf"names\.suite\.yaml:{line}:\d+: error: cases\.{k}\.name: ", p.stderr),
               f"case name {name!r} is refused at names.suite.yaml:{line}", p)
    expect(re.search(r"names\.suite\.yaml:2:\d+: error: cases\.0\.name: `\.\.` cannot be a folder name "
                     r"\(it starts with `\.`\): expected 1 to 128 of letters, digits", p.stderr),
           "the message says what is wrong and what is expected", p)
    expect(re.search(r"cases\.5\.name: `a b` cannot be a folder name \(it holds ` ` at position 2\)", p.stderr),
           "the offending character and its position", p)
    expect(re.search(r"cases\.9\.name: `\\x01ctl` cannot be a folder name \(it holds byte 0x01 at position 1\)",
                     p.stderr), "a control character is shown escaped, as a byte", p)
    expect("\x01" not in p.stderr, "no control character is printed", p)
    expect("results.json` is the suite's own file" in p.stderr, "the suite's own file name is reserved", p)
    expect("fine_Name" not in p.stderr, "a safe name is accepted", p)
    # a `..` case must not remove the folder above --out: refused before anything runs
    outer = os.path.join(WORK, "outer")
    os.makedirs(outer)
    keep = os.path.join(outer, "keep.txt")
    open(keep, "w").write("kept\n")
    dots = write("dots.suite.yaml", f"cases:\n  - name: '..'\n    scene: {scene}\n    duration_s: 0.05\n")
    p = run("suite", dots, "--out", os.path.join(outer, "out"))
    expect(p.returncode == 2 and re.search(r"dots\.suite\.yaml:2:\d+: error: cases\.0\.name: `\.\.`", p.stderr),
           "a case named `..` is refused at its line", p)
    expect(os.path.isfile(keep), "the folder above --out is untouched", p)
    # the suite's name becomes the default --out folder: checked too
    named = write("named.suite.yaml", f"name: ../up\ncases:\n  - name: a\n    scene: {scene}\n")
    p = run("suite", named, "--list")
    expect(p.returncode == 2 and re.search(r"named\.suite\.yaml:1:\d+: error: name: `\.\./up` cannot be a folder name",
                                           p.stderr), "an unsafe suite name is refused at its line", p)


def case_foreign_folder_kept():
    out = os.path.join(WORK, "out")
    path = quick_suite("quick.suite.yaml", ["first", "second"])
    # a folder at a case's path that the suite did not make: kept, and nothing runs
    foreign = os.path.join(out, "second")
    os.makedirs(foreign)
    precious = os.path.join(foreign, "precious.txt")
    open(precious, "w").write("not the suite's\n")
    p = run("suite", path, "--out", out, "--jobs", "2")
    expect(p.returncode == 2, f"a foreign folder at a case's path exits 2, got {p.returncode}", p)
    expect(f"--out {out}: {foreign} exists and was not made by `dexphase suite` (no .dexphase-suite-case in it); "
           "it is kept" in p.stderr, "the error names the folder and the missing marker", p)
    expect("no case was run" in p.stderr, "says that nothing ran", p)
    expect(open(precious).read() == "not the suite's\n", "the foreign folder's file is kept", p)
    expect(not os.path.exists(os.path.join(out, "first")), "no case ran", p)
    expect(not os.path.exists(os.path.join(out, "results.json")), "no results.json", p)
    # a symbolic link at a case's path is not followed
    os.remove(precious)
    os.rmdir(foreign)
    target = os.path.join(WORK, "elsewhere")
    os.makedirs(target)
    open(os.path.join(target, ".dexphase-suite-case"), "w").write("")
    open(os.path.join(target, "data.txt"), "w").write("data\n")
    os.symlink(target, foreign)
    p = run("suite", path, "--out", out)
    expect(p.returncode == 2 and "is a symbolic link" in p.stderr, "a link at a case's path is refused", p)
    expect(os.path.isfile(os.path.join(target, "data.txt")), "the link's target is untouched", p)
    os.remove(foreign)
    # an empty folder is used; the suite's own folders (with the marker) are remade on a rerun
    os.makedirs(foreign)
    p = run("suite", path, "--out", out, "--jobs", "2")
    expect(p.returncode == 0, f"the suite runs into an empty folder, got {p.returncode}", p)
    for case in ("first", "second"):
        expect(os.path.isfile(os.path.join(out, case, ".dexphase-suite-case")), f"{case} has the marker", p)
        expect(os.path.isfile(os.path.join(out, case, "summary.json")), f"{case} ran", p)
    stale = os.path.join(out, "first", "stale.txt")
    open(stale, "w").write("from the earlier run\n")
    p = run("suite", path, "--out", out, "--jobs", "2")
    expect(p.returncode == 0, f"a rerun into the same --out passes, got {p.returncode}", p)
    expect(not os.path.exists(stale), "the suite's own case folder was remade", p)
    expect(os.path.isfile(os.path.join(out, "first", "summary.json")), "and holds the new run", p)


def case_grid_cap():
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    def grid_suite(name, keys):
        grid = "".join(f"        task.phases.Hold.p{k}: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n" for k in range(keys))
        return write(name, f"cases:\n  - name: huge\n    scene: {scene}\n    sweep:\n      grid:\n{grid}")
    p = run_limited("suite", grid_suite("huge.suite.yaml", 9), "--list")
    expect(p.returncode == 2, f"a grid of 10^9 points exits 2, got {p.returncode}", p)
    expect(re.search(r"huge\.suite\.yaml:6:\d+: error: cases\.huge\.sweep\.grid: 1000000000 points \(the product of "
                     r"the lists' lengths\), more than the cap of 10000", p.stderr),
           "the error is at the grid's line and states the points and the cap", p)
    expect("bad_alloc" not in p.stderr, "no std::bad_alloc", p)
    p = run_limited("suite", grid_suite("overflow.suite.yaml", 25), "--list")
    expect(p.returncode == 2 and "more than 18446744073709551615 points" in p.stderr,
           "a grid whose size overflows 64 bits is refused too", p)
    # at the cap, the grid expands
    ok = write("cap.suite.yaml", f"cases:\n  - name: cap\n    scene: {scene}\n    sweep:\n      grid:\n"
               f"        a: {list(range(100))}\n        b: {list(range(100))}\n")
    p = run_limited("suite", ok, "--list")
    expect(p.returncode == 0 and len(p.stdout.splitlines()) == 10000, "10000 points are still allowed", p)
    over = write("over.suite.yaml", open(ok).read().replace(f"b: {list(range(100))}", f"b: {list(range(101))}"))
    p = run_limited("suite", over, "--list")
    expect(p.returncode == 2 and "10100 points" in p.stderr, "10100 points are refused", p)
    # the whole suite is capped at 100000 cases: the 11th grid of 10000 points crosses it
    grid = f"{{a: {list(range(100))}, b: {list(range(100))}}}"
    many = "cases:\n" + "".join(f"  - {{name: g{k}, scene: {scene}, sweep: {{grid: {grid}}}}}\n" for k in range(11))
    p = run_limited("suite", write("many.suite.yaml", many), "--list")
    expect(p.returncode == 2 and re.search(r"many\.suite\.yaml:12:\d+: error: cases\.g10: the suite expands to more "
                                           r"than 100000 cases here \(110000\)", p.stderr),
           "a suite of more than 100000 cases is refused at the case that crosses the cap", p)


def case_jobs_range():
    path = quick_suite("quick.suite.yaml", ["only"])
    for value, message in (("0", "--jobs: 0 is not in 1..256"), ("257", "--jobs: 257 is not in 1..256"),
                           ("-3", "--jobs: -3 is not in 1..256"), ("x", "--jobs: `x` is not a whole number in 1..256"),
                           ("1e20", "--jobs: `1e20` is not a whole number in 1..256")):
        p = run("suite", path, "--jobs", value, "--list")
        expect(p.returncode == 2, f"--jobs {value} exits 2, got {p.returncode}", p)
        expect(message in p.stderr, f"--jobs {value}: {message!r}", p)
        expect(not re.search(r"\d{12}", p.stderr), "no endless number in the message", p)
    p = run("suite", path, "--jobs", "256", "--list")
    expect(p.returncode == 0, "--jobs 256 is accepted", p)


def case_can_backend_args():
    # --backend can needs a bus per job slot, named by --iface; the CAN options belong to it.
    # Each refusal comes before any case runs (exit 2, no output folder)
    path = quick_suite("quick.suite.yaml", ["only"])
    out = os.path.join(WORK, "can_args_out")
    for args, message in (
            (["--backend", "can"], "--backend can needs --iface NAME[,NAME...] (one CAN interface per job; none given)"),
            (["--backend", "can", "--iface", "vcan0,,vcan2"], "needs --iface NAME[,NAME...] (one CAN interface per job; "
                                                              "got `vcan0,,vcan2`)"),
            (["--backend", "can", "--iface", "vcan0", "--jobs", "2"],
             "--jobs 2 needs 2 CAN interfaces (a bus per case), --iface gives 1 (vcan0); use --jobs 1 or name more"),
            (["--backend", "dds", "--iface", "vcan0"], "--iface and --fd are options of --backend can"),
            (["--fd"], "--iface and --fd are options of --backend can")):
        p = run("suite", path, "--out", out, *args)
        expect(p.returncode == 2 and message in p.stderr, f"{' '.join(args)}: exit 2 naming {message!r}", p)
        expect(not os.path.exists(out), f"{' '.join(args)}: no output folder", p)


def pids_of(out):
    """pids of the processes whose command line holds `out` (the unique --out of a suite)."""
    p = subprocess.run(["pgrep", "-f", out], capture_output=True, text=True)
    return sorted(int(x) for x in p.stdout.split())


def runs_of(out, suite_pid):
    """pids of the suite's `dexphase run` children (forked from the suite, or exec'd):
    the processes whose parent is the suite and whose stdout is a run.log under `out`."""
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            log = os.readlink(f"/proc/{entry}/fd/1")
        except (OSError, ValueError, IndexError):
            continue
        if ppid == suite_pid and log.startswith(out + os.sep) and log.endswith(os.sep + "run.log"):
            pids.append(int(entry))
    return sorted(pids)


def interrupt(signo):
    """A suite of a quick case and three long ones at --jobs 2, signalled once the quick one
    finished and two runs are under way: the runs are stopped and waited for, results.json
    and JUnit hold the finished case and the interrupted ones, the exit code is 130."""
    scene = os.path.join(SOURCE, "scenes", "grasp_cube.yaml")
    out = os.path.join(WORK, f"out-{os.getpid()}-{signal.Signals(signo).name}")
    junit = os.path.join(WORK, "report.xml")
    path = write("stop.suite.yaml", f"""
name: stop
defaults:
  scene: {scene}
  timeout_s: 3600
cases:
  - name: quick
    duration_s: 0.05
  - name: long_a
    duration_s: 1000
    set: {{task.phases.Hold.timeout_s: 1000}}
  - name: long_b
    duration_s: 1000
    set: {{task.phases.Hold.timeout_s: 1000}}
  - name: long_c
    duration_s: 1000
    set: {{task.phases.Hold.timeout_s: 1000}}
""")
    proc = subprocess.Popen([DEXPHASE, "suite", path, "--jobs", "2", "--out", out, "--junit", junit],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines, err = [], []
    quick_done = threading.Event()

    def read_stdout():
        for line in proc.stdout:
            lines.append(line)
            if re.search(r"\[1/4\] PASS\s+quick", line):
                quick_done.set()
    readers = [threading.Thread(target=read_stdout), threading.Thread(target=lambda: err.extend(proc.stderr))]
    for t in readers:
        t.start()
    try:
        expect(quick_done.wait(240), "the quick case finishes first", "".join(lines))
        # the two long runs that took the quick one's place and the first slot are running
        runs = []
        for _ in range(2400):
            runs = runs_of(out, proc.pid)
            if len(runs) >= 2 or proc.poll() is not None:
                break
            threading.Event().wait(0.05)
        expect(len(runs) == 2, f"two `dexphase run` children run ({runs})", "".join(lines))
        for pid in runs:
            expect(os.getpgid(pid) == pid, f"run {pid} leads its own process group", "".join(lines))
        proc.send_signal(signo)
        code = proc.wait(240)
        for t in readers:
            t.join(10)
        shown = {"out": "".join(lines), "err": "".join(err)}
        expect(code == 130, f"the suite exits 130 after {signal.Signals(signo).name}, got {code}", shown)
        left = [p for p in pids_of(out) if p != proc.pid]
        expect(left == [], f"no `dexphase run` child is left running: {left}", shown)
        for pid in runs:
            expect(not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z",
                   f"run {pid} has ended", shown)
        with open(os.path.join(out, "results.json")) as f:
            results = json.load(f)
        status = {c["name"]: c["status"] for c in results["cases"]}
        expect(status == {"quick": "pass", "long_a": "interrupted", "long_b": "interrupted"},
               f"results.json: the finished case passed, the running ones were interrupted: {status}", shown)
        expect(results["interrupted_by"] == signal.Signals(signo).name and results["interrupted"] == 2 and
               results["not_run"] == 1 and results["passed"] == 1 and results["failed"] == 0 and
               results["cases_run"] == 3, f"results.json counts: {results}", shown)
        stopped = next(c for c in results["cases"] if c["name"] == "long_a")
        expect(not any(k["ok"] for k in stopped["checks"]) and
               f"interrupted by {signal.Signals(signo).name}" in stopped["checks"][0]["detail"],
               f"an interrupted case is not passed: {stopped['checks']}", shown)
        root = ET.parse(junit).getroot()
        s = root.find("testsuite")
        expect(s.get("tests") == "3" and s.get("failures") == "0" and s.get("errors") == "2", f"JUnit counts: {s.attrib}")
        cases = {c.get("name"): c for c in s.findall("testcase")}
        expect(cases["quick"].find("error") is None and cases["quick"].find("failure") is None, "quick passed in JUnit")
        error = cases["long_b"].find("error")
        expect(error is not None and error.get("type") == "interrupted", "an interrupted case is a JUnit error")
        expect("1 passed, 0 failed, 2 interrupted, 1 not run" in shown["out"], "the closing line counts them", shown)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in pids_of(out):  # the runs this case started, should it have failed half-way
            for kill in (os.killpg, os.kill):
                try:
                    kill(pid, signal.SIGKILL)
                except OSError:
                    pass


def case_interrupt_sigint():
    interrupt(signal.SIGINT)


def case_interrupt_sigterm():
    interrupt(signal.SIGTERM)


CASES = {name[len("case_"):]: fn for name, fn in globals().items() if name.startswith("case_")}


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK
    DEXPHASE, SOURCE, WORK = dexphase, source, work


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup))
