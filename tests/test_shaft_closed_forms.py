"""Reference: the closed-form shaft element matrices of App. B (with the errata of PAPER-NOTES),
against rotorsim's matrices integrated from the energies (Eqs. 11, 12, 20).

Both are exact for these polynomials, so the tolerance is round-off (1e-10 relative).
"""

import numpy as np
import pytest

from rotorsim.elements.shaft import shaft_matrices
from rotorsim.model import ModelOptions, ShaftElement

from . import printed_matrices as pm
from .conftest import STEEL

ELEMENT = ShaftElement(0.44, 0.0314159, 6.545e-5, 9.163e-5, STEEL, 13.0 / 15.3, eccentricity=(1e-4, -2e-4, 3e-4, 5e-5))


def phis(el):
    kAG = el.shear_factor * el.area * el.material.G
    return 12 * el.material.young_modulus * el.Iy / (kAG * el.length**2), 12 * el.material.young_modulus * el.Iz / (
        kAG * el.length**2
    )


def close(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.abs(b).max())


@pytest.fixture(scope="module")
def m():
    return shaft_matrices(ELEMENT, ModelOptions(shear=True))


def test_mass_blocks(m):
    phi_y, phi_z = phis(ELEMENT)
    rho, A, L = STEEL.density, ELEMENT.area, ELEMENT.length
    close(m.M[:4, :4], rho * A * pm.a12(L, phi_z) + rho * ELEMENT.Iz * pm.a34(L, phi_z))
    close(m.M[4:, 4:], rho * A * pm.a12(L, phi_y) + rho * ELEMENT.Iy * pm.a34(L, phi_y))
    assert not m.M[:4, 4:].any()


def test_centripetal_blocks(m):
    phi_y, phi_z = phis(ELEMENT)
    rho, A, L = STEEL.density, ELEMENT.area, ELEMENT.length
    close(m.N[:4, :4], rho * A * pm.a12(L, phi_z) - rho * ELEMENT.Iz * pm.a34(L, phi_z))
    close(m.N[4:, 4:], rho * A * pm.a12(L, phi_y) - rho * ELEMENT.Iy * pm.a34(L, phi_y))


def test_stiffness_blocks(m):
    phi_y, phi_z = phis(ELEMENT)
    E, L = STEEL.young_modulus, ELEMENT.length
    close(m.K[:4, :4], E * ELEMENT.Iz * pm.b12(L, phi_z))
    close(m.K[4:, 4:], E * ELEMENT.Iy * pm.b12(L, phi_y))


def test_coriolis_blocks(m):
    """G^e = [[0, −2ρA a5ᵀ], [2ρA a5, 0]] with a5 = ∫ r_zᵀ r_y dX; no rotary part (ρIx = ρIy + ρIz)."""
    phi_y, phi_z = phis(ELEMENT)
    rhoA, L = STEEL.density * ELEMENT.area, ELEMENT.length
    G = m.W.T - m.W
    a5 = pm.a5(L, phi_y, phi_z)
    close(G[4:, :4], 2 * rhoA * a5)
    close(G[:4, 4:], -2 * rhoA * a5.T)
    assert not G[:4, :4].any() and not G[4:, 4:].any()


def test_unbalance_vector(m):
    phi_y, phi_z = phis(ELEMENT)
    rhoA, L = STEEL.density * ELEMENT.area, ELEMENT.length
    y0, z0, y1, z1 = ELEMENT.eccentricity
    close(m.U[:4], rhoA * pm.unbalance(L, phi_z, y0, y1))
    close(m.U[4:], rhoA * pm.unbalance(L, phi_y, z0, z1))
    # Ω̇ part: Q_Y = ρA Ω̇ Z_m, Q_Z = −ρA Ω̇ Y_m through the same shape functions.
    close(m.V[:4], rhoA * pm.unbalance(L, phi_z, z0, z1))
    close(m.V[4:], -rhoA * pm.unbalance(L, phi_y, y0, y1))


def test_euler_bernoulli_limit_is_classic_beam():
    """φ = 0 gives the classic 12, 6ℓ, 4ℓ², 2ℓ² beam (PAPER-NOTES)."""
    m = shaft_matrices(ELEMENT, ModelOptions(shear=False))
    L, EI = ELEMENT.length, STEEL.young_modulus * ELEMENT.Iz
    classic = (
        EI
        / L**3
        * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L**2, -6 * L, 4 * L**2],
            ]
        )
    )
    close(m.K[:4, :4], classic)


def test_rotary_inertia_off_drops_rotary_terms():
    m = shaft_matrices(ELEMENT, ModelOptions(shear=False, rotary_inertia=False))
    rhoA, L = STEEL.density * ELEMENT.area, ELEMENT.length
    close(m.M[:4, :4], rhoA * pm.a12(L, 0.0))
    close(m.N[:4, :4], rhoA * pm.a12(L, 0.0))


def test_lumped_weight_is_half_to_each_node(m):
    """Eq. (22): ½ρAℓ at each node's translation, no end moments."""
    half = 0.5 * STEEL.density * ELEMENT.area * ELEMENT.length
    close(m.L_Y, half * np.array([1, 0, 1, 0, 0, 0, 0, 0]))
    close(m.L_Z, half * np.array([0, 0, 0, 0, 1, 0, 1, 0]))
