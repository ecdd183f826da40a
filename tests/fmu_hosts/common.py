"""Helpers of the FMU tests: build FMUs, run a host script in a subprocess, as a user would.

Each FMU test runs its importer in a subprocess: the FMU lives inside the importer's
Python, so a crash or a leaked module must not take pytest with it, and the exit
status is part of what is checked.  The subprocesses get the user's environment
unchanged (no thread pinning, no PYTHONPATH, no PYTHONHOME): the FMU must work in it.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HOSTS = Path(__file__).resolve().parent
SCENARIO = ROOT / "fmu" / "scenarios" / "general_rotor_runup.toml"
PY313 = Path("/root/.pyenv/versions/3.13.0/bin/python3.13")


def env(**extra) -> dict:
    """The user's environment, plus ``extra`` (for a test that pins, say so at the call)."""
    e = dict(os.environ)
    e.update(extra)
    return e


def build(
    directory: Path,
    scenario: Path = SCENARIO,
    name: str = "Rotor.fmu",
    drive_example: bool = False,
    drive: str | None = None,
    python: str | Path = sys.executable,
    extra: tuple[str, ...] = (),
) -> Path:
    """Build an FMU with the CLI (``rotorsim fmu``) of ``python`` in a subprocess; returns its path."""
    out = Path(directory) / name
    args = ["--drive-example", "-o", str(out)] if drive_example else [str(scenario), "-o", str(out)]
    if drive:
        args += ["--drive", drive]
    run = subprocess.run(
        [str(python), "-m", "rotorsim.fmubuild", *args, *extra], capture_output=True, text=True, env=env(), timeout=300
    )
    assert run.returncode == 0, run.stderr
    return out


def run_host(script: str, *args, timeout: float = 300, python: str | Path = sys.executable, **extra_env) -> dict:
    """Run tests/fmu_hosts/SCRIPT in a fresh Python; asserts exit status 0; returns its last line's JSON."""
    run = subprocess.run(
        [str(python), str(HOSTS / script), *map(str, args)],
        capture_output=True,
        text=True,
        env=env(**extra_env),
        timeout=timeout,
    )
    assert run.returncode == 0, (
        f"{script} exited with {run.returncode}\nstdout:\n{run.stdout[-3000:]}\nstderr:\n{run.stderr[-3000:]}"
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


@functools.cache
def python313() -> Path | None:
    """A Python 3.13 with this checkout installed (the test extra), or None.

    $ROTORSIM_PY313 names it (.ci/run makes such a venv from pyenv's 3.13 and sets it);
    pyenv's 3.13 itself is used if rotorsim from this checkout is importable there.
    """
    candidates = [os.environ.get("ROTORSIM_PY313", ""), str(PY313)]
    for c in candidates:
        if c and Path(c).is_file():
            probe = subprocess.run(
                [c, "-c", "import rotorsim, fmpy, sys; print(rotorsim.__file__); assert sys.version_info[:2] == (3, 13)"],
                capture_output=True,
                text=True,
            )
            if probe.returncode == 0 and Path(probe.stdout.strip()).resolve().is_relative_to(ROOT):
                return Path(c)
    return None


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


def value_references(fmu: Path) -> dict[str, int]:
    """name -> value reference, from the FMU's modelDescription."""
    from fmpy import read_model_description

    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
