"""Sparse copies of a System's matrices, for the large-model paths of the analyses.

The finite-element matrices are banded (a shaft element couples two neighbouring
nodes; bearings and disks act at one node), so a model of n elements has O(n)
non-zeros while its dense arrays hold O(n²) entries.  The analyses solve dense
for small models (LAPACK on a few dozen DOFs is faster than any sparse machinery
and is the reference) and switch to these copies above :data:`SPARSE_MIN_DOF`.

The copies are made once per System (a scan of the dense arrays) and kept while
the System lives; a System's arrays are treated as immutable.
"""

from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..system import System

#: Models with at least this many DOFs (4 per finite-element node) take the sparse paths
#: (about 50 elements).  Below it the dense LAPACK paths are faster and are the reference.
SPARSE_MIN_DOF = 200

_NAMES = ("M", "C", "G", "K", "D", "N", "H", "K_loss")
_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def use_sparse(system: System, method: str = "auto") -> bool:
    """True if an analysis should take its sparse path: ``method`` "auto", "dense" or "sparse"."""
    if method not in ("auto", "dense", "sparse"):
        raise ValueError(f"method must be 'auto', 'dense' or 'sparse', got {method!r}")
    if method == "auto":
        return system.basis is None and system.ndof >= SPARSE_MIN_DOF
    return method == "sparse"


class SparseMatrices:
    """CSC copies of a System's M, C, G, K, D, N, H, K_loss, each made when first asked for.

    A full FE System couples only the DOFs of neighbouring nodes (elements join two nodes;
    disks and bearings sit at one), so the copy gathers that band, O(n), and checks by a
    count of the non-zeros that nothing lies outside it (else it converts the whole array).
    """

    def __init__(self, system: System):
        self._system = system
        self._pattern = None

    def _band(self):
        if self._pattern is None:
            s = self._system
            n_fe, h = s.n_fe_nodes, s.half
            node = np.arange(n_fe)
            dofs = np.stack([2 * node, 2 * node + 1, h + 2 * node, h + 2 * node + 1], axis=1)  # (nodes, 4)
            rows, cols = [], []
            for shift in (-1, 0, 1):
                a = node[(node + shift >= 0) & (node + shift < n_fe)]
                r, c = dofs[a], dofs[a + shift]
                rows.append(np.repeat(r, 4, axis=1).ravel())
                cols.append(np.tile(c, (1, 4)).ravel())
            self._pattern = (np.concatenate(rows), np.concatenate(cols))
        return self._pattern

    def __getattr__(self, name):
        if name not in _NAMES:
            raise AttributeError(name)
        A = getattr(self._system, name)
        if self._system.basis is None and A.shape == (self._system.ndof, self._system.ndof):
            rows, cols = self._band()
            values = A[rows, cols]
            if np.count_nonzero(values) == np.count_nonzero(A):
                out = scipy.sparse.csc_matrix((values, (rows, cols)), shape=A.shape)
                out.eliminate_zeros()
            else:
                out = scipy.sparse.csc_matrix(A)
        else:
            out = scipy.sparse.csc_matrix(A)
        setattr(self, name, out)
        return out


def sparse_matrices(system: System) -> SparseMatrices:
    """The sparse copies of ``system``'s matrices (made once per System, each on first use)."""
    hit = _cache.get(system)
    if hit is None:
        hit = _cache[system] = SparseMatrices(system)
    return hit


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
