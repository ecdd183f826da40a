"""Propagators of the augmented linear system of one step (docs/time-integration.md, §2).

The augmented state w = (x, 1, p, r), x = (q, q̇) in the integrated coordinates and
(p, r) the load states of the rotating-frame loads (gravity, external forces), obeys
w' = 𝒜(Ω(t), Ω̇(t)) w within a step.  What maps w_k to x_{k+1}:

* :meth:`Augmented.exact`: constant Ω, T = expm(𝒜 h) (exact), cached per (Ω, h);
* :meth:`Augmented.magnus_maps`: the speed changing within the step, 4th-order Magnus
  sub-steps (two Gauss points, one commutator), stacked over many steps at once;
* :class:`SpeedInterpolated`: those step maps as Chebyshev series in the speed at the
  step's start (and in the held acceleration or torque), fitted once to the requested
  tolerance, so that a step costs one matrix-vector product.

Everything is computed in balanced coordinates (q, q̇/ω_s), ω_s ≈ the highest natural
frequency, so that ‖𝒜 h‖ grows as ω_max h rather than ω_max² h.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..profiles import friction_torque
from .equations import Coordinates

#: Most Magnus sub-steps per step a fit may take; beyond it the model is too stiff for this
#: propagator at this step length and the drivers integrate the stretch with solve_ivp.
MAX_SUBSTEPS = 256

_GAUSS = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)


class TooStiff(RuntimeError):
    """The Magnus sub-steps needed for the tolerance exceed :data:`MAX_SUBSTEPS`."""


_MAGNUS_C = math.sqrt(3.0) / 12.0
_TAYLOR = [1.0 / math.factorial(k) for k in range(17)]
_PS_COEFFS = np.array([_TAYLOR[4 * k : 4 * k + 4] for k in range(4)])


def expm_taylor(X: np.ndarray) -> np.ndarray:
    """exp(X) of a matrix (N, N) or a stack (k, N, N), by scaling and squaring of the degree-16 Taylor polynomial.

    After scaling to ‖X/2^s‖₁ ≤ 1 the truncation error is below 1/17! ≈ 3e-15, as
    accurate as scipy's Padé expm here and faster for the small matrices of a step
    (matrix products only, no LU solve, and a stack in one call).  A stack is scaled by
    its largest norm.
    """
    X = np.asarray(X, dtype=float)
    N = X.shape[-1]
    norm = float(np.abs(X).sum(axis=-2).max()) if X.size else 0.0
    s = max(0, math.ceil(math.log2(norm))) if norm > 1.0 else 0
    Y = X * 0.5**s
    eye = np.broadcast_to(np.eye(N), Y.shape)
    Y2 = Y @ Y
    Y3 = Y2 @ Y
    Y4 = Y2 @ Y2
    # Paterson-Stockmeyer in Y⁴: B_k = c_k I + c_{k+1} Y + c_{k+2} Y² + c_{k+3} Y³,
    # then (((B12 + c16 Y⁴) Y⁴ + B8) Y⁴ + B4) Y⁴ + B0.
    c = _PS_COEFFS
    B = [c[k, 0] * eye + c[k, 1] * Y + c[k, 2] * Y2 + c[k, 3] * Y3 for k in range(4)]
    E = B[3] + _TAYLOR[16] * Y4
    for k in (2, 1, 0):
        E = E @ Y4
        E += B[k]
    for _ in range(s):
        E = E @ E
    return E


# -- spin within a step -----------------------------------------------------------------------
@dataclass(frozen=True)
class Ramp:
    """Kinematic drive within a step: Ω(τ) = Ω_k + a τ."""

    accel: float

    def gauss_points(self, speeds: np.ndarray, h: float, m: int):
        """(Ω, Ω̇) at the two Gauss points of each of m sub-steps: arrays (k, m, 2); end speeds; Δθ."""
        hs = h / m
        tau = (np.arange(m)[:, None] + np.array(_GAUSS)[None, :]) * hs  # (m, 2)
        om = speeds[:, None, None] + self.accel * tau[None]
        acc = np.full_like(om, self.accel)
        return om, acc, speeds + self.accel * h, speeds * h + 0.5 * self.accel * h * h

    def starts(self, speeds: np.ndarray, h: float, m: int) -> np.ndarray:
        """Speed at the start of each of m sub-steps: (k, m)."""
        return speeds[:, None] + self.accel * (h / m) * np.arange(m)[None, :]

    def span(self, lo: float, hi: float, h: float) -> tuple[float, float]:
        """The speeds a step started in [lo, hi] passes through."""
        return min(lo, lo + self.accel * h), max(hi, hi + self.accel * h)

    def advance(self, speed: float, h: float, m: int = 1) -> tuple[float, float]:
        """(Ω, Δθ) after h from Ω (exact for a ramp)."""
        return speed + self.accel * h, speed * h + 0.5 * self.accel * h * h


@dataclass(frozen=True)
class Torque:
    """Torque drive within a step: Ip Ω̇ = T − (T_0 sign Ω + c_1 Ω + c_2 Ω |Ω|), T held."""

    torque: float
    polar_inertia: float
    load_torque: float = 0.0
    load_viscous: float = 0.0
    load_quadratic: float = 0.0

    def acceleration(self, speed):
        # A load term whose coefficient is 0 is ±0 for a finite Ω: left out, the same numbers.
        net = self.torque
        if self.load_torque != 0.0:
            net = net - friction_torque(self.load_torque, speed, self.torque)
        net = net - self.load_viscous * speed
        if self.load_quadratic != 0.0:
            net = net - self.load_quadratic * speed * np.abs(speed)
        return net / self.polar_inertia

    @property
    def linear(self) -> bool:
        """True for a linear load (T_0 = c_2 = 0): the RK4 spin is then an affine map of the start speed."""
        return self.load_torque == 0.0 and self.load_quadratic == 0.0

    def _linear(self, h: float, m: int) -> _LinearSpin:
        """The affine RK4 spin of (h, m) for a linear load, kept per (h, m) (a frozen dataclass: outside its fields)."""
        cache = self.__dict__.setdefault("_affine", {})
        key = (float(h), int(m))
        hit = cache.get(key)
        if hit is None:
            if len(cache) > 32:  # e.g. the bisection of crossing_map: many lengths, each used once
                cache.clear()
            hit = cache[key] = _linear_spin(self.torque, self.polar_inertia, self.load_viscous, *key)
        return hit

    def _rk4(self, theta, speed, h):
        f = self.acceleration
        k1 = f(speed)
        k2 = f(speed + 0.5 * h * k1)
        k3 = f(speed + 0.5 * h * k2)
        k4 = f(speed + h * k3)
        w1, w2, w3 = speed + 0.5 * h * k1, speed + 0.5 * h * k2, speed + h * k3
        return theta + h / 6.0 * (speed + 2 * w1 + 2 * w2 + w3), speed + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def gauss_points(self, speeds: np.ndarray, h: float, m: int):
        """As :meth:`Ramp.gauss_points`; the spin by classical RK4 through the Gauss points of each sub-step."""
        if self.linear:
            lin = self._linear(h, m)
            speeds = np.asarray(speeds, dtype=float)
            om = lin.gauss[0] * speeds[:, None, None] + lin.gauss[1]
            return om, self.acceleration(om), lin.end[0] * speeds + lin.end[1], lin.angle[0] * speeds + lin.angle[1]
        hs = h / m
        marks = (0.0, _GAUSS[0] * hs, _GAUSS[1] * hs, hs)
        om = np.empty((speeds.size, m, 2))
        speed = np.asarray(speeds, dtype=float)
        theta = np.zeros_like(speed)
        for j in range(m):
            for g, (lo, hi) in enumerate(zip(marks[:-1], marks[1:])):
                theta, speed = self._rk4(theta, speed, hi - lo)
                if g < 2:
                    om[:, j, g] = speed
        return om, self.acceleration(om), speed, theta

    def starts(self, speeds: np.ndarray, h: float, m: int) -> np.ndarray:
        """Speed at the start of each of m sub-steps, by the same RK4 as :meth:`gauss_points`: (k, m)."""
        if self.linear:
            lin = self._linear(h, m)
            return lin.starts[0] * np.asarray(speeds, dtype=float).reshape(-1, 1) + lin.starts[1]
        hs = h / m
        marks = (0.0, _GAUSS[0] * hs, _GAUSS[1] * hs, hs)
        out = np.empty((np.size(speeds), m))
        speed = np.asarray(speeds, dtype=float).ravel()
        theta = np.zeros_like(speed)
        for j in range(m):
            out[:, j] = speed
            for lo, hi in zip(marks[:-1], marks[1:]):
                theta, speed = self._rk4(theta, speed, hi - lo)
        return out

    def span(self, lo: float, hi: float, h: float) -> tuple[float, float]:
        """The speeds a step started in [lo, hi] passes through (the spin is monotonic within a step)."""
        ends = self.starts(np.array([lo, hi]), h, 1)[:, 0]
        after = self.gauss_points(np.array([lo, hi]), h, 1)[2]
        return float(min(lo, after.min(), ends.min())), float(max(hi, after.max(), ends.max()))

    def advance(self, speed: float, h: float, m: int = 1) -> tuple[float, float]:
        """(Ω, Δθ) after h from Ω: m sub-steps of RK4 through the Gauss points (as the step maps).

        The same sub-steps as :meth:`gauss_points` on Python floats (one speed: no arrays); for a
        linear load (T_0 = c_2 = 0) as an affine map of Ω (equal to round-off).
        """
        T, Ip, T0, c1, c2 = self.torque, self.polar_inertia, self.load_torque, self.load_viscous, self.load_quadratic
        if self.linear:
            lin = self._linear(h, m)
            w = float(speed)
            return lin.end_scalar[0] * w + lin.end_scalar[1], lin.angle_scalar[0] * w + lin.angle_scalar[1]
        rest = min(max(T, -T0), T0)  # friction_torque at rest, inlined (T0 sign Ω when spinning)

        def f(u):
            return (T - (T0 if u > 0 else (-T0 if u < 0 else rest)) - c1 * u - c2 * u * abs(u)) / Ip

        hs = h / m
        marks = (0.0, _GAUSS[0] * hs, _GAUSS[1] * hs, hs)
        steps = (marks[1] - marks[0], marks[2] - marks[1], marks[3] - marks[2])
        w, th = float(speed), 0.0
        for _ in range(m):
            for d in steps:
                k1 = f(w)
                w1 = w + 0.5 * d * k1
                k2 = f(w1)
                w2 = w + 0.5 * d * k2
                k3 = f(w2)
                w3 = w + d * k3
                k4 = f(w3)
                th += d / 6.0 * (w + 2 * w1 + 2 * w2 + w3)
                w += d / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return w, th


@dataclass(frozen=True)
class _LinearSpin:
    """Pairs (coefficient of Ω_k, constant) of the spin of :meth:`Torque.gauss_points` for Ip Ω̇ = T − c_1 Ω."""

    starts: tuple[np.ndarray, np.ndarray]  # (m,): the speed at each sub-step's start
    gauss: tuple[np.ndarray, np.ndarray]  # (m, 2): at the Gauss points
    end: tuple[float, float]  # Ω after h
    angle: tuple[float, float]  # Δθ over h
    end_scalar: tuple[float, float]
    angle_scalar: tuple[float, float]


def _linear_spin(torque: float, polar_inertia: float, viscous: float, h: float, m: int) -> _LinearSpin:
    """The RK4 sub-steps of :meth:`Torque.gauss_points` for a linear load, on affine functions of Ω_k.

    With Ip Ω̇ = T − c_1 Ω every RK4 stage is affine in the start speed, so the stages are
    carried out once on pairs (coefficient of Ω_k, constant): the same arithmetic as on the
    speeds themselves up to round-off, and a step's spin is then one product and one sum.
    """

    def f(u):
        return (-viscous * u[0] / polar_inertia, (torque - viscous * u[1]) / polar_inertia)

    def plus(u, k, scale):  # u + scale k
        return (u[0] + scale * k[0], u[1] + scale * k[1])

    hs = h / m
    marks = (0.0, _GAUSS[0] * hs, _GAUSS[1] * hs, hs)
    w, th = (1.0, 0.0), (0.0, 0.0)
    starts, gauss = np.empty((2, m)), np.empty((2, m, 2))
    for j in range(m):
        starts[:, j] = w
        for g, (lo, hi) in enumerate(zip(marks[:-1], marks[1:])):
            d = hi - lo
            k1 = f(w)
            w1 = plus(w, k1, 0.5 * d)
            k2 = f(w1)
            w2 = plus(w, k2, 0.5 * d)
            k3 = f(w2)
            w3 = plus(w, k3, d)
            k4 = f(w3)
            th = tuple(th[i] + d / 6.0 * (w[i] + 2 * w1[i] + 2 * w2[i] + w3[i]) for i in range(2))
            w = tuple(w[i] + d / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(2))
            if g < 2:
                gauss[:, j, g] = w
    return _LinearSpin(
        (starts[0], starts[1]), (gauss[0], gauss[1]), w, th, (float(w[0]), float(w[1])), (float(th[0]), float(th[1]))
    )


# -- the augmented system ------------------------------------------------------------------
class Augmented:
    """𝒜 of w = (x, 1, p, r) for one :class:`Coordinates` (docs/time-integration.md, §1).

    Parameters
    ----------
    coords : Coordinates
    unbalance : float
        Factor on the unbalance loads (0 without unbalance).
    cache_size : int
        Exact transitions kept (per (Ω, h)).
    """

    def __init__(self, coords: Coordinates, unbalance: float = 1.0, cache_size: int = 64):
        c = coords
        n = c.n
        self.c, self.n, self.unbalance = c, n, float(unbalance)
        # Load columns B = M⁻¹ [L_Y, L_Z, forces' (Y, Z) columns], acceleration rows only.
        self.Br = np.column_stack([c.Mloads[:, 2], c.Mloads[:, 3], c.Mi @ c.force_P.T])
        self.mr = mr = self.Br.shape[1]
        self.size = size = 2 * n + 1 + 2 * mr
        self.width = size  # columns of a step map (rows: the 2n of x)
        # Balancing frequency: sqrt of the largest stiffness/mass row sum (≥ the highest frequency).
        self.velocity_scale = ws = math.sqrt(max(float(np.abs(c.MK).sum(axis=1).max()), 1.0))
        self.d = np.concatenate([np.ones(n), np.full(n, ws), np.ones(1 + 2 * mr)])
        q, v, one = slice(0, n), slice(n, 2 * n), 2 * n
        ip, ir = slice(2 * n + 1, 2 * n + 1 + mr), slice(2 * n + 1 + mr, size)
        ub = self.unbalance
        # 𝒜_bal(Ω, Ω̇) = A0 + Ω A1 + Ω² A2 + Ω̇ A3 (+ the change of speed-dependent bearings)
        A0, A1, A2, A3 = (np.zeros((size, size)) for _ in range(4))
        A0[q, v] = ws * np.eye(n)
        A0[v, q], A0[v, v] = c.MK / ws, c.MC
        A0[v, ip] = self.Br / ws
        A1[v, q], A1[v, v] = c.MD / ws, c.MG
        A1[ip, ir], A1[ir, ip] = -np.eye(mr), np.eye(mr)
        A2[v, q] = c.MN / ws
        A2[v, one] = ub * c.Mloads[:, 0] / ws
        A3[v, q] = c.MH / ws
        A3[v, one] = ub * c.Mloads[:, 1] / ws
        self._parts = (A0, A1, A2, A3)
        self._cache: OrderedDict = OrderedDict()
        self.cache_size = cache_size

    # -- matrices --------------------------------------------------------------------------
    def balanced(self, speed, accel) -> np.ndarray:
        """𝒜 in balanced coordinates at (Ω, Ω̇): one matrix, or a stack for arrays of speeds."""
        A0, A1, A2, A3 = self._parts
        om = np.asarray(speed, dtype=float)[..., None, None]
        acc = np.asarray(accel, dtype=float)[..., None, None]
        A = A0 + om * A1 + (om * om) * A2 + acc * A3
        if self.c.varying:
            n, ws = self.n, self.velocity_scale
            flat = A.reshape(-1, self.size, self.size)
            for k, (w, a) in enumerate(zip(np.ravel(speed) * np.ones(flat.shape[0]), np.ones(flat.shape[0]) * np.ravel(accel))):
                Kq, Cv = self.c.lower(float(w), float(a))
                flat[k, n : 2 * n, :n] = Kq / ws
                flat[k, n : 2 * n, n : 2 * n] = Cv
        return A

    def physical(self, T_bal: np.ndarray) -> np.ndarray:
        """Rows of x of a balanced transition, back in physical coordinates: (…, 2n, size)."""
        d = self.d
        return T_bal[..., : 2 * self.n, :] * (d[: 2 * self.n, None] / d[None, :])

    # -- propagators ------------------------------------------------------------------------
    def exact(self, speed: float, h: float) -> np.ndarray:
        """T = rows of x of expm(𝒜 h) at constant Ω: x_{k+1} = T (x_k, 1, p_k, r_k), exact."""
        key = (float(speed), float(h))
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        T = self.physical(expm_taylor(self.balanced(speed, 0.0) * h))
        self._cache[key] = T
        if len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return T

    def has_exact(self, speed: float, h: float) -> bool:
        """True if the exact transition of (Ω, h) is cached."""
        return (float(speed), float(h)) in self._cache

    def exact_many(self, speeds: np.ndarray, h: float) -> np.ndarray:
        """Exact constant-speed transitions at each of ``speeds`` (a stack (k, 2n, size))."""
        return self.physical(expm_taylor(self.balanced(speeds, np.zeros_like(speeds)) * h))

    def magnus_maps(self, drive, speeds: np.ndarray, h: float, m: int) -> np.ndarray:
        """Step maps of m 4th-order Magnus sub-steps from each start speed: a stack (k, 2n, size).

        Ω₄ = h_s/2 (𝒜₁ + 𝒜₂) + (√3/12) h_s² [𝒜₂, 𝒜₁] with 𝒜 at the two Gauss points of each
        sub-step (Blanes, Casas & Ros); the drive gives (Ω, Ω̇) there.
        """
        speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
        om, acc, _, _ = drive.gauss_points(speeds, h, m)
        hs = h / m
        A = self.balanced(om, acc)  # (k, m, 2, S, S)
        A1, A2 = A[:, :, 0], A[:, :, 1]
        Om = (0.5 * hs) * (A1 + A2) + (_MAGNUS_C * hs * hs) * (A2 @ A1 - A1 @ A2)
        E = expm_taylor(Om.reshape(-1, self.size, self.size)).reshape(Om.shape)
        T = E[:, 0]
        for j in range(1, m):
            T = E[:, j] @ T
        return self.physical(T)

    def substep_maps(self, drive, speeds: np.ndarray, hs: float) -> np.ndarray:
        """Balanced transitions (k, size, size) of one 4th-order Magnus step of length hs from each speed.

        Ω₄ = h/2 (𝒜₁ + 𝒜₂) + (√3/12) h² [𝒜₂, 𝒜₁] with 𝒜 at the two Gauss points (Blanes,
        Casas & Ros); exact (expm(𝒜 h)) for a constant speed.
        """
        speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
        if isinstance(drive, Ramp) and drive.accel == 0.0:
            return expm_taylor(self.balanced(speeds, np.zeros_like(speeds)) * hs)
        om, acc, _, _ = drive.gauss_points(speeds, hs, 1)
        A = self.balanced(om[:, 0], acc[:, 0])  # (k, 2, S, S)
        A1, A2 = A[:, 0], A[:, 1]
        return expm_taylor((0.5 * hs) * (A1 + A2) + (_MAGNUS_C * hs * hs) * (A2 @ A1 - A1 @ A2))

    # -- error norm -------------------------------------------------------------------------
    def error_weights(self, speed_ref: float, accel_ref: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(L, R) of the norm max |L E R| in which a step map's error E (2n × size) is measured.

        Modal coordinates of the undamped model at rest, q = Φ η, q̇ = Φ ζ (Φᵀ M Φ = I, natural
        frequencies ω_i, ω̃_i = max(ω_i, ω_low)): rows give the error as the displacement η_i and
        ζ_i/ω̃_i of each mode; columns are weighted by (ω_low/ω̃_j)², the size of a mode's
        displacement under a load relative to the lowest mode's (a mode far above the
        excitation moves only as much as its flexibility allows), and load columns are divided
        by their static response.  An error per step below rtol in this norm is below rtol of
        the displacements each state or load drives.
        """
        key = (round(float(speed_ref), 9), round(float(accel_ref), 9))
        hit = self.__dict__.get("_weights")
        if hit is not None and hit[0] == key:
            return hit[1]
        c, n = self.c, self.n
        base = self.__dict__.get("_weights_base")
        if base is None:  # what does not depend on (speed_ref, accel_ref): made once
            Ks, Ms = 0.5 * (c.K + c.K.T), 0.5 * (c.M + c.M.T)
            try:
                lam, Phi = scipy.linalg.eigh(Ks, Ms)
            except (np.linalg.LinAlgError, ValueError):
                lam, Phi = np.ones(n), np.linalg.inv(np.linalg.cholesky(Ms)).T
            w_low = c.lowest_frequency()
            w = np.maximum(np.sqrt(np.abs(lam)), w_low)
            Phi_inv = Phi.T @ Ms
            L = np.zeros((2 * n, 2 * n))
            L[:n, :n] = Phi_inv
            L[n:, n:] = Phi_inv / w[:, None]
            weight = (w_low / w) ** 2
            R0 = np.zeros((self.size, self.size))
            R0[:n, :n] = Phi * weight[None, :]
            R0[n : 2 * n, n : 2 * n] = Phi * (w * weight)[None, :]
            columns = [c.loads[:, 2], c.loads[:, 3]] + [c.force_P[j] for j in range(c.force_P.shape[0])]
            base = self.__dict__["_weights_base"] = (L, R0, Phi_inv, c.regularized_stiffness(), columns)
        L, R0, Phi_inv, Kr, columns = base
        R = R0.copy()
        u = self.unbalance * (speed_ref**2 * c.loads[:, 0] + abs(accel_ref) * c.loads[:, 1])
        # Static response of each load, in the displacement units of the rows (modal η).
        static = np.abs(Phi_inv @ np.linalg.solve(Kr, np.column_stack([u] + columns))).max(axis=0)
        static = np.where(static > 0, static, 1.0)
        loads = np.concatenate([[1.0 / static[0]], 1.0 / static[1:], 1.0 / static[1:]])
        R[2 * n :, 2 * n :] = np.diag(loads)
        self.__dict__["_weights"] = (key, (L, R))
        return L, R


