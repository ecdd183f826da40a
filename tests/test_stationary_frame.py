"""Axisymmetric rotor on anisotropic, cross-coupled bearings: the stationary-frame LTI model.

References:
- tests/stationary_model.py, a stationary-frame model assembled independently from the
  printed App. B matrices (not from rotorsim's elements, nor from the rotating frame):
  eigenvalues, unbalance response and gravity sag agree to round-off (1e-10: both are
  dense LAPACK solutions of 40-DOF systems with entries spanning ~10 decades);
- isotropic limit: the stationary-frame model of a round rotor on isotropic bearings has
  the eigenvalues Ω ± ω_r of the rotating-frame model (Eq. 29) and the unbalance and
  gravity responses of Eqs. (36) and (39), to 1e-8.
"""

import numpy as np
import pytest
import scipy.linalg

from rotorsim.analysis import stationary
from rotorsim.analysis.forced import gravity_response, response_sweep, unbalance_response
from rotorsim.analysis.method import STATIONARY_LTI, formulation, whirl_modes
from rotorsim.analysis.modal import state_eigenvalues
from rotorsim.assembly import assemble
from rotorsim.model import Bearing

from . import stationary_model as independent
from .conftest import ANISOTROPIC_BEARINGS, RPM, round_rotor_on


def sorted_roots(lam):
    return lam[np.lexsort((lam.real, np.round(lam.imag, 6)))]


@pytest.mark.parametrize("speed_rpm", [0.0, 3000.0, 12000.0])
def test_eigenvalues_equal_the_independent_stationary_model(speed_rpm):
    rotor = round_rotor_on(ANISOTROPIC_BEARINGS)
    system = assemble(rotor)
    assert formulation(system) == STATIONARY_LTI
    speed = speed_rpm / RPM
    ours = sorted_roots(scipy.linalg.eigvals(stationary.state_matrix(system, speed)))
    ref = sorted_roots(scipy.linalg.eigvals(independent.state_matrix(independent.build(rotor), speed)))
    np.testing.assert_allclose(ours, ref, rtol=1e-10)


@pytest.mark.parametrize("speed_rpm", [1500.0, 3600.0, 9000.0])
def test_unbalance_and_gravity_equal_the_independent_model(speed_rpm):
    rotor = round_rotor_on(ANISOTROPIC_BEARINGS)
    system = assemble(rotor)
    speed = speed_rpm / RPM
    model = independent.build(rotor)
    # Independent harmonic solution: F(θ) = Re(F̂ e^{jθ}) from the model's own load at θ = 0, π/2.
    F0 = independent.load(model, 0.0, speed, 0.0, gravity=(0.0, 0.0))
    F90 = independent.load(model, 0.5 * np.pi, speed, 0.0, gravity=(0.0, 0.0))
    dyn = model.K - speed**2 * model.M + 1j * speed * (model.C + speed * model.G)
    ref = np.linalg.solve(dyn, F0 - 1j * F90)
    np.testing.assert_allclose(stationary.unbalance_response(system, speed), ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())
    sag_ref = np.linalg.solve(model.K, -9.80665 * model.weight_y)
    np.testing.assert_allclose(stationary.gravity_sag(system, speed), sag_ref, rtol=1e-10, atol=1e-10 * np.abs(sag_ref).max())


def test_elliptical_orbit_semi_major_axis_in_response_sweep():
    system = assemble(round_rotor_on(ANISOTROPIC_BEARINGS))
    speed = 3600 / RPM
    resp = response_sweep(system, [speed], nodes=[3])
    Q = stationary.unbalance_response(system, speed)
    k = system.user_node_dofs(3)
    y, z = Q[k[0]], Q[k[2]]
    # Orbit y = Re(Y e^{jθ}), z = Re(Z e^{jθ}): semi-major axis from the 2×2 real form.
    P = np.array([[y.real, -y.imag], [z.real, -z.imag]])
    semi_major = np.linalg.svd(P, compute_uv=False)[0]
    assert resp.unbalance[0, 0] == pytest.approx(semi_major, rel=1e-10)
    assert resp.method == STATIONARY_LTI
    assert set(resp.unbalance_orders) == {1, -1} and np.all(np.abs(resp.unbalance_orders[-1]) > 0)


@pytest.mark.parametrize("speed_rpm", [2000.0, 15000.0])
def test_isotropic_limit_equals_the_rotating_frame(speed_rpm):
    bearings = (Bearing.isotropic(1, 3e7, 1500.0, 2e6, 100.0), Bearing.isotropic(5, 2e7, 800.0))
    system = assemble(round_rotor_on(bearings))
    speed = speed_rpm / RPM
    lam_rot, _ = state_eigenvalues(system, speed)
    lam_sta = scipy.linalg.eigvals(stationary.state_matrix(system, speed))
    # Eq. (29): every stationary root is a rotating-frame root λ (conjugates included) seen at
    # λ + jΩ, or the conjugate of one (the real stationary model has both); a round rotor on
    # isotropic bearings has modes of one relative whirl sense, so half of these occur.
    shifted = lam_rot + 1j * speed
    expected = np.concatenate([shifted, np.conj(shifted)])
    assert lam_sta.size == lam_rot.size
    for root in lam_sta:
        assert np.min(np.abs(expected - root)) <= 1e-8 * abs(root)
    q_rot = unbalance_response(system, speed)
    h = system.half
    Q = stationary.unbalance_response(system, speed)
    orders = stationary.orders_from_stationary(Q, h, 1)
    np.testing.assert_allclose(orders[1], q_rot[:h] + 1j * q_rot[h:], rtol=1e-8, atol=1e-8 * np.abs(q_rot).max())
    assert np.abs(orders[-1]).max() <= 1e-8 * np.abs(orders[1]).max()
    qc, qs = gravity_response(system, speed)
    sag = stationary.gravity_sag(system, speed)
    A, B = qc[:h] + 1j * qc[h:], qs[:h] + 1j * qs[h:]
    np.testing.assert_allclose(sag[:h] + 1j * sag[h:], 0.5 * (A + 1j * B), rtol=1e-8, atol=1e-8 * np.abs(sag).max())


def test_whirl_modes_directions_and_log_decrements():
    system = assemble(round_rotor_on(ANISOTROPIC_BEARINGS))
    modes = whirl_modes(system, 6000 / RPM)
    assert modes.method == STATIONARY_LTI
    lam, q = stationary.eigenpairs(system, 6000 / RPM)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(lam.imag)]
    np.testing.assert_allclose(np.abs(modes.stationary_rad_s), lam.imag, rtol=1e-12)
    np.testing.assert_allclose(modes.log_decrements(), -2 * np.pi * lam.real / lam.imag, rtol=1e-12)
    # Anisotropic bearings mix forward and backward whirl: shares strictly between 0 and 1.
    assert np.all((modes.forward_share[:4] > 0.05) & (modes.forward_share[:4] < 0.95))
