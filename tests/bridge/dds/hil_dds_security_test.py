#!/usr/bin/env python3
"""HIL sessions over Cyclone DDS with DDS Security, between real processes on loopback
(docs/hil.md, "Deployment with DDS Security"): `dexphase plant --security DIR` and
`dexphase run --backend dds --security DIR`, with identities made at run time by
scripts/make-lab-identities.sh, and an intruder (tests/support/dds_attacker.cpp, plain
Cyclone) writing NaN, huge, stale (sequence 1) and takeover commands during a session:
without credentials, with credentials of another CA, with a valid identity whose
permissions do not allow the command topic, and (the control case) against a session
without security, where its writes do reach the plant. Every case its own DDS domain.

Usage: hil_dds_security_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE DOMAIN ATTACKER
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import threading
import time
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..", "support"))
import cli_harness  # noqa: E402
import hil_dds_test as hil  # noqa: E402  (its session helpers: plant, controller, chain comparison)
from cli_harness import Failure, expect  # noqa: E402

ATTACKER = ""
REFUSAL_KINDS = ("non_finite", "out_of_range", "stale_sequence", "wrong_session", "size_mismatch", "wrong_sender")


def path(*parts):
    return hil.path(*parts)


def identities(name, *extra):
    """scripts/make-lab-identities.sh into WORK/name, for this case's domain."""
    script = os.path.join(hil.SOURCE, "scripts", "make-lab-identities.sh")
    p = subprocess.run(["bash", script, path(name), "--domain", str(hil.DOMAIN), *extra], capture_output=True,
                       text=True, timeout=60)
    expect(p.returncode == 0, "make-lab-identities.sh makes the identities", p)
    for role in ("plant", "controller", "monitor"):
        for f in ("identity_ca.pem", "permissions_ca.pem", "governance.p7s", "permissions.p7s", "cert.pem", "key.pem"):
            expect(os.path.isfile(path(name, role, f)), f"{name}/{role}/{f} made", p)
    return path(name)


def attack(name, *args, duration=1.2):
    """The intruder for `duration` s; its exit code and the JSON line it printed."""
    cmd = [ATTACKER, "--domain", str(hil.DOMAIN), "--duration", str(duration), *args]
    print("$ " + " ".join(cmd))
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    print(f"  {name} -> exit {p.returncode}: {p.stdout.strip()}")
    open(path(name + ".out"), "w").write(p.stdout + p.stderr)
    lines = [line for line in p.stdout.splitlines() if line.startswith("{")]
    expect(len(lines) == 1, f"{name} printed its report", p)
    return p.returncode, json.loads(lines[0])


def plant_refusals(rp):
    """The plant's count of refused commands by reason, from the end record of its log."""
    end = hil.read_jsonl(path("plant.jsonl"))[-1]
    expect(end["kind"] == "end" and "commands_refused" in end, "the plant's log ends with its command counts", rp)
    return end["commands_refused"], end["commands_applied"]


def hold_signals(run_dir, rows=500):
    """The mean tip-force magnitude (N, all fingers) over the last `rows` ticks of a run's
    signals.csv, and the joint positions of its last tick: the grasp the session ended in."""
    rows_ = hil.read_csv(os.path.join(run_dir, "signals.csv"))
    head, tail = rows_[0], rows_[1:][-rows:]
    force = [i for i, c in enumerate(head) if c.startswith("tip_force.")]
    q = [i for i, c in enumerate(head) if c.startswith("q.")]
    expect(force and q, f"{run_dir}/signals.csv has tip_force.* and q.* columns")
    mean = sum(math.sqrt(sum(float(r[i]) ** 2 for i in force)) for r in tail) / len(tail)
    return mean, [float(tail[-1][i]) for i in q]


# The grasp held over the bus against the simulation's: measured 1.6485-1.6487 N against
# 1.6486 N and the final joint positions within 1e-4 rad, with and without security; a
# limp hand (an intruder's takeover without security) holds 0.01 N.
HOLD_FORCE_REL = 0.02
HOLD_Q_RAD = 2e-3


