"""Random and extreme rotors: the matrix invariants hold, and results are right or warned about.

References, by test:

- invariants of Eq. (25) for any rotor (Sec. 3): M, N symmetric, M positive definite, G skew;
  K and C symmetric but for the bearings' cross-coupled terms (Eq. 24), which are known;
- a rotor on no bearings: the four rigid-body motions (translation and tilt in each plane) are
  the null space of K exactly, so at Ω = 0 it has four zero-frequency modes and no fifth;
- very stiff bearings: as k grows the results converge to those of the same mesh with the
  bearing DOFs removed (pinned supports), the difference falling as 1/k (bearing flexibility);
- a very short element: as its length l goes to 0 the rotor converges to the one without it
  (its two nodes merge), the difference falling as l;
- near-zero damping: the results of zero damping;
- extreme rotors in general: the eigenvalues of the very same double-precision matrices
  computed in 50 digits (mpmath). The bound of rotorsim.accuracy (the number the
  IllConditionedWarning states) must hold for the lowest natural frequency (dense whirl) and
  the lowest critical speed (Eq. 41); assemble() warns exactly when it exceeds ACCURACY_LIMIT,
  so the three lowest frequencies are never off by more than 1e-3 without a warning;
- Jeffcott rotors on stiff bearings (1e12 .. 1e17 N/m, steel shafts and the near-massless
  shaft of tests/conftest.py) against the same 50-digit eigenvalues: accurate to 1e-6 and
  not warned about, where the eigenvalue spread κ = λ_max/λ_min (the earlier measure) called
  for a warning.

Example counts: tests/hardening/counts.py (docs/reliability.md).
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.linalg
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.modal import state_eigenvalues, whirl
from rotorsim.analysis.stability import growth_rate
from rotorsim.assembly import (
    ACCURACY_LIMIT,
    IllConditionedWarning,
    assemble,
    conditioning,
    lowest_mode_accuracy,
    rigid_body_modes,
)
from rotorsim.model import Bearing, Disk, Material, ModelError, ModelOptions, Rotor, ShaftElement, rectangular_shear_factor

from .conftest import RPM, SCENARIOS, jeffcott
from .hardening import counts

STEEL = Material("steel", 2.078e11, 7806.0, 0.3)
ALUMINIUM = Material("aluminium", 7.0e10, 2700.0, 0.33)
#: The deterministic extreme-parameter tests below, for docs/reliability.md.
EXTREME_CASES = 11


def fuzz_settings(name: str, slow: bool = False):
    return settings(
        max_examples=counts.examples(name, slow),
        # Fresh draws only when asked (ROTORSIM_FRESH_FUZZ=1): CI must give the same verdict
        # on the same code, so the slow run is derandomized too (with its own, larger sample).
        derandomize=not (slow and os.environ.get("ROTORSIM_FRESH_FUZZ") == "1"),
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


def log_uniform(lo: float, hi: float):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


# -- random rotors -------------------------------------------------------------------------------


@st.composite
def elements(draw, lengths=log_uniform(0.05, 1.0), radii=log_uniform(0.01, 0.1)):
    material = draw(st.sampled_from([STEEL, ALUMINIUM]))
    length = draw(lengths)
    common = dict(
        principal_angle=draw(st.floats(-math.pi, math.pi)),
        internal_viscous=draw(st.sampled_from([0.0, 1e-5, 2e-4])),
    )
    if draw(st.booleans()):  # round, maybe hollow
        ro = draw(radii)
        ri = ro * draw(st.sampled_from([0.0, 0.5, 0.9]))
        inertia = math.pi * (ro**4 - ri**4) / 4
        return ShaftElement(length, math.pi * (ro**2 - ri**2), inertia, inertia, material, 0.886, **common)
    b, h = draw(radii), draw(radii)  # a rectangle b x h: asymmetric
    return ShaftElement(length, b * h, h * b**3 / 12, b * h**3 / 12, material, rectangular_shear_factor(0.3), **common)


@st.composite
def rotors(draw, bearings=True, n_elements=st.integers(2, 8), element=elements()):
    els = tuple(draw(element) for _ in range(draw(n_elements)))
    n_nodes = len(els) + 1
    nodes = st.integers(1, n_nodes)
    disks = []
    for _ in range(draw(st.integers(0, 3))):
        Iy, Iz = draw(log_uniform(1e-3, 5.0)), draw(log_uniform(1e-3, 5.0))
        if draw(st.booleans()):
            Iz = Iy  # axisymmetric
        Iyz = draw(st.floats(-0.9, 0.9)) * math.sqrt(Iy * Iz)
        disks.append(Disk(draw(nodes), draw(log_uniform(1.0, 200.0)), draw(st.floats(0.0, 1.0)) * (Iy + Iz), Iy, Iz, Iyz))
    supports = []
    if bearings:
        for node in draw(st.lists(nodes, min_size=1, max_size=3, unique=True)):
            cross = draw(st.sampled_from([0.0, 0.0, 1.0]))
            supports.append(
                Bearing.isotropic(
                    node,
                    draw(log_uniform(1e5, 1e9)),
                    draw(st.sampled_from([0.0, 1e2, 1e4])),
                    cross * draw(st.floats(-1e8, 1e8)),
                    cross * draw(st.floats(-1e3, 1e3)),
                )
            )
    options = ModelOptions(rotary_inertia=draw(st.booleans()), shear=draw(st.booleans()))
    return Rotor(els, tuple(disks), tuple(supports), options)


def bearing_skew(system, attribute_pairs):
    """The skew part that the bearings' cross-coupled coefficients put in a matrix (Eq. 24)."""
    S = np.zeros((system.ndof, system.ndof))
    for bearing, dofs in zip(system.bearings, system.bearing_dofs):
        y, z = dofs
        a, b = (getattr(bearing, name) for name in attribute_pairs)  # e.g. (kyz, kzy)
        S[y, z] += a - b
        S[z, y] += b - a
    return S


