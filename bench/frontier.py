#!/usr/bin/env python3
"""The accuracy/cost frontier of the simulation: what each physics rate and solver setting
costs (CPU time of the `dexphase` child processes per simulated second) and what it
changes (the Figure 4 matrix, the Figure 5 metrics, the 100 seeded Acquire/Lift/Replace/
Retract variants, the suites' verdicts, every shipped scene's outcome and phase sequence).
docs/simulation.md, "Rates and cost: the frontier", holds its table.

Usage:
    bench/frontier.py [--dexphase build/bin/dexphase] [--out runs/frontier] [--jobs 2]
                      [--configs NAME,NAME...] [--parts scenes,figure4,variants,regrasp,suites]
                      [--variants N] [--set NAME:PATH=VALUE]...

    bench/frontier.py --dexphase build-frontier/bin/dexphase --out /tmp/frontier --jobs 2

Writes OUT/frontier.json (every figure below, per configuration) and OUT/frontier.md (the
tables), and prints the tables. Standard library only; at most --jobs child processes run
at once (default 2).

Configurations (--configs, default all; CONFIGS below): `shipped` (each scene as it is,
the reference), `4k`, `2k`, `1k` (physics.rate_hz 4000, 2000, 1000; a scene whose
task.control_rate_hz does not divide the rate is skipped at that rate) and the solver
settings the scene format exposes: physics.solver_iterations (`1k_it10`: 1 kHz, 10
iterations) and physics.solver_residual, the solver's early stop (`1k_res1e-6`).
`--set NAME:PATH=VALUE` (repeatable) adds configuration NAME. --parts picks what is run.

`dexphase suite` takes no --set: each suite is run from a generated copy in OUT (its
`defaults.scene` made absolute and the configuration's overrides added as
`defaults.set`, which every case's own `set` follows); the shipped suite files are not
touched.

What is compared, against `shipped`:
- scenes: outcome, task outcome and the commits (from, to, event; as a set, since
  parallel chains' commits in one tick come in either order) of one `dexphase run` per
  scene, and the largest shift of a commit's time;
- figure4: `dexphase experiment figure4 --set ...`: every event run commits its event and
  every no-event run commits nothing and raises no alert; latency median and max per event;
- Figure 5: summary.json's figure5.* metrics of scenes/acquire_lift_replace.yaml;
- variants: tests/sim/acquire_lift_replace_test.cpp's 100 variants (the same mt19937_64
  draws, the same overrides and seeds, through `dexphase run --set ... --seed`): successes,
  variants that lost contact after the first contact, median force ripple;
- regrasp: tests/sim/regrasp_test.cpp's 12 seeded variants of the four-finger regrasp
  (scenes/regrasp/three_hold_one_regrasps.yaml), the same way: successes (the test's
  ground-truth bounds are not in summary.json, so only the outcome is counted here);
- suites: scenes/suites/*.suite.yaml: passed / failed and the cases whose verdict changed.
"""
import argparse
import concurrent.futures
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENES = os.path.join(ROOT, "scenes")

# scene -> the scenes measured one run each (relative to scenes/)
SCENE_FILES = [
    "acquire_lift_replace.yaml", "grasp_cube.yaml", "obstacles.yaml",
    "event_detection/carry.yaml", "regrasp/three_hold_one_regrasps.yaml",
    "suites/lift.yaml", "suites/constraints.yaml",
    "examples/two_finger_grasp.yaml", "examples/full_scene.yaml",
    "real_hands/allegro_acquire_lift_replace.yaml", "real_hands/allegro_three_hold_one_regrasps.yaml",
    "real_hands/franka_grasp_hold_release.yaml", "real_hands/leap_grasp.yaml",
    "real_hands/robotiq_2f85_grasp_hold_release.yaml",
]
FOUR_FINGER = ["regrasp/three_hold_one_regrasps.yaml", "real_hands/allegro_acquire_lift_replace.yaml",
               "real_hands/allegro_three_hold_one_regrasps.yaml"]
