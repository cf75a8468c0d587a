#!/usr/bin/env python3
"""HIL sessions over Cyclone DDS between real processes on loopback: `dexphase plant` (the
Bullet world as a real-time plant) and `dexphase run --backend dds` (the controller), as a
user starts them. Every case uses its own DDS domain id, so cases may run in parallel; the
shipped loopback configuration keeps all traffic on this machine.

Usage: hil_dds_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE [DOMAIN]
The cases on the public hand models read them from $DEXPHASE_SHARED_DIR/hands (CMake passes
its cache variable); without that folder they skip (exit 77), printing why.
"""
import bisect
import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..", "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, Skip, expect  # noqa: E402

DEXPHASE = SOURCE = WORK = ""
DOMAIN = 0
STARTED = []  # every process a case started: none outlives the case
# Commit times over DDS against simulation: time-based events fire on the same tick;
# sensor-based ones may move by the bus's one-period command latency and the plant's
# phase against the controller's (the base, in control periods), and by every period
# either side was late: a controller cycle that missed its deadline or a skipped deadline
# leaves the plant on a stale command, a plant cycle late or skipped leaves the world
# behind the controller's clock. The tolerance of a commit is therefore measured by the
# session itself (see commit_tolerance), not fixed: a loaded machine moves commits, never
# the phases and events (checked exactly).
COMMIT_BASE_PERIODS = 2


def scene(name):
    return os.path.join(SOURCE, "scenes", name)


def path(*parts):
    return os.path.join(WORK, *parts)


def start(*args, name):
    return start_program(DEXPHASE, *args, name=name)


def start_program(exe, *args, name):
    out = open(path(name + ".out"), "w")
    err = open(path(name + ".err"), "w")
    p = subprocess.Popen([exe, *args], stdout=out, stderr=err)
    STARTED.append(p)
    print(f"$ {os.path.basename(exe)} {' '.join(args)}  (pid {p.pid})")
    p.log_name = name
    return p


def finish(p, timeout=60):
    try:
        rc = p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        raise Failure(f"{p.log_name} did not end within {timeout} s")
    out = open(path(p.log_name + ".out")).read()
    err = open(path(p.log_name + ".err")).read()
    print(f"  {p.log_name} -> exit {rc}")
    return {"rc": rc, "out": out, "err": err}


# Watchdog timeouts: generous by default (this machine is shared and loaded), longer where
# DEXPHASE_HIL_WATCHDOG_S says so (the tsan preset: the sanitizer's pauses); the cases
# that test a watchdog set their own. Both sides ask for SCHED_FIFO (a warning where it is
# not permitted).
WATCHDOG_S = os.environ.get("DEXPHASE_HIL_WATCHDOG_S", "0.25")


def plant(scene_file, *extra, name="plant"):
    timeout = [] if "--command-timeout" in extra else ["--command-timeout", WATCHDOG_S]
    return start("plant", scene_file, "--transport", "dds", "--domain", str(DOMAIN), "--once", "--realtime",
                 *timeout, "--log", path(name + ".jsonl"), *extra, name=name)


def controller(scene_file, out, *extra, name="run"):
    timeout = [] if "--state-timeout" in extra else ["--state-timeout", WATCHDOG_S]
    return start("run", scene_file, "--backend", "dds", "--domain", str(DOMAIN), "--out", out, "--realtime",
                 *timeout, *extra, name=name)


def read_jsonl(file):
    """Every line must be a complete JSON object (a killed process leaves whole lines)."""
    with open(file) as f:
        text = f.read()
    expect(text == "" or text.endswith("\n"), f"{file} ends with a whole line")
    return [json.loads(line) for line in text.splitlines()]


def read_csv(file):
    with open(file) as f:
        rows = list(csv.reader(f))
    expect(len(rows) >= 2, f"{file} has a header and rows")
    n = len(rows[0])
    expect(all(len(r) == n for r in rows), f"{file}: every row complete")
    return rows


def wait_for_ticks(signals_csv, rows, controller):
    """Wait until the controller's signal log holds `rows` rows (the session is running);
    a controller that ended before fails the case. ctest's timeout bounds the wait."""
    while True:
        if os.path.exists(signals_csv):
            with open(signals_csv) as f:
                if sum(1 for _ in f) > rows:
                    return
        if controller.poll() is not None:
            raise Failure(f"the controller ended before {signals_csv} reached {rows} rows" + _output(finish(controller)))
        time.sleep(0.05)


def wait_for_output(p, text):
    """Wait until process `p` printed `text` on its stdout; ctest's timeout bounds the wait."""
    while text not in open(path(p.log_name + ".out")).read():
        if p.poll() is not None:
            raise Failure(f"{p.log_name} ended before printing {text!r}" + _output(finish(p)))
        time.sleep(0.05)


def _output(r):
    return f"\n--- stdout\n{r['out']}\n--- stderr\n{r['err']}"


def transitions(summary):
    return [(t["from"], t["to"], t["event"], t["t"]) for t in summary["transitions"]]


def keyed(commits):
    """Commits keyed by (the phase left, how many times it was left before): each phase
    belongs to one chain, so equal keyed maps mean every chain took the same phases on the
    same events in the same order. Parallel chains are not ordered against each other by
    position in the list: two commits of different chains on ticks a millisecond apart may
    swap between runs, and the time tolerance below orders any two commits that are further
    apart than their two tolerances together."""
    seen, out = {}, {}
    for c in commits:
        n = seen.get(c[0], 0)
        seen[c[0]] = n + 1
        out[(c[0], n)] = c
    return out


PLANT_TIMING = re.compile(r"cycles (\d+) at ([0-9.]+) us, on time [0-9.]+ % \(missed (\d+), skipped (\d+)\)")


def plant_late_periods(plant_out):
    """The periods the plant was late over its whole run, from its timing table: cycles
    whose work ended after the next deadline plus deadlines skipped (`missed` counts both)."""
    m = PLANT_TIMING.search(plant_out)
    expect(m is not None, "the plant printed its timing table", plant_out)
    return int(m.group(3))


def plant_timing(plant_out):
    """The period and the largest wake latency and cycle's work (s) of the plant's timing table."""
    m = PLANT_TIMING.search(plant_out)
    wake = re.search(r"^wake latency \(vs deadline\)\s+[0-9.]+\s+[0-9.]+\s+([0-9.]+)$", plant_out, re.M)
    compute = re.search(r"^compute\s+[0-9.]+\s+[0-9.]+\s+([0-9.]+)$", plant_out, re.M)
    expect(m is not None and wake is not None and compute is not None, "the plant printed its timing table", plant_out)
    return {"period": float(m.group(2)) * 1e-6, "wake_max": float(wake.group(1)) * 1e-6,
            "compute_max": float(compute.group(1)) * 1e-6}


class Lateness:
    """How many periods the controller was late up to a session time, from its own
    signals.csv: per tick the running count of missed deadlines (`hil.missed_deadlines`),
    plus the deadlines skipped (a tick's `t` more than a period after the previous one;
    a dropped row counts as skipped, which only widens the tolerance)."""

    def __init__(self, run_dir, period_s):
        rows = read_csv(os.path.join(run_dir, "signals.csv"))
        ti, mi = rows[0].index("t"), rows[0].index("hil.missed_deadlines")
        self.t, self.late = [], []
        skipped, prev = 0, None
        for r in rows[1:]:
            t = float(r[ti])
            if prev is not None:
                skipped += max(0, round((t - prev) / period_s) - 1)
            prev = t
            self.t.append(t)
            self.late.append(int(float(r[mi])) + skipped)

    def at(self, t):
        """Periods late up to and including the tick at session time t."""
        i = bisect.bisect_right(self.t, t + 1e-9)
        return self.late[i - 1] if i > 0 else 0


def run_late_periods(metrics, plant_out):
    """The periods counted over the whole run rather than per tick: the plant's late cycles
    (its timing table) and the controller's stale cycles (`hil.stale_cycles`: a tick without
    a fresh frame runs on the previous one, a period old: a frame that came late)."""
    return plant_late_periods(plant_out) + int(metrics["hil.stale_cycles"])


def commit_tolerance(t, period_s, controller, plant_late):
    """The tolerance of a commit at session time t (the later of its two times):
    COMMIT_BASE_PERIODS plus every period the controller was late up to t plus the
    whole-run count `plant_late` (run_late_periods: the plant's late cycles and the
    controller's stale frames, all of them: they are not logged per tick)."""
    return period_s * (COMMIT_BASE_PERIODS + controller.at(t) + plant_late)


