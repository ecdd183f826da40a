"""Critical speeds: Eq. (41), its counterparts for anisotropic bearings, and the damped 1× crossings.

Definitions, and where each applies (:func:`critical_speed_table` picks and says which):

- **Eq. 41** (the paper): (K − Ω²N) q_o = 0, undamped (ΩD and damping left out),
  synchronous forward whirl constant in R.  Rotors on isotropic bearings.  With
  cross-coupled bearings K is not symmetric and roots come in complex pairs: those are
  not critical speeds (no undamped synchronous whirl exists); only real roots are kept,
  judged against the root's own size.
- **Eq. 41 in S** (:func:`rotorsim.analysis.stationary.undamped_synchronous`): an
  axisymmetric rotor on anisotropic bearings, undamped synchronous whirl in the
  stationary frame, forward and backward branches (unbalance excites both).
- **Eq. 41 by harmonic balance**: an asymmetric rotor on anisotropic bearings; the
  undamped operator of :mod:`rotorsim.analysis.harmonic` for the unbalance's harmonics
  (0, ±2, … in R) is singular; kept where the mode is a 1× whirl in S (order ±1).
- **damped 1× crossings**: where a damped stationary whirl speed, sorted by index,
  equals the spin speed, as ROSS's ``run_critical_speed`` computes them (forward and
  backward branches).  The definition for cross-coupled bearings, and the like-for-like
  comparison with ROSS; not defined for periodic coefficients.

Bearings tabulated against speed are evaluated at the critical speed itself (each root
found self-consistently).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from scipy.optimize import brentq

from ..system import System
from .modal import lowest_undamped_whirl, undamped_whirl

EQ41 = "Eq. 41 (undamped, synchronous forward whirl in R)"
EQ41_STATIONARY = "Eq. 41 in the stationary frame (undamped synchronous whirl, forward and backward)"
EQ41_HARMONIC = "Eq. 41 by harmonic balance (undamped, 1x whirl in the stationary frame)"
DAMPED = "damped 1x crossings (ROSS's definition: a sorted damped whirl speed equals the spin speed)"

#: Roots of the same speed within this relative distance are one critical speed of multiplicity > 1
#: (the two planes of an axisymmetric rotor agree to round-off, ~1e-12).
MULTIPLICITY_TOL = 1e-7


def critical_speeds(system: System) -> np.ndarray:
    """Undamped major critical speeds (rad/s, ascending): (K − Ω² N) q_o = 0, Eq. (41).

    Notes
    -----
    At a major critical speed the whirl is synchronous, so the motion is constant
    in rotating coordinates (ω_r = 0).  As in the paper, ΩD and all damping are
    left out.  This is Eq. (30) at whirl ratio σ = 0.  Each root is listed (the two
    planes of an axisymmetric rotor twice; :func:`critical_speed_table` groups them).
    Rotors that are not on isotropic bearings get the speeds of :func:`critical_speed_table`.
    """
    from .method import ROTATING_LTI, formulation

    if formulation(system) != ROTATING_LTI or system.bearing_speed is not None:
        table = critical_speed_table(system)
        return np.array([c.speed for c in table.speeds for _ in range(c.multiplicity)])
    return undamped_whirl(system, 0.0)


def lowest_critical_speeds(system: System, count: int, *, method: str = "auto") -> np.ndarray:
    """The ``count`` lowest of :func:`critical_speeds` (rad/s, ascending), Eq. (41).

    For a large model this solves for the lowest speeds only (sparse Lanczos, see
    :func:`rotorsim.analysis.modal.lowest_undamped_whirl`) instead of the whole dense
    generalised eigenvalue problem; ``method`` "auto", "dense" or "sparse".
    """
    return lowest_undamped_whirl(system, 0.0, count, method=method)


@dataclass(frozen=True)
class CriticalSpeed:
    """One critical speed.

    Attributes
    ----------
    speed : float
        Ω (rad/s).
    multiplicity : int
        Number of coinciding roots (2 for the two planes of an axisymmetric rotor).
    whirl : str or None
        "forward", "backward" or "mixed (NN % forward)" in the stationary frame.
    plane : str or None
        For Eq. 41 on an asymmetric rotor: the rotating-frame plane of the mode, "Y" (bending
        about Z, EI_z) or "Z", or "Y and Z" when mixed; None for coinciding planes.
    log_decrement : float or None
        Damped crossings: the branch's log decrement there (stationary frame).
    order : int or None
        Harmonic balance: the stationary order of the mode's 1× whirl (+1 forward, −1 backward).
    """

    speed: float
    multiplicity: int = 1
    whirl: str | None = None
    plane: str | None = None
    log_decrement: float | None = None
    order: int | None = None


@dataclass(frozen=True)
class CriticalSpeedTable:
    """Critical speeds by one definition, with what else was found.

    Attributes
    ----------
    definition : str
        The definition of ``speeds`` (see the module notes).
    method : str
        The rotor's formulation (rotating-frame LTI, stationary-frame LTI, Floquet).
    speeds : list of CriticalSpeed
    also : dict {definition: list of CriticalSpeed}
        Results of other definitions computed alongside (e.g. Eq. 41 next to the damped crossings).
    complex_roots_rad_s : list of complex
        Roots of the undamped problem that are not real (cross-coupling): not critical speeds.
    convergence : float or None
        Harmonic balance: largest relative change of a speed between the last two truncations.
    harmonics : int or None
        Harmonic balance: the truncation |h| ≤ 2·harmonics of the rotating-frame harmonics.
    notes : list of str
    """

    definition: str
    method: str
    speeds: list
    also: dict = field(default_factory=dict)
    complex_roots_rad_s: list = field(default_factory=list)
    convergence: float | None = None
    harmonics: int | None = None
    notes: list = field(default_factory=list)


def _whirl_label(forward: float) -> str:
    if forward >= 0.99:
        return "forward"
    if forward <= 0.01:
        return "backward"
    return f"mixed ({100 * forward:.0f} % forward)"


def _group(values: np.ndarray, shapes_info: list) -> list[CriticalSpeed]:
    """Merge coinciding roots (relative distance ≤ MULTIPLICITY_TOL) into one entry with a multiplicity."""
    order = np.argsort(values, kind="stable")
    out: list[CriticalSpeed] = []
    for i in order:
        v = float(values[i])
        if out and abs(v - out[-1].speed) <= MULTIPLICITY_TOL * v:
            last = out[-1]
            out[-1] = CriticalSpeed(last.speed, last.multiplicity + 1, last.whirl, None, last.log_decrement, last.order)
            continue
        out.append(CriticalSpeed(v, 1, **shapes_info[i]))
    return out


def _plane(q: np.ndarray, half: int, translations: np.ndarray) -> str:
    y = np.sum(np.abs(q[translations]) ** 2)
    z = np.sum(np.abs(q[half + translations]) ** 2)
    share = y / (y + z) if y + z > 0 else 0.5
    if share >= 0.99:
        return "Y"
    if share <= 0.01:
        return "Z"
    return f"Y and Z ({100 * share:.0f} % Y)"


def _real_roots(mu: np.ndarray, tol: float = 1e-7):
    """Indices of the real positive roots Ω² (|Im| ≤ tol |Ω²| of that root) and the complex ones."""
    finite = np.isfinite(mu)
    real = finite & (np.abs(mu.imag) <= tol * np.abs(mu)) & (mu.real > 0)
    complex_ = finite & ~real & (np.abs(mu) > 0) & (mu.real > 0) & (np.abs(mu.imag) > tol * np.abs(mu))
    return np.nonzero(real)[0], np.nonzero(complex_)[0]


def _eq41(system: System):
    """Eq. (41) at the system's bearings: (speeds, shape info, complex roots Ω)."""
    from .modal import undamped_whirl_modes

    speeds, vec, cplx = undamped_whirl_modes(system, 0.0)  # the one solver of Eq. (30), σ = 0
    info = [{"whirl": "forward", "plane": _plane(vec[:, i], system.half, system.translations)} for i in range(len(speeds))]
    return speeds, info, cplx


