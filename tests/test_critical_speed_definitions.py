"""Critical speeds: each once with its multiplicity and plane, and the definitions for
cross-coupled, anisotropic and speed-dependent bearings.

References:
- Table 5 (the paper) for the general rotor: eight distinct speeds within 0.01 %, and the
  plane of each from the decoupled per-plane problems (K − Ω²N restricted to q_y or q_z:
  the two planes do not couple in Eq. 41 for principal axes at θ = 0);
- an axisymmetric rotor: Eq. (41)'s roots coincide in pairs (the two planes): the table lists
  each once with multiplicity 2;
- cross-coupled bearings: Eq. (41)'s roots are complex pairs (K not symmetric), none may be
  listed as a critical speed; the damped 1× crossings are, and at each a damped stationary
  whirl speed equals the spin speed (residual ≤ 1e-9);
- anisotropic bearings on an axisymmetric rotor: the stationary-frame undamped synchronous
  whirl and the harmonic-balance operator of the unbalance give the same speeds (two
  formulations, 1e-9); in the isotropic limit the forward ones are Eq. (41) and the backward
  ones Eq. (30) at σ = 2;
- an asymmetric rotor on anisotropic bearings: at each speed of the harmonic-balance
  definition the undamped unbalance response is resonant (it grows like 1/|Ω − Ω_c|);
- speed-dependent bearings: each speed is a root of Eq. (41) with the bearings at that speed.
"""

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from rotorsim.analysis import critical as cr
from rotorsim.analysis.harmonic import harmonic_response
from rotorsim.analysis.method import whirl_modes
from rotorsim.analysis.modal import undamped_whirl
from rotorsim.assembly import assemble
from rotorsim.elements.bearing import frozen
from rotorsim.model import Bearing

from .conftest import RPM, TABLE3_ANISOTROPIC, round_rotor_on

TABLE5_RPM = [2555.86, 2558.07, 3792.10, 3802.38, 5920.83, 6198.84, 16079.3, 16390.5]


def test_table5_each_once_with_its_plane(general_system):
    table = cr.critical_speed_table(general_system, count=8)
    assert table.definition == cr.EQ41
    speeds = np.array([c.speed for c in table.speeds]) * RPM
    np.testing.assert_allclose(speeds, TABLE5_RPM, rtol=1e-4)
    assert all(c.multiplicity == 1 for c in table.speeds)
    h = general_system.half
    K, N = general_system.K, general_system.N
    per_plane = {}
    for plane, sl in (("Y", slice(0, h)), ("Z", slice(h, 2 * h))):
        mu = scipy.linalg.eigvals(K[sl, sl], N[sl, sl])
        per_plane[plane] = np.sqrt(mu[np.isfinite(mu) & (mu.real > 0)].real)
    for c in table.speeds:
        owner = min(per_plane, key=lambda p: np.min(np.abs(per_plane[p] - c.speed)))
        assert c.plane == owner


