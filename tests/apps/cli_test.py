#!/usr/bin/env python3
"""Tests of the `dexphase` program as a user runs it: exit codes, usage, help, messages.

Usage: cli_test.py DEXPHASE SOURCE_DIR WORK_DIR CASE
       cli_test.py DEXPHASE SOURCE_DIR WORK_DIR example:SCENE   (check must accept SCENE)
CASE is one of the names in CASES; each runs on its own and exits 1 on a failure.
"""
import os
import re
import sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
import cli_harness  # noqa: E402
from cli_harness import Failure, expect, expect_exit  # noqa: E402,F401

DEXPHASE = SOURCE = WORK = DATA = ""


def run(*args, env=None):
    return cli_harness.run(DEXPHASE, args, 60, env=env)


def data(name):
    return os.path.join(DATA, name)


def out(name):
    return os.path.join(WORK, name)


# --- bad arguments: usage on stderr, exit 2 ---------------------------------------------

def no_arguments():
    p = run()
    expect_exit(p, 2)
    expect("Usage: dexphase [OPTIONS] SUBCOMMAND" in p.stderr, "usage on stderr", p)
    expect(p.stdout == "", "nothing on stdout", p)


def unknown_subcommand():
    p = run("frobnicate")
    expect_exit(p, 2)
    expect("Usage: dexphase" in p.stderr, "usage on stderr", p)


def unknown_option():
    p = run("check", "--bogus", data("valid_task.yaml"))
    expect_exit(p, 2)
    expect("--bogus" in p.stderr, "the bad option is named", p)
    expect("Usage: dexphase check" in p.stderr, "the subcommand's usage on stderr", p)


def missing_scene():
    p = run("check")
    expect_exit(p, 2)
    expect("SCENE is required" in p.stderr, "says SCENE is missing", p)
    expect("Usage: dexphase check" in p.stderr, "the subcommand's usage on stderr", p)


def scene_file_not_found():
    p = run("check", data("no_such_scene.yaml"))
    expect_exit(p, 2)
    expect("no_such_scene.yaml" in p.stderr, "names the file", p)


def graph_needs_output():
    p = run("graph", data("valid_task.yaml"))
    expect_exit(p, 2)
    expect("--output is required" in p.stderr, "says -o is missing", p)
    expect("Usage: dexphase graph" in p.stderr, "the subcommand's usage on stderr", p)


def graph_bad_extension():
    p = run("graph", data("valid_task.yaml"), "-o", out("task.png"))
    expect_exit(p, 2)
    expect("expected a file ending in .dot or .svg" in p.stderr, "names the allowed extensions", p)
    expect(not os.path.exists(out("task.png")), "writes nothing", p)


def malformed_set():
    p = run("check", data("valid_task.yaml"), "--set", "no_equals_sign")
    expect_exit(p, 2)
    expect("--set no_equals_sign" in p.stderr, "names the bad --set", p)


# --- help: stdout, exit 0 ---------------------------------------------------------------

def help_main():
    p = run("--help")
    expect_exit(p, 0)
    for sub in ("check", "graph"):
        expect(re.search(rf"^\s+{sub}\s", p.stdout, re.M) is not None, f"lists `{sub}`", p)


def help_check():
    p = run("check", "--help")
    expect_exit(p, 0)
    expect("Usage: dexphase check [OPTIONS] [SCENE]" in p.stdout, "check's usage (SCENE, or --list-types)", p)
    expect("--list-types" in p.stdout, "documents --list-types", p)
    expect("--set PATH=VALUE" in p.stdout, "documents --set", p)


def help_graph():
    p = run("graph", "--help")
    expect_exit(p, 0)
    expect("Usage: dexphase graph [OPTIONS] SCENE" in p.stdout, "graph's usage", p)
    expect("-o,--output" in p.stdout, "documents -o", p)


def version():
    p = run("--version")
    expect_exit(p, 0)
    expect(re.fullmatch(r"\d+\.\d+\.\d+\n", p.stdout) is not None, "prints the version", p)


# --- check ------------------------------------------------------------------------------

def check_valid():
    p = run("check", data("valid_task.yaml"))
    expect_exit(p, 0)
    expect(p.stdout == data("valid_task.yaml") +
           ": ok: 5 phases (1 manager), 2 events, 1 feature, 2 chains, 0 warnings\n",
           "one summary line with the exact counts", p)


def check_invalid():
    p = run("check", data("invalid_task.yaml"))
    expect_exit(p, 2)
    # an exit to a phase that does not exist, reported where the name is written
    expect(re.search(re.escape(data("invalid_task.yaml")) +
                     r":34:18: error: task\.phases\.Reach\.exits\.contact: .*NoSuchPhase", p.stderr) is not None,
           "FILE:LINE:COL: error: PATH: message for the unknown phase", p)
    expect(p.stdout == "", "no summary on failure", p)


def check_set_valid():
    p = run("check", data("valid_task.yaml"), "--set", "task.phases.Reach.timeout_s=2.5")
    expect_exit(p, 0)


def check_set_makes_invalid():
    p = run("check", data("valid_task.yaml"), "--set", "task.events.contact.commitment=1.5")
    expect_exit(p, 2)
    expect("task.events.contact.commitment" in p.stderr, "names the overridden element", p)


def check_set_unknown_path():
    p = run("check", data("valid_task.yaml"), "--set", "task.no_such_key=1")
    expect_exit(p, 2)
    expect("no_such_key" in p.stderr, "names the unknown path", p)


# --- graph ------------------------------------------------------------------------------

