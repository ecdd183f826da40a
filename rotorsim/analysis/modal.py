"""Whirl speeds, log decrements and mode shapes (Eqs. 26-30) and Campbell diagrams."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from scipy.optimize import linear_sum_assignment

from ..system import System
from ._sparse import sparse_matrices, start_vector, symmetric_factor, symmetric_negative_pivots, use_sparse

#: The formulation of this module's analyses (rotorsim.analysis.method dispatches on it).
ROTATING_LTI = "rotating-frame LTI"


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
    t = system.translations
    y, z = shapes[t], shapes[h + t]  # translations Y, Z of every node (and pedestal)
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
    system = system.at_speed(speed)
    system.require_isotropic("whirl speed analysis")
    lam, q = state_eigenvalues(system, speed)
    return _modes(system, speed, lam, q, min_ratio, include_real)


def _modes(system: System, speed: float, lam: np.ndarray, q: np.ndarray, min_ratio: float, include_real: bool) -> Modes:
    """Modes from eigenpairs of Eq. (27): one per conjugate pair, ascending in ω_r (see :func:`whirl`)."""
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


def _first(modes: Modes, count: int) -> Modes:
    return Modes(modes.speed, modes.eigenvalues[:count], modes.shapes[:, :count], modes.forward_relative[:count])


#: Shift of the shift-invert iteration (1/s): the eigenvalues nearest it are found first.
#: Not 0, where the state matrix is singular for a free rotor and at every critical speed.
_SHIFT = -1.0
#: Relative residual at which ARPACK stops: the operator is applied through a sparse LU whose
#: round-off (the FE matrices span ~12 decades) keeps residuals from reaching machine precision.
_ARPACK_TOL = 1e-12


def lowest_modes(
    system: System,
    speed: float,
    count: int,
    *,
    min_ratio: float = 1e-9,
    include_real: bool = False,
    method: str = "auto",
) -> Modes:
    """The ``count`` lowest damped modes (ascending ω_r) at spin speed Ω (rad/s).

    The same modes as the first ``count`` of :func:`whirl` (same arguments), found
    without the dense eigenvalue problem of the whole state matrix for a large model.

    Parameters
    ----------
    count : int
        Number of modes wanted (fewer come back if the model has fewer).
    method : {"auto", "dense", "sparse"}
        "dense": :func:`whirl`, then the first ``count``; "sparse": shift-invert Arnoldi
        (ARPACK) on the sparse matrices; "auto": sparse from
        :data:`rotorsim.analysis._sparse.SPARSE_MIN_DOF` DOFs on.

    Notes
    -----
    Eqs. (26)-(29).  The sparse path factors the quadratic pencil
    K_Ω + σ(C + ΩG) + σ² M once (sparse LU, O(n) for the banded FE matrices) and
    iterates with (A − σI)⁻¹, which needs one solve per step; it finds the
    eigenvalues nearest σ ≈ 0 and widens the search until every mode up to the
    ``count``-th lies well inside the radius searched.  Overdamped roots far out on
    the real axis (|λ| beyond that radius) are therefore not among its real roots
    (``include_real``), unlike the dense path.
    """
    system = system.at_speed(speed)
    system.require_isotropic("whirl speed analysis")
    count = int(count)
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    if not use_sparse(system, method) or 2 * count + 12 >= system.ndof:
        return _first(whirl(system, speed, min_ratio=min_ratio, include_real=include_real), count)
    lam, q = _lowest_state_eigenpairs(system, speed, count, min_ratio, include_real)
    if lam is None:  # the search would need most of the spectrum: dense is cheaper
        return _first(whirl(system, speed, min_ratio=min_ratio, include_real=include_real), count)
    return _first(_modes(system, speed, lam, q, min_ratio, include_real), count)


def _lowest_state_eigenpairs(system: System, speed: float, count: int, min_ratio: float, include_real: bool):
    """Eigenpairs of Eq. (27) nearest the shift, enough of them to hold the ``count`` lowest modes."""
    n = system.ndof
    S = sparse_matrices(system)
    damping = (S.C + speed * S.G).tocsc()
    stiffness = (S.K + speed * S.D - speed**2 * S.N).tocsc()
    dtype = float
    if system.has_loss:
        stiffness = (stiffness + 1j * S.K_loss).tocsc()
        dtype = complex
    sigma = _SHIFT
    # (A − σI) h = y with h = (v, q):  (K_Ω + σ C_Ω + σ² M) q = −M y₁ − (C_Ω + σ M) y₂,  v = y₂ + σ q.
    lu = scipy.sparse.linalg.splu((stiffness + sigma * damping + sigma**2 * S.M).tocsc())
    shifted_damping = (damping + sigma * S.M).tocsr()
    mass = S.M.tocsr()
    # The iteration runs on (v/ω_s, q) with ω_s ≈ the lowest natural frequency (Rayleigh quotient of
    # the static shape), so that both halves of the wanted vectors have similar size; with (v, q)
    # the higher modes come out only to ~1e-7.
    x = lu.solve(np.asarray(mass @ np.ones(n), dtype=lu.U.dtype))
    scale = math.sqrt(abs(np.vdot(x, stiffness @ x)) / max(abs(np.vdot(x, mass @ x)), 1e-300))
    scale = max(scale, abs(speed), 1.0)

    def solve(y):
        y1, y2 = y[:n] * scale, y[n:]
        q = lu.solve(np.asarray(-(mass @ y1) - shifted_damping @ y2, dtype=lu.U.dtype))
        return np.concatenate([(y2 + sigma * q) / scale, q])

    op = scipy.sparse.linalg.LinearOperator((2 * n, 2 * n), matvec=solve, dtype=np.result_type(dtype, lu.U.dtype))
    k = 2 * count + 12
    while True:
        for _attempt in range(3):
            try:
                nu, vec = scipy.sparse.linalg.eigs(
                    op, k=k, which="LM", v0=start_vector(2 * n), ncv=min(2 * n - 1, max(2 * k + 1, 40)), tol=_ARPACK_TOL
                )
                break
            except scipy.sparse.linalg.ArpackNoConvergence:
                # Stopped short of the tolerance: another subspace size usually converges;
                # after three tries the dense path answers.
                k += 1
        else:
            return None, None
        lam = sigma + 1.0 / nu
        radius = float(np.max(np.abs(lam - sigma)))  # every eigenvalue nearer σ than this is among lam
        is_mode = lam.imag > min_ratio * np.abs(lam) + 1e-12
        if include_real:
            is_mode |= np.abs(lam.imag) <= min_ratio * np.abs(lam) + 1e-12
        w = np.sort(np.where(is_mode, np.abs(lam.imag), np.inf))
        # Complete when the count-th mode sits well inside the searched radius (lightly damped
        # modes have |λ| ≈ ω_r).
        if w.size >= count and np.isfinite(w[count - 1]) and 1.25 * w[count - 1] < radius:
            return lam, vec[n:]
        if 2 * k > n:
            return None, None
        k *= 2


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
    if not system.is_isotropic:
        # The rotating-frame LTI only; rotorsim.analysis.method.campbell dispatches on the
        # formulation (this module does not import that one: it imports this).
        raise ValueError("modal.campbell needs isotropic bearings (rotating-frame LTI); use rotorsim.analysis.method.campbell")
    rot = np.full((len(speeds), n_modes), np.nan)
    stat = np.full_like(rot, np.nan)
    logd = np.full_like(rot, np.nan)

    def candidates(speed):
        # Real roots (ω_r = 0: divergence between a pair of critical speeds) are kept: the
        # branch then sits at exactly Ω in S, and tracking does not lose it.
        modes = lowest_modes(system, speed, n_modes + 6, include_real=True)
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
        # A component that carries no motion (a purely forward- or backward-relative mode has one)
        # is round-off, which the MAC would normalise by its own tiny norm: never follow it.
        energy_p, energy_m = np.sum(np.abs(sp) ** 2, axis=0), np.sum(np.abs(sm) ** 2, axis=0)
        score_p = np.where((energy_p < 1e-12 * (energy_p + energy_m))[None, :], -1.0, score_p)
        score_m = np.where((energy_m < 1e-12 * (energy_p + energy_m))[None, :], -1.0, score_m)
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
    return {
        "speed_rad_s": speeds,
        "rotating_rad_s": rot,
        "stationary_rad_s": stat,
        "log_decrements": logd,
        "method": ROTATING_LTI,
        "convergence": None,
        "tracking": "mode shapes (MAC) followed from speed to speed",
        "log_decrement_frame": "rotating",
    }


def undamped_whirl(system: System, whirl_ratio: float) -> np.ndarray:
    """Spin speeds Ω (rad/s, ascending) at which an undamped mode whirls at ω_r = σΩ (Eq. 30).

    Notes
    -----
    Eq. (30): [Ω² (σ² M − jσ G + N) − K] q_o = 0, a generalised eigenproblem
    K q = Ω² B q with B Hermitian; real positive Ω² are kept.  σ = 0 is Eq. (41).
    The stationary-frame whirl speeds are (1 ± σ) Ω (Eq. 29).
    """
    return undamped_whirl_modes(system, whirl_ratio)[0]


def undamped_whirl_modes(system: System, whirl_ratio: float):
    """Eq. (30) solved with its mode shapes: (speeds Ω ascending, shapes q_o as columns, complex roots Ω).

    Notes
    -----
    With K symmetric (no circulatory stiffness) and positive definite (a supported rotor),
    B q = ν K q (ν = 1/Ω², B = σ² M − jσ G + N Hermitian) is a Hermitian-definite problem:
    every root is real by construction and is solved as such. The general solver would leave
    round-off imaginary parts of the size of the largest root on the small ones of a stiff
    model (bearings of 1e18 N/m), and a test of realness would drop them. Otherwise (circulatory
    stiffness, a free rotor) the general solver: real positive roots are those with
    |Im Ω²| ≤ 1e-7 |Ω²| of that root; the others are returned as complex roots Ω (cross-coupled
    bearings give such pairs: they are no undamped whirl at ratio σ, however small they are).
    """
    system.require_isotropic("undamped whirl analysis (Eq. 30)")
    s = float(whirl_ratio)
    B = s**2 * system.M - 1j * s * system.G + system.N if s else np.asarray(system.N)
    K = np.asarray(system.K)
    if np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max():
        try:
            nu, vec = scipy.linalg.eigh(B, K)
        except np.linalg.LinAlgError:  # K not positive definite (a free rotor): the general solver
            pass
        else:
            keep = nu > 64 * np.finfo(float).eps * np.abs(nu).max() if nu.size else np.zeros(0, bool)
            speeds, vec = 1.0 / np.sqrt(nu[keep]), vec[:, keep]
            order = np.argsort(speeds, kind="stable")
            return speeds[order], vec[:, order], []
    mu, vec = scipy.linalg.eig(K, B)
    finite = np.isfinite(mu)
    real = finite & (np.abs(mu.imag) <= 1e-7 * np.abs(mu)) & (mu.real > 0)
    cplx = finite & ~real & (mu.real > 0)
    speeds, vec = np.sqrt(mu[real].real), vec[:, real]
    order = np.argsort(speeds, kind="stable")
    return speeds[order], vec[:, order], list(np.sqrt(mu[cplx]))


def lowest_undamped_whirl(system: System, whirl_ratio: float, count: int, *, method: str = "auto") -> np.ndarray:
    """The ``count`` lowest spin speeds (rad/s, ascending) of :func:`undamped_whirl` at whirl ratio σ.

    The same speeds as the first ``count`` of :func:`undamped_whirl`, without the dense
    generalised eigenvalue problem for a large model.

    Parameters
    ----------
    whirl_ratio : float
        σ = ω_r / Ω (Eq. 30); 0 gives the major critical speeds (Eq. 41).
    count : int
        Number of speeds wanted (fewer come back if there are fewer).
    method : {"auto", "dense", "sparse"}
        As in :func:`lowest_modes`.

    Notes
    -----
    Eq. (30) as B q = ν K q with B = σ² M − jσ G + N Hermitian and ν = 1/Ω²: when K is
    symmetric positive definite (a supported rotor without circulatory terms) the lowest
    speeds are the largest ν, which Lanczos (ARPACK) finds with one sparse
    factorisation of K.  Other models (hysteresis as printed, cross-coupled bearings, a
    free rotor) take the dense path.
    """
    system.require_isotropic("undamped whirl analysis (Eq. 30)")
    count = int(count)
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    if use_sparse(system, method) and count + 12 < system.ndof:
        speeds = _lowest_undamped_sparse(system, float(whirl_ratio), count)
        if speeds is not None:
            return speeds
    return undamped_whirl(system, whirl_ratio)[:count]


def _lowest_undamped_sparse(system: System, s: float, count: int):
    S = sparse_matrices(system)
    K = S.K
    if abs(K - K.T).max() > 1e-12 * abs(K).max():
        return None  # circulatory stiffness: not a Hermitian-definite problem
    lu = symmetric_factor(K)
    if lu is None or symmetric_negative_pivots(lu) != 0:
        return None  # K singular or indefinite (a free rotor)
    B = (s**2 * S.M + S.N + (-1j * s) * S.G) if s else S.N
    n = K.shape[0]
    dtype = np.result_type(B.dtype, float)
    if not np.issubdtype(dtype, np.complexfloating):
        solve = lu.solve
    else:  # the real factor of K applied to a complex vector

        def solve(x):
            return lu.solve(np.ascontiguousarray(x.real)) + 1j * lu.solve(np.ascontiguousarray(x.imag))

    k_inverse = scipy.sparse.linalg.LinearOperator((n, n), matvec=solve, dtype=dtype)
    k = min(count + 12, n - 2)
    # The k algebraically largest ν = 1/Ω² of B q = ν K q: the wanted speeds are the positive ones.
    try:
        nu = scipy.sparse.linalg.eigsh(
            B.tocsc(),
            k=k,
            M=K.tocsc(),
            Minv=k_inverse,
            which="LA",
            v0=start_vector(n).astype(dtype),
            tol=_ARPACK_TOL,
            return_eigenvectors=False,
        )
    except scipy.sparse.linalg.ArpackNoConvergence:
        return None
    nu = np.sort(np.asarray(nu).real)[::-1]
    positive = nu[nu > 0]
    return np.sort(1.0 / np.sqrt(positive[:count]))
