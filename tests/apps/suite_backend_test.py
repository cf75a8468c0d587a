#!/usr/bin/env python3
"""A shipped suite against plants (docs/suites.md, "Against a plant"): `dexphase suite
SUITE --backend dds` runs each case against its own `dexphase plant` process over DDS in
lockstep, one domain per job slot, and must give the verdicts of `dexphase suite SUITE`
(the simulation): every case the same status, and every check the same expectation,
verdict and detail (the values found, and when), since a lockstep session is the
simulation's run byte for byte and the plant's ground truth is the simulation's.

Usage: suite_backend_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE DOMAIN
  CASE: obstacles or constraints (scenes/suites/CASE.suite.yaml); DOMAIN: the first of
  the two DDS domains the two jobs use.
"""
import json
import os
import sys
import time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, expect  # noqa: E402,F401

DEXPHASE = SOURCE = WORK = ""
DOMAIN = 0


def suite(name, *extra):
    out = os.path.join(WORK, extra[1] if extra else "sim")
    t0 = time.monotonic()
    p = cli_harness.run(DEXPHASE, ["suite", os.path.join(SOURCE, "scenes", "suites", name + ".suite.yaml"),
                                   "--jobs", "2", "--out", out, *extra], 1500)
    wall = time.monotonic() - t0
    print(p.stdout[-3000:])
    results = os.path.join(out, "results.json")
    expect(os.path.exists(results), f"{results} written", p.stdout + p.stderr)
    return p, json.load(open(results)), wall


def same_verdicts(name):
    def case():
        ps, sim, sim_wall = suite(name)
        pd, dds, dds_wall = suite(name, "--backend", "dds", "--domain", str(DOMAIN))
        expect(dds["backend"] == "dds" and sim["backend"] == "sim", "results.json names the backend")
        expect(pd.returncode == ps.returncode, f"the same exit code (simulation {ps.returncode}, dds {pd.returncode})",
               pd.stdout + pd.stderr)
        by_name = {c["name"]: c for c in dds["cases"]}
        expect(sorted(by_name) == sorted(c["name"] for c in sim["cases"]), "the same cases")
        print(f"{'case':40} {'sim':5} {'dds':5}")
        differ = []
        for c in sim["cases"]:
            d = by_name[c["name"]]
            print(f"{c['name']:40} {c['status']:5} {d['status']:5}")
            # every check: the same expectation, verdict and detail (values, times)
            a = [(x["expectation"], x["ok"], x["detail"]) for x in c["checks"]]
            b = [(x["expectation"], x["ok"], x["detail"]) for x in d["checks"]]
            if c["status"] != d["status"] or a != b:
                differ.append((c["name"], [(x, y) for x, y in zip(a, b) if x != y] or (a, b)))
            expect(os.path.exists(os.path.join(d["run_dir"], "plant_truth.csv")),
                   f"{c['name']}: the plant wrote its ground truth")
            s = json.load(open(os.path.join(d["run_dir"], "summary.json")))
            expect(s["backend"] == "dds" and s["metrics"]["hil.lockstep"] == 1, f"{c['name']}: a lockstep DDS run")
        expect(not differ, "every case: the simulation's verdict and checks", json.dumps(differ, indent=1))
        passed = sum(c["status"] == "pass" for c in sim["cases"])
        print(f"{len(sim['cases'])} cases, {passed} pass in both; wall time: simulation {sim_wall:.1f} s, "
              f"dds {dds_wall:.1f} s (2 jobs)")
    return case


CASES = {"obstacles": same_verdicts("obstacles"), "constraints": same_verdicts("constraints")}


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK, DOMAIN
    DEXPHASE, SOURCE, WORK = dexphase, source, work
    DOMAIN = int(extra[0])
    os.environ.pop("CYCLONEDDS_URI", None)  # the shipped loopback configuration


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup, extra_args=1))
