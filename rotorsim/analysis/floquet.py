"""Floquet analysis of an asymmetric rotor on anisotropic bearings (periodic coefficients).

Not in the paper (Sec. 2.3 notes only that anisotropic bearings make Eq. 24 periodic).
In rotating coordinates the rotor's asymmetry is constant and an anisotropic bearing's
deviatoric part turns with −2θ (:func:`rotorsim.elements.bearing.deviatoric_in_rotating_frame`);
in stationary coordinates it is the other way round.  Either way, at constant speed Ω
the first-order equations ẋ = A(θ) x, θ = Ωt, have coefficients of period half a
revolution, T = π/Ω, and Floquet theory applies: x(t) = e^{λt} p(t) with p of period T,
e^{λT} an eigenvalue (multiplier) of the monodromy matrix Φ(T).

Two formulations:

- :func:`rotating_model` (the default): the rotating-frame System of Eq. (25), constant
  except for the bearings' deviatoric parts, A(θ) = A_0 + A_2 e^{2jθ} + A_−2 e^{−2jθ}.
- :func:`stationary_model`: the same rotor seen from the stationary frame, where the
  rotor's matrices turn (T(θ) X T(θ)ᵀ) and the bearings are constant; an independent
  route to the same multipliers (μ_S = −μ_R: the frames differ by T(π) = −I after half
  a revolution), used to check the rotating-frame verdicts.

Two methods:

- monodromy (:func:`monodromy`): Φ(T) by the fourth-order Magnus integrator with two
  Gauss points per step (Iserles & Nørsett 1999; Blanes, Casas, Oteo & Ros, Phys. Rep.
  470 (2009) 151-238, Eq. 253), the step count doubled until the multipliers settle;
- Hill's method (:func:`hill`): the eigenvalues of the truncated infinite matrix of the
  Fourier coefficients of A (Hill 1886; the selection of the exponents by the weight of
  their eigenvectors on the central harmonic as in Lazarus & Thomas, C. R. Mécanique 338
  (2010) 510-517), the truncation raised until the exponents settle.

The exponents λ are defined modulo j2Ω; each Floquet mode is a comb of frequencies
Im λ + k 2Ω.  :func:`floquet_modes` resolves the ambiguity by mode-shape content: the
frequency reported for a mode is the one carrying the largest share of its translational
motion, in each frame (the stationary frame sees Ω ± ν for a rotating-frame component ν,
Eq. 29), and the share is reported with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from ..elements.bearing import deviatoric_in_rotating_frame
from ..system import System
from .stationary import J_times, times_J


@dataclass(frozen=True)
class PeriodicModel:
    """ẋ = A(θ) x with θ = Ωt and A of period π in θ, for x = {q̇, q} (the layout of Eq. 26).

    Attributes
    ----------
    speed : float
        Spin speed Ω (rad/s).
    frame : {"rotating", "stationary"}
        Coordinates of q.
    n : int
        Number of DOFs (x has 2n entries).
    half : int
        Size of one plane's block of q.
    state : callable
        θ ↦ A(θ) (2n × 2n).
    harmonic : (A_0, B_c, B_s) or None
        When A(θ) = A_0 + B_c cos 2θ + B_s sin 2θ exactly (the rotating-frame model), its
        three matrices: evaluating A is then an axpy.
    translations : ndarray or None
        Indices within a plane's block of the translations (:attr:`System.translations`);
        None for every other entry (no pedestals, or a reduced model).
    """

    speed: float
    frame: str
    n: int
    half: int
    state: object
    harmonic: tuple | None = None
    translations: np.ndarray | None = None

    def states(self, thetas) -> np.ndarray:
        """A(θ) for an array of θ, shape (len, 2n, 2n)."""
        thetas = np.asarray(thetas, dtype=float)
        if self.harmonic is not None:
            A0, Bc, Bs = self.harmonic
            c, s = np.cos(2.0 * thetas), np.sin(2.0 * thetas)
            return A0[None] + c[:, None, None] * Bc[None] + s[:, None, None] * Bs[None]
        return np.array([self.state(t) for t in thetas])

    @property
    def period(self) -> float:
        """T = π/Ω (s): half a revolution."""
        return math.pi / self.speed


def _first_order(Minv_C: np.ndarray, Minv_K: np.ndarray) -> np.ndarray:
    n = Minv_C.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, :n] = -Minv_C
    A[:n, n:] = -Minv_K
    A[n:, :n] = np.eye(n)
    return A


def _check_speed(speed: float) -> None:
    if not speed > 0:
        raise ValueError(f"a Floquet analysis needs a spin speed > 0 rad/s (the period is π/Ω), got {speed}")


def rotating_model(system: System, speed: float) -> PeriodicModel:
    """The rotating-frame model at spin speed Ω (rad/s): Eq. (25) plus the bearings' deviatoric parts.

    Notes
    -----
    M q̈ + (C + ΩG + Σ C_R(θ)) q̇ + (K + ΩD − Ω²N + Σ K_R(θ)) q = 0, with C_R, K_R of each
    bearing at its (Y, Z) DOFs (:func:`rotorsim.elements.bearing.deviatoric_in_rotating_frame`).
    """
    _check_speed(speed)
    system = system.at_speed(speed)
    if system.has_loss:
        raise ValueError("Floquet analysis: the 'complex' hysteresis model needs a single relative whirl frequency; use 'paper'")
    M = np.asarray(system.M)
    n = M.shape[0]
    A0 = _first_order(
        np.linalg.solve(M, np.asarray(system.damping(speed))), np.linalg.solve(M, np.asarray(system.stiffness(speed)))
    )
    P = system.basis
    parts = []
    for dofs, (K_dev, C_dev) in zip(system.bearing_dofs, system.bearing_deviatoric):
        if not (np.any(K_dev) or np.any(C_dev)):
            continue
        Pb = np.eye(n)[:, dofs].T if P is None else P[dofs]  # (2, n): q -> (Y, Z) at the bearing
        parts.append((Pb, np.linalg.solve(M, Pb.T), K_dev, C_dev))

    def periodic_part(theta: float) -> np.ndarray:
        B = np.zeros_like(A0)
        for Pb, MiPt, K_dev, C_dev in parts:
            K_R, C_R = deviatoric_in_rotating_frame(K_dev, C_dev, theta, speed)
            B[:n, n:] -= MiPt @ (K_R @ Pb)
            B[:n, :n] -= MiPt @ (C_R @ Pb)
        return B

    # A deviatoric part turns with 2θ only (Rᵀ X R = X R(2θ)): B(θ) = B_c cos 2θ + B_s sin 2θ,
    # B_c = B(0), B_s = B(π/4).
    Bc, Bs = periodic_part(0.0), periodic_part(0.25 * math.pi)

    def state(theta: float) -> np.ndarray:
        return A0 + math.cos(2.0 * theta) * Bc + math.sin(2.0 * theta) * Bs

    half = system.half if P is None else P.shape[0] // 2
    t = system.translations if P is None else None
    return PeriodicModel(float(speed), "rotating", n, half, state, (A0, Bc, Bs), t)


def stationary_model(system: System, speed: float) -> PeriodicModel:
    """The stationary-frame model at spin speed Ω (rad/s), for any rotor (full model).

    Notes
    -----
    With q = T(θ)ᵀ q_s (see :mod:`rotorsim.analysis.stationary`), premultiplying Eq. (25)
    by T(θ) without assuming that the matrices commute with the rotation:
    M_s = T M Tᵀ, C_s = T𝒞Tᵀ − 2Ω M_s 𝒥, K_s = T𝒦Tᵀ − Ω T𝒞Tᵀ 𝒥 − Ω² M_s, with
    𝒞 = C + ΩG, 𝒦 = K + ΩD − Ω²N; the bearings' deviatoric parts add constant C_dev, K_dev.
    T X Tᵀ depends on 2θ only, so the period is half a revolution.
    """
    _check_speed(speed)
    system = system.at_speed(speed)
    if system.basis is not None:
        raise ValueError("the stationary-frame Floquet model needs the full system, not a reduced one")
    if system.has_loss:
        raise ValueError("Floquet analysis: the 'complex' hysteresis model needs a single relative whirl frequency; use 'paper'")
    h = system.half
    M = np.asarray(system.M)
    damp = np.asarray(system.damping(speed))
    stiff = np.asarray(system.stiffness(speed))
    n = M.shape[0]
    dev_K, dev_C = np.zeros((n, n)), np.zeros((n, n))
    for dofs, (K_dev, C_dev) in zip(system.bearing_dofs, system.bearing_deviatoric):
        dev_K[np.ix_(dofs, dofs)] += K_dev
        dev_C[np.ix_(dofs, dofs)] += C_dev

    def turned(X, c, s):
        # T X Tᵀ with T = c I + s 𝒥:  c² X + c s (𝒥X − X𝒥) − s² 𝒥X𝒥
        JX = J_times(X, h)
        return c * c * X + c * s * (JX - times_J(X, h)) - s * s * times_J(JX, h)

    def state(theta: float) -> np.ndarray:
        c, s = math.cos(theta), math.sin(theta)
        M_s = turned(M, c, s)
        D_s = turned(damp, c, s)
        C_s = D_s - 2.0 * speed * times_J(M_s, h) + dev_C
        K_s = turned(stiff, c, s) - speed * times_J(D_s, h) - speed**2 * M_s + dev_K
        lu = scipy.linalg.lu_factor(M_s)
        return _first_order(scipy.linalg.lu_solve(lu, C_s), scipy.linalg.lu_solve(lu, K_s))

    # T X Tᵀ = ½(X − 𝒥X𝒥) + ½(X + 𝒥X𝒥) cos 2θ + ½(𝒥X − X𝒥) sin 2θ, and M_s⁻¹ = T M⁻¹ Tᵀ, so A(θ) is
    # exactly A_0 + B_c cos 2θ + B_s sin 2θ: three evaluations give it (checked at a fourth angle).
    a0, a90, a45 = state(0.0), state(0.5 * math.pi), state(0.25 * math.pi)
    A0, Bc = 0.5 * (a0 + a90), 0.5 * (a0 - a90)
    Bs = a45 - A0
    check = state(math.pi / 8) - (A0 + math.cos(math.pi / 4) * Bc + math.sin(math.pi / 4) * Bs)
    if np.max(np.abs(check)) > 1e-9 * np.max(np.abs(a0)):
        raise RuntimeError("stationary-frame coefficients are not of the form A_0 + B_c cos 2θ + B_s sin 2θ")
    return PeriodicModel(float(speed), "stationary", n, h, state, (A0, Bc, Bs), system.translations)


# --------------------------------------------------------------------------------------
# Monodromy by the fourth-order Magnus integrator
# --------------------------------------------------------------------------------------

_GAUSS = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)

#: Degree of the Taylor polynomial of :func:`expm_batch` and the norm it is used up to: the
#: remainder is below 1.5¹⁹/19! e^1.5 ≈ 8e-14 of ‖e^A‖.
_TAYLOR_DEGREE, _TAYLOR_THETA = 18, 1.5
_TAYLOR = tuple(1.0 / math.factorial(k) for k in range(_TAYLOR_DEGREE + 1))


def expm_batch(X: np.ndarray) -> np.ndarray:
    """exp of each matrix of a stack (m, k, k): scaling and squaring with a Taylor polynomial.

    One scaling 2^s for the stack (its largest 1-norm brought below 1.5), the degree-18
    Taylor polynomial evaluated by Paterson and Stockmeyer's scheme in powers of A⁴ (seven
    products, no linear solve: LAPACK's small LU costs a dozen products here), then s
    squarings.  Checked against scipy.linalg.expm in the tests.
    """
    norm = float(np.max(np.abs(X).sum(axis=-2)))
    s = max(0, math.ceil(math.log2(norm / _TAYLOR_THETA))) if norm > _TAYLOR_THETA else 0
    A = X / 2.0**s
    A2 = A @ A
    A3 = A2 @ A
    A4 = A3 @ A
    # Σ_k c_k A^k = Σ_j (A⁴)^j B_j with B_j = c_4j I + c_4j+1 A + c_4j+2 A² + c_4j+3 A³, by Horner in A⁴.
    nb = _TAYLOR_DEGREE // 4 + 1
    coef = np.zeros((nb, 4))
    for k, ck in enumerate(_TAYLOR):
        coef[k // 4, k % 4] = ck
    B = np.einsum("ji,i...->j...", coef[:, 1:], np.stack([A, A2, A3]))  # the identity terms on the diagonal
    diag = np.arange(X.shape[-1])
    B[..., diag, diag] += coef[:, :1, None]
    E = B[-1]
    for j in range(nb - 2, -1, -1):
        E = E @ A4 + B[j]
    for _ in range(s):
        E = E @ E
    return E


def _step_propagators(model: PeriodicModel, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """exp(Ω_k) of the fourth-order Magnus integrator for each of ``steps`` steps over one period.

    Ω_k = (h/2)(A_1 + A_2) + (√3/12) h² [A_2, A_1] at the two Gauss points of the step.
    The exponentials are taken after a diagonal similarity S (balancing of A(0)), which keeps
    the norms and hence the scaling-and-squaring work small; it telescopes in the product.
    Returns (the balanced propagators Ẽ_k, stacked (steps, 2n, 2n), and the diagonal of S):
    E_k = S Ẽ_k S⁻¹.

    With A(θ) = A_0 + B_c cos 2θ + B_s sin 2θ the generators are combinations of six fixed
    matrices, [A_2, A_1] = [A_0, B_1 − B_2] + [B_2, B_1] with B_i = c_i B_c + s_i B_s:
    h A_0, B_c, B_s, [A_0, B_c], [A_0, B_s], [B_c, B_s], with weights per step.
    """
    T = model.period
    h = T / steps
    dtheta = math.pi / steps
    k = np.arange(steps)
    t1, t2 = (k + _GAUSS[0]) * dtheta, (k + _GAUSS[1]) * dtheta
    kappa = (math.sqrt(3.0) / 12.0) * h * h
    if model.harmonic is not None:
        A0, Bc, Bs = model.harmonic
        _, (scale, _) = scipy.linalg.matrix_balance(A0 + Bc, permute=False, separate=True)
        inv = 1.0 / scale
        basis = np.array([A0, Bc, Bs, A0 @ Bc - Bc @ A0, A0 @ Bs - Bs @ A0, Bc @ Bs - Bs @ Bc])
        basis = inv[None, :, None] * basis * scale[None, None, :]
        c1, s1, c2, s2 = np.cos(2 * t1), np.sin(2 * t1), np.cos(2 * t2), np.sin(2 * t2)
        weights = np.column_stack(
            [
                np.full(steps, h),
                0.5 * h * (c1 + c2),
                0.5 * h * (s1 + s2),
                kappa * (c1 - c2),
                kappa * (s1 - s2),
                kappa * (c2 * s1 - s2 * c1),
            ]
        )
        gen = np.einsum("kj,jab->kab", weights, basis)
    else:
        A1, A2 = model.states(t1), model.states(t2)
        _, (scale, _) = scipy.linalg.matrix_balance(A1[0], permute=False, separate=True)
        inv = 1.0 / scale
        gen = 0.5 * h * (A1 + A2) + kappa * (A2 @ A1 - A1 @ A2)
        gen = inv[None, :, None] * gen * scale[None, None, :]
    return expm_batch(gen), scale


def monodromy(model: PeriodicModel, steps: int) -> tuple[np.ndarray, tuple]:
    """Φ(T) over half a revolution with ``steps`` Magnus steps, and the (balanced) step propagators."""
    E, scale = _step_propagators(model, steps)
    Phi = E[0]
    for Ek in E[1:]:
        Phi = Ek @ Phi
    return scale[:, None] * Phi / scale[None, :], (E, scale)


def _match(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Index into b of the nearest partner of each entry of a (one-to-one)."""
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    out = np.empty(len(a), dtype=int)
    out[rows] = cols
    return out