def _eq41_stationary(system: System):
    from .stationary import forward_share, undamped_synchronous

    mu, vec = undamped_synchronous(system)
    real, cplx = _real_roots(mu)
    f = forward_share(vec[:, real], system.half, system.translations)
    info = [{"whirl": _whirl_label(x)} for x in f]
    return np.sqrt(mu[real].real), info, list(np.sqrt(mu[cplx]))


def harmonic_operator(system: System, harmonics: int):
    """(𝒦, 𝒩, family) of the undamped harmonic-balance eigenproblem (𝒦 − Ω² 𝒩) Q = 0 over h = 0, ±2, …, ±2·harmonics.

    Diagonal blocks K and N + h²M − jhG (Eq. 30 at σ = h), couplings K_k of the bearings'
    deviatoric stiffness between h and h + k (:func:`rotorsim.analysis.harmonic.bearing_harmonics`
    with the damping left out, as in Eq. 41).
    """
    from .harmonic import bearing_harmonics

    n = system.ndof
    family = list(range(-2 * harmonics, 2 * harmonics + 1, 2))
    size = n * len(family)
    Kh = np.zeros((size, size), dtype=complex)
    Nh = np.zeros((size, size), dtype=complex)
    M, G, N, K = (np.asarray(getattr(system, k)) for k in ("M", "G", "N", "K"))
    index = {h: i for i, h in enumerate(family)}
    for h, i in index.items():
        blk = slice(i * n, (i + 1) * n)
        Kh[blk, blk] = K
        Nh[blk, blk] = N + h * h * M - 1j * h * G
    for dofs, (K_dev, _) in zip(system.bearing_dofs, system.bearing_deviatoric):
        if not np.any(K_dev):
            continue
        for k, (Kk, _) in bearing_harmonics(K_dev, np.zeros((2, 2)), 0.0).items():
            for h, i in index.items():
                if h - k in index:
                    j = index[h - k]
                    Kh[np.ix_(i * n + dofs, j * n + dofs)] += Kk
    return Kh, Nh, family


