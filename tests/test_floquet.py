"""Floquet analysis (monodromy over half a revolution, Hill's method), against independent references:

- isotropic limit: with isotropic bearings the rotating-frame coefficients are constant, so
  the multipliers are e^{λT} of Eq. (27)'s eigenvalues and the resolved frequencies are
  Eq. (29)'s; the Magnus integrator is exact for constant coefficients, so 1e-8 holds;
- axisymmetric limit: a round rotor on anisotropic bearings is time-invariant in the
  stationary frame (tests/test_stationary_frame.py pins that model to an independent one);
  the rotating-frame Floquet exponents equal its eigenvalues (growth rates and stationary
  whirl speeds to 1e-8, at the default convergence target 1e-9 on the multipliers);
- the general rotor of Table 3 on its isotropic bearings (scenarios/jei_lee_general_rotor.toml):
  rotating-frame LTI says unstable 20166-24845 rpm and above 28193 rpm; the Floquet analysis
  of the same rotor in the stationary frame, where its coefficients are periodic (the rotor's
  matrices turn), is another formulation of the equations and must give the same verdicts
  and growth rates (its multipliers are −e^{λT}: the frames differ by T(π) = −I after half a
  revolution).  Tolerance 1e-6 of the largest |Re λ|: the stationary-frame monodromy is
  converged to |Δμ| ≤ 1e-8;
- Hill's method and the monodromy agree on a small asymmetric rotor on anisotropic bearings
  (two numerical methods for the same exponents; tolerance 1e-6 1/s on the growth rates);
- the batched matrix exponential equals scipy.linalg.expm (1e-13).
"""

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from rotorsim.analysis import floquet as fq
from rotorsim.analysis import stationary
from rotorsim.analysis.method import FLOQUET, formulation, whirl_modes
from rotorsim.analysis.modal import state_eigenvalues, whirl
from rotorsim.analysis.stability import growth_rate
from rotorsim.assembly import assemble

from .conftest import ANISOTROPIC_BEARINGS, RPM, TABLE3_ANISOTROPIC, round_rotor_on, small_asymmetric_rotor


def test_expm_batch_equals_scipy():
    rng = np.random.default_rng(3)
    for scale in (0.002, 0.1, 0.4, 1.0, 2.5):  # 1-norms from ~0.05 to ~50 (the Magnus generators: 10-60)
        X = rng.standard_normal((4, 20, 20)) * scale
        for A, E in zip(X, fq.expm_batch(X)):
            R = scipy.linalg.expm(A)
            assert np.max(np.abs(E - R)) <= 1e-13 * max(np.abs(R).max(), 1.0)


@pytest.mark.parametrize("speed_rpm", [5000.0, 20000.0])
def test_isotropic_limit_multipliers_and_frequencies(general_system, speed_rpm):
    speed = speed_rpm / RPM
    result = fq.floquet(general_system, speed)
    lam, _ = state_eigenvalues(general_system, speed)
    expected = np.exp(lam * np.pi / speed)
    assert np.max(np.abs(result.multipliers - expected[fq._match(result.multipliers, expected)])) <= 1e-10
    modes = fq.floquet_modes(result)
    ref = whirl(general_system, speed)
    st = ref.stationary()
    signed = st.whirl_speeds * np.where(st.forward, 1, -1)
    np.testing.assert_allclose(modes.stationary_rad_s[: len(signed)], signed, rtol=1e-8)
    np.testing.assert_allclose(np.sort(modes.rotating_rad_s)[: len(signed)], ref.whirl_speeds, rtol=1e-8)
    # The eigenvalues to 1e-8 of their size (the growth rate of a lightly damped mode is a tiny
    # part of |λ|: its log decrement carries the round-off of both eigenvalue problems).
    growth_ref = ref.eigenvalues.real[st.index]
    np.testing.assert_allclose(modes.growth_rate[: len(signed)], growth_ref, rtol=0, atol=1e-8 * np.abs(signed).min())


