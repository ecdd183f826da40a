"""Which formulation a rotor needs, and the whirl analysis that dispatches on it.

- **rotating-frame LTI**: every bearing isotropic (Eq. 24): Eq. (25) has constant
  coefficients in rotating coordinates, whatever the rotor (Eqs. 26-29).
- **stationary-frame LTI**: an axisymmetric rotor on anisotropic or cross-coupled
  bearings: constant coefficients in stationary coordinates (:mod:`.stationary`).
- **Floquet**: an asymmetric rotor on anisotropic bearings: periodic coefficients in
  either frame, period half a revolution (:mod:`.floquet`, :mod:`.harmonic`).

Speed-dependent bearings are evaluated at each analysis speed (:meth:`System.at_speed`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..system import System
from . import floquet as _floquet
from . import stationary as _stationary
from .modal import ROTATING_LTI, lowest_modes, whirl
from .modal import campbell as _campbell_rotating

STATIONARY_LTI = "stationary-frame LTI"
FLOQUET = "Floquet"


def formulation(system: System) -> str:
    """ROTATING_LTI, STATIONARY_LTI or FLOQUET for this system (see the module notes)."""
    if system.is_isotropic:
        return ROTATING_LTI
    if not system.has_loss and _stationary.commutes_with_rotation(system):
        return STATIONARY_LTI
    return FLOQUET


@dataclass(frozen=True)
class WhirlModes:
    """Damped modes at one speed, whichever the formulation, sorted by |stationary_rad_s|.

    Attributes
    ----------
    speed : float
        Ω (rad/s).
    method : str
        The formulation (:func:`formulation`), with the Floquet resolution.
    convergence : float or None
        Floquet only: estimated error of the multipliers (see :class:`.floquet.FloquetResult`).
    growth_rate : ndarray
        Re λ per mode (1/s).
    stationary_rad_s : ndarray
        Whirl speed seen from the stationary frame, signed (negative = backward); for a mode
        with several frequencies (Eq. 29, Floquet combs) the one carrying most of its motion.
    rotating_rad_s : ndarray
        The same relative to the rotating frame (≥ 0).
    forward_share : ndarray
        Share of the motion whirling forward in the stationary frame.
    forward_relative_share : ndarray
        Share whirling forward relative to the rotating frame.
    share : ndarray
        Share of the motion at ``stationary_rad_s`` (1 for a pure circle).
    """

    speed: float
    method: str
    convergence: float | None
    growth_rate: np.ndarray
    stationary_rad_s: np.ndarray
    rotating_rad_s: np.ndarray
    forward_share: np.ndarray
    forward_relative_share: np.ndarray
    share: np.ndarray

    def log_decrements(self, frame: str = "stationary") -> np.ndarray:
        """−2π Re λ / |ω| in the frame's frequency (inf where ω = 0)."""
        w = np.abs(self.stationary_rad_s if frame == "stationary" else self.rotating_rad_s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, -2.0 * np.pi * self.growth_rate / np.where(w > 0, w, 1.0), np.inf)

    def first(self, count: int) -> WhirlModes:
        k = slice(0, count)
        return WhirlModes(
            self.speed, self.method, self.convergence, self.growth_rate[k], self.stationary_rad_s[k],
            self.rotating_rad_s[k], self.forward_share[k], self.forward_relative_share[k], self.share[k],
        )  # fmt: skip


def _sorted(speed, method, convergence, g, ws, wr, fs, fr, share) -> WhirlModes:
    o = np.argsort(np.abs(ws), kind="stable")
    return WhirlModes(float(speed), method, convergence, g[o], ws[o], wr[o], fs[o], fr[o], share[o])


def _from_rotating(system: System, speed: float, count: int | None) -> WhirlModes:
    modes = whirl(system, speed) if count is None else lowest_modes(system, speed, count + 6)
    w = modes.whirl_speeds
    p = modes.forward_relative
    fwd_rel = p >= 0.5
    ws = np.where(fwd_rel, speed + w, speed - w)  # as Modes.stationary(), Eq. (29)
    fs = p * (speed + w > 0) + (1 - p) * (speed - w > 0)
    return _sorted(speed, ROTATING_LTI, None, modes.eigenvalues.real, ws, w, fs, p, np.maximum(p, 1 - p))