def _eq41_harmonic(system: System, harmonics: int, near: float | None = None):
    """Roots of the harmonic-balance Eq. 41 (all, or the few nearest Ω = ``near`` by shift-invert)."""
    Kh, Nh, family = harmonic_operator(system, harmonics)
    n = system.ndof
    h = system.half
    if near is None:
        mu, vec = scipy.linalg.eig(Kh, Nh)
    else:
        # ν = 1/(μ − σ) of (Kh − σ Nh)⁻¹ Nh: the largest |ν| are the roots nearest σ = Ω².
        sigma = near**2
        lu = scipy.linalg.lu_factor(Kh - sigma * Nh)
        op = scipy.sparse.linalg.LinearOperator(Kh.shape, matvec=lambda x: scipy.linalg.lu_solve(lu, Nh @ x), dtype=complex)
        nu, vec = scipy.sparse.linalg.eigs(op, k=4, which="LM", v0=np.ones(Kh.shape[0], dtype=complex))
        mu = sigma + 1.0 / nu
    real, cplx = _real_roots(mu)
    speeds, info = [], []
    for i in real:
        Q = vec[:, i].reshape(len(family), n)
        # The real motion of Q (with its conjugate harmonics) puts harmonic h of R at stationary
        # order h + 1 (Q_Y + jQ_Z) and 1 − h (Q_Y − jQ_Z): weigh each order by its translations.
        weight: dict[int, float] = {}
        for hh, Qh in zip(family, Q):
            y, z = Qh[system.translations], Qh[h + system.translations]
            weight[hh + 1] = weight.get(hh + 1, 0.0) + float(np.sum(np.abs(y + 1j * z) ** 2))
            weight[1 - hh] = weight.get(1 - hh, 0.0) + float(np.sum(np.abs(y - 1j * z) ** 2))
        order = max(weight, key=weight.get)
        if abs(order) != 1:
            continue
        speeds.append(np.sqrt(mu[i].real))
        info.append({"whirl": "forward" if order == 1 else "backward", "order": order})
    return np.array(speeds), info, list(np.sqrt(mu[cplx]))


