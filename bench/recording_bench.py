#!/usr/bin/env python3
"""What recording costs, and a run's fixed cost: CPU time (user + system, every thread
of the `dexphase run` process, from the kernel's accounting of the child) of the same
scene run with each recording setting, interleaved round by round so that the machine's
load falls on all of them alike, and each setting's cost relative to `--signals none`
measured in the same rounds.

Usage: bench/recording_bench.py DEXPHASE [SCENE] [--rounds N] [--set PATH=VALUE ...]
SCENE defaults to scenes/acquire_lift_replace.yaml next to this script.

Prints, per setting: median CPU s per run, per simulated s, the file's size and the
ratio to `none`; then the fixed cost: the median CPU of a run of one tick
(`--duration 0.001 --signals none`) and of `dexphase --version` (process start alone).
"""
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile

SETTINGS = [
    ("none", ["--signals", "none"]),
    ("task csv", ["--signals", "task", "--signal-format", "csv"]),
    ("task h5", ["--signals", "task", "--signal-format", "h5"]),
    ("all csv", ["--signals", "all", "--signal-format", "csv"]),
    ("all h5", ["--signals", "all", "--signal-format", "h5"]),
]


def child_cpu(cmd):
    """CPU seconds of one child process (all its threads), and its exit code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), p.returncode, p.stderr


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    dexphase = args.pop(0)
    here = os.path.dirname(os.path.abspath(__file__))
    scene = os.path.join(here, "..", "scenes", "acquire_lift_replace.yaml")
    rounds = 5
    extra = []
    while args:
        a = args.pop(0)
        if a == "--rounds":
            rounds = int(args.pop(0))
        elif a == "--set":
            extra += ["--set", args.pop(0)]
        else:
            scene = a
    times = {name: [] for name, _ in SETTINGS}
    sizes = {}
    simulated = None
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(rounds):
            for name, opts in SETTINGS:
                out = os.path.join(tmp, name.replace(" ", "_"))
                cpu, rc, err = child_cpu([dexphase, "run", scene, "--out", out, *opts, *extra])
                if rc != 0:
                    sys.exit(f"dexphase run ({name}) exited {rc}:\n{err}")
                times[name].append(cpu)
                with open(os.path.join(out, "summary.json")) as f:
                    summary = json.load(f)
                simulated = summary["duration_s"]
                files = [n for n in os.listdir(out) if n.startswith("signals.")]
                sizes[name] = sum(os.path.getsize(os.path.join(out, n)) for n in files)
        fixed = [child_cpu([dexphase, "run", scene, "--out", os.path.join(tmp, "fixed"), "--duration", "0.001",
                            "--signals", "none", *extra])[0] for _ in range(rounds * 2)]
        start = [child_cpu([dexphase, "--version"])[0] for _ in range(rounds * 2)]
    base = statistics.median(times["none"])
    print(f"scene {os.path.relpath(scene)}: {simulated:.3f} s simulated, {rounds} rounds, medians")
    print(f"| signals | CPU s per run | CPU s per simulated s | real-time factor (CPU) | file MB | vs none |")
    print(f"|---|---|---|---|---|---|")
    for name, _ in SETTINGS:
        m = statistics.median(times[name])
        print(f"| {name} | {m:.3f} | {m / simulated:.4f} | {simulated / m:.1f} | {sizes[name] / 1e6:.2f} | "
              f"{m / base:.3f} |")
    print(f"fixed cost: a run of one tick {1e3 * statistics.median(fixed):.1f} ms CPU; "
          f"process start (`dexphase --version`) {1e3 * statistics.median(start):.1f} ms CPU")
    return 0


if __name__ == "__main__":
    sys.exit(main())
