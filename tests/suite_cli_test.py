#!/usr/bin/env python3
"""Tests of `dexphase suite` as a user runs it (docs/suites.md): a tiny suite over
scenes/grasp_cube.yaml with one case that passes and one that is made to fail; the exit
code, the failure report (expectation, values, run folder), results.json, JUnit XML;
--shard partitions, --filter globs, sweep expansion, bad suite files.

Usage: suite_cli_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE
"""
import json
import os
import re
import sys
import xml.etree.ElementTree as ET
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, expect, expect_exit  # noqa: E402,F401

DEXPHASE = SOURCE = WORK = ""


def run(*args):
    return cli_harness.run(DEXPHASE, args, 280)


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


def list_cases(*args):
    p = run("suite", *args, "--list")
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
    passing = next(c for c in results["cases"] if c["name"] == "grasp_holds")
    expect(all(k["ok"] for k in passing["checks"]) and len(passing["checks"]) == 6,
           f"the passing case ran 6 checks: {passing['checks']}")


def case_shard_partition():
    path = sweep_suite()
    every, _ = list_cases(path)
    expect(len(every) == 11, f"1 + 6 + 4 cases, got {every}")
    for n in (1, 2, 3, 4, 11, 13):
        shards = [list_cases(path, "--shard", f"{i}/{n}")[0] for i in range(1, n + 1)]
        flat = [c for s in shards for c in s]
        expect(sorted(flat) == sorted(every) and len(flat) == len(set(flat)),
               f"--shard I/{n} covers every case exactly once: {shards}")
        sizes = [len(s) for s in shards]
        expect(max(sizes) - min(sizes) <= 1, f"shards of {n} are balanced: {sizes}")
        again = [list_cases(path, "--shard", f"{i}/{n}")[0] for i in range(1, n + 1)]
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


CASES = {name[len("case_"):]: fn for name, fn in globals().items() if name.startswith("case_")}


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK
    DEXPHASE, SOURCE, WORK = dexphase, source, work


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup))
