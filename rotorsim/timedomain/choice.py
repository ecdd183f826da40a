"""What ``modes = "auto"`` keeps and what ``solver.ivp_method = "auto"`` picks (issue #16).

* **Modes by frequency.** The reduced model keeps, per plane, the modes whose natural
  frequency at rest (the per-plane problem of Eqs. 31-32 at Ω = 0) lies below the cutoff
  ω_cut = MODE_MARGIN × order × Ω_max, with Ω_max the highest speed of the run and order
  the highest excitation order seen in the stationary frame (1 for unbalance and
  stationary forces, 2 for gravity on a rotor whose stiffness or inertia differs between
  the planes), at least one; the static correction of the truncated modes is always
  added.  A mode kept far above the cutoff (:data:`FAR_ABOVE` × ω_cut) makes the reduced
  model stiff without making it more accurate: :func:`check_modes` warns.
* **The solve_ivp method by stiffness.** An explicit method's step is bounded by the
  highest natural frequency ω_max, an implicit one's by the accuracy of the motion at the
  frequencies that matter, ω_rel = max(3 Ω_max, ω_low).  Above a stiffness ratio
  ω_max/ω_rel of :data:`STIFF_RATIO`, Radau with the analytic Jacobian is used, else DOP853.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

#: Margin of the mode cutoff over the highest excitation frequency.
MODE_MARGIN = 2.0
#: A kept mode above this multiple of the cutoff is warned about.
FAR_ABOVE = 10.0
#: Stiffness ratio ω_max/ω_rel above which the general integrator is implicit (Radau).  The
#: Table 3 rotor's full model is at 14 (DOP853 is faster there), a Jeffcott rotor on a stiff
#: light shaft at 1e3 (DOP853 takes minutes, Radau a second).
STIFF_RATIO = 50.0


class ModeSelectionWarning(UserWarning):
    """A reduced model keeps a mode far above the frequencies the run excites."""


def excitation_order(system, loads) -> int:
    """Highest stationary-frame excitation order of a run: 2 for gravity on an asymmetric rotor, else 1."""
    if any(loads.gravity) and _asymmetric(system):
        return 2
    return 1


def _asymmetric(system) -> bool:
    rotor = system.rotor
    if rotor is None:
        return True
    return any(e.Iy != e.Iz for e in rotor.elements) or any(d.Iy != d.Iz or d.Iyz for d in rotor.disks)


def plane_frequencies(system, count: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies at rest (rad/s, ascending) of each plane's problem (k, m) of Eqs. (31)-(32)."""
    from ..analysis._sparse import sparse_matrices, use_sparse

    h = system.half
    out = []
    S = sparse_matrices(system)
    for sl in (slice(0, h), slice(h, 2 * h)):
        k = S.K[sl, sl]
        m = S.M[sl, sl]
        k, m = 0.5 * (k + k.T), 0.5 * (m + m.T)
        if use_sparse(system) and count is not None and count + 8 < h:
            lam = scipy.sparse.linalg.eigsh(k.tocsc(), k=count, M=m.tocsc(), sigma=-1.0, which="LM", return_eigenvectors=False)
        else:
            lam = scipy.linalg.eigh(k.toarray(), m.toarray(), eigvals_only=True)
        out.append(np.sort(np.sqrt(np.abs(lam))))
    return out[0], out[1]


def mode_cutoff(system, max_speed: float, loads) -> float:
    """ω_cut (rad/s) of :func:`auto_modes`."""
    return MODE_MARGIN * excitation_order(system, loads) * abs(max_speed)


def auto_modes(system, max_speed: float, loads) -> int:
    """Modes per plane of ``modes = "auto"``: every per-plane mode below the cutoff, at least one."""
    cut = mode_cutoff(system, max_speed, loads)
    count = None
    if system.half > 400:  # large models: look at the lowest few only
        count = 40
    fy, fz = plane_frequencies(system, count)
    r = max(int(np.sum(fy <= cut)), int(np.sum(fz <= cut)), 1)
    if count is not None and r >= count:
        return max(r, auto_modes_dense_fallback(system, cut))
    return min(r, system.half)


def auto_modes_dense_fallback(system, cut: float) -> int:
    fy, fz = plane_frequencies(system, None)
    return max(int(np.sum(fy <= cut)), int(np.sum(fz <= cut)), 1)


def check_modes(system, modes: int, max_speed: float, loads) -> None:
    """Warn if an explicitly chosen ``modes`` keeps a mode far above the cutoff."""
    if not modes:
        return
    cut = mode_cutoff(system, max_speed, loads)
    if cut <= 0:
        return
    fy, fz = plane_frequencies(system, modes if system.half > 400 else None)
    top = max(fy[modes - 1], fz[modes - 1])
    if top > FAR_ABOVE * cut:
        keep = max(int(np.sum(fy <= cut)), int(np.sum(fz <= cut)), 1)
        warnings.warn(
            f"modes = {modes} keeps a mode at {top:.4g} rad/s ({top * 30 / math.pi:.4g} rpm), more than {FAR_ABOVE:g} times "
            f"the frequencies this run excites (cutoff {cut:.4g} rad/s = {MODE_MARGIN:g} x order "
            f"{excitation_order(system, loads)} x the top speed): it makes the model stiff without making it more "
            f"accurate; modes = 'auto' keeps {keep}",
            ModeSelectionWarning,
            stacklevel=3,
        )


def ivp_method(coords, kinematics=None) -> str:
    """The solve_ivp method for these coordinates: Radau above :data:`STIFF_RATIO`, else DOP853."""
    from ..profiles import SpeedTable, TorqueDrive

    if isinstance(kinematics, SpeedTable):
        top = kinematics.max_speed
    elif isinstance(kinematics, TorqueDrive):
        top = abs(kinematics.initial_speed)
    else:
        top = 0.0
    rel = max(3.0 * top, coords.lowest_frequency())
    return "Radau" if coords.highest_frequency() > STIFF_RATIO * rel else "DOP853"