def norm(A):
    return max(np.abs(A).max(), 1e-300)


def check_invariants(rotor: Rotor, speed: float) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        system = assemble(rotor)
    M, C, G, K, D, N = system.M, system.C, system.G, system.K, system.D, system.N
    eps = 1e-13
    assert np.abs(M - M.T).max() <= eps * norm(M)
    assert np.abs(N - N.T).max() <= eps * norm(N)
    assert np.abs(G + G.T).max() <= eps * norm(G)
    assert np.abs(K - K.T - bearing_skew(system, ("kyz", "kzy"))).max() <= eps * norm(K)
    assert np.abs(C - C.T - bearing_skew(system, ("cyz", "czy"))).max() <= eps * norm(C)
    # D = C_s J per bearing (Eq. 24): [[c_yz, -c], [c, c_yz]] on (Y, Z)
    for bearing, (y, z) in zip(system.bearings, system.bearing_dofs):
        expected = [[bearing.cyz, -bearing.cyy], [bearing.cyy, bearing.cyz]]
        np.testing.assert_allclose(D[np.ix_([y, z], [y, z])], expected, rtol=1e-14, atol=1e-14 * norm(np.array(expected)))
    scipy.linalg.cholesky(M)  # positive definite, or LinAlgError
    # no NaN in any result
    modes = whirl(system, speed)
    assert np.all(np.isfinite(modes.eigenvalues)) and np.all(np.isfinite(modes.log_decrements))
    assert np.all(np.isfinite(modes.stationary().whirl_speeds))
    crit = critical_speeds(system)
    assert np.all(np.isfinite(crit)) and np.all(crit > 0)
    assert np.isfinite(growth_rate(system, speed))


@fuzz_settings("test_random_rotor_invariants")
@given(rotors(), st.floats(0.0, 30000.0))
def test_random_rotor_invariants(rotor, speed_rpm):
    check_invariants(rotor, speed_rpm / RPM)


@pytest.mark.slow
@fuzz_settings("test_random_rotor_invariants_slow", slow=True)
@given(rotors(), st.floats(0.0, 30000.0))
def test_random_rotor_invariants_slow(rotor, speed_rpm):
    check_invariants(rotor, speed_rpm / RPM)


