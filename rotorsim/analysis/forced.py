"""Forced response to unbalance and gravity (Sec. 5, Eqs. 36-40), by the rotor's formulation.

Rotating-frame LTI (isotropic bearings): Eqs. (36) and (39).  Stationary-frame LTI
(axisymmetric rotor on anisotropic bearings): :mod:`rotorsim.analysis.stationary`, an
elliptical 1× orbit and a static sag.  Floquet (asymmetric rotor on anisotropic bearings):
harmonic balance, :mod:`rotorsim.analysis.harmonic`, with the 1×, 2×, 3× … content.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg

from ..system import System
from ._sparse import sparse_matrices, use_sparse

STANDARD_GRAVITY = (-9.80665, 0.0)


def unbalance_response(system: System, speed: float) -> np.ndarray:
    """Steady unbalance response q_m (constant in R) at speed Ω (rad/s), Eq. (36).

    q_m = (K + ΩD − Ω²N)⁻¹ Ω² U.
    """
    system = system.at_speed(speed)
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
    system = system.at_speed(speed)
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
    gravity_2x_phase : angle of the 2× circle at θ = 0, arg(A − jB) of Eq. 40, the phase of the +2 order (rad); the
        convention of :mod:`rotorsim.orders` (p = y + jz ≈ c₂ e^{2jθ})
    unbalance_orders, gravity_orders : dict {order: complex (speeds, nodes)}
        Stationary-frame content: y + jz = Σ a e^{j·order·Ωt} (m), order < 0 backward whirl.
        Unbalance gives orders ±1, ±3 …, gravity 0 (the sag), ±2, ±4 …; an isotropic
        rotor-bearing system only +1, and 0 and +2.
    method : str
        Formulation (rotating-frame LTI, stationary-frame LTI, harmonic balance).
    convergence : float or None
        Harmonic balance: largest relative change of a displacement on the last harmonics added.
    harmonics : int or None
        Harmonic balance: the largest |h| of the rotating-frame harmonics kept.

    With an elliptical 1× orbit (anisotropic bearings) ``unbalance`` is its semi-major
    axis |a_1| + |a_−1| and ``gravity_2x`` that of the 2× orbit.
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
    unbalance_orders: dict = field(default_factory=dict)
    gravity_orders: dict = field(default_factory=dict)
    method: str = "rotating-frame LTI"
    convergence: float | None = None
    harmonics: int | None = None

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
    """Unbalance and gravity steady response at ``speeds`` (rad/s), by node, both frames.

    Rotating-frame LTI: Eqs. (36) and (39); small models solve with LAPACK, from
    :data:`rotorsim.analysis._sparse.SPARSE_MIN_DOF` DOFs on with a sparse LU of the banded
    FE matrices.  Stationary-frame LTI and Floquet rotors: see the module notes.  With
    ``gravity`` (0, 0) the gravity columns are zero and not solved for.

    Notes
    -----
    Eq. (40) and the frame transformation: a constant offset (Y, Z) in R is a 1×
    circle of radius |Y + jZ| in S; the 1× gravity response in R, with
    A = Y_c + jZ_c and B = Y_s + jZ_s, is the static sag (A + jB)/2 plus a 2×
    circle of radius |A − jB|/2 in S.  In general a rotating-frame harmonic h is a
    stationary circle of order h + 1 (:class:`rotorsim.analysis.harmonic.HarmonicResponse`).
    """
    from . import harmonic as _harmonic
    from . import stationary as _stationary
    from .method import FLOQUET, ROTATING_LTI, STATIONARY_LTI, formulation

    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    nodes = tuple(system.user_nodes if nodes is None else nodes)
    idx = np.array([system.station_fe_node[k - 1] for k in nodes])
    iy, iz = 2 * idx, system.half + 2 * idx
    weightless = not any(gravity)
    kind = formulation(system.at_speed(speeds[0])) if speeds.size else formulation(system)
    unb_orders: dict[int, np.ndarray] = {}
    grav_orders: dict[int, np.ndarray] = {}
    conv, harm = [], []

    def put(store, i, orders):
        for k, a in orders.items():
            store.setdefault(k, np.zeros((len(speeds), len(nodes)), dtype=complex))[i] = a

    if kind == ROTATING_LTI:
        if use_sparse(system):
            system.require_isotropic("unbalance response (Eq. 36)")
            unbalance, gravity_ = _sparse_solvers(system)
        else:
            unbalance, gravity_ = (
                (lambda speed: unbalance_response(system, speed)),
                (lambda speed, g: gravity_response(system, speed, g)),
            )
    for i, speed in enumerate(speeds):
        if kind == ROTATING_LTI:
            if system.bearing_speed is not None and use_sparse(system):
                unbalance, gravity_ = _sparse_solvers(system.at_speed(speed))
            qm = _physical(system, unbalance(speed))
            put(unb_orders, i, {1: qm[iy] + 1j * qm[iz]})
            if not weightless:
                qc, qs = gravity_(speed, gravity)
                qc, qs = _physical(system, qc), _physical(system, qs)
                A, B = qc[iy] + 1j * qc[iz], qs[iy] + 1j * qs[iz]
                put(grav_orders, i, {0: 0.5 * (A + 1j * B), 2: 0.5 * (A - 1j * B)})
        elif kind == STATIONARY_LTI:
            Q = _stationary.unbalance_response(system, speed)
            orders = _stationary.orders_from_stationary(Q, system.half, 1)
            put(unb_orders, i, {k: a[idx * 2] for k, a in orders.items()})
            if not weightless:
                sag = _stationary.gravity_sag(system, speed, gravity)
                put(grav_orders, i, {0: (sag[: system.half] + 1j * sag[system.half :])[idx * 2]})
        else:
            u, g = _harmonic.harmonic_response(system, speed, gravity=None if weightless else gravity)
            if u is not None:
                put(unb_orders, i, u.stationary_orders(iy, iz))
                conv.append(u.convergence)
                harm.append(u.truncation)
            else:
                put(unb_orders, i, {1: np.zeros(len(nodes), dtype=complex)})
            if g is not None:
                put(grav_orders, i, g.stationary_orders(iy, iz))
                conv.append(g.convergence)
                harm.append(g.truncation)
    zero = np.zeros((len(speeds), len(nodes)), dtype=complex)
    a1, am1 = unb_orders.get(1, zero), unb_orders.get(-1, zero)
    a0, a2, am2 = grav_orders.get(0, zero), grav_orders.get(2, zero), grav_orders.get(-2, zero)
    method = kind if kind != FLOQUET else "harmonic balance (Floquet rotor: asymmetric, anisotropic bearings)"
    return NodeResponse(
        speeds,
        nodes,
        np.abs(a1) + np.abs(am1),
        np.angle(a1),
        a0.real,
        a0.imag,
        np.abs(a2) + np.abs(am2),
        np.abs(a2 + np.conj(a0)),
        np.abs(a2 - np.conj(a0)),
        np.angle(a2),
        unb_orders,
        grav_orders if not weightless else {},
        method,
        float(max(conv)) if conv else None,
        int(max(harm)) if harm else None,
    )
