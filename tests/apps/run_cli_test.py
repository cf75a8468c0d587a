#!/usr/bin/env python3
"""Tests of `dexphase run` as a user runs it: the three output files and their documented
keys (docs/outputs.md), exit codes, messages, the default output folder.

Usage: run_cli_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE
CASE is one of the names in CASES; each runs on its own and exits 1 on a failure.
"""
import csv
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, expect, expect_exit  # noqa: E402,F401

DEXPHASE = SOURCE = WORK = ""

SUMMARY_KEYS = ["outcome", "task_outcome", "reason", "fault", "non_finite", "duration_s", "scene", "seed", "transitions",
                "alerts", "violations", "metrics", "phases", "events", "backend", "scene_file"]


def run(*args, cwd=None):
    return cli_harness.run(DEXPHASE, args, 300, cwd=cwd)


def scene(name):
    return os.path.join(SOURCE, "scenes", name)


def out(name):
    return os.path.join(WORK, name)


def read_outputs(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(folder, "events.jsonl")) as f:
        events = [json.loads(line) for line in f]
    with open(os.path.join(folder, "signals.csv"), newline="") as f:
        rows = list(csv.reader(f))
    return summary, events, rows


# --- the grasp scene ---------------------------------------------------------------------

def grasp_cube_success():
    folder = out("grasp")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder)
    expect_exit(p, 0)
    # the phase/event sequence with times, then the outcome
    expect(re.search(r"^\s+0\.000 s  start  Top -> Close$", p.stdout, re.M) is not None, "the start line", p)
    expect(re.search(r"^\s+1\.001 s  Close -\(trajectory_done 1\.00\)-> Hold$", p.stdout, re.M) is not None,
           "the Close -> Hold commit with its time and confidence", p)
    expect(re.search(r"^\s+2\.001 s  Hold -\(timeout 1\.00\)-> \[success\]$", p.stdout, re.M) is not None,
           "the commit into the outcome", p)
    expect(re.search(r"^outcome: success after 2\.002 s, [0-9.]+x real time\nwrote " + re.escape(folder) + "$",
                     p.stdout, re.M) is not None, "the outcome line, then where the files went", p)

    summary, events, rows = read_outputs(folder)
    expect(list(summary.keys()) == SUMMARY_KEYS, f"summary keys in order: {list(summary.keys())}")
    expect(summary["outcome"] == "success" and summary["task_outcome"] == "success", "outcome success")
    expect(summary["fault"] is None and summary["non_finite"] is None, "no fault")
    expect(summary["scene"] == "grasp_cube" and summary["seed"] == 1, "scene and seed")
    expect(summary["duration_s"] == 2.002, f"duration_s {summary['duration_s']}")
    expect(summary["transitions"] == [
        {"t": 1.001, "from": "Close", "to": "Hold", "event": "trajectory_done", "confidence": 1.0},
        {"t": 2.001, "from": "Hold", "to": "outcome:success", "event": "timeout", "confidence": 1.0}],
        f"transitions {summary['transitions']}")
    expect(summary["alerts"] == [] and summary["violations"] == [], "no alerts or violations")
    for k in ("ticks", "wall_time_s", "real_time_factor", "signal_rows", "signal_rows_dropped",
              "object.object.displacement_m", "object.object.lift_m", "records", "records_dropped"):
        expect(k in summary["metrics"], f"metric {k}")
    expect(summary["metrics"]["ticks"] == 2002 and summary["metrics"]["signal_rows"] == 2002,
           f"one signal row per tick: {summary['metrics']}")
    expect(summary["metrics"]["signal_rows_dropped"] == 0, "no row dropped")
    expect(summary["phases"] == ["Top", "Close", "Hold", "Relax"], "the phase name table")

    # events.jsonl: one object per record, in time order, names resolved
    expect([e["kind"] for e in events] == ["commit", "commit", "task_end"], f"event kinds {events}")
    expect(events[0] == {"kind": "commit", "t": 1.001, "event": "trajectory_done", "confidence": 1.0,
                         "phase": "Close", "to": "Hold"}, f"first event {events[0]}")
    expect(events[2] == {"kind": "task_end", "t": 2.001, "phase": "Top", "outcome": "success"}, "task_end")
    expect([e["t"] for e in events] == sorted(e["t"] for e in events), "time order")

    # signals.csv: documented columns, one row per tick, phases through the name table
    header, body = rows[0], rows[1:]
    expect(len(body) == 2002, f"{len(body)} rows")
    for c in ("t", "phase", "conf.trajectory_done", "conf.timeout", "q.left_j1", "qd.right_j2", "tau.left_j2",
              "cmd.q_des.left_j1", "cmd.kp.right_j1", "tip_force.left.x", "tip_force.right.z", "skin_peak.left",
              "stress_rate.right", "gt_t", "gt_q.left_j1", "gt_object.object.z", "gt_object.object.qw",
              "gt_tip.left.touching", "gt_tip.right.normal_force", "gt_tip.left.slip_speed", "gt_contacts"):
        expect(c in header, f"column {c} in {header}")
    col = {name: i for i, name in enumerate(header)}
    expect(all(len(r) == len(header) for r in body), "every row complete")
    expect(float(body[0][col["t"]]) == 0.0 and abs(float(body[-1][col["t"]]) - 2.001) < 1e-12, "t from 0 to 2.001")
    phases = [summary["phases"][int(r[col["phase"]])] if int(r[col["phase"]]) >= 0 else None for r in body]
    # the row of t = 1.001 is after the commit; the last row is after the exit into the outcome
    expect(phases[0] == "Close" and phases[1000] == "Close" and phases[1001] == "Hold" and phases[-2] == "Hold"
           and phases[-1] is None, "the active phase column follows the transitions")
    expect(float(body[1001][col["conf.trajectory_done"]]) == 1.0, "the committed event's confidence")
    # the fingertips squeeze the cube in Hold: the tip force sensors and the ground truth see it
    expect(float(body[-1][col["gt_tip.left.touching"]]) == 1.0, "left tip touches the cube at the end")
    expect(float(body[-1][col["gt_tip.left.normal_force"]]) > 0.1, "and pushes on it")
    f = [float(body[-1][col["tip_force.left." + a]]) for a in "xyz"]
    expect(math.sqrt(sum(v * v for v in f)) > 0.1, f"the left tip force sensor reads the squeeze: {f}")


