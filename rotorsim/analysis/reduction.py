"""Modal transform (Sec. 4, Eqs. 31-35)."""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from ..system import System


def modal_basis(system: System, speed: float, modes_per_plane: int) -> np.ndarray:
    """Transformation φ (n × 2r) of Eq. (33) from the per-plane problems at speed Ω (rad/s).

    Notes
    -----
    Eqs. (31)-(32) with the erratum of PAPER-NOTES: the basis of each plane comes
    from (k − Ω² n) φ = λ m φ, the plane's own blocks of K, N and M without the
    cross-plane terms, damping and gyroscopics; φᵀ m φ = I.  The lowest r modes
    of each plane are kept.
    """
    if system.basis is not None:
        raise ValueError("the system is already reduced; reduce the full system")
    h = system.half
    r = int(modes_per_plane)
    if not 1 <= r <= h:
        raise ValueError(f"modes per plane must be 1 .. {h} for this model, got {modes_per_plane}")
    K = system.K - speed**2 * system.N
    blocks = []
    for sl in (slice(0, h), slice(h, 2 * h)):
        k = 0.5 * (K[sl, sl] + K[sl, sl].T)
        m = 0.5 * (system.M[sl, sl] + system.M[sl, sl].T)
        _, phi = scipy.linalg.eigh(k, m, subset_by_index=[0, r - 1])
        blocks.append(phi)
    return scipy.linalg.block_diag(*blocks)


def reduce(system: System, basis: np.ndarray) -> System:
    """The reduced system of Eq. (34): every matrix φᵀ A φ, every load φᵀ Q.

    Evaluated at another speed with the same φ this is Eq. (35): φ serves as the
    Ritz basis at neighbouring speeds.
    """
    P = basis
    proj = {name: P.T @ getattr(system, name) @ P for name in ("M", "C", "G", "K", "D", "N", "H", "K_loss")}
    loads = {name: P.T @ getattr(system, name) for name in ("U", "V", "L_Y", "L_Z")}
    return dataclasses.replace(system, **proj, **loads, basis=P)


def reduced(system: System, speed: float, modes_per_plane: int) -> System:
    """Shortcut: :func:`reduce` with :func:`modal_basis` at speed Ω (rad/s)."""
    return reduce(system, modal_basis(system, speed, modes_per_plane))