DEFAULT_TASK = "acquire_lift_replace.yaml"
REGRASP = "regrasp/three_hold_one_regrasps.yaml"
SUITES = ["suites/obstacles.suite.yaml", "suites/constraints.suite.yaml"]

CONFIGS = {
    "shipped": {},
    "4k": {"physics.rate_hz": 4000},
    "2k": {"physics.rate_hz": 2000},
    "1k": {"physics.rate_hz": 1000},
    "4k_it10": {"physics.rate_hz": 4000, "physics.solver_iterations": 10},
    "2k_it10": {"physics.rate_hz": 2000, "physics.solver_iterations": 10},
    "1k_it10": {"physics.rate_hz": 1000, "physics.solver_iterations": 10},
    "1k_it3": {"physics.rate_hz": 1000, "physics.solver_iterations": 3},
    "4k_res1e-8": {"physics.rate_hz": 4000, "physics.solver_residual": 1e-8},
    "2k_res1e-8": {"physics.rate_hz": 2000, "physics.solver_residual": 1e-8},
    "1k_res1e-8": {"physics.rate_hz": 1000, "physics.solver_residual": 1e-8},
    "1k_res1e-6": {"physics.rate_hz": 1000, "physics.solver_residual": 1e-6},
    "1k_it75": {"physics.rate_hz": 1000, "physics.solver_iterations": 75},
    "1k_it100": {"physics.rate_hz": 1000, "physics.solver_iterations": 100},
    "1k_it200": {"physics.rate_hz": 1000, "physics.solver_iterations": 200},
    "2k_it100": {"physics.rate_hz": 2000, "physics.solver_iterations": 100},
}

FIGURE5_KEYS = ["impact_force_n", "peak_force_n", "contact_losses", "force_ripple_n", "commit_latency_s",
                "contact_speed_m_per_s", "overshoot", "settling_time_s", "final_force_n"]
FIG4_TAIL_S = 0.10  # apps/lab/experiment.hpp kTail: a run goes on this long after its true event


# ---------------------------------------------------------------------------------------
# child processes: CPU time from wait4 (the child and every descendant it waited for)

def run_child(argv, log_path):
    """Run argv to completion; (exit code, CPU s (user + sys), wall s)."""
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return p.returncode, ru.ru_utime + ru.ru_stime, time.monotonic() - t0


class Pool:
    """At most `jobs` children at once."""

    def __init__(self, jobs):
        self.ex = concurrent.futures.ThreadPoolExecutor(max_workers=jobs)

    def map(self, fn, items):
        return list(self.ex.map(fn, items))


# ---------------------------------------------------------------------------------------
# tests/sim/acquire_lift_replace_test.cpp's variants: std::mt19937_64(20261216) and
# std::uniform_real_distribution<double> as libstdc++ draws them (generate_canonical with
# one 64-bit draw: x / 2^64), std::to_string's "%f"

class MT19937_64:
    def __init__(self, seed):
        self.mt = [0] * 312
        self.mt[0] = seed & 0xFFFFFFFFFFFFFFFF
        for i in range(1, 312):
            prev = self.mt[i - 1]
            self.mt[i] = (6364136223846793005 * (prev ^ (prev >> 62)) + i) & 0xFFFFFFFFFFFFFFFF
        self.i = 312

    def __call__(self):
        if self.i >= 312:
            upper, lower = 0xFFFFFFFF80000000, 0x7FFFFFFF
            mt = self.mt
            for k in range(312):
                y = (mt[k] & upper) | (mt[(k + 1) % 312] & lower)
                mt[k] = mt[(k + 156) % 312] ^ (y >> 1) ^ (0xB5026F5AA96619E9 if y & 1 else 0)
            self.i = 0
        y = self.mt[self.i]
        self.i += 1
        y ^= (y >> 29) & 0x5555555555555555
        y ^= (y << 17) & 0x71D67FFFEDA60000
        y ^= (y << 37) & 0xFFF7EEE000000000
        y ^= y >> 43
        return y & 0xFFFFFFFFFFFFFFFF