def fold(T: np.ndarray, n2: int, gc: np.ndarray, gs: np.ndarray) -> np.ndarray:
    """A map acting on (x, 1, p, r) turned into one acting on (x, 1, cos θ, sin θ) for held (g_c, g_s).

    With p = g_c cos θ + g_s sin θ and r = g_c sin θ − g_s cos θ the load columns combine
    into two: cos θ (T_p g_c − T_r g_s) + sin θ (T_p g_s + T_r g_c).
    """
    mr = gc.shape[0]
    Tp, Tr = T[:, n2 + 1 : n2 + 1 + mr], T[:, n2 + 1 + mr :]
    return np.column_stack([T[:, : n2 + 1], Tp @ gc - Tr @ gs, Tp @ gs + Tr @ gc])


def weighted_max(E: np.ndarray, weights: tuple[np.ndarray, np.ndarray]) -> float:
    """max |L E R| over a map or a stack of maps (see :meth:`Augmented.error_weights`)."""
    if not E.size:
        return 0.0
    L, R = weights
    return float(np.max(np.abs(L @ E @ R)))


def kink_speeds(coords: Coordinates) -> np.ndarray:
    """Speeds (rad/s) where a speed-dependent bearing's coefficients are not continuously differentiable.

    Linear interpolation kinks at every tabulated speed; PCHIP is C¹ inside its table; held
    ends (``extrapolation = "hold"``) kink at the table's ends.  The step maps are smooth in
    the step's start speed only between these: a step whose speeds pass one is split there
    (:func:`crossing_map`) and no speed fit spans one (:meth:`SpeedInterpolated.fit`).
    """
    out: set[float] = set()
    for term in coords.varying:
        b = term.bearing
        speeds = [float(x) for x in b.speeds]
        if b.interpolation == "linear":
            out.update(speeds[1:-1])
        if b.extrapolation == "hold" or b.interpolation == "linear":
            out.update((speeds[0], speeds[-1]))
    return np.array(sorted(out))


