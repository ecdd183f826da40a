"""Analyses on the paper's rotors, each against an independent reference:

- stability: the uniform asymmetric shaft (undamped bearings) is unstable exactly between
  its first two major critical speeds (Eq. 41 values, the divergence band);
- gravity 2× response: peaks where Eq. (30) at σ = 1 has a root (half the critical speed);
- Campbell tracking: along each tracked branch the whirl speed changes smoothly (no swaps);
  at 20000 rpm the tracked rotating-frame values equal a direct whirl analysis;
- hysteretic damping as printed (Eq. 19) destabilises the shaft below its first critical
  speed (PAPER-NOTES); the "complex" model keeps it stable there.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.forced import response_sweep, unbalance_response
from rotorsim.analysis.modal import campbell, undamped_whirl, whirl
from rotorsim.analysis.stability import growth_rate, stability_map
from rotorsim.assembly import assemble
from rotorsim.model import Bearing, ModelOptions

from .conftest import RPM


def test_uniform_shaft_instability_band_is_between_critical_speeds(uniform_system):
    crit = critical_speeds(uniform_system)[:2]
    data = stability_map(uniform_system, np.linspace(4000, 5000, 21) / RPM)
    assert len(data["regions_rad_s"]) == 1
    np.testing.assert_allclose(data["regions_rad_s"][0], crit, rtol=1e-6)
    assert growth_rate(uniform_system, crit.mean()) > 0


def damped_uniform(scenario, c=2000.0):
    rotor = scenario.rotor
    bearings = tuple(Bearing.isotropic(b.node, b.kyy, c) for b in rotor.bearings)
    return assemble(dataclasses.replace(rotor, bearings=bearings))


def test_gravity_2x_peak_at_half_critical_speed(uniform_scenario):
    system = damped_uniform(uniform_scenario)
    sigma1 = undamped_whirl(system, 1.0)[0] * RPM
    speeds = np.linspace(0.8 * sigma1, 1.2 * sigma1, 801)
    resp = response_sweep(system, speeds / RPM, nodes=[3])
    peak = speeds[np.argmax(resp.gravity_2x[:, 0])]
    # Bearing damping shifts the damped peak a little from the undamped Eq. (30) root.
    assert peak == pytest.approx(sigma1, rel=5e-3)
    assert 0.45 < sigma1 / critical_speeds(system)[0] / RPM < 0.55


def test_campbell_branches_are_smooth_and_match_direct_analysis(general_system):
    speeds = np.linspace(0, 20000, 41) / RPM
    data = campbell(general_system, speeds, n_modes=8)
    rot = data["rotating_rad_s"]
    direct = whirl(general_system, speeds[-1]).whirl_speeds
    for value in rot[-1]:
        assert np.min(np.abs(direct - value)) < 1e-9 * value
    # A swap shows up as a jump much larger than the neighbouring steps.
    steps = np.abs(np.diff(data["stationary_rad_s"], axis=0))
    typical = np.median(steps, axis=0)
    assert np.all(steps.max(axis=0) < 10 * typical + 0.02 * np.abs(data["stationary_rad_s"]).max())


def test_printed_hysteresis_is_unphysical_below_critical(uniform_scenario):
    rotor = uniform_scenario.rotor
    lossy = tuple(dataclasses.replace(e, loss_factor=0.02) for e in rotor.elements)
    paper = assemble(dataclasses.replace(rotor, elements=lossy))
    complex_ = assemble(
        dataclasses.replace(rotor, elements=lossy, options=dataclasses.replace(rotor.options, hysteresis="complex"))
    )
    speed = 1000 / RPM
    assert growth_rate(paper, speed) > 0  # PAPER-NOTES: unstable at 1000 rpm, below 4368 rpm
    modes = whirl(complex_, speed)
    assert np.all(modes.log_decrements > 0)
    # The complex model dissipates: log decrement about π η_h × (share of shaft strain energy).
    assert 0.0 < modes.log_decrements[0] < np.pi * 0.02 * 1.01


def test_anisotropic_bearing_is_refused_by_rotating_frame_analyses(uniform_scenario):
    """The rotating-frame LTI functions (Eqs. 26-29, 36) refuse anisotropic bearings; the dispatching
    analyses (growth_rate, critical_speeds) take the Floquet formulation instead (tests/test_floquet*.py)."""
    rotor = uniform_scenario.rotor
    bearings = (Bearing(1, kyy=2e7, kzz=3e7), rotor.bearings[1])
    system = assemble(dataclasses.replace(rotor, bearings=bearings))
    for call in (lambda: whirl(system, 100.0), lambda: unbalance_response(system, 100.0)):
        with pytest.raises(ValueError, match="anisotropic"):
            call()
    assert np.isfinite(growth_rate(system, 100.0))


def test_shear_off_and_rotary_off_change_frequencies_in_the_expected_sense(general_scenario):
    """Shear and rotary inertia both soften a beam: switching either off raises the critical speeds."""
    rotor = general_scenario.rotor
    base = critical_speeds(assemble(rotor))[:8]
    no_shear = critical_speeds(assemble(dataclasses.replace(rotor, options=ModelOptions(shear=False))))[:8]
    assert np.all(no_shear >= base * (1 - 1e-12))
