"""Modal transform (Sec. 4, Eqs. 31-35)."""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg
import scipy.sparse.linalg

from ..system import System
from ._sparse import sparse_matrices, start_vector, symmetric_factor, symmetric_negative_pivots, use_sparse

#: Largest model (DOFs) the reduction solves densely when the sparse path cannot confirm its modes:
#: the dense K, M, N of 12000 DOFs take 3.2 GiB.
DENSE_MAX_DOF = 12000


def modal_basis(system: System, speed: float, modes_per_plane: int) -> np.ndarray:
    """Transformation φ (n × 2r) of Eq. (33) from the per-plane problems at speed Ω (rad/s).

    Notes
    -----
    Eqs. (31)-(32) with the erratum of PAPER-NOTES: the basis of each plane comes
    from (k − Ω² n) φ = λ m φ, the plane's own blocks of K, N and M without the
    cross-plane terms, damping and gyroscopics; φᵀ m φ = I.  The lowest r modes
    of each plane are kept.

    Large models (:data:`rotorsim.analysis._sparse.SPARSE_MIN_DOF` DOFs on) solve the
    banded per-plane problems by sparse shift-invert Lanczos instead of the dense
    eigh, and confirm by Sylvester's law of inertia that the r found are the lowest r
    (else the dense path is taken).
    """
    if system.basis is not None:
        raise ValueError("the system is already reduced; reduce the full system")
    h = system.half
    r = int(modes_per_plane)
    if not 1 <= r <= h:
        raise ValueError(f"modes per plane must be 1 .. {h} for this model, got {modes_per_plane}")
    if use_sparse(system) and r + 8 < h:
        blocks = _sparse_plane_bases(system, speed, r)
        if blocks is not None:
            return scipy.linalg.block_diag(*blocks)
    if system.ndof > DENSE_MAX_DOF:
        need = 3 * system.ndof**2 * 8 / 2**30
        raise ValueError(
            f"the sparse eigensolver could not confirm the lowest {r} modes per plane at {speed:.6g} rad/s, and the "
            f"dense solve of this {system.ndof}-DOF model would need about {need:.0f} GiB; a coarser mesh "
            f"(fewer subdivisions) gives the same low modes"
        )
    K = system.K - speed**2 * system.N
    blocks = []
    for sl in (slice(0, h), slice(h, 2 * h)):
        k = 0.5 * (K[sl, sl] + K[sl, sl].T)
        m = 0.5 * (system.M[sl, sl] + system.M[sl, sl].T)
        _, phi = scipy.linalg.eigh(k, m, subset_by_index=[0, r - 1])
        blocks.append(phi)
    return scipy.linalg.block_diag(*blocks)


def _sparse_plane_bases(system: System, speed: float, r: int):
    """The lowest r modes of each plane's (k − Ω² n, m) by sparse shift-invert; None if not confirmed."""
    S = sparse_matrices(system)
    h = system.half
    K = (S.K - speed**2 * S.N).tocsc()
    M = S.M.tocsc()
    blocks = []
    for sl in (slice(0, h), slice(h, 2 * h)):
        k = K[sl, sl]
        k = (0.5 * (k + k.T)).tocsc()
        m = M[sl, sl]
        m = (0.5 * (m + m.T)).tocsc()
        # For physical inertias −m ≤ n ≤ m and k ≥ 0, so every eigenvalue is ≥ −Ω²: a shift
        # below that makes "nearest the shift" the same as "lowest"; the inertia count
        # below checks it.
        # The pivots of a very fine mesh (entries spanning ~1e19 at 20000 elements) can come out
        # negative by round-off at the first shift: deeper shifts make k − σ m more dominant.
        for depth in (1.0, 10.0, 100.0):
            sigma = -depth * (1.1 * speed**2 + 1.0)
            factor = symmetric_factor(k - sigma * m)
            if factor is not None and symmetric_negative_pivots(factor) == 0:
                break
        else:
            return None
        op_inverse = scipy.sparse.linalg.LinearOperator((h, h), matvec=factor.solve, dtype=float)
        try:
            lam, phi = scipy.sparse.linalg.eigsh(
                k, k=r + 1, M=m, sigma=sigma, which="LM", OPinv=op_inverse, v0=start_vector(h), tol=1e-12
            )
        except scipy.sparse.linalg.ArpackNoConvergence:
            return None
        order = np.argsort(lam)
        lam, phi = lam[order], phi[:, order]
        cut = 0.5 * (lam[r - 1] + lam[r])
        counter = symmetric_factor(k - cut * m)
        if not lam[r] > lam[r - 1] or counter is None or symmetric_negative_pivots(counter) != r:
            return None
        phi = phi[:, :r]
        phi = phi / np.sqrt(np.einsum("ij,ij->j", phi, m @ phi))
        blocks.append(phi)
    return blocks


def reduce(system: System, basis: np.ndarray) -> System:
    """The reduced system of Eq. (34): every matrix φᵀ A φ, every load φᵀ Q.

    Evaluated at another speed with the same φ this is Eq. (35): φ serves as the
    Ritz basis at neighbouring speeds.
    """
    P = basis
    S = system.sparse
    proj = {name: P.T @ (getattr(S, name) @ P) for name in ("M", "C", "G", "K", "D", "N", "H", "K_loss")}
    loads = {name: P.T @ getattr(system, name) for name in ("U", "V", "L_Y", "L_Z")}
    return dataclasses.replace(system, **proj, **loads, basis=P)


def reduced(system: System, speed: float, modes_per_plane: int) -> System:
    """Shortcut: :func:`reduce` with :func:`modal_basis` at speed Ω (rad/s)."""
    return reduce(system, modal_basis(system, speed, modes_per_plane))