def compare_chains(a, b, what, tolerance, *procs):
    """a, b: lists of (phase left, target, event, t) in record order; tolerance(t): the
    allowed commit-time difference of a commit at t. Returns the largest commit-time
    difference."""
    ka, kb = keyed(a), keyed(b)
    expect(sorted(ka) == sorted(kb), f"{what}: the same phases left, as often",
           f"only in simulation: {sorted(set(ka) - set(kb))}; only over the bus: {sorted(set(kb) - set(ka))}", *procs)
    for k in ka:
        expect(ka[k][1:3] == kb[k][1:3], f"{what}: {k[0]} (time {k[1] + 1}) left for the same target on the same event",
               f"simulation {ka[k]}, bus {kb[k]}", *procs)
    worst = 0.0
    for k in sorted(ka, key=lambda k: ka[k][3]):
        diff, tol = abs(ka[k][3] - kb[k][3]), tolerance(max(ka[k][3], kb[k][3]))
        print(f"  {k[0]} -({ka[k][2]})-> {ka[k][1]}: simulation {ka[k][3]:.3f} s, bus {kb[k][3]:.3f} s, "
              f"difference {diff * 1000:.1f} ms, tolerance {tol * 1000:.1f} ms")
        expect(diff <= tol + 1e-9, f"{what}: {k[0]} (time {k[1] + 1}) committed within {tol:.4f} s of the simulation "
               f"(difference {diff:.4f} s)", *procs)
        worst = max(worst, diff)
    print(f"{what}: largest commit-time difference {worst * 1000:.1f} ms")
    return worst


def commits_jsonl(file):
    return [(e["phase"], e["to"], e["event"], e["t"]) for e in read_jsonl(file) if e["kind"] == "commit"]


def shared_hand(relative):
    """A file of the public hand models beside the project ($DEXPHASE_SHARED_DIR/hands);
    the case skips, saying why, when the folder is not there."""
    shared = os.environ.get("DEXPHASE_SHARED_DIR", "")
    if not shared:
        raise Skip("DEXPHASE_SHARED_DIR is not set: no folder of public hand models (ctest sets it from the CMake "
                   "cache variable DEXPHASE_SHARED_DIR)")
    hands = os.path.join(shared, "hands")
    if not os.path.isdir(hands):
        raise Skip(f"the public hand models are not at {hands} (set the CMake cache variable DEXPHASE_SHARED_DIR to "
                   "the folder holding hands/)")
    file = os.path.join(hands, relative)
    expect(os.path.isfile(file), f"{file} is among the public hand models")
    return file


def identical_chains(scene_name, hand_urdf=None):
    """scene_name under scenes/; hand_urdf: a file under the shared hands/ folder that
    replaces the scene's hand.urdf (the same override on all three runs)."""
    def case():
        scene_file = scene(scene_name)
        extra = ["--set", f"hand.urdf={shared_hand(hand_urdf)}"] if hand_urdf else []
        sim = subprocess.run([DEXPHASE, "run", scene_file, *extra, "--out", path("sim")], capture_output=True,
                             text=True, timeout=300)
        print(f"$ dexphase run {scene_file} {' '.join(extra)} --out sim  -> exit {sim.returncode}")
        expect(sim.returncode in (0, 1), "the simulation run ends", sim.stdout + sim.stderr)
        sim_summary = json.load(open(path("sim", "summary.json")))
        # A realtime session on a loaded machine runs late; an event whose confidence
        # hovers at its threshold can then commit later than the late periods alone would
        # move it. A first session that was late and whose commits differ is reported, and
        # a second one runs; the second must match. A session that was never late gets no
        # second chance.
        for attempt in (1, 2):
            suffix = "" if attempt == 1 else "_retry"
            dds = "dds" + suffix
            p = plant(scene_file, *extra, name="plant" + suffix)
            c = controller(scene_file, path(dds), *extra, name="run" + suffix)
            rc = finish(c, timeout=120)
            rp = finish(p)
            dds_summary = json.load(open(path(dds, "summary.json")))
            a, b = transitions(sim_summary), transitions(dds_summary)
            print("simulation:", [(x[0], x[1], x[2], round(x[3], 3)) for x in a])
            print("over DDS:  ", [(x[0], x[1], x[2], round(x[3], 3)) for x in b])
            m = dds_summary["metrics"]
            period = m["timing.period_us"] * 1e-6
            late, plant_late = Lateness(path(dds), period), run_late_periods(m, rp["out"])
            late_total = late.at(float("inf")) + plant_late
            print(f"late periods: controller {late.at(float('inf'))} (missed {m['timing.missed_deadlines']:.0f}, "
                  f"skipped {m['timing.skipped_deadlines']:.0f} of {m['ticks']:.0f} ticks), plant and stale frames "
                  f"{plant_late} (stale {m['hil.stale_cycles']:.0f})")
            tolerance = lambda t: commit_tolerance(t, period, late, plant_late)  # noqa: E731
            try:
                compare_chains(a, b, "summary.json transitions", tolerance, rc, rp)
                # the committed events of events.jsonl, likewise
                compare_chains(commits_jsonl(path("sim", "events.jsonl")), commits_jsonl(path(dds, "events.jsonl")),
                               "events.jsonl commits", tolerance, rc, rp)
                break
            except Failure as f:
                if attempt == 2 or late_total == 0:
                    raise
                print(f"attempt 1 differs from the simulation after the session was {late_total} periods late "
                      f"({str(f).splitlines()[0] if str(f) else 'no detail'}); a second session runs")
        expect(dds_summary["outcome"] == sim_summary["outcome"], "the same outcome", rc)
        expect(rc["rc"] == sim.returncode, "the same exit code as the simulation run", rc)
        expect(dds_summary["backend"] == "dds", "backend dds", rc)
        for k in ("timing.on_time_share", "timing.wake_latency_p99_us", "timing.round_trip_p50_us",
                  "timing.missed_deadlines", "ticks", "wall_time_s"):
            expect(k in m, f"summary.json metrics has {k}", rc)
        expect(m["timing.round_trips"] > 0.5 * m["ticks"], "round trips measured on most ticks", rc)
        expect(m["hil.hand_commands_refused"] == 0, "the plant refused none of the controller's commands", rc)
        expect("commands.saturated_ticks" in m, "summary.json metrics has commands.saturated_ticks", rc)
        read_csv(path(dds, "signals.csv"))
        log = read_jsonl(path(dds, "session.jsonl"))
        expect(log[-1]["kind"] == "end" and log[-1]["end"] == "task_ended", "session.jsonl ends with the task's end", rc)
        expect(rp["rc"] == 0 and "the controller ended the session" in rp["out"], "the plant ends cleanly", rp)
    return case


# Lockstep (docs/hil.md, "Lockstep"): the plant steps once per command, the controller ticks
# on the frame answering its last command; the outputs then equal the simulation run's
# byte for byte, but for the fields that name the backend or the wall clock:
#   signals.csv   the simulation's ground-truth columns `gt_*` (only the simulated world has
#                 them) and the session's wall-clock timing columns `hil.*`
#   events.jsonl  none: the whole file
# Every other column, in the same order, and every row must be the same bytes.
SIM_ONLY_COLUMNS = "gt_"
HIL_ONLY_COLUMNS = "hil."


def masked_signals(file, drop_prefix):
    """signals.csv's header and rows without the columns whose names start with drop_prefix."""
    with open(file, newline="") as f:
        rows = list(csv.reader(f))
    expect(len(rows) >= 2, f"{file} has a header and rows")
    keep = [i for i, c in enumerate(rows[0]) if not c.startswith(drop_prefix)]
    return [[r[i] for i in keep] for r in rows]


def expect_same_outputs(sim_dir, bus_dir, *procs):
    """signals.csv (masked) and events.jsonl of the two runs, byte for byte."""
    a = masked_signals(os.path.join(sim_dir, "signals.csv"), SIM_ONLY_COLUMNS)
    b = masked_signals(os.path.join(bus_dir, "signals.csv"), HIL_ONLY_COLUMNS)
    expect(a[0] == b[0], "signals.csv: the same columns (but gt_* and hil.*), in the same order",
           f"only in simulation: {sorted(set(a[0]) - set(b[0]))}; only over the bus: {sorted(set(b[0]) - set(a[0]))}",
           *procs)
    expect(len(a) == len(b), f"signals.csv: the same number of rows (simulation {len(a) - 1}, bus {len(b) - 1})",
           *procs)
    for k, (x, y) in enumerate(zip(a, b)):
        if x != y:
            cols = [(a[0][i], x[i], y[i]) for i in range(len(x)) if x[i] != y[i]]
            raise Failure(f"signals.csv row {k} (t = {x[0]}) differs: (column, simulation, bus) {cols[:6]}")
    ea = open(os.path.join(sim_dir, "events.jsonl"), "rb").read()
    eb = open(os.path.join(bus_dir, "events.jsonl"), "rb").read()
    expect(len(ea) > 0, "the simulation logged events")
    expect(ea == eb, "events.jsonl: the same bytes",
           "\n".join(f"{x}  |  {y}" for x, y in zip(ea.decode().splitlines(), eb.decode().splitlines()) if x != y),
           *procs)
    print(f"signals.csv: {len(a) - 1} rows x {len(a[0])} columns the same bytes; events.jsonl: {len(ea)} bytes the same")