def duration_aborts_with_exit_1():
    folder = out("short")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder, "--duration", "0.5", "--seed", "7")
    expect_exit(p, 1)
    expect("outcome: aborted (duration_s (0.500 s) reached before the task ended)" in p.stdout, "says why", p)
    summary, events, rows = read_outputs(folder)
    expect(summary["outcome"] == "aborted" and summary["task_outcome"] is None, "aborted")
    expect(summary["reason"] == "duration_s (0.500 s) reached before the task ended", "the reason")
    expect(summary["seed"] == 7 and summary["duration_s"] == 0.5, "seed and duration")
    expect(events == [] and len(rows) == 501, "no records, 500 rows")


def failure_exits_1():
    # the close stalls against a hard joint-position constraint: Close -> Relax, outcome failure
    folder = out("failure")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder,
            "--set", "task.phases.Close.constraints=[{name: j1, type: joint_position, joint: left_j1, hard: -0.05}]",
            "--set", "task.phases.Close.exits={j1: Relax, trajectory_done: Hold, timeout: Relax}")
    expect_exit(p, 1)
    summary, events, _ = read_outputs(folder)
    expect(summary["outcome"] == "failure" and summary["task_outcome"] == "failure", f"failure: {summary}")
    expect(summary["violations"] and summary["violations"][0]["constraint"] == "j1"
           and summary["violations"][0]["kind"] == "hard", f"the violation: {summary['violations']}")
    expect(summary["transitions"][0]["to"] == "Relax" and summary["transitions"][0]["event"] == "j1",
           f"the shift: {summary['transitions']}")
    kinds = [e["kind"] for e in events]
    expect(kinds[0] == "violation" and events[0]["limit_kind"] == "hard", f"violation first: {events}")


def default_out_folder():
    cwd = out("cwd")
    os.makedirs(cwd)
    p = run("run", scene("grasp_cube.yaml"), cwd=cwd)
    expect_exit(p, 0)
    made = os.listdir(os.path.join(cwd, "runs"))
    expect(len(made) == 1 and re.fullmatch(r"grasp_cube-\d{8}-\d{6}", made[0]) is not None,
           f"runs/<scene>-<YYYYmmdd-HHMMSS>: {made}")
    for f in ("summary.json", "events.jsonl", "signals.csv"):
        expect(os.path.exists(os.path.join(cwd, "runs", made[0], f)), f"{f} written")


