"""An axisymmetric rotor on anisotropic bearings: the time-invariant model in the stationary frame.

Not in the paper, whose Eq. (24) assumes isotropic bearings.  In rotating coordinates
an anisotropic bearing has coefficients periodic in 2θ; in stationary coordinates it
is constant, and so is an axisymmetric rotor.  The stationary-frame equations follow
from the rotating-frame System (Eq. 25) by the frame rotation alone, so no element
matrix is written twice:

with q = T(θ)ᵀ q_s, T(θ) = exp(θ 𝒥) rotating every (Y, Z) and (Γ, B) pair
(𝒥 q = (−q_z, q_y)), q̇ = Tᵀ(q̇_s − Ω 𝒥 q_s) and q̈ = Tᵀ(q̈_s − 2Ω 𝒥 q̇_s − Ω² q_s) at
constant Ω.  When M, 𝒞 = C + ΩG and 𝒦 = K + ΩD − Ω²N commute with 𝒥 (every element
round, every disk with ρIy = ρIz, bearings' isotropic parts), premultiplying Eq. (25)
by T gives constant coefficients,

    M q̈_s + (𝒞 − 2Ω M𝒥) q̇_s + (𝒦 − Ω 𝒞𝒥 − Ω² M) q_s + [C_dev q̇_s + K_dev q_s]_bearings = T Q,

the bearings' deviatoric parts (stationary frame, :func:`rotorsim.elements.bearing.split_isotropic`)
added at their nodes.  For a point mass on an isotropic bearing this is m q̈ + c q̇ + k q.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..system import System


def times_J(X: np.ndarray, half: int) -> np.ndarray:
    """X 𝒥 for 𝒥 q = (−q_z, q_y) on the plane-wise DOF order (q_y = q[:half], q_z = q[half:])."""
    return np.concatenate([X[:, half:], -X[:, :half]], axis=1)


def J_times(X: np.ndarray, half: int) -> np.ndarray:
    """𝒥 X (rows)."""
    return np.concatenate([-X[half:], X[:half]], axis=0)


def commutes_with_rotation(system: System) -> bool:
    """True if the System's matrices are invariant under a rotation of the cross-section (𝒥 X = X 𝒥).

    Holds for a full (not reduced) model of an axisymmetric rotor; checked on the matrices
    so that a rotor built round by other means passes too.
    """
    if system.basis is not None:
        return False
    h = system.half
    for name in ("M", "C", "G", "K", "D", "N"):
        A = np.asarray(getattr(system, name))
        scale = np.max(np.abs(A)) if A.size else 0.0
        if scale and np.max(np.abs(J_times(A, h) - times_J(A, h))) > 1e-12 * scale:
            return False
    return True


def require_stationary_lti(system: System, analysis: str) -> None:
    """Raise ValueError unless the stationary-frame model of this module is time-invariant for ``system``."""
    if system.has_loss:
        raise ValueError(
            f"{analysis}: the 'complex' hysteresis model is defined by the whirl relative to the rotor, which "
            "is not one frequency on anisotropic bearings; use hysteresis = 'paper' or isotropic bearings"
        )
    if not commutes_with_rotation(system):
        raise ValueError(
            f"{analysis}: the stationary-frame model is time-invariant only for an axisymmetric rotor (round "
            "elements, disks with Iy = Iz) on the full model; this rotor needs the Floquet analysis"
        )


def stationary_matrices(system: System, speed: float, *, damping: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, C_s, K_s of the stationary-frame model at spin speed Ω (rad/s), bearings at Ω.

    ``damping=False`` drops every damping term (C, D and the bearings' C_dev), as Eq. (41)
    does, keeping the gyroscopic and Coriolis terms.
    """
    system = system.at_speed(speed)
    h = system.half
    M = np.asarray(system.M)
    C = np.asarray(system.C) if damping else np.zeros_like(M)
    D = np.asarray(system.D) if damping else np.zeros_like(M)
    damp = C + speed * np.asarray(system.G)
    stiff = np.asarray(system.K) + speed * D - speed**2 * np.asarray(system.N)
    C_s = damp - 2.0 * speed * times_J(M, h)
    K_s = stiff - speed * times_J(damp, h) - speed**2 * M
    C_s, K_s = C_s.copy(), K_s.copy()
    for dofs, (K_dev, C_dev) in zip(system.bearing_dofs, system.bearing_deviatoric):
        ix = np.ix_(dofs, dofs)
        K_s[ix] += K_dev
        if damping:
            C_s[ix] += C_dev
    return M, C_s, K_s


def state_matrix(system: System, speed: float) -> np.ndarray:
    """First-order matrix of the stationary-frame model for h = {q̇_s, q_s} (the layout of Eq. 26)."""
    M, C_s, K_s = stationary_matrices(system, speed)
    n = M.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, :n] = -np.linalg.solve(M, C_s)
    A[:n, n:] = -np.linalg.solve(M, K_s)
    A[n:, :n] = np.eye(n)
    return A