def step_end_speed(drive, speed: float, h: float) -> float:
    """Ω at the end of a step of h from Ω (the spin the step maps' Gauss points follow)."""
    if isinstance(drive, Ramp):
        return speed + drive.accel * h
    return drive.advance(speed, h, 1)[0]


def crossed_kinks(kinks: np.ndarray, drive, speed: float, h: float) -> np.ndarray:
    """The kink speeds strictly inside the speeds a step of h from Ω passes (monotonic within a step)."""
    if not kinks.size:
        return kinks
    end = step_end_speed(drive, speed, h)
    lo, hi = min(speed, end), max(speed, end)
    tol = 1e-12 * max(1.0, abs(hi))
    return kinks[(kinks > lo + tol) & (kinks < hi - tol)]


def direct_map(aug: Augmented, drive, speed: float, h: float, rtol: float, substeps: int = 1, speed_ref=None):
    """Balanced transition (size × size) of one step of h from Ω: Magnus sub-steps doubled until
    two successive results differ by less than ½ rtol (the norm of :meth:`Augmented.error_weights`).

    Returns (T, sub-steps used).  Exact (one exponential) at a constant speed.
    """
    if isinstance(drive, Ramp) and drive.accel == 0.0:
        return aug.substep_maps(drive, np.array([speed]), h)[0], 1
    if speed_ref is None:
        speed_ref = abs(speed) + abs(drive.accel if isinstance(drive, Ramp) else 0.0) * h
    weights = aug.error_weights(speed_ref, drive.accel if isinstance(drive, Ramp) else 0.0)

    def full(mm):
        starts = drive.starts(np.array([speed]), h, mm)[0]
        E = aug.substep_maps(drive, starts, h / mm)
        T = E[0]
        for j in range(1, mm):
            T = E[j] @ T
        return T

    m = max(1, int(substeps))
    T = full(m)
    while True:
        if 2 * m > MAX_SUBSTEPS:
            raise TooStiff(f"more than {MAX_SUBSTEPS} Magnus sub-steps per {h:g} s step for rtol {rtol:g}")
        T2 = full(2 * m)
        if weighted_max(aug.physical(T - T2), weights) <= 0.5 * rtol:
            return T2, 2 * m
        T, m = T2, 2 * m


