"""Timoshenko shaft element with unequal principal stiffnesses (Sec. 2.2, Eq. 19, App. B).

Element DOFs, in the order of the paper: q^e = (Y1, Γ1, Y2, Γ2, Z1, B1, Z2, B2).

The matrices are integrated (Gauss-Legendre, exact for these polynomials) from
the energies of Eqs. (11), (12), (17) with the shape functions of App. B, so that
the printed closed forms (and their OCR damage, PAPER-NOTES) are a test of this
code rather than an input to it: ``tests/test_shaft_closed_forms.py``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import ModelOptions, ShaftElement
from .section import section_matrices

_XI, _WEIGHTS = np.polynomial.legendre.leggauss(6)
_XI = 0.5 * (_XI + 1.0)  # on [0, 1]
_WEIGHTS = 0.5 * _WEIGHTS


def shear_parameter(EI: float, kAG: float, length: float) -> float:
    """Transverse shear effect φ = 12 EI / (k' A G ℓ²) of one principal plane (App. B)."""
    return 12.0 * EI / (kAG * length**2)


def shape_functions(xi: np.ndarray, length: float, phi: float) -> tuple[np.ndarray, ...]:
    """Translation r, rotation c and their X-derivatives at ξ = X/ℓ, each (len(ξ), 4).

    Notes
    -----
    App. B: r_i = (r_bi + φ r_si)/(1 + φ), c_i = (c_bi + φ c_si)/(1 + φ), with
    r_s4 = (X/2)(−1 + X/ℓ) (PAPER-NOTES).  For φ = 0, c = ∂r/∂X (Euler-Bernoulli).
    """
    x, L = np.asarray(xi, dtype=float), length
    one = np.ones_like(x)
    rb = np.stack([1 - 3 * x**2 + 2 * x**3, L * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3, L * (-(x**2) + x**3)], -1)
    rs = np.stack([1 - x, 0.5 * L * (x - x**2), x, 0.5 * L * (-x + x**2)], -1)
    drb = np.stack([(-6 * x + 6 * x**2) / L, 1 - 4 * x + 3 * x**2, (6 * x - 6 * x**2) / L, -2 * x + 3 * x**2], -1)
    drs = np.stack([-one / L, 0.5 * (1 - 2 * x), one / L, 0.5 * (-1 + 2 * x)], -1)
    cb = np.stack([6 / L * (x**2 - x), 1 - 4 * x + 3 * x**2, 6 / L * (-(x**2) + x), 3 * x**2 - 2 * x], -1)
    cs = np.stack([0 * x, 1 - x, 0 * x, x], -1)
    dcb = np.stack([6 / L**2 * (2 * x - 1), (-4 + 6 * x) / L, 6 / L**2 * (1 - 2 * x), (6 * x - 2) / L], -1)
    dcs = np.stack([0 * x, -one / L, 0 * x, one / L], -1)
    s = 1.0 / (1.0 + phi)
    return s * (rb + phi * rs), s * (drb + phi * drs), s * (cb + phi * cs), s * (dcb + phi * dcs)


def principal_rotation(theta: float) -> np.ndarray:
    """Q of Eq. (B-3): principal coordinates q_p = Q q for a principal-axis angle θ (rad)."""
    c, s = np.cos(theta), np.sin(theta)
    eye = np.eye(4)
    return np.block([[eye * c, -eye * s], [eye * s, eye * c]])


def deflection(element: ShaftElement, options: ModelOptions, qe: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Translations (Y, Z) inside one element at ξ = X/ℓ from its DOFs q^e (real or complex).

    Notes
    -----
    The element's own interpolation (App. B): in principal axes q_p = Q q^e (Eq. B-3),
    Y_p = r_y · q_p[:4] with φz, Z_p = r_z · q_p[4:] with φy, turned back by Qᵀ.  Used to
    draw mode shapes as the finite-element model sees them rather than as straight lines.
    """
    mat, L = element.material, element.length
    kAG = element.shear_factor * element.area * mat.G
    phi_z = shear_parameter(mat.young_modulus * element.Iz, kAG, L) if options.shear else 0.0
    phi_y = shear_parameter(mat.young_modulus * element.Iy, kAG, L) if options.shear else 0.0
    r_y = shape_functions(xi, L, phi_z)[0]
    r_z = shape_functions(xi, L, phi_y)[0]
    qp = principal_rotation(element.principal_angle) @ np.asarray(qe)
    yp, zp = r_y @ qp[:4], r_z @ qp[4:]
    c, s = np.cos(element.principal_angle), np.sin(element.principal_angle)
    return c * yp + s * zp, -s * yp + c * zp


@dataclass(frozen=True)
class ShaftMatrices:
    """Element matrices of Eq. (19), 8×8 in q^e, and load vectors, 8-vectors.

    Attributes
    ----------
    M, W, N : mass, velocity coupling (G = Wᵀ − W, H = Wᵀ) and centripetal matrices.
    K : elastic stiffness K^e = K_b + K_s.
    C : internal viscous damping η_v K^e (Eq. 19).
    K_hyst : the hysteretic stiffness of Eq. (19), (cos γ_h − 1) K^e plus the plane
        coupling sin γ_h [[0, EIz ∫c_y'ᵀc_z'], [−EIy ∫c_z'ᵀc_y', 0]] (Eq. 17).
    K_loss : sin γ_h K_b, the loss stiffness of the "complex" hysteresis model.
    U, V : unbalance load Q_m = Ω² U + Ω̇ V (Eq. 20 and its Ω̇ part).
    L_Y, L_Z : loads of a unit acceleration along Y and along Z (Eq. 22, lumped or consistent).
    """

    M: np.ndarray
    W: np.ndarray
    N: np.ndarray
    K: np.ndarray
    C: np.ndarray
    K_hyst: np.ndarray
    K_loss: np.ndarray
    U: np.ndarray
    V: np.ndarray
    L_Y: np.ndarray
    L_Z: np.ndarray


def shaft_matrices(element: ShaftElement, options: ModelOptions = ModelOptions()) -> ShaftMatrices:
    """All matrices of one shaft element in the rotating axes (b, c).

    Notes
    -----
    Kinetic energy Eq. (11) through :func:`rotorsim.elements.section.section_matrices`
    with ρIx = ρIy + ρIz (so the shaft section has no rotary gyroscopic term in R);
    strain energy Eq. (12); internal damping Eqs. (14)-(19); unbalance Eqs. (20)-(21);
    weight Eq. (22).  Computed in principal axes and turned by Eq. (B-2).
    """
    mat, L = element.material, element.length
    E, rho = mat.young_modulus, mat.density
    kAG = element.shear_factor * element.area * mat.G
    phi_z = shear_parameter(E * element.Iz, kAG, L) if options.shear else 0.0
    phi_y = shear_parameter(E * element.Iy, kAG, L) if options.shear else 0.0
    r_y, dr_y, c_y, dc_y = shape_functions(_XI, L, phi_z)  # XY plane: EIz, φz
    r_z, dr_z, c_z, dc_z = shape_functions(_XI, L, phi_y)  # XZ plane: EIy, φy

    # Section coordinates u = S q^e at each Gauss point: rows (Y, Γ, Z, B).
    npt = len(_XI)
    S = np.zeros((npt, 4, 8))
    S[:, 0, :4], S[:, 1, :4], S[:, 2, 4:], S[:, 3, 4:] = r_y, c_y, r_z, c_z
    w = _WEIGHTS * L

    rhoA = rho * element.area
    rIy, rIz = (rho * element.Iy, rho * element.Iz) if options.rotary_inertia else (0.0, 0.0)
    sec = section_matrices(rhoA, rIy + rIz, rIy, rIz)

    def integrate(A4: np.ndarray) -> np.ndarray:
        return np.einsum("g,gia,ij,gjb->ab", w, S, A4, S)

    M, W, N = integrate(sec.M), integrate(sec.W), integrate(sec.N)

    # Strain energy, Eq. (12): bending EI ∫ c'ᵀ c' plus shear k'AG ∫ (r' − c)ᵀ (r' − c).
    def plane_stiffness(EI, dr, c, dc, shear_on):
        K = EI * np.einsum("g,ga,gb->ab", w, dc, dc)
        if shear_on:
            g = dr - c
            K = K + kAG * np.einsum("g,ga,gb->ab", w, g, g)
        return K

    K = np.zeros((8, 8))
    K[:4, :4] = plane_stiffness(E * element.Iz, dr_y, c_y, dc_y, options.shear)
    K[4:, 4:] = plane_stiffness(E * element.Iy, dr_z, c_z, dc_z, options.shear)
    Kb = np.zeros((8, 8))
    Kb[:4, :4] = E * element.Iz * np.einsum("g,ga,gb->ab", w, dc_y, dc_y)
    Kb[4:, 4:] = E * element.Iy * np.einsum("g,ga,gb->ab", w, dc_z, dc_z)

    # Internal damping, Eqs. (14)-(19).
    eta_h = element.loss_factor
    sin_h, cos_h = eta_h / np.sqrt(1.0 + eta_h**2), 1.0 / np.sqrt(1.0 + eta_h**2)
    coupling = np.zeros((8, 8))
    coupling[:4, 4:] = E * element.Iz * np.einsum("g,ga,gb->ab", w, dc_y, dc_z)
    coupling[4:, :4] = -E * element.Iy * np.einsum("g,ga,gb->ab", w, dc_z, dc_y)
    K_hyst = (cos_h - 1.0) * K + sin_h * coupling
    K_loss = sin_h * Kb
    C = element.internal_viscous * K

    # Unbalance, Eqs. (20)-(21), in principal axes: eccentricity turned like (Y, Z).
    y0, z0, y1, z1 = element.eccentricity
    ey, ez = y0 * (1 - _XI) + y1 * _XI, z0 * (1 - _XI) + z1 * _XI
    ct, st = np.cos(element.principal_angle), np.sin(element.principal_angle)
    ey_p, ez_p = ct * ey - st * ez, st * ey + ct * ez
    U = rhoA * np.concatenate([np.einsum("g,ga,g->a", w, r_y, ey_p), np.einsum("g,ga,g->a", w, r_z, ez_p)])
    V = rhoA * np.concatenate([np.einsum("g,ga,g->a", w, r_y, ez_p), np.einsum("g,ga,g->a", w, r_z, -ey_p)])

    Q = principal_rotation(element.principal_angle)
    M, W, N, K, C, K_hyst, K_loss = (Q.T @ A @ Q for A in (M, W, N, K, C, K_hyst, K_loss))
    U, V = Q.T @ U, Q.T @ V

    # Weight, Eq. (22): lumped half to each end (the paper), or consistent.
    if options.gravity_load == "lumped":
        L_Y = 0.5 * rhoA * L * np.array([1.0, 0, 1.0, 0, 0, 0, 0, 0])
        L_Z = 0.5 * rhoA * L * np.array([0, 0, 0, 0, 1.0, 0, 1.0, 0])
    else:
        one = np.ones_like(_XI)
        ly = rhoA * np.concatenate([np.einsum("g,ga,g->a", w, r_y, ct * one), np.einsum("g,ga,g->a", w, r_z, st * one)])
        lz = rhoA * np.concatenate([np.einsum("g,ga,g->a", w, r_y, -st * one), np.einsum("g,ga,g->a", w, r_z, ct * one)])
        L_Y, L_Z = Q.T @ ly, Q.T @ lz
    return ShaftMatrices(M=M, W=W, N=N, K=K, C=C, K_hyst=K_hyst, K_loss=K_loss, U=U, V=V, L_Y=L_Y, L_Z=L_Z)