def uniform(rng, a, b):
    u = float(rng()) / 18446744073709551616.0
    if u >= 1.0:
        u = 1.0 - 2.0 ** -53
    return u * (b - a) + a


def variants(count=100):
    rng = MT19937_64(20261216)
    out = []
    for i in range(count):
        x = uniform(rng, -0.01, 0.01)
        y = uniform(rng, -0.01, 0.01)
        m = uniform(rng, 0.05, 0.15)
        f = uniform(rng, 0.5, 1.0)
        n = uniform(rng, 0.5, 2.0)
        sets = {"objects.object.pose.position": "[%f, %f, 0.02]" % (x, y),
                "objects.object.mass": "%f" % m,
                "objects.object.friction": "%f" % f,
                "sensors.tip_force.noise": "%f" % (0.005 * n),
                "sensors.encoder.noise": "%f" % (1e-5 * n),
                "sensors.joint_torque.noise": "%f" % (0.001 * n)}
        out.append((i, 1000 + i, sets))
    return out


def regrasp_variants(count=12):
    """tests/sim/regrasp_test.cpp's SeededVariantsSucceed: mt19937_64(20261221), seeds 2000+."""
    rng = MT19937_64(20261221)
    out = []
    for i in range(count):
        x = uniform(rng, -0.003, 0.003)
        y = uniform(rng, -0.003, 0.003)
        a = uniform(rng, -0.05, 0.05)
        m = uniform(rng, 0.07, 0.13)
        n = uniform(rng, 0.5, 2.0)
        sets = {"objects.object.pose.position": "[%f, %f, 0.025]" % (x, y),
                "objects.object.pose.rpy": "[0, 0, %f]" % a,
                "objects.object.mass": "%f" % m,
                "sensors.tip_force.noise": "%f" % (0.005 * n),
                "sensors.encoder.noise": "%f" % (1e-5 * n),
                "sensors.joint_torque.noise": "%f" % (0.001 * n)}
        out.append((i, 2000 + i, sets))
    return out


# ---------------------------------------------------------------------------------------

def control_rate_hz(scene_path):
    with open(scene_path) as f:
        m = re.search(r"^\s*control_rate_hz:\s*([0-9.eE+]+)", f.read(), re.M)
    return float(m.group(1)) if m else 1000.0


def applicable(config, scene_path):
    rate = config.get("physics.rate_hz")
    if rate is None:
        return True
    c = control_rate_hz(scene_path)
    return abs(rate / c - round(rate / c)) < 1e-9


def set_args(sets):
    out = []
    for k, v in sets.items():
        out += ["--set", "%s=%s" % (k, v)]
    return out


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def run_scene(dexphase, scene, sets, out, seed=None):
    if os.path.exists(out):
        shutil.rmtree(out)
    argv = [dexphase, "run", os.path.join(SCENES, scene), *set_args(sets), "--out", out]
    if seed is not None:
        argv += ["--seed", str(seed)]
    rc, cpu, wall = run_child(argv, out + ".log")
    s = read_json(os.path.join(out, "summary.json")) or {}
    metrics = s.get("metrics", {})
    return {
        "rc": rc, "cpu_s": cpu, "wall_s": wall,
        "outcome": s.get("outcome"), "task_outcome": s.get("task_outcome"),
        "sim_s": s.get("duration_s"),
        "run_wall_s": metrics.get("wall_time_s"),
        "transitions": [(t["from"], t["to"], t["event"], t["t"]) for t in s.get("transitions", [])],
        "figure5": {k: metrics.get("figure5." + k) for k in FIGURE5_KEYS if ("figure5." + k) in metrics},
        "lift_m": metrics.get("object.object.lift_m"),
    }