def expect_same_truth(sim_dir, truth_csv, *procs):
    """The plant's ground truth (`dexphase plant --truth`): its `t` the simulation's tick
    times and its gt_* columns the simulation's, byte for byte, row for row."""
    with open(os.path.join(sim_dir, "signals.csv"), newline="") as f:
        sim = list(csv.reader(f))
    with open(truth_csv, newline="") as f:
        truth = list(csv.reader(f))
    expect(len(truth) >= 2, f"{truth_csv} has a header and rows", *procs)
    idx = [sim[0].index(c) if c in sim[0] else -1 for c in truth[0]]
    expect(truth[0][0] == "t" and all(i >= 0 for i in idx),
           "plant_truth.csv: t and the simulation's gt_* columns",
           f"not in the simulation: {[c for c, i in zip(truth[0], idx) if i < 0]}", *procs)
    expect(sorted(truth[0][1:]) == sorted(c for c in sim[0] if c.startswith(SIM_ONLY_COLUMNS)),
           "plant_truth.csv: every gt_* column of the simulation", *procs)
    expect(len(truth) == len(sim), f"plant_truth.csv: a row per tick (simulation {len(sim) - 1}, plant "
           f"{len(truth) - 1})", *procs)
    for k in range(1, len(truth)):
        want = [sim[k][i] for i in idx]
        if truth[k] != want:
            cols = [(truth[0][j], want[j], truth[k][j]) for j in range(len(want)) if want[j] != truth[k][j]]
            raise Failure(f"plant_truth.csv row {k} (t = {truth[k][0]}) differs: (column, simulation, plant) "
                          f"{cols[:6]}")
    print(f"plant_truth.csv: {len(truth) - 1} rows x {len(truth[0])} columns the simulation's bytes")


def lockstep_chains(scene_name, hand_urdf=None, sets=(), anchored=0):
    """`dexphase plant --lockstep` and `dexphase run --lockstep` over DDS against
    `dexphase run SCENE`: the same outputs, byte for byte (but the masked fields), the same
    exit code and summary transitions (times included), and the plant's ground truth the
    simulation's gt_* columns. `sets`: PATH=VALUE overrides of all three runs; `anchored`:
    how many phase-relative parts (`at`) the scene has, each of which must start."""
    def case():
        scene_file = scene(scene_name)
        extra = ["--set", f"hand.urdf={shared_hand(hand_urdf)}"] if hand_urdf else []
        for kv in sets:
            extra += ["--set", kv]
        sim = subprocess.run([DEXPHASE, "run", scene_file, *extra, "--out", path("sim")], capture_output=True,
                             text=True, timeout=300)
        print(f"$ dexphase run {scene_file} {' '.join(extra)} --out sim  -> exit {sim.returncode}")
        expect(sim.returncode in (0, 1), "the simulation run ends", sim.stdout + sim.stderr)
        # the watchdogs as for the real-time cases; lockstep's own timeout at its default
        p = plant(scene_file, "--lockstep", "--truth", path("plant_truth.csv"), *extra)
        c = controller(scene_file, path("dds"), "--lockstep", *extra)
        rc = finish(c, timeout=150)
        rp = finish(p)
        expect(rc["rc"] == sim.returncode, f"the simulation's exit code ({sim.returncode}, got {rc['rc']})", rc, rp)
        s = json.load(open(path("dds", "summary.json")))
        m = s["metrics"]
        expect(m["hil.lockstep"] == 1 and m["hil.lockstep_unanswered"] == 0,
               "in lockstep, every frame the controller read answered its command", rc)
        expect(m["timing.missed_deadlines"] == 0 and m["timing.skipped_deadlines"] == 0,
               "no deadline missed or skipped in lockstep", rc)
        want = transitions(json.load(open(path("sim", "summary.json"))))
        expect(transitions(s) == want, "summary.json: the simulation's transitions, times included",
               f"simulation {want}\nbus {transitions(s)}", rc)
        expect_same_outputs(path("sim"), path("dds"), rc, rp)
        expect(rp["rc"] == 0 and "the controller ended the session" in rp["out"], "the plant ends cleanly", rp)
        expect_same_truth(path("sim"), path("plant_truth.csv"), rc, rp)
        if anchored:
            # the phase-relative parts started, at the simulation's anchor ticks
            ts = json.load(open(path("sim", "summary.json"))).get("triggers", [])
            expect(len(ts) == anchored and all(t["started"] for t in ts),
                   f"the simulation started its {anchored} phase-relative part(s)", json.dumps(ts))
            expect(s.get("triggers") == ts, "summary.json: the simulation's triggers", json.dumps(s.get("triggers")))
    return case


def lockstep_lost_answer():
    # the plant stopped (SIGSTOP) in the middle of a lockstep session: the controller does
    # not wait forever; after --lockstep-timeout its safe phase names the unanswered command
    scene_file = scene("grasp_cube.yaml")
    p = plant(scene_file, "--lockstep", "--command-timeout", "30")
    # a lockstep timeout shorter than the DDS liveliness lease (0.25 s): it, not the lease, ends it
    c = controller(scene_file, path("dds"), "--lockstep", "--lockstep-timeout", "0.1", "--state-timeout", "30",
                   "--safe-hold", "0.05")
    wait_for_ticks(path("dds", "signals.csv"), 300, c)
    p.send_signal(signal.SIGSTOP)
    try:
        rc = finish(c, timeout=60)
    finally:
        p.send_signal(signal.SIGCONT)
    p.send_signal(signal.SIGINT)
    finish(p)
    expect(rc["rc"] == 1, f"the session is aborted (exit 1, got {rc['rc']})", rc)
    s = json.load(open(path("dds", "summary.json")))
    reason = s["session_reason"]
    lockstep = re.fullmatch(r"lockstep: no sensor frame answering command (\d+) within the lockstep timeout "
                            r"\(0\.100 s\): a lost sample or a stalled hand", reason)
    expect(lockstep is not None, f"the safe phase names the lockstep timeout (got {reason!r})", rc)
    expect(int(lockstep.group(1)) >= 300, f"and the command that went unanswered ({lockstep.group(1)})", rc)
    expect(s["session_end"] == "state_stale", f"the state watchdog's ending (got {s['session_end']})", rc)
    ev = read_jsonl(path("dds", "events.jsonl"))
    expect([e["reason"] for e in ev if e["kind"] == "safe_phase"] == [reason], "through the safe phase", rc)


def handshake_mismatch():
    # a plant built for a different hand: same joint names, one joint limit changed
    urdf = open(scene("hands/two_finger.urdf")).read()
    changed, n = re.subn(r'upper="([0-9.]+)"', lambda m: f'upper="{float(m.group(1)) + 0.1}"', urdf, count=1)
    expect(n == 1, "the test's URDF edit applies")
    other = path("other_hand.urdf")
    open(other, "w").write(changed)
    p = plant(scene("grasp_cube.yaml"), "--set", f"hand.urdf={other}", "--max-duration", "8")
    c = controller(scene("grasp_cube.yaml"), path("dds"), "--handshake-timeout", "5")
    rc = finish(c)
    p.send_signal(signal.SIGINT)
    rp = finish(p)
    expect(rc["rc"] == 2, "the controller refuses with exit 2", rc)
    expect("hand model hash differs" in rc["err"], "names what differs", rc)
    expect(re.search(r'controller "controller grasp_cube \(pid \d+\)" has [0-9a-f]+', rc["err"]) is not None,
           "names the controller side and its hash", rc)
    expect(re.search(r'plant "plant grasp_cube \(pid \d+\)" has [0-9a-f]+', rc["err"]) is not None,
           "names the plant side and its hash", rc)
    # the plant never activates; it refuses too when the controller's hello reached it before
    # the controller gave up (the two ends race for who sees the other's hello first)
    expect(" 0 session(s)" in rp["out"], "the plant never starts a session", rp)
    plog = read_jsonl(path("plant.jsonl"))
    if "refused" in rp["err"]:
        expect("hand model hash differs" in rp["err"], "the plant's refusal names what differs", rp)
        expect(any(e["kind"] == "refused" and "hand model hash differs" in e["text"] for e in plog),
               "the plant's log records the refusal", rp)
    expect(not any(e.get("state") == "active" for e in plog), "the plant never activated", rp)
    clog = read_jsonl(path("dds", "session.jsonl"))
    expect(clog[-1]["kind"] == "end" and clog[-1]["end"] == "refused", "the controller's log records the refusal", rc)
    expect(not os.path.exists(path("dds", "summary.json")), "no summary for a refused session", rc)


