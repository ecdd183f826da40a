"""Major critical speeds (Eq. 41)."""

from __future__ import annotations

import numpy as np

from ..system import System
from .modal import undamped_whirl


def critical_speeds(system: System) -> np.ndarray:
    """Undamped major critical speeds (rad/s, ascending): (K − Ω² N) q_o = 0, Eq. (41).

    Notes
    -----
    At a major critical speed the whirl is synchronous, so the motion is constant
    in rotating coordinates (ω_r = 0).  As in the paper, ΩD and all damping are
    left out.  This is Eq. (30) at whirl ratio σ = 0.
    """
    return undamped_whirl(system, 0.0)
