"""Point masses, springs, dampers, rigid supports and pedestals against closed forms.

References, and why each tolerance is what it is:
- Jeffcott rotor: a point mass m at mid-span of a pinned-pinned Euler-Bernoulli shaft,
  ω = sqrt(k/m) with k = 48 EI / L³, corrected for the light shaft's own mass (Rayleigh,
  17/35 of it, m_shaft / m = 2.5e-4) and for the rigid supports' documented penalty
  stiffness in series (3e-5 of k here); both corrections are exact to 1e-8: 1e-6.
- Rigid supports vs the pinned-pinned Euler-Bernoulli beam, ω_n = (nπ/L)² sqrt(EI/(ρA)):
  20 cubic elements converge to ~1e-7 on the first two modes, the penalty (1e3 × the
  element stiffness) adds ~1e-7: 1e-5.  The Timoshenko beam (shear and rotary inertia on)
  against its simply supported frequency equation: the shear-coupled element converges
  more slowly (mode 2: 3e-4, 8e-5, 2e-5 with 10, 20, 40 elements, measured): 40 elements, 3e-5.
- Rotor on pedestals: a rigid rotor (mass m_r) on bearings k_b sitting on pedestals m_p
  on supports k_p, whose translational modes are the roots of the two-DOF problem
  det([[k_b − ω² m_r, −k_b], [−k_b, k_b + k_p − ω² m_p]]) = 0.  The shaft (a consistent
  mass, exact for a rigid motion) is about 1e5 times stiffer than the bearings, so its
  flexibility moves the roots by ~1e-5: 5e-5.
- A damper to ground: the log decrement of a mass-spring-damper, δ = 2πζ/sqrt(1 − ζ²),
  ζ = c / (2 sqrt(k m)), same rigid-rotor set-up: 5e-5.
- Time domain: the damped Jeffcott rotor's steady orbit, m e Ω² / |k − m Ω² + j c Ω|, reached
  by `simulate` from rest: 1e-6.
- Rigid supports keep the paper rotors' conditioning within the documented factor.
- Invariants (exact up to round-off, 1e-12): a spring is the bearing with the same
  stiffness; a point mass is the symmetric disk with the same mass and inertias.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.method import whirl_modes
from rotorsim.analysis.modal import whirl
from rotorsim.assembly import assemble
from rotorsim.elements.bearing import RIGID_STIFFNESS_FACTOR, rigid_stiffness, rigid_support
from rotorsim.model import Bearing, Disk, Material, ModelOptions, Pedestal, PointMass, Rotor, ShaftElement

EULER = ModelOptions(rotary_inertia=False, shear=False)
STEEL = Material("steel", 2.078e11, 7806.0, 0.3)


def _close_to_any(values, target, rtol):
    values = np.abs(np.asarray(values))
    return np.min(np.abs(values - target)) <= rtol * target


def test_point_mass_on_a_jeffcott_shaft():
    light = Material("light steel", 2.078e11, 78.06, 0.3)  # 1/100 of steel's density
    L, r, m = 1.0, 0.01, 100.0
    elements = tuple(ShaftElement.round(L / 4, r, light) for _ in range(4))
    supports = (rigid_support(elements, 1, EULER), rigid_support(elements, 5, EULER))
    system = assemble(Rotor(elements, (), supports, EULER, point_masses=(PointMass(3, m),)))
    EI = light.young_modulus * math.pi * r**4 / 4
    # The penalty supports (documented stiffness k_s) in series with the shaft, and the shaft's
    # mass by Rayleigh (17/35 of it at mid-span; exact to O((m_shaft/m)²) = 1e-8).
    k = 1.0 / (L**3 / (48 * EI) + 1.0 / (2 * rigid_stiffness(elements, 1, EULER)))
    m_shaft = light.density * math.pi * r**2 * L
    expected = math.sqrt(k / (m + 17 / 35 * m_shaft))
    for speed in (0.0, 50.0):  # no gyroscopic coupling: ±ω in the stationary frame at any speed
        lowest = np.abs(whirl_modes(system, speed).stationary_rad_s[:2])
        np.testing.assert_allclose(lowest, expected, rtol=1e-6)


@pytest.mark.parametrize("shear", [False, True])
def test_rigid_supports_give_the_pinned_beam(shear):
    L, r, n = 1.2, 0.03, (40 if shear else 20)
    options = ModelOptions(rotary_inertia=shear, shear=shear)
    elements = (ShaftElement.round(L, r, STEEL, subdivisions=n),)
    system = assemble(Rotor(elements, (), (rigid_support(elements, 1, options), rigid_support(elements, 2, options)), options))
    w = np.sort(np.abs(whirl_modes(system, 0.0).stationary_rad_s))[::2][:2]  # each plane once
    A, I = math.pi * r**2, math.pi * r**4 / 4
    E, rho = STEEL.young_modulus, STEEL.density
    for k, wk in enumerate(w, start=1):
        a = k * math.pi / L
        if not shear:
            ref = a**2 * math.sqrt(E * I / (rho * A))
        else:
            # Timoshenko pinned-pinned: the lower root of
            # ρ²I/(κG) ω⁴ − (ρA + ρI a² + ρI E a²/(κG)) ω² + EI a⁴ = 0 (Timoshenko beam, simply supported).
            kG = STEEL.G * 6 * 1.3 / (7 + 6 * 0.3)  # Cowper's shear factor at ν = 0.3
            coef = (rho * rho * I / kG, -(rho * A + rho * I * a**2 + rho * I * E * a**2 / kG), E * I * a**4)
            ref = math.sqrt(min(np.roots(coef).real))
        assert wk == pytest.approx(ref, rel=3e-5 if shear else 1e-5), (k, wk, ref)


def test_rigid_stiffness_is_relative_to_the_adjacent_elements():
    elements = (ShaftElement.round(0.5, 0.02, STEEL), ShaftElement.round(0.1, 0.02, STEEL))
    EI = STEEL.young_modulus * math.pi * 0.02**4 / 4
    # Euler-Bernoulli: K^e[0, 0] = 12 EI / ℓ³ of the stiffer (shorter) neighbour.
    assert rigid_stiffness(elements, 2, EULER) == pytest.approx(RIGID_STIFFNESS_FACTOR * 12 * EI / 0.1**3, rel=1e-12)
    assert rigid_stiffness(elements, 1, EULER) == pytest.approx(RIGID_STIFFNESS_FACTOR * 12 * EI / 0.5**3, rel=1e-12)


def _rigid_rotor(m_point, supports, pedestals=()):
    """A short stiff steel shaft (two elements, 1e5 times stiffer than the supports) with equal point
    masses at its ends: a rigid body whose translational modes decouple from the tilting ones by symmetry."""
    elements = (ShaftElement.round(0.05, 0.08, STEEL), ShaftElement.round(0.05, 0.08, STEEL))
    masses = (PointMass(1, m_point), PointMass(3, m_point))
    rotor = Rotor(elements, (), supports, ModelOptions(), masses, pedestals)
    shaft_mass = STEEL.density * math.pi * 0.08**2 * 0.1
    return rotor, shaft_mass + 2 * m_point


def test_rotor_on_pedestals_two_dof_closed_form():
    kb, kp, mp = 2e6, 5e6, 30.0  # per end
    supports = (Bearing.isotropic(1, kb), Bearing.isotropic(3, kb))
    pedestals = (Pedestal.isotropic(1, mp, kp), Pedestal.isotropic(3, mp, kp))
    rotor, m_r = _rigid_rotor(20.0, supports, pedestals)
    Kb, Kp, Mp = 2 * kb, 2 * kp, 2 * mp
    # det([[Kb − λ m_r, −Kb], [−Kb, Kb + Kp − λ Mp]]) = 0 in λ = ω².
    lam = np.roots([m_r * Mp, -(m_r * (Kb + Kp) + Mp * Kb), Kb * Kp])
    expected = np.sqrt(np.sort(lam.real))
    system = assemble(rotor)
    for speed in (0.0, 300.0):
        ws = whirl_modes(system, speed).stationary_rad_s
        for w in expected:
            assert _close_to_any(ws, w, 5e-5), (speed, w, np.sort(np.abs(ws))[:8])
    # No gyroscopic coupling in these modes: the critical speeds of Eq. 41 (the pedestals whirl
    # with the rotor, their centripetal N = m_p) are the same two frequencies.
    crit = critical_speeds(system)
    for w in expected:
        assert _close_to_any(crit, w, 5e-5), (w, crit[:6])


def test_spring_equals_the_isotropic_bearing_it_replaces():
    spring = (Bearing.spring(1, 3e6), Bearing.spring(3, kyy=3e6, kzz=3e6))
    bearing = (Bearing.isotropic(1, 3e6), Bearing.isotropic(3, 3e6))
    a, b = assemble(_rigid_rotor(10.0, spring)[0]), assemble(_rigid_rotor(10.0, bearing)[0])
    for name in ("M", "C", "G", "K", "D", "N"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, atol=0)
    cross = assemble(_rigid_rotor(10.0, (Bearing.spring(1, kyy=3e6, kzz=4e6, kyz=5e5, kzy=-2e5), bearing[1]))[0])
    general = assemble(_rigid_rotor(10.0, (Bearing(1, kyy=3e6, kzz=4e6, kyz=5e5, kzy=-2e5), bearing[1]))[0])
    for name in ("K", "D"):
        np.testing.assert_array_equal(getattr(cross, name), getattr(general, name))
    assert cross.bearing_deviatoric[0][0] == pytest.approx(general.bearing_deviatoric[0][0])
    assert a.bearings[0].kind == "spring" and "spring at node 1" in a.bearings[0].label


def test_point_mass_equals_the_symmetric_disk():
    els = (ShaftElement.round(0.3, 0.03, STEEL),) * 3
    bearings = (Bearing.isotropic(1, 1e7), Bearing.isotropic(4, 1e7))
    a = assemble(Rotor(els, (), bearings, point_masses=(PointMass(2, 12.0, 0.3, 0.17),)))
    b = assemble(Rotor(els, (Disk(2, 12.0, 0.3, 0.17, 0.17),), bearings))
    for name in ("M", "G", "N", "H", "L_Y", "L_Z"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.polar_inertia == pytest.approx(b.polar_inertia, rel=1e-15)


def test_damper_log_decrement_one_dof_closed_form():
    k, c, mp = 4e6, 1.5e3, 20.0  # per end
    supports = (Bearing.spring(1, k), Bearing.spring(3, k))
    rotor, m_r = _rigid_rotor(mp, supports)
    # A spring and a damper at one node would be one support element (a bearing with k and c):
    # the damper goes on its own at mid-span, which moves with the ends in the rigid translation.
    damped = Rotor(rotor.elements, (), supports + (Bearing.damper(2, 2 * c),), rotor.options, rotor.point_masses)
    zeta = 2 * c / (2 * math.sqrt(2 * k * m_r))
    wn = math.sqrt(2 * k / m_r)
    delta = 2 * math.pi * zeta / math.sqrt(1 - zeta**2)
    modes = whirl(assemble(damped), 0.0)
    i = np.argmin(np.abs(modes.whirl_speeds - wn * math.sqrt(1 - zeta**2)))
    assert modes.whirl_speeds[i] == pytest.approx(wn * math.sqrt(1 - zeta**2), rel=5e-5)
    assert modes.log_decrements[i] == pytest.approx(delta, rel=5e-5)


def test_rigid_supports_keep_the_conditioning(uniform_scenario, general_scenario):
    """The documented bound: replacing the paper rotors' bearings by rigid supports grows the eigenvalue
    spread of K q = λ M q by at most RIGID_STIFFNESS_FACTOR (measured: ×30 and ×11), keeps the round-off
    bound on the lowest frequency far below the warning limit, and assembles without an IllConditionedWarning."""
    import dataclasses
    import warnings

    from rotorsim.assembly import ACCURACY_LIMIT, conditioning, lowest_mode_accuracy

    for scenario in (uniform_scenario, general_scenario):
        rotor = scenario.rotor
        rigid = dataclasses.replace(
            rotor, bearings=tuple(rigid_support(rotor.elements, b.node, rotor.options) for b in rotor.bearings)
        )
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            system = assemble(rigid)
        spread = conditioning(system)[1]
        before = conditioning(assemble(rotor))[1]
        assert before < spread <= RIGID_STIFFNESS_FACTOR * before
        assert lowest_mode_accuracy(system).bound < 1e-4 * ACCURACY_LIMIT


def test_simulate_jeffcott_with_damper_and_rigid_supports_reaches_the_closed_form_orbit():
    """Time domain: a disk with eccentricity e at mid-span of a light shaft on rigid supports, with a
    damper c to ground at the disk, started at rest at constant speed Ω = ω_n / 2.  Once the transient
    has decayed (ζ ω_n t = 17: e^-17) the orbit radius is the Jeffcott closed form
    m e Ω² / |k − m Ω² + j c Ω| (k, m with the corrections of the Jeffcott test above): 1e-6
    (measured 4e-8: the decay's e^-17 and the Rayleigh mass's second-order residual)."""
    from rotorsim.profiles import SpeedTable
    from rotorsim.simulate import Loads, simulate

    light = Material("light steel", 2.078e11, 78.06, 0.3)
    L, r, m, e = 1.0, 0.01, 100.0, 1e-4
    elements = tuple(ShaftElement.round(L / 4, r, light) for _ in range(4))
    EI = light.young_modulus * math.pi * r**4 / 4
    k = 1.0 / (L**3 / (48 * EI) + 1.0 / (2 * rigid_stiffness(elements, 1, EULER)))
    m_eff = m + 17 / 35 * light.density * math.pi * r**2 * L
    wn = math.sqrt(k / m_eff)
    c = 2 * 0.2 * math.sqrt(k * m_eff)  # ζ = 0.2
    supports = (rigid_support(elements, 1, EULER), rigid_support(elements, 5, EULER), Bearing.damper(3, c))
    system = assemble(Rotor(elements, (Disk(3, m, eccentricity=(e, 0.0)),), supports, EULER))
    speed = wn / 2
    duration = 17 / (0.2 * wn)
    res = simulate(
        system,
        SpeedTable.constant(speed),
        duration,
        sample_rate=200.0,
        initial="rest",
        loads=Loads(gravity=(0.0, 0.0)),
        nodes=[3],
    )
    assert res.status == "ok", res.message
    expected = m * e * speed**2 / abs(k - m_eff * speed**2 + 1j * c * speed)
    radius = np.hypot(res.stationary.y[-20:, 0], res.stationary.z[-20:, 0])
    np.testing.assert_allclose(radius, expected, rtol=1e-6)
