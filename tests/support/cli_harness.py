"""What the command-line tests share (tests/*_test.py that run `dexphase` as a user does):
the failure of a case, expectations that show the program's output when they fail, the
runner, and the entry point that runs one case in a work folder of its own.

Every script is called as  SCRIPT DEXPHASE SOURCE_DIR WORK_DIR CASE [EXTRA...]
and exits 0 (passed), 1 (failed), 2 (bad arguments, unknown case) or 77 (skipped, the
reason printed: ctest's SKIP_RETURN_CODE)."""
import os
import shutil
import subprocess


class Failure(Exception):
    pass


class Skip(Exception):
    """The case cannot run here (its message says why): exit SKIP."""


SKIP = 77


def _detail(p):
    if isinstance(p, subprocess.CompletedProcess):
        return f"\n--- stdout\n{p.stdout}--- stderr\n{p.stderr}"
    if isinstance(p, dict):  # a started process's collected output (hil_dds_test.finish)
        return f"\n--- stdout\n{p['out']}\n--- stderr\n{p['err']}"
    return f"\n{p}"


def expect(cond, what, *shown):
    """Fail the case with `what` and the output of each of `shown` (a CompletedProcess, a
    dict with 'out' and 'err', or any text) when `cond` is false."""
    if not cond:
        raise Failure(what + "".join(_detail(p) for p in shown if p is not None))


def expect_exit(p, code):
    expect(p.returncode == code, f"expected exit {code}, got {p.returncode}", p)


def run(dexphase, args, timeout, **kwargs):
    """`dexphase ARGS...`, its output captured; the command line and exit code printed."""
    p = subprocess.run([dexphase, *args], capture_output=True, text=True, timeout=timeout, **kwargs)
    print("$ dexphase " + " ".join(args) + f"  -> exit {p.returncode}")
    return p


def main(argv, doc, lookup, names, setup, extra_args=0, cleanup=None):
    """Run the case argv[4]: `lookup(case)` gives its function (None: unknown; `names` are
    listed then). `setup(dexphase, source, work, extra)` receives the absolute paths, the
    case's own empty work folder under WORK_DIR and up to `extra_args` further arguments;
    `cleanup()` runs after the case, passed or not."""
    if not 5 <= len(argv) <= 5 + extra_args:
        print(doc)
        return 2
    case = argv[4]
    fn = lookup(case)
    if fn is None:
        print(f"unknown case {case}; cases: {', '.join(names)}")
        return 2
    # each case in a folder of its own, so cases can run in parallel
    work = os.path.join(os.path.abspath(argv[3]), case.replace(os.sep, "_").replace(":", "_"))
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    setup(os.path.abspath(argv[1]), os.path.abspath(argv[2]), work, argv[5:])
    try:
        fn()
    except Failure as e:
        print(f"FAILED {case}: {e}")
        return 1
    except Skip as e:
        print(f"skipped {case}: {e}")
        return SKIP
    finally:
        if cleanup:
            cleanup()
    print(f"passed {case}")
    return 0