def session(scene_name, plant_extra, controller_extra, during=None, controller_env=None):
    """A session of `scene_name` over DDS (the plant and controller with the given extra
    arguments), `during(controller)` run while it is in progress; then the chains compared
    with a simulation run of the scene as hil_dds_test's identical_chains does. Returns the
    controller's and the plant's output."""
    scene_file = hil.scene(scene_name)
    sim = subprocess.run([hil.DEXPHASE, "run", scene_file, "--out", path("sim")], capture_output=True, text=True,
                         timeout=300)
    expect(sim.returncode in (0, 1), "the simulation run ends", sim)
    p = hil.plant(scene_file, *plant_extra)
    saved = dict(os.environ)
    os.environ.update(controller_env or {})
    try:
        c = hil.controller(scene_file, path("dds"), *controller_extra)
    finally:
        os.environ.clear()
        os.environ.update(saved)
    result = {}
    if during:
        try:
            during(c)
        except Failure as e:
            result["failure"] = e
    rc = hil.finish(c, timeout=120)
    rp = hil.finish(p)
    if "failure" in result:
        raise result["failure"]
    sim_summary = json.load(open(path("sim", "summary.json")))
    expect(os.path.exists(path("dds", "summary.json")), "the session over DDS wrote its summary", rc, rp)
    dds_summary = json.load(open(path("dds", "summary.json")))
    a, b = hil.transitions(sim_summary), hil.transitions(dds_summary)
    print("simulation:", [(x[0], x[1], x[2], round(x[3], 3)) for x in a])
    print("over DDS:  ", [(x[0], x[1], x[2], round(x[3], 3)) for x in b])
    m = dds_summary["metrics"]
    period = m["timing.period_us"] * 1e-6
    late, plant_late = hil.Lateness(path("dds"), period), hil.run_late_periods(m, rp["out"])
    tolerance = lambda t: hil.commit_tolerance(t, period, late, plant_late)  # noqa: E731
    hil.compare_chains(a, b, "summary.json transitions", tolerance, rc, rp)
    hil.compare_chains(hil.commits_jsonl(path("sim", "events.jsonl")), hil.commits_jsonl(path("dds", "events.jsonl")),
                       "events.jsonl commits", tolerance, rc, rp)
    expect(dds_summary["outcome"] == sim_summary["outcome"], "the same outcome as the simulation", rc)
    (f_sim, q_sim), (f_dds, q_dds) = hold_signals(path("sim")), hold_signals(path("dds"))
    print(f"held: tip force {f_dds:.4f} N over DDS, {f_sim:.4f} N in simulation; final q {q_dds} / {q_sim}")
    expect(abs(f_dds - f_sim) <= HOLD_FORCE_REL * f_sim, f"the grasp's tip force as in simulation ({f_dds:.4f} N "
           f"against {f_sim:.4f} N, tolerance {HOLD_FORCE_REL * 100:.0f}%)", rc, rp)
    expect(all(abs(a_ - b_) <= HOLD_Q_RAD for a_, b_ in zip(q_dds, q_sim)),
           f"the final joint positions as in simulation ({q_dds} against {q_sim})", rc, rp)
    expect(rc["rc"] == sim.returncode, "the same exit code as the simulation run", rc)
    expect(rp["rc"] == 0 and "the controller ended the session" in rp["out"], "the plant ends cleanly", rp)
    return rc, rp, m


def untouched(rc, rp, m):
    """Nothing but the controller's commands reached the plant: none refused (every
    intruder kind would be: NaN, huge and stale outright, a takeover by the controller's
    later commands turning stale), and the plant applied no more commands than the
    controller sent."""
    refused, applied = plant_refusals(rp)
    print(f"plant: {applied} commands applied, refused {refused}; controller: {m['ticks']:.0f} ticks")
    expect(all(refused.get(k, 0) == 0 for k in REFUSAL_KINDS) and "commands: " in rp["out"]
           and "none refused" in rp["out"], f"the plant refused nothing (refused {refused})", rp)
    expect(0 < applied <= m["ticks"], f"the plant applied the controller's commands only ({applied} applied, "
           f"{m['ticks']:.0f} controller ticks)", rc, rp)


def secure(ids, role):
    return ["--security", os.path.join(ids, role)]


