"""``modes = "auto"`` and the solve_ivp method by stiffness (issue #16) against closed forms.

Reference: a Jeffcott rotor (tests/conftest.py: a near-massless shaft, a 10 kg point mass at
mid-span, stiff bearings) whose lateral natural frequency is sqrt(k/m) per plane, with k the
mid-span stiffness in series with the bearings (closed form), and whose shaft modes lie
near 1e6 rad/s.  ``modes = "auto"`` must keep the one mode per plane below the cutoff
(MODE_MARGIN × order × top speed) and the reduced run must equal the full model's exact
transition within the static correction's accuracy (1e-6 of the response: the truncated
modes are 3000 times stiffer, so their dynamic response is 1e-7 of their static one);
keeping the 1e6 rad/s mode warns.  The stiffness ratio ω_max / max(3 Ω_max, ω_low) picks
Radau for this rotor and DOP853 for the Table 3 rotor (ratio 14, where DOP853 is faster,
benchmarks/RESULTS.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Force, Loads, SolverSettings, simulate
from rotorsim.timedomain import choice
from rotorsim.timedomain.equations import Coordinates

from .conftest import jeffcott


@pytest.fixture(scope="module")
def stiff_jeffcott():
    system, (k_y, k_z) = jeffcott(1e6, 1e6, eccentricity=(1e-5, 0.0), disk_c=200.0)
    return system, math.sqrt(k_y / 10.0)


def test_auto_keeps_the_modes_below_the_cutoff(stiff_jeffcott):
    system, w1 = stiff_jeffcott
    fy, fz = choice.plane_frequencies(system)
    assert fy[0] == pytest.approx(w1, rel=1e-3) and fz[0] == pytest.approx(w1, rel=1e-3)
    assert fy[1] > 1e3 * w1  # the shaft's own modes
    top = 0.9 * w1
    assert choice.auto_modes(system, top, Loads()) == 1
    res = simulate(system, SpeedTable.constant(top), 0.05, modes="auto", loads=Loads(gravity=(0.0, 0.0)), initial="rest")
    assert res.info["modes"] == 1


def test_auto_reduced_run_equals_the_full_model(stiff_jeffcott):
    system, w1 = stiff_jeffcott
    profile = SpeedTable.ramp(0.0, 0.9 * w1, 0.9 * w1 / 0.2)
    kw = dict(sample_rate=2000, loads=Loads(gravity=(0.0, 0.0)), initial="rest", solver=SolverSettings(rtol=1e-10))
    full = simulate(system, profile, 0.25, modes=0, **kw)
    auto = simulate(system, profile, 0.25, modes="auto", **kw)
    assert auto.info["modes"] == 1
    scale = np.abs(full.stationary.y).max()
    np.testing.assert_allclose(auto.stationary.y, full.stationary.y, atol=1e-6 * scale)
    np.testing.assert_allclose(auto.stationary.z, full.stationary.z, atol=1e-6 * scale)


def test_a_mode_far_above_the_cutoff_warns(stiff_jeffcott):
    system, w1 = stiff_jeffcott
    with pytest.warns(choice.ModeSelectionWarning, match="modes = 'auto' keeps 1"):
        simulate(system, SpeedTable.constant(0.5 * w1), 0.01, modes=2, loads=Loads(gravity=(0.0, 0.0)))


def test_the_solver_is_chosen_by_stiffness(stiff_jeffcott, general_system):
    system, w1 = stiff_jeffcott
    kin = SpeedTable.constant(0.5 * w1)
    assert choice.ivp_method(Coordinates(system, None, 0.0), kin) == "Radau"
    assert choice.ivp_method(Coordinates(general_system, None, 0.0), SpeedTable.constant(2000.0)) == "DOP853"
    # Where solve_ivp runs (here a force given as a function of time), the run says what it picked.
    # The force is zero, so the run from the steady state is the exact transition's own: compared
    # below at the test's rtol (a start from rest, or an anisotropic bearing, which the steady
    # state leaves out, would ring the 1e7 rad/s shaft modes, which any integrator must then resolve).
    loads = Loads(gravity=(0.0, 0.0))
    pushed = Loads(gravity=(0.0, 0.0), forces=(Force(2, function=lambda t: (0.0, 0.0)),))
    res = simulate(system, kin, 0.002, sample_rate=2000, loads=pushed)
    assert res.status == "ok"
    assert res.info["ivp_method"] == "Radau"
    assert {s["propagator"] for s in res.info["stretches"]} == {"solve_ivp"}
    assert all(s["method"] == "Radau" for s in res.info["stretches"])
    exact = simulate(system, kin, 0.002, sample_rate=2000, loads=loads)
    assert {s["propagator"] for s in exact.info["stretches"]} == {"exact"}
    scale = np.abs(exact.stationary.y).max()
    np.testing.assert_allclose(res.stationary.y, exact.stationary.y, atol=1e-6 * scale)