def clearance_signals_with_geometry():
    # a link_clearance feature makes the run build the geometry: clearance columns and a metric
    folder = out("clearance")
    p = run("run", scene("obstacles.yaml"), "--out", folder,
            "--set", "task.features=[{name: clear_right, type: link_clearance, finger: right, obstacle: plate_front}]")
    expect_exit(p, 0)
    summary, _, rows = read_outputs(folder)
    header = rows[0]
    for c in ("feature.clear_right", "clearance.right_tip", "clearance.min", "gt_obstacle.sweeper.y"):
        expect(c in header, f"column {c}")
    col = header.index("feature.clear_right")
    first = float(rows[1][col])
    # the plates sit 4 mm from the finger links' sides (scenes/obstacles.yaml)
    expect(abs(first - 0.004) < 1e-6, f"right finger to plate_front at the start: {first}")
    expect(abs(summary["metrics"]["min_clearance_m"] - 0.004) < 1e-3, f"metric {summary['metrics']}")


# --- faults, signals, the files ------------------------------------------------------

def folder_names(folder):
    return sorted(os.listdir(folder))


def run_time_nan_is_a_fault():
    # an impulse far beyond anything physical at t = 0.5 s: the world's numbers overflow
    # while the run goes (load-time checks see only a large finite number). The run ends at
    # once as a fault naming the first non-finite signals.csv column and its time.
    folder = out("nan")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder,
            "--set", "disturbances=[{name: kick, type: impulse, object: object, t: 0.5, impulse: [1e300, 0, 0]}]")
    expect_exit(p, 1)
    expect("outcome: aborted (safe phase: a non-finite value on the tick path (see fault))" in p.stdout,
           "the outcome names the fault", p)
    summary, events, rows = read_outputs(folder)
    nf = summary["non_finite"]
    expect(summary["outcome"] == "aborted" and summary["task_outcome"] is None, f"not a success: {summary}", p)
    expect(nf is not None and nf["column"] in rows[0], f"the first non-finite column, as signals.csv names it: {nf}")
    expect(summary["fault"] == f"non-finite value: {nf['column']} = {rows[-1][rows[0].index(nf['column'])]} "
           f"at t = {nf['t']:.3f} s", f"the fault text: {summary['fault']}")
    col = {name: i for i, name in enumerate(rows[0])}
    last = rows[-1]
    expect(float(last[col["t"]]) == nf["t"] and nf["t"] >= 0.5, f"the run ended in the tick it happened: {nf}")
    expect(not math.isfinite(float(last[col[nf["column"]]])), "the last row holds the non-finite value")
    expect(all(math.isfinite(float(v)) for r in rows[1:-1] for v in r[col["t"]:col["gt_t"]]),
           "every earlier row of what the controller saw and commanded is finite")
    expect([e["kind"] for e in events][-1] == "safe_phase" and events[-1]["fault"] == summary["fault"],
           f"events.jsonl ends with the safe phase and the fault: {events}")
    expect(summary["metrics"]["ticks"] == len(rows) - 1, "one row per tick up to the fault")


def start_long_run(folder):
    # the grasp held for an hour of simulated time: far longer than any test waits
    args = [DEXPHASE, "run", scene("grasp_cube.yaml"), "--out", folder, "--duration", "3600",
            "--set", "task.phases.Hold.timeout_s=3600"]
    print("$ " + " ".join(args[1:]))
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_rows(path, rows, p, limit_s=120):
    """Until `path` holds `rows` lines (the signal log writes at least every 0.25 s)."""
    end = time.time() + limit_s
    while time.time() < end:
        if os.path.exists(path):
            with open(path) as f:
                if sum(1 for _ in f) > rows:
                    return
        expect(p.poll() is None, "the run is still going", p.stderr.read() if p.poll() is not None else "")
        time.sleep(0.05)
    p.kill()
    raise Failure(f"{path}: fewer than {rows} rows after {limit_s} s")


def stops_cleanly(sig, name):
    folder = out("interrupted")
    os.makedirs(folder)
    p = start_long_run(folder)
    wait_for_rows(os.path.join(folder, "signals.csv"), 3000, p)
    p.send_signal(sig)
    try:
        stdout, stderr = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        raise Failure(f"the run did not end after {name}")
    shown = f"--- stdout\n{stdout}--- stderr\n{stderr}"
    expect(p.returncode == 130, f"exit 130 after {name}, got {p.returncode}", shown)
    expect(re.search(r"^outcome: interrupted \(operator stop \(" + name + r"\)\) after \d+\.\d{3} s", stdout, re.M)
           is not None, "the outcome line says so", shown)
    summary, events, rows = read_outputs(folder)
    expect(summary["outcome"] == "interrupted" and summary["reason"] == f"operator stop ({name})"
           and summary["task_outcome"] is None, f"summary: {summary['outcome']}, {summary['reason']}")
    expect([e["kind"] for e in events] == ["commit"] and events[0]["to"] == "Hold",
           f"events.jsonl: the commit into Hold, nothing after: {events}")
    m = summary["metrics"]
    ticks = m["ticks"]
    # a row is dropped, never waited for, when the writer falls far behind (a loaded machine)
    expect(ticks >= 3000 and m["signal_rows"] + m["signal_rows_dropped"] == ticks
           and len(rows) - 1 == m["signal_rows"], f"every tick's row in signals.csv: {m}, {len(rows) - 1} rows")
    expect(all(len(r) == len(rows[0]) for r in rows), "every row complete")
    expect(summary["duration_s"] == round(ticks * 1e-3, 9), f"duration_s {summary['duration_s']} for {ticks} ticks")
    expect(folder_names(folder) == ["events.jsonl", "signals.csv", "summary.json"], f"{folder_names(folder)}")