@dataclass(frozen=True)
class FloquetResult:
    """Multipliers, exponents and the eigenvectors of Φ(T) at one speed.

    Attributes
    ----------
    model : PeriodicModel
    multipliers : ndarray complex (2n,)
        Eigenvalues μ of the monodromy matrix (or e^{λT} of Hill's exponents).
    exponents : ndarray complex (2n,)
        λ = log(μ)/T, Im λ in (−Ω, Ω] (the principal strip; the frequency is resolved
        by :func:`floquet_modes`).
    vectors : ndarray complex (2n, 2n)
        Eigenvectors of Φ(T) (columns), states {q̇, q} at t = 0.
    method : str
        "monodromy" or "hill".
    resolution : int
        Magnus steps per half revolution, or Hill's harmonics ±N.
    convergence : float
        Estimated error: the largest change of a multiplier, |Δμ|, by the Richardson
        extrapolation (or between N − 1 and N harmonics); the growth rates are good to about
        convergence / T (1/s).  With ``growth_tol`` the change of the growth rates (1/s).
    propagators : (ndarray, ndarray) or None
        The balanced Magnus step propagators and the balancing (monodromy only; see
        :func:`_step_propagators`), for the mode shapes over the period.
    """

    model: PeriodicModel
    multipliers: np.ndarray
    exponents: np.ndarray
    vectors: np.ndarray
    method: str
    resolution: int
    convergence: float
    propagators: tuple | None = None

    @property
    def growth_rate(self) -> float:
        """Largest Re λ = log|μ|/T (1/s); positive means unstable."""
        return float(np.max(self.exponents.real))