def graph_dot():
    path = out("valid_task.dot")
    p = run("graph", data("valid_task.yaml"), "-o", path)
    expect_exit(p, 0)
    with open(path) as f:
        text = f.read()
    expect(text.startswith("digraph task {\n"), "a DOT digraph")
    expect("subgraph cluster_Top {" in text, "the root manager is a box")
    expect("Reach -> Grasp [label=\"contact\"];" in text, "the contact event is an arc")


def graph_svg():
    path = out("valid_task.svg")
    p = run("graph", data("valid_task.yaml"), "-o", path)
    expect_exit(p, 0)
    with open(path) as f:
        text = f.read()
    expect(text.startswith("<?xml") or text.startswith("<svg"), "an SVG file: " + text[:80])
    expect("</svg>" in text, "a complete SVG file")
    expect(">Reach</text>" in text, "the phase names are drawn")


def graph_invalid():
    path = out("invalid_task.dot")
    p = run("graph", data("invalid_task.yaml"), "-o", path)
    expect_exit(p, 2)
    expect("NoSuchPhase" in p.stderr, "the error is reported", p)
    expect(not os.path.exists(path), "writes nothing")


def graph_without_the_hand():
    # the diagram needs the task only: a hand that does not load does not stop it
    path = out("no_hand.dot")
    bad_hand = ["--set", "hand.urdf=no_such_hand.urdf"]
    p = run("check", data("valid_task.yaml"), *bad_hand)
    expect_exit(p, 2)
    expect("no_such_hand.urdf" in p.stderr, "check names the missing URDF", p)
    p = run("graph", data("valid_task.yaml"), *bad_hand, "-o", path)
    expect_exit(p, 0)
    with open(path) as f:
        text = f.read()
    expect("Reach -> Grasp [label=\"contact\"];" in text, "the diagram is drawn all the same")
    # the task itself is still checked
    p = run("graph", data("invalid_task.yaml"), *bad_hand, "-o", out("invalid_no_hand.dot"))
    expect_exit(p, 2)
    expect("NoSuchPhase" in p.stderr, "a task error is still reported", p)


def graph_svg_without_dot():
    # a PATH on which there is no Graphviz
    empty = out("empty_path")
    os.makedirs(empty, exist_ok=True)
    env = dict(os.environ, PATH=empty)
    p = run("graph", data("valid_task.yaml"), "-o", out("no_dot.svg"), env=env)
    expect_exit(p, 1)
    expect("Graphviz `dot` was not found on PATH" in p.stderr, "a clear message", p)


def check_hand():
    # the two-finger hand at grasp_cube's pre-grasp (scenes/hands/README.md: tips at
    # (-+0.046, 0, -0.125) in B), the palm 0.14 m above the table
    p = run("check", os.path.join(SOURCE, "scenes", "grasp_cube.yaml"), "--hand")
    expect_exit(p, 0)
    lines = p.stdout.splitlines()
    expect("hand two_finger (" in p.stdout and "4 actuated joints, 0 mimic followers, 2 fingers" in p.stdout,
           "the hand's counts", p)
    expect("  q[0] left_j1: revolute [-1.6, 1.6] rad, effort 3 N m, q0 -0.1" in lines, "joints in q order", p)
    expect("    in B: tip [-0.0460, 0.0000, -0.1247], normal [1.0000, 0.0000, 0.0000]" in lines,
           "the left tip and its pad normal in B", p)
    expect("    in W: tip [0.0460, 0.0000, 0.0153], normal [-1.0000, 0.0000, 0.0000]" in lines,
           "the right tip in W (B 0.14 m up)", p)
    expect("  up in B (against gravity): [0.0000, 0.0000, 1.0000]" in lines, "up in B", p)
    expect("collision: 1 box, 4 cylinders, 2 spheres" in lines, "the collision shapes", p)
    # a gripper: one actuated joint, its followers with their coupling
    p = run("check", data("mimic_gripper_hold.yaml"), "--hand")
    expect_exit(p, 0)
    expect("1 actuated joint, 3 mimic followers, 2 fingers" in p.stdout, "followers are not joints of q", p)
    expect("  follower right_grip = -1 * grip + 0" in p.stdout.splitlines(), "the coupling", p)
    expect("  follower right_tilt = -5 * grip - 0.05" in p.stdout.splitlines(), "a negative offset", p)
    # without the flag, only the summary line
    p = run("check", data("mimic_gripper_hold.yaml"))
    expect_exit(p, 0)
    expect("follower" not in p.stdout, "--hand only when asked", p)


def example(scene):
    p = run("check", scene)
    expect_exit(p, 0)
    expect(": ok: " in p.stdout, "the summary line", p)


CASES = {f.__name__: f for f in (
    no_arguments, unknown_subcommand, unknown_option, missing_scene, scene_file_not_found,
    graph_needs_output, graph_bad_extension, malformed_set,
    help_main, help_check, help_graph, version,
    check_valid, check_invalid, check_set_valid, check_set_makes_invalid, check_set_unknown_path,
    graph_dot, graph_svg, graph_invalid, graph_without_the_hand, graph_svg_without_dot, check_hand)}


def lookup(case):
    if case.startswith("example:"):
        return lambda: example(case[len("example:"):])
    return CASES.get(case)


def setup(dexphase, source, work, extra):
    global DEXPHASE, SOURCE, WORK, DATA
    DEXPHASE, SOURCE, WORK = dexphase, source, work
    DATA = os.path.join(SOURCE, "tests", "data")


if __name__ == "__main__":
    sys.exit(cli_harness.main(sys.argv, __doc__, lookup, CASES, setup))