def sigint_stops_cleanly():
    stops_cleanly(signal.SIGINT, "SIGINT")


def sigterm_stops_cleanly():
    stops_cleanly(signal.SIGTERM, "SIGTERM")


def experiment_stops_cleanly():
    # `dexphase experiment figure4` stopped by SIGINT once its first run is done: results.json
    # for the runs that finished, outcome interrupted, no figures, exit 130
    folder = out("figure4")
    args = [DEXPHASE, "experiment", "figure4", "--scene", scene("event_detection/carry.yaml"), "--speeds", "0.01",
            "--objects", "hard", "--seeds", "1", "--out", folder]
    print("$ " + " ".join(args[1:]))
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = p.stdout.readline()
    expect(first.startswith("object_world_contact_hard_0.01_s1 "), f"the first run's line: {first!r}",
           p.stderr.read() if not first else "")
    p.send_signal(signal.SIGINT)
    try:
        stdout, stderr = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        raise Failure("the experiment did not end after SIGINT")
    shown = f"--- stdout\n{first}{stdout}--- stderr\n{stderr}"
    expect(p.returncode == 130, f"exit 130, got {p.returncode}", shown)
    expect(re.search(r"^interrupted \(SIGINT\) after \d runs; wrote " + re.escape(folder) + "/results.json$", stdout,
                     re.M) is not None, "says so", shown)
    with open(os.path.join(folder, "results.json")) as f:
        results = json.load(f)
    expect(results["outcome"] == "interrupted", f"outcome {results['outcome']}", shown)
    done = [r["event"] for r in results["runs"]]
    expect(1 <= len(done) < 5 and done[0] == "object_world_contact" and all(r["ok"] for r in results["runs"]),
           f"the finished runs only: {done}", shown)
    expect(not [n for n in os.listdir(folder) if n.endswith(".png")], "no figures", shown)


def reused_out_is_cleared():
    # an earlier run's files (a HIL run's session.jsonl, plot's figures, a killed write's
    # temporary) go; files that are not the run's stay as they are
    folder = out("reused")
    os.makedirs(os.path.join(folder, "mine"))
    for name in ("session.jsonl", "confidence.png", "transition.png", "summary.json.tmp-Ab12Cd", "run.log",
                 "notes.txt", "summary.json", "events.jsonl", "signals.csv"):
        with open(os.path.join(folder, name), "w") as f:
            f.write("earlier " + name + "\n")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder, "--duration", "0.05")
    expect_exit(p, 1)
    expect(folder_names(folder) == ["events.jsonl", "mine", "notes.txt", "run.log", "signals.csv", "summary.json"],
           f"left: {folder_names(folder)}", p)
    for name in ("run.log", "notes.txt"):
        with open(os.path.join(folder, name)) as f:
            expect(f.read() == "earlier " + name + "\n", f"{name} untouched")
    summary, _, rows = read_outputs(folder)
    expect(summary["duration_s"] == 0.05 and len(rows) == 51, "the new run's files")


def read_h5(path, swmr=False):
    """(column names, rows x columns array, index name tables) of a signals.h5, read with
    h5py as a user's own tools would."""
    import h5py  # Debian's python3-h5py (scripts/debian-packages.txt)
    with h5py.File(path, "r", swmr=swmr) as f:
        expect(f.attrs["dexphase_format"] == "signals" and f.attrs["dexphase_format_version"] == 1,
               f"{path}: the format attributes {dict(f.attrs)}")
        d = f["signals"]
        names = [str(n) for n in d.attrs["columns"]]
        tables = {str(c): [str(n) for n in d.attrs["index." + str(c)]] for c in d.attrs["index_columns"]}
        expect(d.chunks == (2048, 1), f"stored by column: chunks {d.chunks}")
        return names, d[:], tables