def commit_keys(r):
    """Each commit as (from, to, event, n): its n-th occurrence. Commits of parallel chains in
    the same tick may come in either order, so runs are compared as sets of these."""
    seen, out = {}, {}
    for f, t, e, ts in r["transitions"]:
        k = (f, t, e)
        seen[k] = seen.get(k, 0) + 1
        out[k + (seen[k],)] = ts
    return out


def compare_scene(ref, r):
    """What changed from the reference run: a list of short notes (empty: nothing)."""
    notes = []
    if r["outcome"] != ref["outcome"] or r["task_outcome"] != ref["task_outcome"]:
        notes.append("outcome %s/%s (was %s/%s)" % (r["outcome"], r["task_outcome"], ref["outcome"],
                                                     ref["task_outcome"]))
    a, b = commit_keys(ref), commit_keys(r)
    if set(a) != set(b):
        notes.append("commits differ (%d, was %d: %s)" % (
            len(b), len(a), ", ".join("%s-(%s)->%s" % (k[0], k[2], k[1]) for k in sorted(set(a) ^ set(b))[:3])))
    return notes


def max_shift_s(ref, r):
    a, b = commit_keys(ref), commit_keys(r)
    if set(a) != set(b):
        return None
    return max([abs(a[k] - b[k]) for k in a] or [0.0])


def part_scenes(dexphase, pool, config_name, sets, out):
    todo = [s for s in SCENE_FILES if applicable(sets, os.path.join(SCENES, s))]
    os.makedirs(out, exist_ok=True)

    def one(scene):
        tag = scene.replace("/", "__").replace(".yaml", "")
        return scene, run_scene(dexphase, scene, sets, os.path.join(out, tag))

    return dict(pool.map(one, todo))


def part_figure4(dexphase, sets, out):
    if os.path.exists(out):
        shutil.rmtree(out)
    rc, cpu, wall = run_child([dexphase, "experiment", "figure4", *set_args(sets), "--out", out], out + ".log")
    doc = read_json(os.path.join(out, "results.json"))
    if doc is None:
        return {"rc": rc, "cpu_s": cpu, "error": "no results.json"}
    wrong = []
    lat = {}
    sim_s = 0.0
    for r in doc["runs"]:
        name = r["event"] + ("/" + r["variant"] if r.get("variant") else "")
        if r.get("true_t_s") is not None:
            sim_s += r["true_t_s"] + FIG4_TAIL_S
        ok = r.get("ok", False)
        if r["event"] == "none":
            ok = ok and r.get("committed") is None and not r.get("alerts")
        else:
            ok = ok and r.get("committed") == r["event"] and r.get("latency_s") is not None
            if ok:
                lat.setdefault(name, []).append(r["latency_s"])
        if not ok:
            wrong.append("%s %s %s s%s: committed %s" % (name, r["object"], r["speed_m_per_s"], r["seed"],
                                                         r.get("committed")))
    by_event = {k: {"median_ms": 1e3 * statistics.median(v), "max_ms": 1e3 * max(v), "n": len(v)}
                for k, v in sorted(lat.items())}
    every = [x for v in lat.values() for x in v]
    # the goals of tests/apps/figure4_test.cpp: per case median <= 10 ms, max <= 25 ms
    goals = all(v["median_ms"] <= 10.0 and v["max_ms"] <= 25.0 for v in by_event.values())
    return {"rc": rc, "cpu_s": cpu, "wall_s": wall, "runs": len(doc["runs"]), "wrong": wrong,
            "all_correct": not wrong, "latency_goals": goals, "sim_s": sim_s,
            "latency_median_ms": 1e3 * statistics.median(every) if every else None,
            "latency_max_ms": 1e3 * max(every) if every else None, "by_event": by_event}


