"""Forced response to unbalance and gravity (Sec. 5, Eqs. 36-40)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg

from ..system import System
from ._sparse import sparse_matrices, use_sparse

STANDARD_GRAVITY = (-9.80665, 0.0)


def unbalance_response(system: System, speed: float) -> np.ndarray:
    """Steady unbalance response q_m (constant in R) at speed Ω (rad/s), Eq. (36).

    q_m = (K + ΩD − Ω²N)⁻¹ Ω² U.
    """
    system.require_isotropic("unbalance response (Eq. 36)")
    return np.linalg.solve(system.stiffness(speed), speed**2 * system.U)


def gravity_response(system: System, speed: float, gravity=STANDARD_GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Steady gravity response q = q_c cos Ωt + q_s sin Ωt in R, Eqs. (37)-(39); returns (q_c, q_s).

    Notes
    -----
    With the erratum of PAPER-NOTES the complex coefficient keeps the Coriolis and
    gyroscopic term:  [(K + ΩD − Ω²N − Ω²M) − jΩ(C + ΩG)] (q_c + j q_s) = Q_c + j Q_s.
    Gravity (g_y, g_z) is the stationary acceleration (m/s²), −y by default (Eq. 4).
    """
    system.require_isotropic("gravity response (Eq. 39)")
    Qc = system.gravity_load(0.0, gravity)
    Qs = system.gravity_load(0.5 * np.pi, gravity)
    A = system.stiffness(speed) - speed**2 * system.M - 1j * speed * system.damping(speed)
    if system.has_loss:
        A = A - 1j * system.K_loss
    qc = np.linalg.solve(A, Qc + 1j * Qs)
    return qc.real, qc.imag


@dataclass(frozen=True)
class NodeResponse:
    """Steady response amplitudes at user nodes, each array (speeds, nodes).

    Attributes
    ----------
    speed : (speeds,) rad/s
    nodes : 1-based node numbers of the columns
    unbalance : radius of the synchronous (1×) unbalance orbit; constant offset in R (m)
    unbalance_phase : angle of the offset in R, atan2(Z, Y) (rad)
    gravity_static_y, gravity_static_z : static sag in the stationary frame (m)
    gravity_2x : amplitude of the twice-per-revolution circle in the stationary frame (m)
    gravity_rotating_y, gravity_rotating_z : 1× amplitudes of Y and Z in R (m)
    gravity_2x_phase : angle of the 2× circle at θ = 0, arg(A − jB) of Eq. 40 (rad); the
        convention of :mod:`rotorsim.orders` (p = y + jz ≈ c₂ e^{2jθ})
    """

    speed: np.ndarray
    nodes: tuple[int, ...]
    unbalance: np.ndarray
    unbalance_phase: np.ndarray
    gravity_static_y: np.ndarray
    gravity_static_z: np.ndarray
    gravity_2x: np.ndarray
    gravity_rotating_y: np.ndarray
    gravity_rotating_z: np.ndarray
    gravity_2x_phase: np.ndarray

    def to_dataframe(self):
        """A pandas DataFrame, one row per speed (needs pandas; see :mod:`rotorsim.tables`)."""
        from ..tables import response_table, to_dataframe

        return to_dataframe(response_table(self))


def _physical(system: System, q: np.ndarray) -> np.ndarray:
    return q if system.basis is None else system.basis @ q


def _sparse_solvers(system: System):
    """Sparse-LU versions of :func:`unbalance_response` and :func:`gravity_response` (large models)."""
    S = sparse_matrices(system)

    def unbalance(speed):
        K = (S.K + speed * S.D - speed**2 * S.N).tocsc()
        return scipy.sparse.linalg.splu(K).solve(speed**2 * system.U)

    def gravity_(speed, gravity):
        Qc = system.gravity_load(0.0, gravity)
        Qs = system.gravity_load(0.5 * np.pi, gravity)
        A = S.K + speed * S.D - speed**2 * S.N - speed**2 * S.M - 1j * speed * (S.C + speed * S.G)
        if system.has_loss:
            A = A - 1j * S.K_loss
        qc = scipy.sparse.linalg.splu(A.tocsc()).solve(Qc + 1j * Qs)
        return qc.real, qc.imag

    return unbalance, gravity_


def response_sweep(system: System, speeds, nodes=None, gravity=STANDARD_GRAVITY) -> NodeResponse:
    """Unbalance (Eq. 36) and gravity (Eq. 39) response at ``speeds`` (rad/s), by node, both frames.

    Small models solve with LAPACK; from :data:`rotorsim.analysis._sparse.SPARSE_MIN_DOF`
    DOFs on, with a sparse LU of the banded FE matrices (O(n) per speed instead of
    O(n³)).  With ``gravity`` (0, 0) the gravity columns are zero and not solved for.

    Notes
    -----
    Eq. (40) and the frame transformation: a constant offset (Y, Z) in R is a 1×
    circle of radius |Y + jZ| in S; the 1× gravity response in R, with
    A = Y_c + jZ_c and B = Y_s + jZ_s, is the static sag (A + jB)/2 plus a 2×
    circle of radius |A − jB|/2 in S.
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    nodes = tuple(system.user_nodes if nodes is None else nodes)
    n_fe = system.n_fe_nodes
    idx = np.array([system.station_fe_node[k - 1] for k in nodes])
    iy, iz = 2 * idx, 2 * n_fe + 2 * idx
    out = {k: np.zeros((len(speeds), len(nodes))) for k in ("ub", "ph", "sy", "sz", "g2", "ry", "rz", "g2p")}
    if use_sparse(system):
        system.require_isotropic("unbalance response (Eq. 36)")
        unbalance, gravity_ = _sparse_solvers(system)
    else:
        unbalance, gravity_ = (
            (lambda speed: unbalance_response(system, speed)),
            (lambda speed, g: gravity_response(system, speed, g)),
        )
    weightless = not any(gravity)
    for i, speed in enumerate(speeds):
        qm = _physical(system, unbalance(speed))
        p = qm[iy] + 1j * qm[iz]
        out["ub"][i], out["ph"][i] = np.abs(p), np.angle(p)
        if weightless:  # zero load, zero response: the columns stay 0
            continue
        qc, qs = gravity_(speed, gravity)
        qc, qs = _physical(system, qc), _physical(system, qs)
        A, B = qc[iy] + 1j * qc[iz], qs[iy] + 1j * qs[iz]
        sag = 0.5 * (A + 1j * B)
        out["sy"][i], out["sz"][i] = sag.real, sag.imag
        out["g2"][i] = 0.5 * np.abs(A - 1j * B)
        out["g2p"][i] = np.angle(A - 1j * B)
        out["ry"][i] = np.abs(qc[iy] + 1j * qs[iy])
        out["rz"][i] = np.abs(qc[iz] + 1j * qs[iz])
    return NodeResponse(speeds, nodes, out["ub"], out["ph"], out["sy"], out["sz"], out["g2"], out["ry"], out["rz"], out["g2p"])
