"""Pedestals: the rotating-frame model against an independently assembled stationary-frame one.

Reference: tests/stationary_model.py assembles an axisymmetric rotor in the stationary frame
from the printed App. B matrices (not from rotorsim's elements, nor from the rotating frame);
here it is extended by hand with the pedestals, which in the stationary frame are plain
masses: m_p ÿ_p + C_p ẏ_p + K_p y_p = K_b (y − y_p) + C_b (ẏ − ẏ_p) (the bearing's reaction).
rotorsim instead resolves the pedestal's DOFs in R (its kinetic energy seen from R, the
Coriolis and centripetal terms of a point mass) and lets the bearing act on the relative
motion.  Both are linear models of the same equations, solved by dense LAPACK on ~46 DOFs
whose entries span ~10 decades: eigenvalues and responses agree to 1e-9.

- isotropic pedestals: rotating-frame LTI (Eq. 29: stationary roots are λ_R ± jΩ);
- an anisotropic pedestal support: the stationary-frame LTI path;
- time domain: `simulate` at constant speed from the steady state stays on the independent
  model's unbalance orbit (DOP853 at rtol 1e-9: 1e-6 of the orbit), bearing forces included.
  With isotropic pedestals that orbit is static in R (the pedestals' Coriolis terms do not
  enter it; the eigenvalue tests pin them); the anisotropic pedestal's backward whirl does
  move in R, through the periodic coefficients.
- a run-up (Ω̇ ≠ 0) from the sag: `simulate` against a solve_ivp integration of the
  independent model: 1e-5 of the largest radius;
- an asymmetric rotor: on isotropic pedestals the stationary-frame Floquet multipliers equal
  −e^{λT} of the rotating-frame eigenvalues; on an anisotropic pedestal the rotating- and
  stationary-frame Floquet growth rates agree (two formulations of one model).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from rotorsim.analysis import floquet as fq
from rotorsim.analysis import stationary
from rotorsim.analysis.method import FLOQUET, ROTATING_LTI, STATIONARY_LTI, formulation, whirl_modes
from rotorsim.analysis.modal import state_eigenvalues
from rotorsim.assembly import assemble
from rotorsim.model import Bearing, Pedestal
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Loads, SolverSettings, simulate

from . import stationary_model as independent
from .conftest import RPM, round_rotor_on, small_asymmetric_rotor

BEARINGS = (Bearing.isotropic(1, 3e7, 1500.0), Bearing.isotropic(5, 2e7, 800.0))


def rotor_on_pedestals(pedestals):
    return dataclasses.replace(round_rotor_on(BEARINGS), pedestals=tuple(pedestals))


def independent_with_pedestals(rotor):
    """The stationary model of tests/stationary_model.py with pedestal DOFs appended per plane."""
    on_pedestal = {p.node for p in rotor.pedestals}
    bare = dataclasses.replace(rotor, bearings=tuple(b for b in rotor.bearings if b.node not in on_pedestal), pedestals=())
    base = independent.build(bare)
    n0, h0 = base.M.shape[0], base.M.shape[0] // 2
    n_p = len(rotor.pedestals)
    h = h0 + n_p
    # Old index i -> new index (y block keeps its place, z block shifts by n_p).
    old_to_new = np.concatenate([np.arange(h0), h + np.arange(h0)])
    M, C, G, K = (np.zeros((n0 + 2 * n_p,) * 2) for _ in range(4))
    for A, B in ((M, base.M), (C, base.C), (G, base.G), (K, base.K)):
        A[np.ix_(old_to_new, old_to_new)] = B
    wy = np.zeros(n0 + 2 * n_p)
    wy[old_to_new] = base.weight_y
    for i, p in enumerate(rotor.pedestals):
        b = next(b for b in rotor.bearings if b.node == p.node)
        s = np.array([2 * (p.node - 1), h + 2 * (p.node - 1)])  # shaft (y, z) at the node
        q = np.array([h0 + i, h + h0 + i])  # pedestal (y, z)
        Kb = np.array([[b.kyy, b.kyz], [b.kzy, b.kzz]])
        Cb = np.array([[b.cyy, b.cyz], [b.czy, b.czz]])
        for A, X in ((K, Kb), (C, Cb)):
            A[np.ix_(s, s)] += X
            A[np.ix_(q, q)] += X
            A[np.ix_(s, q)] -= X
            A[np.ix_(q, s)] -= X
        K[np.ix_(q, q)] += [[p.kyy, p.kyz], [p.kzy, p.kzz]]
        C[np.ix_(q, q)] += [[p.cyy, p.cyz], [p.czy, p.czz]]
        M[q, q] += p.mass
        wy[q[0]] += p.mass
    ecc = [(y, z + n_p, m, ey, ez) for y, z, m, ey, ez in base.ecc_mass]  # y-block rows keep their place
    return independent.StationaryModel(M, C, G, 0.5 * G, K, ecc, wy, np.zeros_like(wy))


ISOTROPIC = (Pedestal.isotropic(1, 40.0, 8e7, 3e3), Pedestal.isotropic(5, 25.0, 5e7, 2e3))
ANISOTROPIC = (Pedestal(1, 40.0, kyy=8e7, kzz=3e7, kyz=2e6, kzy=-1e6, cyy=3e3, czz=1e3), ISOTROPIC[1])


def sorted_roots(lam):
    return lam[np.lexsort((lam.real, np.round(lam.imag, 6)))]


@pytest.mark.parametrize("speed_rpm", [0.0, 6000.0])
def test_isotropic_pedestals_rotating_frame_equals_independent_stationary_model(speed_rpm):
    rotor = rotor_on_pedestals(ISOTROPIC)
    system = assemble(rotor)
    assert formulation(system) == ROTATING_LTI
    speed = speed_rpm / RPM
    lam_rot, _ = state_eigenvalues(system, speed)
    lam_ref = scipy.linalg.eigvals(independent.state_matrix(independent_with_pedestals(rotor), speed))
    shifted = lam_rot + 1j * speed  # Eq. (29), conjugates included
    expected = np.concatenate([shifted, np.conj(shifted)])
    assert lam_ref.size == lam_rot.size
    for root in lam_ref:
        assert np.min(np.abs(expected - root)) <= 1e-9 * abs(root), root


@pytest.mark.parametrize("speed_rpm", [0.0, 6000.0])
def test_anisotropic_pedestal_stationary_lti_equals_independent_model(speed_rpm):
    rotor = rotor_on_pedestals(ANISOTROPIC)
    system = assemble(rotor)
    assert not system.is_isotropic and formulation(system) == STATIONARY_LTI
    speed = speed_rpm / RPM
    ours = sorted_roots(scipy.linalg.eigvals(stationary.state_matrix(system, speed)))
    ref = sorted_roots(scipy.linalg.eigvals(independent.state_matrix(independent_with_pedestals(rotor), speed)))
    np.testing.assert_allclose(ours, ref, rtol=1e-9)
    # The dispatching analysis reports the same whirl speeds.
    ws = whirl_modes(system, speed).stationary_rad_s
    positive = np.sort(ref.imag[ref.imag > 1e-6])
    np.testing.assert_allclose(np.sort(np.abs(ws)), positive, rtol=1e-9)


def test_unbalance_response_with_pedestals_equals_independent_model():
    rotor = rotor_on_pedestals(ANISOTROPIC)
    system = assemble(rotor)
    speed = 3600 / RPM
    model = independent_with_pedestals(rotor)
    F0 = independent.load(model, 0.0, speed, 0.0, gravity=(0.0, 0.0))
    F90 = independent.load(model, 0.5 * np.pi, speed, 0.0, gravity=(0.0, 0.0))
    ref = np.linalg.solve(model.K - speed**2 * model.M + 1j * speed * (model.C + speed * model.G), F0 - 1j * F90)
    Q = stationary.unbalance_response(system, speed)
    np.testing.assert_allclose(Q, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())
    sag = stationary.gravity_sag(system, speed)
    np.testing.assert_allclose(sag, np.linalg.solve(model.K, -9.80665 * model.weight_y), rtol=1e-9, atol=1e-9 * np.abs(sag).max())


@pytest.mark.parametrize("pedestals", [ISOTROPIC, ANISOTROPIC], ids=["isotropic", "anisotropic"])
def test_simulate_with_pedestals_stays_on_the_independent_orbit(pedestals):
    rotor = rotor_on_pedestals(pedestals)
    system = assemble(rotor)
    speed = 3600 / RPM
    model = independent_with_pedestals(rotor)
    F0 = independent.load(model, 0.0, speed, 0.0, gravity=(0.0, 0.0))
    F90 = independent.load(model, 0.5 * np.pi, speed, 0.0, gravity=(0.0, 0.0))
    ref = np.linalg.solve(model.K - speed**2 * model.M + 1j * speed * (model.C + speed * model.G), F0 - 1j * F90)
    # Start on the reference orbit: at θ = 0 the frames coincide, q_R = q_s and
    # q̇_R = q̇_s − Ω 𝒥 q_s with q̇_s = Re(jΩ Q) (the "steady" start of simulate ignores anisotropy).
    h = model.M.shape[0] // 2
    q0 = ref.real
    v0 = (1j * speed * ref).real - speed * np.concatenate([-q0[h:], q0[:h]])
    t = np.linspace(0.0, 0.02, 41)
    res = simulate(
        system, SpeedTable.constant(speed), float(t[-1]), t_eval=t, loads=Loads(gravity=(0.0, 0.0)),
        solver=SolverSettings(method="DOP853", rtol=1e-9), nodes=[1, 3], initial_state=(q0, v0),
    )  # fmt: skip
    assert res.status == "ok", res.message
    theta = speed * res.t
    for j, node in enumerate((1, 3)):
        y, z = ref[2 * (node - 1)], ref[h + 2 * (node - 1)]
        scale = max(abs(y), abs(z))
        np.testing.assert_allclose(res.stationary.y[:, j], (y * np.exp(1j * theta)).real, atol=1e-6 * scale)
        np.testing.assert_allclose(res.stationary.z[:, j], (z * np.exp(1j * theta)).real, atol=1e-6 * scale)
    # The bearing at node 1 acts on the motion relative to its pedestal (DOFs h0, h + h0 of the model).
    b = BEARINGS[0]
    h0 = h - len(pedestals)
    rel = np.array([ref[0] - ref[h0], ref[h] - ref[h + h0]])
    f = -(b.kyy + 1j * speed * b.cyy) * rel  # isotropic: no cross terms
    scale = np.abs(f).max()
    np.testing.assert_allclose(res.bearing_fy[:, 0], (f[0] * np.exp(1j * theta)).real, atol=1e-6 * scale)
    np.testing.assert_allclose(res.bearing_fz[:, 0], (f[1] * np.exp(1j * theta)).real, atol=1e-6 * scale)


def _asymmetric_on_pedestals(pedestal):
    iso = (Bearing.isotropic(1, 4e6, 300.0), Bearing.isotropic(3, 5e6, 400.0))
    return dataclasses.replace(small_asymmetric_rotor(iso), pedestals=(pedestal, Pedestal.isotropic(3, 6.0, 2e7, 200.0)))


def test_asymmetric_rotor_on_isotropic_pedestals_stationary_floquet_equals_rotating_lti():
    """An asymmetric rotor on isotropic pedestals is time-invariant in R (constant coefficients)
    and periodic in the stationary frame, where the whole model (pedestal DOFs included) is turned:
    the stationary-frame Floquet multipliers must be −e^{λT} of the rotating-frame eigenvalues
    (the frames differ by T(π) = −I after half a revolution), to the monodromy's 1e-8."""
    system = assemble(_asymmetric_on_pedestals(Pedestal.isotropic(1, 8.0, 3e7, 300.0)))
    assert formulation(system) == ROTATING_LTI
    speed = 2300 / RPM
    lam, _ = state_eigenvalues(system, speed)
    result = fq.floquet(system, speed, frame="stationary", tol=1e-8)
    expected = -np.exp(lam * np.pi / speed)
    mu = result.multipliers
    assert np.max(np.abs(mu - expected[fq._match(mu, expected)])) <= 1e-7


