"""Shaft layers in parallel and PCHIP bearing tables (the two model features ROSS's rotors need).

References:
- layers: with shear off, the element matrices are linear in ρA, ρI and EI (App. B with
  φ = 0), so a solid section of radius r with a layer r .. R assembles exactly as a solid
  section of radius R (same material); tolerance 1e-12 relative (round-off of the sums).
  Meshing an element with a layer into two equal parts equals two elements with layers.
- PCHIP: the interpolant of Fritsch and Carlson passes through the table points, stays
  within the data between monotone points, and outside the table ``"linear"`` follows the
  end tangent (as ROSS extends its tables), ``"hold"`` the end values, ``"error"`` refuses;
  tolerance 1e-12 (round-off).  End to end, ROSS's compressor (tests/test_ross_import.py)
  reads its seals' and bearings' PCHIP tables between their points and extrapolates them
  below their first speed, to 1e-6 of ROSS's whirl speeds.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rotorsim.assembly import assemble
from rotorsim.elements.bearing import coefficients_at
from rotorsim.model import Bearing, Disk, Material, ModelError, ModelOptions, Rotor, ShaftElement
from rotorsim.scenario import ScenarioError, loads

STEEL = Material("steel", 2.1e11, 7800.0)
NO_SHEAR = ModelOptions(shear=False)


def _layer(inner, outer, length, material=STEEL):
    inertia = math.pi * (outer**4 - inner**4) / 4
    return ShaftElement(length, math.pi * (outer**2 - inner**2), inertia, inertia, material, shear_factor=0.9)


def _rotor(elements):
    return Rotor(
        tuple(elements), (Disk(2, 10.0, 0.2, 0.1, 0.1),), (Bearing.isotropic(1, 1e7), Bearing.isotropic(3, 1e7)), NO_SHEAR
    )


def test_layer_adds_as_a_thicker_section_without_shear():
    core = ShaftElement.round(0.3, 0.02, STEEL, shear_factor=0.9)
    layered = dataclasses.replace(core, layers=(_layer(0.02, 0.035, 0.3),))
    solid = ShaftElement.round(0.3, 0.035, STEEL, shear_factor=0.9)
    a, b = assemble(_rotor([layered, layered])), assemble(_rotor([solid, solid]))
    for name in ("M", "K", "G", "N"):
        A, B = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(A, B, rtol=0, atol=1e-12 * np.abs(B).max())
    np.testing.assert_allclose(a.L_Y, b.L_Y, rtol=1e-12)


def test_layers_follow_subdivisions():
    core = ShaftElement.round(0.3, 0.02, STEEL, shear_factor=0.9)
    layered = dataclasses.replace(core, layers=(_layer(0.02, 0.03, 0.3, Material("soft", 7e3, 7800.0)),))
    halves = dataclasses.replace(
        ShaftElement.round(0.15, 0.02, STEEL, shear_factor=0.9), layers=(_layer(0.02, 0.03, 0.15, Material("soft", 7e3, 7800.0)),)
    )
    meshed = Rotor((dataclasses.replace(layered, subdivisions=2),), (), (Bearing.isotropic(1, 1e7), Bearing.isotropic(2, 1e7)))
    chain = Rotor((halves, halves), (), (Bearing.isotropic(1, 1e7), Bearing.isotropic(3, 1e7)))
    a, b = assemble(meshed), assemble(chain)
    for name in ("M", "K", "G"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12 * np.abs(getattr(b, name)).max())


def test_layer_of_another_length_refused():
    core = ShaftElement.round(0.3, 0.02, STEEL)
    with pytest.raises(ModelError, match="layer of a shaft element must have its length"):
        dataclasses.replace(core, layers=(_layer(0.02, 0.03, 0.2),))


SCENARIO = """
[materials.steel]
young_modulus = 2.1e11
density = 7800.0
[[elements]]
length = 0.3
material = "steel"
radius = 0.02
[[elements.layers]]
material = "steel"
radius = 0.035
inner_radius = 0.02
[[elements]]
length = 0.3
material = "steel"
radius = 0.02
[[bearings]]
node = 1
k = 1e7
[[bearings]]
node = 3
k = 1e7
"""


def test_scenario_layers():
    rotor = loads(SCENARIO).rotor
    assert len(rotor.elements[0].layers) == 1 and rotor.elements[1].layers == ()
    assert rotor.elements[0].layers[0].area == pytest.approx(math.pi * (0.035**2 - 0.02**2), rel=1e-15)
    with pytest.raises(ScenarioError, match=r"elements\[1\]\.layers\[1\]\.inner_radius: must be smaller"):
        loads(SCENARIO.replace("inner_radius = 0.02", "inner_radius = 0.04"))
    with pytest.raises(ScenarioError, match=r"elements\[1\]\.layers\[1\]\.lenght: unknown key"):
        loads(SCENARIO.replace("inner_radius = 0.02", "inner_radius = 0.02\nlenght = 0.3"))


SPEEDS = (100.0, 200.0, 400.0, 500.0)
KYY = (1e6, 1.5e6, 1.6e6, 3e6)


def _table(extrapolation="linear"):
    return Bearing(1, kyy=KYY, kzz=2e6, speeds=SPEEDS, interpolation="pchip", extrapolation=extrapolation)


def test_pchip_through_points_and_within_monotone_data():
    b = _table()
    for s, k in zip(SPEEDS, KYY):
        assert coefficients_at(b, s)["kyy"] == k
    for lo, hi, a, c in zip(SPEEDS, SPEEDS[1:], KYY, KYY[1:]):
        inside = [coefficients_at(b, s)["kyy"] for s in np.linspace(lo, hi, 7)[1:-1]]
        assert all(a < v < c for v in inside)  # shape-preserving: no overshoot
    # not the linear interpolant (the point of the option)
    linear = dataclasses.replace(b, interpolation="linear")
    assert coefficients_at(b, 300.0)["kyy"] != pytest.approx(coefficients_at(linear, 300.0)["kyy"], rel=1e-3)


def test_pchip_extrapolation():
    b = _table()
    h = 1e-4
    slope = (coefficients_at(b, SPEEDS[0] + h)["kyy"] - KYY[0]) / h  # the end tangent, one-sided
    assert coefficients_at(b, 0.0)["kyy"] == pytest.approx(KYY[0] - SPEEDS[0] * slope, rel=1e-6)
    assert coefficients_at(_table("hold"), 900.0)["kyy"] == KYY[-1]
    with pytest.raises(ValueError, match="outside its table"):
        coefficients_at(_table("error"), 900.0)


def test_interpolation_key_checked():
    with pytest.raises(ModelError, match="interpolation must be one of linear, pchip"):
        Bearing(1, kyy=KYY, kzz=2e6, speeds=SPEEDS, interpolation="cubic")
