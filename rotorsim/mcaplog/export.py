"""What ``rotorsim replay`` makes of a run: a CSV table and a short summary."""

from __future__ import annotations

import os

import numpy as np

from rotorsim import safeio
from rotorsim.results import BEARING_VARIABLES, NODE_VARIABLES, VARIABLES, SimulationResult, csv_columns

from .reader import ReplayedRun

__all__ = ["csv_columns", "export_csv", "summarize"]


def export_csv(run: ReplayedRun | SimulationResult, path: str | os.PathLike) -> None:
    """Write one row per sample, with a header line of :func:`csv_columns`.

    Values are written with 17 significant digits, so they read back to the same float64. SI
    units as in :mod:`rotorsim.results`. The file is written through
    :func:`rotorsim.safeio.atomic_output`: it appears complete or not at all, and an
    interrupted or failing export leaves the previous file (raising
    :class:`~rotorsim.safeio.OutputError` that says so for a failing disk).
    """
    result = run.result if isinstance(run, ReplayedRun) else run
    blocks = [getattr(result, name)[:, None] for name in VARIABLES]
    for motion in (result.stationary, result.rotating):
        stacked = np.stack([getattr(motion, name) for name in NODE_VARIABLES], axis=-1)  # (k, nodes, vars)
        blocks.append(stacked.reshape(result.samples, -1))
    stacked = np.stack([getattr(result, "bearing_" + name) for name in BEARING_VARIABLES], axis=-1)
    blocks.append(stacked.reshape(result.samples, -1))
    table = np.hstack(blocks) if result.samples else np.zeros((0, len(csv_columns(result.nodes, result.bearing_nodes))))
    header = ",".join(csv_columns(result.nodes, result.bearing_nodes))
    with safeio.atomic_output(path) as out, open(out.temporary, "w", encoding="utf-8", newline="\n") as f:
        np.savetxt(f, table, fmt="%.17g", delimiter=",", header=header, comments="")


def summarize(replayed: ReplayedRun) -> dict:
    """Short description of a replayed run for ``rotorsim replay``.

    ``status`` is the summary's status, or ``"incomplete"`` when the run did not finish.
    """
    result = replayed.result
    return {
        "scenario_name": replayed.scenario_name,
        "status": result.status if replayed.summary is not None else "incomplete",
        "samples": result.samples,
        "t_start": float(result.t[0]) if result.samples else None,
        "t_end": float(result.t[-1]) if result.samples else None,
        "complete": replayed.complete,
        "problems": list(replayed.problems),
    }
