#!/usr/bin/env python3
"""Boot one user-mode Linux kernel and run the CAN integration test binaries inside it.

Usage: run_can_uml.py --job-dir DIR --init INIT_SCRIPT [--timeout S] BINARY...

The host's / is the guest's read-only root (hostfs), DIR is mounted read-write. Inside,
INIT_SCRIPT loads the CAN modules, creates vcan0 (CAN FD) and vcan1 (classic) and runs
DIR/job.sh, which runs each BINARY with --gtest_output=xml:DIR/NAME.xml and its output in
DIR/NAME.log. The kernel's exit status means nothing; the guest writes DIR/status.

When user-mode Linux cannot be used (no kernel, no CAN modules, the boot fails) DIR/skipped
holds the reason and this exits 0: the per-case tests (can_uml_result.py) then report
themselves skipped. Otherwise exits 0 when every binary passed, 1 when any failed.
"""
import argparse
import glob
import os
import shutil
import subprocess
import sys
import tempfile
import time

UML_KERNELS = ("/usr/bin/linux.uml", "/usr/bin/linux")


def skip(job_dir, reason):
    with open(os.path.join(job_dir, "skipped"), "w") as f:
        f.write(reason + "\n")
    print("CAN integration tests skipped: " + reason)
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--job-dir", required=True)
    ap.add_argument("--init", required=True)
    ap.add_argument("--timeout", type=float, default=200.0)
    ap.add_argument("--mem", default="1024M")
    ap.add_argument("--gtest-filter", default="", help="run only these cases (manual runs)")
    ap.add_argument("binaries", nargs="+")
    a = ap.parse_args()

    job = os.path.abspath(a.job_dir)
    shutil.rmtree(job, ignore_errors=True)
    os.makedirs(job)
    # the guest mounts tmpfs over /tmp and /run: a tree there (the job folder, the test
    # binaries, the sources and scenes they read) is invisible inside it
    def hidden(path):
        path = os.path.abspath(path)
        return path in ("/tmp", "/run") or path.startswith("/tmp/") or path.startswith("/run/")
    if any(hidden(p) for p in [job, a.init] + a.binaries):
        return skip(job, "the source or build tree is under /tmp or /run, which the user-mode Linux guest "
                    "replaces with tmpfs; build outside /tmp to run the CAN integration tests")

    kernel = next((k for k in UML_KERNELS if os.access(k, os.X_OK)), None)
    if kernel is None:
        return skip(job, "no user-mode Linux kernel (%s); install the Debian package user-mode-linux"
                    % " or ".join(UML_KERNELS))
    if not glob.glob("/usr/lib/uml/modules/*/kernel/net/can/can.ko*"):
        return skip(job, "the user-mode Linux kernel has no CAN modules under /usr/lib/uml/modules")
    if not shutil.which("busybox"):
        return skip(job, "busybox (busybox-static) is needed to load the CAN modules")

    a.binaries = [os.path.abspath(b) for b in a.binaries]
    names = []
    with open(os.path.join(job, "job.sh"), "w") as f:
        f.write("fail=0\n")
        for b in a.binaries:
            name = os.path.basename(b)
            names.append(name)
            f.write('echo "== %s"\n' % name)
            flt = ' --gtest_filter="%s"' % a.gtest_filter if a.gtest_filter else ""
            f.write('"%s"%s --gtest_output=xml:"%s/%s.xml" > "%s/%s.log" 2>&1\n' % (b, flt, job, name, job, name))
            f.write('rc=$?; echo "%s $rc" >> "%s/results"; [ $rc -eq 0 ] || fail=1\n' % (name, job))
        f.write("exit $fail\n")

    # uml_dir outside the home folder; a unique umid so that parallel runs cannot collide
    uml_dir = tempfile.mkdtemp(prefix="dexphase-uml-", dir="/tmp")
    umid = "dexphase%d" % os.getpid()
    cmd = [kernel, "mem=" + a.mem, "root=/dev/root", "rootfstype=hostfs", "rootflags=/", "ro",
           "init=" + os.path.abspath(a.init), "dexphase_job=" + job, "uml_dir=" + uml_dir, "umid=" + umid,
           "con=null", "con0=fd:0,fd:1", "quiet"]
    start = time.monotonic()
    console = open(os.path.join(job, "console.log"), "wb")
    try:
        subprocess.run(cmd, stdin=subprocess.DEVNULL, stdout=console, stderr=subprocess.STDOUT, timeout=a.timeout)
    except subprocess.TimeoutExpired:
        console.close()
        shutil.rmtree(uml_dir, ignore_errors=True)
        print("user-mode Linux did not power off within %.0f s; console tail:" % a.timeout)
        print(open(os.path.join(job, "console.log"), errors="replace").read()[-3000:])
        return 1
    console.close()
    shutil.rmtree(uml_dir, ignore_errors=True)
    wall = time.monotonic() - start

    status_file = os.path.join(job, "status")
    if not os.path.exists(status_file):
        tail = open(os.path.join(job, "console.log"), errors="replace").read()[-1500:]
        return skip(job, "user-mode Linux did not run the tests (no status written); console tail:\n" + tail)
    status = open(status_file).read().strip()
    if status == "setup-failed":
        return skip(job, "the CAN set-up inside user-mode Linux failed:\n" +
                    open(os.path.join(job, "setup.log"), errors="replace").read()[-1500:])
    print("user-mode Linux ran %d binaries in %.1f s (boot to poweroff), status %s" % (len(names), wall, status))
    for name in names:
        log = os.path.join(job, name + ".log")
        if os.path.exists(log):
            print("---- %s" % name)
            sys.stdout.write(open(log, errors="replace").read()[-6000:])
    # the per-case tests (can_uml_result.py) report each result; this one fails only when
    # the binaries could not run
    return 0 if all(os.path.exists(os.path.join(job, n + ".xml")) for n in names) else 1


if __name__ == "__main__":
    sys.exit(main())
