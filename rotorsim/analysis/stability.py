"""Stability over a speed range: growth rates and instability regions, by the rotor's formulation.

Rotating-frame LTI: the eigenvalues of Eq. (27).  Stationary-frame LTI (axisymmetric rotor,
anisotropic bearings): those of :func:`rotorsim.analysis.stationary.state_matrix`.
Floquet (asymmetric rotor, anisotropic bearings): the exponents log(μ)/T of the monodromy
matrix over half a revolution (:func:`rotorsim.analysis.floquet.floquet`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from ..system import System
from . import floquet as _floquet
from . import stationary as _stationary
from .method import FLOQUET, ROTATING_LTI, STATIONARY_LTI, formulation, whirl_modes
from .modal import state_eigenvalues, state_matrix, whirl

#: Target error of the Floquet growth rates in the stability analyses (1/s): far below any
#: growth that matters (a time constant of almost 3 hours).
FLOQUET_GROWTH_TOL = 1e-4


def _eigenvalues(system: System, speed: float) -> np.ndarray:
    """Eigenvalues (or Floquet exponents) at speed Ω (rad/s), all of them."""
    system = system.at_speed(speed)
    kind = formulation(system)
    if kind == ROTATING_LTI:
        return state_eigenvalues(system, speed)[0]
    if kind == STATIONARY_LTI:
        return scipy.linalg.eigvals(_stationary.state_matrix(system, speed))
    return _floquet.floquet(system, speed, growth_tol=FLOQUET_GROWTH_TOL).exponents


def growth_rate(system: System, speed: float) -> float:
    """Largest real part of the eigenvalues (Floquet exponents) at speed Ω (rad/s), in 1/s.

    Positive means unstable.  All roots count, real ones included: between the two
    critical speeds of an asymmetric shaft the unstable root is real (divergence in
    rotating coordinates).
    """
    return float(np.max(_eigenvalues(system, speed).real))


#: A root counts as unstable when Re λ > MARGIN |λ| + FLOOR: undamped roots carry round-off
#: in their real part, which must not be mistaken for growth; FLOOR (1/s) is a time constant
#: of 11 days, far beyond any run.  (The bound ε‖A‖ is far too pessimistic for FE models.)
#: For Floquet exponents |λ| is taken with Im λ in (−Ω, Ω], and the multipliers' estimated
#: error (convergence / T) is added to the tolerance.
MARGIN = 1e-9
FLOOR = 1e-6


def instability_margin(system: System, speed: float) -> float:
    """max(Re λ − tolerance) over the roots: > 0 means unstable."""
    system = system.at_speed(speed)
    if formulation(system) == FLOQUET:
        r = _floquet.floquet(system, speed, growth_tol=FLOQUET_GROWTH_TOL, least_stable=True)
        lam = r.exponents
        return float(np.max(lam.real - MARGIN * np.abs(lam) - FLOOR - r.convergence))
    if formulation(system) == ROTATING_LTI:
        lam = scipy.linalg.eigvals(state_matrix(system, speed))
    else:
        lam = scipy.linalg.eigvals(_stationary.state_matrix(system, speed))
    return float(np.max(lam.real - MARGIN * np.abs(lam) - FLOOR))


def stability_map(system: System, speeds: np.ndarray, *, refine: bool = True) -> dict:
    """Growth rate and smallest log decrement at each speed, and the unstable intervals.

    Returns ``speed_rad_s``, ``growth_rate_per_s`` (max Re λ), ``min_log_decrement``
    (over whirl modes; rotating frame for a rotating-frame LTI rotor, stationary frame
    otherwise, ``log_decrement_frame``), ``regions_rad_s``: [start, end] pairs where a
    root grows (:func:`instability_margin` > 0), the ends located by root finding between
    grid points when ``refine``; ``method`` and ``convergence`` (Floquet: the largest
    estimated error over the speeds of the largest growth rate, and of any that could be the
    largest within its error, 1/s; else None).
    """
    speeds = np.asarray(speeds, dtype=float)
    kind = formulation(system.at_speed(speeds[0])) if speeds.size else formulation(system)
    growth, logdec, margin, conv, steps = [], [], [], [], []
    for s in speeds:
        sys_s = system.at_speed(s)
        if kind == FLOQUET:
            if s <= 0:
                raise ValueError("a Floquet stability map needs speeds > 0 (the period is π/Ω)")
            # Warm start from the previous speed's step count (halved when it had a wide margin:
            # half the steps multiply the error by up to 2⁶ after the extrapolation).
            start = 16 if not steps else (steps[-1] // 2 if conv[-1] < FLOQUET_GROWTH_TOL / 64 else steps[-1])
            r = _floquet.floquet(sys_s, s, growth_tol=FLOQUET_GROWTH_TOL, start_steps=max(start, 8), least_stable=True)
            modes = _floquet.floquet_modes(r)
            lam = r.exponents
            growth.append(float(lam.real.max()))
            logdec.append(float(np.min(modes.log_decrements("stationary"), initial=np.inf)))
            margin.append(float(np.max(lam.real - MARGIN * np.abs(lam) - FLOOR - r.convergence)))
            conv.append(r.convergence)
            steps.append(r.resolution)
            continue
        if kind == ROTATING_LTI:
            lam = state_eigenvalues(sys_s, s)[0]
            logdec.append(float(np.min(whirl(sys_s, s).log_decrements, initial=np.inf)))
        else:
            lam = scipy.linalg.eigvals(_stationary.state_matrix(sys_s, s))
            logdec.append(float(np.min(whirl_modes(sys_s, s).log_decrements("stationary"), initial=np.inf)))
        growth.append(float(lam.real.max()))
        margin.append(float(np.max(lam.real - MARGIN * np.abs(lam) - FLOOR)))
    growth, logdec, margin = np.array(growth), np.array(logdec), np.array(margin)
    unstable = margin > 0
    regions = []
    f = lambda s: instability_margin(system, s)  # noqa: E731
    i = 0
    while i < len(speeds):
        if not unstable[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(speeds) and unstable[j + 1]:
            j += 1
        start, end = speeds[i], speeds[j]
        if refine and i > 0:
            start = brentq(f, speeds[i - 1], speeds[i], xtol=1e-9 * speeds[i])
        if refine and j + 1 < len(speeds):
            end = brentq(f, speeds[j], speeds[j + 1], xtol=1e-9 * speeds[j + 1])
        regions.append([float(start), float(end)])
        i = j + 1
    method = kind
    if kind == FLOQUET:
        method = f"{FLOQUET} (monodromy over half a revolution, {min(steps)}-{max(steps)} Magnus steps, Richardson-extrapolated)"
    return {
        "speed_rad_s": speeds,
        "growth_rate_per_s": growth,
        "min_log_decrement": logdec,
        "regions_rad_s": regions,
        "method": method,
        "convergence": float(max(conv)) if conv else None,
        "log_decrement_frame": "rotating" if kind == ROTATING_LTI else "stationary",
    }