def test_asymmetric_rotor_on_an_anisotropic_pedestal_rotating_and_stationary_floquet_agree():
    """Periodic in both frames: the Floquet growth rates of the rotating-frame model (the
    pedestal's deviatoric support turned into R) and of the stationary-frame one (the rotor's
    matrices turned) are two formulations of the same equations: 1e-6 of the largest |Re λ|."""
    system = assemble(_asymmetric_on_pedestals(Pedestal(1, 8.0, kyy=3e7, kzz=1e7, cyy=300.0, czz=100.0)))
    assert formulation(system) == FLOQUET
    speed = 2300 / RPM
    rot = np.sort(fq.floquet(system, speed, frame="rotating", tol=1e-8).exponents.real)
    sta = np.sort(fq.floquet(system, speed, frame="stationary", tol=1e-8).exponents.real)
    assert np.max(np.abs(rot - sta)) <= 1e-6 * np.abs(rot).max()
    assert whirl_modes(system, speed).method.startswith("Floquet")


def test_runup_with_pedestals_equals_the_independent_stationary_model():
    """A speed ramp (Ω̇ ≠ 0: the Ω̇ H q terms, the pedestals' included) from rest with the sag:
    `simulate` in R against a DOP853 integration of the independent stationary model with
    pedestals (rtol 1e-10 and 1e-8): 1e-5 of the largest radius, every sample."""
    from scipy.integrate import solve_ivp

    rotor = rotor_on_pedestals(ISOTROPIC)
    system = assemble(rotor)
    profile = SpeedTable.ramp(0.0, 3000 / RPM, 3000 / RPM / 0.03)  # 1e5 rpm/s, then held
    t = np.linspace(0.0, 0.04, 81)
    solver = SolverSettings(method="DOP853", rtol=1e-10, atol=1e-15)
    res = simulate(system, profile, float(t[-1]), t_eval=t, initial="sag", solver=solver, nodes=[1, 3, 5])
    assert res.status == "ok", res.message
    model = independent_with_pedestals(rotor)
    n = model.M.shape[0]
    Mi = np.linalg.inv(model.M)
    MiC, MiG, MiK, MiH = (Mi @ A for A in (model.C, model.G, model.K, model.H))

    def rhs(time, x):
        speed, accel, theta = profile.state(time)
        q, v = x[:n], x[n:]
        F = Mi @ independent.load(model, theta, speed, accel)
        return np.concatenate([v, F - (MiC + speed * MiG) @ v - (MiK + accel * MiH) @ q])

    q0 = np.linalg.solve(model.K, -9.80665 * model.weight_y)
    sol = solve_ivp(rhs, (t[0], t[-1]), np.concatenate([q0, np.zeros(n)]), method="DOP853", t_eval=t, rtol=1e-8, atol=1e-14)
    assert sol.success
    h = n // 2
    rows = [2 * (k - 1) for k in (1, 3, 5)]
    y, z = sol.y[rows].T, sol.y[[h + r for r in rows]].T
    scale = np.hypot(y, z).max()
    np.testing.assert_allclose(res.stationary.y, y, atol=1e-5 * scale)
    np.testing.assert_allclose(res.stationary.z, z, atol=1e-5 * scale)


