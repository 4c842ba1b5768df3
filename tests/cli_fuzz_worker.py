"""A long-lived, memory-capped process that runs ``acausal`` command lines for the fuzzing test.

One process serves every example, so each command line pays no interpreter,
sympy or numba start-up. The address space is capped a fixed amount above what
the imports take, so an input that makes the tool allocate without bound fails
here (MemoryError, reported as a traceback) instead of taking the machine. The
test process enforces the time limit by killing this one.

Protocol: one JSON request a line on stdin, ``{"argv": [...], "cwd": "..."}``;
one reply a line on stdout, after :data:`REPLY` (anything else the tool or
numba writes to the real stdout is skipped by the reader):
``{"code": int | None, "stdout": str, "stderr": str, "traceback": str | None}``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import sys
import traceback

REPLY = "@@acausal-fuzz-reply "
#: What a reply keeps of each stream: enough to read an error, bounded.
KEPT_CHARACTERS = 4000


def _address_space_bytes() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize in /proc/self/status")


def _run(argv: list[str]) -> dict:
    from acausal.cli import main

    stdout, stderr = io.StringIO(), io.StringIO()
    reply = {"code": None, "traceback": None}
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            reply["code"] = main(argv)
    except SystemExit as exit:  # argparse's usage errors
        reply["code"] = exit.code if isinstance(exit.code, int) else 0
    except BaseException:  # anything else escaping main is what the test looks for
        reply["traceback"] = traceback.format_exc()[-KEPT_CHARACTERS:]
    reply["stdout"] = stdout.getvalue()[-KEPT_CHARACTERS:]
    reply["stderr"] = stderr.getvalue()[-KEPT_CHARACTERS:]
    return reply


def main() -> None:
    headroom = int(sys.argv[1]) * 2**20
    # Everything a command may import, before the cap, so the cap measures the inputs.
    import acausal.cli  # noqa: F401
    import acausal.diagnose.diagnosis  # noqa: F401
    import acausal.optimise.runner  # noqa: F401

    limit = _address_space_bytes() + headroom
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    for line in sys.stdin:
        request = json.loads(line)
        os.chdir(request["cwd"])
        reply = _run(request["argv"])
        sys.stdout.write(REPLY + json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