def check_rigid_body_modes(rotor: Rotor) -> None:
    system = assemble(rotor)
    R = rigid_body_modes(system)
    # The null space of K: translation and tilt in each plane store no strain energy.
    assert np.abs(system.K @ R).max() <= 1e-11 * norm(system.K) * np.abs(R).max()
    # Four zero eigenvalues at Ω = 0 (zero up to round-off, ε λ_max), then the first flexible
    # mode, well apart from them.
    lam = scipy.linalg.eigh(0.5 * (system.K + system.K.T), system.M, eigvals_only=True)
    zero = np.abs(lam[:4]).max()
    assert zero <= 1e-11 * lam[-1], (lam[:6], lam[-1])
    assert lam[4] >= 1e3 * zero and lam[4] > 0, (lam[:6], lam[-1])
    # The same in the state-space eigenvalues (Eq. 27) that whirl() uses: 8 roots near 0 (4
    # double roots, defective, which round-off ε‖M⁻¹K‖ in the formed state matrix moves by about
    # sqrt(ε ‖M⁻¹K‖), i.e. by a share sqrt(ε ‖M⁻¹K‖ / λ_5) of the first flexible root).  ‖M⁻¹K‖,
    # not λ_max: M⁻¹K is not symmetric and its norm exceeds λ_max where M is far from a multiple of
    # I (28x for a 1e-4 m² element beside a 0.03 m² one: rigid roots at 2 rad/s, 4 % of the first
    # flexible 55.6 rad/s, 118 sqrt(ε λ_max) but 22 sqrt(ε ‖M⁻¹K‖); pinned as an example).
    roots = np.sort(np.abs(state_eigenvalues(system, 0.0)[0]))
    formed = np.linalg.norm(np.linalg.solve(system.M, system.K), 1)
    assert roots[7] <= max(1e-3, 100 * math.sqrt(2.2e-16 * formed / lam[4])) * roots[8], roots[:10]
    assert np.all(np.isfinite(whirl(system, 1000.0).eigenvalues))
    assert np.all(np.isfinite(critical_speeds(system)))


def _thin_beside_thick() -> Rotor:
    """The slow run's counterexample to a round-off model in λ_max: a 1e-4 m² element beside a 0.03 m² one."""
    steel = Material(name="steel", young_modulus=207.8e9, density=7806.0, poisson_ratio=0.3)
    thin = ShaftElement(length=1.0, area=1e-4, Iy=1e-8 / 12, Iz=1e-8 / 12, material=steel, shear_factor=0.8496732026143791)
    thick = ShaftElement.round(length=10**-1.296875, radius=0.1, material=steel, shear_factor=0.886, internal_viscous=2e-4)
    flat = ShaftElement(length=1.0, area=1e-3, Iy=1e-7 / 12, Iz=1e-5 / 12, material=steel, shear_factor=0.8496732026143791)
    return Rotor(elements=(thin, thick, flat), disks=(), bearings=(), options=ModelOptions(rotary_inertia=False, shear=False))


@fuzz_settings("test_unsupported_rotor_has_four_rigid_body_modes")
@given(rotors(bearings=False))
@example(_thin_beside_thick())
def test_unsupported_rotor_has_four_rigid_body_modes(rotor):
    check_rigid_body_modes(rotor)


@pytest.mark.slow
@fuzz_settings("test_unsupported_rotor_has_four_rigid_body_modes_slow", slow=True)
@given(rotors(bearings=False))
def test_unsupported_rotor_has_four_rigid_body_modes_slow(rotor):
    check_rigid_body_modes(rotor)


# -- extreme but legal parameters ------------------------------------------------------------------


def general_rotor():
    from rotorsim.scenario import load

    return load(SCENARIOS / "jei_lee_general_rotor.toml").rotor


def no_warning_assemble(rotor):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # neither IllConditionedWarning nor numpy's
        return assemble(rotor)


def pinned_reference(rotor):
    """Natural frequencies (Ω = 0) and critical speeds (Eq. 41) with the bearing DOFs removed."""
    s = assemble(dataclasses.replace(rotor, bearings=()))
    drop = np.concatenate([s.user_node_dofs(b.node)[[0, 2]] for b in rotor.bearings])
    keep = np.setdiff1d(np.arange(s.ndof), drop)
    K, M, N = (A[np.ix_(keep, keep)] for A in (s.K, s.M, s.N))
    natural = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))
    mu = scipy.linalg.eigvals(K, N)
    mu = mu[np.isfinite(mu)]
    mu = mu[(np.abs(mu.imag) <= 1e-8 * np.abs(mu).max()) & (mu.real > 0)].real
    return natural, np.sort(np.sqrt(mu))


