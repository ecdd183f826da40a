"""The stepper behind the FMU against simulate(), the reference integrator of the same equations.

Reference: :func:`rotorsim.simulate.simulate` with solve_ivp (DOP853) at rtol 1e-12,
sampled at the communication points (the general integrator, not simulate()'s own fast
propagators, which tests/test_time_domain_propagators.py pins the same way).  The stepper integrates each step exactly
(constant speed: the matrix exponential of the augmented linear system) or with a
fourth-order Magnus step (speed changing), so the two agree to the reference's own
accuracy; the bound 1e-6 relative (to each channel's range) is the issue's.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from rotorsim.assembly import assemble
from rotorsim.elements.bearing import Bearing
from rotorsim.profiles import SpeedTable, TorqueDrive
from rotorsim.scenario import load
from rotorsim.simulate import Force, Loads, SolverSettings, simulate
from rotorsim.stepper import RotorStepper, expm_taylor
from tests.fmu_hosts.common import SCENARIO, relative

NODES = (1, 4, 8)
DT = 1e-3


@pytest.fixture(scope="module")
def rotor():
    sc = load(SCENARIO)
    return sc, assemble(sc.rotor)


def _run(system, loads, kin, duration, modes, drive, **kw):
    st = RotorStepper(system, modes=modes, loads=loads, drive=drive, sensor_nodes=NODES, **kw)
    if drive == "torque":
        st.reset(kin.initial_speed, 0.0, drive_torque=kin.drive_torque)
    else:
        speed, accel, angle = kin.state(0.0)
        st.reset(speed, angle, acceleration=accel)
    rows = [st.outputs()]
    for k in range(int(round(duration / DT))):
        if drive == "torque":
            st.step(DT, drive_torque=kin.drive_torque)
        else:
            speed, accel, _ = kin.state(k * DT)
            st.step(DT, speed=speed, acceleration=accel)
        rows.append(st.outputs())
    return st, {key: np.array([r[key] for r in rows]) for key in ("y", "z", "bearing_fy", "bearing_fz", "speed", "angle")}


CASES = {
    "constant": (SpeedTable.constant(300.0), "kinematic", {}),
    "ramp": (SpeedTable((0.0, 10.0), (200.0, 1700.0)), "kinematic", {}),
    "torque": (TorqueDrive(1200.0, 0.0, 1.0, 0.0, initial_speed=0.0), "torque", {"load_viscous": 1.0}),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("modes, duration", [(6, 0.3), (0, 0.05)])
def test_stepper_matches_simulate(rotor, case, modes, duration):
    """Reduced runs cross a basis check (t = 0.1, 0.2 s): the stepper refreshes where simulate() does."""
    sc, system = rotor
    kin, drive, kw = CASES[case]
    loads = Loads(gravity=sc.gravity, forces=(Force(4, 150.0, -80.0),))
    ref = simulate(
        system, kin, duration, modes=modes, loads=loads, solver=SolverSettings(method="DOP853", rtol=1e-12), nodes=NODES
    )
    _, got = _run(system, loads, kin, duration, modes, drive, **kw)
    for key, want in (
        ("y", ref.stationary.y),
        ("z", ref.stationary.z),
        ("bearing_fy", ref.bearing_fy),
        ("bearing_fz", ref.bearing_fz),
    ):
        assert relative(got[key], want) < 1e-6, key
    assert relative(got["speed"], ref.speed) < 1e-12 if case != "constant" else np.all(got["speed"] == ref.speed)
    assert relative(got["angle"][1:], ref.angle[1:]) < 1e-12


def test_fast_outputs_equal_the_recorder(rotor):
    sc, system = rotor
    st, _ = _run(system, Loads(gravity=sc.gravity), CASES["ramp"][0], 0.02, 6, "kinematic")
    fast, slow = st.outputs(), st.recorded_outputs()
    for key in ("y", "z", "bearing_fy", "bearing_fz"):
        np.testing.assert_allclose(fast[key], slow[key], rtol=1e-13, atol=1e-13 * np.abs(slow[key]).max())


@pytest.mark.parametrize("bearings", ["isotropic", "anisotropic"])
@pytest.mark.parametrize("modes", [6, 0])
def test_stacked_outputs_equal_the_recorder(rotor, bearings, modes):
    """outputs() of speed-independent bearings takes one real stacked map (OutputMap.stacked); the
    reference is the recorder's complex formulas (OutputMap.record: rotation e^{jθ} and
    f = −(a_K q_s + b_K q̄_s + a_C v_s + b_C v̄_s) per bearing), with a force input held and
    anisotropic, cross-coupled bearings (b_K, b_C ≠ 0: the stepper integrates those with
    solve_ivp, the outputs take the same map).  Round-off bound: 1e-13 of each channel's size.
    """
    sc, system = rotor
    if bearings == "anisotropic":
        b = sc.rotor.bearings
        aniso = (
            Bearing(b[0].node, kyy=0.33e8, kzz=0.5e8, kyz=3e6, kzy=-1e6, cyy=1800.0, czz=2500.0, cyz=200.0, czy=-500.0),
            *b[1:],
        )
        system = assemble(dataclasses.replace(sc.rotor, bearings=aniso))
    loads = Loads(gravity=sc.gravity, forces=(Force(4),))
    st = RotorStepper(system, modes=modes, loads=loads, drive="torque", sensor_nodes=NODES, load_viscous=1.0)
    st.reset(150.0, 0.3, drive_torque=900.0)
    st.set_force(4, 120.0, -60.0)
    for _ in range(8 if bearings == "isotropic" else 2):
        st.step(DT, drive_torque=900.0)
        assert st._output_map().coords is st.model.coords
        fast, slow = st.outputs(), st.recorded_outputs()
        for key in ("y", "z", "bearing_fy", "bearing_fz"):
            np.testing.assert_allclose(fast[key], slow[key], rtol=1e-13, atol=1e-13 * np.abs(slow[key]).max())
    stacked = [hit[2] for key, hit in st._folded.items() if key is not None and key[0] == "outputs"]
    assert stacked and all(S is not None for S in stacked)  # the stacked map was the one used


def test_state_restore_reproduces_a_step_exactly(rotor):
    sc, system = rotor
    st, _ = _run(system, Loads(gravity=sc.gravity, forces=(Force(4),)), CASES["torque"][0], 0.12, 6, "torque", load_viscous=1.0)
    saved, blob = st.get_state(), st.serialize()
    st.set_force(4, 30.0, 0.0)
    st.step(DT, drive_torque=900.0)
    first = st.outputs()
    st.step(0.05, drive_torque=100.0)
    for restore in (lambda: st.set_state(saved), lambda: st.deserialize(blob)):
        restore()
        st.set_force(4, 30.0, 0.0)
        st.step(DT, drive_torque=900.0)
        again = st.outputs()
        for key in ("y", "z", "bearing_fy", "bearing_fz", "speed", "angle"):
            assert np.array_equal(first[key], again[key]), key


def test_variable_steps_are_exact_at_constant_speed(rotor):
    sc, system = rotor
    a = RotorStepper(system, modes=6, loads=Loads(gravity=sc.gravity), sensor_nodes=NODES)
    b = RotorStepper(system, modes=6, loads=Loads(gravity=sc.gravity), sensor_nodes=NODES)
    a.reset(300.0)
    b.reset(300.0)
    for h in (0.5e-3, 1e-3, 2.5e-3, 7e-3):
        a.step(h, speed=300.0)
    for _ in range(11):
        b.step(1e-3, speed=300.0)
    assert relative(a.outputs()["y"], b.outputs()["y"]) < 1e-12


def test_step_errors(rotor):
    sc, system = rotor
    st = RotorStepper(system, modes=6, loads=Loads(gravity=sc.gravity))
    with pytest.raises(ValueError, match="positive finite"):
        st.step(-1e-3, speed=100.0)
    with pytest.raises(ValueError, match="finite speed"):
        st.step(1e-3, speed=float("nan"))
    with pytest.raises(KeyError, match="no force input"):
        st.set_force(3, 1.0, 0.0)


@pytest.mark.parametrize("size, norm", [(27, 0.3), (27, 5.0), (67, 90.0)])
def test_expm_taylor_matches_scipy(size, norm):
    rng = np.random.default_rng(size)
    A = rng.standard_normal((size, size))
    A -= 1.5 * np.abs(np.linalg.eigvals(A).real).max() * np.eye(size)  # stable, as a damped rotor
    A *= norm / np.abs(A).sum(axis=0).max()
    E = scipy.linalg.expm(A)
    assert np.abs(expm_taylor(A) - E).max() / np.abs(E).max() < 1e-13
