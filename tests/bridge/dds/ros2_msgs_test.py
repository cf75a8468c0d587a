#!/usr/bin/env python3
"""The ROS 2 messages shipped in ros2/dexphase_msgs are the wire types, field for field:

- bridge/dds/idl/dexphase_msgs.idl (the types the bridge writes under ROS 2 naming) against
  bridge/dds/idl/dexphase_hand.idl (its own naming): the same structs, members, types and
  bounds in the same order (bounds by constant resolved), the ROS 2 names NAME_ in module
  dexphase_msgs::msg::dds_, no key; the one renamed member is Session's from -> from_role;
- ros2/dexphase_msgs/msg/*.msg, mapped as ROS 2 maps them (tests/support/ros2_idl.py),
  against dexphase_msgs.idl: exactly the same;
- the package's CMakeLists.txt generates every .msg, and dexphase_msgs.idl uses literal
  bounds only (a Fast DDS peer's fastddsgen 2.x reads it).

Usage: ros2_msgs_test.py SOURCE_DIR
"""
import glob
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../..", "support"))
import ros2_idl  # noqa: E402

RENAMED = {("Session", "from"): "from_role"}


def main(source):
    failures = []

    def expect(ok, what):
        print(("ok    " if ok else "FAIL  ") + what)
        if not ok:
            failures.append(what)

    idl_dir = os.path.join(source, "bridge", "dds", "idl")
    mine = ros2_idl.read_idl(os.path.join(idl_dir, "dexphase_hand.idl"))
    ros = ros2_idl.read_idl(os.path.join(idl_dir, "dexphase_msgs.idl"))
    pkg = os.path.join(source, "ros2", "dexphase_msgs")
    msgs = sorted(glob.glob(os.path.join(pkg, "msg", "*.msg")))
    gen_file = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"ros2_msgs_test_{os.getpid()}.idl")
    with open(gen_file, "w") as f:
        f.write(ros2_idl.msg_to_idl("dexphase_msgs", msgs))
    from_msg = ros2_idl.read_idl(gen_file)
    os.unlink(gen_file)

    expect(sorted(k + "_" for k in mine) == sorted(ros), f"the ROS 2 IDL has every type as NAME_ ({sorted(ros)})")
    for name, t in mine.items():
        r = ros.get(name + "_")
        if not r:
            continue
        expect(r["module"] == "dexphase_msgs::msg::dds_", f"{name}_ is in module dexphase_msgs::msg::dds_")
        expect(r["keys"] == [], f"{name}_ is keyless (dexphase::msg::{name} keys: {t['keys']})")
        want = [(typ, RENAMED.get((name, m), m), dims) for typ, m, dims in t["members"]]
        diff = [(a, b) for a, b in zip(want + [None] * len(r["members"]), r["members"] + [None] * len(want)) if a != b]
        expect(not diff, f"{name}_: the members of dexphase::msg::{name}, in order ({len(want)}){f': {diff}' if diff else ''}")
    for name, r in ros.items():
        m = from_msg.get(name)
        expect(m is not None, f"{name}: ros2/dexphase_msgs/msg/{name[:-1]}.msg exists")
        if m is None:
            continue
        diff = [(a, b) for a, b in zip(m["members"] + [None] * len(r["members"]), r["members"] + [None] * len(m["members"]))
                if a != b]
        expect(not diff, f"{name[:-1]}.msg: the fields of {name}, in order{f': {diff}' if diff else ''}")
    expect(sorted(from_msg) == sorted(ros), "no .msg without its wire type")
    cmake = open(os.path.join(pkg, "CMakeLists.txt")).read()
    for f in msgs:
        expect(f'"msg/{os.path.basename(f)}"' in cmake, f"CMakeLists.txt generates msg/{os.path.basename(f)}")
    expect("<name>dexphase_msgs</name>" in open(os.path.join(pkg, "package.xml")).read(), "package.xml names dexphase_msgs")
    text = open(os.path.join(idl_dir, "dexphase_msgs.idl")).read()
    expect(not re.search(r"^\s*const\s", text, re.M) and not re.search(r"\[[A-Za-z_]\w*\]|<[A-Za-z_]\w*>", text),
           "dexphase_msgs.idl: literal bounds only, no constants")
    # the check itself must be able to fail: a changed member is seen
    broken = dict(ros)
    broken["Hello_"] = dict(ros["Hello_"], members=ros["Hello_"]["members"][:-1])
    expect(broken["Hello_"]["members"] != from_msg["Hello_"]["members"], "(a dropped member would be seen)")
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1]))
