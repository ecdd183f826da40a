"""Stability over a speed range: growth rates and instability regions."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from ..system import System
from .modal import state_eigenvalues, state_matrix, whirl


def growth_rate(system: System, speed: float) -> float:
    """Largest real part of the eigenvalues of Eq. (27) at speed Ω (rad/s), in 1/s.

    Positive means unstable.  All eigenvalues count, real ones included: between
    the two critical speeds of an asymmetric shaft the unstable root is real
    (divergence in rotating coordinates).
    """
    system.require_isotropic("stability analysis")
    lam, _ = state_eigenvalues(system, speed)
    return float(lam.real.max())


#: A root counts as unstable when Re λ > MARGIN |λ| + FLOOR: undamped roots carry round-off
#: in their real part, which must not be mistaken for growth; FLOOR (1/s) is a time constant
#: of 11 days, far beyond any run.  (The bound ε‖A‖ is far too pessimistic for FE models.)
MARGIN = 1e-9
FLOOR = 1e-6


def instability_margin(system: System, speed: float) -> float:
    """max(Re λ − tolerance) over the roots of Eq. (27): > 0 means unstable."""
    A = state_matrix(system, speed)
    lam = scipy.linalg.eigvals(A)
    return float(np.max(lam.real - MARGIN * np.abs(lam) - FLOOR))


def stability_map(system: System, speeds: np.ndarray, *, refine: bool = True) -> dict:
    """Growth rate and smallest log decrement at each speed, and the unstable intervals.

    Returns ``speed_rad_s``, ``growth_rate_per_s`` (max Re λ), ``min_log_decrement``
    (over whirl modes, rotating frame), and ``regions_rad_s``: [start, end] pairs
    where a root grows (:func:`instability_margin` > 0), with the ends located by
    root finding between grid points when ``refine``.
    """
    speeds = np.asarray(speeds, dtype=float)
    growth = np.array([growth_rate(system, s) for s in speeds])
    logdec = np.array([np.min(whirl(system, s).log_decrements, initial=np.inf) for s in speeds])
    margin = np.array([instability_margin(system, s) for s in speeds])
    unstable = margin > 0
    regions = []
    i = 0
    while i < len(speeds):
        if not unstable[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(speeds) and unstable[j + 1]:
            j += 1
        start, end = speeds[i], speeds[j]
        f = lambda s: instability_margin(system, s)  # noqa: E731
        if refine and i > 0:
            start = brentq(f, speeds[i - 1], speeds[i], xtol=1e-9 * speeds[i])
        if refine and j + 1 < len(speeds):
            end = brentq(f, speeds[j], speeds[j + 1], xtol=1e-9 * speeds[j + 1])
        regions.append([float(start), float(end)])
        i = j + 1
    return {"speed_rad_s": speeds, "growth_rate_per_s": growth, "min_log_decrement": logdec, "regions_rad_s": regions}