def signals_h5_holds_what_csv_holds():
    # the same run recorded as CSV and as HDF5: the same columns in the same order, the
    # same rows, every value equal to the CSV's 9 significant digits (HDF5 keeps all 17)
    csv_dir, h5_dir = out("signals_csv"), out("signals_h5")
    p = run("run", scene("grasp_cube.yaml"), "--out", csv_dir)
    expect_exit(p, 0)
    p = run("run", scene("grasp_cube.yaml"), "--out", h5_dir, "--signal-format", "h5")
    expect_exit(p, 0)
    expect(folder_names(h5_dir) == ["events.jsonl", "signals.h5", "summary.json"], f"{folder_names(h5_dir)}")
    names, data, tables = read_h5(os.path.join(h5_dir, "signals.h5"))
    _, _, rows = read_outputs(csv_dir)
    expect(names == rows[0], "the CSV's columns, in its order")
    expect(data.shape == (len(rows) - 1, len(names)) and data.shape[0] == 2002, f"shape {data.shape}")
    worst = 0.0
    for r, row in enumerate(rows[1:]):
        for c, text in enumerate(row):
            a, b = float(text), float(data[r, c])
            if math.isnan(a) or math.isinf(a):
                expect(repr(a) == repr(b), f"row {r} {names[c]}: {text} against {b}")
                continue
            worst = max(worst, abs(a - b) / max(abs(b), 1e-300))
    expect(worst < 1e-8, f"largest relative difference {worst}")
    with open(os.path.join(h5_dir, "summary.json")) as f:
        summary = json.load(f)
    expect(tables["phase"] == summary["phases"], f"the phase column's name table {tables}")
    expect(summary["metrics"]["signal_rows"] == 2002 and summary["metrics"]["signal_rows_dropped"] == 0,
           f"{summary['metrics']}")
    # `dexphase plot` reads either file and draws the same figures
    drawn = []
    for folder in (csv_dir, h5_dir):
        p = run("plot", folder)
        expect_exit(p, 0)
        drawn.append(p.stdout.replace(folder, "RUN"))
    expect(drawn[0] == drawn[1] and "confidence.png" in drawn[0], f"the same figures: {drawn}")


def signals_task_and_none():
    # --signals task: the task's view alone, the same values as in the whole log; none: no
    # signal file, and a reused folder loses the earlier run's
    all_dir, task_dir, none_dir = out("sig_all"), out("sig_task"), out("sig_none")
    expect_exit(run("run", scene("grasp_cube.yaml"), "--out", all_dir), 0)
    expect_exit(run("run", scene("grasp_cube.yaml"), "--out", task_dir, "--signals", "task"), 0)
    _, _, whole = read_outputs(all_dir)
    _, _, task = read_outputs(task_dir)
    header = task[0]
    expect(header == [c for c in whole[0] if c == "t" or c.startswith(("phase", "conf.", "feature.", "clearance."))],
           f"the task's columns: {header}")
    expect(not any(c.startswith(("q.", "cmd.", "tip_force.", "gt_")) for c in header), "no hand or world columns")
    col = {c: i for i, c in enumerate(whole[0])}
    expect(len(task) == len(whole) and all(r == [w[col[c]] for c in header] for r, w in zip(task[1:], whole[1:])),
           "every row the whole log's values")
    os.makedirs(none_dir)
    for name in ("signals.csv", "signals.h5"):
        with open(os.path.join(none_dir, name), "w") as f:
            f.write("earlier\n")
    p = run("run", scene("grasp_cube.yaml"), "--out", none_dir, "--signals", "none")
    expect_exit(p, 0)
    expect(folder_names(none_dir) == ["events.jsonl", "summary.json"], f"{folder_names(none_dir)}", p)
    with open(os.path.join(none_dir, "summary.json")) as f:
        m = json.load(f)["metrics"]
    expect(m["signal_rows"] == 0 and m["signal_rows_dropped"] == 0, f"no rows, none dropped: {m}")
    p = run("run", scene("grasp_cube.yaml"), "--out", none_dir, "--signals", "some")
    expect_exit(p, 2)
    expect("--signals" in p.stderr and "all" in p.stderr, "a bad --signals names the choices", p)
    p = run("run", scene("grasp_cube.yaml"), "--out", none_dir, "--signal-format", "parquet")
    expect_exit(p, 2)


