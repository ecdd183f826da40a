"""Time-domain simulator (Eq. 25 with the Ω̇ terms) against independent references.

- Harmonic balance (Eqs. 36, 39 with the PAPER-NOTES erratum): a damped rotor run from the
  static sag at constant speed converges to q_m + q_c cos θ + q_s sin θ.
- Frame equivalence: a run-up of an axisymmetric rotor with gravity and unbalance in
  rotating coordinates equals an independently assembled stationary-frame model
  (``stationary_model.py``) integrated here, within 1e-4 of the amplitude on every sample;
  the same with an anisotropic bearing (periodic in R, constant in S).
- Jacobi integral: an undamped asymmetric rotor at constant speed conserves
  ½q̇ᵀMq̇ + ½qᵀ(K − Ω²N)q.
- Inside the instability band the response grows at the rate of the largest eigenvalue.
- Torque drive: Ip Ω̇ = T gives Ω = T t / Ip.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorsim.analysis.forced import gravity_response, unbalance_response
from rotorsim.analysis.stability import growth_rate
from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.profiles import SpeedTable, TorqueDrive
from rotorsim.simulate import Force, Loads, SolverSettings, simulate
from rotorsim.timedomain.model import TimeDomainModel

from . import stationary_model as sm
from .conftest import RPM
from .test_invariants import axisymmetric_rotor

TIGHT = SolverSettings(method="DOP853", rtol=1e-10)


def damped_uniform(scenario, c=1e4):
    rotor = scenario.rotor
    return assemble(dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, c) for b in rotor.bearings)))


# exact transition in the default run; solve_ivp (~30 s) with -m slow
@pytest.mark.parametrize("method", ["auto", pytest.param("DOP853", marks=pytest.mark.slow)])
def test_converges_to_harmonic_balance(uniform_scenario, method):
    system = damped_uniform(uniform_scenario)
    speed = 2267.2 / RPM
    solver = SolverSettings(method=method, rtol=1e-9)
    res = simulate(system, SpeedTable.constant(speed), 1.2, sample_rate=4000, initial="sag", solver=solver)
    qm = unbalance_response(system, speed)  # zero here: no eccentricity
    qc, qs = gravity_response(system, speed)
    last = res.t > 1.0
    th = res.angle[last]
    h = system.half
    for k, node in enumerate(res.nodes):
        iy, iz = 2 * (node - 1), h + 2 * (node - 1)
        Y = qm[iy] + qc[iy] * np.cos(th) + qs[iy] * np.sin(th)
        Z = qm[iz] + qc[iz] * np.cos(th) + qs[iz] * np.sin(th)
        scale = np.abs(np.concatenate([Y, Z])).max()
        # Transients decay as e^{-25 t}: at t = 1 s they are 1e-11 of the start.
        np.testing.assert_allclose(res.rotating.y[last, k], Y, atol=1e-6 * scale)
        np.testing.assert_allclose(res.rotating.z[last, k], Z, atol=1e-6 * scale)


@pytest.mark.parametrize("method", ["auto", "DOP853"])
def test_unbalance_is_static_in_rotating_frame(general_scenario, method):
    rotor = general_scenario.rotor
    disks = (dataclasses.replace(rotor.disks[0], eccentricity=(1e-5, 0.0)), rotor.disks[1])
    system = assemble(dataclasses.replace(rotor, disks=disks))
    speed = 9000 / RPM
    solver = SolverSettings(method=method, rtol=1e-10)
    res = simulate(system, SpeedTable.constant(speed), 0.05, loads=Loads(gravity=(0.0, 0.0)), solver=solver)
    qm = unbalance_response(system, speed)
    np.testing.assert_allclose(res.rotating.y[:, 0], qm[0], rtol=1e-7)
    np.testing.assert_allclose(res.rotating.z[:, 0], qm[system.half], rtol=1e-6, atol=1e-9 * abs(qm[0]))


def stationary_run(rotor, profile, t_eval, q0, bearings_aniso=False):
    """Integrate the independent stationary-frame model; returns y, z of every node, (samples, nodes)."""
    model = sm.build(rotor)
    n = model.M.shape[0]
    Mi = np.linalg.inv(model.M)

    def f(t, x):
        om, dom, th = profile.state(t)
        q, v = x[:n], x[n:]
        F = sm.load(model, th, om, dom)
        a = Mi @ (F - (model.C + om * model.G) @ v - (model.K + dom * model.H) @ q)
        return np.concatenate([v, a])

    x0 = np.concatenate([q0, np.zeros(n)])
    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), x0, method="DOP853", t_eval=t_eval, rtol=1e-11, atol=1e-16)
    assert sol.success
    h = n // 2
    return sol.y[0:h:2].T, sol.y[h : 2 * h : 2].T


# ~50 s each on the full model at rtol 1e-11: -m slow; in the default run the run-up from the sag against
# the independent stationary-frame model is tests/test_pedestal_frames.py (the same Ω̇ terms, with pedestals)
@pytest.mark.slow
@pytest.mark.parametrize("anisotropic", [False, True])
def test_runup_rotating_equals_stationary(anisotropic):
    rotor = axisymmetric_rotor()
    if anisotropic:
        b = rotor.bearings
        rotor = dataclasses.replace(rotor, bearings=(Bearing(2, kyy=0.33e8, kzz=0.5e8, cyy=0.18e4, czz=0.3e4), b[1]))
    system = assemble(rotor)
    # 0 -> 6000 rpm in 0.2 s (30000 rpm/s, through the first critical speeds), then held.
    profile = SpeedTable.ramp(0.0, 6000 / RPM, 6000 / RPM / 0.2)
    t = np.linspace(0, 0.25, 501)
    # The default propagators (Magnus maps for the ramp, the exact transition once held; solve_ivp
    # for the anisotropic bearing), each pinned to solve_ivp in test_time_domain_propagators.py.
    solver = SolverSettings(rtol=1e-10)
    res = simulate(system, profile, 0.25, t_eval=t, initial="sag", solver=solver)
    model = sm.build(rotor)
    # Both start from the static sag under gravity alone, at rest.
    q0 = np.linalg.solve(model.K, -9.80665 * model.weight_y)
    y, z = stationary_run(rotor, profile, t, q0)
    scale = np.hypot(y, z).max()
    np.testing.assert_allclose(res.stationary.y, y, atol=1e-4 * scale)
    np.testing.assert_allclose(res.stationary.z, z, atol=1e-4 * scale)
    assert res.status == "ok"


def test_jacobi_integral_is_conserved(uniform_system):
    speed = 3000 / RPM
    sim = TimeDomainModel(uniform_system, loads=Loads(gravity=(0.0, 0.0), unbalance=False), solver=TIGHT)
    sim.coordinates(speed)
    rng = np.random.default_rng(1)
    n = uniform_system.ndof
    x0 = np.concatenate([1e-5 * rng.standard_normal(n), 1e-3 * rng.standard_normal(n)])
    sol = sim.integrate(0.0, 0.1, x0, SpeedTable.constant(speed), t_eval=np.linspace(0, 0.1, 101), atol=1e-14)
    q, v = sol.y[:n], sol.y[n:]
    K = uniform_system.K - speed**2 * uniform_system.N
    E = 0.5 * np.einsum("it,ij,jt->t", v, uniform_system.M, v) + 0.5 * np.einsum("it,ij,jt->t", q, K, q)
    assert np.ptp(E) < 1e-7 * E[0]


@pytest.mark.parametrize("method", ["auto", pytest.param("DOP853", marks=pytest.mark.slow)])  # solve_ivp (~20 s) with -m slow
def test_growth_inside_instability_band(uniform_system, method):
    speed = 0.5 * (4368.09 + 4723.59) / RPM
    rate = growth_rate(uniform_system, speed)
    assert rate > 0
    res = simulate(
        uniform_system,
        SpeedTable.constant(speed),
        0.25,
        sample_rate=2000,
        loads=Loads(gravity=(0.0, 0.0), unbalance=False),
        initial_state=(1e-7 * np.ones(uniform_system.ndof), np.zeros(uniform_system.ndof)),
        solver=SolverSettings(method=method, rtol=1e-8),
        amplitude_limit=1.0,
    )
    r = res.rotating.radius()[:, 2]
    # The other (undamped, bounded) modes ride on the growing one; once it dominates, the
    # log of the radius is a straight line of slope Re λ.
    late = res.t > 0.15
    slope = np.polyfit(res.t[late], np.log(r[late]), 1)[0]
    assert slope == pytest.approx(rate, rel=1e-2)


def test_unstable_run_stops_at_the_limit_and_keeps_its_samples(uniform_system):
    speed = 4500 / RPM
    res = simulate(
        uniform_system,
        SpeedTable.constant(speed),
        5.0,
        loads=Loads(gravity=(-9.80665, 0.0)),
        initial="sag",
        amplitude_limit=1e-3,
    )
    assert res.status == "unstable"
    assert "passed the limit" in res.message and "rpm" in res.message and "t =" in res.message
    assert res.samples > 10 and res.t[-1] < 5.0
    assert res.stationary.radius()[-1].max() > 1e-3 and res.stationary.radius()[:-1].max() <= 1e-3


def test_torque_drive_accelerates_the_polar_inertia(general_system):
    T = 200.0
    res = simulate(general_system, TorqueDrive(T), 0.5, sample_rate=100, modes=4, loads=Loads(gravity=(0.0, 0.0)))
    Ip = general_system.polar_inertia
    np.testing.assert_allclose(res.speed, T * res.t / Ip, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.angle, 0.5 * T * res.t**2 / Ip, rtol=1e-8, atol=1e-9)
    assert np.allclose(res.acceleration, T / Ip)


def test_speed_table_angle_is_the_integral_of_speed():
    prof = SpeedTable((0.0, 1.0, 3.0), (0.0, 100.0, 40.0))
    t = np.linspace(-0.5, 4.0, 4501)
    om, dom, th = prof.arrays(t)
    num = np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]) * np.diff(t))])
    np.testing.assert_allclose(th - th[0], num, atol=1e-4)
    assert math.isclose(prof.state(2.0)[1], -30.0)


@pytest.mark.parametrize("modes", [pytest.param(0, marks=pytest.mark.slow), 9])  # the full model (~20 s) with -m slow
def test_exact_transition_equals_integration(general_scenario, modes):
    """The exact transition of constant-speed stretches (method "auto") against a tight DOP853
    integration of the same run: unbalance, gravity and a stationary force, from rest."""
    rotor = general_scenario.rotor
    disks = (dataclasses.replace(rotor.disks[0], eccentricity=(1e-5, 0.0)), rotor.disks[1])
    system = assemble(dataclasses.replace(rotor, disks=disks))
    loads = Loads(forces=(Force(4, 100.0, -50.0),))
    kw = dict(sample_rate=1000, modes=modes, loads=loads, initial="rest")
    exact = simulate(system, SpeedTable.constant(15000 / RPM), 0.3, solver=SolverSettings(method="auto"), **kw)
    ref = simulate(system, SpeedTable.constant(15000 / RPM), 0.3, solver=SolverSettings(method="DOP853", rtol=1e-11), **kw)
    assert exact.info["rhs_calls"] == 0 and ref.info["rhs_calls"] > 0
    for frame in ("stationary", "rotating"):
        for k in ("y", "z", "gamma", "beta"):
            a, b = getattr(getattr(exact, frame), k), getattr(getattr(ref, frame), k)
            np.testing.assert_allclose(a, b, atol=1e-7 * np.abs(b).max())
    np.testing.assert_allclose(exact.bearing_fy, ref.bearing_fy, atol=1e-7 * np.abs(ref.bearing_fy).max())