def _self_consistent(roots_at, system: System, starts: np.ndarray) -> tuple[np.ndarray, list]:
    """For bearings tabulated against speed: each root Ω_i of roots_at(system.at_speed(Ω)) with Ω_i = Ω.

    Each root is followed from its value at the assembly speed (as the root nearest its
    previous value) by the secant method on f(Ω) = root(Ω) − Ω.
    """
    found, infos = [], []
    for start in starts:
        last = [float(start)]  # the root followed: the one nearest its previous value (close pairs stay apart)

        def f(speed, last=last):
            try:
                values, info, _ = roots_at(system.at_speed(speed), speed)
            except ValueError:  # beyond a bearing table that refuses to extrapolate: no root there
                return np.nan, None
            if not len(values):
                return np.nan, None
            k = int(np.argmin(np.abs(values - last[0])))
            last[0] = float(values[k])
            return values[k] - speed, info[k]

        a, b = float(start), float(start) * (1 + 1e-3)
        fa, fb = f(a)[0], f(b)[0]
        for _ in range(40):
            if not np.isfinite(fb) or fb == fa:
                break
            a, b, fa = b, b - fb * (b - a) / (fb - fa), fb
            fb = f(b)[0]
            if abs(b - a) <= 1e-12 * abs(b):
                break
        if np.isfinite(fb) and abs(fb) <= 1e-9 * abs(b) and not any(abs(b - x) <= 1e-12 * b for x in found):
            found.append(b)
            infos.append(f(b)[1])
    return np.array(found), infos


def damped_crossings(system: System, count: int = 8, max_speed: float | None = None) -> list[CriticalSpeed]:
    """Speeds where the i-th damped stationary whirl speed (sorted, i < ``count``) equals the spin speed.

    ROSS's ``run_critical_speed`` definition (benchmarks/ROSS-NOTES.md): per sorted index i,
    the root of f_i(Ω) = |ω_s,i(Ω)| − Ω, here the first sign change above 0 refined by
    Brent's method, with the branch's whirl sense and log decrement there.  Rotating- and
    stationary-frame LTI rotors only.
    """
    from .method import FLOQUET, formulation, whirl_modes

    if formulation(system) == FLOQUET:
        raise ValueError(
            "damped 1x crossings are not defined for periodic coefficients (asymmetric rotor on anisotropic bearings)"
        )

    def branch(speed):
        return whirl_modes(system, speed, count=count + 2)

    def f(speed, i):
        w = np.abs(branch(speed).stationary_rad_s)
        return (w[i] if i < len(w) else np.inf) - speed

    # Start where every bearing table is defined (0 for constant bearings, and for tables
    # extended below their first speed, as ROSS, which starts from 0 whatever its tables).
    start = max([b.speeds[0] for b in system.bearings if b.is_speed_dependent and b.extrapolation == "error"], default=0.0)
    start_modes = np.abs(branch(start).stationary_rad_s)
    out = []
    for i in range(min(count, len(start_modes))):
        low, high = start, max(float(start_modes[i]), start * 1.01, 1e-6)
        if start_modes[i] - start <= 0:
            continue  # the branch is below the spin speed from the start of the range
        f_high = f(high, i)
        while f_high > 0:
            if max_speed is not None and high >= max_speed:
                break
            low, high = high, high * 1.5
            f_high = f(high, i)
        if f_high > 0 or not np.isfinite(f_high):
            continue
        root = brentq(lambda s, i=i: f(s, i), low, high, xtol=1e-12 * high, rtol=1e-15)
        if max_speed is not None and root > max_speed:
            continue
        m = branch(root)
        out.append(
            CriticalSpeed(
                float(root),
                whirl=_whirl_label(float(m.forward_share[i])),
                log_decrement=float(m.log_decrements("stationary")[i]),
            )
        )
    return out