def killed_h5_run_stays_readable():
    # SIGKILL in the middle of a run: signals.h5 (written in SWMR mode) opens and holds
    # whole rows, in time order, up to the last flush before the kill
    folder = out("killed_h5")
    os.makedirs(folder)
    args = [DEXPHASE, "run", scene("grasp_cube.yaml"), "--out", folder, "--duration", "3600",
            "--set", "task.phases.Hold.timeout_s=3600", "--signal-format", "h5"]
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    path = os.path.join(folder, "signals.h5")
    end, rows = time.time() + 120, 0
    while time.time() < end and rows < 3000:
        expect(p.poll() is None, "the run is still going")
        time.sleep(0.2)
        try:
            rows = read_h5(path, swmr=True)[1].shape[0]
        except OSError:
            rows = 0  # not created yet
    expect(rows >= 3000, f"{rows} rows while running")
    p.kill()
    p.communicate()
    names, data, _ = read_h5(path, swmr=True)
    t = data[:, names.index("t")]
    expect(data.shape[0] >= rows, f"{data.shape[0]} rows after the kill, {rows} seen before")
    expect(bool((abs(t - [i * 1e-3 for i in range(len(t))]) < 1e-9).all()), "t is every tick's, in order")


def failed_write_names_the_file():
    # summary.json cannot be replaced (a folder holds its name): exit 1 naming it, the
    # outcome printed all the same, the folder and its content as they were
    folder = out("unwritable")
    os.makedirs(os.path.join(folder, "summary.json"))
    with open(os.path.join(folder, "summary.json", "keep.txt"), "w") as f:
        f.write("kept\n")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder, "--duration", "0.05")
    expect_exit(p, 1)
    expect(re.search(r"^outcome: aborted \(duration_s \(0\.050 s\) reached before the task ended\) after 0\.050 s",
                     p.stdout, re.M) is not None, "the outcome is printed before the files are written", p)
    expect(f"dexphase run: error: {folder}/summary.json: cannot replace: Is a directory" in p.stderr,
           "the error names the file", p)
    expect("wrote" not in p.stdout, "does not claim it wrote the folder", p)
    with open(os.path.join(folder, "summary.json", "keep.txt")) as f:
        expect(f.read() == "kept\n", "what was there is intact")
    expect(folder_names(folder) == ["events.jsonl", "signals.csv", "summary.json"], f"no temporary left: "
           f"{folder_names(folder)}", p)


FULL_DISK_SCRIPT = r"""
set -u
mount -t tmpfs -o size=512k tmpfs "$DISK" || exit 77
"$DEXPHASE" run "$SCENE" --out "$DISK/run" --duration 0.02 > "$WORK/first.out" 2>&1
echo $? > "$WORK/first.rc"
cp "$DISK/run/summary.json" "$WORK/first_summary.json"
dd if=/dev/zero of="$DISK/fill" bs=1k 2> /dev/null
"$DEXPHASE" run "$SCENE" --out "$DISK/run" --duration 0.02 > "$WORK/second.out" 2> "$WORK/second.err"
echo $? > "$WORK/second.rc"
cp "$DISK/run/summary.json" "$WORK/second_summary.json"
ls -a "$DISK/run" > "$WORK/second.ls"
umount "$DISK"
"""


def full_disk_keeps_the_previous_summary():
    # a small tmpfs in a mount namespace of its own, filled after a first run: the second
    # run's writes fail with ENOSPC, it exits 1 naming the file, prints its outcome, and
    # the first run's summary.json is still whole
    if shutil.which("unshare") is None:
        print("SKIPPED full_disk_keeps_the_previous_summary: no unshare(1) on this machine")
        return
    disk = out("disk")
    os.makedirs(disk)
    env = dict(os.environ, DISK=disk, DEXPHASE=DEXPHASE, SCENE=scene("grasp_cube.yaml"), WORK=WORK)
    p = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c", FULL_DISK_SCRIPT], env=env,
                       capture_output=True, text=True, timeout=300)
    if p.returncode == 77 or (p.returncode != 0 and not os.path.exists(os.path.join(WORK, "first.rc"))):
        print("SKIPPED full_disk_keeps_the_previous_summary: cannot mount a tmpfs in a mount namespace here "
              f"(needs CAP_SYS_ADMIN): {p.stderr.strip()}")
        return

    def text(name):
        with open(os.path.join(WORK, name)) as f:
            return f.read()
    expect(text("first.rc").strip() == "1", "the first run (aborted by its duration) wrote its files",
           text("first.out"))
    first = text("first_summary.json")
    expect(json.loads(first)["duration_s"] == 0.02, "the first summary")
    second_out, second_err = text("second.out"), text("second.err")
    shown = f"--- stdout\n{second_out}--- stderr\n{second_err}"
    expect(text("second.rc").strip() == "1", "exit 1 when the files cannot be written", shown)
    expect(re.search(r"^outcome: aborted \(duration_s \(0\.020 s\) reached", second_out, re.M) is not None,
           "the outcome is printed all the same", shown)
    expect(re.search(r"dexphase run: error: " + re.escape(disk) +
                     r"/run/(signals\.csv|events\.jsonl|summary\.json): .*No space left on device", second_err)
           is not None, "the error names the file and the cause", shown)
    expect(text("second_summary.json") == first, "the previous summary.json is intact", shown)
    expect(not any(".tmp-" in n for n in text("second.ls").split()), f"no temporary left: {text('second.ls')}")


