"""Scenario keys of the modelling elements: [[point_masses]], [[springs]], [[dampers]],
[[rigid_supports]], [[pedestals]].

References: the scenario must build exactly the model objects the keys describe (each
compared with the object built in code from the documented meaning of the key), and every
bad input gets one error naming the file, the key and what is allowed (a catalogue).
"""

from __future__ import annotations

import pytest

from rotorsim.elements.bearing import rigid_support
from rotorsim.model import Bearing, Pedestal, PointMass
from rotorsim.scenario import ScenarioError, load, loads

from .conftest import SCENARIOS

BASE = """
title = "support elements"
[materials.steel]
young_modulus = 2.078e11
density = 7806.0

[[elements]]
length = 0.3
radius = 0.05
material = "steel"
count = 4

[[bearings]]
node = 1
k = 1e8
c = 1e3
"""

GOOD = (
    BASE
    + """
[[point_masses]]
node = 3
mass = 12.0
polar_inertia = 0.3
transverse_inertia = 0.17

[[springs]]
node = 2
kyy = 2e6
kzz = 3e6
kyz = 1e5

[[dampers]]
node = 3
c = 500.0

[[rigid_supports]]
node = 5

[[pedestals]]
node = 1
mass = 40.0
kyy = 8e7
kzz = 3e7
cyy = 2e3
"""
)


def test_keys_build_the_documented_objects():
    rotor = loads(GOOD, "good.toml").rotor
    assert rotor.point_masses == (PointMass(3, 12.0, 0.3, 0.17),)
    kinds = {b.node: b for b in rotor.bearings}
    assert kinds[2] == Bearing.spring(2, kyy=2e6, kzz=3e6, kyz=1e5)
    assert kinds[3] == Bearing.damper(3, 500.0)
    assert kinds[5] == rigid_support(rotor.elements, 5, rotor.options) and kinds[5].kind == "rigid support"
    assert rotor.pedestals == (Pedestal(1, 40.0, kyy=8e7, kzz=3e7, cyy=2e3),)
    iso = loads(BASE + "[[pedestals]]\nnode = 1\nmass = 40.0\nk = 8e7\nc = 2e3\n", "iso.toml").rotor
    assert iso.pedestals == (Pedestal.isotropic(1, 40.0, 8e7, 2e3),)


def test_shipped_machine_scenario_loads():
    rotor = load(SCENARIOS / "machine_on_pedestals.toml").rotor
    assert len(rotor.pedestals) == 2 and rotor.point_masses and any(b.kind == "damper" for b in rotor.bearings)


CATALOGUE = [
    # (appended text, expected key, expected fragment of the problem)
    ("[[point_masses]]\nnode = 9\nmass = 1.0\n", "point_masses[1].node", "node 9 does not exist; this shaft has nodes 1 .. 5"),
    ("[[point_masses]]\nnode = 2\nmass = 0.0\n", "point_masses[1].mass", "must be > 0"),
    ("[[point_masses]]\nnode = 2\nmass = 1.0\nIx = 0.1\n", "point_masses[1].Ix", "unknown key; allowed keys: node, mass, polar"),
    ("[[point_masses]]\nnode = 2\nmass = 1.0\npolar_inertia = -1\n", "point_masses[1].polar_inertia", "must be >= 0"),
    ("[[springs]]\nnode = 2\n", "springs[1].kyy", "missing; give k (isotropic) or both kyy and kzz"),
    ("[[springs]]\nnode = 2\nk = 1e6\nkyy = 1e6\n", "springs[1].kyy", "give k (isotropic) or kyy and kzz, not both"),
    ("[[springs]]\nnode = 2\nk = 1e6\nc = 5.0\n", "springs[1].c", "unknown key; allowed keys: node, k, kyy"),
    ("[[dampers]]\nnode = 2\nczz = 1.0\n", "dampers[1].cyy", "missing; give c (isotropic) or both cyy and czz"),
    ("[[dampers]]\nnode = 2\nc = -3.0\n", "dampers[1].c", "must be >= 0"),
    ("[[dampers]]\nnode = 1\nc = 3.0\n", "dampers[1].node", "node 1 already has a support (bearings[1])"),
    ("[[rigid_supports]]\nnode = 6\n", "rigid_supports[1].node", "node 6 does not exist"),
    ("[[rigid_supports]]\nnode = 3\nk = 1e9\n", "rigid_supports[1].k", "unknown key; allowed keys: node"),
    (
        "[[pedestals]]\nnode = 2\nmass = 5.0\nk = 1e7\n",
        "pedestals[1].node",
        "no bearing, spring, damper or rigid support at node 2",
    ),
    ("[[pedestals]]\nnode = 1\nk = 1e7\n", "pedestals[1].mass", "missing; required (kg)"),
    ("[[pedestals]]\nnode = 1\nmass = 5.0\n", "pedestals[1].k", "missing; give k (N/m) or the general kyy, kzz"),
    ("[[pedestals]]\nnode = 1\nmass = 5.0\nk = 1e7\nkyy = 1e7\n", "pedestals[1].kyy", "mixes the isotropic form"),
    ("[[pedestals]]\nnode = 1\nmass = 5.0\nkyy = 1e7\n", "pedestals[1].kzz", "missing; the general form needs"),
    ("[[pedestals]]\nnode = 1\nmass = 5.0\nk = 0.0\n", "pedestals[1].k", "must be > 0"),
    ("[[pedestals]]\nnode = 1\nmass = 5.0\nk = 1e7\n" * 2, "pedestals[2].node", "a second pedestal at node 1"),
    ("point_masses = 3\n", "point_masses", "must be an array of [[point_masses]] tables"),
]


@pytest.mark.parametrize("extra, key, fragment", CATALOGUE)
def test_error_catalogue(extra, key, fragment):
    # A top-level key goes before the first table; array items after the base rotor.
    text = extra + BASE if not extra.startswith("[[") else BASE + extra
    with pytest.raises(ScenarioError) as info:
        loads(text, "bad.toml")
    err = info.value
    assert err.file == "bad.toml" and err.key == key, str(err)
    assert fragment in err.problem, str(err)


def test_anisotropic_bearing_on_a_pedestal_is_refused_naming_it():
    text = BASE.replace("k = 1e8\nc = 1e3", "kyy = 1e8\nkzz = 2e8") + "[[pedestals]]\nnode = 1\nmass = 5.0\nk = 1e7\n"
    with pytest.raises(ScenarioError) as info:
        loads(text, "bad.toml")
    assert info.value.key == "bearings[1]" and "sits on pedestals[1] and is anisotropic" in info.value.problem


def test_reduced_simulation_and_fmu_refuse_what_they_cannot_model():
    from rotorsim.scenario import run_settings

    sim = '\n[simulation]\nduration = 0.1\nprofile = "constant"\nspeed_rpm = 1000\nmodes = 2\n'
    with pytest.raises(ScenarioError) as info:
        run_settings(loads(BASE + "[[pedestals]]\nnode = 1\nmass = 40.0\nkyy = 8e7\nkzz = 3e7\n" + sim, "bad.toml"))
    assert info.value.key == "simulation.modes" and "isotropic pedestals" in info.value.problem
    iso = BASE + "[[pedestals]]\nnode = 1\nmass = 40.0\nk = 8e7\n"
    assert run_settings(loads(iso + sim, "ok.toml")).modes == 2
    from rotorsim.fmubuild import fmu_settings

    with pytest.raises(ScenarioError) as info:
        fmu_settings(loads(iso, "ped.toml"))
    assert info.value.key == "pedestals" and "does not take pedestals" in info.value.problem