def plant_killed():
    p = plant(scene("grasp_cube.yaml"))
    c = controller(scene("grasp_cube.yaml"), path("dds"), "--state-timeout", "0.1")
    wait_for_ticks(path("dds", "signals.csv"), 300, c)
    p.send_signal(signal.SIGKILL)
    killed_at = time.time()
    rc = finish(c)
    finish(p)
    expect(rc["rc"] == 1, "the run ends aborted (exit 1)", rc)
    s = json.load(open(path("dds", "summary.json")))
    expect(s["outcome"] == "aborted", "outcome aborted", rc)
    expect(s["reason"].startswith("watchdog:"), f"the reason names the watchdog: {s['reason']}", rc)
    m = s["metrics"]
    latency = m["hil.safe_phase_latency_s"]
    # The watchdog fires on the first tick whose wake-up is past the timeout from the wake-up
    # of the tick that read the last fresh frame; the latency counts from that frame's
    # arrival. So, by what the session measured: not before the timeout less a cycle's work
    # (the frame may arrive while its tick waits for it), and after it by at most a period
    # and a wake latency (the frame arrived at most that long before its tick woke) plus a
    # period, a wake latency and a cycle's work (the firing tick's wake-up after the last
    # tick inside the timeout), and a spare period for the rounding
    period = m["timing.period_us"] * 1e-6
    wake, compute = m["timing.wake_latency_max_us"] * 1e-6, m["timing.compute_max_us"] * 1e-6
    low, high = 0.1 - compute - 1e-6, 0.1 + 3 * period + 2 * wake + compute
    print(f"safe phase {latency * 1000:.1f} ms after the last fresh frame (state timeout 100 ms, measured bounds "
          f"{low * 1000:.1f}..{high * 1000:.1f} ms)")
    expect(low <= latency <= high, f"safe phase at the state timeout, within the measured scheduling ({latency:.4f} s, "
           f"bounds {low:.4f}..{high:.4f} s)", rc)
    ev = read_jsonl(path("dds", "events.jsonl"))
    safe = [e for e in ev if e["kind"] == "safe_phase"]
    expect(len(safe) == 1 and safe[0]["phase"] == "Relax" and safe[0]["reason"].startswith("watchdog:"),
           "events.jsonl: the safe phase Relax and why", rc)
    log = read_jsonl(path("dds", "session.jsonl"))
    expect(any(e["kind"] == "watchdog" for e in log), "session.jsonl records the watchdog", rc)
    expect(log[-1]["kind"] == "end" and log[-1]["end"] in ("state_stale", "peer_lost"), "and the ending", rc)
    rows = read_csv(path("dds", "signals.csv"))
    phase = rows[0].index("phase")
    expect(rows[-1][phase] == str(s["phases"].index("Relax")), "signals.csv ends in the safe phase", rc)
    print(f"controller ended {time.time() - killed_at:.2f} s after the kill")


def controller_killed():
    p = plant(scene("grasp_cube.yaml"), "--command-timeout", "0.1", "--fallback-hold", "0.3")
    c = controller(scene("grasp_cube.yaml"), path("dds"))
    wait_for_ticks(path("dds", "signals.csv"), 300, c)
    c.send_signal(signal.SIGKILL)
    rp = finish(p, timeout=20)
    finish(c)
    expect(rp["rc"] == 1, "the plant's watchdog ends its session (exit 1)", rp)
    log = read_jsonl(path("plant.jsonl"))
    wd = [e for e in log if e["kind"] == "watchdog"]
    expect(len(wd) == 1 and "no command" in wd[0]["reason"] or len(wd) == 1 and "liveliness" in wd[0]["reason"],
           "the plant's log records its watchdog and why", rp)
    # the DDS deadline counts from the last command's arrival, the session's watchdog from the
    # cycle that took it: either may fire first, apart by at most the time from an arrival
    # to the next cycle (a period and a wake latency); the firing cycle wakes at most a
    # period, a wake latency and a cycle's work after the last one inside the timeout. The
    # plant's own timing table gives those figures.
    t = plant_timing(rp["out"])
    slack = t["period"] + t["wake_max"]
    low, high = 0.1 - slack, 0.1 + slack + t["compute_max"] + t["period"]
    print(f"plant watchdog after {wd[0]['age_s'] * 1000:.1f} ms without a command (timeout 100 ms, "
          f"measured bounds {low * 1000:.1f}..{high * 1000:.1f} ms)")
    expect(low <= wd[0]["age_s"] <= high, "within the command timeout plus the plant's measured scheduling", rp)
    expect(any(e.get("state") == "stopping" and e.get("reason") == "holding position" for e in log),
           "the hand holds its position", rp)
    expect(log[-1]["kind"] == "end" and log[-1]["end"] == "watchdog", "the plant's log ends with the reason", rp)
    # the killed controller's logs are readable up to the last flush
    clog = read_jsonl(path("dds", "session.jsonl"))
    expect(any(e["kind"] == "session" and e["state"] == "active" for e in clog), "the killed session's log", rp)
    rows = read_csv(path("dds", "signals.csv"))
    expect(len(rows) > 300, "the killed session's signals up to the last flush", rp)


def sigint():
    p = plant(scene("grasp_cube.yaml"))
    c = controller(scene("grasp_cube.yaml"), path("dds"))
    wait_for_ticks(path("dds", "signals.csv"), 400, c)
    c.send_signal(signal.SIGINT)
    rc = finish(c)
    rp = finish(p)
    expect(rc["rc"] == 130, "an operator stop is an interruption (exit 130)", rc)
    expect("outcome: interrupted (operator_stop: operator stop (SIGINT))" in rc["out"], "the outcome line", rc)
    s = json.load(open(path("dds", "summary.json")))
    expect(s["outcome"] == "interrupted" and s["reason"] == "operator stop (SIGINT)",
           "summary: interrupted, operator stop", rc)
    expect(s["session_end"] == "operator_stop", "session_end", rc)
    ev = read_jsonl(path("dds", "events.jsonl"))
    expect([e["phase"] for e in ev if e["kind"] == "safe_phase"] == ["Relax"], "through the safe phase", rc)
    log = read_jsonl(path("dds", "session.jsonl"))
    expect(log[-1]["kind"] == "end" and log[-1]["end"] == "operator_stop", "session.jsonl ends with why", rc)
    expect(rp["rc"] == 0 and "the controller ended the session" in rp["out"], "the plant sees a clean end", rp)
    plog = read_jsonl(path("plant.jsonl"))
    expect(not any(e["kind"] == "watchdog" for e in plog), "no watchdog on the plant: a clean stop", rp)


def monitor():
    # `dexphase monitor` started first, then a session stopped by the operator halfway: the
    # monitor hears every record of events.jsonl, in order, the safe phase with its reason,
    # and the session's activation, acceptance and stop; --once ends it with the session
    m = start("monitor", "--domain", str(DOMAIN), "--out", path("monitor.jsonl"), "--once", "--idle-timeout", "60",
              name="monitor")
    # the session starts only once the monitor listens (else it would miss the first
    # records); ctest's timeout bounds the wait
    while "watching" not in open(path("monitor.out")).read():
        if m.poll() is not None:
            raise Failure("the monitor ended before it started watching" + _output(finish(m)))
        time.sleep(0.05)
    p = plant(scene("acquire_lift_replace.yaml"))
    c = controller(scene("acquire_lift_replace.yaml"), path("dds"))
    wait_for_ticks(path("dds", "signals.csv"), 2000, c)  # in Lift
    c.send_signal(signal.SIGINT)
    rc = finish(c)
    finish(p)
    rm = finish(m)
    expect(rm["rc"] == 0 and "ended" in rm["out"], "the monitor ends with the session (--once)", rm)
    heard = read_jsonl(path("monitor.jsonl"))
    records = [e for e in heard if e["kind"] != "session"]
    logged = read_jsonl(path("dds", "events.jsonl"))
    keys = ("kind", "t", "event", "phase", "to", "reason", "outcome", "constraint")
    a = [tuple(e.get(k) for k in keys) for e in logged]
    b = [tuple(e.get(k) for k in keys) for e in records]
    print(f"events.jsonl: {len(a)} records; the monitor heard {len(b)}")
    expect(len(a) >= 10, "the session produced records to compare", rc)
    expect(a == b, "the monitor heard every record of events.jsonl, in order",
           "\n".join(f"{x}  |  {y}" for x, y in zip(a + [None] * len(b), b + [None] * len(a)) if x != y), rm)
    safe = [e for e in records if e["kind"] == "safe_phase"]
    expect(len(safe) == 1 and safe[0]["reason"] == "operator stop (SIGINT)" and safe[0]["phase"] == "Relax",
           "the safe phase with its reason", rm)
    expect(len({e["session_id"] for e in records}) == 1, "one session id on every record", rm)
    sessions = [(e["message"], e["from"]) for e in heard if e["kind"] == "session"]
    # DDS keeps each writer's samples in order, not samples of different writers: the plant's
    # accept may reach the monitor before the controller's activate that caused it
    expect(sorted(sessions) == sorted([("activate", "controller"), ("accept", "plant"), ("stop", "controller")]),
           f"the session's activation, acceptance and stop, each once (heard {sessions})", rm)
    expect([m for m, f in sessions if f == "controller"] == ["activate", "stop"],
           f"the controller's messages in the order it sent them (heard {sessions})", rm)
    expect(sessions[-1] == ("stop", "controller"), f"the stop last (heard {sessions})", rm)
    expect("-(contact_left" in rm["out"] and "safe phase  Relax: operator stop (SIGINT)" in rm["out"],
           "printed as it happened", rm)


RECORD_KEYS = ("kind", "t", "event", "phase", "to", "reason", "outcome", "constraint")


def records_of(file):
    """The records of an events.jsonl or a monitor's --out file as comparable tuples
    (the monitor's session lines left out)."""
    # a commit into an outcome is "to": "outcome:NAME" in both (docs/hil.md, "Watching a session")
    return [tuple(e.get(k) for k in RECORD_KEYS) for e in read_jsonl(file) if e["kind"] != "session"]


