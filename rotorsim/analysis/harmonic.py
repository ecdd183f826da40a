"""Steady periodic response of an asymmetric rotor on anisotropic bearings by harmonic balance.

Not in the paper, whose Eqs. (36)-(39) hold for isotropic bearings.  In rotating
coordinates (Eq. 25) the unbalance load is constant and gravity turns at 1×; an
anisotropic bearing's deviatoric part couples harmonic h of the response to h ± 2
(:func:`rotorsim.elements.bearing.deviatoric_in_rotating_frame`: it turns with 2θ).  The
steady response to a load family is therefore

    q(t) = Σ_h Q_h e^{jhΩt},  h ∈ {0, ±2, ±4, …} (unbalance) or {±1, ±3, …} (gravity),

with Q_−h = conj(Q_h), and harmonic balance gives for each h

    [K + ΩD − Ω²N − (hΩ)² M + jhΩ (C + ΩG)] Q_h + Σ_b P_bᵀ Σ_k (K_k + j(h − k)Ω C_k) P_b Q_(h−k) = F_h,

K_k, C_k the Fourier coefficients (k = ±2) of the bearings' rotating-frame K_R(θ), C_R(θ).
The truncation |h| ≤ H is raised until the response settles.  In the stationary frame a
rotating-frame harmonic h is a whirl circle of order h + 1 (Eq. 29 at ω_r = hΩ):
y + jz = Σ_h (Q_h,Y + j Q_h,Z) e^{j(h+1)Ωt}, so unbalance gives the odd orders ±1×, ±3× …
and gravity the static sag and the even orders ±2×, ±4× … (negative = backward).

For isotropic bearings the harmonics decouple and this is Eqs. (36) and (39) exactly; for
an axisymmetric rotor on anisotropic bearings the family closes at |h| ≤ 2 (the forward
and backward 1× of the stationary-frame model).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..elements.bearing import deviatoric_in_rotating_frame
from ..system import System

STANDARD_GRAVITY = (-9.80665, 0.0)


def bearing_harmonics(K_dev: np.ndarray, C_dev: np.ndarray, speed: float) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Fourier coefficients {k: (K_k, C_k)} of a bearing's K_R(θ), C_R(θ) = Σ_k (K_k, C_k) e^{jkθ}.

    By the DFT of 8 samples over a revolution, exact for the harmonics k = 0, ±2 that occur
    (the formula stays in :func:`rotorsim.elements.bearing.deviatoric_in_rotating_frame`).
    """
    samples = 8
    thetas = 2.0 * np.pi * np.arange(samples) / samples
    K_R, C_R = deviatoric_in_rotating_frame(K_dev, C_dev, thetas, speed)
    Kc = np.fft.fft(K_R, axis=0) / samples
    Cc = np.fft.fft(C_R, axis=0) / samples
    out = {}
    for k in (-2, 0, 2):
        Kk, Ck = Kc[k % samples], Cc[k % samples]
        if np.any(np.abs(Kk) > 1e-14 * max(np.abs(K_dev).max(), 1e-300)) or np.any(
            np.abs(Ck) > 1e-14 * max(np.abs(C_dev).max(), 1e-300)
        ):
            out[k] = (Kk, Ck)
    return out


@dataclass(frozen=True)
class HarmonicResponse:
    """Rotating-frame harmonics of a steady periodic response at one speed.

    Attributes
    ----------
    speed : float
        Ω (rad/s).
    harmonics : dict {h: ndarray complex (n,)}
        Q_h of q(t) = Σ Q_h e^{jhΩt} (physical DOFs, rotating frame), every h of the family
        with |h| ≤ ``truncation``.
    truncation : int
        Largest |h| kept.
    convergence : float
        Largest change of any displacement between this truncation and the previous
        one (two fewer harmonics), relative to the largest displacement amplitude.
    """

    speed: float
    harmonics: dict
    truncation: int
    convergence: float

    def stationary_orders(self, dofs_y: np.ndarray, dofs_z: np.ndarray) -> dict[int, np.ndarray]:
        """{order: complex whirl-circle amplitude a at the given (Y, Z) DOF pairs}, y + jz = Σ a e^{j·order·Ωt}."""
        out = {}
        for h, Q in self.harmonics.items():
            out[h + 1] = out.get(h + 1, 0) + Q[dofs_y] + 1j * Q[dofs_z]
        return out


