"""A sweep on a real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes.

Started here on loopback (port 0: the scheduler picks a free port and writes its address
to a scheduler file), used through ``rotorsim sweep --scheduler ADDRESS`` as a user points
the command at a cluster, and stopped at the end, also when the test fails.  Reference:
the same cases in a plain loop in this process (to the last bit), and each case's MCAP log
(``[keep] mcap = true``, written by the workers) read back with the peaks of its row.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from rotorsim.mcaplog import read_run
from rotorsim.sweep import load_sweep
from rotorsim.sweep.runner import run_serial
from rotorsim.sweep.store import read_results, to_table

from .sweep_helpers import write_sweep
from .test_sweep_faults import _descendants
from .test_sweep_run import rows_equal

SWEEP = """
title = "on a dask scheduler"
[[grid]]
key = "bearings[1].k"
log_range = [2.0e7, 8.0e7, 3]
[[grid]]
key = "loads.unbalance_scale"
values = [0.5, 2.0]
[analyses.runup]
[analyses.critical]
count = 2
[keep]
mcap = true
"""


def _dask(command: str) -> list[str]:
    """The ``dask`` command of this interpreter's environment (or its module form)."""
    exe = Path(sys.executable).with_name("dask")
    if exe.exists():
        return [str(exe), command]
    if shutil.which("dask"):
        return ["dask", command]
    return [sys.executable, "-m", f"distributed.cli.dask_{command}"]


def test_sweep_through_scheduler_address(tmp_path):
    path = write_sweep(tmp_path, SWEEP)
    scheduler_file = tmp_path / "scheduler.json"
    log = open(tmp_path / "cluster.log", "w")
    procs: list[subprocess.Popen] = []
    try:
        procs.append(
            subprocess.Popen(
                [
                    *_dask("scheduler"),
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(scheduler_file),
                ],
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        )
        t_end = time.monotonic() + 120
        while not (scheduler_file.exists() and scheduler_file.stat().st_size):
            assert procs[0].poll() is None and time.monotonic() < t_end, (tmp_path / "cluster.log").read_text()
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(
                subprocess.Popen(
                    [*_dask("worker"), "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1", "--nthreads", "1",
                     "--nworkers", "1", "--no-dashboard", "--name", f"worker-{i}"],
                    stdout=log, stderr=subprocess.STDOUT,
                )
            )  # fmt: skip
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "rotorsim.cli",
                "sweep",
                str(path),
                "--out",
                str(tmp_path / "out"),
                "--scheduler",
                address,
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert proc.returncode == 0, proc.stderr + (tmp_path / "cluster.log").read_text()
        info = json.loads(proc.stdout)
        assert info["workers"] == 2 and info["ran"] == 6 and info["counts"] == {"ok": 6}
        assert all(p.poll() is None for p in procs)  # the cluster is still up: the sweep left it alone
    finally:
        family = [pid for p in procs for pid in _descendants(p.pid)]
        for p in reversed(procs):
            p.send_signal(signal.SIGTERM)
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(10)
        for pid in family:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        log.close()
    sweep = load_sweep(path)
    table = read_results(tmp_path / "out")
    rows_equal(table, to_table(run_serial(sweep), sweep.keys))
    for r in table.to_pylist():
        run = read_run(tmp_path / "out" / "logs" / f"case-{r['case']:06d}.mcap")
        assert run.complete and run.summary["status"] == "ok"
        assert [p["amplitude_m"] for p in run.summary["peaks"]] == [r["runup_node1_peak_m"], r["runup_node8_peak_m"]]
