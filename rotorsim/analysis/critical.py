"""Major critical speeds (Eq. 41)."""

from __future__ import annotations

import numpy as np

from ..system import System
from .modal import lowest_undamped_whirl, undamped_whirl


def critical_speeds(system: System) -> np.ndarray:
    """Undamped major critical speeds (rad/s, ascending): (K − Ω² N) q_o = 0, Eq. (41).

    Notes
    -----
    At a major critical speed the whirl is synchronous, so the motion is constant
    in rotating coordinates (ω_r = 0).  As in the paper, ΩD and all damping are
    left out.  This is Eq. (30) at whirl ratio σ = 0.
    """
    return undamped_whirl(system, 0.0)


def lowest_critical_speeds(system: System, count: int, *, method: str = "auto") -> np.ndarray:
    """The ``count`` lowest of :func:`critical_speeds` (rad/s, ascending), Eq. (41).

    For a large model this solves for the lowest speeds only (sparse Lanczos, see
    :func:`rotorsim.analysis.modal.lowest_undamped_whirl`) instead of the whole dense
    generalised eigenvalue problem; ``method`` "auto", "dense" or "sparse".
    """
    return lowest_undamped_whirl(system, 0.0, count, method=method)
