"""What a time-domain run is given: loads, external forces and the integrator settings."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

STANDARD_GRAVITY = (-9.80665, 0.0)

#: solve_ivp methods the general path may use.
IVP_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")
#: ``SolverSettings.method``: "auto" (the fastest accurate propagator per stretch, see
#: docs/time-integration.md), "exact" (the same, kept for old scenarios), or a solve_ivp
#: method forced throughout.
METHODS = ("auto", "exact", *IVP_METHODS)


class SimulationError(RuntimeError):
    """The integrator failed; the message names the time and speed."""


@dataclass(frozen=True)
class Force:
    """An external force at a user node, in the stationary frame.

    ``fy``, ``fz`` in N, or ``function(t) -> (fy, fz)`` for a force varying in time.
    """

    node: int
    fy: float = 0.0
    fz: float = 0.0
    function: Callable[[float], Sequence[float]] | None = None


@dataclass(frozen=True)
class Loads:
    """Loads of a run: gravity (stationary m/s², (0, 0) for none), unbalance on/off, forces."""

    gravity: tuple[float, float] = STANDARD_GRAVITY
    unbalance: bool = True
    forces: tuple[Force, ...] = ()


@dataclass(frozen=True)
class SolverSettings:
    """Integrator settings.

    Parameters
    ----------
    method : str
        "auto" (default): per stretch, the exact state transition at constant speed,
        Magnus step maps interpolated in speed where the speed changes (a speed table, a
        torque drive with a constant torque), and ``solve_ivp`` for the rest (anisotropic
        bearings, forces or torques given as functions of time); see
        docs/time-integration.md.  "exact" is the same.  Any ``solve_ivp`` method name
        forces that method throughout.
    rtol : float
        Relative tolerance: of the local error per step for the fast propagators (in the
        norm of docs/time-integration.md), of solve_ivp's local error otherwise.
    atol : float or None
        Absolute tolerance on displacements in the integrated coordinates (solve_ivp);
        None scales it from the static response so that it needs no tuning.
    segment : float
        Simulated time between checks of the amplitude limit, progress reports and
        log writes (s).
    ivp_method : str
        The solve_ivp method where solve_ivp integrates under ``method = "auto"``:
        "auto" picks Radau (implicit, with the analytic Jacobian) for a stiff model and
        DOP853 otherwise (:func:`rotorsim.timedomain.choice.ivp_method`), or a method name.
    """

    method: str = "auto"
    rtol: float = 1e-8
    atol: float | None = None
    segment: float = 0.1
    ivp_method: str = "auto"

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"solver method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.ivp_method not in ("auto", *IVP_METHODS):
            raise ValueError(f"ivp_method must be 'auto' or one of {', '.join(IVP_METHODS)}, got {self.ivp_method!r}")
        if not (0 < self.rtol < 1):
            raise ValueError(f"rtol must be between 0 and 1, got {self.rtol}")
        if self.segment <= 0:
            raise ValueError(f"segment must be > 0 s, got {self.segment}")

    @property
    def fast(self) -> bool:
        """True if the exact and Magnus propagators may be used where they apply."""
        return self.method in ("auto", "exact")
