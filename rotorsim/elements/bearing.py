"""Linear bearings (Sec. 2.3, Eq. 24)."""

from __future__ import annotations

import numpy as np

from ..model import Bearing

#: Generator of the frame rotation: d/dt R(θ) = Ω R(θ) J on (Y, Z).
J2 = np.array([[0.0, -1.0], [1.0, 0.0]])


def stationary_coefficients(bearing: Bearing, speed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Stationary-frame stiffness K_s (N/m) and damping C_s (N s/m) on (y, z) at spin speed Ω.

    The one place that gives a bearing's coefficients: the assembly takes them at
    ``speed = None`` (the nominal ones), the time domain at the current speed (rad/s)
    wherever :func:`is_speed_dependent` says they change with it.  Today's bearings
    have constant coefficients, so ``speed`` does not change the result.
    """
    K = np.array([[bearing.kyy, bearing.kyz], [bearing.kzy, bearing.kzz]])
    C = np.array([[bearing.cyy, bearing.cyz], [bearing.czy, bearing.czz]])
    return K, C


def rotating_coefficients(bearing: Bearing) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """C^b, K^b, D^b of Eq. (24) for an isotropic bearing, on (Y, Z) of the rotating frame.

    Notes
    -----
    With q_s = R(θ) q and q̇_s = R(θ)(q̇ + Ω J q), an isotropic K_s, C_s commute
    with R(θ), so the force in R is −K_s q − C_s q̇ − Ω C_s J q: C^b = C_s,
    K^b = K_s and D^b = C_s J = [[c_yz, −c], [c, c_yz]] (Eq. 24, sign as in PAPER-NOTES).
    Raises ValueError for an anisotropic bearing, whose rotating-frame
    coefficients are periodic in θ.
    """
    if not bearing.is_isotropic:
        raise ValueError(
            f"bearing at node {bearing.node} is anisotropic (kyy={bearing.kyy:g}, kzz={bearing.kzz:g}, "
            f"kyz={bearing.kyz:g}, kzy={bearing.kzy:g}, cyy={bearing.cyy:g}, czz={bearing.czz:g}): its "
            "rotating-frame coefficients are periodic, so constant-coefficient analyses do not apply"
        )
    K, C = stationary_coefficients(bearing)
    return C, K, C @ J2


def is_speed_dependent(bearing: Bearing) -> bool:
    """True if :func:`stationary_coefficients` changes with the speed for this bearing.

    The time domain evaluates such bearings at the current speed (and keeps the others'
    assembled blocks); constant-coefficient bearings return False.
    """
    return False


def split_isotropic(bearing: Bearing, speed: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split K_s and C_s at speed Ω into isotropic parts (commuting with rotations) and the rest.

    Returns (K_iso, C_iso, K_dev, C_dev); K_iso = ½(K + Jᵀ K J), which keeps the
    form [[a, b], [−b, a]].  The deviatoric part is periodic with 2θ in R.
    """
    K, C = stationary_coefficients(bearing, speed)
    K_iso = 0.5 * (K + J2.T @ K @ J2)
    C_iso = 0.5 * (C + J2.T @ C @ J2)
    return K_iso, C_iso, K - K_iso, C - C_iso