@pytest.mark.parametrize("k", [1e12, 1e14, 1e16, 1e18])
def test_stiff_bearings_converge_to_pinned_supports(k):
    rotor = general_rotor()
    rotor = dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, k, 0.18e4) for b in rotor.bearings))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        system = assemble(rotor)
    # The bound on the lowest frequency's round-off grows about as √k (8e-10 at 1e12 N/m, 3e-6
    # at 1e18 N/m): below the warning limit throughout, where the spread κ (7.4e5 at 1e12, 7e11 at
    # 1e18) passed the earlier limit 1e10 at 1e18 N/m.
    bound = lowest_mode_accuracy(system).bound
    assert bound < ACCURACY_LIMIT and not caught
    natural, crit_ref = pinned_reference(rotor)
    undamped = dataclasses.replace(system, C=np.zeros_like(system.C), D=np.zeros_like(system.D))
    w = whirl(undamped, 0.0).whirl_speeds
    crit = critical_speeds(system)
    tol = max(3e8 / k, 2e-7)  # the bearings' own flexibility, 1.6e-4 at 1e12 N/m, falls as 1/k
    assert np.abs(w[:6] / natural[:6] - 1).max() <= tol + bound
    assert np.abs(crit[:6] / crit_ref[:6] - 1).max() <= tol + bound
    damped = whirl(system, 20000 / RPM)
    assert np.all(np.isfinite(damped.eigenvalues)) and np.all(np.isfinite(damped.log_decrements))


def short_element_rotor(lengths):
    els = tuple(ShaftElement.round(length, 0.05, STEEL) for length in lengths)
    disk = Disk(2, 20.0, 0.2, 0.1, 0.1)
    return Rotor(els, (disk,), (Bearing.isotropic(1, 1e8, 1e3), Bearing.isotropic(len(els) + 1, 1e8, 1e3)))


@pytest.mark.parametrize("short", [1e-3, 1e-5])
def test_short_element_next_to_long_ones_converges(short):
    """[1 m - l, l, 1 m] tends to [1 m, 1 m] as l -> 0 (measured: 0.9 l on the whirl speeds)."""
    merged = no_warning_assemble(short_element_rotor([1.0, 1.0]))
    split = no_warning_assemble(short_element_rotor([1.0 - short, short, 1.0]))
    for speed in (0.0, 5000 / RPM):
        a, b = whirl(split, speed), whirl(merged, speed)
        assert np.abs(a.whirl_speeds[:6] / b.whirl_speeds[:6] - 1).max() <= 2 * short
        assert np.all(np.isfinite(a.log_decrements))
    assert np.abs(critical_speeds(split)[:6] / critical_speeds(merged)[:6] - 1).max() <= 2 * short


@pytest.mark.parametrize("c", [1e-12, 1e-9])
def test_near_zero_damping_gives_the_undamped_results(c):
    rotor = general_rotor()
    light = dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, c) for b in rotor.bearings))
    none = dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, 0.0) for b in rotor.bearings))
    a, b = no_warning_assemble(light), no_warning_assemble(none)
    for speed in (0.0, 20000 / RPM):
        wa, wb = whirl(a, speed), whirl(b, speed)
        np.testing.assert_allclose(wa.whirl_speeds, wb.whirl_speeds, rtol=1e-9)
        assert np.all(np.isfinite(wa.log_decrements)) and np.abs(wa.log_decrements).max() < 1e-6
        assert np.isfinite(growth_rate(a, speed))


def ill_conditioned_rotor(k=1e16):
    """A 2 mm shaft with a 0.1 mm element, on bearings of 1e16 N/m: the lowest frequency is off by
    7e-4 (against 50 digits), the bound says up to 1 (capped)."""
    els = tuple(ShaftElement.round(length, 0.002, STEEL) for length in (1.0, 1e-4, 1.0))
    return Rotor(els, (Disk(2, 1.0, 0.01, 0.005, 0.005),), (Bearing.isotropic(1, k), Bearing.isotropic(4, k)))


def test_ill_conditioned_rotor_warns_and_stays_finite():
    with pytest.warns(IllConditionedWarning, match=r"ill-conditioned model: round-off may move the lowest natural frequency"):
        system = assemble(ill_conditioned_rotor())
    exact = exact_plane_frequencies(system, 1)
    assert abs(whirl(system, 0.0).whirl_speeds[0] / exact[0] - 1) > 1e-4  # a warning that was due
    assert np.all(np.isfinite(whirl(system, 1000.0).eigenvalues))
    assert np.all(np.isfinite(critical_speeds(system)))


def test_nan_from_the_library_api_is_not_silent():
    """The scenario loader refuses nan; a Rotor built in code does not pass through it."""
    rotor = dataclasses.replace(general_rotor(), bearings=(Bearing.isotropic(2, float("nan")), Bearing.isotropic(7, 1e8)))
    with pytest.raises(ModelError, match=r"bearing at node 2: kyy = nan; every coefficient must be finite"):
        assemble(rotor)
    element = dataclasses.replace(general_rotor().elements[0], length=math.inf)
    with pytest.raises(ModelError, match="shaft element 1: length = inf"):
        assemble(Rotor((element,) * 3))
    huge = dataclasses.replace(general_rotor(), bearings=(Bearing.isotropic(2, 1.7e308), Bearing.isotropic(7, 1e8)))
    with pytest.warns(IllConditionedWarning, match="holds inf or nan"), np.errstate(all="ignore"):
        assemble(huge)  # finite inputs whose sum overflows


