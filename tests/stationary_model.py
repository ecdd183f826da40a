"""An independently assembled stationary-frame model of an AXISYMMETRIC rotor.

Built from the printed App. B matrices (``printed_matrices``), not from rotorsim's
element code, in stationary coordinates: DOFs (y, γ) and (z, β) per node, ordered
like the paper ({q_y, q_z}).  For an axisymmetric rotor the stationary equations have
constant coefficients:

    M q̈ + (C_b + Ω G_s) q̇ + Ω̇ H_s q + (K + K_b) q = F(t),

with the spin coupling of the polar inertia Ip in the rotation-vector convention
(ω_x = Ω − (γβ̇ − βγ̇)/2): G_s[γ, β] = Ip, G_s[β, γ] = −Ip, H_s = G_s/2; unbalance
from the mass-centre acceleration R(θ)(−Ω² e + Ω̇ J e); gravity constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import printed_matrices as pm


@dataclass
class StationaryModel:
    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    H: np.ndarray
    K: np.ndarray
    ecc_mass: list  # (dof_y, dof_z, m, Ym, Zm) per eccentric disk
    weight_y: np.ndarray  # load of unit acceleration along y
    weight_z: np.ndarray


def build(rotor) -> StationaryModel:
    n_nodes = rotor.n_nodes
    n = 4 * n_nodes
    h = 2 * n_nodes
    M, C, G, K = (np.zeros((n, n)) for _ in range(4))
    wy, wz = np.zeros(n), np.zeros(n)
    for e, el in enumerate(rotor.elements):
        assert el.Iy == el.Iz and el.subdivisions == 1 and el.internal_viscous == 0 and el.loss_factor == 0
        L, A, I = el.length, el.area, el.Iy
        E, rho = el.material.young_modulus, el.material.density
        phi = 12 * E * I / (el.shear_factor * A * el.material.G * L**2) if rotor.options.shear else 0.0
        rI = rho * I if rotor.options.rotary_inertia else 0.0
        Me = rho * A * pm.a12(L, phi) + rI * pm.a34(L, phi)
        Ke = E * I * pm.b12(L, phi)
        Ge = 2 * rI * pm.a34(L, phi)  # polar ρIp = ρ(Iy + Iz)
        iy = np.array([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3])
        iz = iy + h
        M[np.ix_(iy, iy)] += Me
        M[np.ix_(iz, iz)] += Me
        K[np.ix_(iy, iy)] += Ke
        K[np.ix_(iz, iz)] += Ke
        # Ip couples γ (y-plane rotations) and β: G_s[γ, β] = +Ip ∫cᵀc.
        G[np.ix_(iy, iz)] += Ge
        G[np.ix_(iz, iy)] -= Ge
        half = 0.5 * rho * A * L
        wy[[2 * e, 2 * e + 2]] += half
        wz[[h + 2 * e, h + 2 * e + 2]] += half
    ecc = []
    for d in rotor.disks:
        assert d.Iy == d.Iz and d.Iyz == 0
        k = d.node - 1
        y, g, z, b = 2 * k, 2 * k + 1, h + 2 * k, h + 2 * k + 1
        M[y, y] += d.mass
        M[z, z] += d.mass
        M[g, g] += d.Iz
        M[b, b] += d.Iy
        G[g, b] += d.Ix
        G[b, g] -= d.Ix
        wy[y] += d.mass
        wz[z] += d.mass
        if any(d.eccentricity):
            ecc.append((y, z, d.mass, *d.eccentricity))
    for br in rotor.bearings:
        k = br.node - 1
        y, z = 2 * k, h + 2 * k
        K[np.ix_([y, z], [y, z])] += [[br.kyy, br.kyz], [br.kzy, br.kzz]]
        C[np.ix_([y, z], [y, z])] += [[br.cyy, br.cyz], [br.czy, br.czz]]
    return StationaryModel(M, C, G, 0.5 * G, K, ecc, wy, wz)


def state_matrix(model: StationaryModel, speed: float) -> np.ndarray:
    n = model.M.shape[0]
    Mi = np.linalg.inv(model.M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, :n] = -Mi @ (model.C + speed * model.G)
    A[:n, n:] = -Mi @ model.K
    A[n:, :n] = np.eye(n)
    return A


def load(model: StationaryModel, theta, speed, accel, gravity=(-9.80665, 0.0)):
    """F(t) in stationary coordinates."""
    F = gravity[0] * model.weight_y + gravity[1] * model.weight_z
    c, s = np.cos(theta), np.sin(theta)
    for y, z, m, ey, ez in model.ecc_mass:
        # mass-centre offset u = R(θ) e; force = −m ü = m(Ω² R e − Ω̇ R J e), J e = (−ez, ey)
        ry, rz = c * ey - s * ez, s * ey + c * ez
        jy, jz = c * (-ez) - s * ey, s * (-ez) + c * ey
        F = F.copy()
        F[y] += m * (speed**2 * ry - accel * jy)
        F[z] += m * (speed**2 * rz - accel * jz)
    return F
