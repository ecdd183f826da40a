"""A warm ``rotorsim`` command line for the interrupt tests: one process that has imported
rotorsim, numpy, scipy, matplotlib and pythonfmu, and forks a child per command.

A cold ``python -m rotorsim.cli`` spends most of a second importing scipy; forking a process
that has done so already gives the interrupt tests hundreds of real processes, each running
the real entry point :func:`rotorsim.cli.main` with Python's own SIGINT handler and the
command line's SIGTERM handler, that the test signals (SIGINT, SIGTERM, SIGKILL) at any
moment. The cold start itself is covered by the tests that run ``python -m rotorsim.cli``.

Protocol, one JSON object per line on stdin and stdout:

- ``{"run": [args...], "cwd": DIR, "out": FILE, "err": FILE, "fsize": N}`` forks a child that
  runs ``rotorsim args...`` in DIR with stdout and stderr to those files (and, with ``fsize``, a
  file-size limit of N bytes); answers ``{"pid": PID}``;
- ``{"wait": PID}`` waits for that child; answers ``{"status": S}``: the exit status, or minus
  the signal number that ended it (as ``subprocess`` does).

Usage: ``ForkServer()`` from a test (see :class:`ForkServer`).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _child(request: dict) -> None:
    """In the forked child: become ``rotorsim ARGS`` and never return."""
    code = 1
    try:
        os.chdir(request["cwd"])
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        for fd, name in ((1, "out"), (2, "err")):
            target = os.open(request[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(target, fd)
            os.close(target)
        sys.stdin = open(0, closefd=False)  # noqa: SIM115
        sys.stdout = open(1, "w", closefd=False, buffering=1)  # noqa: SIM115
        sys.stderr = open(2, "w", closefd=False, buffering=1)  # noqa: SIM115
        # As a fresh interpreter has them (the server's may be ignored when started from a script).
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        if request.get("fsize") is not None:  # a file-size limit: write() then fails with EFBIG
            import resource

            resource.setrlimit(resource.RLIMIT_FSIZE, (request["fsize"], request["fsize"]))
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        from rotorsim import cli

        code = cli.main(request["run"])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        traceback.print_exc()
        code = 1
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def serve() -> None:
    # Everything the commands import, once.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import pythonfmu.builder  # noqa: F401
    import scipy.integrate  # noqa: F401
    import scipy.linalg  # noqa: F401

    from rotorsim import cli, fmubuild, mcaplog, runs  # noqa: F401
    from rotorsim.analysis import critical, modal  # noqa: F401

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C in the terminal is for the test, not the server
    out = sys.stdout
    for line in sys.stdin:
        request = json.loads(line)
        if "run" in request:
            out.flush()
            pid = os.fork()
            if pid == 0:
                _child(request)
            answer = {"pid": pid}
        else:
            _, status = os.waitpid(request["wait"], 0)
            answer = {"status": os.waitstatus_to_exitcode(status)}
        out.write(json.dumps(answer) + "\n")
        out.flush()


class ForkServer:
    """The server as seen from a test: ``start(args, cwd)`` → pid, ``wait(pid)`` → status."""

    def __init__(self):
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
        self.proc = subprocess.Popen(
            [sys.executable, __file__], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT
        )

    def _ask(self, request: dict) -> dict:
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the fork server died")
        return json.loads(line)

    def start(self, args, cwd, out, err, fsize: int | None = None) -> int:
        request = {"run": [str(a) for a in args], "cwd": str(cwd), "out": str(out), "err": str(err), "fsize": fsize}
        return self._ask(request)["pid"]

    def wait(self, pid: int) -> int:
        return self._ask({"wait": pid})["status"]

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


if __name__ == "__main__":
    serve()