def test_cli_prints_the_warning_and_still_answers(tmp_path):
    """The uniform shaft of Table 1 thinned to 2 mm, a 0.1 mm element appended, on bearings of
    1e16 N/m (a scenario like ill_conditioned_rotor()): the bound passes the limit."""
    text = (SCENARIOS / "jei_lee_uniform_shaft.toml").read_text()
    area, inertia = math.pi * 0.002**2, math.pi * 0.002**4 / 4
    text = text.replace("k = 0.2089e8", "k = 1e16").replace("k = 0.4178e8", "k = 1e16")
    text = text.replace("area = 0.01131", f"area = {area!r}").replace("Iy = 0.8482e-5", f"Iy = {inertia!r}")
    text = text.replace("Iz = 0.1188e-4", f"Iz = {inertia!r}").replace("count = 5\nlength = 0.3", "count = 2\nlength = 0.5")
    short = f'[[elements]]\nlength = 1e-4\nmaterial = "steel"\narea = {area!r}\nIy = {inertia!r}\nIz = {inertia!r}\n\n'
    text = text.replace("[[bearings]]\nnode = 1", short + "[[bearings]]\nnode = 1", 1).replace("node = 6", "node = 4")
    path = tmp_path / "stiff.toml"
    path.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "rotorsim.cli", "critical", str(path)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert "IllConditionedWarning" in proc.stderr and "Traceback" not in proc.stderr
    assert "critical speeds, Eq. 41" in proc.stdout


def test_conditioning_of_the_paper_rotors_is_modest():
    """Regression pin of our own estimates (not a reference): far below the warning limit."""
    system = assemble(general_rotor())
    cond_M, cond_K = conditioning(system)
    assert 1e4 < cond_M < 1e5 and 1e5 < cond_K < 1e6  # 2.2e4 and 2.9e5
    assert 1e-12 < lowest_mode_accuracy(system).bound < 1e-9  # 5.2e-10


# -- extreme rotors against 50-digit eigenvalues ----------------------------------------------------


def exact_plane_frequencies(system, count: int) -> np.ndarray:
    """The lowest natural frequencies of the XY plane of the same double matrices, in 50 digits."""
    mpmath = pytest.importorskip("mpmath")
    h = system.half
    with mpmath.workdps(50):
        K = mpmath.matrix(system.K[:h, :h].tolist())
        M = mpmath.matrix(system.M[:h, :h].tolist())
        L_inv = mpmath.cholesky(M) ** -1
        A = L_inv * K * L_inv.T
        lam = mpmath.eigsy((A + A.T) / 2, eigvals_only=True)
        lam = sorted(float(x) for x in lam)
    return np.sqrt(np.array(lam[:count]))


@st.composite
def extreme_rotors(draw):
    """Round shafts (the planes decouple) with lengths 0.1 mm .. 1 m, radii 2 mm .. 0.1 m and
    bearings of 1e6 .. 1e17 N/m."""
    radius = draw(log_uniform(0.002, 0.1))
    lengths = [
        draw(st.one_of(log_uniform(1e-4, 1.0), st.sampled_from([1e-4, 1e-3, 1.0]))) for _ in range(draw(st.integers(2, 5)))
    ]
    els = tuple(ShaftElement.round(length, radius, STEEL) for length in lengths)
    n_nodes = len(els) + 1
    disks = ()
    if draw(st.booleans()):
        m = draw(log_uniform(0.1, 100.0))
        disks = (Disk(draw(st.integers(1, n_nodes)), m, 0.01 * m, 0.005 * m, 0.005 * m),)
    k = draw(log_uniform(1e6, 1e17))
    supports = tuple(Bearing.isotropic(node, k) for node in sorted({1, n_nodes, draw(st.integers(1, n_nodes))}))
    return Rotor(els, disks, supports, ModelOptions(shear=draw(st.booleans())))


