#!/usr/bin/env python3
"""Cases per second of `dexphase suite` on the obstacle suite with --jobs 1 and --jobs 2,
measured in the same session, and the speed-up (jobs 2 over jobs 1).

Usage: bench/suite_bench.py DEXPHASE [SUITE] [--filter GLOB]
SUITE defaults to scenes/suites/obstacles.suite.yaml next to this script. The figures
come from each run's results.json (cases run / wall time of the whole suite).
"""
import json
import os
import subprocess
import sys
import tempfile


def run(dexphase, suite, jobs, out, extra):
    p = subprocess.run([dexphase, "suite", suite, "--jobs", str(jobs), "--out", out, *extra],
                       capture_output=True, text=True)
    if p.returncode not in (0, 1):
        sys.exit(f"dexphase suite exited {p.returncode}:\n{p.stderr}")
    with open(os.path.join(out, "results.json")) as f:
        r = json.load(f)
    return r


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    dexphase = args[0]
    extra = []
    if "--filter" in args:
        i = args.index("--filter")
        extra = ["--filter", args[i + 1]]
        del args[i:i + 2]
    here = os.path.dirname(os.path.abspath(__file__))
    suite = args[1] if len(args) > 1 else os.path.join(here, "..", "scenes", "suites", "obstacles.suite.yaml")
    with tempfile.TemporaryDirectory(prefix="suite_bench.") as tmp:
        r1 = run(dexphase, suite, 1, os.path.join(tmp, "j1"), extra)
        r2 = run(dexphase, suite, 2, os.path.join(tmp, "j2"), extra)
    print(f"suite {r1['suite']}: {r1['cases_run']} cases ({r1['passed']} passed with --jobs 1, "
          f"{r2['passed']} with --jobs 2); {os.cpu_count()} cores")
    print(f"--jobs 1: {r1['wall_time_s']:8.2f} s  {r1['cases_per_s']:.3f} cases/s")
    print(f"--jobs 2: {r2['wall_time_s']:8.2f} s  {r2['cases_per_s']:.3f} cases/s")
    print(f"speed-up (jobs 2 / jobs 1): {r2['cases_per_s'] / r1['cases_per_s']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
