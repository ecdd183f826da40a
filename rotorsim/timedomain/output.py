"""From integrated states to what a run records (docs/time-integration.md, §3): one place.

Per DOF pair the rotating-frame (Y, Z) is the complex number Y + jZ; the stationary frame
is the same point turned by θ: y + jz = e^{jθ}(Y + jZ) (Eqs. 4, 37), the slopes
(Γ, B) alike.  A bearing's stationary velocity is e^{jθ}[(Ẏ + jŻ) + jΩ(Y + jZ)]
(q̇_s = R(θ)(q̇ + ΩJq)), and its force on the shaft f = −K_s q_s − C_s q̇_s, written for a
real 2 × 2 K_s as f_y + j f_z = −(a p + b p̄) with a = ((k_yy + k_zz) + j(k_zy − k_yz))/2 and
b = ((k_yy − k_zz) + j(k_zy + k_yz))/2.  Reduced models add the static correction of the
truncated modes, F_res c(t), to the displacements (not to the velocities).
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from ..elements.bearing import is_speed_dependent, stationary_coefficients
from .equations import Coordinates, rotating_loads, stationary_loads


def complex_coefficients(K: np.ndarray) -> tuple[complex, complex]:
    """(a, b) of a real 2 × 2 matrix acting on p = y + jz: K(y, z) = a p + b p̄."""
    a = 0.5 * complex(K[0, 0] + K[1, 1], K[1, 0] - K[0, 1])
    b = 0.5 * complex(K[0, 0] - K[1, 1], K[1, 0] + K[0, 1])
    return a, b


def bearing_coefficients(bearings, speed) -> np.ndarray:
    """(a_K, b_K, a_C, b_C) of each bearing at speed Ω: complex (4, nb), or (k, 4, nb) for k speeds."""

    def at(omega):
        omega = None if omega is None else float(omega)
        out = np.empty((4, len(bearings)), dtype=complex)
        for j, b in enumerate(bearings):
            K, C = stationary_coefficients(b, omega)
            out[0:2, j] = complex_coefficients(K)
            out[2:4, j] = complex_coefficients(C)
        return out

    if speed is None or np.ndim(speed) == 0:
        return at(speed)
    return np.array([at(w) for w in np.ravel(speed)]).reshape(np.shape(speed) + (4, len(bearings)))


def load_coefficients(speed, accel, theta, unbalance: float, gravity, forces) -> np.ndarray:
    """c(t) of the static correction: (uΩ², uΩ̇, g_Y, g_Z, F_Y, F_Z, …) per sample, (k, 4 + 2f).

    ``forces`` is a list of stationary (f_y, f_z) (scalars or arrays over the samples).
    """
    speed, accel, theta = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (speed, accel, theta))
    gc, gs = stationary_loads(gravity, forces)
    p = rotating_loads(gc, gs, np.cos(theta)[:, None], np.sin(theta)[:, None])
    return np.column_stack([unbalance * speed**2, unbalance * accel, p])


class OutputMap:
    """States -> node motion in both frames and bearing forces, for one :class:`Coordinates`.

    Parameters
    ----------
    coords : Coordinates
    nodes : sequence of int
        1-based user nodes to report.
    slopes : bool
        Also report Γ, B (the recorder does, the FMU does not).
    """

    def __init__(self, coords: Coordinates, nodes, *, slopes: bool = True):
        s = coords.system
        self.coords, self.nodes, self.slopes = coords, tuple(nodes), slopes
        idx = np.array([s.station_fe_node[k - 1] for k in self.nodes], dtype=int)
        h = s.half
        iy, ig, iz, ib = 2 * idx, 2 * idx + 1, h + 2 * idx, h + 2 * idx + 1
        nb = len(s.bearings)  # the pedestals' supports follow the bearings in bearing_dofs
        by = np.array([d[0] for d in s.bearing_dofs[:nb]], dtype=int)
        bz = np.array([d[1] for d in s.bearing_dofs[:nb]], dtype=int)
        # A bearing on a pedestal acts on the relative motion q_shaft − q_p: subtract the pedestal's row.
        peds = s.bearing_pedestal_dofs or (None,) * nb
        on = np.array([p is not None for p in peds], dtype=float)[:, None]
        py = np.array([p[0] if p is not None else 0 for p in peds], dtype=int)
        pz = np.array([p[1] if p is not None else 0 for p in peds], dtype=int)
        self.ns, self.nb = len(idx), nb
        P = coords.basis

        def rows(A, nodes, b, p):  # node rows, then the bearings' (relative) rows, of A (n_full, ...)
            return np.concatenate([A[nodes], A[b] - on * A[p]]) if nb else A[nodes]

        nodes_re = np.concatenate([iy, ig]) if slopes else iy
        nodes_im = np.concatenate([iz, ib]) if slopes else iz
        A = np.eye(coords.n) if P is None else P
        # Complex rows: (Y + jZ) of the nodes, (Γ + jB) of the nodes, (Y + jZ) of the bearings.
        self.Aq = (rows(A, nodes_re, by, py) + 1j * rows(A, nodes_im, bz, pz)).T.copy()  # (n, r): states @ Aq
        self.Av = ((A[by] - on * A[py]) + 1j * (A[bz] - on * A[pz])).T.copy()
        R = coords.residual
        self.Ar = None if R is None else (rows(R, nodes_re, by, py) + 1j * rows(R, nodes_im, bz, pz)).T.copy()  # (n_coef, r)
        self.bearings = s.bearings
        self.varying = any(is_speed_dependent(b) for b in s.bearings)
        # At the assembly's bearing speed (only constant bearings use these; tabulated ones are taken at Ω).
        self.coef = bearing_coefficients(s.bearings, s.bearing_speed) if self.bearings else np.zeros((4, 0), dtype=complex)
        #: True if every bearing's coefficients commute with rotations (b_K = b_C = 0 at every speed).
        self.isotropic = all(b.is_isotropic for b in s.bearings) and not np.any(self.coef[[1, 3]])

    def _split(self, p):
        ns = self.ns
        if self.slopes:
            return p[..., :ns], p[..., ns : 2 * ns], p[..., 2 * ns :]
        return p[..., :ns], None, p[..., ns:]

    def record(self, X: np.ndarray, speed, accel, theta, coefficients: np.ndarray | None) -> dict:
        """Every sample of a block: X (k, 2n) states, (k,) kinematics, (k, n_coef) load coefficients.

        Returns complex arrays (k, nodes) ``rotating``/``stationary`` translations and slopes
        and real (k, bearings) ``fy``, ``fz``.
        """
        n = self.coords.n
        speed, theta = np.asarray(speed, dtype=float), np.asarray(theta, dtype=float)
        p = X[:, :n] @ self.Aq
        if self.Ar is not None and coefficients is not None:
            p = p + coefficients @ self.Ar
        e = np.exp(1j * theta)[:, None]
        pv = X[:, n : 2 * n] @ self.Av
        trans, tilt, pb = self._split(p)
        coef = bearing_coefficients(self.bearings, speed) if self.varying else self.coef[None]
        fy, fz = self._forces(pb, pv, speed[:, None], e, coef[:, 0], coef[:, 1], coef[:, 2], coef[:, 3])
        out = {"rotating": trans, "stationary": trans * e, "fy": fy, "fz": fz}
        if tilt is not None:
            out["rotating_tilt"], out["stationary_tilt"] = tilt, tilt * e
        return out

    def sample(self, x: np.ndarray, speed: float, accel: float, theta: float, coefficients) -> tuple:
        """One sample, stationary translations and bearing forces only: (y, z, f_y, f_z)."""
        n = self.coords.n
        p = x[:n] @ self.Aq
        if self.Ar is not None:
            p = p + coefficients @ self.Ar
        e = cmath.exp(1j * theta)
        trans, _, pb = self._split(p)
        pv = x[n : 2 * n] @ self.Av
        coef = bearing_coefficients(self.bearings, speed) if self.varying else self.coef
        fy, fz = self._forces(pb, pv, speed, e, coef[0], coef[1], coef[2], coef[3])
        s = trans * e
        return s.real, s.imag, fy, fz

    def folded(self, unbalance: float, gc: np.ndarray, gs: np.ndarray) -> np.ndarray:
        """One complex matrix giving (Y + jZ of the nodes, of the bearings; Ẏ + jŻ of the bearings) from
        v = (x, Ω², Ω̇, cos θ, sin θ) for held loads (g_c, g_s): the same rows as :meth:`record`
        (static correction with c = (uΩ², uΩ̇, g_c cos θ + g_s sin θ)), for :meth:`sample_folded`."""
        n = self.coords.n
        r_p, r_v = self.Aq.shape[1], self.Av.shape[1]
        O = np.zeros((r_p + r_v, 2 * n + 4), dtype=complex)
        O[:r_p, :n] = self.Aq.T
        O[r_p:, n : 2 * n] = self.Av.T
        if self.Ar is not None:
            O[:r_p, 2 * n] = unbalance * self.Ar[0]
            O[:r_p, 2 * n + 1] = unbalance * self.Ar[1]
            O[:r_p, 2 * n + 2] = gc @ self.Ar[2:]
            O[:r_p, 2 * n + 3] = gs @ self.Ar[2:]
        return O

    def sample_folded(self, O: np.ndarray, v: np.ndarray, speed: float, theta: float) -> tuple:
        """:meth:`sample` from the folded matrix of :meth:`folded`: (y, z, f_y, f_z)."""
        u = O @ v
        r_p = self.Aq.shape[1]
        trans, _, pb = self._split(u[:r_p])
        e = cmath.exp(1j * theta)
        coef = bearing_coefficients(self.bearings, speed) if self.varying else self.coef
        if self.isotropic:  # b_K = b_C = 0: f = −(a_K q_s + a_C v_s), q_s = p e, v_s = (ṗ + jΩp) e
            aC = coef[2]
            f = -((coef[0] + (1j * speed) * aC) * pb + aC * u[r_p:]) * e
            fy, fz = f.real, f.imag
        else:
            fy, fz = self._forces(pb, u[r_p:], speed, e, coef[0], coef[1], coef[2], coef[3])
        s = trans * e
        return s.real, s.imag, fy, fz

    def stacked(self, O: np.ndarray) -> np.ndarray | None:
        """The folded matrix of :meth:`folded` as one real stack (4 outputs, N), or None for speed-dependent bearings.

        With e = cos θ + j sin θ the rotation and the bearing forces of :meth:`sample_folded`
        are real-linear in v: the outputs (y, z of the nodes, f_y, f_z of the bearings) are
        Σ_k κ_k (S_k v), κ = (cos θ, sin θ, Ω cos θ, Ω sin θ), rows k of the stack.  For a
        complex row X acting on v, X e = cos θ X + sin θ (jX); the force
        f = −(a_K q_s + b_K q̄_s + a_C v_s + b_C v̄_s) with q_s = P e, v_s = (V + jΩ P) e
        (P, V the bearings' displacement and velocity rows) gives the four parts
        L_K(P) + L_C(V), L_K(jP) + L_C(jV), L_C(jP), L_C(−P), L(X) = −(a X + b X̄).
        The same sums as :meth:`sample_folded` in another order (equal to round-off), in two
        products (:meth:`sample_stacked`).
        """
        if self.varying:
            return None
        ns, r_p = self.ns, self.Aq.shape[1]
        t, P, V = O[:ns], O[ns:r_p], O[r_p:]
        aK, bK, aC, bC = (self.coef[i][:, None] for i in range(4))

        def LK(X):
            return -(aK * X + bK * X.conj())

        def LC(X):
            return -(aC * X + bC * X.conj())

        zero_t = np.zeros_like(t)
        parts = [
            (t, LK(P) + LC(V)),
            (1j * t, LK(1j * P) + LC(1j * V)),
            (zero_t, LC(1j * P)),
            (zero_t, LC(-P)),
        ]
        S = np.stack([np.concatenate([tt.real, tt.imag, f.real, f.imag]) for tt, f in parts])  # (4, 2 ns + 2 nb, N)
        return np.ascontiguousarray(S.reshape(-1, O.shape[1]))

    def sample_stacked(self, S: np.ndarray, v: np.ndarray, speed: float, theta: float, kappa: np.ndarray) -> np.ndarray:
        """:meth:`sample_folded` from :meth:`stacked`: (y, z, f_y, f_z) concatenated, one array.

        ``kappa`` is a work array of 4 (filled here with (cos θ, sin θ, Ω cos θ, Ω sin θ)).
        """
        c, s = math.cos(theta), math.sin(theta)
        kappa[0], kappa[1], kappa[2], kappa[3] = c, s, speed * c, speed * s
        return kappa.dot(S.dot(v).reshape(4, -1))  # ndarray.dot: less dispatch than @ on arrays this small

    @staticmethod
    def _forces(pb, pv, speed, e, aK, bK, aC, bC):
        """Bearing forces on the shaft in S (N): f_y + j f_z = −(a_K q_s + b_K q̄_s + a_C v_s + b_C v̄_s)."""
        qs = pb * e
        vs = (pv + 1j * speed * pb) * e
        f = -(aK * qs + bK * qs.conj() + aC * vs + bC * vs.conj())
        return f.real, f.imag