def _exponents(mu: np.ndarray, T: float) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.log(mu.astype(complex)) / T


#: Step counts of :func:`floquet` (Magnus steps per half revolution): the first tried, and the cap.
MIN_STEPS, MAX_STEPS = 16, 2048


def extrapolate(fine: np.ndarray, coarse: np.ndarray) -> np.ndarray:
    """Richardson extrapolation of Φ(T) from h (fine) and 2h (coarse) Magnus steps.

    The Gauss-point Magnus method is time-symmetric, so its global error expands in even
    powers of the step, h⁴ E_4 + h⁶ E_6 + …: (16 Φ_h − Φ_2h)/15 removes the h⁴ term.
    """
    return fine + (fine - coarse) / 15.0


def floquet(
    system: System,
    speed: float,
    *,
    frame: str = "rotating",
    method: str = "monodromy",
    tol: float = 1e-9,
    growth_tol: float | None = None,
    steps: int | None = None,
    start_steps: int = MIN_STEPS,
    harmonics: int | None = None,
    least_stable: bool = False,
) -> FloquetResult:
    """Floquet multipliers and exponents of the rotor at spin speed Ω (rad/s).

    Parameters
    ----------
    frame : {"rotating", "stationary"}
        Formulation (:func:`rotating_model`, :func:`stationary_model`).
    method : {"monodromy", "hill"}
    tol : float
        Convergence target on the multipliers (|Δμ|, dimensionless; |μ| ≈ 1 for lightly
        damped modes): the steps are doubled (the harmonics raised) until the estimated
        error is below it, or the cap is reached (the figure then says so).
    growth_tol : float, optional
        Target on the growth rates instead (1/s): the change of log|μ|/T, which is what a
        stability verdict needs (the phases of the stiff high modes converge slower and do
        not matter for it).  The convergence figure is then in 1/s.
    steps : int, optional
        Fix the resolution instead (no refinement); ``harmonics`` likewise for Hill.
    start_steps : int
        First step count tried (a map warm-starts from the previous speed's).
    least_stable : bool
        With ``growth_tol``: converge only the growth rates of the least stable exponent and
        of those that could be it within their estimated error (a stability verdict), not
        those of the well-damped or stiff rest.

    Notes
    -----
    Stability: every |μ| < 1, i.e. Re λ < 0.  The monodromy matrix is the Richardson
    extrapolation (:func:`extrapolate`) of ``m`` and ``m/2`` Magnus steps; the convergence
    figure is the largest change of a multiplier (or growth rate) by the extrapolation: an
    estimate of the error of the unextrapolated result, so a bound on that of the
    extrapolated one.  The Magnus integrator is exact for constant coefficients
    (isotropic bearings in R, an axisymmetric rotor in S): the multipliers are then e^{λT}
    of the time-invariant eigenvalues for any step count.
    """
    if frame not in ("rotating", "stationary"):
        raise ValueError(f"frame must be 'rotating' or 'stationary', got {frame!r}")
    model = (rotating_model if frame == "rotating" else stationary_model)(system, speed)
    T = model.period
    if method == "hill":
        return hill(model, tol=tol if growth_tol is None else growth_tol * T, harmonics=harmonics)
    if method != "monodromy":
        raise ValueError(f"method must be 'monodromy' or 'hill', got {method!r}")
    m = int(steps) if steps is not None else max(2, int(start_steps))
    if m < 2:
        raise ValueError(f"steps must be >= 2, got {steps}")
    coarse, _ = monodromy(model, m // 2)
    while True:
        fine, props = monodromy(model, m)
        Phi = extrapolate(fine, coarse)
        mu, vec = scipy.linalg.eig(Phi)
        fine_mu = scipy.linalg.eigvals(fine)
        partner = fine_mu[_match(mu, fine_mu)]
        if growth_tol is None:
            change, target = float(np.max(np.abs(mu - partner))), tol
        else:
            with np.errstate(divide="ignore"):
                error = np.abs(np.log(np.abs(mu)) - np.log(np.abs(partner))) / T
                rate = np.log(np.abs(mu)) / T
            if least_stable:
                # Only the exponents that could be the least stable one within their error count:
                # the verdict and the largest growth rate are then right to the target.
                top = np.max(rate - error)
                error = error[rate + error >= top]
            change, target = float(np.max(error)), growth_tol
        if steps is not None or change <= target or m >= MAX_STEPS:
            break
        coarse, m = fine, 2 * m
    return FloquetResult(model, mu, _exponents(mu, T), vec, "monodromy", m, change, props)


# --------------------------------------------------------------------------------------
# Hill's method
# --------------------------------------------------------------------------------------


def fourier_coefficients(model: PeriodicModel, count: int, samples: int | None = None) -> dict[int, np.ndarray]:
    """A_k of A(θ) = Σ A_k e^{2jkθ} for |k| ≤ count, by the DFT of ``samples`` values over [0, π).

    Exact for the rotating-frame model (harmonics 0, ±1 only) with 8 samples or more.
    """
    samples = samples or max(8, 4 * count + 4)
    thetas = math.pi * np.arange(samples) / samples
    values = np.array([model.state(t) for t in thetas])
    coeffs = np.fft.fft(values, axis=0) / samples  # index k <-> e^{2jkθ}
    return {k: coeffs[k % samples] for k in range(-count, count + 1)}


def _hill_eigen(model: PeriodicModel, N: int, coeffs: dict[int, np.ndarray]):
    size = 2 * model.n
    wp = 2.0 * model.speed
    H = np.zeros(((2 * N + 1) * size, (2 * N + 1) * size), dtype=complex)
    for r in range(-N, N + 1):
        for s in range(-N, N + 1):
            block = coeffs.get(r - s)
            if block is None:
                continue
            rows = slice((r + N) * size, (r + N + 1) * size)
            cols = slice((s + N) * size, (s + N + 1) * size)
            H[rows, cols] = block - (1j * r * wp * np.eye(size) if r == s else 0.0)
    lam, vec = scipy.linalg.eig(H)
    # Each exponent appears once per harmonic shift λ + jkω_p (the same multiplier e^{λT}); keep the
    # 2n whose eigenvectors weigh most on the central block (Lazarus & Thomas 2010), skipping a
    # candidate that is a shifted copy (same multiplier, Im λ apart by a non-zero multiple of ω_p)
    # of one already kept: near the truncation edges the weights alone can pick a copy twice.
    central = np.sum(np.abs(vec[N * size : (N + 1) * size]) ** 2, axis=0) / np.sum(np.abs(vec) ** 2, axis=0)
    T = math.pi / model.speed
    mu = np.exp(lam * T)
    keep: list[int] = []
    for i in np.argsort(-central, kind="stable"):
        copy = False
        for j in keep:
            k = (lam[i].imag - lam[j].imag) / wp
            if abs(mu[i] - mu[j]) <= 1e-8 * max(abs(mu[j]), 1e-300) and round(k) != 0 and abs(k - round(k)) < 1e-6:
                copy = True
                break
        if not copy:
            keep.append(int(i))
        if len(keep) == size:
            break
    keep = np.array(keep)
    return lam[keep], vec[N * size : (N + 1) * size, keep], vec[:, keep]


def hill(model: PeriodicModel, *, tol: float = 1e-9, harmonics: int | None = None, max_harmonics: int = 12) -> FloquetResult:
    """Floquet exponents by Hill's method with harmonics −N..N of 2Ω, N raised until they settle.

    The convergence figure is the largest |Δμ| of the multipliers e^{λT} between N − 1 and N.
    """
    T = model.period
    top = harmonics if harmonics is not None else max_harmonics
    coeffs = fourier_coefficients(model, 2 * top)
    previous = None
    N = max(1, harmonics - 1) if harmonics is not None else 1
    while True:
        lam, v0, full = _hill_eigen(model, N, coeffs)
        mu = np.exp(lam * T)
        if previous is not None:
            change = float(np.max(np.abs(mu - previous[_match(mu, previous)])))
            if harmonics is not None or change <= tol or N >= top:
                break
        previous, N = mu, N + 1
    # x(0) = Σ_r c_r: the eigenvector of Φ(T) is the sum of the harmonic blocks.
    size = 2 * model.n
    x0 = full.reshape(2 * N + 1, size, -1).sum(axis=0)
    x0 = x0 / np.linalg.norm(x0, axis=0)
    lam_principal = _exponents(mu, T)
    return FloquetResult(model, mu, lam_principal, x0, "hill", N, change, None)


# --------------------------------------------------------------------------------------
# Modes: frequencies resolved by mode-shape content
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class FloquetModes:
    """Floquet modes at one speed, one per real motion (a conjugate pair of multipliers, or a real one).

    Attributes (arrays of one entry per mode, ascending in |stationary_rad_s|)
    --------------------------------------------------------------------------
    growth_rate : Re λ (1/s).
    stationary_rad_s : dominant whirl frequency seen from the stationary frame, signed
        (negative = backward whirl) (rad/s).
    stationary_share : share of the mode's translational motion at that frequency.
    rotating_rad_s : dominant frequency relative to the rotating frame, ≥ 0 (rad/s).
    rotating_share : its share.
    forward_share : share of forward whirl in the stationary frame.
    forward_relative_share : share whirling forward relative to the rotating frame.
    """

    speed: float
    growth_rate: np.ndarray
    stationary_rad_s: np.ndarray
    stationary_share: np.ndarray
    rotating_rad_s: np.ndarray
    rotating_share: np.ndarray
    forward_share: np.ndarray
    forward_relative_share: np.ndarray
    result: FloquetResult

    def log_decrements(self, frame: str = "stationary") -> np.ndarray:
        """−2π Re λ / |ω| with ω the dominant frequency in ``frame`` (inf where ω = 0)."""
        w = np.abs(self.stationary_rad_s if frame == "stationary" else self.rotating_rad_s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, -2.0 * np.pi * self.growth_rate / np.where(w > 0, w, 1.0), np.inf)


def _periodic_parts(result: FloquetResult, picks: np.ndarray, samples: int, lam: np.ndarray) -> tuple[np.ndarray, float]:
    """p(t) = e^{−λt} x(t) (states {q̇, q}) of the picked Floquet vectors at ``samples`` points of [0, T).

    Returns (p of shape (samples, 2n, picks), sample spacing in s).
    """
    model = result.model
    T = model.period
    X = result.vectors[:, picks]
    E, scale = result.propagators if result.propagators is not None else _step_propagators(model, samples)
    m = len(E)
    x = X / scale[:, None]  # balanced coordinates: E_k = S Ẽ_k S⁻¹
    states = [x]
    for Ek in E[:-1]:
        states.append(Ek @ states[-1])
    states = np.array(states) * scale[None, :, None]  # (m, 2n, picks)
    dt = T / m
    t = dt * np.arange(states.shape[0])
    p = states * np.exp(-lam[None, None, :] * t[:, None, None])
    return p, dt


def floquet_modes(result: FloquetResult, *, samples: int = 64) -> FloquetModes:
    """Resolve each Floquet mode's frequency by its harmonic content in both frames.

    Notes
    -----
    p(t) = Σ_r c_r e^{j r 2Ω t}; the harmonic r of a rotating-frame model is the
    rotating-frame component ν_r = Im λ + 2rΩ (r found from the shape's own velocity-to-
    displacement ratio, so that a stiff mode cannot alias among the samples), whose real motion Re(c_r e^{jν_r t}) the
    stationary frame sees on y + jz as (c_Y + j c_Z) at Ω + ν_r and (c̄_Y + j c̄_Z) at
    Ω − ν_r (Eq. 29); for a stationary-frame model the roles of the frames swap (S sees
    ν_r, R sees ν_r − Ω and −ν_r − Ω).  The frequency reported in each frame is the one
    with the largest share of Σ|translations|².
    """
    model = result.model
    speed = model.speed
    mu = result.multipliers
    # One per real motion: Im μ > 0, or μ real (the conjugate of a complex μ describes the same motion).
    tol = 1e-12 * np.maximum(np.abs(mu), 1e-300)
    picks = np.nonzero((mu.imag > tol) | (np.abs(mu.imag) <= tol))[0]
    lam = result.exponents[picks]
    p, _ = _periodic_parts(result, picks, samples, lam)
    m = p.shape[0]
    n = model.n
    c = np.fft.fft(p, axis=0) / m  # c[r] <-> e^{j r 2Ω t} (period T = m dt), aliased modulo m
    # The true frequency of each harmonic from the mode shape itself: x = e^{λt} Σ c_r e^{j2Ωrt}
    # with q̇ = v gives c_r^v = (λ + j2Ωr) c_r^q for the true r, which the few samples per period
    # cannot tell apart from r + m (a stiff high mode aliases); the velocity-to-displacement
    # ratio fixes it: ν_r = Im(c_r^qᴴ c_r^v)/|c_r^q|², snapped to Im λ + 2Ω·integer.
    cq, cv = c[:, n:, :], c[:, :n, :]
    den = np.sum(np.abs(cq) ** 2, axis=1)
    ratio = np.sum(np.conj(cq) * cv, axis=1) / np.where(den > 0, den, 1.0)
    integer = np.round((ratio.imag - lam.imag[None, :]) / (2.0 * speed))
    nu = lam.imag[None, :] + 2.0 * speed * integer  # (m, picks), in the model's frame
    h = model.half
    t = np.arange(0, h, 2) if model.translations is None else model.translations
    Yc, Zc = cq[:, t, :], cq[:, h + t, :]  # translations, (m, nodes, picks)
    plus = np.sum(np.abs(Yc + 1j * Zc) ** 2, axis=1)  # (m, picks)
    minus = np.sum(np.abs(Yc - 1j * Zc) ** 2, axis=1)
    total = np.sum(plus + minus, axis=0)
    total = np.where(total > 0, total, 1.0)
    if model.frame == "rotating":
        rot_freq = np.concatenate([nu, -nu])  # the component and its conjugate
        stat_freq = np.concatenate([speed + nu, speed - nu])
        weight = np.concatenate([plus, minus])
        rot_weight = np.concatenate([plus + minus, np.zeros_like(plus)])
    else:
        stat_freq = np.concatenate([nu, -nu])
        rot_freq = np.concatenate([nu - speed, -nu - speed])
        weight = np.concatenate([plus, minus])
        rot_weight = weight
    # Stationary frame: combine the weights of equal frequencies (a component and another's conjugate).
    k_s = np.argmax(weight, axis=0)
    cols = np.arange(len(picks))
    w_stat = stat_freq[k_s, cols]
    share_s = weight[k_s, cols] / total
    fwd = np.sum(np.where(stat_freq > 0, weight, 0.0), axis=0) / total
    # Relative to R: the component at rot_freq carries ``weight`` (Y + jZ content).
    rel_freq = np.concatenate([nu, -nu]) if model.frame == "rotating" else rot_freq
    fwd_rel = np.sum(np.where(rel_freq > 0, weight, 0.0), axis=0) / total
    k_r = np.argmax(rot_weight, axis=0)
    w_rot = np.abs(rot_freq[k_r, cols])
    share_r = rot_weight[k_r, cols] / total
    order = np.argsort(np.abs(w_stat), kind="stable")
    g = result.exponents[picks].real
    return FloquetModes(
        float(speed),
        g[order],
        w_stat[order],
        share_s[order],
        w_rot[order],
        share_r[order],
        fwd[order],
        fwd_rel[order],
        result,
    )