def security_config(ids, role):
    """The shipped loopback configuration with a <Security> section for the identity
    ids/role: the configuration's way to the same files."""
    d = os.path.join(ids, role)
    base = open(os.path.join(hil.SOURCE, "bridge", "dds", "cyclonedds-loopback.xml")).read()
    lib = '<Library path="dds_security_{0}" initFunction="init_{1}" finalizeFunction="finalize_{1}"/>'
    section = f"""<Security>
      <Authentication>{lib.format("auth", "authentication")}
        <IdentityCA>file:{d}/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:{d}/cert.pem</IdentityCertificate>
        <PrivateKey>file:{d}/key.pem</PrivateKey>
      </Authentication>
      <AccessControl>{lib.format("ac", "access_control")}
        <PermissionsCA>file:{d}/permissions_ca.pem</PermissionsCA>
        <Governance>file:{d}/governance.p7s</Governance>
        <Permissions>file:{d}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>{lib.format("crypto", "crypto")}</Cryptographic>
    </Security>
  </Domain>"""
    expect(base.count("</Domain>") == 1, "the loopback configuration has one <Domain>")
    file = path(role + ".xml")
    open(file, "w").write(base.replace("</Domain>", section))
    return file


def identical_chains():
    # the simulation's phases, events and outcome with security on (the plant's from a
    # configuration's <Security> section, the controller's from --security); nothing refused
    ids = identities("ids")
    rc, rp, m = session("grasp_cube.yaml", ["--dds-config", security_config(ids, "plant")],
                        secure(ids, "controller"))
    untouched(rc, rp, m)
    expect(m["timing.round_trips"] > 0.5 * m["ticks"], "round trips measured on most ticks", rc)
    print(f"round trip with security: p50 {m['timing.round_trip_p50_us']:.0f} us")


def wait_session_id(monitor, controller):
    """The session id the monitor (a legitimate identity) heard: the id an intruder is
    assumed to have guessed."""
    while True:
        found = re.search(r"^session ([0-9a-f]{16}): ", open(path("monitor.out")).read(), re.M)
        if found:
            return "0x" + found.group(1)
        for p in (monitor, controller):
            if p.poll() is not None:
                raise Failure(f"{p.log_name} ended before the monitor heard the session" + hil._output(hil.finish(p)))
        time.sleep(0.02)


def attack_unauthenticated():
    # intruders without credentials and with credentials of another CA (whose permissions
    # allow the command topic, signed by its own permissions CA), both told the session id:
    # they write throughout, hear no state, and the plant sees none of it. The controller
    # takes its identity from DEXPHASE_DDS_SECURITY.
    ids = identities("ids")
    rogue = identities("rogue")
    m = hil.start("monitor", "--domain", str(hil.DOMAIN), "--once", "--idle-timeout", "60", "--out",
                  path("monitor.jsonl"), *secure(ids, "monitor"), name="monitor")
    reports = {}

    def during(c):
        sid = wait_session_id(m, c)
        print(f"session id {sid} (heard by the monitor)")
        hil.wait_for_ticks(path("dds", "signals.csv"), 200, c)
        runs = [threading.Thread(target=lambda: reports.__setitem__("none", attack("attacker_none", "--session", sid))),
                threading.Thread(target=lambda: reports.__setitem__("rogue", attack(
                    "attacker_rogue", "--session", sid, *secure(rogue, "controller"))))]
        for t in runs:
            t.start()
        for t in runs:
            t.join()

    rc, rp, metrics = session("grasp_cube.yaml", secure(ids, "plant"), [],
                              during=during, controller_env={"DEXPHASE_DDS_SECURITY": os.path.join(ids, "controller")})
    rm = hil.finish(m)
    for k in ("none", "rogue"):
        code, rep = reports[k]
        shown = json.dumps(rep)
        expect(code == 0 and rep["command_writer"] == "OK", f"the intruder ({k}) had a command writer", shown)
        for kind in ("nan", "huge", "stale", "takeover"):
            expect(rep["kinds"][kind] > 10, f"the intruder ({k}) wrote {kind} commands ({rep['kinds'][kind]})", shown)
        expect(rep["states_heard"] == 0, f"the intruder ({k}) heard no state of the plant", shown)
    untouched(rc, rp, metrics)
    expect(rm["rc"] == 0, "the monitor with its own identity watched the session to its end", rm)


