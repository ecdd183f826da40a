"""Shared fixtures: the paper's two rotors and small closed-form rotors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rotorsim.assembly import assemble
from rotorsim.model import Bearing, Disk, Material, ModelOptions, Rotor, ShaftElement
from rotorsim.scenario import load

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
RPM = 30.0 / math.pi
STEEL = Material("steel", 2.078e11, 7806.0, 0.3)


@pytest.fixture(scope="session")
def uniform_scenario():
    return load(SCENARIOS / "jei_lee_uniform_shaft.toml")


@pytest.fixture(scope="session")
def uniform_system(uniform_scenario):
    return assemble(uniform_scenario.rotor)


@pytest.fixture(scope="session")
def general_scenario():
    return load(SCENARIOS / "jei_lee_general_rotor.toml")


@pytest.fixture(scope="session")
def general_system(general_scenario):
    return assemble(general_scenario.rotor)


@pytest.fixture(scope="session")
def shared_fmu(tmp_path_factory):
    """``shared_fmu(kind)``: the pythonfmu FMU of ``kind``, built once per session by the CLI
    (tests/fmu_hosts/common.build, a subprocess, as users build it) and shared by the FMU tests
    that only read it (importers unzip it elsewhere):

    * "torque": ``Rotor.fmu`` of fmu/scenarios/general_rotor_runup.toml (its [fmu].drive, torque);
    * "kinematic": ``Kinematic.fmu``, the same scenario with ``--drive kinematic``;
    * "drive": ``Drive.fmu``, the ``--drive-example`` PI drive.

    A test about building itself (names, errors, a fresh build) builds its own.
    """
    from tests.fmu_hosts.common import build

    built: dict[str, Path] = {}
    recipes = {
        "torque": dict(name="Rotor.fmu"),
        "kinematic": dict(name="Kinematic.fmu", drive="kinematic"),
        "drive": dict(name="Drive.fmu", drive_example=True),
    }

    def get(kind: str) -> Path:
        if kind not in built:
            built[kind] = build(tmp_path_factory.mktemp(f"shared-fmu-{kind}"), **recipes[kind])
        return built[kind]

    return get


@pytest.fixture(scope="session")
def dask_scheduler(tmp_path_factory):
    """One real Dask cluster for the session: a ``dask scheduler`` and two ``dask worker``
    processes on loopback (tests/sweep_helpers.dask_cluster), shared by the sweep tests that
    use a cluster without being about its lifecycle (test_sweep_run, test_sweep_scheduler);
    the tests of clusters that rotorsim starts, kills or loses start their own."""
    from .sweep_helpers import dask_cluster

    with dask_cluster(tmp_path_factory.mktemp("dask")) as cluster:
        yield cluster


def jeffcott(
    k_y: float,
    k_z: float,
    mass: float = 10.0,
    length: float = 0.6,
    bearing_k: float = 1e9,
    disk_c: float = 0.0,
    internal_viscous: float = 0.0,
    eccentricity=(0.0, 0.0),
    density: float = 0.01,
    young_modulus: float = 2e9,
):
    """A near-massless two-element shaft, pinned in stiff bearings, with a point mass at mid-span.

    Bending stiffness at mid-span 48 EI / L³ per plane (Euler-Bernoulli, exact for the
    cubic element), chosen so that the plane stiffnesses are k_y (XY plane) and k_z.
    A bearing with zero stiffness and damping ``disk_c`` at mid-span is the external damper.
    Returns (system, effective stiffnesses (k_Y, k_Z) including the bearings in series).
    """
    E = young_modulus
    Iz = k_y * length**3 / (48 * E)
    Iy = k_z * length**3 / (48 * E)
    mat = Material("light", E, density, 0.3)
    el = ShaftElement(length / 2, 1e-3, Iy, Iz, mat, 1.0, internal_viscous=internal_viscous)
    disks = (Disk(2, mass, 0.0, 0.0, 0.0, 0.0, tuple(eccentricity)),)
    bearings = [Bearing.isotropic(1, bearing_k), Bearing.isotropic(3, bearing_k)]
    if disk_c:
        bearings.append(Bearing.isotropic(2, 0.0, disk_c))
    rotor = Rotor((el, el), disks, tuple(bearings), ModelOptions(shear=False, rotary_inertia=True))
    series = lambda k: 1.0 / (1.0 / k + 1.0 / (2 * bearing_k))  # noqa: E731
    return assemble(rotor), (series(k_y), series(k_z))


__all__ = [
    "RPM",
    "STEEL",
    "jeffcott",
    "np",
    "round_rotor_on",
    "small_asymmetric_rotor",
    "ANISOTROPIC_BEARINGS",
    "TABLE3_ANISOTROPIC",
]


def round_rotor_on(bearings, eccentricity=(1e-5, 2e-6)):
    """An axisymmetric rotor (four round elements, one disk at node 3) on the given bearings (nodes 1 and 5)."""
    els = tuple(ShaftElement.round(length, 0.05, STEEL) for length in (0.3, 0.4, 0.4, 0.3))
    disks = (Disk(3, 50.0, 0.8, 0.45, 0.45, eccentricity=eccentricity),)
    return Rotor(els, disks, tuple(bearings))


#: Anisotropic, cross-coupled bearings for the stationary-frame checks (stationary coefficients).
ANISOTROPIC_BEARINGS = (
    Bearing(1, kyy=2e7, kzz=5e7, kyz=3e6, kzy=-1e6, cyy=1e3, czz=3e3, cyz=200.0, czy=-500.0),
    Bearing(5, kyy=4e7, kzz=3e7, cyy=2e3, czz=1e3),
)


def small_asymmetric_rotor(bearings=None, eccentricity=(2e-5, 0.0)):
    """Two asymmetric elements (Iy = 0.8 I, Iz = 1.2 I of a 20 mm radius), a 15 kg disk at node 2,
    anisotropic damped bearings at nodes 1 and 3: periodic coefficients in either frame, and a
    highest whirl speed (~1e5 rpm) low enough for time-domain checks of the full model."""
    r = 0.02
    inertia = math.pi * r**4 / 4
    el = ShaftElement(0.5, math.pi * r**2, 0.8 * inertia, 1.2 * inertia, STEEL, 0.85)
    disk = Disk(2, 15.0, 0.06, 0.035, 0.035, eccentricity=eccentricity)
    if bearings is None:
        bearings = (Bearing(1, kyy=4e6, kzz=8e6, cyy=300.0, czz=500.0), Bearing(3, kyy=5e6, kzz=7e6, cyy=400.0, czz=300.0))
    return Rotor((el, el), (disk,), tuple(bearings))


#: Anisotropic bearings on the Table 3 rotor (nodes 2 and 7): the paper's 0.33e8 N/m, 0.18e4 N s/m
#: in one direction, stiffer and differently damped in the other.
TABLE3_ANISOTROPIC = (
    Bearing(2, kyy=0.33e8, kzz=0.5e8, cyy=1800.0, czz=2500.0),
    Bearing(7, kyy=0.25e8, kzz=0.4e8, cyy=1800.0, czz=1200.0),
)


class CliRun:
    """What a command printed and returned, in the shape of ``subprocess.CompletedProcess``."""

    def __init__(self, returncode: int, stdout: str, stderr: str):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def cli_inprocess(capsys, *argv, cwd=None) -> CliRun:
    """``rotorsim ARGV`` through :func:`rotorsim.cli.main` in this process (the console entry
    point's function, the same code as ``python -m rotorsim``), for tests of what a command
    prints and returns rather than of the process itself (those stay subprocesses: signals,
    pipes, imports, install).  argparse's exits (``--help``, a bad option) are SystemExit,
    caught here as the exit status; an exception that ``main`` lets through fails the test,
    as a traceback of the command would.  ``cwd`` (a folder) runs the command from there."""
    import os

    from rotorsim.cli import main

    capsys.readouterr()  # what the test printed before belongs to the test
    here = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        os.chdir(here)
    out = capsys.readouterr()
    return CliRun(code, out.out, out.err)
