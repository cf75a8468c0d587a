#!/usr/bin/env python3
"""The dependency rule of dexphase's layers, checked on the #include lines.

  control/  never includes Bullet, Cyclone DDS or SocketCAN headers, nor record/ (the
            run outputs are built on control, never the other way)
  sim/      never includes DDS or CAN headers
  bridge/   never includes Bullet headers

Usage: layering_test.py SOURCE_DIR     check the tree; list every offender, exit 1 if any
       layering_test.py --self-test    check that planted offenders are found
"""
import os
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')
SOURCE_SUFFIXES = (".h", ".hh", ".hpp", ".hxx", ".ipp", ".tpp", ".c", ".cc", ".cpp", ".cxx")

# what each foreign library's headers look like
FOREIGN = {
    "Bullet": re.compile(r"^(btBullet|Bullet|bullet/|LinearMath/)"),
    "DDS": re.compile(r"^(dds/|ddsc/|ddsi/)"),
    "CAN": re.compile(r"^(linux/can|libsocketcan)"),
    "record": re.compile(r"^dexphase/record/"),
}

# layer -> the foreign libraries it must not include
RULES = {
    "control": ("Bullet", "DDS", "CAN", "record"),
    "sim": ("DDS", "CAN"),
    "bridge": ("Bullet",),
}


def offenders(root):
    """(file, line number, header, library) for every forbidden include under root."""
    found = []
    for layer, banned in sorted(RULES.items()):
        top = os.path.join(root, layer)
        for dirpath, dirnames, filenames in os.walk(top):
            dirnames.sort()
            for name in sorted(filenames):
                if not name.endswith(SOURCE_SUFFIXES):
                    continue
                path = os.path.join(dirpath, name)
                with open(path, encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        header = m.group(1)
                        for library in banned:
                            if FOREIGN[library].match(header):
                                found.append((os.path.relpath(path, root), number, header, library))
    return found


def report(found):
    for path, number, header, library in found:
        layer = path.split(os.sep)[0]
        print(f"{path}:{number}: error: {layer}/ includes <{header}> ({library}); "
              f"the layering rule forbids {library} in {layer}/")


def self_test():
    planted = {
        "control/src/a.cpp": '#include <btBulletDynamicsCommon.h>\n',
        "control/include/dexphase/control/b.hpp": '#pragma once\n  #  include "dds/dds.h"\n',
        "control/src/c.cpp": '#include <linux/can/raw.h>\n#include <libsocketcan.h>\n',
        "control/src/ok.cpp": '#include <Eigen/Core>\n#include "dexphase/control/core/cdf.hpp"\n// #include <bullet/x.h>\n',
        "control/src/core/f.cpp": '#include "dexphase/record/signal_log.hpp"\n',
        "sim/src/d.cpp": '#include <btBulletDynamicsCommon.h>\n#include <dds/dds.h>\n',
        "bridge/src/e.cpp": '#include <dds/dds.h>\n#include <linux/can.h>\n#include <LinearMath/btVector3.h>\n',
    }
    expected = [
        ("bridge/src/e.cpp", 3, "LinearMath/btVector3.h", "Bullet"),
        ("control/include/dexphase/control/b.hpp", 2, "dds/dds.h", "DDS"),
        ("control/src/a.cpp", 1, "btBulletDynamicsCommon.h", "Bullet"),
        ("control/src/c.cpp", 1, "linux/can/raw.h", "CAN"),
        ("control/src/c.cpp", 2, "libsocketcan.h", "CAN"),
        ("control/src/core/f.cpp", 1, "dexphase/record/signal_log.hpp", "record"),
        ("sim/src/d.cpp", 2, "dds/dds.h", "DDS"),
    ]
    with tempfile.TemporaryDirectory() as root:
        for rel, text in planted.items():
            path = os.path.join(root, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w") as f:
                f.write(text)
        got = [(p.replace(os.sep, "/"), n, h, l) for p, n, h, l in offenders(root)]
    if got != expected:
        print("self-test failed:\n  expected", expected, "\n  got     ", got)
        return 1
    print(f"self-test: all {len(expected)} planted offenders found, nothing else")
    return 0


def main(argv):
    if len(argv) == 2 and argv[1] == "--self-test":
        return self_test()
    if len(argv) != 2:
        print(__doc__)
        return 2
    found = offenders(argv[1])
    report(found)
    if found:
        print(f"{len(found)} forbidden include(s)")
        return 1
    print("layering: " + "; ".join(f"{layer}/ free of {', '.join(b)}" for layer, b in sorted(RULES.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