@pytest.mark.parametrize("speed_rpm", [2500.0, 6000.0])
def test_axisymmetric_limit_equals_the_stationary_frame_model(speed_rpm):
    system = assemble(round_rotor_on(ANISOTROPIC_BEARINGS))
    speed = speed_rpm / RPM
    result = fq.floquet(system, speed)
    assert result.convergence <= 1e-9
    modes = fq.floquet_modes(result)
    lam, q = stationary.eigenpairs(system, speed)
    keep = lam.imag > 0
    lam, f = lam[keep], stationary.forward_share(q[:, keep], system.half)
    order = np.argsort(lam.imag)
    lam, f = lam[order], f[order]
    signed = np.where(f >= 0.5, lam.imag, -lam.imag)
    k = 12  # the lowest modes; the stiff top of the spectrum is resolved to the same tolerance in |μ|
    np.testing.assert_allclose(modes.stationary_rad_s[:k], signed[:k], rtol=1e-8)
    np.testing.assert_allclose(modes.growth_rate[:k], lam.real[:k], rtol=1e-8, atol=1e-8 * np.abs(lam[:k]).max())
    np.testing.assert_allclose(modes.forward_share[:k], f[:k], atol=1e-6)


@pytest.mark.parametrize(
    ("speed_rpm", "unstable"),
    [(17000.0, False), (22000.0, True), (26000.0, False), (30000.0, True)],
)
def test_table3_rotor_stationary_frame_floquet_reproduces_rotating_frame_verdict(general_system, speed_rpm, unstable):
    speed = speed_rpm / RPM
    lam, _ = state_eigenvalues(general_system, speed)
    result = fq.floquet(general_system, speed, frame="stationary", tol=1e-8)
    assert result.model.frame == "stationary" and result.convergence <= 1e-8
    # Multipliers −e^{λT}: after half a revolution the stationary axes are the rotating ones turned by π.
    expected = -np.exp(lam * np.pi / speed)
    mu = result.multipliers
    assert np.max(np.abs(mu - expected[fq._match(mu, expected)])) <= 1e-7
    growth = np.sort(result.exponents.real)
    ref = np.sort(lam.real)
    scale = np.abs(ref).max()
    assert np.max(np.abs(growth - ref)) <= 1e-6 * scale
    assert (result.growth_rate > 0) == unstable == (lam.real.max() > 0)


@pytest.mark.slow  # Hill's dense eigenproblem of 408 complex unknowns per speed (~1 s on one BLAS thread)
def test_hill_equals_monodromy_on_a_small_asymmetric_rotor():
    system = assemble(small_asymmetric_rotor())
    assert formulation(system) == FLOQUET
    for speed_rpm in (2100.0, 2300.0):  # inside the instability band of the first modes (2041-2453 rpm)
        speed = speed_rpm / RPM
        mono = fq.floquet(system, speed, steps=512)
        assert mono.convergence <= 1e-8
        hill = fq.floquet(system, speed, method="hill", harmonics=8)
        assert hill.method == "hill" and hill.resolution == 8
        a = np.sort(mono.exponents.real)
        b = np.sort(hill.exponents.real)
        np.testing.assert_allclose(a, b, atol=1e-6)
        assert mono.growth_rate > 1.0


def test_dispatch_reports_method_and_convergence(general_scenario):
    system = assemble(dataclasses.replace(general_scenario.rotor, bearings=TABLE3_ANISOTROPIC))
    modes = whirl_modes(system, 12000 / RPM)
    assert modes.method.startswith(FLOQUET) and "Magnus steps" in modes.method
    assert modes.convergence is not None and modes.convergence <= 1e-9
    assert np.all((modes.share > 0.3) & (modes.share <= 1.0 + 1e-12))
    assert growth_rate(system, 12000 / RPM) == pytest.approx(np.max(modes.growth_rate), abs=1e-4)