def part_variants(dexphase, pool, sets, out, count):
    os.makedirs(out, exist_ok=True)

    def one(v):
        i, seed, vs = v
        merged = dict(sets)
        merged.update(vs)
        return i, run_scene(dexphase, DEFAULT_TASK, merged, os.path.join(out, "v%03d" % i), seed=seed)

    res = pool.map(one, variants(count))
    ok = [r for _, r in res if r["outcome"] == "success"]
    ripples = sorted(r["figure5"].get("force_ripple_n", float("nan")) for r in ok)
    impacts = sorted(r["figure5"].get("impact_force_n", float("nan")) for r in ok)
    return {
        "count": len(res), "successes": len(ok),
        "failed": [i for i, r in res if r["outcome"] != "success"],
        "bouncing": sum(1 for r in ok if r["figure5"].get("contact_losses", 0) != 0),
        "median_ripple_n": ripples[len(ripples) // 2] if ripples else None,
        "median_impact_n": impacts[len(impacts) // 2] if impacts else None,
        "cpu_s": sum(r["cpu_s"] for _, r in res), "sim_s": sum(r["sim_s"] or 0 for _, r in res),
        "outcomes": {i: r["outcome"] for i, r in res},
    }


def part_regrasp(dexphase, pool, sets, out):
    """The regrasp test's 12 variants through `dexphase run`: outcome and commits against the
    shipped scene's default run (the test's ground-truth bounds are not in summary.json)."""
    os.makedirs(out, exist_ok=True)

    def one(v):
        i, seed, vs = v
        merged = dict(sets)
        merged.update(vs)
        return i, run_scene(dexphase, REGRASP, merged, os.path.join(out, "v%02d" % i), seed=seed)

    res = pool.map(one, regrasp_variants())
    return {"count": len(res), "successes": sum(1 for _, r in res if r["outcome"] == "success"),
            "failed": [i for i, r in res if r["outcome"] != "success"],
            "cpu_s": sum(r["cpu_s"] for _, r in res), "sim_s": sum(r["sim_s"] or 0 for _, r in res),
            "commits": {i: sorted("%s-(%s)->%s" % (k[0], k[2], k[1]) for k in commit_keys(r)) for i, r in res}}


def generated_suite(suite, sets, path):
    """A copy of `suite` whose defaults name the scene by its absolute path and add `sets`."""
    src = os.path.join(SCENES, suite)
    with open(src) as f:
        lines = f.read().split("\n")
    out, in_defaults, done = [], False, False
    for line in lines:
        if re.match(r"^defaults:\s*$", line):
            in_defaults = True
        elif in_defaults and re.match(r"^\S", line):
            in_defaults = False
        m = re.match(r"^(\s+)scene:\s*(\S+)\s*$", line) if in_defaults else None
        if m:
            out.append("%sscene: %s" % (m.group(1), os.path.join(os.path.dirname(src), m.group(2))))
            if sets:
                out.append("%sset: {%s}" % (m.group(1), ", ".join("%s: %s" % kv for kv in sets.items())))
            done = True
        else:
            if in_defaults and re.match(r"^\s+set:", line):
                sys.exit("frontier: %s: defaults already has `set`; extend generated_suite" % suite)
            out.append(line)
    if not done:
        sys.exit("frontier: %s: no defaults.scene" % suite)
    with open(path, "w") as f:
        f.write("\n".join(out))


def part_suites(dexphase, sets, out, jobs):
    res = {}
    for suite in SUITES:
        name = os.path.basename(suite).replace(".suite.yaml", "")
        os.makedirs(out, exist_ok=True)
        gen = os.path.join(out, name + ".suite.yaml")
        generated_suite(suite, sets, gen)
        d = os.path.join(out, name)
        if os.path.exists(d):
            shutil.rmtree(d)
        rc, cpu, wall = run_child([dexphase, "suite", gen, "--jobs", str(jobs), "--out", d], d + ".log")
        doc = read_json(os.path.join(d, "results.json")) or {"cases": []}
        sim_s = 0.0
        for c in doc["cases"]:
            s = read_json(os.path.join(c["run_dir"], "summary.json")) if c.get("run_dir") else None
            sim_s += (s or {}).get("duration_s") or 0.0
        res[name] = {"rc": rc, "cpu_s": cpu, "wall_s": wall, "passed": doc.get("passed"),
                     "failed": doc.get("failed"), "sim_s": sim_s,
                     "status": {c["name"]: c["status"] for c in doc["cases"]},
                     "failed_checks": {c["name"]: [k["detail"] for k in c.get("checks", []) if not k["ok"]]
                                       for c in doc["cases"] if c["status"] != "pass"}}
    return res


# ---------------------------------------------------------------------------------------

def fmt(v, spec="%.3g"):
    if v is None:
        return "-"
    if isinstance(v, float) and v != v:
        return "nan"
    return spec % v


def tables(results, ref_name="shipped"):
    ref = results.get(ref_name, {})
    md = []
    md.append("| config | sets | default task CPU ms / sim s | x real time | Figure 5 impact N | latency ms | "
              "losses | ripple N | Figure 4 all correct | Fig 4 latency median / max ms | Fig 4 CPU ms / sim s | "
              "variants ok | bouncing | median ripple N | regrasp variants ok | suites passed | verdicts changed | scenes changed | "
              "four-finger CPU ms / sim s |")
    md.append("|" + "---|" * 19)
    for name, r in results.items():
        sc = r.get("scenes", {})
        dt = sc.get(DEFAULT_TASK)
        f5 = dt["figure5"] if dt else {}
        f4 = r.get("figure4")
        va = r.get("variants")
        su = r.get("suites")
        rg = r.get("regrasp")
        changed = []
        if sc and ref.get("scenes"):
            for s, x in sc.items():
                if s in ref["scenes"] and compare_scene(ref["scenes"][s], x):
                    changed.append(s)
        verdicts = []
        passed = None
        if su:
            passed = "%d/%d" % (sum(v["passed"] or 0 for v in su.values()),
                                sum((v["passed"] or 0) + (v["failed"] or 0) for v in su.values()))
            if ref.get("suites"):
                for k, v in su.items():
                    for c, st in v["status"].items():
                        if ref["suites"].get(k, {}).get("status", {}).get(c) != st:
                            verdicts.append("%s/%s: %s" % (k, c, st))
        ff_cpu = sum(sc[s]["cpu_s"] for s in FOUR_FINGER if s in sc)
        ff_sim = sum(sc[s]["sim_s"] or 0 for s in FOUR_FINGER if s in sc)
        md.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, ", ".join("%s=%s" % kv for kv in CONFIGS.get(name, {}).items()) or "as shipped",
            fmt(1e3 * dt["cpu_s"] / dt["sim_s"], "%.1f") if dt and dt["sim_s"] else "-",
            fmt(dt["sim_s"] / dt["cpu_s"], "%.1f") if dt and dt["sim_s"] else "-",
            fmt(f5.get("impact_force_n"), "%.3f"), fmt(1e3 * f5["commit_latency_s"], "%.0f")
            if "commit_latency_s" in f5 else "-",
            fmt(f5.get("contact_losses"), "%.0f"), fmt(f5.get("force_ripple_n"), "%.3f"),
            ("yes" if f4["all_correct"] else "no (%d wrong)" % len(f4["wrong"])) if f4 and "all_correct" in f4
            else "-",
            "%s / %s" % (fmt(f4.get("latency_median_ms"), "%.2f"), fmt(f4.get("latency_max_ms"), "%.2f"))
            if f4 else "-",
            fmt(1e3 * f4["cpu_s"] / f4["sim_s"], "%.1f") if f4 and f4.get("sim_s") else "-",
            "%d/%d" % (va["successes"], va["count"]) if va else "-",
            str(va["bouncing"]) if va else "-", fmt(va.get("median_ripple_n"), "%.2f") if va else "-",
            "%d/%d" % (rg["successes"], rg["count"]) if rg else "-",
            passed or "-", ("; ".join(verdicts) if verdicts else "none") if su and ref.get("suites") else "-",
            (", ".join(changed) if changed else "none") if sc and ref.get("scenes") else "-",
            fmt(1e3 * ff_cpu / ff_sim, "%.1f") if ff_sim else "-"))
    # per scene: CPU per simulated second and what changed
    names = list(results)
    md.append("")
    md.append("| scene | " + " | ".join(names) + " |")
    md.append("|---|" + "---|" * len(names))
    for s in SCENE_FILES:
        row = [s]
        for n in names:
            x = results[n].get("scenes", {}).get(s)
            if not x:
                row.append("-")
                continue
            cell = fmt(1e3 * x["cpu_s"] / x["sim_s"], "%.0f") if x["sim_s"] else "rc %d" % x["rc"]
            refx = ref.get("scenes", {}).get(s)
            if refx and n != ref_name:
                notes = compare_scene(refx, x)
                if notes:
                    cell += " **" + "; ".join(notes) + "**"
                else:
                    sh = max_shift_s(refx, x)
                    cell += " (%s, shift %s ms)" % (x["outcome"], fmt(1e3 * sh, "%.0f"))
            else:
                cell += " (%s)" % x["outcome"]
            row.append(cell)
        md.append("| " + " | ".join(row) + " |")
    return "\n".join(md)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dexphase", default=os.path.join(ROOT, "build", "bin", "dexphase"))
    ap.add_argument("--out", default=os.path.join(ROOT, "runs", "frontier"))
    ap.add_argument("--jobs", type=int, default=2, choices=[1, 2])
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--parts", default="scenes,figure4,variants,regrasp,suites")
    ap.add_argument("--variants", type=int, default=100)
    ap.add_argument("--set", action="append", default=[], metavar="NAME:PATH=VALUE",
                    help="add a configuration NAME with these overrides (repeatable)")
    a = ap.parse_args()
    for s in a.set:
        name, kv = s.split(":", 1)
        k, v = kv.split("=", 1)
        CONFIGS.setdefault(name, {})[k] = v
    dexphase = os.path.abspath(a.dexphase)
    parts = a.parts.split(",")
    configs = [c for c in a.configs.split(",") if c]
    for c in configs:
        if c not in CONFIGS:
            sys.exit("frontier: unknown configuration %s (known: %s)" % (c, ", ".join(CONFIGS)))
    os.makedirs(a.out, exist_ok=True)
    json_path = os.path.join(a.out, "frontier.json")
    results = read_json(json_path) or {}
    pool = Pool(a.jobs)
    for c in configs:
        sets = CONFIGS[c]
        r = results.setdefault(c, {})
        r["sets"] = sets
        base = os.path.join(a.out, c)
        t0 = time.monotonic()
        if "scenes" in parts:
            r["scenes"] = part_scenes(dexphase, pool, c, sets, os.path.join(base, "scenes"))
        if "figure4" in parts and applicable(sets, os.path.join(SCENES, "event_detection/carry.yaml")):
            r["figure4"] = part_figure4(dexphase, sets, os.path.join(base, "figure4"))
        if "variants" in parts:
            r["variants"] = part_variants(dexphase, pool, sets, os.path.join(base, "variants"), a.variants)
        if "regrasp" in parts:
            r["regrasp"] = part_regrasp(dexphase, pool, sets, os.path.join(base, "regrasp"))
        if "suites" in parts:
            r["suites"] = part_suites(dexphase, sets, os.path.join(base, "suites"), a.jobs)
        print("frontier: %s done in %.0f s" % (c, time.monotonic() - t0), file=sys.stderr, flush=True)
        with open(json_path, "w") as f:
            json.dump(results, f, indent=1)
    order = [c for c in CONFIGS if c in results]
    md = tables({c: results[c] for c in order})
    with open(os.path.join(a.out, "frontier.md"), "w") as f:
        f.write(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
