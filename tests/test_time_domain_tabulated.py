"""Bearings tabulated against speed in the time domain, while the speed changes.

Reference: solve_ivp (DOP853 at rtol 1e-11) on the rotating-frame equations with every
bearing's coefficients taken at the current Ω in the right-hand side, the general path
every fast path is pinned to (issue #12).  That right-hand side is itself pinned at a
constant speed by tests/test_periodic_time_domain.py (free decay = the Floquet growth
rate with the bearings at that speed).  Here the fast paths must follow it through a
ramp across the table: `simulate`'s default (Magnus steps with the bearings fitted over
the speeds of each stretch) and `RotorStepper` (the FMU's engine), full and reduced.
Without the split at the table's kinks the fast paths were off by 9e-6 of the bearing force
at any rtol (all five tests fail that way).  Tolerance 1e-6 of the largest output: the
propagators' own error control is set to rtol 1e-9 (measured: 1.5e-9), well below it; the
reduced runs are compared with the reduced reference.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import SolverSettings, simulate
from rotorsim.stepper import RotorStepper

from .conftest import RPM, small_asymmetric_rotor

TABLES = tuple(Bearing.isotropic(n, (3e6, 9e6, 6e6), (200.0, 800.0, 500.0), speeds=(0.0, 300.0, 600.0)) for n in (1, 3))
DT, STEPS, NODES = 1e-3, 60, (1, 2, 3)
#: 0 -> 4500 rpm in 0.06 s: Ω crosses the table's middle breakpoint (300 rad/s = 2865 rpm).
PROFILE = SpeedTable.ramp(0.0, 4500 / RPM, 4500 / RPM / 0.0601)


@pytest.fixture(scope="module")
def system():
    return assemble(small_asymmetric_rotor(TABLES))


def reference(system, modes):
    res = simulate(
        system, PROFILE, DT * STEPS, t_eval=DT * np.arange(STEPS + 1), modes=modes, initial="sag",
        solver=SolverSettings(method="DOP853", rtol=1e-11), nodes=NODES,
    )  # fmt: skip
    assert res.status == "ok", res.message
    return res


def outputs(res):
    return {"y": res.stationary.y, "z": res.stationary.z, "bearing_fy": res.bearing_fy, "bearing_fz": res.bearing_fz}


def close(got: dict, want: dict):
    for key, w in want.items():
        np.testing.assert_allclose(got[key], w, atol=1e-6 * np.abs(w).max(), err_msg=key)


@pytest.mark.parametrize("modes", [0, 4])
def test_default_path_follows_solve_ivp_through_the_table(system, modes):
    res = simulate(
        system, PROFILE, DT * STEPS, t_eval=DT * np.arange(STEPS + 1), modes=modes, initial="sag",
        solver=SolverSettings(rtol=1e-9), nodes=NODES,
    )  # fmt: skip
    assert res.status == "ok", res.message
    assert any(s["propagator"] == "magnus" for s in res.info["stretches"]), res.info  # the fast path ran
    close(outputs(res), outputs(reference(system, modes)))


@pytest.mark.parametrize("modes", [0, 4])
def test_stepper_follows_solve_ivp_through_the_table(system, modes):
    st = RotorStepper(system, modes=modes, sensor_nodes=NODES, solver=SolverSettings(rtol=1e-9))
    st.reset(0.0, 0.0, acceleration=PROFILE.state(0.0)[1], initial="sag")
    rows = [st.outputs()]
    for k in range(STEPS):
        speed, accel, _ = PROFILE.state(k * DT)
        st.step(DT, speed=speed, acceleration=accel)
        rows.append(st.outputs())
    got = {key: np.array([r[key] for r in rows]) for key in ("y", "z", "bearing_fy", "bearing_fz")}
    close(got, outputs(reference(system, modes)))


def test_torque_drive_through_the_table(system):
    """A torque run-up (the spin a state) across the table: the kink crossing is found on the
    drive's own spin; `simulate`'s default and the stepper against solve_ivp."""
    from rotorsim.profiles import TorqueDrive

    accel = 4500 / RPM / 0.0601
    drive = TorqueDrive(accel * system.polar_inertia, 0.0, 0.05, 0.0, initial_speed=0.0)
    t = DT * np.arange(STEPS + 1)
    run = dict(t_eval=t, initial="sag", nodes=NODES)
    ref = simulate(system, drive, DT * STEPS, solver=SolverSettings(method="DOP853", rtol=1e-11), **run)
    res = simulate(system, drive, DT * STEPS, solver=SolverSettings(rtol=1e-9), **run)
    assert ref.status == "ok" and res.status == "ok"
    assert ref.speed.max() > 300.0  # the table's middle speed is crossed
    assert any(s["propagator"] == "magnus" for s in res.info["stretches"]), res.info
    close(outputs(res), outputs(ref))
    st = RotorStepper(system, drive="torque", load_viscous=0.05, sensor_nodes=NODES, solver=SolverSettings(rtol=1e-9))
    st.reset(0.0, 0.0, drive_torque=drive.drive_torque, initial="sag")
    rows = [st.outputs()]
    for _ in range(STEPS):
        st.step(DT, drive_torque=drive.drive_torque)
        rows.append(st.outputs())
    close({key: np.array([r[key] for r in rows]) for key in ("y", "z", "bearing_fy", "bearing_fz")}, outputs(ref))
