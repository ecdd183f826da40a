"""Sparse access to a System's matrices, for the large-model paths of the analyses.

The finite-element matrices are banded (a shaft element couples two neighbouring
nodes; bearings and disks act at one node), so a model of n elements has O(n)
non-zeros.  The System holds them sparse (``system.sparse``); the analyses solve
dense for small models (LAPACK on a few dozen DOFs is faster than any sparse
machinery and is the reference) and take the sparse matrices above
:data:`SPARSE_MIN_DOF`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..system import SparseView, System

#: Models with at least this many DOFs (4 per finite-element node) take the sparse paths
#: (about 50 elements).  Below it the dense LAPACK paths are faster and are the reference.
SPARSE_MIN_DOF = 200


def use_sparse(system: System, method: str = "auto") -> bool:
    """True if an analysis should take its sparse path: ``method`` "auto", "dense" or "sparse"."""
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    if method == "auto":
        return system.basis is None and system.ndof >= SPARSE_MIN_DOF
    return method == "sparse"


def sparse_matrices(system: System) -> SparseView:
    """``system.sparse``: the CSC matrices M, C, G, K, D, N, H, K_loss (no dense array is made)."""
    return system.sparse


def start_vector(size: int) -> np.ndarray:
    """A fixed ARPACK start vector, so that repeated runs give identical results."""
    return np.cos(np.arange(size) * 0.7) + 1.5


def symmetric_factor(A):
    """Sparse LDLᵀ-like factorisation of a symmetric matrix: LU with a symmetric fill-reducing
    ordering and diagonal pivots only, so that U's diagonal holds the pivots D; None if that
    failed (a zero pivot, or SuperLU had to pivot off the diagonal)."""
    try:
        lu = scipy.sparse.linalg.splu(
            scipy.sparse.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
    except RuntimeError:
        return None
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return None
    return lu


def symmetric_negative_pivots(lu) -> int:
    """Number of negative eigenvalues of the factored symmetric matrix (Sylvester's law of inertia)."""
    return int(np.count_nonzero(lu.U.diagonal().real < 0))
