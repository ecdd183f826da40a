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


__all__ = ["RPM", "STEEL", "jeffcott", "np"]