def critical_speed_table(
    system: System, *, count: int | None = None, definition: str = "auto", harmonics: int | None = None, tol: float = 1e-9
) -> CriticalSpeedTable:
    """Critical speeds of the rotor, each once with its multiplicity, by the definition that applies.

    Parameters
    ----------
    count : int, optional
        Keep the lowest ``count`` (and, for the damped crossings, follow that many branches;
        default 8 branches).
    definition : {"auto", "eq41", "damped"}
        "auto": Eq. 41 (or its stationary-frame or harmonic-balance counterpart) for bearings
        without cross-coupling, the damped 1× crossings (with Eq. 41's real roots alongside)
        for cross-coupled ones; "eq41" or "damped" to ask for one.
    harmonics : int, optional
        Floquet rotors: fix the harmonic truncation (default: raised from 1 until the speeds
        change by less than ``tol``, relative).
    """
    from .method import FLOQUET, ROTATING_LTI, STATIONARY_LTI, formulation

    if definition not in ("auto", "eq41", "damped"):
        raise ValueError(f"definition must be 'auto', 'eq41' or 'damped', got {definition!r}")
    kind = formulation(system)
    cross = any(b.has_cross_coupling for b in system.bearings)
    notes = []
    convergence, used_harmonics = None, None
    if kind == ROTATING_LTI:
        undamped_name, roots_at = EQ41, _eq41
    elif kind == STATIONARY_LTI:
        undamped_name, roots_at = EQ41_STATIONARY, _eq41_stationary
    else:
        undamped_name = EQ41_HARMONIC
        roots_at = None
        if definition == "damped":
            raise ValueError("damped 1x crossings are not defined for periodic coefficients; use definition 'eq41'")

    def undamped(sys_):
        nonlocal convergence, used_harmonics
        if roots_at is not None:
            return roots_at(sys_)
        N = harmonics or 1
        speeds, info, cplx = _eq41_harmonic(sys_, N)
        if harmonics is None:
            while N < 8:
                s2, i2, c2 = _eq41_harmonic(sys_, N + 1)
                k = min(len(speeds), len(s2), count or len(s2))
                change = float(np.max(np.abs(np.sort(s2)[:k] - np.sort(speeds)[:k]) / np.sort(s2)[:k])) if k else 0.0
                speeds, info, cplx, N = s2, i2, c2, N + 1
                convergence = change
                if change <= tol:
                    break
        used_harmonics = N
        return speeds, info, cplx

    speeds, info, cplx = undamped(system)
    cplx = sorted(cplx, key=abs)[: count or 8]
    if system.bearing_speed is not None:
        # Twice the roots asked for: two starts can end on one root (close pairs merge or turn complex).
        starts = np.sort(speeds)[: 2 * count if count else len(speeds)]
        if roots_at is None:  # the truncation found at the assembly speed serves the iterations

            def tracked(sys_, near, N=used_harmonics):
                return _eq41_harmonic(sys_, N, near)

        else:

            def tracked(sys_, near):
                return roots_at(sys_)

        speeds, info = _self_consistent(tracked, system, starts)
        notes.append("speed-dependent bearings: each undamped root solved with the bearings at that speed")
    undamped_list = _group(np.asarray(speeds, dtype=float), info)[: count or None] if len(speeds) else []
    if cplx:
        notes.append(
            f"{len(cplx)} roots of the undamped problem are complex (cross-coupled bearings): no undamped "
            "synchronous whirl there; the damped 1x crossings are the critical speeds"
        )
    use_damped = definition == "damped" or (definition == "auto" and cross and kind != FLOQUET)
    if use_damped:
        damped = damped_crossings(system, count or 8)
        table = CriticalSpeedTable(DAMPED, kind, damped, {undamped_name: undamped_list}, cplx, notes=notes)
    else:
        table = CriticalSpeedTable(undamped_name, kind, undamped_list, {}, cplx, convergence, used_harmonics, notes)
    return table
