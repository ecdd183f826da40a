"""Every fast propagator of the time-integration core against solve_ivp at tight tolerance.

Reference: ``solve_ivp`` (DOP853, rtol 1e-12, atol scaled from the static response) on the
same equations and coordinates (the general integrator of rotorsim.timedomain), sampled at
the same instants (at rtol 1e-11 the default absolute floor leaves 2e-7 of error across a
table with a kink every millisecond; at 1e-12, 6e-9, measured against an atol of 1e-20).  The fast paths (docs/time-integration.md, §2) are run at rtol 1e-10:
their local error per step is then below 1e-10 of the state in the norm of the error
control, and after a few hundred steps their samples agree with the reference to a few
1e-9 of the largest value of each channel; 1e-7 leaves margin for the reference's own
error and still fails on any wrong
term (a missing Ω̇ H q is ~1e-3, an interpolation in speed off by one step ~1e-4).

- simulate(), speed table with a breakpoint off the sample grid (a composite step), full
  and reduced model, gravity + unbalance + a stationary force, from the static sag;
- simulate(), torque drive with friction, viscous and quadratic load torques;
- RotorStepper: a held ramp, an acceleration input that changes at every step, a staircase
  of held speeds, a torque that changes once, against its own per-step solve_ivp path;
- the error control: tightening rtol tightens the result, within the requested order;
- the spin of a torque drive from rest (Coulomb friction) against the closed form.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotorsim.assembly import assemble
from rotorsim.profiles import SpeedTable, TorqueDrive
from rotorsim.simulate import Force, Loads, SolverSettings, simulate
from rotorsim.stepper import RotorStepper

from .conftest import RPM

FAST = SolverSettings(method="auto", rtol=1e-10)
REFERENCE = SolverSettings(method="DOP853", rtol=1e-12)
NODES = (1, 4, 8)


def _relative(a, b):
    scale = np.abs(b).max()
    return float(np.abs(a - b).max() / scale) if scale else float(np.abs(a).max())


def _compare(fast, ref, tol):
    assert fast.samples == ref.samples
    for frame in ("stationary", "rotating"):
        for key in ("y", "z", "gamma", "beta"):
            a, b = getattr(getattr(fast, frame), key), getattr(getattr(ref, frame), key)
            assert _relative(a, b) < tol, (frame, key, _relative(a, b))
    for key in ("bearing_fy", "bearing_fz", "speed", "angle"):
        assert _relative(getattr(fast, key), getattr(ref, key)) < tol, key


@pytest.fixture(scope="module")
def rotor(general_scenario):
    rotor = general_scenario.rotor
    disks = (
        dataclasses.replace(rotor.disks[0], eccentricity=(1e-5, 0.0)),
        dataclasses.replace(rotor.disks[1], eccentricity=(0.0, 2e-5)),
    )
    return assemble(dataclasses.replace(rotor, disks=disks))


LOADS = Loads(forces=(Force(4, 120.0, -60.0),))


# The full-model references (DOP853 at rtol 1e-12 on the 32-DOF model) take ~10 s each: slow.
@pytest.mark.parametrize("modes, duration", [pytest.param(0, 0.08, marks=pytest.mark.slow), (6, 0.25)])
def test_speed_table_magnus_equals_solve_ivp(rotor, modes, duration):
    """A ramp, a breakpoint at 0.0537 s (between samples), a slower ramp: Magnus maps and one composite step."""
    table = SpeedTable((0.0, 0.0537, 0.4), (0.0, 3000 / RPM, 5000 / RPM))
    kw = dict(sample_rate=2000, modes=modes, loads=LOADS, initial="sag", nodes=NODES)
    fast = simulate(rotor, table, duration, solver=FAST, **kw)
    ref = simulate(rotor, table, duration, solver=REFERENCE, **kw)
    picked = {s["propagator"] for s in fast.info["stretches"]}
    assert picked == {"magnus"} and fast.info["rhs_calls"] == 0
    assert any(s.get("composite") for s in fast.info["stretches"])
    _compare(fast, ref, 1e-7)


@pytest.mark.parametrize("modes, duration", [pytest.param(0, 0.06, marks=pytest.mark.slow), (6, 0.2)])
def test_torque_drive_magnus_equals_solve_ivp(rotor, modes, duration):
    drive = TorqueDrive(1500.0, load_torque=40.0, load_viscous=0.8, load_quadratic=1e-3, initial_speed=150.0)
    kw = dict(sample_rate=2000, modes=modes, loads=LOADS, nodes=NODES)
    fast = simulate(rotor, drive, duration, solver=FAST, **kw)
    ref = simulate(rotor, drive, duration, solver=REFERENCE, **kw)
    assert {s["propagator"] for s in fast.info["stretches"]} == {"magnus"}
    _compare(fast, ref, 1e-7)


@pytest.mark.slow  # a full-model reference
def test_error_control_follows_the_tolerance(rotor):
    table = SpeedTable.ramp(0.0, 6000 / RPM, 6000 / RPM / 0.1)
    kw = dict(sample_rate=1000, modes=0, loads=LOADS, initial="rest", nodes=NODES)
    ref = simulate(rotor, table, 0.1, solver=REFERENCE, **kw)
    errors = {}
    for rtol in (1e-5, 1e-9):
        fast = simulate(rotor, table, 0.1, solver=SolverSettings(rtol=rtol), **kw)
        errors[rtol] = _relative(fast.stationary.y, ref.stationary.y)
    # local error per step below rtol: after 100 steps the samples are within 100 rtol
    assert errors[1e-5] < 1e-3 and errors[1e-9] < 1e-7
    assert errors[1e-9] < errors[1e-5]


def _stepper(system, modes, drive, inputs, method, dt=1e-3, **kw):
    st = RotorStepper(
        system,
        modes=modes,
        loads=LOADS,
        drive=drive,
        sensor_nodes=NODES,
        method=method,
        solver=SolverSettings(rtol=1e-11 if method == "solve_ivp" else 1e-10),
        **kw,
    )
    first = inputs[0]
    if drive == "torque":
        st.reset(first["speed0"], 0.0, drive_torque=first["drive_torque"])
    else:
        st.reset(first["speed"], 0.0, acceleration=first.get("acceleration", 0.0))
    rows = []
    for u in inputs:
        st.step(dt, **{k: v for k, v in u.items() if k != "speed0"})
        rows.append(st.outputs())
    return {k: np.array([r[k] for r in rows]) for k in ("y", "z", "bearing_fy", "bearing_fz", "speed", "angle")}


def _inputs(case, steps):
    if case == "held ramp":
        return "kinematic", [{"speed": 200.0 + 300.0 * k * 1e-3, "acceleration": 300.0} for k in range(steps)]
    if case == "changing acceleration":
        speeds, accels = [200.0], [300.0 + 200.0 * np.sin(0.3 * k) for k in range(steps)]
        for a in accels[:-1]:
            speeds.append(speeds[-1] + a * 1e-3)
        return "kinematic", [{"speed": w, "acceleration": a} for w, a in zip(speeds, accels)]
    if case == "staircase":
        return "kinematic", [{"speed": 200.0 + 2.0 * (k // 3)} for k in range(steps)]
    if case == "torque changes every step":  # a PI drive's input: a direct step every step
        return "torque", [{"speed0": 100.0, "drive_torque": 1100.0 + 300.0 * np.sin(0.3 * k)} for k in range(steps)]
    return "torque", [{"speed0": 100.0, "drive_torque": 900.0 if k < steps // 2 else 1400.0} for k in range(steps)]


#: Load models of the torque cases: with a Coulomb part, and linear (T_0 = c_2 = 0: the spin's affine form).
TORQUE_LOADS = {"friction": {"load_viscous": 1.0, "load_torque": 20.0}, "linear": {"load_viscous": 1.0}}


def _check(fast, ref):
    for key in ("y", "z", "bearing_fy", "bearing_fz"):
        assert _relative(fast[key], ref[key]) < 1e-7, key
    assert _relative(fast["speed"], ref["speed"]) < 1e-10
    assert _relative(fast["angle"], ref["angle"]) < 1e-10


@pytest.mark.parametrize(
    "case, load",
    [
        ("held ramp", None),
        ("changing acceleration", None),
        ("staircase", None),
        ("torque changes once", "friction"),
        ("torque changes once", "linear"),
        ("torque changes every step", "friction"),
        ("torque changes every step", "linear"),
    ],
)
def test_stepper_fast_paths_equal_its_solve_ivp(rotor, case, load):
    """Reduced model (r = 6), 60 steps of 1 ms, against the stepper's per-step solve_ivp (basis refreshes:
    tests/test_fmu_stepper.py)."""
    drive, inputs = _inputs(case, 60)
    kw = TORQUE_LOADS[load] if drive == "torque" else {}
    _check(_stepper(rotor, 6, drive, inputs, "exact", **kw), _stepper(rotor, 6, drive, inputs, "solve_ivp", **kw))


@pytest.mark.slow  # full-model references
@pytest.mark.parametrize("case", ["held ramp", "changing acceleration", "torque changes once"])
def test_stepper_full_model_equals_simulate_solve_ivp(rotor, case):
    """Full model, 40 steps, against one solve_ivp run of the same profile (the per-step one is slow here)."""
    drive, inputs = _inputs(case, 40)
    if drive == "torque":
        kw = {"load_viscous": 1.0, "load_torque": 20.0}
        kin = TorqueDrive(lambda t, w: 900.0 if t < 0.02 else 1400.0, 20.0, 1.0, initial_speed=100.0)
    else:
        kw = {}
        times = np.arange(len(inputs) + 1) * 1e-3
        speeds = [u["speed"] for u in inputs] + [inputs[-1]["speed"] + inputs[-1]["acceleration"] * 1e-3]
        kin = SpeedTable(tuple(times), tuple(speeds))
    fast = _stepper(rotor, 0, drive, inputs, "exact", **kw)
    ref = simulate(rotor, kin, 0.04, sample_rate=1000, loads=LOADS, solver=REFERENCE, nodes=NODES)
    want = {
        "y": ref.stationary.y[1:],
        "z": ref.stationary.z[1:],
        "bearing_fy": ref.bearing_fy[1:],
        "bearing_fz": ref.bearing_fz[1:],
        "speed": ref.speed[1:],
        "angle": ref.angle[1:],
    }
    _check(fast, want)


def test_a_force_given_as_a_function_takes_solve_ivp_and_equals_the_held_force(rotor):
    """The general path (forces as functions of t) and the fast one (held forces) on the same loads."""
    table = SpeedTable.ramp(1000 / RPM, 4000 / RPM, 3000 / RPM / 0.05)
    kw = dict(sample_rate=2000, modes=6, initial="sag", nodes=NODES)
    held = simulate(rotor, table, 0.05, loads=LOADS, solver=FAST, **kw)
    function = Loads(forces=(Force(4, function=lambda t: (120.0, -60.0)),))
    general = simulate(rotor, table, 0.05, loads=function, solver=SolverSettings(rtol=1e-12), **kw)
    assert {s["propagator"] for s in general.info["stretches"]} == {"solve_ivp"}
    assert {s["propagator"] for s in held.info["stretches"]} == {"magnus"}
    _compare(held, general, 1e-7)


def test_coulomb_friction_at_rest_against_the_closed_form():
    """From rest a drive torque T above the friction T_0 accelerates at (T − T_0)/Ip (closed form,
    constant while no other load acts: RK4 of the spin is then exact); below T_0 the rotor stays
    at rest; the batch drive (profiles.TorqueDrive), the step maps' spin (Torque) and its array
    form agree."""
    from rotorsim.profiles import friction_torque
    from rotorsim.timedomain.propagators import Torque

    Ip, h = 0.05, 1e-3
    for T, T0 in ((900.0, 20.0), (-900.0, 20.0), (10.0, 20.0), (-10.0, 20.0)):
        a = np.sign(T) * max(abs(T) - T0, 0.0) / Ip
        assert TorqueDrive(T, load_torque=T0).torque(0.0, 0.0) / Ip == pytest.approx(a, rel=1e-15, abs=0.0)
        speed, angle = Torque(T, Ip, T0).advance(0.0, h, 1)
        assert speed == pytest.approx(a * h, rel=1e-13, abs=0.0) and angle == pytest.approx(0.5 * a * h * h, rel=1e-13, abs=0.0)
        assert Torque(T, Ip, T0).acceleration(np.array([0.0]))[0] == pytest.approx(a, rel=1e-15, abs=0.0)
    speeds = np.array([-3.0, 0.0, 2.0])
    assert np.array_equal(friction_torque(20.0, speeds, 5.0), [-20.0, 5.0, 20.0])
