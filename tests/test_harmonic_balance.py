"""Harmonic balance of the steady response (unbalance and gravity), against its limits:

- isotropic limit: the harmonics decouple, and the unbalance harmonic 0 is Eq. (36), the
  gravity harmonic ±1 Eq. (39) with the erratum of PAPER-NOTES (the general rotor of
  Table 3 with eccentricities: an asymmetric rotor), to 1e-10;
- axisymmetric limit: a round rotor on anisotropic, cross-coupled bearings is
  time-invariant in the stationary frame (tests/test_stationary_frame.py pins that model
  to an independent one): the harmonic balance gives its elliptical 1× orbit (orders ±1)
  and static sag, with nothing at the other orders, to 1e-10;
- the periodic case is checked against long time-domain runs in tests/test_periodic_time_domain.py.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis import stationary
from rotorsim.analysis.forced import gravity_response, response_sweep, unbalance_response
from rotorsim.analysis.harmonic import harmonic_response
from rotorsim.assembly import assemble

from .conftest import ANISOTROPIC_BEARINGS, RPM, TABLE3_ANISOTROPIC, round_rotor_on


@pytest.fixture(scope="module")
def eccentric_general(general_scenario):
    disks = tuple(dataclasses.replace(d, eccentricity=(1e-5, 3e-6)) for d in general_scenario.rotor.disks)
    return dataclasses.replace(general_scenario.rotor, disks=disks)


@pytest.mark.parametrize("speed_rpm", [1300.0, 5000.0, 20000.0])
def test_isotropic_limit_is_eqs_36_and_39(eccentric_general, speed_rpm):
    system = assemble(eccentric_general)
    speed = speed_rpm / RPM
    u, g = harmonic_response(system, speed)
    q_m = unbalance_response(system, speed)
    np.testing.assert_allclose(u.harmonics[0], q_m, rtol=1e-10, atol=1e-10 * np.abs(q_m).max())
    qc, qs = gravity_response(system, speed)
    # q = q_c cos θ + q_s sin θ = Q_1 e^{jθ} + Q_−1 e^{−jθ}, Q_−1 = (q_c + j q_s)/2
    np.testing.assert_allclose(2 * g.harmonics[-1], qc + 1j * qs, rtol=1e-10, atol=1e-10 * np.abs(qc + 1j * qs).max())
    assert u.convergence == 0.0 and g.convergence == 0.0


@pytest.mark.parametrize("speed_rpm", [1000.0, 3500.0, 12000.0])
def test_axisymmetric_limit_is_the_stationary_frame_model(speed_rpm):
    system = assemble(round_rotor_on(ANISOTROPIC_BEARINGS))
    speed = speed_rpm / RPM
    h = system.half
    u, g = harmonic_response(system, speed)
    ours = u.stationary_orders(np.arange(h), np.arange(h, 2 * h))
    ref = stationary.orders_from_stationary(stationary.unbalance_response(system, speed), h, 1)
    scale = np.abs(ref[1]).max()
    for order in (1, -1):
        np.testing.assert_allclose(ours[order], ref[order], rtol=0, atol=1e-10 * scale)
    for order, a in ours.items():
        if order not in (1, -1):
            assert np.abs(a).max() <= 1e-12 * scale
    sag = stationary.gravity_sag(system, speed)
    gours = g.stationary_orders(np.arange(h), np.arange(h, 2 * h))
    np.testing.assert_allclose(gours[0], sag[:h] + 1j * sag[h:], rtol=0, atol=1e-10 * np.abs(sag).max())


def test_floquet_rotor_response_reports_orders_method_and_convergence(general_scenario):
    disks = tuple(dataclasses.replace(d, eccentricity=(1e-5, 0.0)) for d in general_scenario.rotor.disks)
    rotor = dataclasses.replace(general_scenario.rotor, disks=disks, bearings=TABLE3_ANISOTROPIC)
    resp = response_sweep(assemble(rotor), np.array([3000.0, 9000.0]) / RPM, nodes=[1, 8])
    assert resp.method.startswith("harmonic balance")
    assert resp.convergence <= 1e-10 and resp.harmonics >= 4
    # Unbalance: odd orders, backward 1x from the anisotropic bearings; gravity: even orders.
    assert set(resp.unbalance_orders) >= {1, -1, 3, -3} and all(k % 2 for k in resp.unbalance_orders)
    assert set(resp.gravity_orders) >= {0, 2, -2} and not any(k % 2 for k in resp.gravity_orders)
    assert np.all(np.abs(resp.unbalance_orders[-1]) > 1e-3 * np.abs(resp.unbalance_orders[1]))
    np.testing.assert_allclose(resp.unbalance, np.abs(resp.unbalance_orders[1]) + np.abs(resp.unbalance_orders[-1]))
