"""Small sweeps for the sweep tests: a cheap base run-up and sweep files written to tmp."""

from __future__ import annotations

import copy
import tomllib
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