@pytest.mark.parametrize("modes", [0, 4])
def test_stepper_with_pedestals_matches_simulate(modes):
    """The step-by-step engine (the FMU's) on pedestals: its outputs, bearing forces on the motion
    relative to the pedestal included, equal `simulate` (DOP853 at rtol 1e-12, pinned to the
    independent stationary model above) through a ramp from the sag, to 1e-6 of each output."""
    from rotorsim.stepper import RotorStepper

    system = assemble(rotor_on_pedestals(ISOTROPIC))
    # The ramp outlasts the run: at a kink of the profile the stepper's output would take the Ω̇
    # of the step just made, simulate's the Ω̇ from there on (the static correction's Ω̇ u term).
    profile = SpeedTable.ramp(0.0, 3000 / RPM, 3000 / RPM / 0.05)
    dt, steps, nodes = 1e-3, 40, [1, 3, 5]
    loads = Loads(gravity=(-9.80665, 0.0))
    ref = simulate(
        system, profile, dt * steps, t_eval=dt * np.arange(steps + 1), modes=modes, loads=loads, initial="sag",
        solver=SolverSettings(method="DOP853", rtol=1e-12), nodes=nodes,
    )  # fmt: skip
    assert ref.status == "ok", ref.message
    st = RotorStepper(system, modes=modes, loads=loads, sensor_nodes=nodes, solver=SolverSettings(rtol=1e-10))
    st.reset(0.0, 0.0, acceleration=profile.state(0.0)[1], initial="sag")
    rows = [st.outputs()]
    for k in range(steps):
        speed, accel, _ = profile.state(k * dt)
        st.step(dt, speed=speed, acceleration=accel)
        rows.append(st.outputs())
    for key, want in (
        ("y", ref.stationary.y),
        ("z", ref.stationary.z),
        ("bearing_fy", ref.bearing_fy),
        ("bearing_fz", ref.bearing_fz),
    ):
        got = np.array([r[key] for r in rows])
        np.testing.assert_allclose(got, want, atol=1e-6 * np.abs(want).max(), err_msg=key)


def test_mode_shapes_with_pedestals_pass_through_the_shaft_nodes():
    """Invariant: the interpolated shape (element shape functions) passes through the shaft's nodal
    values, which follow the shaft's own DOFs and not the pedestals' appended after them; the mode-shape
    plot takes the same DOFs (a Figure with one axis per mode)."""
    from rotorsim import plot
    from rotorsim.analysis.modal import whirl
    from rotorsim.assembly import deflected_shape

    system = assemble(rotor_on_pedestals(ISOTROPIC))
    rng = np.random.default_rng(1)
    q = rng.normal(size=system.ndof) + 1j * rng.normal(size=system.ndof)
    x, Y, Z = deflected_shape(system, q, points_per_element=5)
    h, shaft = system.half, 2 * system.n_fe_nodes
    at_nodes = np.searchsorted(x, system.node_x - 1e-12)
    np.testing.assert_allclose(Y[at_nodes], q[0:shaft:2], atol=1e-12)
    np.testing.assert_allclose(Z[at_nodes], q[h : h + shaft : 2], atol=1e-12)
    fig = plot.mode_shapes(system, whirl(system, 300.0), count=2)
    assert len(fig.axes) == 2
