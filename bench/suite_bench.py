#!/usr/bin/env python3
"""Cases per second of `dexphase suite` on the obstacle suite with --jobs 1 and --jobs 2,
measured in the same session, and the speed-up (jobs 2 over jobs 1); then a case's fixed
cost: a generated suite of 40 cases of one tick each (scenes/acquire_lift_replace.yaml,
`duration_s: 0.001`, `--signals` as the suite's runs write them), run with --jobs 1, its
CPU time (user + system of the suite and every case it waited for) and wall time per case,
against the same 40 runs started one by one as `dexphase run` processes.

Usage: bench/suite_bench.py DEXPHASE [SUITE] [--filter GLOB] [--rounds N]
SUITE defaults to scenes/suites/obstacles.suite.yaml next to this script. The figures
come from each run's results.json (cases run / wall time of the whole suite); the
speed-up is the median over N rounds (default 3), each round jobs 1 then jobs 2.
"""
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

FIXED_CASES = 40


def run(dexphase, suite, jobs, out, extra):
    p = subprocess.run([dexphase, "suite", suite, "--jobs", str(jobs), "--out", out, *extra],
                       capture_output=True, text=True)
    if p.returncode not in (0, 1):
        sys.exit(f"dexphase suite exited {p.returncode}:\n{p.stderr}")
    with open(os.path.join(out, "results.json")) as f:
        r = json.load(f)
    return r


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def fixed_cost(dexphase, here, tmp):
    """(CPU s, wall s) per case of a suite of one-tick cases, and per `dexphase run` process."""
    scene = os.path.abspath(os.path.join(here, "..", "scenes", "acquire_lift_replace.yaml"))
    path = os.path.join(tmp, "fixed.suite.yaml")
    with open(path, "w") as f:
        f.write(f"name: fixed\ndefaults:\n  scene: {scene}\n  duration_s: 0.001\ncases:\n")
        for i in range(FIXED_CASES):
            f.write(f"  - name: tick{i}\n    expect: {{outcome: aborted}}\n")
    c0, t0 = children_cpu(), time.monotonic()
    run(dexphase, path, 1, os.path.join(tmp, "fixed"), [])
    suite = ((children_cpu() - c0) / FIXED_CASES, (time.monotonic() - t0) / FIXED_CASES)
    c0, t0 = children_cpu(), time.monotonic()
    for i in range(FIXED_CASES):
        subprocess.run([dexphase, "run", scene, "--duration", "0.001", "--out", os.path.join(tmp, "proc", str(i))],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    process = ((children_cpu() - c0) / FIXED_CASES, (time.monotonic() - t0) / FIXED_CASES)
    return suite, process


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    dexphase = args[0]
    extra = []
    rounds = 3
    if "--filter" in args:
        i = args.index("--filter")
        extra = ["--filter", args[i + 1]]
        del args[i:i + 2]
    if "--rounds" in args:
        i = args.index("--rounds")
        rounds = int(args[i + 1])
        del args[i:i + 2]
    here = os.path.dirname(os.path.abspath(__file__))
    suite = args[1] if len(args) > 1 else os.path.join(here, "..", "scenes", "suites", "obstacles.suite.yaml")
    speedups, r1s, r2s = [], [], []
    with tempfile.TemporaryDirectory(prefix="suite_bench.") as tmp:
        for k in range(rounds):
            r1 = run(dexphase, suite, 1, os.path.join(tmp, f"j1_{k}"), extra)
            r2 = run(dexphase, suite, 2, os.path.join(tmp, f"j2_{k}"), extra)
            r1s.append(r1)
            r2s.append(r2)
            speedups.append(r2["cases_per_s"] / r1["cases_per_s"])
        (suite_cpu, suite_wall), (proc_cpu, proc_wall) = fixed_cost(dexphase, here, tmp)
    r1, r2 = r1s[-1], r2s[-1]
    print(f"suite {r1['suite']}: {r1['cases_run']} cases ({r1['passed']} passed with --jobs 1, "
          f"{r2['passed']} with --jobs 2); {os.cpu_count()} cores; {rounds} rounds")
    for k in range(rounds):
        print(f"round {k + 1}: --jobs 1 {r1s[k]['wall_time_s']:7.2f} s ({r1s[k]['cases_per_s']:.3f} cases/s), "
              f"--jobs 2 {r2s[k]['wall_time_s']:7.2f} s ({r2s[k]['cases_per_s']:.3f} cases/s): {speedups[k]:.2f}x")
    print(f"speed-up (jobs 2 / jobs 1), median: {statistics.median(speedups):.2f}x")
    print(f"fixed cost of a case (one tick; {FIXED_CASES} cases): in the suite {1e3 * suite_cpu:.1f} ms CPU, "
          f"{1e3 * suite_wall:.1f} ms wall; as a `dexphase run` process {1e3 * proc_cpu:.1f} ms CPU, "
          f"{1e3 * proc_wall:.1f} ms wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