def eigenpairs(system: System, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """All eigenvalues λ (1/s) and q-part eigenvectors of the stationary-frame model at Ω (rad/s).

    Im λ is the whirl speed seen from the stationary frame; each mode comes as a conjugate pair.
    """
    require_stationary_lti(system, "stationary-frame analysis")
    lam, vec = scipy.linalg.eig(state_matrix(system, speed))
    return lam, vec[system.ndof :]


def forward_share(q: np.ndarray, half: int, translations: np.ndarray | None = None) -> np.ndarray:
    """Share of forward whirl of complex stationary shapes (columns): motion Re(q e^{jωt}), ω > 0.

    y + jz = ½(q_y + j q_z) e^{jωt} + ½(q̄_y + j q̄_z) e^{−jωt}: the first part whirls forward.
    Translations only, as in :func:`rotorsim.analysis.modal._relative_direction`.
    """
    t = np.arange(0, half, 2) if translations is None else translations  # System.translations
    y, z = q[t], q[half + t]
    fwd = np.sum(np.abs(y + 1j * z) ** 2, axis=0)
    bwd = np.sum(np.abs(y - 1j * z) ** 2, axis=0)
    total = fwd + bwd
    return np.where(total > 0, fwd / np.where(total > 0, total, 1.0), 0.5)


def unbalance_response(system: System, speed: float) -> np.ndarray:
    """Complex amplitude Q_s of the steady unbalance response q_s(t) = Re(Q_s e^{jΩt}) (m, rad), at Ω (rad/s).

    Notes
    -----
    The rotating-frame load Ω² U (Eqs. 3, 20) turned into S at θ = Ωt is
    Re(Ω² (U_y + jU_z; −j(U_y + jU_z)) e^{jΩt}); the response solves
    (K_s − Ω² M + jΩ C_s) Q_s = F̂.  An anisotropic bearing makes the orbit elliptical: a
    forward and a backward 1× circle (:func:`orders_from_stationary`).
    """
    require_stationary_lti(system, "unbalance response")
    M, C_s, K_s = stationary_matrices(system, speed)
    h = system.half
    U = np.asarray(system.U)
    p = U[:h] + 1j * U[h:]
    F = speed**2 * np.concatenate([p, -1j * p])
    return np.linalg.solve(K_s - speed**2 * M + 1j * speed * C_s, F)


def gravity_sag(system: System, speed: float, gravity=(-9.80665, 0.0)) -> np.ndarray:
    """Static gravity deflection q_s (constant in S) at spin speed Ω (rad/s): K_s q_s = g_y L_Y + g_z L_Z.

    The loads L_Y, L_Z of a unit acceleration (Eqs. 4, 22) are those of the stationary axes
    at θ = 0, where the frames coincide.
    """
    require_stationary_lti(system, "gravity response")
    _, _, K_s = stationary_matrices(system, speed)
    return np.linalg.solve(K_s, np.asarray(system.gravity_load(0.0, gravity)))


def orders_from_stationary(Q: np.ndarray, half: int, order: int) -> dict[int, np.ndarray]:
    """Whirl circles of a stationary response Re(Q e^{j·order·Ωt}) on the complex coordinate y + jz:
    {order: ½(Q_y + jQ_z), −order: ½(Q̄_y + jQ̄_z)} per DOF pair; order 0 gives {0: Q_y + jQ_z}."""
    if order == 0:
        return {0: Q[:half] + 1j * Q[half:]}
    return {order: 0.5 * (Q[:half] + 1j * Q[half:]), -order: 0.5 * (np.conj(Q[:half]) + 1j * np.conj(Q[half:]))}


def undamped_synchronous(system: System, speed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues Ω² (complex, all) and shapes of the undamped synchronous whirl in S, bearings at ``speed``.

    Notes
    -----
    The stationary counterpart of Eq. (41): with every damping term dropped, a motion
    Re(Q e^{jΩt}) solves the stationary model when
    (K + K_dev) Q = Ω² (N + G𝒥 + 2M − jG + 2jM𝒥) Q, a linear eigenproblem in Ω² with a
    Hermitian right side.  For a forward shape (𝒥Q = jQ) it is Eq. (41), (K − Ω²N) Q = 0;
    for a backward one (𝒥Q = −jQ) Eq. (30) at σ = 2, the synchronous backward whirl.
    Anisotropic bearings couple the two, and both are excited by unbalance.
    """
    system = system if speed is None else system.at_speed(speed)
    require_stationary_lti(system, "critical speed analysis")
    h = system.half
    M, G, N, K = (np.asarray(getattr(system, k)) for k in ("M", "G", "N", "K"))
    K = K.copy()
    for dofs, (K_dev, _) in zip(system.bearing_dofs, system.bearing_deviatoric):
        K[np.ix_(dofs, dofs)] += K_dev
    B = N + times_J(G, h) + 2.0 * M - 1j * G + 2j * times_J(M, h)
    mu, vec = scipy.linalg.eig(K, B)
    return mu, vec
