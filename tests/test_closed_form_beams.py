"""Reference: closed-form natural frequencies of a simply supported beam (non-rotating):
Euler-Bernoulli ω = (nπ/L)² √(EI/ρA); Rayleigh (rotary inertia) ω² = EI k⁴ / (ρA (1 + k² I/A));
Timoshenko: det [[κGA k² − ρAω², −κGA k], [−κGA k, EI k² + κGA − ρI ω²]] = 0, k = nπ/L.

Pinned ends are bearings of 1e14 N/m (compliance error about 1e-7).  Without shear the FE
error falls as h⁴ (cubic Hermite); with shear the element's shear strain is constant per
element, so the shear part converges as h².  The tolerance of the finest mesh is what that
convergence supports.
"""

import math

import numpy as np
import pytest

from rotorsim.analysis.modal import whirl
from rotorsim.assembly import assemble
from rotorsim.model import Bearing, Material, ModelOptions, Rotor, ShaftElement

L, R = 1.0, 0.05
MAT = Material("steel", 2.1e11, 7800.0, 0.3)
A, I = math.pi * R**2, math.pi * R**4 / 4
KAPPA = 6 * 1.3 / (7 + 6 * 0.3)


def beam(n, shear, rotary):
    el = ShaftElement(L / n, A, I, I, MAT, KAPPA)
    rotor = Rotor(
        (el,) * n,
        (),
        (Bearing.isotropic(1, 1e14), Bearing.isotropic(n + 1, 1e14)),
        ModelOptions(shear=shear, rotary_inertia=rotary),
    )
    w = whirl(assemble(rotor), 0.0).whirl_speeds
    return w[::2][:4]  # each frequency appears once per plane


def exact(kind, mode):
    k = mode * math.pi / L
    E, rho, G = MAT.young_modulus, MAT.density, MAT.G
    if kind == "euler":
        return k**2 * math.sqrt(E * I / (rho * A))
    if kind == "rayleigh":
        return math.sqrt(E * I * k**4 / (rho * A * (1 + k**2 * I / A)))
    kga = KAPPA * G * A
    # (kga k² − ρA x)(EI k² + kga − ρI x) − (kga k)² = 0, x = ω²
    a = rho * A * rho * I
    b = -(kga * k**2 * rho * I + rho * A * (E * I * k**2 + kga))
    c = kga * k**2 * (E * I * k**2 + kga) - (kga * k) ** 2
    return math.sqrt((-b - math.sqrt(b * b - 4 * a * c)) / (2 * a))


@pytest.mark.parametrize(
    "kind, shear, rotary, meshes, factor, tol",
    [
        ("euler", False, False, (8, 16, 32), 12.0, 2e-5),
        ("rayleigh", False, True, (8, 16, 32), 12.0, 2e-5),
        ("timoshenko", True, True, (16, 32, 64), 3.5, 4e-4),
    ],
)
def test_simply_supported_beam(kind, shear, rotary, meshes, factor, tol):
    ref = np.array([exact(kind, m) for m in (1, 2, 3, 4)])
    errors = [beam(n, shear, rotary) / ref - 1 for n in meshes]
    assert np.all(errors[-1][1:] > 0), "a Ritz model overestimates frequencies"
    assert np.all(np.abs(errors[-1]) < tol), errors[-1]
    # Convergence rate: modes 2-4 (mode 1 reaches the bearing-compliance floor first).
    assert np.all(errors[1][1:] < errors[0][1:] / factor) and np.all(errors[2][1:] < errors[1][1:] / factor)