def bad_seed_and_duration():
    # refused with the range, never wrapped or ignored, and in a line (no 300-digit limits)
    cases = [
        (["--seed", "-1"], "--seed: expected a whole number from 0 to 18446744073709551615, got `-1`"),
        (["--seed", "1e20"], "--seed: expected a whole number from 0 to 18446744073709551615, got `1e20`"),
        (["--seed", "18446744073709551616"],
         "--seed: expected a whole number from 0 to 18446744073709551615, got `18446744073709551616`"),
        (["--seed", "2.5"], "--seed: expected a whole number from 0 to 18446744073709551615, got `2.5`"),
        (["--duration", "nan"], "--duration: expected a number > 0 and <= 86400 (s), got `nan`"),
        (["--duration", "0"], "--duration: expected a number > 0 and <= 86400 (s), got `0`"),
        (["--duration", "-1"], "--duration: expected a number > 0 and <= 86400 (s), got `-1`"),
        (["--duration", "inf"], "--duration: expected a number > 0 and <= 86400 (s), got `inf`"),
        (["--duration", "1e6"], "--duration: expected a number > 0 and <= 86400 (s), got `1e6`"),
        (["--backend", "dds", "--rate", "0"], "--rate: expected a number > 0 and <= 100000 (Hz), got `0`"),
        (["--backend", "dds", "--safe-hold", "nan"], "--safe-hold: expected a number >= 0 and <= 60 (s), got `nan`"),
    ]
    for extra, message in cases:
        p = run("run", scene("grasp_cube.yaml"), "--out", out("refused"), *extra)
        expect_exit(p, 2)
        expect(message in p.stderr, f"the message: {message}", p)
        expect(all(len(line) < 120 for line in p.stderr.splitlines() if "error" in line),
               "an error line, not hundreds of digits", p)
        expect(not os.path.exists(out("refused")), "nothing written", p)
    # the largest seed is a seed
    folder = out("seed")
    p = run("run", scene("grasp_cube.yaml"), "--out", folder, "--duration", "0.01", "--seed", "18446744073709551615")
    expect_exit(p, 1)
    summary, _, _ = read_outputs(folder)
    expect(summary["seed"] == 18446744073709551615, f"seed {summary['seed']}")


# --- bad input: exit 2 ---------------------------------------------------------------

def backend_can_no_interface():
    # the CAN backend on an interface that does not exist (or a kernel without CAN): the error
    # names the interface, exit 1, nothing written
    p = run("run", scene("grasp_cube.yaml"), "--backend", "can", "--iface", "dexphase_nope0", "--fd",
            "--out", out("can"))
    expect_exit(p, 1)
    expect("dexphase run: error: CAN dexphase_nope0: " in p.stderr, "the error names the interface", p)
    expect(not os.path.exists(out("can")), "writes nothing", p)
    expect("warning: the CAN bus dexphase_nope0 is unauthenticated (no --can-key, no DEXPHASE_CAN_KEY)" in p.stderr,
           "without a key: the warning", p)
    # the hand's key (docs/can-protocol.md, Authentication): checked before the interface
    bad = out("bad.key")
    with open(bad, "w") as f:
        f.write("# not a key\n0011zz\n")
    p = run("run", scene("grasp_cube.yaml"), "--backend", "can", "--iface", "dexphase_nope0", "--fd",
            "--can-key", bad, "--out", out("can"))
    expect_exit(p, 2)
    expect(f"{bad}:2:5: error: can-key: 'z' is not a hex digit; expected one key of 32 or 64 hex digits" in p.stderr,
           "the key file's error names the file, line and column and what is expected", p)
    expect(not os.path.exists(out("can")), "writes nothing", p)
    good = out("good.key")
    with open(good, "w") as f:
        f.write("000102030405060708090a0b0c0d0e0f\n")
    os.chmod(good, 0o644)
    os.environ["DEXPHASE_CAN_KEY"] = good
    try:
        p = run("run", scene("grasp_cube.yaml"), "--backend", "can", "--iface", "dexphase_nope0", "--fd",
                "--out", out("can"))
    finally:
        del os.environ["DEXPHASE_CAN_KEY"]
    expect_exit(p, 1)  # the key is good: on to the interface
    expect("unauthenticated" not in p.stderr, "DEXPHASE_CAN_KEY names the key", p)
    expect(f"warning: the CAN key file {good} is accessible by group or others (mode 0644)" in p.stderr,
           "a key file others can read: the warning", p)
    os.environ["DEXPHASE_CAN_KEY"] = out("no_such.key")
    try:
        p = run("run", scene("grasp_cube.yaml"), "--backend", "can", "--iface", "dexphase_nope0", "--fd",
                "--out", out("can"))
    finally:
        del os.environ["DEXPHASE_CAN_KEY"]
    expect_exit(p, 2)
    expect("no_such.key: error: can-key: cannot read the file (No such file or directory)" in p.stderr and
           "(from DEXPHASE_CAN_KEY)" in p.stderr, "a missing key file named, with where it came from", p)


