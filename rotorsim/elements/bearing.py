"""Linear bearings (Sec. 2.3, Eq. 24), constant or tabulated against the spin speed.

Springs, dampers and rigid supports to ground, and a pedestal's support, are the same
element (a linear stationary-frame force on two DOFs y, z): they go through these
functions too, only their :attr:`~rotorsim.model.Bearing.kind` differs.
"""

from __future__ import annotations

import bisect
import dataclasses
from functools import lru_cache

import numpy as np
import scipy.sparse

from ..model import BEARING_COEFFICIENTS, Bearing, ModelError, ModelOptions, ShaftElement
from .shaft import shaft_matrices

#: Generator of the frame rotation: d/dt R(θ) = Ω R(θ) J on (Y, Z).
J2 = np.array([[0.0, -1.0], [1.0, 0.0]])


def _interpolation(bearing: Bearing, speed: float) -> tuple[int, float]:
    """Segment i and weight w of ``speed`` in the bearing's table: value = (1 − w) v_i + w v_(i+1)."""
    speeds = bearing.speeds
    if len(speeds) == 1:
        return 0, 0.0
    low, high = speeds[0], speeds[-1]
    if not low <= speed <= high:
        if bearing.extrapolation == "error":
            rpm = 30.0 / np.pi
            raise ValueError(
                f"{bearing.label}: spin speed {speed * rpm:.6g} rpm is outside its table "
                f"({low * rpm:.6g} .. {high * rpm:.6g} rpm); extend the table or set extrapolation = 'hold' or 'linear'"
            )
        if bearing.extrapolation == "hold":
            return (0, 0.0) if speed < low else (len(speeds) - 2, 1.0)
        i = 0 if speed < low else len(speeds) - 2  # "linear": the end segment extended
    else:
        i = min(bisect.bisect_right(speeds, speed) - 1, len(speeds) - 2)
    return i, (speed - speeds[i]) / (speeds[i + 1] - speeds[i])


@lru_cache(maxsize=512)
def _pchip(speeds: tuple[float, ...], values: tuple[float, ...]):
    """PCHIP interpolant of one coefficient table and its end slopes (for linear extrapolation)."""
    from scipy.interpolate import PchipInterpolator

    curve = PchipInterpolator(np.array(speeds), np.array(values), extrapolate=False)
    slope = curve.derivative()
    return curve, float(slope(speeds[0])), float(slope(speeds[-1]))


def _pchip_at(bearing: Bearing, speed: float) -> dict[str, float]:
    """The coefficients by PCHIP (Fritsch-Carlson) in the table; outside it as ``extrapolation`` says."""
    _interpolation(bearing, speed)  # raises outside the table with extrapolation = "error"
    low, high = bearing.speeds[0], bearing.speeds[-1]
    inside = min(max(speed, low), high)
    out = {}
    for name in BEARING_COEFFICIENTS:
        values = getattr(bearing, name)
        curve, slope_low, slope_high = _pchip(bearing.speeds, values)
        value = values[0] if inside == low else values[-1] if inside == high else float(curve(inside))
        if bearing.extrapolation == "linear" and speed != inside:
            # the end tangent, as ROSS extends its PCHIP tables
            value += (speed - inside) * (slope_low if speed < low else slope_high)
        out[name] = value
    return out


def coefficients_at(bearing: Bearing, speed: float | None = None) -> dict[str, float]:
    """The eight coefficients (kyy … czz) at spin speed Ω (rad/s), interpolated in a table
    (linearly, or by PCHIP with ``interpolation = "pchip"`` and more than two speeds)."""
    if not bearing.is_speed_dependent:
        return {name: float(getattr(bearing, name)) for name in BEARING_COEFFICIENTS}
    if speed is None:
        raise ValueError(f"{bearing.label} depends on the spin speed: give the speed to evaluate it at")
    if bearing.interpolation == "pchip" and len(bearing.speeds) > 2:
        return _pchip_at(bearing, float(speed))
    i, w = _interpolation(bearing, float(speed))
    out = {}
    for name in BEARING_COEFFICIENTS:
        v = getattr(bearing, name)
        out[name] = v[i] if w == 0.0 else (1.0 - w) * v[i] + w * v[i + 1]
    return out


def frozen(bearing: Bearing, speed: float | None = None) -> Bearing:
    """The constant bearing with the coefficients of ``bearing`` at spin speed Ω (rad/s)."""
    if not bearing.is_speed_dependent:
        return bearing
    return Bearing(node=bearing.node, **coefficients_at(bearing, speed), kind=bearing.kind)