def _operator(system: System, speed: float, family: list[int], couplings):
    """Sparse harmonic-balance matrix over the harmonics ``family`` (in this order)."""
    n = system.ndof
    M = scipy.sparse.csr_matrix(np.asarray(system.M))
    damp = scipy.sparse.csr_matrix(np.asarray(system.damping(speed)))
    stiff = scipy.sparse.csr_matrix(np.asarray(system.stiffness(speed)))
    loss = scipy.sparse.csr_matrix(np.asarray(system.K_loss)) if system.has_loss else None
    index = {h: i for i, h in enumerate(family)}
    blocks = [[None] * len(family) for _ in family]
    for h in family:
        A = stiff - (h * speed) ** 2 * M + 1j * h * speed * damp
        if loss is not None:  # the "complex" model: a loss of the sign of the relative whirl
            A = A + 1j * np.sign(h) * loss
        blocks[index[h]][index[h]] = A
    for dofs, harm in couplings:
        for h in family:
            for k, (Kk, Ck) in harm.items():
                src = h - k
                if src not in index:
                    continue
                local = Kk + 1j * src * speed * Ck
                rows, cols = np.meshgrid(dofs, dofs, indexing="ij")
                extra = scipy.sparse.csr_matrix((local.ravel(), (rows.ravel(), cols.ravel())), shape=(n, n))
                i, j = index[h], index[src]
                blocks[i][j] = extra if blocks[i][j] is None else blocks[i][j] + extra
    return scipy.sparse.bmat(blocks, format="csc")


def _solve(system, speed, loads: dict[int, np.ndarray], parity: int, truncation: int, couplings) -> dict[int, np.ndarray]:
    family = [h for h in range(-truncation, truncation + 1) if h % 2 == parity]
    n = system.ndof
    rhs = np.zeros(n * len(family), dtype=complex)
    for i, h in enumerate(family):
        if h in loads:
            rhs[i * n : (i + 1) * n] = loads[h]
    A = _operator(system, speed, family, couplings)
    x = scipy.sparse.linalg.splu(A).solve(rhs)
    return {h: x[i * n : (i + 1) * n] for i, h in enumerate(family)}


def _settled(system, speed, loads, parity, couplings, tol, max_truncation):
    """Raise the truncation by one harmonic pair until the displacements settle."""
    disp = _displacement_dofs(system)
    start = 2 if parity == 0 else 1
    previous = _solve(system, speed, loads, parity, start, couplings)
    if not couplings:  # isotropic bearings: the harmonics do not couple; the loads' own are exact
        return previous, start, 0.0
    H = start + 2
    while True:
        current = _solve(system, speed, loads, parity, H, couplings)
        scale = max(max(np.abs(Q[disp]).max() for Q in current.values()), 1e-300)
        zero = np.zeros(len(disp))
        change = max(np.abs(Q[disp] - (previous[h][disp] if h in previous else zero)).max() for h, Q in current.items()) / scale
        if change <= tol or H >= max_truncation:
            return current, H, float(change)
        previous, H = current, H + 2


def _displacement_dofs(system: System) -> np.ndarray:
    """Translation DOFs (Y, Z of every finite-element node) of the physical model."""
    h = system.half if system.basis is None else system.basis.shape[0] // 2
    return np.concatenate([np.arange(0, h, 2), np.arange(h, 2 * h, 2)])


def _physical(system: System, harmonics: dict) -> dict:
    return harmonics if system.basis is None else {h: system.basis @ Q for h, Q in harmonics.items()}


def harmonic_response(
    system: System,
    speed: float,
    *,
    unbalance: bool = True,
    gravity=STANDARD_GRAVITY,
    tol: float = 1e-10,
    max_truncation: int = 40,
) -> tuple[HarmonicResponse | None, HarmonicResponse | None]:
    """Steady unbalance and gravity responses at spin speed Ω (rad/s) by harmonic balance.

    Returns (unbalance response or None, gravity response or None; None when that load is
    off or zero).  ``tol`` is the convergence target of the truncation (relative change
    of the displacements when two more harmonics are added).
    """
    system = system.at_speed(speed)
    couplings = []
    for dofs, (K_dev, C_dev) in zip(system.bearing_dofs, system.bearing_deviatoric):
        if np.any(K_dev) or np.any(C_dev):
            harm = bearing_harmonics(K_dev, C_dev, speed)
            if harm:
                couplings.append((dofs if system.basis is None else None, harm))
    if system.basis is not None and couplings:
        raise ValueError("harmonic balance with anisotropic bearings needs the full model (their DOFs), not a reduced one")
    out = []
    U = np.asarray(system.U)
    if unbalance and np.any(U):
        harm, H, conv = _settled(system, speed, {0: speed**2 * U.astype(complex)}, 0, couplings, tol, max_truncation)
        out.append(HarmonicResponse(float(speed), _physical(system, harm), H, conv))
    else:
        out.append(None)
    if gravity is not None and any(gravity):
        Qc = np.asarray(system.gravity_load(0.0, gravity))
        Qs = np.asarray(system.gravity_load(0.5 * np.pi, gravity))
        # g(θ) = Qc cos θ + Qs sin θ = Re((Qc − jQs) e^{jθ}): F_±1 = ½(Qc ∓ jQs).
        loads = {1: 0.5 * (Qc - 1j * Qs), -1: 0.5 * (Qc + 1j * Qs)}
        harm, H, conv = _settled(system, speed, loads, 1, couplings, tol, max_truncation)
        out.append(HarmonicResponse(float(speed), _physical(system, harm), H, conv))
    else:
        out.append(None)
    return out[0], out[1]
