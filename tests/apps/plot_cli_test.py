#!/usr/bin/env python3
"""Tests of `dexphase plot` as a user runs it: the PNGs of a real run and of hand-written
runs (valid PNG files of the size printed, with drawn content), which transition is drawn,
exit codes and messages (docs/outputs.md).

Usage: plot_cli_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE
CASE is one of the names in CASES; each runs on its own and exits 1 on a failure.
"""
import json
import math
import os
import re
import struct
import sys
import zlib
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, expect, expect_exit  # noqa: E402,F401

DEXPHASE = SOURCE = WORK = ""


def run(*args, env=None):
    return cli_harness.run(DEXPHASE, args, 120, env=env)


def out(name):
    return os.path.join(WORK, name)


def png_info(path):
    """(width, height, distinct pixel rows, fraction of non-background bytes) of a PNG, checked
    chunk by chunk (signature, IHDR first, CRCs, IEND last)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise Failure(f"{path}: not a PNG signature")
    pos, chunks, idat = 8, [], b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        if zlib.crc32(kind + body) != crc:
            raise Failure(f"{path}: bad CRC in chunk {kind}")
        chunks.append(kind)
        if kind == b"IHDR":
            width, height, depth, color = struct.unpack(">IIBB", body[:10])
        if kind == b"IDAT":
            idat += body
        pos += 12 + length
    if chunks[0] != b"IHDR" or chunks[-1] != b"IEND" or b"IDAT" not in chunks:
        raise Failure(f"{path}: chunks {chunks}")
    raw = zlib.decompress(idat)
    channels = {2: 3, 6: 4, 0: 1, 4: 2, 3: 1}[color]
    stride = 1 + width * channels * depth // 8
    if len(raw) != stride * height:
        raise Failure(f"{path}: {len(raw)} bytes of pixels for {width}x{height}")
    # filtered rows: distinct rows and non-zero filtered bytes tell drawn content apart
    # from a blank image (a blank image filters to zeros after its first row)
    rows = {raw[r * stride:(r + 1) * stride] for r in range(height)}
    nonzero = sum(1 for b in raw[stride:] if b) / max(1, len(raw) - stride)
    return width, height, len(rows), nonzero


def expect_png(path, width, height, p=None):
    expect(os.path.exists(path), f"{path} written", p)
    w, h, distinct, nonzero = png_info(path)
    expect((w, h) == (width, height), f"{path}: {w}x{h}, expected {width}x{height}", p)
    expect(distinct > 20 and nonzero > 0.002, f"{path}: drawn content ({distinct} distinct rows, {nonzero:.4f})", p)
    expect(os.path.getsize(path) < 400_000, f"{path}: {os.path.getsize(path)} bytes", p)


def wrote(p, name):
    """The size and the description `dexphase plot` printed for NAME.png."""
    # gnuplot says nothing (a warning or a shell error of a stray backquote would show here)
    expect(p.stderr == "", "nothing on stderr", p)
    m = re.search(r"^wrote (.*/" + name + r"\.png) \((\d+)x(\d+): (.*)\)$", p.stdout, re.M)
    expect(m is not None, f"a `wrote ...{name}.png (WxH: ...)` line", p)
    return m.group(1), int(m.group(2)), int(m.group(3)), m.group(4)


# --- a hand-written run: a grasped object lowered onto the table ---------------------------

def write_transition_run(folder, metrics=None, records=True):
    """Free (lowering at 50 mm/s) -> alert at 1.4 s (10 mm/s) -> commit into Replace at
    2.0 s (table contact, force ramps to 2 N) -> startup end at 2.3 s; 2.8 s at 1 kHz."""
    os.makedirs(folder, exist_ok=True)
    header = ["t", "phase", "phase.Acquire.left", "conf.contact_world", "conf.timeout", "conf.startup_done",
              "gt_t", "gt_object.object.z", "gt_object.object.vz", "gt_object.object.world_force", "gt_penetration.max"]
    rows, z = [], 0.10
    for i in range(2801):
        t = i / 1000
        if t < 1.4:
            v = -0.05
        elif t < 2.0:
            v = -0.01
        else:
            v = 0.0
        z = max(z + v / 1000, 0.0)
        conf = 0.0 if t >= 2.0 else min(1.0, max(0.0, (t - 1.0) / 0.9))
        force = 0.0 if t < 2.0 else 2.0 * min(1.0, (t - 2.0) / 0.3) + 0.3 * math.exp(-(t - 2.0) / 0.05)
        phase = 1 if t < 2.0 else 2
        rows.append([t, phase, 3 if t < 0.5 else 4, conf, 0, 1 if 2.3 <= t < 2.301 else 0, t + 0.001, z,
                     v if t < 2.0 else 0.0, force, 0])
    with open(os.path.join(folder, "signals.csv"), "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(f"{x:.9g}" for x in r) + "\n")
    summary = {"outcome": "success", "scene": "lowering", "metrics": metrics or {"ticks": 2801},
               "phases": ["Top", "Free", "Replace", "Reach", "Squeeze"],
               "events": [{"name": "contact_world", "preparatory": 0.45, "commitment": 0.9},
                          {"name": "timeout", "preparatory": None, "commitment": 0.5},
                          {"name": "startup_done", "preparatory": None, "commitment": 0.5}]}
    with open(os.path.join(folder, "summary.json"), "w") as f:
        json.dump(summary, f)
    with open(os.path.join(folder, "events.jsonl"), "w") as f:
        if records:
            for e in ({"kind": "commit", "t": 0.5, "event": "contact", "confidence": 1.0, "phase": "Reach",
                       "to": "Squeeze"},
                      {"kind": "alert", "t": 1.4, "event": "contact_world", "confidence": 0.45, "phase": "Free"},
                      {"kind": "commit", "t": 2.0, "event": "contact_world", "confidence": 0.9, "phase": "Free",
                       "to": "Replace"},
                      {"kind": "startup_end", "t": 2.3, "phase": "Replace"}):
                f.write(json.dumps(e) + "\n")


# --- cases ------------------------------------------------------------------------------

def grasp_cube_plots():
    folder = out("grasp")
    p = run("run", os.path.join(SOURCE, "scenes", "grasp_cube.yaml"), "--out", folder)
    expect_exit(p, 0)
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    events = {e["name"]: e for e in summary["events"]}
    expect(list(summary.keys())[-3:] == ["events", "backend", "scene_file"], f"keys {list(summary.keys())}")
    expect(events["trajectory_done"] == {"name": "trajectory_done", "preparatory": None, "commitment": 0.5},
           f"built-in thresholds: {summary['events']}")
    p = run("plot", folder)
    expect_exit(p, 0)
    png, w, h, what = wrote(p, "confidence")
    expect(png == os.path.join(folder, "confidence.png"), f"into the run folder: {png}", p)
    # Close ends on trajectory_done, Hold on timeout: two panels; startup_done never rises
    expect(what == "2 event panels, 1 phase row", f"the panels: {what}", p)
    expect(w == 1000, f"default width {w}", p)
    expect_png(png, w, h, p)
    expect(re.search(r"^skipped .*transition\.png: the run has no transition", p.stdout, re.M) is not None,
           "fig5 skipped with a message", p)
    expect(not os.path.exists(os.path.join(folder, "transition.png")), "no transition.png", p)

    # --width, and an explicit fig5 without a transition fails
    p = run("plot", folder, "--figure", "fig2", "--width", "640")
    expect_exit(p, 0)
    png, w, h, _ = wrote(p, "confidence")
    expect(w == 640, f"width {w}", p)
    expect_png(png, w, h, p)
    p = run("plot", folder, "--figure", "fig5")
    expect_exit(p, 1)
    expect("dexphase plot: error: transition.png not written: the run has no transition" in p.stderr, "says why", p)


def transition_from_events():
    folder = out("lowering")
    write_transition_run(folder)
    p = run("plot", folder)
    expect_exit(p, 0)
    _, w, h, what = wrote(p, "confidence")
    # startup_done rises but never commits: a built-in without a commit stays out
    expect(what == "1 event panel, 2 phase rows", f"contact_world only: {what}", p)
    expect_png(os.path.join(folder, "confidence.png"), w, h, p)
    png, w, h, what = wrote(p, "transition")
    expect(what == "into Replace, alert 1.400 s, commit 2.000 s, startup end 2.300 s", f"the marks: {what}", p)
    expect_png(png, w, h, p)
    # the phase named: the last commit into it (no alert before the commit into Squeeze)
    p = run("plot", folder, "--figure", "fig5", "--phase", "Squeeze")
    expect_exit(p, 0)
    _, _, _, what = wrote(p, "transition")
    expect(what == "into Squeeze, commit 0.500 s", f"the marks: {what}", p)


def transition_from_metrics():
    folder = out("metrics")
    write_transition_run(folder, metrics={"figure5.alert_t": 1.45, "figure5.commit_t": 2.0,
                                          "figure5.startup_end_t": 2.25})
    p = run("plot", folder, "--figure", "fig5")
    expect_exit(p, 0)
    png, w, h, what = wrote(p, "transition")
    expect(what == "into Replace, alert 1.450 s, commit 2.000 s, startup end 2.250 s (summary.json figure5.*)",
           f"the metrics' marks: {what}", p)
    expect_png(png, w, h, p)
    expect(not os.path.exists(os.path.join(folder, "confidence.png")), "fig5 only", p)


def killed_run_without_summary():
    # only signals.csv, cut mid-row: the confidences and phases by index still plot
    folder = out("killed")
    write_transition_run(folder)
    os.remove(os.path.join(folder, "summary.json"))
    os.remove(os.path.join(folder, "events.jsonl"))
    with open(os.path.join(folder, "signals.csv"), "a") as f:
        f.write("2.801,2,4")
    p = run("plot", folder)
    expect_exit(p, 0)
    _, w, h, what = wrote(p, "confidence")
    expect(what == "2 event panels, 2 phase rows", f"without thresholds every non-zero event: {what}", p)
    expect_png(os.path.join(folder, "confidence.png"), w, h, p)
    expect("skipped" in p.stdout, "no records: no transition", p)


def missing_run_dir():
    p = run("plot", out("nope"))
    expect_exit(p, 2)
    expect(f"dexphase plot: error: {out('nope')}: does not exist (expected a run folder" in p.stderr,
           "a missing path is named and said not to exist", p)
    # a file given where the run folder goes (e.g. the run's signals.csv) says so
    path = out("signals.csv")
    with open(path, "w") as f:
        f.write("t\n0\n")
    p = run("plot", path)
    expect_exit(p, 2)
    expect(f"dexphase plot: error: {path}: is a file, not a run folder" in p.stderr, "a file is named as a file", p)
    expect("no such" not in p.stderr and "does not exist" not in p.stderr, "a file is not reported as missing", p)


def run_dir_without_signals():
    folder = out("empty")
    os.makedirs(folder)
    p = run("plot", folder)
    expect_exit(p, 2)
    expect(f"dexphase plot: error: {folder}/signals.csv: not found" in p.stderr, "names the file", p)


def malformed_signals():
    folder = out("bad")
    os.makedirs(folder)
    with open(os.path.join(folder, "signals.csv"), "w") as f:
        f.write("t,phase\n0,1\n0.001,x\n")
    p = run("plot", folder)
    expect_exit(p, 2)
    expect(f"{folder}/signals.csv:3: column `phase`: expected a number, got `x`" in p.stderr, "file:line", p)


def unknown_phase_or_object():
    folder = out("lowering")
    write_transition_run(folder)
    p = run("plot", folder, "--phase", "Nope")
    expect_exit(p, 2)
    expect("--phase Nope: no such phase; the run's phases are Top, Free, Replace, Reach, Squeeze" in p.stderr,
           "lists the phases", p)
    p = run("plot", folder, "--object", "cup")
    expect_exit(p, 2)
    expect("no object `cup` in " in p.stderr and "objects: object)" in p.stderr, "names the objects", p)
    p = run("plot", folder, "--figure", "fig9")
    expect_exit(p, 2)


def gnuplot_missing():
    folder = out("lowering")
    write_transition_run(folder)
    empty = out("empty_path")
    os.makedirs(empty)
    p = run("plot", folder, env=dict(os.environ, PATH=empty))
    expect_exit(p, 1)
    expect("dexphase plot: error: gnuplot was not found on PATH: install gnuplot-nox (scripts/setup.sh)" in p.stderr,
           "a clear message", p)
    expect(not os.path.exists(os.path.join(folder, "confidence.png")), "writes nothing", p)


def help_plot():
    p = run("plot", "--help")
    expect_exit(p, 0)
    expect("Usage: dexphase plot [OPTIONS] RUN_DIR" in p.stdout, "plot's usage", p)
    for opt in ("--figure", "--phase", "--object", "--width"):
        expect(opt in p.stdout, f"documents {opt}", p)


CASES = {f.__name__: f for f in (
    grasp_cube_plots, transition_from_events, transition_from_metrics, killed_run_without_summary,
    missing_run_dir, run_dir_without_signals, malformed_signals, unknown_phase_or_object, gnuplot_missing,
    help_plot)}


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK
    DEXPHASE, SOURCE, WORK = dexphase, source, work


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup))