def test_axisymmetric_rotor_lists_each_speed_once_with_multiplicity_two():
    system = assemble(round_rotor_on((Bearing.isotropic(1, 3e7, 1e3), Bearing.isotropic(5, 2e7, 1e3))))
    roots = undamped_whirl(system, 0.0)
    table = cr.critical_speed_table(system)
    assert [c.multiplicity for c in table.speeds] == [2] * (len(roots) // 2)
    np.testing.assert_allclose([c.speed for c in table.speeds], roots[::2], rtol=1e-9)
    assert all(c.plane is None and c.whirl == "forward" for c in table.speeds)


def test_cross_coupled_bearings_no_complex_root_passes():
    bearings = (Bearing.isotropic(1, 2e7, 1e3, 5e6), Bearing.isotropic(5, 2e7, 1e3, 5e6))
    system = assemble(round_rotor_on(bearings))
    mu = np.linalg.eigvals(np.linalg.solve(system.N, system.K))
    low = mu[np.abs(mu) < 1e10]
    assert np.all(np.abs(low.imag) > 1e-5 * np.abs(low))  # the matrices give complex pairs only
    assert undamped_whirl(system, 0.0).size == 0
    table = cr.critical_speed_table(system, count=4)
    assert table.definition == cr.DAMPED and table.also[cr.EQ41] == []
    assert table.complex_roots_rad_s and "complex" in table.notes[0]
    for c in table.speeds:
        w = np.abs(whirl_modes(system, c.speed).stationary_rad_s)
        assert np.min(np.abs(w - c.speed)) <= 1e-9 * c.speed


def test_anisotropic_bearings_two_formulations_agree_and_isotropic_limit():
    aniso = (Bearing(1, kyy=2e7, kzz=5e7, cyy=1e3, czz=3e3), Bearing(5, kyy=4e7, kzz=3e7, cyy=2e3, czz=1e3))
    system = assemble(round_rotor_on(aniso))
    table = cr.critical_speed_table(system, count=6)
    assert table.definition == cr.EQ41_STATIONARY
    speeds, info, _ = cr._eq41_harmonic(system, 1)
    distinct = np.unique(np.round(np.sort(speeds), 6))
    np.testing.assert_allclose([c.speed for c in table.speeds], distinct[:6], rtol=1e-9)
    assert {c.whirl.split()[0] for c in table.speeds} <= {"forward", "backward", "mixed"}
    # Isotropic limit: every stationary-frame root is one of Eq. 41 (forward synchronous) or of
    # Eq. 30 at σ = 2 (relative whirl at 2Ω: backward synchronous in S, or 3× forward, which is
    # not a 1× root), and every root of Eq. 41 is one of them.
    iso = assemble(round_rotor_on((Bearing.isotropic(1, 3e7, 1e3), Bearing.isotropic(5, 2e7, 1e3))))
    got = cr._eq41_stationary(iso)[0]
    eq41, sigma2 = undamped_whirl(iso, 0.0), undamped_whirl(iso, 2.0)
    candidates = np.concatenate([eq41, sigma2])
    for speed in got:
        assert np.min(np.abs(candidates - speed)) <= 1e-9 * speed
    for speed in eq41:
        assert np.min(np.abs(got - speed)) <= 1e-9 * speed


def test_asymmetric_rotor_on_anisotropic_bearings_resonates_at_the_harmonic_balance_speeds(general_scenario):
    undamped = tuple(dataclasses.replace(b, cyy=0.0, czz=0.0) for b in TABLE3_ANISOTROPIC)
    # Eccentric in both planes, so that every mode is excited (a Y offset alone misses Z-plane modes).
    disks = tuple(dataclasses.replace(d, eccentricity=(1e-5, 1e-5)) for d in general_scenario.rotor.disks)
    system = assemble(dataclasses.replace(general_scenario.rotor, bearings=undamped, disks=disks))
    table = cr.critical_speed_table(system, count=4)
    assert table.definition == cr.EQ41_HARMONIC and table.convergence <= 1e-9 and table.harmonics >= 2
    for c in table.speeds[:2]:
        near = np.abs(harmonic_response(system, c.speed * (1 + 1e-6), gravity=None)[0].harmonics[0]).max()
        away = np.abs(harmonic_response(system, c.speed * 0.97, gravity=None)[0].harmonics[0]).max()
        assert near > 1e3 * away


def test_speed_dependent_bearings_solved_at_their_own_speed():
    tables = tuple(Bearing.isotropic(n, (1e7, 4e7), (500.0, 500.0), speeds=(0.0, 1500.0)) for n in (1, 5))
    system = assemble(round_rotor_on(tables))
    table = cr.critical_speed_table(system, count=2)
    assert "speed-dependent" in table.notes[0]
    for c in table.speeds:
        at = assemble(round_rotor_on(tuple(frozen(b, c.speed) for b in tables)))
        assert np.min(np.abs(undamped_whirl(at, 0.0) - c.speed)) <= 1e-9 * c.speed


def test_critical_speeds_function_keeps_eq41_for_isotropic_rotors(general_system):
    np.testing.assert_allclose(cr.critical_speeds(general_system), undamped_whirl(general_system, 0.0))
    with pytest.raises(ValueError, match="definition"):
        cr.critical_speed_table(general_system, definition="ross")
