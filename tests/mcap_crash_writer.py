"""Synthetic runs for the MCAP tests, and a writer process to be killed.

``python tests/mcap_crash_writer.py OUT.mcap`` records an endless run (1 kHz, blocks of
20 samples) with :class:`rotorsim.mcaplog.RunRecorder` and prints ``<samples> <t>`` to
stdout after every block, so a test can SIGKILL it mid-run and know how far it got. The
values are :func:`indexed_run`, an exact function of the sample index, so the test can
regenerate what the child wrote without sharing its memory.

The test modules load this file by path (it is not a package module).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rotorsim.mcaplog import RunRecorder  # noqa: E402
from rotorsim.results import NODE_VARIABLES, NodeMotion, SimulationResult  # noqa: E402

NODES = (2, 5, 9)
BEARING_NODES = (2, 9)
DT = 1e-3
BLOCK = 20
SCENARIO = '# synthetic run for the MCAP tests\n[rotor]\nname = "synthetic"\n'


def _columns(i0: int, i1: int, salt: int, width: int) -> np.ndarray:
    """Pseudo-random values in [-1, 1) that depend only on (sample index, salt, column)."""
    i = np.arange(i0, i1, dtype=np.uint64)[:, None]
    c = np.arange(width, dtype=np.uint64)[None, :] + np.uint64(salt * 16)
    h = (i * np.uint64(2654435761) + c * np.uint64(40503) + np.uint64(12345)) % np.uint64(2**32)
    return h.astype(np.float64) / 2.0**31 - 1.0


def indexed_run(i0: int, i1: int, nodes=NODES, bearing_nodes=BEARING_NODES) -> SimulationResult:
    """Samples ``i0 .. i1-1`` of the endless run: t = i·DT, everything else hashed from i."""
    n_nodes, n_bear = len(nodes), len(bearing_nodes)
    t = np.arange(i0, i1) * DT
    motions = [
        NodeMotion(*(1e-4 * _columns(i0, i1, 10 * frame + k, n_nodes) for k in range(len(NODE_VARIABLES)))) for frame in (1, 2)
    ]
    return SimulationResult(
        t=t,
        speed=100.0 + _columns(i0, i1, 1, 1)[:, 0],
        angle=100.0 * t,
        acceleration=_columns(i0, i1, 2, 1)[:, 0],
        stationary=motions[0],
        rotating=motions[1],
        bearing_fy=1e3 * _columns(i0, i1, 3, n_bear),
        bearing_fz=1e3 * _columns(i0, i1, 4, n_bear),
        nodes=tuple(nodes),
        bearing_nodes=tuple(bearing_nodes),
    )


def random_run(samples: int, nodes, bearing_nodes, seed: int = 0) -> SimulationResult:
    """Random values with irregular time steps and special floats (±inf, nan, -0, subnormals)."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, samples))

    def a(*shape):
        x = rng.standard_normal(shape) * 10.0 ** rng.integers(-12, 6, shape)
        flat = x.reshape(-1)
        specials = [np.inf, -np.inf, np.nan, -0.0, 5e-324, -1e308]
        flat[rng.choice(flat.size, len(specials), replace=False)] = specials
        return x

    n, b = len(nodes), len(bearing_nodes)
    return SimulationResult(
        t=t,
        speed=a(samples),
        angle=a(samples),
        acceleration=a(samples),
        stationary=NodeMotion(a(samples, n), a(samples, n), a(samples, n), a(samples, n)),
        rotating=NodeMotion(a(samples, n), a(samples, n), a(samples, n), a(samples, n)),
        bearing_fy=a(samples, b),
        bearing_fz=a(samples, b),
        nodes=tuple(nodes),
        bearing_nodes=tuple(bearing_nodes),
    )


def block_args(result: SimulationResult, start: int, stop: int) -> tuple:
    """Arguments of ``RunRecorder.write_block`` for samples ``start .. stop-1`` of ``result``."""
    s = slice(start, stop)
    return (
        result.t[s],
        result.speed[s],
        result.angle[s],
        result.acceleration[s],
        NodeMotion(*(getattr(result.stationary, n)[s] for n in NODE_VARIABLES)),
        NodeMotion(*(getattr(result.rotating, n)[s] for n in NODE_VARIABLES)),
        result.bearing_fy[s],
        result.bearing_fz[s],
    )


def main(path: str) -> None:
    with RunRecorder(
        path,
        nodes=NODES,
        bearing_nodes=BEARING_NODES,
        metadata={"rotorsim_version": "test", "purpose": "killed mid-run"},
        scenario_name="synthetic.toml",
        scenario_text=SCENARIO,
    ) as recorder:
        i = 0
        while True:
            recorder.write_block(*block_args(indexed_run(i, i + BLOCK), 0, BLOCK))
            i += BLOCK
            sys.stdout.write(f"{i} {(i - 1) * DT!r}\n")
            sys.stdout.flush()
            time.sleep(0.0005)  # a simulation takes time between output blocks


if __name__ == "__main__":
    main(sys.argv[1])
