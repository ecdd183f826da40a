"""Whirl speeds, log decrements and mode shapes (Eqs. 26-30) and Campbell diagrams."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from ..system import System


@dataclass(frozen=True)
class Modes:
    """Damped modes at one spin speed, in rotating coordinates (Eq. 28).

    Attributes
    ----------
    speed : float
        Spin speed Ω (rad/s).
    eigenvalues : ndarray, complex (m,)
        λ_r = δ_r + jω_r with ω_r > 0, ascending in ω_r.
    shapes : ndarray, complex (n, m)
        Mode shapes q_o (unit norm), columns matching ``eigenvalues``.
    forward_relative : ndarray, float (m,)
        Share of each mode's translational motion that whirls forward relative to
        the rotating frame; that part appears at Ω + ω_r in the stationary frame,
        the rest at Ω − ω_r (Eq. 29).
    """

    speed: float
    eigenvalues: np.ndarray
    shapes: np.ndarray
    forward_relative: np.ndarray

    @property
    def whirl_speeds(self) -> np.ndarray:
        """Rotating-frame whirl speeds ω_r (rad/s), ascending."""
        return self.eigenvalues.imag

    @property
    def log_decrements(self) -> np.ndarray:
        """Logarithmic decrements −2πδ_r/ω_r in the rotating frame (Table 4)."""
        return -2.0 * np.pi * self.eigenvalues.real / self.eigenvalues.imag

    def stationary(self) -> StationaryModes:
        """The modes seen from the stationary frame: the dominant of Ω ± ω_r (Eq. 29)."""
        w = self.whirl_speeds
        fwd_rel = self.forward_relative >= 0.5
        # Forward relative whirl at ω_r appears at Ω + ω_r, backward relative at Ω − ω_r.
        freq = np.where(fwd_rel, self.speed + w, self.speed - w)
        order = np.argsort(np.abs(freq), kind="stable")
        sigma = self.eigenvalues.real[order]
        f = freq[order]
        with np.errstate(divide="ignore", invalid="ignore"):
            logdec = np.where(np.abs(f) > 0, -2.0 * np.pi * sigma / np.abs(f), np.inf)
        return StationaryModes(self.speed, np.abs(f), f >= 0, logdec, order)


@dataclass(frozen=True)
class StationaryModes:
    """Whirl speeds seen from the stationary frame (Eq. 29).

    ``whirl_speeds`` (rad/s, ascending, positive), ``forward`` (True where the
    whirl follows the spin), ``log_decrements`` (−2πδ/|ω_s|), ``index`` into the
    rotating-frame :class:`Modes`.
    """

    speed: float
    whirl_speeds: np.ndarray
    forward: np.ndarray
    log_decrements: np.ndarray
    index: np.ndarray


def _relative_direction(system: System, shapes: np.ndarray) -> np.ndarray:
    """Share of forward-relative whirl of each complex shape, from its translations."""
    h = system.half
    if system.basis is not None:
        shapes = system.basis @ shapes
        h = shapes.shape[0] // 2
    y, z = shapes[0:h:2], shapes[h::2]  # translations Y, Z of every node
    ap = np.sum(np.abs(y + 1j * z) ** 2, axis=0)
    am = np.sum(np.abs(y - 1j * z) ** 2, axis=0)
    total = ap + am
    return np.where(total > 0, ap / np.where(total > 0, total, 1.0), 0.5)


def state_matrix(system: System, speed: float) -> np.ndarray:
    """A of Eq. (26) for h = {q̇, q} (complex with the "complex" hysteresis model)."""
    n = system.ndof
    K = system.stiffness(speed).astype(complex if system.has_loss else float)
    if system.has_loss:
        K = K + 1j * system.K_loss
    A = np.zeros((2 * n, 2 * n), dtype=K.dtype)
    A[:n, :n] = -np.linalg.solve(system.M, system.damping(speed))
    A[:n, n:] = -np.linalg.solve(system.M, K)
    A[n:, :n] = np.eye(n)
    return A


def state_eigenvalues(system: System, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """All eigenvalues and q-part eigenvectors of Eqs. (26)-(27) at speed Ω (rad/s)."""
    lam, vec = scipy.linalg.eig(state_matrix(system, speed))
    return lam, vec[system.ndof :]


def whirl(system: System, speed: float, *, min_ratio: float = 1e-9, include_real: bool = False) -> Modes:
    """Damped whirl speeds, log decrements and mode shapes at spin speed Ω (rad/s).

    Notes
    -----
    Eqs. (26)-(29).  Each physical mode is kept once, with ω_r > 0 (its conjugate
    is dropped; with the "complex" hysteresis model the ω_r > 0 branch is the one
    whose loss sign was assumed).  Real eigenvalues (ω_r = 0: divergence between
    critical speeds, overdamped motion) are not whirl modes and are dropped unless
    ``include_real``; see :func:`rotorsim.analysis.stability.growth_rate` for stability.
    """
    system.require_isotropic("whirl speed analysis")
    lam, q = state_eigenvalues(system, speed)
    keep = lam.imag > min_ratio * np.abs(lam) + 1e-12  # real roots are not whirl modes
    if include_real:
        keep |= np.abs(lam.imag) <= min_ratio * np.abs(lam) + 1e-12
    lam, q = lam[keep], q[:, keep]
    if include_real:
        lam = np.where(keep[keep] & (np.abs(lam.imag) <= min_ratio * np.abs(lam) + 1e-12), lam.real + 0j, lam)
    order = np.argsort(lam.imag, kind="stable")
    lam, q = lam[order], q[:, order]
    q = q / np.linalg.norm(q, axis=0)
    return Modes(float(speed), lam, q, _relative_direction(system, q))


def _stationary_components(system: System, modes: Modes):
    """Both stationary-frame views of each mode: frequencies Ω ± ω_r and complex shapes.

    A rotating-frame mode u e^{jω_r t} moves the complex coordinate y + jz of every DOF pair
    as (u_Y + j u_Z) e^{j(Ω+ω_r)t} + (ū_Y + j ū_Z) e^{j(Ω−ω_r)t} (up to ½): the "+" part
    whirls at Ω + ω_r, the "−" part at Ω − ω_r (negative = backward whirl), Eq. (29).
    """
    u = modes.shapes if system.basis is None else system.basis @ modes.shapes
    h = u.shape[0] // 2
    plus = u[:h] + 1j * u[h:]
    minus = u[:h].conj() + 1j * u[h:].conj()
    w = modes.whirl_speeds
    return (modes.speed + w, plus), (modes.speed - w, minus)


def _mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between the columns of a and b."""
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return num / np.where(den > 0, den, 1.0)