def record_diff(a, b):
    return "\n".join(f"{x}  |  {y}" for x, y in zip(a + [None] * len(b), b + [None] * len(a)) if x != y)


def wait_for_records(session_jsonl, kind, count, controller):
    """Wait until the controller's session log holds `count` records of `kind` (flushed at
    least every 0.25 s); a controller that ended before fails the case."""
    while True:
        if os.path.exists(session_jsonl):
            with open(session_jsonl) as f:
                n = sum(1 for line in f if line.startswith('{"kind":"' + kind + '"'))
            if n >= count:
                return
        if controller.poll() is not None:
            raise Failure(f"the controller ended before {count} {kind} records" + _output(finish(controller)))
        time.sleep(0.02)


def printed_end(out, records):
    """Whether a monitor's terminal output, before its `ended` line, holds the session's last
    commit and its task end as `dexphase run` prints them (records: records_of's tuples)."""
    lines = out.splitlines()
    ended = [i for i, line in enumerate(lines) if line.startswith("monitor: session") and line.endswith("ended")]
    commits = [x for x in records if x[0] == "commit"]
    ends = [x for x in records if x[0] == "task_end"]
    if not ended or not commits or not ends:
        return False
    before = lines[:ended[0]]
    c, e = commits[-1], ends[-1]  # (kind, t, event, phase, to, ...)
    commit_line = any(f"  {c[3]} -({c[2]} " in line and line.endswith(f")-> {c[4]}") for line in before)
    end_line = any(line.endswith(f"  end  {e[3]}: {e[6]}") for line in before)
    return commit_line and end_line


def late_monitor():
    # `dexphase monitor --once` started after the session's first commits: the records
    # written before it joined come from the events writer's history (transient-local), so
    # it hears every record of events.jsonl, in order, the session's activation (stored) and
    # its stop, and prints the final commit and the task's end before it exits
    p = plant(scene("acquire_lift_replace.yaml"))
    c = controller(scene("acquire_lift_replace.yaml"), path("dds"))
    wait_for_records(path("dds", "session.jsonl"), "commit", 3, c)
    m = start("monitor", "--domain", str(DOMAIN), "--out", path("monitor.jsonl"), "--once", "--idle-timeout", "60",
              name="monitor")
    with open(path("dds", "session.jsonl")) as f:  # the commits logged by the time it started
        early = sum(1 for line in f if line.startswith('{"kind":"commit"'))
    rc = finish(c, timeout=120)
    finish(p)
    rm = finish(m)
    expect(rc["rc"] == 0, "the session succeeds", rc)
    expect(rm["rc"] == 0 and "ended" in rm["out"], "the monitor ends with the session (--once)", rm)
    a, b = records_of(path("dds", "events.jsonl")), records_of(path("monitor.jsonl"))
    print(f"events.jsonl: {len(a)} records; the monitor, started after {early} commits were logged, heard {len(b)}")
    expect(len(a) >= 10, "the session produced records to compare", rc)
    expect(a == b, "the late monitor heard every record of events.jsonl, in order", record_diff(a, b), rm)
    sessions = [(e["message"], e["from"]) for e in read_jsonl(path("monitor.jsonl")) if e["kind"] == "session"]
    expect([x for x in sessions if x[1] == "controller"] == [("activate", "controller"), ("stop", "controller")],
           f"the controller's stored activation and its stop (heard {sessions})", rm)
    expect(printed_end(rm["out"], a), "the final commit and the task's end printed before the monitor ended", rm)


def monitor_once_sessions():
    # N sessions after each other against one plant; for each a `dexphase monitor --once`,
    # started before the controller or up to 0.4 s after it: every monitor prints the last
    # commit and the task's end and hears every record of its session's events.jsonl (the
    # stop waits for the records' acknowledgement; the monitor drains after the stop)
    n = 10
    scene_file = scene("grasp_cube.yaml")
    p = start("plant", scene_file, "--transport", "dds", "--domain", str(DOMAIN), "--command-timeout", WATCHDOG_S,
              "--max-duration", "400", "--log", path("plant.jsonl"), name="plant")
    wait_for_output(p, "serving hand")
    failures = []
    for k in range(n):
        delay = 0.1 * (k % 5)  # 0: the monitor is there first
        m = None
        if k % 5 == 0:
            m = start("monitor", "--domain", str(DOMAIN), "--out", path(f"monitor{k}.jsonl"), "--once",
                      "--idle-timeout", "60", name=f"monitor{k}")
            wait_for_output(m, "watching")
        c = start("run", scene_file, "--backend", "dds", "--domain", str(DOMAIN), "--state-timeout", WATCHDOG_S,
                  "--out", path(f"dds{k}"), name=f"run{k}")
        if m is None:
            time.sleep(delay)
            m = start("monitor", "--domain", str(DOMAIN), "--out", path(f"monitor{k}.jsonl"), "--once",
                      "--idle-timeout", "60", name=f"monitor{k}")
        rc = finish(c, timeout=120)
        rm = finish(m)
        expect(rc["rc"] == 0, f"session {k} succeeds", rc)
        a, b = records_of(path(f"dds{k}", "events.jsonl")), records_of(path(f"monitor{k}.jsonl"))
        printed = rm["rc"] == 0 and printed_end(rm["out"], a)
        print(f"session {k} (monitor {'first' if k % 5 == 0 else f'{delay:.1f} s late'}): events.jsonl "
              f"{len(a)} records, the monitor {len(b)}; last commit and task end printed: {printed}")
        if a != b or not printed or not a or a[-1][0] != "task_end":
            failures.append((k, record_diff(a, b), rm["out"][-600:]))
    p.send_signal(signal.SIGINT)
    finish(p, timeout=30)
    print(f"{n - len(failures)} of {n} monitors heard every record, the last commit and the task's end")
    expect(not failures, f"every monitor heard its session whole ({len(failures)} of {n} did not)",
           "\n\n".join(f"session {k}:\n{d}\n--- monitor\n{o}" for k, d, o in failures))


EVENT_KINDS = ["commit", "alert", "startup_end", "violation", "budget_spent", "safe_phase", "task_end", "alert_cancel"]


def expect_listener_heard(heard, run_dir, who, from_start=True):
    """A listener program's lines (ros2_listener, fastdds_listener: one JSON object per
    sample) against the session of `run_dir`: every record of its events.jsonl in order, the
    session's activate, accept and stop, both sides' Hellos naming the same joints and hand,
    the hand's states of the session, the first the scene's initial state when the listener
    was there `from_start`."""
    logged = read_jsonl(os.path.join(run_dir, "events.jsonl"))
    want = [(e["kind"], e["t"], e.get("event"), e.get("phase"), e.get("to", e.get("outcome"))) for e in logged]
    got = [(EVENT_KINDS[h["kind"]], h["t_ns"] * 1e-9, h["event"] or None, h["phase"] or None, h["to"] or None)
           for h in heard if h["topic"] == "events"]
    same = len(want) == len(got) and all(w[0] == g[0] and abs(w[1] - g[1]) < 1e-6 and w[2:] == g[2:]
                                         for w, g in zip(want, got))
    print(f"events.jsonl: {len(want)} records; {who} heard {len(got)}")
    expect(len(want) >= 3 and same, f"{who} heard every record of events.jsonl, in order",
           "\n".join(f"{w}  |  {g}" for w, g in zip(want + [None] * len(got), got + [None] * len(want)) if w != g))
    sid = {h["session_id"] for h in heard if h["topic"] == "events"}
    expect(len(sid) == 1, f"one session id on the records ({sid})")
    sid = sid.pop()
    sessions = sorted((h["kind"], h["from_role"]) for h in heard if h["topic"] == "session" and h["session_id"] == sid)
    expect(sessions == [(0, 0), (1, 1), (3, 0)], f"activate, accept and stop of the session (heard {sessions})")
    hellos = {h["role"]: h for h in heard if h["topic"] == "hello"}
    expect(set(hellos) == {0, 1}, f"both sides' Hellos ({sorted(hellos)})")
    names = hellos[1]["joint_names"]
    expect(len(names) >= 2 and hellos[0]["joint_names"] == names and hellos[0]["hash"] == hellos[1]["hash"],
           f"the Hellos name the same joints and hand ({hellos[0]['joint_names']} / {names})")
    states = [h for h in heard if h["topic"] == "hand_state"]
    active = [h for h in states if h["session_id"] == sid and h["state"] == 1]
    expect(len(active) > 100, f"the hand's states of the session ({len(active)} active of {len(states)})")
    expect(all(h["dof"] == len(names) and len(h["q"]) == len(names) for h in states), "every state has the joints")
    if from_start:
        q0 = [float(x) for x in first_q(run_dir)]
        expect(all(abs(a - b) < 1e-6 for a, b in zip(states[0]["q"], q0)) and len(q0) == len(states[0]["q"]),
               f"the first state heard is the scene's initial state ({states[0]['q']} against {q0})")
    return states


