"""The rotating-frame equations of motion in the integrated coordinates (docs/time-integration.md, §1).

    M q̈ + C(Ω) q̇ + K(Ω, Ω̇) q = u (Ω² U + Ω̇ V) + g_Y(θ) L_Y + g_Z(θ) L_Z + Σ P_fᵀ Rᵀ(θ) f_f + f_dev

with C(Ω) = C + ΩG and K(Ω, Ω̇) = K + ΩD − Ω²N + Ω̇H (Eq. 25 and the Ω̇ terms of
PAPER-NOTES), plus, for a bearing whose coefficients change with the speed, the
difference between its Eq. (24) blocks at Ω and those the assembly added.  The
coordinates are the full q or ξ of a modal basis φ (q ≈ φ ξ + static correction,
Eqs. 33-34); :class:`Coordinates` holds the projected matrices, premultiplied by M⁻¹
once, so that a right-hand side is one matrix product.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from ..elements.bearing import J2, bearing_blocks, is_speed_dependent, split_isotropic
from ..system import System


@dataclass(frozen=True)
class BearingTerm:
    """One bearing as the time domain sees it, in the coordinates of a :class:`Coordinates`.

    ``P`` (2 × n) maps the coordinates to the (Y, Z) the bearing acts on (relative to its
    pedestal for a bearing on one; a pedestal's support is a term too); ``MiP`` = M⁻¹ Pᵀ;
    ``assembled`` = the (C_b, K_b, D_b) blocks already in the system matrices;
    ``deviatoric`` = the nominal (K_dev, C_dev), applied in S by the general integrator.
    """

    bearing: object
    dofs: np.ndarray
    P: np.ndarray
    MiP: np.ndarray
    assembled: tuple[np.ndarray, np.ndarray, np.ndarray]
    deviatoric: tuple[np.ndarray, np.ndarray]
    varying: bool
    anisotropic: bool


def rotating_blocks(bearing, speed: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(C_b, K_b, D_b) of Eq. (24) of the isotropic part at speed Ω, and (K_dev, C_dev)."""
    K_iso, C_iso, K_dev, C_dev = split_isotropic(bearing, speed)
    return C_iso, K_iso, C_iso @ J2, K_dev, C_dev


def bearing_change(term: BearingTerm, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """(ΔC, ΔK) on the bearing's (Y, Z): its Eq. (24) terms at Ω minus the assembled ones."""
    Cb, Kb, Db, _, _ = rotating_blocks(term.bearing, speed)
    C0, K0, D0 = term.assembled
    return Cb - C0, (Kb - K0) + speed * (Db - D0)


def _assembled_blocks(system: System):
    if system.bearing_blocks is not None:
        return system.bearing_blocks
    supports = list(system.bearings) + [p.support for p in system.pedestals]
    return tuple(
        bearing_blocks(b, system.bearing_speed if i < len(system.bearings) else None)[:3] for i, b in enumerate(supports)
    )


def supports(system: System):
    """Every support element with the motion it acts on: (bearing, dofs, pedestal dofs or None, blocks, deviatoric).

    The bearings first (a bearing on a pedestal acts on the relative motion q_shaft − q_p),
    then each pedestal's support to ground at the pedestal's own (Y_p, Z_p).
    """
    nb = len(system.bearings)
    peds = system.bearing_pedestal_dofs or (None,) * nb
    elements = list(system.bearings) + [p.support for p in system.pedestals]
    blocks = _assembled_blocks(system)
    return [
        (b, system.bearing_dofs[j], peds[j] if j < nb else None, blocks[j], system.bearing_deviatoric[j])
        for j, b in enumerate(elements)
    ]


def full_stiffness(system: System, speed: float):
    """Sparse K(Ω, 0) of the full system, speed-dependent bearings at Ω included."""
    S = system.sparse
    K = (S.K + speed * S.D - speed**2 * S.N).tocsc()
    for bearing, dofs, ped, blocks, _ in supports(system):
        if is_speed_dependent(bearing):
            Cb, Kb, Db, _, _ = rotating_blocks(bearing, speed)
            dK = (Kb - blocks[1]) + speed * (Db - blocks[2])
            if ped is not None:  # on the relative motion
                dofs, dK = np.concatenate([dofs, ped]), np.block([[dK, -dK], [-dK, dK]])
            r, c = np.meshgrid(dofs, dofs, indexing="ij")
            K = K + scipy.sparse.csc_matrix((dK.ravel(), (r.ravel(), c.ravel())), shape=K.shape)
    return K.tocsc()


class Coordinates:
    """The integrated coordinates: the full q, or ξ of a modal basis φ (q ≈ φ ξ + static correction).

    Parameters
    ----------
    system : System
        The full assembled system.
    basis : ndarray (n, m) or None
        φ of Eq. (33), or None for the full model.
    speed : float
        The speed the basis was made at (rad/s), where the static correction is taken.
    force_dofs : tuple of int
        System DOFs of the external forces (Y, Z per force node), for their static correction.
    """

    def __init__(self, system: System, basis: np.ndarray | None, speed: float, force_dofs: tuple[int, ...] = ()):
        from ..analysis._sparse import use_sparse

        self.system, self.basis, self.speed = system, basis, float(speed)
        s = system
        S = s.sparse
        loads_full = np.column_stack([s.U, s.V, s.L_Y, s.L_Z])
        if basis is None:
            self.M, self.C, self.G, self.K, self.D, self.N, self.H = (getattr(s, k).copy() for k in "MCGKDNH")
            self.loads = loads_full
            P = None
        else:
            P = basis
            # Sparse projections: O(n m) per basis, never an n × n dense product.
            self.M, self.C, self.G, self.K, self.D, self.N, self.H = (P.T @ (getattr(S, k) @ P) for k in "MCGKDNH")
            self.loads = P.T @ loads_full
        n = self.M.shape[0]
        self.n = n
        self.Mi = Mi = np.linalg.inv(self.M)
        # Acceleration rows of the state matrix, premultiplied once (signs as in the equation).
        self.MK, self.MD, self.MN, self.MH = -Mi @ self.K, -Mi @ self.D, Mi @ self.N, -Mi @ self.H
        self.MC, self.MG = -Mi @ self.C, -Mi @ self.G
        self.Mloads = Mi @ self.loads
        self.force_dofs = tuple(force_dofs)
        rows = (lambda d: np.eye(n)[list(d)]) if P is None else (lambda d: P[list(d)])
        self.force_P = rows(force_dofs)  # (2 f, n): coordinates -> forces' (Y, Z) DOFs
        terms = []
        for bearing, dofs, ped, blocks, dev in supports(s):
            Pb = rows(dofs) if ped is None else rows(dofs) - rows(ped)  # the motion the support sees
            terms.append(
                BearingTerm(
                    bearing,
                    np.asarray(dofs),
                    Pb,
                    Mi @ Pb.T,
                    tuple(blocks),
                    tuple(dev),
                    is_speed_dependent(bearing),
                    not bearing.is_isotropic,
                )
            )
        self.bearings = tuple(terms)
        self.varying = tuple(t for t in terms if t.varying)
        self.anisotropic = tuple(t for t in terms if t.anisotropic)
        # Static correction of the truncated modes: F_res = K_Ω⁻¹ − φ (φᵀ K_Ω φ)⁻¹ φᵀ at the basis speed,
        # applied to the load columns (U, V, L_Y, L_Z) and to unit loads at the external-force DOFs.
        if force_dofs:
            unit = np.zeros((s.ndof, len(force_dofs)))
            unit[list(force_dofs), range(len(force_dofs))] = 1.0
            loads_full = np.column_stack([loads_full, unit])
        if basis is None:
            self.residual = None
        else:
            K_full = full_stiffness(s, speed)
            K_red = basis.T @ (K_full @ basis)
            if use_sparse(s):
                static = scipy.sparse.linalg.splu(K_full).solve(loads_full)
            else:
                static = np.linalg.solve(K_full.toarray(), loads_full)
            self.residual = static - basis @ np.linalg.solve(K_red, basis.T @ loads_full)

    # -- matrices at (Ω, Ω̇) ---------------------------------------------------------------
    def lower(self, speed: float, accel: float) -> tuple[np.ndarray, np.ndarray]:
        """Acceleration rows of the state matrix, (−M⁻¹K(Ω, Ω̇), −M⁻¹C(Ω)), bearings at Ω included."""
        Kq = self.MK + speed * self.MD + (speed * speed) * self.MN + accel * self.MH
        Cv = self.MC + speed * self.MG
        for t in self.varying:
            dC, dK = bearing_change(t, speed)
            Kq = Kq - t.MiP @ dK @ t.P
            Cv = Cv - t.MiP @ dC @ t.P
        return Kq, Cv

    def stiffness(self, speed: float, accel: float = 0.0) -> np.ndarray:
        """K(Ω, Ω̇) in these coordinates (N/m), bearings at Ω included."""
        K = self.K + speed * self.D - speed**2 * self.N + accel * self.H
        for t in self.varying:
            K = K + t.P.T @ bearing_change(t, speed)[1] @ t.P
        return K

    def damping(self, speed: float) -> np.ndarray:
        """C(Ω) in these coordinates (N s/m), bearings at Ω included."""
        C = self.C + speed * self.G
        for t in self.varying:
            C = C + t.P.T @ bearing_change(t, speed)[0] @ t.P
        return C

    # -- between physical and integrated coordinates -----------------------------------------
    def project(self, q_full: np.ndarray) -> np.ndarray:
        """Coordinates of a physical displacement (mass-weighted least squares for a basis)."""
        if self.basis is None:
            return np.asarray(q_full, dtype=float)
        P = self.basis
        MP = self.system.sparse.M @ P
        return np.linalg.solve(P.T @ MP, MP.T @ q_full)

    def physical(self, xi: np.ndarray) -> np.ndarray:
        """q = φ ξ of coordinates (…, m) (no static correction)."""
        return xi if self.basis is None else xi @ self.basis.T

    # -- natural scales ------------------------------------------------------------------------
    def lowest_frequency(self) -> float:
        """The lowest non-zero undamped natural frequency at rest (rad/s), for error norms."""
        hit = self.__dict__.get("_omega_low")
        if hit is None:
            Ks = 0.5 * (self.K + self.K.T)
            Ms = 0.5 * (self.M + self.M.T)
            try:
                lam = scipy.linalg.eigh(Ks, Ms, eigvals_only=True)
            except (np.linalg.LinAlgError, ValueError):
                lam = np.linalg.eigvals(np.linalg.solve(Ms, Ks)).real
            lam = np.sort(np.abs(lam))
            positive = lam[lam > 1e-13 * max(lam[-1], 1e-300)]  # rigid-body zeros are round-off of λ_max
            hit = math.sqrt(positive[0]) if positive.size else 1.0
            self.__dict__["_omega_low"] = hit
        return hit

    def highest_frequency(self) -> float:
        """The highest undamped natural frequency at rest (rad/s): what limits an explicit integrator."""
        hit = self.__dict__.get("_omega_high")
        if hit is None:
            lam = np.abs(np.linalg.eigvals(-self.MK))
            hit = self.__dict__["_omega_high"] = math.sqrt(float(lam.max())) if lam.size else 0.0
        return hit

    def regularized_stiffness(self) -> np.ndarray:
        """K + a tiny multiple of its trace: solvable for a free rotor too (static-response scales)."""
        return self.K + 1e-9 * np.trace(self.K) / self.n * np.eye(self.n)


def stationary_loads(gravity, forces) -> tuple[np.ndarray, np.ndarray]:
    """(g_c, g_s) of the rotating-frame load columns (L_Y, L_Z, then F_Y, F_Z per force node).

    A stationary vector (f_y, f_z) (gravity in m/s², a force in N) is seen in R as
    F_Y = f_y cos θ + f_z sin θ, F_Z = −f_y sin θ + f_z cos θ (Eqs. 4, 22, 37), i.e. the
    pair of columns has g_c = (f_y, f_z) and g_s = (f_z, −f_y): see :func:`rotating_loads`.
    ``forces`` holds (f_y, f_z) per force node, scalars or arrays over samples.
    """
    gy, gz = gravity
    gc, gs = [gy, gz], [gz, -gy]
    for fy, fz in forces:
        gc += [fy, fz]
        gs += [fz, -fy]
    gc, gs = np.broadcast_arrays(*gc), np.broadcast_arrays(*gs)
    return np.stack(gc, axis=-1).astype(float), np.stack(gs, axis=-1).astype(float)


def rotating_loads(gc, gs, cos_t, sin_t):
    """The loads' coefficients in R at angle θ: g_c cos θ + g_s sin θ (g_Y, g_Z, F_Y, F_Z, …).

    The same with θ − π/2, g_c sin θ − g_s cos θ, is the second load state r of
    docs/time-integration.md (ṗ = −Ω r, ṙ = Ω p).
    """
    return gc * cos_t + gs * sin_t