def attack_unpermitted():
    # the monitor's identity (valid, signed by the lab's CA) may not write the command
    # topic: Cyclone refuses the writer (NOT_ALLOWED_BY_SECURITY); the session runs as the
    # simulation does
    ids = identities("ids")
    reports = {}

    def during(c):
        hil.wait_for_ticks(path("dds", "signals.csv"), 200, c)
        reports["monitor"] = attack("attacker_monitor", *secure(ids, "monitor"))

    rc, rp, m = session("grasp_cube.yaml", secure(ids, "plant"), secure(ids, "controller"), during=during)
    code, rep = reports["monitor"]
    expect(code == 4 and rep.get("command_writer") == "Not Allowed By Security",
           "the command writer of an identity without the permission is refused", json.dumps(rep))
    expect(rep.get("participant") == "OK" and rep.get("command_topic") == "OK",
           "the identity itself is valid: its participant and topic exist", json.dumps(rep))
    untouched(rc, rp, m)


def attack_without_security():
    # the control case: the same intruder against a session without security hears the
    # state and learns the session id (what the cases above show DDS Security prevents);
    # its commands reach the plant's link, which drops them as not the session
    # controller's (wrong_sender: the sender pin of one owner per session, docs/hil.md),
    # so the hand holds the grasp as in simulation
    reports = {}

    def during(c):
        hil.wait_for_ticks(path("dds", "signals.csv"), 200, c)
        reports["none"] = attack("attacker_none")

    sim = subprocess.run([hil.DEXPHASE, "run", hil.scene("grasp_cube.yaml"), "--out", path("sim")],
                         capture_output=True, text=True, timeout=300)
    expect(sim.returncode == 0, "the simulation run succeeds", sim)
    p = hil.plant(hil.scene("grasp_cube.yaml"))
    c = hil.controller(hil.scene("grasp_cube.yaml"), path("dds"))
    try:
        during(c)
    finally:
        rc = hil.finish(c, timeout=120)
        rp = hil.finish(p)
    code, rep = reports["none"]
    expect(code == 0 and rep["states_heard"] > 10 and rep["session"] != 0,
           "without security the intruder hears the plant's state and the session id", json.dumps(rep))
    refused, applied = plant_refusals(rp)
    print(f"plant: {applied} applied, refused {refused}; the intruder wrote {rep['kinds']}")
    sent = sum(rep["kinds"].values())
    expect(0 < refused["wrong_sender"] <= sent, f"the intruder's commands reached the plant's link and were "
           f"refused as another participant's ({refused['wrong_sender']} of {sent})", rp)
    expect(all(refused[k] == 0 for k in REFUSAL_KINDS if k != "wrong_sender"),
           f"none reached the value checks (refused {refused})", rp)
    (f_sim, _), (f_dds, _) = hold_signals(path("sim")), hold_signals(path("dds"), rows=100)
    print(f"held: tip force {f_dds:.4f} N over DDS under attack, {f_sim:.4f} N in simulation")
    expect(f_dds > 0.5 * f_sim, f"the hand kept its grasp ({f_dds:.4f} N against {f_sim:.4f} N)", rc, rp)
    expect(rc["rc"] == 0, "the session succeeds", rc)


