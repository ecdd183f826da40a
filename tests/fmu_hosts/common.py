"""Helpers of the FMU tests: build the FMUs once per test module, run a host script in a subprocess.

Each FMU test runs its importer in a subprocess: the FMU lives inside the importer's
Python (pythonfmu), so a crash or a leaked module must not take pytest with it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HOSTS = Path(__file__).resolve().parent
SCENARIO = ROOT / "fmu" / "scenarios" / "general_rotor_runup.toml"


def env() -> dict:
    """The subprocess environment: single-threaded BLAS (small matrices; 2 shared cores)."""
    e = dict(os.environ)
    e.setdefault("OPENBLAS_NUM_THREADS", "1")
    e["PYTHONPATH"] = os.pathsep.join([str(ROOT), e.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return e


def build(directory: Path, scenario: Path = SCENARIO, name: str = "Rotor.fmu", drive: bool = False) -> Path:
    """Build an FMU with the CLI's build helper in a subprocess; returns its path."""
    out = Path(directory) / name
    args = ["--drive-example", "-o", str(out)] if drive else [str(scenario), "-o", str(out)]
    run = subprocess.run(
        [sys.executable, "-m", "rotorsim.fmubuild", *args], capture_output=True, text=True, env=env(), timeout=120
    )
    assert run.returncode == 0, run.stderr
    return out


def run_host(script: str, *args, timeout: float = 120) -> dict:
    """Run tests/fmu_hosts/SCRIPT in a fresh Python; it prints one JSON object as its last line."""
    run = subprocess.run(
        [sys.executable, str(HOSTS / script), *map(str, args)], capture_output=True, text=True, env=env(), timeout=timeout
    )
    assert run.returncode == 0, (
        f"{script} exited with {run.returncode}\nstdout:\n{run.stdout[-3000:]}\nstderr:\n{run.stderr[-3000:]}"
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


def reference(scenario: Path = SCENARIO, **overrides):
    """`rotorsim simulate` of the scenario, as the CLI runs it (the run settings of [simulation])."""
    from rotorsim.assembly import assemble
    from rotorsim.scenario import load, run_settings
    from rotorsim.simulate import simulate

    sc = load(scenario)
    rs = run_settings(sc)
    kwargs = dict(
        sample_rate=rs.sample_rate, modes=rs.modes, loads=rs.loads, solver=rs.solver, initial=rs.initial, nodes=rs.nodes
    )
    kwargs.update(overrides)
    duration = kwargs.pop("duration", rs.duration)
    kin = kwargs.pop("kinematics", rs.kinematics)
    return simulate(assemble(sc.rotor), kin, duration, **kwargs)


def relative(a, b) -> float:
    """max |a − b| / max |b|: the error relative to the channel's range (pointwise is meaningless at zero crossings)."""
    import numpy as np

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / np.abs(b).max())
