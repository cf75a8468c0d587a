#!/usr/bin/env python3
"""The regrasp scene through the command line as a user runs it: `dexphase check` accepts
it, `dexphase graph` draws the Regrasp manager around its two parallel chains, and
`dexphase run` ends in success with the manager's chains joined again.

    regrasp_cli_test.py DEXPHASE SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys


def main(dexphase, source, work):
    scene = os.path.join(source, "scenes", "regrasp", "three_hold_one_regrasps.yaml")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    failures = []

    def expect(ok, what, p=None):
        if not ok:
            failures.append(what + ("" if p is None else "\n--- stdout:\n%s--- stderr:\n%s" % (p.stdout, p.stderr)))

    def run(*args):
        return subprocess.run([dexphase, *args], capture_output=True, text=True, timeout=300)

    p = run("check", scene)
    expect(p.returncode == 0 and ": ok: 33 phases (4 managers)" in p.stdout, "check accepts the scene", p)

    dot = os.path.join(work, "regrasp.dot")
    p = run("graph", scene, "-o", dot)
    expect(p.returncode == 0 and os.path.isfile(dot), "graph writes the .dot", p)
    if os.path.isfile(dot):
        text = open(dot).read()
        for piece in ("cluster_Regrasp {", "cluster_Regrasp__hold3 {", "cluster_Regrasp__regrasp {", "Hold3", "ReheldI"):
            expect(piece in text, "the graph has " + piece)

    out = os.path.join(work, "run")
    p = run("run", scene, "--out", out)
    expect(p.returncode == 0, "run exits 0", p)
    summary = os.path.join(out, "summary.json")
    if os.path.isfile(summary):
        s = json.load(open(summary))
        expect(s.get("outcome") == "success", "the run succeeds: %s" % s.get("outcome"))
        steps = [(t["from"], t["event"], t["to"]) for t in s.get("transitions", [])]
        for step in (("Hold", "trajectory_done", "Regrasp"), ("ReachI", "contact_index", "RepressI"),
                     ("Regrasp", "success", "Hold4")):
            expect(step in steps, "the run commits %s -(%s)-> %s" % step)
    else:
        expect(False, "run writes summary.json", p)

    for f in failures:
        print("FAILED: " + f)
    print("%d check(s) failed" % len(failures) if failures else "ok")
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(*sys.argv[1:]))