def bad_security_files():
    # a missing or unreadable identity is an error naming the file and what it must hold,
    # exit 2, before anything starts: no Cyclone message, no output folder, no plant log
    ids = identities("ids")
    d = os.path.join(ids, "plant")
    os.remove(os.path.join(d, "key.pem"))
    os.makedirs(os.path.join(ids, "controller", "cert.pem.d"))
    os.replace(os.path.join(ids, "controller", "cert.pem"), os.path.join(ids, "controller", "cert.moved"))
    os.rename(os.path.join(ids, "controller", "cert.pem.d"), os.path.join(ids, "controller", "cert.pem"))
    open(os.path.join(ids, "monitor", "governance.p7s"), "w").write("not signed\n")
    scene_file = hil.scene("grasp_cube.yaml")
    cases = [
        (["plant", scene_file, "--domain", str(hil.DOMAIN), "--log", path("plant.jsonl"), "--security", d], {},
         os.path.join(d, "key.pem") + ": error: --security: cannot read (No such file or directory); expected this "
         "identity's private key"),
        (["run", scene_file, "--backend", "dds", "--domain", str(hil.DOMAIN), "--out", path("out"), "--security",
          os.path.join(ids, "controller")], {},
         os.path.join(ids, "controller", "cert.pem") + ": error: --security: cannot read"),
        (["monitor", "--domain", str(hil.DOMAIN), "--security", os.path.join(ids, "monitor")], {},
         os.path.join(ids, "monitor", "governance.p7s") + ": error: --security: no \"pkcs7\" in it; "
         "expected the domain's governance document, S/MIME signed by the permissions CA"),
        (["run", scene_file, "--backend", "dds", "--domain", str(hil.DOMAIN), "--out", path("out")],
         {"DEXPHASE_DDS_SECURITY": path("nowhere")},
         path("nowhere") + ": error: DEXPHASE_DDS_SECURITY: no such directory; expected the directory of this "
         "participant's identity"),
        (["plant", scene_file, "--domain", str(hil.DOMAIN), "--log", path("plant.jsonl")],
         {"DEXPHASE_DDS_SECURITY": d}, os.path.join(d, "key.pem") + ": error: DEXPHASE_DDS_SECURITY: cannot read"),
    ]
    for args, env, want in cases:
        p = subprocess.run([hil.DEXPHASE, *args], capture_output=True, text=True, timeout=60,
                           env={**os.environ, **env})
        print(f"$ {' '.join(f'{k}={v}' for k, v in env.items())} dexphase {' '.join(args)}  -> exit {p.returncode}")
        print("  " + p.stderr.strip())
        expect(p.returncode == 2, f"exit 2 (got {p.returncode})", p)
        expect(p.stderr.startswith(want), f"the error names the file and what it must hold: {want}", p)
        expect(p.stderr.count("\n") == 1 and "dds_create" not in p.stderr and "Error occurred" not in p.stderr,
               "one line, before any DDS entity (no Cyclone message)", p)
        expect(not os.path.exists(path("out")) and not os.path.exists(path("plant.jsonl")),
               "no output folder, no plant log", p)
    rejected_by_cyclone()


def rejected_by_cyclone():
    """Files of the right form that only Cyclone can judge: the participant is not created
    (exit 1, Cyclone's reason on stderr), no session starts."""
    ids, rogue = identities("ids2"), identities("rogue")
    tampered = path("tampered")
    shutil.copytree(os.path.join(ids, "plant"), tampered)
    signed = open(os.path.join(tampered, "permissions.p7s")).read()
    expect("dexphase/hand/hand_state" in signed, "the signed permissions hold the topic in clear")
    open(os.path.join(tampered, "permissions.p7s"), "w").write(signed.replace("<publish><topics>",
                                                                             "<publish><topics><topic>*</topic>", 1))
    foreign = path("foreign")
    shutil.copytree(os.path.join(ids, "controller"), foreign)
    for f in ("cert.pem", "key.pem"):
        shutil.copy(os.path.join(rogue, "controller", f), os.path.join(foreign, f))
    for d, why in ((tampered, "permissions edited after signing"), (foreign, "a certificate of another identity CA")):
        p = subprocess.run([hil.DEXPHASE, "plant", hil.scene("grasp_cube.yaml"), "--domain", str(hil.DOMAIN),
                            "--security", d, "--max-duration", "5"], capture_output=True, text=True, timeout=60)
        print(f"$ dexphase plant ... --security {d}  ({why}) -> exit {p.returncode}")
        print("  " + p.stderr.strip().replace("\n", "\n  "))
        expect(p.returncode == 1 and "dexphase plant: error: DDS: dds_create_participant" in p.stderr,
               f"{why}: the participant is refused, exit 1", p)
        expect("serving hand" not in p.stdout, f"{why}: no plant served", p)


CASES = {
    "identical_chains": identical_chains,
    "attack_unauthenticated": attack_unauthenticated,
    "attack_unpermitted": attack_unpermitted,
    "attack_without_security": attack_without_security,
    "bad_security_files": bad_security_files,
}


def setup(dexphase, source, work, extra):
    global ATTACKER
    hil.setup(dexphase, source, work, extra[:1])
    ATTACKER = os.path.abspath(extra[1])
    os.environ.pop("DEXPHASE_DDS_SECURITY", None)


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, CASES.get, CASES, setup, extra_args=2, cleanup=hil.cleanup))