def ros2_naming():
    # a session under ROS 2 naming (`plant --naming ros2 --namespace NS`, the controller by
    # the scene's keys `dds.naming`, `dds.namespace`), read by a plain Cyclone program that
    # knows only ROS 2's names: topics rt/NS/..., the types of ros2/dexphase_msgs/msg/*.msg
    # as ROS 2 maps them (dexphase_msgs::msg::dds_::NAME_, keyless), ROS 2's QoS profiles.
    # It hears the Hellos, the session messages, the hand's states and every event record;
    # `dexphase monitor --naming ros2` hears the session too, one with dexphase's own naming
    # nothing of it.
    listener_exe = os.environ.get("DEXPHASE_ROS2_LISTENER", "")
    expect(os.path.exists(listener_exe), f"the ROS 2 listener program is built ({listener_exe!r})")
    ns = "lab/hand1"
    config = os.path.join(SOURCE, "bridge", "dds", "cyclonedds-loopback.xml")
    lout = open(path("listener.out"), "w")
    listener = subprocess.Popen([listener_exe, config, str(DOMAIN), ns, "90"], stdout=lout,
                                stderr=open(path("listener.err"), "w"))
    STARTED.append(listener)
    while "listening" not in open(path("listener.out")).read():
        expect(listener.poll() is None, "the listener started", open(path("listener.err")).read())
        time.sleep(0.05)
    rosmon = start("monitor", "--domain", str(DOMAIN), "--naming", "ros2", "--namespace", ns, "--once", "--out",
                   path("monitor.jsonl"), "--idle-timeout", "60", name="monitor")
    wait_for_output(rosmon, "watching")
    other = start("monitor", "--domain", str(DOMAIN), "--idle-timeout", "8", name="dexphase_monitor")
    scene_file = scene("grasp_cube.yaml")
    p = plant(scene_file, "--naming", "ros2", "--namespace", ns)
    c = controller(scene_file, path("dds"), "--set", "dds.naming=ros2", "--set", f"dds.namespace={ns}")
    rc = finish(c, timeout=120)
    rp = finish(p)
    rm = finish(rosmon)
    ro = finish(other)
    try:
        lrc = listener.wait(timeout=30)
    except subprocess.TimeoutExpired:
        raise Failure("the listener did not end after the session's stop")
    lout.close()
    heard = [json.loads(line) for line in open(path("listener.out"))]
    print(f"the listener: exit {lrc}, " + ", ".join(
        f"{n} {t}" for t in ("hello", "session", "events", "hand_state")
        for n in [sum(1 for h in heard if h["topic"] == t)]))
    expect(rc["rc"] == 0, "the session under ROS 2 naming succeeds", rc)
    expect("rt/lab/hand1/* (ROS 2 naming)" in rp["out"], "the plant says where its topics are", rp)
    expect(lrc == 0, "the listener heard the controller's stop", open(path("listener.err")).read())

    expect_listener_heard(heard, path("dds"), "the ROS 2 listener")

    expect(rm["rc"] == 0 and "ended" in rm["out"], "the ROS 2-named monitor ends with the session", rm)
    a, b = records_of(path("dds", "events.jsonl")), records_of(path("monitor.jsonl"))
    expect(a == b, "the ROS 2-named monitor heard every record", record_diff(a, b), rm)
    expect(ro["rc"] == 1 and "nothing heard" in ro["err"], "a monitor of dexphase's own naming heard nothing", ro)


def naming_errors():
    # a wrong naming or namespace is refused before any DDS entity, naming where it came from
    cases = [
        (["monitor", "--naming", "ros2", "--namespace", "1lab"], '--namespace "1lab": token "1lab" starts with a digit'),
        (["monitor", "--naming", "ros2", "--namespace", "lab//hand"], 'holds an empty token'),
        (["monitor", "--naming", "ros2", "--namespace", "lab-1"], "holds '-'"),
        (["monitor", "--naming", "ros3"], "--naming"),
        (["plant", scene("grasp_cube.yaml"), "--transport", "dds", "--domain", str(DOMAIN), "--set", "dds.naming=ros3"],
         'dds.naming: expected dexphase or ros2, got "ros3"'),
        (["run", scene("grasp_cube.yaml"), "--backend", "dds", "--domain", str(DOMAIN), "--set", "dds.naming=ros2",
          "--set", "dds.namespace=a__b"], 'dds.namespace: "a__b": holds "__"'),
    ]
    for args, text in cases:
        r = subprocess.run([DEXPHASE, *args], capture_output=True, text=True, timeout=60)
        print(f"$ dexphase {' '.join(args)}\n  -> exit {r.returncode}: {r.stderr.strip()[:200]}")
        expect(r.returncode == 2 and text in r.stderr, f"exit 2 naming {text!r}", r.stdout + r.stderr)


def first_q(run_dir):
    """The joint positions of the first row of a run's signals.csv (the initial state)."""
    rows = read_csv(os.path.join(run_dir, "signals.csv"))
    cols = [i for i, c in enumerate(rows[0]) if c.startswith("q.")]
    expect(len(cols) > 0, f"{run_dir}/signals.csv has q.* columns")
    return [rows[1][i] for i in cols]


def plant_restarts_world():
    # one plant (no --once), two controllers after each other: each session starts from the
    # scene's initial state (the first frame equals the simulation's), and both give the
    # simulation's phase sequence; without the restart the second controller would find the
    # hand where the first left it
    scene_file = scene("grasp_cube.yaml")
    sim = subprocess.run([DEXPHASE, "run", scene_file, "--out", path("sim")], capture_output=True, text=True,
                         timeout=300)
    expect(sim.returncode == 0, "the simulation run succeeds", sim.stdout + sim.stderr)
    p = start("plant", scene_file, "--transport", "dds", "--domain", str(DOMAIN), "--command-timeout", WATCHDOG_S,
              "--max-duration", "90", "--log", path("plant.jsonl"), name="plant")
    want = transitions(json.load(open(path("sim", "summary.json"))))
    q0 = first_q(path("sim"))
    for k in (1, 2):
        c = start("run", scene_file, "--backend", "dds", "--domain", str(DOMAIN), "--state-timeout", WATCHDOG_S,
                  "--out", path(f"dds{k}"), name=f"run{k}")
        rc = finish(c, timeout=120)
        got = transitions(json.load(open(path(f"dds{k}", "summary.json"))))
        print(f"session {k}:", [(x[0], x[1], x[2], round(x[3], 3)) for x in got])
        expect(rc["rc"] == 0, f"session {k} succeeds", rc)
        expect([x[:3] for x in got] == [x[:3] for x in want], f"session {k}: the simulation's phase sequence", rc)
        expect(first_q(path(f"dds{k}")) == q0, f"session {k} starts from the scene's initial state "
               f"({first_q(path(f'dds{k}'))} against {q0})", rc)
    p.send_signal(signal.SIGINT)
    rp = finish(p, timeout=30)
    expect(rp["rc"] == 0 and "2 session(s)" in rp["out"] and "world restarted 1 time(s)" in rp["out"],
           "the plant served two sessions and restarted its world once", rp)
    log = read_jsonl(path("plant.jsonl"))
    expect(log[-1]["kind"] == "end" and log[-1]["restarts"] == 1, "the plant's log counts the restart", rp)


def sim_phases(scene_file, *extra):
    sim = subprocess.run([DEXPHASE, "run", scene_file, "--out", path("sim"), *extra], capture_output=True, text=True,
                         timeout=300)
    expect(sim.returncode == 0, "the simulation run succeeds", sim.stdout + sim.stderr)
    return [x[:3] for x in transitions(json.load(open(path("sim", "summary.json"))))]


def second_controller():
    # one owner per session: a second `dexphase run` on the domain, started while a session
    # runs, is refused naming the owner (its name, pid and session id) and exits 2; the
    # running session is not disturbed (the simulation's phase sequence, success) and the
    # plant served one session
    scene_file = scene("grasp_cube.yaml")
    want = sim_phases(scene_file)
    p = plant(scene_file)
    a = controller(scene_file, path("a"), name="run_a")
    wait_for_ticks(path("a", "signals.csv"), 300, a)
    b = controller(scene_file, path("b"), name="run_b")
    rb = finish(b)
    ra = finish(a, timeout=120)
    rp = finish(p)
    expect(rb["rc"] == 2, f"the second controller is refused with exit 2 (got {rb['rc']})", rb)
    owner = re.search(r"the hand is in use: it serves controller grasp_cube \(pid (\d+)\), session ([0-9a-f]{16}), "
                      r"active since [0-9.]+ s; refused controller grasp_cube \(pid (\d+)\), session ([0-9a-f]{16})",
                      rb["err"])
    expect(owner is not None, "the refusal names the owner and the refused controller", rb)
    expect(int(owner.group(1)) == a.pid and int(owner.group(3)) == b.pid, "by their pids", rb)
    expect(owner.group(2) != owner.group(4), "and their sessions", rb)
    expect(not os.path.exists(path("b", "summary.json")), "the refused controller writes no summary", rb)
    sa = json.load(open(path("a", "summary.json")))
    expect(ra["rc"] == 0 and sa["outcome"] == "success", "the owner's session succeeds", ra)
    expect([x[:3] for x in transitions(sa)] == want, "with the simulation's phase sequence", ra)
    expect(rp["rc"] == 0 and " 1 session(s), 1 refused" in rp["out"], "the plant served one session, refused one", rp)
    plog = read_jsonl(path("plant.jsonl"))
    expect(sum(1 for e in plog if e.get("state") == "active") == 1, "the plant activated once", rp)
    expect(any(e["kind"] == "refused" and "the hand is in use" in e["text"] and f"(pid {b.pid})" in e["text"]
               for e in plog), "the plant's log records the refusal", rp)