def exact_lowest_critical_speed(system) -> float:
    """The lowest root of Eq. (41), (K − Ω²N) q = 0, of the same double matrices in 50 digits."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(50):
        L_inv = mpmath.cholesky(mpmath.matrix(system.K.tolist())) ** -1
        B = L_inv * mpmath.matrix(system.N.tolist()) * L_inv.T
        nu = max(float(x) for x in mpmath.eigsy((B + B.T) / 2, eigvals_only=True))  # ν = 1/Ω²
    return 1.0 / math.sqrt(nu)


def check_accurate_or_warned(rotor: Rotor) -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        system = assemble(rotor)
    warned = any(issubclass(w.category, IllConditionedWarning) for w in caught)
    w = whirl(system, 0.0).whirl_speeds
    assert np.all(np.isfinite(w)), "nan whirl speeds"
    exact = exact_plane_frequencies(system, 3)
    error = np.abs(w[0:6:2] / exact - 1)  # each frequency twice: the XY and XZ planes
    accuracy = lowest_mode_accuracy(system)
    if accuracy is None:  # K + a tiny shift not positive definite in floating point: warned, no bound
        assert warned
        return
    # The calibration: the stated bound holds for the lowest frequency (dense whirl) and the lowest
    # critical speed (dense Eq. 41), and the warning is given exactly when the bound passes the limit.
    assert error[0] <= accuracy.bound, f"lowest frequency off by {error[0]:.2e}, bound {accuracy}"
    crit_error = abs(critical_speeds(system)[0] / exact_lowest_critical_speed(system) - 1)
    assert crit_error <= accuracy.bound, f"lowest critical speed off by {crit_error:.2e}, bound {accuracy}"
    stated = any("round-off may move the lowest natural frequency" in str(w.message) for w in caught)
    singular_M = any("mass matrix M is singular" in str(w.message) for w in caught)  # said instead
    assert stated == (accuracy.bound > ACCURACY_LIMIT) or singular_M
    assert error.max() <= 1e-3 or warned, f"lowest frequencies off by {error.max():.2e} without a warning ({accuracy})"


@fuzz_settings("test_extreme_rotors_are_accurate_or_warned")
@given(extreme_rotors())
def test_extreme_rotors_are_accurate_or_warned(rotor):
    check_accurate_or_warned(rotor)


@pytest.mark.slow
@fuzz_settings("test_extreme_rotors_are_accurate_or_warned_slow", slow=True)
@given(extreme_rotors())
def test_extreme_rotors_are_accurate_or_warned_slow(rotor):
    check_accurate_or_warned(rotor)


def steel_jeffcott(n_elements: int, k: float) -> Rotor:
    """A 1 m steel shaft of radius 10 mm in ``n_elements``, a 10 kg disk at mid-span, bearings k at the ends."""
    els = tuple(ShaftElement.round(1.0 / n_elements, 0.01, STEEL) for _ in range(n_elements))
    disk = Disk(n_elements // 2 + 1, 10.0, 0.02, 0.01, 0.01)
    return Rotor(els, (disk,), (Bearing.isotropic(1, k), Bearing.isotropic(n_elements + 1, k)))


@pytest.mark.parametrize("k", [1e12, 1e14, 1e15, 1e16, 1e17])
@pytest.mark.parametrize("n_elements", [2, 8])
def test_jeffcott_on_stiff_bearings_is_accurate_and_not_warned(n_elements, k):
    """Textbook Jeffcott rotors (issue #16): off by less than 1e-6 against 50 digits, and quiet,
    where the spread κ (up to 6e14) made the earlier measure predict errors up to 0.1."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", IllConditionedWarning)
        system = assemble(steel_jeffcott(n_elements, k))
    exact = exact_plane_frequencies(system, 3)
    assert np.abs(whirl(system, 0.0).whirl_speeds[0:6:2] / exact - 1).max() < 1e-6
    assert abs(critical_speeds(system)[0] / exact_lowest_critical_speed(system) - 1) < 1e-6


@pytest.mark.parametrize("bearing_k", [1e9, 1e11, 1e13])
def test_near_massless_jeffcott_is_accurate_and_not_warned(bearing_k):
    """The near-massless Jeffcott shaft of the closed-form tests (tests/conftest.py): no warning
    (κ = 7e10 .. 7e14 warned before), and accurate to 1e-6 against 50 digits."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", IllConditionedWarning)
        system, _ = jeffcott(4e5, 6e5, bearing_k=bearing_k)
    exact = exact_plane_frequencies(system, 1)
    assert abs(whirl(system, 0.0).whirl_speeds[0] / exact[0] - 1) < 1e-6