def crossing_map(aug: Augmented, drive, speed: float, h: float, rtol: float, kinks: np.ndarray, substeps: int = 1):
    """Balanced transition of a step whose speeds pass kink speeds: the product of the
    :func:`direct_map` of each piece between them (the coefficients are smooth on each).

    The time a piece ends is where the step's spin reaches the kink: exact for a ramp, by
    bisection on the drive's own spin for a torque drive.
    """
    crossed = crossed_kinks(kinks, drive, speed, h)
    if speed > step_end_speed(drive, speed, h):
        crossed = crossed[::-1]
    T, t, w = np.eye(aug.size), 0.0, float(speed)
    for kink in crossed:
        if isinstance(drive, Ramp):
            tau = (kink - w) / drive.accel
        else:
            lo, hi = 0.0, h - t
            up = kink > w
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if (drive.advance(w, mid, 1)[0] < kink) == up:
                    lo = mid
                else:
                    hi = mid
            tau = 0.5 * (lo + hi)
        if tau > 0.0:
            T = direct_map(aug, drive, w, tau, rtol, substeps)[0] @ T
        t, w = t + tau, float(kink)
    if h - t > 0.0:
        T = direct_map(aug, drive, w, h - t, rtol, substeps)[0] @ T
    return T


# -- step maps interpolated in speed ----------------------------------------------------------
class SpeedInterpolated:
    """Step maps T(Ω_k) of one (h, drive) as a Chebyshev series on a speed interval.

    x_{k+1} = Σ_i T_i(s) (C_i w_k),  s = (Ω_k − mid)/rad,  with the coefficients C_i
    stacked into one matrix B, so that a step is two small products.  The fit meets the
    requested tolerance per step (docs/time-integration.md, §2):

    * the step is m Magnus sub-steps; m is doubled until m times the step-doubling
      estimate of one sub-step's error is below ½ rtol;
    * for m > 1 the sub-step map E(Ω) is itself a Chebyshev series (p + 1 exponentials),
      and T at the p + 1 speeds of the fit is the product of m interpolated sub-step maps,
      so that a fit costs 2(p + 1) + 6 exponentials whatever m;
    * the interval is halved (around the speed being stepped from) until the last two
      Chebyshev coefficients of E (times m) and of T are below ¼ rtol.

    Parameters
    ----------
    aug : Augmented
    drive : Ramp or Torque
    h : float
        Step (s).
    rtol : float
    degree : int
        Chebyshev degree p.
    substeps : int
        First guess of the Magnus sub-steps (m is kept across refits).
    """

    def __init__(self, aug: Augmented, drive, h: float, rtol: float, degree: int = 16, substeps: int = 1):
        self.aug, self.drive, self.h, self.rtol = aug, drive, float(h), float(rtol)
        self.degree = int(degree)
        self.first_substeps = self.substeps = max(1, int(substeps))
        self.kinks = kink_speeds(aug.c)
        self.terms = 0
        self.half_open = False
        self.fits = 0
        self.exponentials = 0
        self.lo = self.hi = None
        p = self.degree
        j = np.arange(p + 1)
        self._x = np.cos(np.pi * (j + 0.5) / (p + 1))  # Chebyshev points of the first kind
        self._dct = (2.0 / (p + 1)) * np.cos(np.outer(np.arange(p + 1), np.pi * (j + 0.5) / (p + 1)))
        self._dct[0] *= 0.5
        self._orders = np.arange(p + 1, dtype=float)

    def contains(self, speed: float) -> bool:
        if self.lo is None:
            return False
        return self.lo <= speed < self.hi if self.half_open else self.lo <= speed <= self.hi

    def crosses(self, speed: float) -> bool:
        """True if a step from Ω passes a kink speed of the bearings: no fit holds it (take :func:`crossing_map`)."""
        return bool(self.kinks.size) and bool(crossed_kinks(self.kinks, self.drive, speed, self.h).size)

    def _kink_free(self, lo: float, hi: float, at: float) -> tuple[float, float]:
        """The part of [lo, hi] around ``at`` whose steps pass no kink speed.

        A step from Ω passes the speeds between Ω and its end speed; the start speeds to avoid
        around a kink κ are those within the largest speed change of a step over [lo, hi].
        """
        if not self.kinks.size:
            return lo, hi
        elo, ehi = self.drive.span(lo, hi, self.h)
        up, down = max(ehi - hi, 0.0), max(lo - elo, 0.0)  # largest rise and fall of the speed in a step
        for kink in self.kinks:
            if kink - up < at < kink + down:
                raise ValueError(f"a step from {at} rad/s passes the kink speed {kink} rad/s: use crossing_map")
            if at <= kink - up:
                hi = min(hi, kink - up)
            else:
                lo = max(lo, kink + down)
        return lo, hi

    def fit_cell(self, speed: float, width: float) -> None:
        """Fit on the cell [i w, (i + 1) w) holding the speed, or its dyadic part holding it.

        The interval and the sub-steps depend only on the speed (not on earlier fits), so a
        step restored from a saved state repeats bit for bit (the FMU's state restore).
        """
        i = math.floor(speed / width)
        self.substeps = self.first_substeps
        self.half_open = True
        self.fit(i * width, (i + 1) * width, at=speed)

    def _weights_on(self, lo: float, hi: float, speeds) -> np.ndarray:
        mid, rad = 0.5 * (lo + hi), 0.5 * (hi - lo)
        s = np.clip((np.asarray(speeds, dtype=float) - mid) / rad, -1.0, 1.0)
        return np.cos(np.multiply.outer(np.arccos(s), self._orders))

    def _substeps(self, speeds, hs):
        self.exponentials += np.size(speeds)
        return self.aug.substep_maps(self.drive, speeds, hs)

    def fit(self, lo: float, hi: float, at: float | None = None) -> None:
        """Fit on [lo, hi] (rad/s), shrinking it around ``at`` (default: lo) until the tolerance is met."""
        aug, drive, h, tol = self.aug, self.drive, self.h, self.rtol
        lo, hi = float(min(lo, hi)), float(max(lo, hi))
        at = lo if at is None else float(at)
        lo, hi = self._kink_free(lo, hi, at)
        if hi - lo < 1e-9 * max(1.0, abs(lo)):
            lo, hi = lo - 1e-6 * max(1.0, abs(lo)), hi + 1e-6 * max(1.0, abs(hi))
        accel_ref = drive.accel if isinstance(drive, Ramp) else 0.0
        exact = isinstance(drive, Ramp) and drive.accel == 0.0
        phys = aug.physical
        m = self.substeps
        while True:
            weights = aug.error_weights(max(abs(lo), abs(hi)), accel_ref)
            norm = lambda E, weights=weights: weighted_max(phys(E), weights)  # noqa: E731
            mid, rad = 0.5 * (lo + hi), 0.5 * (hi - lo)
            speeds = mid + rad * self._x

            def shrink():
                nonlocal lo, hi
                if at - lo < 0.5 * (hi - lo):
                    hi = lo + 0.5 * (hi - lo)
                else:
                    lo = hi - 0.5 * (hi - lo)

            if exact:
                T = self._substeps(speeds, h)
            else:
                hs = h / m
                elo, ehi = drive.span(lo, hi, h)
                ends = np.array([elo, ehi])
                whole = self._substeps(ends, hs)
                halves = self._substeps(drive.starts(ends, hs, 2).ravel(), 0.5 * hs).reshape(2, 2, aug.size, aug.size)
                if m * norm(whole - halves[:, 1] @ halves[:, 0]) > 0.5 * tol:
                    if 2 * m > MAX_SUBSTEPS:
                        raise TooStiff(f"more than {MAX_SUBSTEPS} Magnus sub-steps per {h:g} s step for rtol {tol:g}")
                    m *= 2
                    continue
                if m == 1:
                    T = self._substeps(speeds, h)
                else:
                    nodes = 0.5 * (elo + ehi) + 0.5 * (ehi - elo) * self._x
                    CE = np.tensordot(self._dct, self._substeps(nodes, hs), axes=(1, 0))
                    if m * (norm(CE[-1]) + norm(CE[-2])) > 0.25 * tol and rad > 1e-3 * max(1.0, abs(mid)):
                        shrink()
                        continue
                    starts = drive.starts(speeds, h, m)  # (p + 1, m)
                    W = self._weights_on(elo, ehi, starts.ravel())
                    E = (W @ CE.reshape(self.degree + 1, -1)).reshape(self.degree + 1, m, aug.size, aug.size)
                    T = E[:, 0]
                    for j in range(1, m):
                        T = E[:, j] @ T
            C = np.tensordot(self._dct, phys(T), axes=(1, 0))  # (p + 1, 2n, size)
            tail = weighted_max(C[-1], weights) + weighted_max(C[-2], weights)
            if tail > 0.25 * tol and rad > 1e-3 * max(1.0, abs(mid)):
                shrink()
                continue
            break
        # Keep the terms that matter: drop trailing coefficients while what is dropped stays below ¼ rtol.
        sizes = np.array([weighted_max(Ci, weights) for Ci in C])
        dropped = np.cumsum(sizes[::-1])[::-1]  # dropped[i] = Σ_{j ≥ i} |C_j|
        keep = max(2, int(np.argmax(dropped <= 0.25 * tol)) if np.any(dropped <= 0.25 * tol) else C.shape[0])
        self.terms = keep
        self._kept = self._orders[:keep].copy()
        self.substeps = m
        self.lo, self.hi, self.mid, self.rad = lo, hi, mid, rad
        self.C = C[:keep]
        self.B = self.C.reshape(-1, C.shape[-1])  # (terms 2n, size)
        self.fits += 1

    def weights(self, speeds) -> np.ndarray:
        """Chebyshev values T_i(s) at the speeds: (terms,) for a scalar, (k, terms) for an array."""
        s = np.clip((np.asarray(speeds, dtype=float) - self.mid) / self.rad, -1.0, 1.0)
        return np.cos(np.multiply.outer(np.arccos(s), self._orders[: self.terms]))

    def step(self, w: np.ndarray, speed: float) -> np.ndarray:
        """x_{k+1} from the augmented w_k = (x_k, 1, p_k, r_k) at the step's start speed."""
        return self.weights(speed) @ (self.B @ w).reshape(self.terms, -1)

    def step_folded(self, B: np.ndarray, v: np.ndarray, speed: float) -> np.ndarray:
        """x_{k+1} from v = (x_k, 1, cos θ_k, sin θ_k) with B = :func:`fold` (self.B, g_c, g_s)."""
        s = (speed - self.mid) / self.rad
        t = np.cos(self._kept * math.acos(-1.0 if s < -1.0 else (1.0 if s > 1.0 else s)))
        return t.dot(B.dot(v).reshape(self.terms, -1))  # ndarray.dot: less dispatch than @ on arrays this small

    def run(self, x: np.ndarray, speeds: np.ndarray, loads: np.ndarray, chunk: int = 256) -> np.ndarray:
        """States after each of k steps from x: rows x_1 .. x_k (k, 2n).

        ``speeds`` (k,) at each step's start (inside the interval), ``loads`` (k, 1 + 2 mr)
        the (1, p, r) at each step's start.  The step maps of a chunk of steps are formed at
        once (one matrix product), so that each step is then one product with a 2n × 2n map.
        """
        n2 = 2 * self.aug.n
        C = self.C.reshape(self.terms, -1)
        out = np.empty((len(speeds), n2))
        for a in range(0, len(speeds), chunk):
            b = min(len(speeds), a + chunk)
            T = (self.weights(speeds[a:b]) @ C).reshape(b - a, n2, -1)  # (k, 2n, size)
            base = np.einsum("kij,kj->ki", T[:, :, n2:], loads[a:b])
            Tx = T[:, :, :n2]
            for k in range(b - a):
                x = Tx[k] @ x
                x += base[k]
                out[a + k] = x
        return out