def two_plants():
    # two hand sides on one domain: the controller refuses at the handshake naming both, exit
    # 2, and neither plant starts a session
    scene_file = scene("grasp_cube.yaml")
    p1 = plant(scene_file, "--max-duration", "15", name="plant1")
    p2 = plant(scene_file, "--max-duration", "15", name="plant2")
    for p in (p1, p2):  # both serve before the controller starts (it listens for a second only briefly)
        wait_for_output(p, "serving hand")
    c = controller(scene_file, path("dds"), "--handshake-timeout", "10")
    rc = finish(c)
    for p in (p1, p2):
        p.send_signal(signal.SIGINT)
    r1, r2 = finish(p1), finish(p2)
    expect(rc["rc"] == 2, f"the controller refuses with exit 2 (got {rc['rc']})", rc)
    expect("two hand sides answered" in rc["err"], "says why", rc)
    expect(f'plant "plant grasp_cube (pid {p1.pid})"' in rc["err"] and
           f'plant "plant grasp_cube (pid {p2.pid})"' in rc["err"], "names both plants", rc)
    for r, name in ((r1, "plant1"), (r2, "plant2")):
        expect(" 0 session(s)" in r["out"], f"{name} never starts a session", r)
        expect(not any(e.get("state") == "active" for e in read_jsonl(path(name + ".jsonl"))),
               f"{name} never activated", r)


def late_plant():
    # a second plant started during a session gets the controller's stored (transient-local)
    # Hello and activation: it ignores them (they answer the first plant's nonce) and never
    # activates; the controller reads only its own plant's frames and completes the task as
    # in simulation
    # (Hold lasts 6 s instead of 1 s: on a loaded machine the late plant's start, scene load
    # and discovery took longer than the whole 2 s session, and the controller that stored the
    # Hello was gone before the late plant could read it)
    scene_file = scene("grasp_cube.yaml")
    longer = ("--set", "task.phases.Hold.timeout_s=6", "--set", "duration_s=10")
    want = sim_phases(scene_file, *longer)
    p1 = plant(scene_file, name="plant1")
    c = controller(scene_file, path("dds"), *longer)
    wait_for_ticks(path("dds", "signals.csv"), 300, c)
    p2 = plant(scene_file, "--max-duration", "6", name="plant2")
    rc = finish(c, timeout=120)
    r1 = finish(p1)
    r2 = finish(p2)
    s = json.load(open(path("dds", "summary.json")))
    expect(rc["rc"] == 0 and s["outcome"] == "success", "the session succeeds", rc)
    expect([x[:3] for x in transitions(s)] == want, "with the simulation's phase sequence", rc)
    expect(r1["rc"] == 0 and " 1 session(s)" in r1["out"], "the first plant served the session", r1)
    expect(" 0 session(s)" in r2["out"], "the late plant never starts a session", r2)
    log2 = read_jsonl(path("plant2.jsonl"))
    expect(not any(e.get("state") == "active" for e in log2), "the late plant never activated", r2)
    expect(any(e["kind"] == "ignored" and "answers another handshake" in e["text"] for e in log2),
           "the late plant's log shows the stored Hello it ignored", r2)
    expect(s["metrics"]["dds.foreign_states"] > 0, "the controller dropped the late plant's state samples "
           f"({s['metrics']['dds.foreign_states']:.0f})", rc)
    # the controller's frames are its own plant's: no jump in the joint positions
    rows = read_csv(path("dds", "signals.csv"))
    q = [i for i, name in enumerate(rows[0]) if name.startswith("q.")]
    jumps = sum(1 for a, b in zip(rows[1:], rows[2:]) for i in q if abs(float(b[i]) - float(a[i])) > 0.1)
    expect(jumps == 0, f"no jump of more than 0.1 rad between ticks in signals.csv ({jumps})", rc)


def plant_can_no_interface():
    # the CAN transport on an interface that does not exist (or a kernel without CAN): the
    # error names the interface, exit 1, no log written
    p = subprocess.run([DEXPHASE, "plant", scene("grasp_cube.yaml"), "--transport", "can", "--iface", "dexphase_nope0",
                        "--fd", "--log", path("plant.jsonl")], capture_output=True, text=True, timeout=60)
    expect(p.returncode == 1, f"exit 1 (got {p.returncode})", p.stderr)
    expect("dexphase plant: error: CAN dexphase_nope0: " in p.stderr, "the error names the interface", p.stderr)
    expect(not os.path.exists(path("plant.jsonl")), "writes no log", p.stderr)
    # a classic bus at the task's 1 kHz: refused by the bus-load budget before any socket (exit 2)
    p = subprocess.run([DEXPHASE, "plant", scene("grasp_cube.yaml"), "--transport", "can", "--iface", "dexphase_nope0"],
                       capture_output=True, text=True, timeout=60)
    expect(p.returncode == 2 and "above the 70% ceiling" in p.stderr and "use --rate 400" in p.stderr,
           "the budget refuses with the numbers, exit 2", p.stderr)
    # phase-relative parts need their world marks on every command: classic CAN carries none
    # (refused on both sides before any socket, exit 2, naming the anchor); CAN FD carries 8
    knock = "disturbances=[{name: knock, type: impulse, impulse: [0, 0.004, 0], at: {phase: Hold, after_s: 0.1}}]"
    for cmd in (["plant", scene("grasp_cube.yaml"), "--transport", "can"],
                ["run", scene("grasp_cube.yaml"), "--backend", "can"]):
        p = subprocess.run([DEXPHASE, *cmd, "--iface", "dexphase_nope0", "--rate", "100", "--set", knock,
                            "--out" if cmd[0] == "run" else "--log", path(cmd[0] + "_marks")],
                           capture_output=True, text=True, timeout=60)
        print(f"$ dexphase {cmd[0]} ... classic CAN with a knock anchored on Hold -> exit {p.returncode}: "
              f"{p.stderr.strip()[:160]}")
        expect(p.returncode == 2 and "need 1 world anchor(s) (phase Hold), and classic CAN carries none" in p.stderr
               and "Use CAN FD (--fd, 8 anchors) or DDS" in p.stderr,
               f"dexphase {cmd[0]}: classic CAN refuses a scene whose parts need world marks, exit 2", p.stderr)
        expect(not os.path.exists(path(cmd[0] + "_marks")), "and writes nothing", p.stderr)
        p = subprocess.run([DEXPHASE, *cmd, "--iface", "dexphase_nope0", "--fd", "--set", knock],
                           capture_output=True, text=True, timeout=60)
        expect(p.returncode == 1 and "CAN dexphase_nope0: " in p.stderr,
               f"dexphase {cmd[0]}: CAN FD carries the marks (it gets as far as the interface)", p.stderr)


# --- Fast DDS on the same bus (docs/hil.md, "Fast DDS and other implementations"): programs
# written with eProsima Fast DDS from the same IDL (tests/support/fastdds_*.cpp), one as a
# session's subscriber, one as its hand side, under either naming.
ROS2_NAMESPACE = "lab/hand1"


def fastdds_program(var):
    exe = os.environ.get(var, "")
    expect(os.path.exists(exe), f"the Fast DDS program is built ({var}={exe!r})")
    return exe


def naming_options(naming):
    """The options of `dexphase plant` and of the Fast DDS programs for `naming`."""
    return ["--naming", "ros2", "--namespace", ROS2_NAMESPACE] if naming == "ros2" else []


def naming_sets(naming):
    """The scene keys of `dexphase run` for `naming`."""
    return ["--set", "dds.naming=ros2", "--set", f"dds.namespace={ROS2_NAMESPACE}"] if naming == "ros2" else []


def fastdds_subscriber(naming, late):
    """A Fast DDS subscriber of a session between `dexphase plant` and `dexphase run`
    (Cyclone): there before the session, or `late` (after the controller logged 3 commits),
    it hears every record of events.jsonl in order, the session's activation, acceptance and
    stop, both Hellos with the joint names, and the hand's states."""
    def case():
        exe = fastdds_program("DEXPHASE_FASTDDS_LISTENER")
        scene_file = scene("acquire_lift_replace.yaml")
        args = ["90", "--domain", str(DOMAIN), *naming_options(naming)]
        listener = None
        if not late:
            listener = start_program(exe, *args, name="listener")
            wait_for_output(listener, "listening")
        p = plant(scene_file, *naming_options(naming))
        c = controller(scene_file, path("dds"), *naming_sets(naming))
        joined_after = 0
        if late:
            wait_for_records(path("dds", "session.jsonl"), "commit", 3, c)
            listener = start_program(exe, *args, name="listener")
            with open(path("dds", "session.jsonl")) as f:  # the commits logged by the time it joined
                joined_after = sum(1 for line in f if line.startswith('{"kind":"commit"'))
        rc = finish(c, timeout=120)
        finish(p)
        rl = finish(listener, timeout=30)
        expect(rc["rc"] == 0, "the session succeeds", rc)
        expect(rl["rc"] == 0, "the subscriber heard the controller's stop", rl)
        heard = [json.loads(line) for line in rl["out"].splitlines()]
        if late:
            print(f"the subscriber joined after {joined_after} commits were logged")
        states = expect_listener_heard(heard, path("dds"), f"the Fast DDS subscriber ({naming} naming"
                                       f"{', late' if late else ''})", from_start=not late)
        print(f"the subscriber heard {len(states)} hand states")
    return case