def _from_stationary(system: System, speed: float) -> WhirlModes:
    lam, q = _stationary.eigenpairs(system, speed)
    keep = lam.imag > 1e-9 * np.abs(lam) + 1e-12
    lam, q = lam[keep], q[:, keep]
    f = _stationary.forward_share(q, system.half, system.translations)
    w = lam.imag
    ws = np.where(f >= 0.5, w, -w)
    # Seen from R the forward part whirls at ω − Ω, the backward part at −ω − Ω (backward relative).
    wr = np.where(f >= 0.5, np.abs(w - speed), w + speed)
    fr = f * (w > speed)
    return _sorted(speed, STATIONARY_LTI, None, lam.real, ws, wr, f, fr, np.maximum(f, 1 - f))


def _from_floquet(system: System, speed: float, tol: float, steps: int | None) -> WhirlModes:
    result = _floquet.floquet(system, speed, tol=tol, steps=steps)
    m = _floquet.floquet_modes(result)
    method = f"{FLOQUET} (monodromy over half a revolution, {result.resolution} Magnus steps, Richardson-extrapolated)"
    return WhirlModes(
        float(speed), method, result.convergence, m.growth_rate, m.stationary_rad_s, m.rotating_rad_s,
        m.forward_share, m.forward_relative_share, m.stationary_share,
    )  # fmt: skip


def whirl_modes(
    system: System, speed: float, *, count: int | None = None, tol: float = 1e-9, steps: int | None = None
) -> WhirlModes:
    """Damped whirl speeds and growth rates at spin speed Ω (rad/s) by the rotor's formulation.

    Parameters
    ----------
    count : int, optional
        Rotating-frame LTI only: solve for about this many lowest modes (sparse for large
        models); the others always return all.
    tol, steps : Floquet resolution (see :func:`rotorsim.analysis.floquet.floquet`).
    """
    system = system.at_speed(speed)
    kind = formulation(system)
    if kind == ROTATING_LTI:
        return _from_rotating(system, speed, count)
    if kind == STATIONARY_LTI:
        return _from_stationary(system, speed)
    return _from_floquet(system, speed, tol, steps)


def campbell(system: System, speeds: np.ndarray, n_modes: int = 8) -> dict:
    """Campbell diagram in the formulation the rotor needs: tracked branches of
    :func:`rotorsim.analysis.modal.campbell` for a rotating-frame LTI rotor, else
    :func:`campbell_sorted`."""
    if formulation(system) == ROTATING_LTI:
        return _campbell_rotating(system, speeds, n_modes)
    return campbell_sorted(system, speeds, n_modes)


def campbell_sorted(system: System, speeds: np.ndarray, n_modes: int = 8, *, tol: float = 1e-7) -> dict:
    """Campbell data of a stationary-frame LTI or Floquet rotor: the lowest ``n_modes`` at each speed.

    The branches are sorted by |stationary whirl speed| at each speed, not tracked (where two
    cross, the columns swap).  A Floquet rotor's combination resonances show as branches that
    lock together (equal frequencies, growth rates splitting) over an instability band.
    Keys as :func:`rotorsim.analysis.modal.campbell`, log decrements in the stationary
    frame, plus ``growth_rate_per_s``, ``share`` (of the motion at the frequency shown),
    ``method`` and ``convergence`` (largest Floquet estimate over the speeds, else None).
    """
    speeds = np.asarray(speeds, dtype=float)
    shape = (len(speeds), n_modes)
    out = {
        k: np.full(shape, np.nan) for k in ("stationary_rad_s", "rotating_rad_s", "log_decrements", "growth_rate_per_s", "share")
    }
    methods, conv = set(), []
    for i, speed in enumerate(speeds):
        if speed <= 0 and formulation(system.at_speed(max(speed, 0.0))) == FLOQUET:
            speed = 1e-6 * max(speeds.max(), 1.0)  # the period π/Ω needs Ω > 0; standstill is the limit
        m = whirl_modes(system, speed, tol=tol).first(n_modes)
        k = len(m.stationary_rad_s)
        out["stationary_rad_s"][i, :k] = m.stationary_rad_s
        out["rotating_rad_s"][i, :k] = m.rotating_rad_s
        out["log_decrements"][i, :k] = m.log_decrements("stationary")
        out["growth_rate_per_s"][i, :k] = m.growth_rate
        out["share"][i, :k] = m.share
        methods.add(m.method.split(" (")[0])
        if m.convergence is not None:
            conv.append(m.convergence)
    out["speed_rad_s"] = speeds
    out["method"] = ", ".join(sorted(methods))
    out["convergence"] = max(conv) if conv else None
    out["tracking"] = "sorted by |stationary whirl speed| at each speed"
    out["log_decrement_frame"] = "stationary"
    return out
