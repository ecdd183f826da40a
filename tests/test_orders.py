"""Order tracking (rotorsim.orders) against references.

References and why the tolerances are what they are:

- Synthetic stationary signals with known 1×, 2×, backward 1× and static content (and a
  non-integer order standing for free vibration), through a known speed profile (a
  ramp, θ = ½αt²): the tracked coefficients equal the known ones.  The only error is
  the quadrature of the discrete window at its edges, which falls as (samples per
  revolution)⁻³ (pinned below); the tolerances are that error at the sampling used.
- The steady forced response (Eq. 36 unbalance, Eqs. 39-40 gravity 2× with the erratum
  of PAPER-NOTES) at constant speed, simulated from the steady state: the tracked 1× and
  2× amplitude *and phase* equal the harmonic balance to the time-domain accuracy
  (test_time_domain.py holds it to 1e-6).
- A slow ramp through the gravity 2× resonance near half the first critical speed: the
  tracked 1× and 2× approach the steady response to first order in the ramp rate (the
  lag of a swept resonance); the default test holds one rate to the error that rate
  gives, the slow test shows the halving with the rate.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis.forced import response_sweep
from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.orders import order_peaks, order_summary, track_orders
from rotorsim.profiles import SpeedTable
from rotorsim.results import NodeMotion, SimulationResult
from rotorsim.simulate import Loads, simulate

from .conftest import RPM, SCENARIOS

A1, A2, BACK, SAG = 3e-5 * np.exp(0.7j), 1e-5 * np.exp(-2.0j), 4e-6 * np.exp(1.1j), -2e-4 + 5e-5j


def synthetic(theta, t, speed, p) -> SimulationResult:
    """A SimulationResult holding one node whose stationary motion is p = y + jz."""
    y, z = p.real[:, None], p.imag[:, None]
    motion = NodeMotion(y, z, 0 * y, 0 * y)
    empty = np.zeros((t.size, 0))
    return SimulationResult(t, speed, theta, np.gradient(speed, t), motion, motion, empty, empty, (3,), ())


def ramp_signal(rate_rpm_per_s=4000.0, duration=2.0, sample_rate=4000.0, extra=0.0):
    alpha = rate_rpm_per_s / RPM
    t = np.arange(0.0, duration, 1.0 / sample_rate)
    theta = 0.5 * alpha * t**2
    p = SAG + A1 * np.exp(1j * theta) + A2 * np.exp(2j * theta) + BACK * np.exp(-1j * theta) + extra * np.exp(3.7j * theta)
    return synthetic(theta, t, alpha * t, p)


def test_known_orders_through_a_ramp():
    # 0 -> 8000 rpm in 2 s at 4 kHz: at least 30 samples per revolution
    res = ramp_signal(extra=5e-5)
    tr = track_orders(res, (1, 2, -1, 0))
    ok = tr.valid
    assert ok.sum() > 0.8 * res.samples and not ok[0] and not ok[-1]
    # 1e-5 of the largest component (the sag) at 30 samples per revolution; the 3.7×
    # content is 1.7 orders (6.8 window bins) away: a Hann sidelobe of 1e-3 at most
    bound = 1e-5 * abs(SAG) + 1e-3 * 5e-5
    for order, ref in ((1, A1), (2, A2), (-1, BACK), (0, SAG)):
        err = np.abs(tr.coefficient(order)[ok, 0] - ref).max()
        assert err < bound, (order, err)
    for order, ref in ((1, A1), (2, A2)):  # the phase to the same bound, as an angle
        np.testing.assert_allclose(tr.phase(order)[ok, 0], np.angle(ref), atol=bound / abs(ref))


def test_window_edges_are_nan_and_the_window_is_in_revolutions():
    res = ramp_signal()
    for revs in (2.0, 4.0, 8.0):
        tr = track_orders(res, revolutions=revs)
        ok = tr.valid
        theta = res.angle
        assert theta[ok][0] - theta[0] >= np.pi * revs - 1e-9
        assert theta[-1] - theta[ok][-1] >= np.pi * revs - 1e-9
        assert theta[ok][0] - theta[0] < np.pi * revs + 2 * np.pi * 0.05  # first sample after the half window


def test_quadrature_error_falls_as_the_cube_of_the_sampling():
    """The tolerance above: leakage of the discrete window from its edges, O((Δθ/window)³)."""

    def error(samples_per_rev):
        theta = 0.123 + np.arange(4000) * 2 * np.pi / samples_per_rev
        t = theta / 100.0
        res = synthetic(theta, t, np.full_like(t, 100.0), SAG + A1 * np.exp(1j * theta))
        tr = track_orders(res, (1,))
        return np.abs(tr.coefficient(1)[tr.valid, 0] - A1).max() / abs(SAG)

    e = [error(s) for s in (15.3, 30.7, 61.3)]
    assert e[0] < 3e-6
    for coarse, fine in zip(e, e[1:]):
        assert 5 < coarse / fine < 12  # 2³ = 8


def test_linear_amplitude_change_is_read_at_the_window_centre():
    # a centred, symmetric window reads a coefficient that changes linearly in θ at its centre
    theta = 0.3 + np.arange(20000) * 2 * np.pi / 50
    t = theta / 300.0
    c = A1 * (1 + theta / theta[-1])
    res = synthetic(theta, t, np.full_like(t, 300.0), c * np.exp(1j * theta))
    tr = track_orders(res, (1,))
    ok = tr.valid
    assert np.abs(tr.coefficient(1)[ok, 0] - c[ok]).max() < 1e-7 * abs(A1)


def resonance_sweep(rate_rpm_per_s, wn=3000 / RPM, zeta=0.05):
    """The 1× of a single-DOF steady resonance H(Ω) at 3000 rpm, ζ = 0.05, swept 0 -> 4000 rpm, plus a sag."""
    res = ramp_signal(rate_rpm_per_s=rate_rpm_per_s, duration=4000 / rate_rpm_per_s, sample_rate=8000.0)
    H = 1e-5 * wn**2 / (wn**2 - res.speed**2 + 2j * zeta * wn * res.speed)
    return synthetic(res.angle, res.t, res.speed, H * np.exp(1j * res.angle) + SAG), H


def test_peaks_of_a_known_resonance_curve():
    wn, zeta = 3000 / RPM, 0.05
    res, H = resonance_sweep(750.0)
    (one, two) = order_peaks(res)
    assert (one["node"], one["order"], two["order"]) == (3, 1, 2)
    # the window averages H over a speed span of σ_Ω = 0.181·2πR·Ω̇/Ω (1.1 rpm here); the
    # peak reads low by about (σ_Ω/γ)² = 0.5 % (γ = ζω_n, the half-power half-width)
    assert one["speed_rpm"] == pytest.approx(wn * np.sqrt(1 - 2 * zeta**2) * RPM, rel=2e-3)
    assert one["amplitude_m"] == pytest.approx(1e-5 / (2 * zeta * np.sqrt(1 - zeta**2)), rel=1e-2)
    k = int(np.argmin(np.abs(res.t - one["t_s"])))
    assert one["phase_rad"] == pytest.approx(np.angle(H[k]), abs=0.02)  # -π/2 at the peak
    assert two["amplitude_m"] < 1e-3 * one["amplitude_m"]


def test_peak_deficit_follows_the_window_smoothing_law():
    """The rule of thumb in the module docstring: deficit ≈ (σ_Ω/γ)² at the peak (second order)."""
    wn, zeta = 3000 / RPM, 0.05
    rate = 3000.0
    res, _ = resonance_sweep(rate)
    (one, _) = order_peaks(res)
    deficit = 1 - one["amplitude_m"] * 2 * zeta * np.sqrt(1 - zeta**2) / 1e-5
    sigma = 0.181 * 2 * np.pi * 4 * (rate / RPM) / wn
    assert 0.6 < deficit / (sigma / (zeta * wn)) ** 2 < 1.0  # higher orders make it a little less


def test_short_or_reversing_runs_give_nan_and_none():
    res = ramp_signal(duration=0.02)  # less than a window
    tr = track_orders(res)
    assert not tr.valid.any()
    assert all(p["amplitude_m"] is None for p in tr.peaks())
    back = dataclasses.replace(ramp_signal(), angle=-ramp_signal().angle)
    assert not track_orders(back).valid.any()
    s = order_summary(ramp_signal())
    assert s["window"]["revolutions"] == 4.0 and s["window"]["type"] == "hann" and len(s["peaks"]) == 2


@pytest.fixture(scope="module")
def shaft():
    """The uniform asymmetric shaft of gravity_half_critical.toml with distributed unbalance on element 3."""
    from rotorsim.scenario import load

    scenario = load(SCENARIOS / "gravity_half_critical.toml")
    rotor = scenario.rotor
    elements = list(rotor.elements)
    elements[2] = dataclasses.replace(elements[2], eccentricity=(2e-5, 0.0, 2e-5, 1e-5))
    return dataclasses.replace(rotor, elements=tuple(elements)), scenario.gravity


def steady(system, speeds, gravity, node):
    ref = response_sweep(system, speeds, nodes=[node], gravity=gravity)
    return ref.unbalance[:, 0] * np.exp(1j * ref.unbalance_phase[:, 0]), ref.gravity_2x[:, 0] * np.exp(
        1j * ref.gravity_2x_phase[:, 0]
    )


@pytest.mark.parametrize("rpm", [1500.0, 2267.2, 4500.0, 6000.0])
def test_constant_speed_tracks_equal_the_harmonic_balance(shaft, rpm):
    rotor, gravity = shaft
    system = assemble(rotor)
    res = simulate(
        system,
        SpeedTable.constant(rpm / RPM),
        0.3,
        sample_rate=8000,
        loads=Loads(gravity=gravity),
        initial="steady",
        nodes=[2, 3],
    )
    tr = track_orders(res)
    ok = tr.valid
    for j, node in enumerate((2, 3)):
        r1, r2 = steady(system, [rpm / RPM], gravity, node)
        # amplitude and phase together: the complex coefficients
        assert np.abs(tr.coefficient(1)[ok, j] - r1[0]).max() < 1e-6 * abs(r1[0])
        assert np.abs(tr.coefficient(2)[ok, j] - r2[0]).max() < 1e-6 * abs(r2[0])


def ramp_error(rotor, gravity, rate_rpm_per_s, modes=8):
    """Largest error of the tracked 1× and 2× at node 3 against Eqs. 36, 39-40, 2050-2550 rpm."""
    rotor = dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, 4e4) for b in rotor.bearings))
    system = assemble(rotor)
    lo, hi = 1900.0, 2700.0  # the ramp start's transient decays as e^{-100 t} before 2050 rpm
    res = simulate(
        system,
        SpeedTable.ramp(lo / RPM, hi / RPM, rate_rpm_per_s / RPM),
        (hi - lo) / rate_rpm_per_s,
        sample_rate=2000,
        modes=modes,
        loads=Loads(gravity=gravity),
        initial="steady",
        nodes=[3],
    )
    tr = track_orders(res)
    ok = tr.valid
    grid = np.linspace(2050, 2550, 26) / RPM
    r1, r2 = steady(system, grid, gravity, 3)

    def at(c):
        return np.interp(grid, tr.speed[ok], c[ok, 0].real) + 1j * np.interp(grid, tr.speed[ok], c[ok, 0].imag)

    c1, c2 = at(tr.coefficient(1)), at(tr.coefficient(2))
    assert grid[np.argmax(np.abs(r2))] * RPM == pytest.approx(2420, abs=25)  # the 2× peak lies inside the grid
    return np.abs(c1 - r1).max() / np.abs(r1).max(), np.abs(c2 - r2).max() / np.abs(r2).max(), c1, c2, r1, r2


def test_slow_ramp_tracks_approach_the_steady_response(shaft):
    e1, e2, *_ = ramp_error(*shaft, 800.0)
    # at 800 rpm/s the lag of the swept 2× resonance is 2.0 % of its peak, 0.5 % on the 1×
    assert e2 < 0.03 and e1 < 0.01


@pytest.mark.slow
def test_ramp_error_is_first_order_in_the_rate(shaft):
    fast = ramp_error(*shaft, 800.0)
    slow = ramp_error(*shaft, 400.0)
    assert 1.7 < fast[1] / slow[1] < 2.3  # the 2× error halves with the rate
    # Richardson extrapolation to rate 0 leaves the second-order error
    r2 = slow[5]
    assert np.abs(2 * slow[3] - fast[3] - r2).max() / np.abs(r2).max() < 2e-3