def fastdds_plant(scene_name, naming, lockstep):
    """`dexphase run --backend dds` (Cyclone) against a hand side written with Fast DDS
    (fastdds_plant serving the scene's world): handshake, activation, the task and the
    stop. In lockstep the outputs are the simulation's byte for byte (as for `dexphase
    plant --lockstep`); in real time the phases and events are the simulation's."""
    def case():
        exe = fastdds_program("DEXPHASE_FASTDDS_PLANT")
        scene_file = scene(scene_name)
        sim = subprocess.run([DEXPHASE, "run", scene_file, "--out", path("sim")], capture_output=True, text=True,
                             timeout=300)
        expect(sim.returncode in (0, 1), "the simulation run ends", sim.stdout + sim.stderr)
        p = start_program(exe, scene_file, "--domain", str(DOMAIN), "--lockstep", "1" if lockstep else "0",
                          "--command-timeout", WATCHDOG_S, *naming_options(naming), name="fastdds_plant")
        wait_for_output(p, "serving hand")
        c = controller(scene_file, path("dds"), *(["--lockstep"] if lockstep else []), *naming_sets(naming))
        rc = finish(c, timeout=150)
        rp = finish(p)
        expect(rc["rc"] == sim.returncode, f"the simulation's exit code ({sim.returncode}, got {rc['rc']})", rc, rp)
        expect(rp["rc"] == 0 and "plant ended: stopped (the controller ended the session), 1 session(s)" in rp["out"],
               "the Fast DDS plant saw the controller end its session", rp)
        applied = re.search(r"commands: (\d+) applied, none refused", rp["out"])
        expect(applied is not None, "the Fast DDS plant refused no command", rp)
        s = json.load(open(path("dds", "summary.json")))
        ticks = len(read_csv(path("dds", "signals.csv"))) - 1
        print(f"the Fast DDS plant applied {applied.group(1)} commands; the controller ticked {ticks} times")
        # in lockstep every command (but the last, after the task's end); in real time a
        # command the next one overtook before the plant's cycle is never applied (the link
        # keeps the newest, docs/hil.md): one per period either side was late (the plant's
        # missed and skipped cycles, the controller's missed and skipped deadlines), and a few
        # per cent where the two clocks' phases drift past each other within a period
        late = 0
        if not lockstep:
            m = s["metrics"]
            late = plant_late_periods(rp["out"]) + int(m["timing.missed_deadlines"] + m["timing.skipped_deadlines"])
            print(f"late periods: plant {plant_late_periods(rp['out'])}, controller "
                  f"{m['timing.missed_deadlines']:.0f} missed, {m['timing.skipped_deadlines']:.0f} skipped")
        least = ticks - 2 if lockstep else 0.95 * ticks - 2 - late
        expect(int(applied.group(1)) >= least, f"it applied the controller's commands (at least {least:.0f})", rp)
        want = transitions(json.load(open(path("sim", "summary.json"))))
        if lockstep:
            expect(transitions(s) == want, "summary.json: the simulation's transitions, times included",
                   f"simulation {want}\nbus {transitions(s)}", rc)
            expect_same_outputs(path("sim"), path("dds"), rc, rp)
        else:
            got = [t[:3] for t in transitions(s)]
            expect(got == [t[:3] for t in want], "the simulation's phases and events, in order",
                   f"simulation {want}\nbus {transitions(s)}", rc)
    return case


CASES = {
    "identical_chains.grasp_cube": identical_chains("grasp_cube.yaml"),
    "identical_chains.acquire_lift_replace": identical_chains("acquire_lift_replace.yaml"),
    # the paper's task on SimLab's Allegro hand: 16 joints, four fingers on the wire
    "identical_chains.allegro_acquire_lift_replace": identical_chains(
        "real_hands/allegro_acquire_lift_replace.yaml", "allegro_simlab/allegro_hand_description_right.urdf"),
    # lockstep: every shipped scene a DDS plant serves, byte for byte against simulation
    "lockstep.grasp_cube": lockstep_chains("grasp_cube.yaml"),
    "lockstep.acquire_lift_replace": lockstep_chains("acquire_lift_replace.yaml"),
    # the scene's command delay is the plant's SimHand's, as in simulation (the bus adds none in lockstep)
    "lockstep.acquire_lift_replace_command_delay": lockstep_chains(
        "acquire_lift_replace.yaml", sets=["physics.command_delay_periods=3"]),
    "lockstep.obstacles": lockstep_chains("obstacles.yaml"),
    # phase-relative timing (docs/scene-format.md): a knock on the held cube 0.1 s into
    # Hold and a post that starts 0.2 s into Lift toward the left elbow and stops short; the
    # plant's world learns the anchors from the commands' marks
    "lockstep.phase_relative": lockstep_chains("suites/lift.yaml", sets=(
        "disturbances=[{name: knock, type: impulse, impulse: [0, 0.004, 0], at: {phase: Hold, after_s: 0.1}}, "
        "{name: tug, type: pull, force: [0, 0, -0.3], duration: 0.05, at: {event: trajectory_done, after_s: 0.05}}]",
        "obstacles.intruder.at={phase: Lift, after_s: 0.2}",
        "obstacles.intruder.waypoints=[{t: 0, position: [-0.12, 0, 0.07]}, {t: 0.4, position: [-0.078, 0, 0.07]}]"),
        anchored=3),
    "lockstep.event_detection_carry": lockstep_chains("event_detection/carry.yaml"),
    "lockstep.examples_full_scene": lockstep_chains("examples/full_scene.yaml"),
    "lockstep.examples_two_finger_grasp": lockstep_chains("examples/two_finger_grasp.yaml"),
    "lockstep.allegro_acquire_lift_replace": lockstep_chains(
        "real_hands/allegro_acquire_lift_replace.yaml", "allegro_simlab/allegro_hand_description_right.urdf"),
    "lockstep.franka_grasp_hold_release": lockstep_chains(
        "real_hands/franka_grasp_hold_release.yaml", "franka_hand/hand.urdf"),
    "lockstep.leap_grasp": lockstep_chains("real_hands/leap_grasp.yaml", "leap_hand/robot.urdf"),
    "lockstep.robotiq_2f85_grasp_hold_release": lockstep_chains(
        "real_hands/robotiq_2f85_grasp_hold_release.yaml", "robotiq_2f_85/robotiq_arg85_description.URDF"),
    # three fingers hold, the fourth regrasps (parallel chains, four fingers on the wire)
    "lockstep.regrasp_three_hold_one_regrasps": lockstep_chains("regrasp/three_hold_one_regrasps.yaml"),
    "lockstep.allegro_three_hold_one_regrasps": lockstep_chains(
        "real_hands/allegro_three_hold_one_regrasps.yaml", "allegro_simlab/allegro_hand_description_right.urdf"),
    "lockstep_lost_answer": lockstep_lost_answer,
    "handshake_mismatch": handshake_mismatch,
    "plant_killed": plant_killed,
    "controller_killed": controller_killed,
    "sigint": sigint,
    "monitor": monitor,
    "plant_restarts_world": plant_restarts_world,
    "plant_can_no_interface": plant_can_no_interface,
    "second_controller": second_controller,
    "two_plants": two_plants,
    "late_plant": late_plant,
    "late_monitor": late_monitor,
    "monitor_once_sessions": monitor_once_sessions,
    "ros2_naming": ros2_naming,
    "naming_errors": naming_errors,
    "fastdds.subscriber": fastdds_subscriber("dexphase", late=False),
    "fastdds.subscriber_late": fastdds_subscriber("dexphase", late=True),
    "fastdds.subscriber_ros2": fastdds_subscriber("ros2", late=False),
    "fastdds.subscriber_ros2_late": fastdds_subscriber("ros2", late=True),
    "fastdds.plant_lockstep": fastdds_plant("acquire_lift_replace.yaml", "dexphase", lockstep=True),
    "fastdds.plant_lockstep_ros2": fastdds_plant("grasp_cube.yaml", "ros2", lockstep=True),
    "fastdds.plant_realtime": fastdds_plant("grasp_cube.yaml", "dexphase", lockstep=False),
}


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK, DOMAIN
    DEXPHASE, SOURCE, WORK = dexphase, source, work
    DOMAIN = int(extra[0]) if extra else 0
    os.environ.pop("CYCLONEDDS_URI", None)  # the shipped loopback configuration


def cleanup():
    for p in STARTED:
        if p.poll() is None:
            p.kill()
            p.wait()


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup, extra_args=1, cleanup=cleanup))
