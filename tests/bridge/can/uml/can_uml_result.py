#!/usr/bin/env python3
"""The result of one test case that can_uml_boot ran inside user-mode Linux.

Usage: can_uml_result.py JOB_DIR BINARY SUITE.CASE
Exit 0 passed, 1 failed (its messages printed), 77 skipped (the reason printed).
"""
import os
import sys
import xml.etree.ElementTree as ET

SKIP = 77


def main():
    job, binary, case = sys.argv[1:4]
    skipped = os.path.join(job, "skipped")
    if os.path.exists(skipped):
        print("skipped: " + open(skipped).read().strip())
        return SKIP
    xml = os.path.join(job, binary + ".xml")
    if not os.path.exists(xml):
        log = os.path.join(job, binary + ".log")
        print("%s did not report (no %s)" % (binary, xml))
        if os.path.exists(log):
            print(open(log, errors="replace").read()[-4000:])
        return 1
    suite, name = case.split(".", 1)
    for tc in ET.parse(xml).getroot().iter("testcase"):
        if tc.get("classname") != suite or tc.get("name") != name:
            continue
        failures = tc.findall("failure")
        if failures:
            for f in failures:
                print(f.get("message") or f.text)
            return 1
        if tc.get("result") == "skipped" or tc.find("skipped") is not None:
            s = tc.find("skipped")
            print("skipped: " + ((s.get("message") if s is not None else "") or "(no reason given)"))
            return SKIP
        print("%s passed in %s s inside user-mode Linux" % (case, tc.get("time")))
        return 0
    print("%s: no test case %s in %s" % (binary, case, xml))
    return 1


if __name__ == "__main__":
    sys.exit(main())
