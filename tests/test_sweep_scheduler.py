"""A sweep on a real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes.

The cluster is the session's (tests/conftest.py dask_scheduler, tests/sweep_helpers.dask_cluster):
started on loopback (port 0: the scheduler picks a free port and writes its address to a
scheduler file) as a user starts one, and stopped at the end of the session, also when a test
fails.  It is used here through ``rotorsim sweep --scheduler ADDRESS`` (rotorsim.cli.main, in this
process) as a user points the command at a cluster.  Reference: the same cases in a plain loop
in this process (to the last bit), and each case's MCAP log (``[keep] mcap = true``, written by
the workers) read back with the peaks of its row.
"""

from __future__ import annotations

import json

from rotorsim.mcaplog import read_run
from rotorsim.sweep import load_sweep
from rotorsim.sweep.runner import run_serial
from rotorsim.sweep.store import read_results, to_table

from .conftest import cli_inprocess
from .sweep_helpers import write_sweep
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


def test_sweep_through_scheduler_address(tmp_path, dask_scheduler, capsys):
    path = write_sweep(tmp_path, SWEEP)
    address = dask_scheduler.address
    assert address.startswith("tcp://127.0.0.1:")
    proc = cli_inprocess(capsys, "sweep", path, "--out", tmp_path / "out", "--scheduler", address, "--json")
    assert proc.returncode == 0, proc.stderr + dask_scheduler.log.read_text()
    info = json.loads(proc.stdout)
    assert info["workers"] == 2 and info["ran"] == 6 and info["counts"] == {"ok": 6}
    assert all(p.poll() is None for p in dask_scheduler.procs)  # the cluster is still up: the sweep left it alone
    sweep = load_sweep(path)
    table = read_results(tmp_path / "out")
    rows_equal(table, to_table(run_serial(sweep), sweep.keys))
    for r in table.to_pylist():
        run = read_run(tmp_path / "out" / "logs" / f"case-{r['case']:06d}.mcap")
        assert run.complete and run.summary["status"] == "ok"
        assert [p["amplitude_m"] for p in run.summary["peaks"]] == [r["runup_node1_peak_m"], r["runup_node8_peak_m"]]
