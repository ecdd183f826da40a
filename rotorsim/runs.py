"""Run a scenario's [simulation] table, optionally recorded to MCAP as it goes.

The library call behind ``rotorsim simulate SCENARIO --out run.mcap`` and ``rotorsim demo``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from .assembly import assemble
from .orders import order_summary
from .results import SimulationResult
from .scenario import Scenario, run_settings
from .simulate import Progress, simulate
from .system import System


def run_summary(result: SimulationResult) -> dict:
    """The summary of a run: what ``--json`` prints and the log's final metadata record holds.

    ``peaks`` are the raw stationary radii (static sag and transients included,
    :meth:`SimulationResult.peaks`); ``orders`` holds the tracking window and the 1× and
    2× order-tracked peaks per node (amplitude, speed, phase; :func:`rotorsim.orders.order_summary`).
    ``integration`` says how the run was integrated: the modes per plane actually used (also
    when ``modes = "auto"`` chose them), the solve_ivp method where solve_ivp ran, and per
    stretch of time the propagator picked (docs/time-integration.md).
    """
    info = result.info or {}
    return {
        "status": result.status,
        "samples": result.samples,
        "t_end_s": float(result.t[-1]) if result.samples else 0.0,
        "peaks": result.peaks(),
        "orders": order_summary(result),
        "message": result.message,
        "integration": {
            "modes": info.get("modes"),
            "method": info.get("method"),
            "ivp_method": info.get("ivp_method"),
            "stretches": info.get("stretches", []),
        },
    }


def run_scenario(
    scenario: Scenario,
    *,
    modes: int | None = None,
    out: str | os.PathLike | None = None,
    progress: Callable[[Progress], None] | None = None,
    system: System | None = None,
) -> SimulationResult:
    """Simulate ``scenario``'s [simulation] table; with ``out``, record it to that MCAP file.

    The log is written block by block while the run goes (one block per solver segment),
    ends with the :func:`run_summary` record when the run returns, and is closed without
    it (and stays readable) when anything interrupts the run: an exception, Ctrl-C or a
    SIGTERM turned into an exception by the caller.

    Parameters
    ----------
    scenario : Scenario
    modes : int, optional
        Overrides ``simulation.modes`` (0 = full model).
    out : path, optional
        MCAP file to write.
    progress : callable, optional
        Progress callback (see :func:`rotorsim.simulate.simulate`).
    system : System, optional
        The assembled rotor, if the caller has it already.
    """
    rs = run_settings(scenario)
    system = assemble(scenario.rotor) if system is None else system
    modes = rs.modes if modes is None else modes
    kwargs = dict(
        sample_rate=rs.sample_rate,
        modes=modes,
        loads=rs.loads,
        solver=rs.solver,
        initial=rs.initial,
        amplitude_limit=rs.amplitude_limit,
        nodes=rs.nodes,
        progress=progress,
    )
    if out is None:
        return simulate(system, rs.kinematics, rs.duration, **kwargs)

    from .mcaplog import RunRecorder, run_metadata

    with RunRecorder(
        out,
        nodes=tuple(rs.nodes or system.user_nodes),
        bearing_nodes=tuple(b.node for b in system.bearings),
        metadata=run_metadata(scenario, rs, modes),
        scenario_name=Path(scenario.path).name,
        scenario_text=scenario.text,
    ) as rec:

        def sink(b: SimulationResult) -> None:
            rec.write_block(b.t, b.speed, b.angle, b.acceleration, b.stationary, b.rotating, b.bearing_fy, b.bearing_fz)

        result = simulate(system, rs.kinematics, rs.duration, sink=sink, **kwargs)
        rec.finish(run_summary(result))
    return result