def stationary_coefficients(bearing: Bearing, speed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Stationary-frame stiffness K_s (N/m) and damping C_s (N s/m) on (y, z) at spin speed Ω (rad/s).

    ``speed`` may be omitted for a bearing with constant coefficients; a tabulated one is
    interpolated at Ω as its ``interpolation`` says (outside its table as its ``extrapolation`` says).
    """
    c = coefficients_at(bearing, speed)
    K = np.array([[c["kyy"], c["kyz"]], [c["kzy"], c["kzz"]]])
    C = np.array([[c["cyy"], c["cyz"]], [c["czy"], c["czz"]]])
    return K, C


def rotating_coefficients(bearing: Bearing, speed: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """C^b, K^b, D^b of Eq. (24) for an isotropic bearing at spin speed Ω, on (Y, Z) of the rotating frame.

    Notes
    -----
    With q_s = R(θ) q and q̇_s = R(θ)(q̇ + Ω J q), an isotropic K_s, C_s commute
    with R(θ), so the force in R is −K_s q − C_s q̇ − Ω C_s J q: C^b = C_s,
    K^b = K_s and D^b = C_s J = [[c_yz, −c], [c, c_yz]] (Eq. 24, sign as in PAPER-NOTES).
    Raises ValueError for an anisotropic bearing, whose rotating-frame
    coefficients are periodic in θ.
    """
    if not bearing.is_isotropic:
        c = coefficients_at(bearing, speed) if (speed is not None or not bearing.is_speed_dependent) else None
        shown = ", ".join(f"{k}={c[k]:g}" for k in ("kyy", "kzz", "kyz", "kzy", "cyy", "czz")) if c else "tabulated against speed"
        raise ValueError(
            f"{bearing.label} is anisotropic ({shown}): its rotating-frame coefficients are "
            "periodic, so constant-coefficient analyses do not apply"
        )
    K, C = stationary_coefficients(bearing, speed)
    return C, K, C @ J2


def is_speed_dependent(bearing: Bearing) -> bool:
    """True if :func:`stationary_coefficients` changes with the speed for this bearing (a table).

    The time domain evaluates such bearings at the current speed (and keeps the others'
    assembled blocks).
    """
    return bool(bearing.is_speed_dependent)


def split_isotropic(bearing: Bearing, speed: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split K_s and C_s at spin speed Ω into isotropic parts (commuting with rotations) and the rest.

    Returns (K_iso, C_iso, K_dev, C_dev); K_iso = ½(K + Jᵀ K J), which keeps the
    form [[a, b], [−b, a]].  The deviatoric part anticommutes with J, so in R it is
    periodic with 2θ (:func:`deviatoric_in_rotating_frame`).
    """
    K, C = stationary_coefficients(bearing, speed)
    K_iso = 0.5 * (K + J2.T @ K @ J2)
    C_iso = 0.5 * (C + J2.T @ C @ J2)
    return K_iso, C_iso, K - K_iso, C - C_iso


def deviatoric_in_rotating_frame(K_dev: np.ndarray, C_dev: np.ndarray, theta, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Rotating-frame stiffness and damping (2 × 2, or (…, 2, 2) for an array of θ) of a bearing's
    deviatoric part at spin angle θ and speed Ω: the force on (Y, Z) is −K_R q − C_R q̇.

    Notes
    -----
    Not in the paper (Eq. 24 is isotropic).  With q_s = R(θ) q and q̇_s = R(θ)(q̇ + Ω J q),
    the force −Rᵀ(K_dev q_s + C_dev q̇_s) gives C_R = Rᵀ C_dev R and
    K_R = Rᵀ K_dev R + Ω Rᵀ C_dev R J; for a deviatoric part Rᵀ X R = X R(2θ), periodic
    with half a revolution.
    """
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    R = np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)
    Rt = np.swapaxes(R, -1, -2)
    C_R = Rt @ C_dev @ R
    return Rt @ K_dev @ R + speed * (C_R @ J2), C_R


def _table_speed(bearing: Bearing, speed: float | None) -> float | None:
    """The speed a bearing's table is evaluated at for the assembled matrices: ``speed`` clipped to it."""
    if not bearing.is_speed_dependent:
        return None
    return min(max(speed, bearing.speeds[0]), bearing.speeds[-1])


def bearing_blocks(bearing: Bearing, speed: float | None):
    """(C^b, K^b, D^b, K_dev, C_dev) of a bearing for the assembled matrices at ``speed`` (rad/s).

    Eq. (24) on the isotropic part of the stationary coefficients (rotating-frame C, K, D);
    the deviatoric rest (stationary frame) is periodic with 2θ in R and is kept apart.
    """
    K_iso, C_iso, K_dev, C_dev = split_isotropic(bearing, _table_speed(bearing, speed))
    iso = Bearing.isotropic(bearing.node, K_iso[0, 0], C_iso[0, 0], K_iso[0, 1], C_iso[0, 1])
    Cb, Kb, Db = rotating_coefficients(iso)
    return Cb, Kb, Db, K_dev, C_dev


def with_bearings_at(system, speed: float):
    """The system with its speed-dependent bearings re-evaluated at spin speed Ω (rad/s).

    Only the bearing blocks change (projected on the basis of a reduced system): the blocks
    at Ω replace those the system holds (``system.bearing_blocks``, else the ones at its
    ``bearing_speed``); the bearings' tables apply at Ω without clipping (their
    ``extrapolation`` decides outside).  The matrices of a full system stay sparse.
    """
    if system.bearing_speed is None:
        return system
    P = system.basis
    full = P is None
    if full:
        C, K, D = (system.sparse.C.tolil(), system.sparse.K.tolil(), system.sparse.D.tolil())
    else:
        C, K, D = (np.array(A, dtype=float, copy=True) for A in (system.C, system.K, system.D))
    held = system.bearing_blocks
    peds = system.bearing_pedestal_dofs or (None,) * len(system.bearings)
    dev, blocks = [], []
    for j, (bearing, dofs, old_dev) in enumerate(zip(system.bearings, system.bearing_dofs, system.bearing_deviatoric)):
        old = held[j] if held is not None else bearing_blocks(bearing, system.bearing_speed)[:3]
        if not bearing.is_speed_dependent:
            dev.append(old_dev)
            blocks.append(tuple(old))
            continue
        K_iso, C_iso, K_dev, C_dev = split_isotropic(bearing, speed)
        iso = Bearing.isotropic(bearing.node, K_iso[0, 0], C_iso[0, 0], K_iso[0, 1], C_iso[0, 1])
        new = rotating_coefficients(iso)
        # The motion the bearing sees: the shaft's, or relative to its pedestal, q_shaft − q_p.
        ped = peds[j]
        idx = dofs if ped is None else np.concatenate([dofs, ped])
        for A, a_old, a_new in zip((C, K, D), old, new):
            delta = a_new - a_old
            if ped is not None:
                delta = np.block([[delta, -delta], [-delta, delta]])
            if full:
                ix = np.ix_(idx, idx)
                A[ix] = A[ix].toarray() + delta
            else:
                A += P[idx].T @ delta @ P[idx]
        dev.append((K_dev, C_dev))
        blocks.append(tuple(new))
    # The pedestals' supports to ground follow the bearings and are constant.
    dev += system.bearing_deviatoric[len(dev) :]
    if held is not None:
        blocks += held[len(blocks) :]
    if full:
        C, K, D = (scipy.sparse.csc_matrix(A) for A in (C, K, D))
        others = {name: getattr(system.sparse, name) for name in ("M", "G", "N", "H", "K_loss")}
    else:
        others = {name: getattr(system, name) for name in ("M", "G", "N", "H", "K_loss")}
    return dataclasses.replace(
        system,
        C=C,
        K=K,
        D=D,
        **others,
        bearing_deviatoric=tuple(dev),
        bearing_blocks=tuple(blocks),
        bearing_speed=float(speed),
    )


#: A rigid support is a spring this many times stiffer than the stiffest translational diagonal
#: entry (12 EI / (ℓ³ (1 + φ))) of the finite elements next to its node; see :func:`rigid_support`.
RIGID_STIFFNESS_FACTOR = 1e3


def rigid_stiffness(elements: tuple[ShaftElement, ...], node: int, options: ModelOptions = ModelOptions()) -> float:
    """Stiffness (N/m) that stands for a rigid support at 1-based ``node`` of the shaft ``elements``.

    Notes
    -----
    A penalty, not a constraint: the DOF stays, so the layout of Eq. (25) and every analysis
    are unchanged.  The stiffness is :data:`RIGID_STIFFNESS_FACTOR` times the largest
    translational diagonal entry (Y and Z at the node's end: K^e[0, 0], K^e[4, 4] or
    K^e[2, 2], K^e[6, 6]) of the finite elements touching the node (Eq. 12; 12 EI / (ℓ³ (1 + φ)) for a uniform element).  The support's
    own deflection is then about 1e-3 of the adjacent element's, which moves the natural
    frequencies by a relative ~1e-3 (ℓ/L)³ for elements of length ℓ on a span L (1.6e-5 for a
    Jeffcott shaft of four elements, ~1e-7 with twenty: tests/test_support_elements.py), while
    the eigenvalue spread of K q = λ M q grows by at most the same factor (the paper's rotors:
    ×30 and ×11) and the round-off bound on the lowest frequency stays far below
    :data:`rotorsim.assembly.ACCURACY_LIMIT` (2.5e-9 and 8.2e-10), where a "very large"
    number such as 1e20 N/m would add ten decades.
    """
    if not 1 <= node <= len(elements) + 1:
        raise ModelError(f"rigid support at node {node}: nodes are 1 .. {len(elements) + 1} for this shaft")
    touching = []
    if node >= 2:
        touching.append((elements[node - 2].split()[-1], (2, 6)))  # its right end
    if node <= len(elements):
        touching.append((elements[node - 1].split()[0], (0, 4)))  # its left end
    diag = [shaft_matrices(e, options).K[i, i] for e, rows in touching for i in rows]
    return RIGID_STIFFNESS_FACTOR * max(diag)


def rigid_support(elements: tuple[ShaftElement, ...], node: int, options: ModelOptions = ModelOptions()) -> Bearing:
    """A rigid (pinned: translations held, rotations free) support at ``node``, as a very stiff isotropic spring.

    The stiffness is :func:`rigid_stiffness` (its Notes say how it is chosen and why).
    """
    k = rigid_stiffness(elements, node, options)
    return Bearing(node=node, kyy=k, kzz=k, kind="rigid support")