def backend_can_over_budget():
    # classic CAN at 1 Mbit/s cannot carry the two-finger hand at the task's 1 kHz: refused
    # before any socket opens, with the load, the ceiling and the rates that fit (exit 2)
    p = run("run", scene("grasp_cube.yaml"), "--backend", "can", "--iface", "dexphase_nope0", "--out", out("can"))
    expect_exit(p, 2)
    expect("dexphase run: error: bus load 163.4% of classic CAN at 1 Mbit/s at 1000 Hz" in p.stderr, "the load", p)
    expect("above the 70% ceiling; the highest rate that fits is 423 Hz" in p.stderr, "the ceiling and the fit", p)
    expect("use --rate 400" in p.stderr, "the highest rate the scene's plant can run", p)
    expect(not os.path.exists(out("can")), "writes nothing", p)
    # a rate the scene's physics cannot run
    p = run("run", scene("grasp_cube.yaml"), "--backend", "can", "--rate", "333", "--out", out("can"))
    expect_exit(p, 2)
    expect("--rate 333 Hz: the scene's physics rate (4000 Hz) must be a whole multiple of it" in p.stderr, "why", p)
    # an unknown backend
    p = run("run", scene("grasp_cube.yaml"), "--backend", "serial", "--out", out("can"))
    expect_exit(p, 2)
    expect("serial" in p.stderr and not os.path.exists(out("can")), "refused, nothing written", p)


def bad_scene():
    p = run("run", os.path.join(SOURCE, "tests", "data", "invalid_task.yaml"), "--out", out("bad"))
    expect_exit(p, 2)
    expect(re.search(r"invalid_task\.yaml:34:18: error: task\.phases\.Reach\.exits\.contact: ", p.stderr) is not None,
           "FILE:LINE:COL: error: PATH: message", p)
    expect(not os.path.exists(out("bad")), "writes nothing", p)


def unknown_obstacle():
    p = run("run", scene("obstacles.yaml"), "--out", out("nope"),
            "--set", "task.features=[{name: c, type: link_clearance, finger: left, obstacle: nope}]")
    expect_exit(p, 2)
    expect("error: task.features.c.obstacle: unknown obstacle `nope`; the scene's obstacles are plate_front, "
           "plate_back, post_left, post_right, bar, sweeper, table" in p.stderr, "names the obstacles", p)


def help_run():
    p = run("run", "--help")
    expect_exit(p, 0)
    expect("Usage: dexphase run [OPTIONS] SCENE" in p.stdout, "run's usage", p)
    for opt in ("--set PATH=VALUE", "--seed", "--duration", "--out", "--backend"):
        expect(opt in p.stdout, f"documents {opt}", p)


CASES = {f.__name__: f for f in (
    grasp_cube_success, duration_aborts_with_exit_1, failure_exits_1, default_out_folder,
    clearance_signals_with_geometry, backend_can_no_interface, backend_can_over_budget, bad_scene, unknown_obstacle, help_run,
    run_time_nan_is_a_fault, sigint_stops_cleanly, sigterm_stops_cleanly, experiment_stops_cleanly, reused_out_is_cleared,
    failed_write_names_the_file, full_disk_keeps_the_previous_summary, bad_seed_and_duration,
    signals_h5_holds_what_csv_holds, signals_task_and_none, killed_h5_run_stays_readable)}


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK
    DEXPHASE, SOURCE, WORK = dexphase, source, work


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup))
