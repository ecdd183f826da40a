"""The closed-form element matrices as printed in App. B, with the errata of PAPER-NOTES.

Written out by hand from the paper (not from rotorsim's code), for
``test_shaft_closed_forms.py`` and the independently assembled stationary-frame model.
"""

import numpy as np


def sym(upper):
    a = np.array(upper, dtype=float)
    return np.triu(a) + np.triu(a, 1).T


def a12(L, phi):
    """∫ rᵀ r dX: ℓ/(420(1+φ)²)(a⁰ + φa¹ + φ²a²)."""
    a0 = sym([[156, 22 * L, 54, -13 * L], [0, 4 * L**2, 13 * L, -3 * L**2], [0, 0, 156, -22 * L], [0, 0, 0, 4 * L**2]])
    a1 = sym([[294, 38.5 * L, 126, -31.5 * L], [0, 7 * L**2, 31.5 * L, -7 * L**2], [0, 0, 294, -38.5 * L], [0, 0, 0, 7 * L**2]])
    a2 = sym(
        [[140, 17.5 * L, 70, -17.5 * L], [0, 3.5 * L**2, 17.5 * L, -3.5 * L**2], [0, 0, 140, -17.5 * L], [0, 0, 0, 3.5 * L**2]]
    )
    return L / (420 * (1 + phi) ** 2) * (a0 + phi * a1 + phi**2 * a2)


def a34(L, phi):
    """∫ cᵀ c dX: 1/(30ℓ(1+φ)²)(a⁰ + φa¹ + φ²a²) (erratum: the printed prefactor is ℓ/(30(1+φ)²))."""
    a0 = sym([[36, 3 * L, -36, 3 * L], [0, 4 * L**2, -3 * L, -(L**2)], [0, 0, 36, -3 * L], [0, 0, 0, 4 * L**2]])
    a1 = sym([[0, -15 * L, 0, -15 * L], [0, 5 * L**2, 15 * L, -5 * L**2], [0, 0, 0, 15 * L], [0, 0, 0, 5 * L**2]])
    a2 = sym([[0, 0, 0, 0], [0, 10 * L**2, 0, 5 * L**2], [0, 0, 0, 0], [0, 0, 0, 10 * L**2]])
    return 1.0 / (30 * L * (1 + phi) ** 2) * (a0 + phi * a1 + phi**2 * a2)


def a5(L, phi_y, phi_z):
    """∫ r_zᵀ r_y dX (erratum: entry (2, 1) of a5¹ is 17.5ℓ)."""
    a0 = a12(L, 0.0) * 420 / L
    a2 = sym(
        [[140, 17.5 * L, 70, -17.5 * L], [0, 3.5 * L**2, 17.5 * L, -3.5 * L**2], [0, 0, 140, -17.5 * L], [0, 0, 0, 3.5 * L**2]]
    )
    a1 = np.array(
        [
            [147, 21 * L, 63, -14 * L],
            [17.5 * L, 3.5 * L**2, 17.5 * L, -3.5 * L**2],
            [63, 14 * L, 147, -21 * L],
            [-17.5 * L, -3.5 * L**2, -17.5 * L, 3.5 * L**2],
        ]
    )
    return L / (420 * (1 + phi_y) * (1 + phi_z)) * (a0 + phi_y * a1 + phi_z * a1.T + phi_y * phi_z * a2)


def b12(L, phi):
    """EI-free bending+shear stiffness: 1/(ℓ³(1+φ))(b⁰ + φb¹) (erratum: prefactor; b⁰(3,4) = −6ℓ)."""
    b0 = sym([[12, 6 * L, -12, 6 * L], [0, 4 * L**2, -6 * L, 2 * L**2], [0, 0, 12, -6 * L], [0, 0, 0, 4 * L**2]])
    b1 = sym([[0, 0, 0, 0], [0, L**2, 0, -(L**2)], [0, 0, 0, 0], [0, 0, 0, L**2]])
    return (b0 + phi * b1) / (L**3 * (1 + phi))


def unbalance(L, phi, e0, e1):
    """Rows of Q_m^e for one plane per unit ρAΩ²: ℓ/(1+φ)·(...) (errata: rows 3, 4)."""
    return (
        L
        / (1 + phi)
        * np.array(
            [
                e0 * (7 / 20 + phi / 3) + e1 * (3 / 20 + phi / 6),
                e0 * (L / 20 + phi * L / 24) + e1 * (L / 30 + phi * L / 24),
                e0 * (3 / 20 + phi / 6) + e1 * (7 / 20 + phi / 3),
                -e0 * (L / 30 + phi * L / 24) - e1 * (L / 20 + phi * L / 24),
            ]
        )
    )
