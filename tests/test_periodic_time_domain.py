"""Floquet growth rates and harmonic balance against the time domain (``rotorsim.simulate``).

References (an independent integration of the same equations: solve_ivp, DOP853 at rtol
1e-9, full model, the anisotropic bearings' periodic forces in the right-hand side):

- growth rates: started from the real and the imaginary part of a Floquet vector x_0, the two
  runs combine into z(t) = e^{λt} p(t) with p of period T = π/Ω, so |z(kT)| = e^{Re λ kT} |z(0)|:
  the slope of log|z| at t = kT (the envelope) is Re λ.  Tolerance 1 % (the issue's); the fit is
  exact up to the integrator's error, so the agreement is far better where the rate is not tiny.
- steady response: with a damper at the disk every mode decays by e^{−9} or more within the
  run, so after it the motion is the periodic steady state; it must equal the harmonic-balance
  orbit (unbalance and gravity, all orders) within 1e-4 of its largest radius.
- speed-dependent bearings in the time domain (rotorsim.timedomain evaluates them at the
  current speed, ``Coordinates.lower``): the free decay at a constant speed inside the
  table follows the Floquet rate with the bearings at that speed, same 1 %.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis import floquet as fq
from rotorsim.analysis.harmonic import harmonic_response
from rotorsim.analysis.method import whirl_modes
from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Loads, SolverSettings, simulate
from rotorsim.system import to_stationary

from .conftest import RPM, TABLE3_ANISOTROPIC, small_asymmetric_rotor

TIGHT = SolverSettings(method="DOP853", rtol=1e-9)


def envelope_growth(system, speed, x0, periods, samples_per_period=8):
    """Re λ from the time domain: runs from Re x_0 and Im x_0, combined, sampled at t = kT."""
    n = system.ndof
    T = np.pi / speed
    t = np.arange(periods * samples_per_period + 1) * (T / samples_per_period)
    runs = []
    for part in (x0.real, x0.imag):
        res = simulate(
            system,
            SpeedTable.constant(speed),
            float(t[-1]),
            t_eval=t,
            modes=0,
            loads=Loads(gravity=(0.0, 0.0), unbalance=False),
            solver=TIGHT,
            initial_state=(part[n:], part[:n]),
            amplitude_limit=1e6,
        )
        assert res.status == "ok", res.message
        r = res.rotating
        runs.append(np.concatenate([r.y, r.z, r.gamma, r.beta], axis=1))
    z = runs[0] + 1j * runs[1]
    k = np.arange(0, len(t), samples_per_period)
    return np.polyfit(t[k], np.log(np.linalg.norm(z[k], axis=1)), 1)[0]


def floquet_vector(result, which):
    """(λ, x_0 scaled to 10 µm) of the exponent picked by ``which`` (an index into the sorted growth rates)."""
    order = np.argsort(-result.exponents.real)
    i = order[which]
    x0 = result.vectors[:, i]
    n = result.model.n
    return result.exponents[i], x0 / np.abs(x0[n:]).max() * 1e-5


@pytest.mark.parametrize(
    ("speed_rpm", "which", "periods"),
    [
        (2300.0, 0, 16),  # inside the band 2041-2453 rpm: growth ≈ +19 1/s
        (1500.0, 0, 12),  # below it: the least damped exponent, ≈ −0.17 1/s
        pytest.param(1500.0, 4, 12, marks=pytest.mark.slow),  # a well damped one
        pytest.param(3500.0, 0, 24, marks=pytest.mark.slow),  # above the band
    ],
)
def test_floquet_growth_rates_equal_time_domain_envelope(speed_rpm, which, periods):
    system = assemble(small_asymmetric_rotor())
    speed = speed_rpm / RPM
    result = fq.floquet(system, speed, tol=1e-10)
    lam, x0 = floquet_vector(result, which)
    measured = envelope_growth(system, speed, x0, periods)
    assert measured == pytest.approx(lam.real, rel=1e-2)
    assert (measured > 0) == (lam.real > 0)


def damped_small_rotor():
    """The small rotor with a 2000 N s/m damper at the disk, so that transients die within half a second."""
    rotor = small_asymmetric_rotor(eccentricity=(3e-5, 1e-5))
    damper = Bearing.isotropic(2, 0.0, 2000.0)
    return dataclasses.replace(rotor, bearings=rotor.bearings + (damper,))


def harmonic_orbit(system, speed, t, nodes):
    """Stationary-frame (y, z) at ``nodes`` of the harmonic-balance steady state (unbalance + gravity)."""
    u, g = harmonic_response(system, speed)
    q = np.zeros((len(t), system.ndof))
    for resp in (u, g):
        for h, Q in resp.harmonics.items():
            q += np.real(np.exp(1j * h * speed * t)[:, None] * Q[None, :])
    qs = to_stationary(q, speed * t, system.half)
    idx = np.array([system.station_fe_node[k - 1] for k in nodes])
    return qs[:, 2 * idx], qs[:, system.half + 2 * idx], max(u.convergence, g.convergence)


@pytest.mark.parametrize("speed_rpm", [1500.0, pytest.param(3500.0, marks=pytest.mark.slow)])
def test_harmonic_balance_equals_long_time_domain_run(speed_rpm):
    system = assemble(damped_small_rotor())
    speed = speed_rpm / RPM
    slowest = -np.max(whirl_modes(system, speed).growth_rate)
    duration = 9.5 / slowest + 0.05
    t = np.linspace(duration - 0.05, duration, 201)
    res = simulate(system, SpeedTable.constant(speed), duration, t_eval=np.concatenate([[0.0], t]), solver=TIGHT)
    assert res.status == "ok", res.message
    y_hb, z_hb, convergence = harmonic_orbit(system, speed, t, res.nodes)
    assert convergence <= 1e-10
    y, z = res.stationary.y[1:], res.stationary.z[1:]
    scale = np.hypot(y_hb, z_hb).max()
    assert np.hypot(y - y_hb, z - z_hb).max() <= 1e-4 * scale
    # The anisotropic bearings put real content at the higher orders: the check is not of the 1× alone.
    u, g = harmonic_response(system, speed)
    k = system.user_node_dofs(2)
    orders = u.stationary_orders(k[[0]], k[[2]])
    assert np.abs(orders[-1]).max() > 1e-3 * np.abs(orders[1]).max()
    assert np.abs(orders[3]).max() > 1e-6 * np.abs(orders[1]).max()


@pytest.mark.slow  # two 0.06 s runs of the stiff 32-DOF full model (~10 s each)
@pytest.mark.parametrize(("speed_rpm", "periods"), [(22000.0, 24), (12000.0, 24)])
def test_table3_rotor_growth_rates_equal_time_domain(general_scenario, speed_rpm, periods):
    system = assemble(dataclasses.replace(general_scenario.rotor, bearings=TABLE3_ANISOTROPIC))
    speed = speed_rpm / RPM
    result = fq.floquet(system, speed, tol=1e-10)
    lam, x0 = floquet_vector(result, 0)
    assert envelope_growth(system, speed, x0, periods) == pytest.approx(lam.real, rel=1e-2)


def test_speed_dependent_bearings_in_the_time_domain():
    """A rotor on bearings tabulated against speed, run at a constant speed inside the table: its
    free decay must follow the whirl analysis with the bearings at that speed."""
    table = tuple(Bearing.isotropic(n, (3e6, 9e6), (200.0, 800.0), speeds=(0.0, 600.0)) for n in (1, 3))
    system = assemble(small_asymmetric_rotor(table))
    speed = 2800 / RPM
    result = fq.floquet(system, speed, tol=1e-10)
    lam, x0 = floquet_vector(result, 0)
    assert envelope_growth(system, speed, x0, 40) == pytest.approx(lam.real, rel=1e-2)