def campbell(system: System, speeds: np.ndarray, n_modes: int = 8) -> dict:
    """Campbell diagram: the lowest ``n_modes`` modes tracked across ``speeds`` (rad/s).

    Each mode is followed in the stationary frame, where its branches are continuous
    through the critical speeds: from one speed to the next the best one-to-one match
    of stationary mode shapes (MAC, with a small penalty on the frequency jump) picks
    both the mode and which of its two components Ω ± ω_r it continues, so branches
    that veer (Fig. 3) or cross keep their identity instead of zig-zagging.

    Returns arrays of shape (speeds, n_modes): ``stationary_rad_s`` (signed: negative =
    backward whirl), ``rotating_rad_s`` (ω_r), ``log_decrements`` (rotating frame,
    −2πδ/ω_r), and ``speed_rad_s``.
    """
    speeds = np.asarray(speeds, dtype=float)
    rot = np.full((len(speeds), n_modes), np.nan)
    stat = np.full_like(rot, np.nan)
    logd = np.full_like(rot, np.nan)

    def candidates(speed):
        # Real roots (ω_r = 0: divergence between a pair of critical speeds) are kept: the
        # branch then sits at exactly Ω in S, and tracking does not lose it.
        modes = whirl(system, speed, include_real=True)
        m = min(n_modes + 6, modes.eigenvalues.size)
        (fp, sp), (fm, sm) = _stationary_components(system, modes)
        return modes, m, fp[:m], sp[:, :m], fm[:m], sm[:, :m]

    def record(i, modes, pick, use_plus, fp, sp, fm, sm):
        lam = modes.eigenvalues
        k = len(pick)
        f = np.where(use_plus, fp[pick], fm[pick])
        rot[i, :k] = lam.imag[pick]
        with np.errstate(divide="ignore", invalid="ignore"):
            logd[i, :k] = -2 * np.pi * lam.real[pick] / lam.imag[pick]
        stat[i, :k] = f
        return f, np.where(use_plus[None, :], sp[:, pick], sm[:, pick])

    def match(prev_f, prev_shape, fp, sp, fm, sm):
        scale = max(np.abs(prev_f).max(), 1.0)
        score_p = _mac(prev_shape, sp) - 0.2 * np.minimum(np.abs(prev_f[:, None] - fp[None, :]) / scale, 1.0)
        score_m = _mac(prev_shape, sm) - 0.2 * np.minimum(np.abs(prev_f[:, None] - fm[None, :]) / scale, 1.0)
        rows, pick = linear_sum_assignment(-np.maximum(score_p, score_m))
        return pick, score_p[rows, pick] >= score_m[rows, pick]

    # At standstill a mode has no whirl sense (planar modes are half forward, half
    # backward), so tracking starts at the first speed above zero and reaches back.
    start = 1 if len(speeds) > 1 and speeds[0] == 0.0 else 0
    prev = None
    for i in range(start, len(speeds)):
        modes, m, fp, sp, fm, sm = candidates(speeds[i])
        if prev is None:
            order = np.argsort(np.minimum(np.abs(fp), np.abs(fm)), kind="stable")[:n_modes]
            pick, use_plus = order, modes.forward_relative[order] >= 0.5
        else:
            pick, use_plus = match(*prev, fp, sp, fm, sm)
        prev = record(i, modes, pick, use_plus, fp, sp, fm, sm)
        if i == start and start == 1:
            first = prev
    if start == 1:
        modes, m, fp, sp, fm, sm = candidates(speeds[0])
        record(0, modes, *match(*first, fp, sp, fm, sm), fp, sp, fm, sm)
        # Keep the column order of the tracked branches.
    return {"speed_rad_s": speeds, "rotating_rad_s": rot, "stationary_rad_s": stat, "log_decrements": logd}


def undamped_whirl(system: System, whirl_ratio: float) -> np.ndarray:
    """Spin speeds Ω (rad/s, ascending) at which an undamped mode whirls at ω_r = σΩ (Eq. 30).

    Notes
    -----
    Eq. (30): [Ω² (σ² M − jσ G + N) − K] q_o = 0, a generalised eigenproblem
    K q = Ω² B q with B Hermitian; real positive Ω² are kept.  σ = 0 is Eq. (41).
    The stationary-frame whirl speeds are (1 ± σ) Ω (Eq. 29).
    """
    system.require_isotropic("undamped whirl analysis (Eq. 30)")
    s = float(whirl_ratio)
    B = s**2 * system.M - 1j * s * system.G + system.N
    mu = scipy.linalg.eigvals(system.K, B)
    mu = mu[np.isfinite(mu)]
    scale = np.abs(mu).max() if mu.size else 1.0
    mu = mu[(np.abs(mu.imag) <= 1e-8 * scale) & (mu.real > 0)].real
    return np.sort(np.sqrt(mu))
