"""Bearings tabulated against speed: interpolation, range, and the System evaluated at a speed.

References:
- linear interpolation, written out by hand at points between and on the table's speeds
  (exact in floating point to a few ulps: tolerance 1e-12);
- invariant: a System's bearings re-evaluated at Ω (``System.at_speed``) equal the same rotor
  assembled with constant bearings holding the coefficients at Ω (tolerance 1e-12 of the
  largest entry: the update subtracts and adds the bearing blocks);
- constant bearings are unchanged: ``at_speed`` returns the System itself.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis.modal import whirl
from rotorsim.assembly import assemble
from rotorsim.elements.bearing import coefficients_at, frozen, stationary_coefficients
from rotorsim.model import Bearing, ModelError

from .conftest import RPM, round_rotor_on

SPEEDS = (100.0, 300.0, 600.0)  # rad/s


def table_bearing(node=1, extrapolation="error"):
    return Bearing(
        node,
        kyy=(1e7, 2e7, 4e7),
        kzz=(1.5e7, 2.5e7, 3.5e7),
        kyz=(0.0, 1e6, 3e6),
        kzy=-2e5,  # one number: the same at every speed
        cyy=(500.0, 400.0, 300.0),
        czz=(800.0, 600.0, 200.0),
        speeds=SPEEDS,
        extrapolation=extrapolation,
    )


def test_linear_interpolation_between_and_on_points():
    b = table_bearing()
    K, C = stationary_coefficients(b, 200.0)  # halfway between 100 and 300
    np.testing.assert_allclose(K, [[1.5e7, 0.5e6], [-2e5, 2.0e7]], rtol=1e-12)
    np.testing.assert_allclose(C, [[450.0, 0.0], [0.0, 700.0]], rtol=1e-12)
    K, C = stationary_coefficients(b, 500.0)  # two thirds of the way from 300 to 600
    np.testing.assert_allclose(K[0, 0], 2e7 + (2 / 3) * 2e7, rtol=1e-12)
    np.testing.assert_allclose(C[1, 1], 600.0 - (2 / 3) * 400.0, rtol=1e-12)
    for speed, k in zip(SPEEDS, (1e7, 2e7, 4e7)):
        assert coefficients_at(b, speed)["kyy"] == pytest.approx(k, rel=1e-15)


def test_outside_the_table_is_an_error_naming_the_bearing_and_range():
    b = table_bearing(node=3)
    with pytest.raises(ValueError, match=r"bearing at node 3: spin speed .* outside its table .* rpm"):
        stationary_coefficients(b, 50.0)
    with pytest.raises(ValueError, match="give the speed"):
        stationary_coefficients(b)


def test_documented_extrapolation_hold_and_linear():
    hold = table_bearing(extrapolation="hold")
    assert coefficients_at(hold, 0.0)["kyy"] == 1e7
    assert coefficients_at(hold, 1000.0)["kyy"] == 4e7
    linear = table_bearing(extrapolation="linear")
    assert coefficients_at(linear, 0.0)["kyy"] == pytest.approx(1e7 - 0.5e7, rel=1e-12)
    assert coefficients_at(linear, 900.0)["kyy"] == pytest.approx(4e7 + 2e7, rel=1e-12)


def test_table_shape_errors():
    with pytest.raises(ModelError, match="kyy has 2 values for 3 speeds"):
        Bearing(1, kyy=(1.0, 2.0), kzz=1.0, speeds=SPEEDS)
    with pytest.raises(ModelError, match="increase strictly"):
        Bearing(1, kyy=1.0, kzz=1.0, speeds=(2.0, 1.0))
    with pytest.raises(ModelError, match="no speeds"):
        Bearing(1, kyy=(1.0, 2.0), kzz=1.0)
    with pytest.raises(ModelError, match="extrapolation"):
        Bearing(1, kyy=1.0, kzz=1.0, extrapolation="cubic")


def test_isotropic_table_is_isotropic_and_constant_bearings_unchanged():
    iso = Bearing.isotropic(1, (1e7, 2e7), (100.0, 200.0), (1e5, 2e5), speeds=(0.0, 100.0))
    assert iso.is_isotropic and iso.is_speed_dependent
    K, _ = stationary_coefficients(iso, 50.0)
    np.testing.assert_allclose(K, [[1.5e7, 1.5e5], [-1.5e5, 1.5e7]], rtol=1e-12)
    const = Bearing.isotropic(1, 1e7, 100.0)
    assert frozen(const, 123.0) is const
    system = assemble(round_rotor_on((const, Bearing.isotropic(5, 1e7))))
    assert system.bearing_speed is None and system.at_speed(500.0) is system


@pytest.mark.parametrize("speed", [100.0, 250.0, 600.0])
def test_system_at_speed_equals_assembly_with_frozen_bearings(speed):
    tables = (table_bearing(1), dataclasses.replace(table_bearing(5), kyz=0.0, kzy=0.0))
    system = assemble(round_rotor_on(tables)).at_speed(speed)
    reference = assemble(round_rotor_on(tuple(frozen(b, speed) for b in tables)))
    for name in ("C", "K", "D"):
        A, B = getattr(system, name), getattr(reference, name)
        assert np.max(np.abs(A - B)) <= 1e-12 * np.max(np.abs(B)), name
    for (Ka, Ca), (Kb, Cb) in zip(system.bearing_deviatoric, reference.bearing_deviatoric):
        np.testing.assert_allclose(Ka, Kb, rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(Ca, Cb, rtol=1e-12, atol=1e-9)


def test_rotating_frame_whirl_takes_the_bearings_at_the_analysis_speed():
    tables = tuple(Bearing.isotropic(n, (1e7, 3e7), (200.0, 600.0), speeds=(0.0, 1000.0)) for n in (1, 5))
    system = assemble(round_rotor_on(tables))
    speed = 4000 / RPM
    reference = assemble(round_rotor_on(tuple(frozen(b, speed) for b in tables)))
    np.testing.assert_allclose(whirl(system, speed).eigenvalues, whirl(reference, speed).eigenvalues, rtol=1e-10)
