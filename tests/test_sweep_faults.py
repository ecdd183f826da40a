"""Faults during sweeps: cases that raise or hang, a worker killed, the driver interrupted.

The reference for every case that does finish is the same case in a plain loop in this
process (bit-identical, see test_sweep_run.py); the invariants are those of the issue:
every case has exactly one row, a failing case records a one-line error and never stops
the sweep, a case past its time limit is stopped and recorded, a killed worker's cases are
run again, and an interrupted driver keeps what finished and ``--resume`` runs only the
rest.  The processes killed here are ones this test started, by their ids.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rotorsim.sweep import load_sweep
from rotorsim.sweep.case import CaseTimeout, prepare, run_case, time_limit
from rotorsim.sweep.runner import run_serial, run_sweep
from rotorsim.sweep.store import read_results, to_table

from .sweep_helpers import NO_DASHBOARD, write_sweep
from .sweep_helpers import descendants as _descendants
from .test_sweep_run import rows_equal


def test_time_limit_interrupts_a_python_loop():
    n = 0
    with pytest.raises(CaseTimeout):
        with time_limit(0.2):
            while True:
                n += 1
    assert n > 0


def test_time_limit_does_not_fire_after_its_block():
    with time_limit(0.05):
        pass
    t_end = time.monotonic() + 0.3
    while time.monotonic() < t_end:  # past the limit, outside the block: nothing is raised
        pass


FAULTY = """
title = "faulty cases"
[[grid]]
key = "bearings[1].k"
values = [3.3e7, -1.0, 3.3e7, 2.0e7, 3.3e7]
axis = "case"
[[grid]]
key = "simulation.duration"
values = [0.1, 0.1, 600.0, 0.1, 0.1]
axis = "case"
[[grid]]
key = "simulation.sample_rate"
values = [1000.0, 1000.0, 50.0, 1000.0, 1000.0]
axis = "case"
[[grid]]
key = "simulation.modes"
values = [4, 4, 4, 4, 99]
axis = "case"
[analyses.runup]
[analyses.critical]
count = 2
[run]
time_limit_s = 5.0
"""


def test_cases_that_raise_or_hang_are_recorded_and_the_sweep_goes_on(tmp_path):
    """Case 1 is refused by the loader, case 2 runs 600 s of simulated time (far past 5 s), case 4
    asks for more modes than the mesh has: each records why, the others are exact.  solve_ivp
    (DOP853): the default Magnus maps would finish case 2 within the limit."""
    sweep = load_sweep(write_sweep(tmp_path, FAULTY, method="DOP853"))
    run = run_sweep(sweep, tmp_path / "out", workers=2)
    rows = read_results(run.table).to_pylist()
    assert [r["case"] for r in rows] == [0, 1, 2, 3, 4]
    assert [r["status"] for r in rows] == ["ok", "error", "timeout", "ok", "error"]
    assert "[case 1]: bearings[1].k: must be >= 0, got -1.0" in rows[1]["error"]
    assert rows[2]["error"] == "runup: passed the time limit of 5 s per case"
    assert rows[4]["error"].startswith("runup: ") and "simulation.modes: must be 0 (full model) .. 16" in rows[4]["error"]
    assert all("\n" not in r["error"] for r in rows)
    assert all(rows[i].get("critical_1_rpm") is None for i in (1, 2, 4))  # the analyses after the failing one did not run
    base = prepare(sweep)
    for i in (0, 3):
        direct = to_table([run_case(base, i)], sweep.keys)
        rows_equal(read_results(run.table).slice(i, 1), direct)


@pytest.fixture
def client2():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, **NO_DASHBOARD, silence_logs=logging.CRITICAL) as cluster,
        Client(cluster) as client,
    ):
        yield client


RUNUPS = """
title = "run-ups"
[[grid]]
key = "simulation.stop_rpm"
range = [2000.0, 4000.0, {n}]
[[grid]]
key = "simulation.duration"
values = [0.3]
[analyses.runup]
"""


@pytest.mark.slow  # a worker process killed and replaced: ~30 s (the raise-or-hang test above stays in the default run)
def test_a_worker_killed_mid_sweep(tmp_path, client2):
    """SIGKILL a worker while it runs a case: that case runs again elsewhere, every case has one row."""
    sweep = load_sweep(write_sweep(tmp_path, RUNUPS.format(n=6)))
    pids = client2.run(os.getpid)
    killed: dict = {}
    rows_seen: list[int] = []

    def on_row(row):
        rows_seen.append(row["case"])
        if killed:
            return
        for addr, keys in client2.processing().items():
            cases = [k for k in keys if str(k).startswith("rotorsim-case-")]
            if cases and addr in pids:
                killed["case"] = int(str(cases[0]).split("-")[2])
                killed["pid"] = pids[addr]
                os.kill(pids[addr], signal.SIGKILL)
                return

    run = run_sweep(sweep, tmp_path / "out", client=client2, on_row=on_row)
    assert killed, "no case was running on a worker when a row arrived"
    assert sorted(rows_seen) == list(range(6))  # each case delivered once: none lost, none twice
    table = read_results(run.table)
    rows = table.to_pylist()
    assert [r["case"] for r in rows] == list(range(6)) and all(r["status"] == "ok" for r in rows)
    assert killed["pid"] not in client2.run(os.getpid).values()  # the worker did die (the nanny restarted it)
    rows_equal(table, to_table(run_serial(sweep), sweep.keys))


def _rows_on_disk(out: Path) -> int:
    import pyarrow.parquet as pq

    n = 0
    for f in sorted((out / "parts").glob("part-*.parquet")):
        try:
            n += pq.read_metadata(f).num_rows
        except OSError:  # renamed away while we looked
            pass
    return n


def _start(args, env):
    return subprocess.Popen(
        [sys.executable, "-m", "rotorsim.cli", "sweep", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )


def _wait_rows(proc, out: Path, rows: int, timeout_s: float = 300.0) -> None:
    t_end = time.monotonic() + timeout_s
    while _rows_on_disk(out) < rows:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < t_end, "the sweep wrote no rows"
        time.sleep(0.1)


@pytest.mark.slow  # three CLI runs killed, interrupted and resumed: ~40 s
def test_driver_killed_interrupted_and_resumed(tmp_path):
    """SIGKILL the driver (parts on disk survive), resume and Ctrl-C it, resume to the end.

    Each case must outlast the store's flush period (rows reach the disk within FLUSH_S = 1 s):
    with the default Magnus maps a 0.3 s run-up takes about 0.1 s and all nine cases were on disk
    before the first kill (a CI failure, "assert 9 < 9").  2 s of simulated time through solve_ivp
    (DOP853) takes about 1 s per case here."""
    path = write_sweep(tmp_path, RUNUPS.format(n=9).replace("values = [0.3]", "values = [2.0]"), method="DOP853")
    out = tmp_path / "out"
    env = dict(os.environ)
    args = [str(path), "--out", str(out), "--workers", "1", "--json"]

    first = _start(args, env)
    procs = [first]
    try:
        _wait_rows(first, out, 2)
        family = _descendants(first.pid)
        first.kill()
        first.wait(60)
        for pid in family:  # its worker processes, orphaned by the SIGKILL
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        kept = _rows_on_disk(out)
        assert 2 <= kept < 9 and not (out / "results.parquet").exists()

        second = _start([*args, "--resume"], env)
        procs.append(second)
        _wait_rows(second, out, kept + 2)
        second.send_signal(signal.SIGINT)
        stdout, stderr = second.communicate(timeout=120)
        assert second.returncode == 130, stderr
        assert "sweep interrupted" in stderr and "--resume" in stderr
        after_interrupt = read_results(out / "results.parquet").to_pylist()  # written on the way out
        assert len(after_interrupt) >= kept + 2 and len({r["case"] for r in after_interrupt}) == len(after_interrupt)

        third = _start([*args, "--resume"], env)
        procs.append(third)
        stdout, stderr = third.communicate(timeout=600)
        assert third.returncode == 0, stderr
        info = json.loads(stdout)
        assert info["skipped"] == len(after_interrupt) and info["ran"] == 9 - len(after_interrupt)
    finally:
        for p in procs:
            if p.poll() is None:
                for pid in _descendants(p.pid):
                    try:
                        os.kill(pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                p.kill()
                p.wait(30)
    table = read_results(out / "results.parquet")
    assert [r["case"] for r in table.to_pylist()] == list(range(9))
    assert not list((out / "parts").glob("*.parquet"))
    sweep = load_sweep(path)
    rows_equal(table, to_table(run_serial(sweep), sweep.keys))
