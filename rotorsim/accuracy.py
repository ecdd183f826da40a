"""How far round-off can move the lowest natural frequency: first-order bounds, checked against 50 digits.

The lowest eigenvalue λ₁ = ω₁² of K q = λ M q (Ω = 0, symmetric part of K, the rigid-body
motions that no bearing resists left out) moves under round-off by an amount that depends on how
the round-off enters, so the estimate adds the two ways rotorsim incurs it:

- **componentwise**, in the entries: |δK| ≤ ε|K|, |δM| ≤ ε|M| (assembly's own round-off, and
  what a solver that is backward stable entry by entry incurs, as the Cholesky factor of a
  positive definite K is).  To first order |δλ| ≤ ε (|x|ᵀ|K||x| + λ |x|ᵀ|M||x|) / (xᵀMx) for the
  mode x, attained by the worst signs.  Stiff bearings hardly enter it (their huge entries meet
  the small bearing displacements of the mode); very short elements next to long ones do
  (their stiff entries meet the long ones' motion, a cancellation in Kx).
- **state space**, in the dense eigenvalues of Eq. (26) that
  :func:`rotorsim.analysis.modal.whirl` computes: forming M⁻¹K (componentwise in M) and LAPACK's
  geev, backward stable normwise on the balanced state matrix
  (:func:`state_space_bound`).  This part is dense, O(n³), and is estimated below
  :data:`STATE_SPACE_MAX_DOF` DOFs only.

Neither is the spread κ = λ_max/λ_min, which bounds what a solver backward stable only normwise
on K q = λ M q would incur (ε κ), and overstates rotorsim's errors by 1e7 .. 1e8 (medians)
on Jeffcott rotors with stiff bearings.  :data:`SAFETY_FACTOR` times their sum is the bound that
:func:`rotorsim.assembly.assemble` warns about; its calibration against the eigenvalues of the
same matrices in 50 digits is in docs/reliability.md and tests/test_hardening_numerics.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

#: Unit round-off of double precision (the ε of the bounds).
EPS = float(np.finfo(float).eps)
#: Factor on the sum of the first-order bounds that covers the solvers' constants: the actual
#: errors measured against 50-digit eigenvalues reach 81 times the first-order sum (dense whirl,
#: 1548 rotors; 15 for the critical speeds; 47 for the sparse paths on five 244-DOF models), see
#: :data:`rotorsim.assembly.ACCURACY_LIMIT` and docs/reliability.md.
SAFETY_FACTOR = 100.0
#: The state-space part is computed densely (O(n³)) only below this many DOFs: the size under
#: which the analyses' default paths are the dense ones (rotorsim.analysis._sparse.SPARSE_MIN_DOF),
#: whose own cost it stays below.  Larger models take the sparse paths, which the componentwise
#: part covers.
STATE_SPACE_MAX_DOF = 200


@dataclass(frozen=True)
class LowestModeAccuracy:
    """First-order round-off bounds on the relative error of the lowest natural frequency ω₁ (Ω = 0).

    Attributes
    ----------
    natural_frequency : float
        ω₁ = √λ₁ (rad/s) of K q = λ M q, from the inverse iteration.
    componentwise : float
        |δω₁/ω₁| under |δK| ≤ ε|K|, |δM| ≤ ε|M| (first order, no factor).
    state_space : float or None
        |δω₁/ω₁| of the dense eigenvalues of Eq. (26) (forming M⁻¹K, then LAPACK's geev; first
        order, no factor); None where not estimated (:data:`STATE_SPACE_MAX_DOF` DOFs or more).
    """

    natural_frequency: float
    componentwise: float
    state_space: float | None

    @property
    def bound(self) -> float:
        """:data:`SAFETY_FACTOR` times the sum of the parts estimated, capped at 1: the bound the warning states."""
        return float(min(SAFETY_FACTOR * (self.componentwise + (self.state_space or 0.0)), 1.0))


def band_times(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x for a symmetric A in LAPACK lower band storage ``ab``."""
    y = ab[0] * x
    for i in range(1, ab.shape[0]):
        y[i:] += ab[i, :-i] * x[:-i]
        y[:-i] += ab[i, :-i] * x[i:]
    return y


def componentwise_bound(ab_K: np.ndarray, ab_M: np.ndarray, x: np.ndarray, lam: float) -> float:
    """First-order bound on |δω/ω| for |δK| ≤ ε|K|, |δM| ≤ ε|M|: ε (|x|ᵀ|K||x| + λ|x|ᵀ|M||x|) / (2λ xᵀMx).

    ``ab_K``, ``ab_M``: the symmetric matrices in LAPACK lower band storage; ``x`` the mode, λ its eigenvalue.
    """
    ax = np.abs(x)
    spread = float(ax @ band_times(np.abs(ab_K), ax)) + lam * float(ax @ band_times(np.abs(ab_M), ax))
    return EPS * spread / (2.0 * lam * float(x @ band_times(ab_M, x)))


def state_space_bound(K: np.ndarray, M: np.ndarray, ab_M: np.ndarray, x: np.ndarray, lam: float) -> tuple[float, float]:
    """First-order bounds on |δω/ω| of the dense eigenvalues of Eq. (26): (forming M⁻¹K, LAPACK's geev).

    A = [[0, −M⁻¹K], [I, 0]] (whirl at Ω = 0 without damping), formed as
    :func:`rotorsim.analysis.modal.state_matrix` does: a solve with M, backward error
    |δM| ≲ ε|M| per column of K, so δλ ≤ ε |x|ᵀ|M||M⁻¹K||x| / (xᵀMx); then balanced as geev
    does (scipy.linalg.matrix_balance runs the same gebal) and reduced, backward error ε ‖B‖_F on
    the balanced B = T⁻¹AT, so |δs| ≤ ε ‖B‖_F ‖T⁻¹h‖ ‖Tᴴy‖ / |yᴴh| for s = jω and its right
    and left eigenvectors h = (s x, x), yᴴ = ((Mx)ᵀ, s (Mx)ᵀ).  ``K``, ``M`` dense (node order),
    ``ab_M`` M's band; O(n³) in the balancing and products, O(n² b) in the solve.
    """
    n = K.shape[0]
    chol_M = scipy.linalg.cholesky_banded(ab_M, lower=True, check_finite=False)
    P = scipy.linalg.cho_solve_banded((chol_M, True), K, check_finite=False)
    ax = np.abs(x)
    solve = EPS * float(ax @ (np.abs(M) @ (np.abs(P) @ ax))) / (2.0 * lam * float(x @ M @ x))
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = -P
    A[n:, :n] = np.eye(n)
    B, (scale, order) = scipy.linalg.matrix_balance(A, permute=True, scale=True, separate=True)
    s = 1j * math.sqrt(lam)
    h = np.concatenate([s * x, x])  # A h = s h
    a = M @ x
    y = np.concatenate([a, s * a]).conj()  # yᴴ A = s yᴴ
    # B = T⁻¹AT with T = Π D (Π the permutation, D = diag(scale)): T⁻¹h = D⁻¹ Πᵀh, Tᴴy = D Πᵀy.
    hb, yb = h[order] / scale, y[order] * scale
    overlap = abs(np.vdot(yb, hb)) * abs(s)
    if overlap == 0.0:
        return float(solve), math.inf
    return float(solve), EPS * float(np.linalg.norm(B) * np.linalg.norm(hb) * np.linalg.norm(yb)) / overlap
