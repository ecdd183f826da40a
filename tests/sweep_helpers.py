"""Small sweeps for the sweep tests: a cheap base run-up and sweep files written to tmp."""

from __future__ import annotations

import copy
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import tomllib
from contextlib import contextmanager
from pathlib import Path

import tomli_w

from .conftest import SCENARIOS


def write_base(folder: Path, **simulation) -> Path:
    """The Table 3 rotor's run-up scenario, shortened to 0 -> 6000 rpm in 0.2 s (4 modes per plane).

    Ten revolutions, enough for the order tracking's 4-revolution window; a fraction of a
    second of CPU per case, so that sweeps of a dozen cases stay short; the physics is that
    of ``scenarios/runup_general_rotor.toml``.
    """
    data = tomllib.loads((SCENARIOS / "runup_general_rotor.toml").read_text())
    data = copy.deepcopy(data)
    data["simulation"].update({"stop_rpm": 6000.0, "duration": 0.2, "modes": 4, "sample_rate": 1000.0, "outputs": [1, 8]})
    data["simulation"].update(simulation)
    path = folder / "base.toml"
    path.write_text("# base of the sweep tests\n" + tomli_w.dumps(data))
    return path


def write_sweep(folder: Path, body: str, name: str = "sweep.toml", **simulation) -> Path:
    write_base(folder, **simulation)
    path = folder / name
    path.write_text('base = "base.toml"\n' + body)
    return path


#: A grid crossed with seeded draws: zipped bearing stiffnesses x 3 draws = 6 cases, every
#: analysis on each.
MIXED = """
title = "mixed test sweep"
[[grid]]
key = "bearings[1].k"
values = [2.0e7, 4.0e7]
axis = "bearings"
[[grid]]
key = "bearings[2].k"
values = [2.5e7, 5.0e7]
axis = "bearings"
[draws]
samples = 3
seed = 17
[[random]]
key = "disks[1].eccentricity[1]"
distribution = "normal"
mean = 1.0e-5
std = 3.0e-6
[[random]]
key = "loads.unbalance_scale"
distribution = "lognormal"
median = 1.0
sigma = 0.2
[analyses.runup]
[analyses.critical]
count = 4
[analyses.whirl]
speeds_rpm = [3000.0]
count = 3
[analyses.stability]
speeds_rpm = [0.0, 8000.0, 5]
refine = false          # band ends at the grid speeds: the refinement costs most of a case
[analyses.response]
speeds_rpm = [0.0, 4000.0, 21]
nodes = [1, 8]
"""

#: MIXED with a second grid axis, crossed: 2 x 2 x 3 draws = 12 cases.
CROSSED = (
    MIXED
    + """
[[grid]]
key = "simulation.stop_rpm"
values = [5000.0, 6000.0]
"""
)

#: Local clusters without the diagnostics server (bokeh is not a dependency).
NO_DASHBOARD = {"dashboard_address": ":0", "scheduler_kwargs": {"dashboard": False}}


def descendants(pid: int) -> list[int]:
    """Processes started by ``pid`` (its local cluster's workers), from /proc."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _dask(command: str) -> list[str]:
    """The ``dask`` command of this interpreter's environment (or its module form)."""
    exe = Path(sys.executable).with_name("dask")
    if exe.exists():
        return [str(exe), command]
    if shutil.which("dask"):
        return ["dask", command]
    return [sys.executable, "-m", f"distributed.cli.dask_{command}"]


class DaskCluster:
    """A running ``dask scheduler`` and its ``dask worker`` processes (see :func:`dask_cluster`)."""

    def __init__(self, address: str, procs: list[subprocess.Popen], log: Path):
        self.address, self.procs, self.log = address, procs, log


@contextmanager
def dask_cluster(folder: Path, workers: int = 2):
    """A real Dask cluster as a user starts one: ``dask scheduler`` on loopback (port 0: it picks a
    free port and writes its address to a scheduler file) and ``workers`` single-threaded
    ``dask worker`` processes; stopped at the end (SIGTERM, then SIGKILL of what is left: only
    the processes started here, by their ids), also when the block fails."""
    scheduler_file = folder / "scheduler.json"
    log_path = folder / "cluster.log"
    log = open(log_path, "w")
    procs: list[subprocess.Popen] = []
    try:
        procs.append(
            subprocess.Popen(
                [*_dask("scheduler"), "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                 "--scheduler-file", str(scheduler_file)],
                stdout=log, stderr=subprocess.STDOUT,
            )
        )  # fmt: skip
        t_end = time.monotonic() + 120
        while not (scheduler_file.exists() and scheduler_file.stat().st_size):
            assert procs[0].poll() is None and time.monotonic() < t_end, log_path.read_text()
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(workers):
            procs.append(
                subprocess.Popen(
                    [*_dask("worker"), "--scheduler-file", str(scheduler_file), "--host", "127.0.0.1", "--nthreads", "1",
                     "--nworkers", "1", "--no-dashboard", "--name", f"worker-{i}"],
                    stdout=log, stderr=subprocess.STDOUT,
                )
            )  # fmt: skip
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=120)
        yield DaskCluster(address, procs, log_path)
    finally:
        family = [pid for p in procs for pid in descendants(p.pid)]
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
