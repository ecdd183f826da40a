"""Time-domain simulation of Eq. (25) in rotating coordinates with scipy's solve_ivp.

Equation integrated (not in the paper for Ω̇ ≠ 0, see :mod:`rotorsim.elements.section`
and PAPER-NOTES, "Speed that varies in time"):

    M q̈ + (C + ΩG) q̇ + (K + ΩD − Ω²N + Ω̇H) q
        = Ω² U + Ω̇ V + g_Y(θ) L_Y + g_Z(θ) L_Z + Rᵀ(θ) f_ext + f_aniso,

with θ = ∫Ω dt the angle of R, gravity (g_y, g_z) and external forces f_ext given
in the stationary frame, and f_aniso the periodic part of anisotropic bearings.

Speed comes from the formulation, not from loose tolerances: the matrices are
premultiplied by M⁻¹ and stacked once, so a right-hand-side call is one matrix
product and no Python loop; the Jacobian is analytic for implicit methods; and
the reduced model (Sec. 4, r modes per plane) carries a static correction of the
truncated modes in its output (the residual flexibility of the loads), with its
basis refreshed when the speed has drifted from the basis speed (Eq. 35).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .analysis.reduction import modal_basis
from .elements.bearing import J2, stationary_coefficients
from .profiles import SpeedTable, TorqueDrive
from .results import NodeMotion, SimulationResult
from .system import System, to_stationary

STANDARD_GRAVITY = (-9.80665, 0.0)
METHODS = ("auto", "exact", "DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


class SimulationError(RuntimeError):
    """The integrator failed; the message names the time and speed."""


@dataclass(frozen=True)
class Force:
    """An external force at a user node, in the stationary frame.

    ``fy``, ``fz`` in N, or ``function(t) -> (fy, fz)`` for a force varying in time.
    """

    node: int
    fy: float = 0.0
    fz: float = 0.0
    function: Callable[[float], Sequence[float]] | None = None


@dataclass(frozen=True)
class Loads:
    """Loads of a run: gravity (stationary m/s², (0, 0) for none), unbalance on/off, forces."""

    gravity: tuple[float, float] = STANDARD_GRAVITY
    unbalance: bool = True
    forces: tuple[Force, ...] = ()


@dataclass(frozen=True)
class SolverSettings:
    """Integrator settings.

    Parameters
    ----------
    method : str
        "auto" (default): stretches at constant speed (isotropic bearings, constant
        forces) take the exact state transition, x_{k+1} = Φ x_k + forcing, with Φ =
        expm(A h) of the rotating-frame system augmented by the 1× oscillator of the
        stationary loads; the rest is integrated by ``solve_ivp`` with DOP853. "exact" is
        the same; any ``solve_ivp`` method name forces that method throughout.  For the
        full model of a run-up from rest or sag, Radau with the analytic Jacobian is
        about twice as fast as DOP853 (benchmarks/runup.md), but much slower when every
        mode rings (a start from rest), so it is not the default.
    rtol : float
        Relative tolerance.
    atol : float or None
        Absolute tolerance on displacements in the integrated coordinates; None
        scales it from the static response so that it needs no tuning.
    segment : float
        Simulated time between checks of the amplitude limit, progress reports and
        log writes (s).
    """

    method: str = "auto"
    rtol: float = 1e-8
    atol: float | None = None
    segment: float = 0.1

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"solver method must be one of {', '.join(METHODS)}, got {self.method!r}")
        if not (0 < self.rtol < 1):
            raise ValueError(f"rtol must be between 0 and 1, got {self.rtol}")
        if self.segment <= 0:
            raise ValueError(f"segment must be > 0 s, got {self.segment}")


class _Coordinates:
    """The integrated coordinates: the full q, or ξ of a modal basis φ (q ≈ φ ξ + static correction)."""

    def __init__(self, system: System, basis: np.ndarray | None, speed: float, force_dofs: tuple[int, ...] = ()):
        import scipy.sparse.linalg

        from .analysis._sparse import sparse_matrices, use_sparse

        self.system, self.basis, self.speed = system, basis, speed
        s = system
        P = np.eye(s.ndof) if basis is None else basis
        self.P = P
        loads_full = np.column_stack([s.U, s.V, s.L_Y, s.L_Z])
        # Large models project and solve with the sparse (banded) FE matrices: O(n r) per basis
        # instead of O(n² r) products and an O(n³) solve.  The full model needs no projection.
        large = basis is not None and use_sparse(s)
        if basis is None:
            self.M, self.C, self.G, self.K, self.D, self.N, self.H = (getattr(s, k).copy() for k in "MCGKDNH")
            self.loads = loads_full
        elif large:
            S = sparse_matrices(s)
            self.M, self.C, self.G, self.K, self.D, self.N, self.H = (P.T @ (getattr(S, k) @ P) for k in "MCGKDNH")
            self.loads = P.T @ loads_full
        else:
            pr = lambda A: P.T @ A @ P  # noqa: E731
            self.M, self.C, self.G, self.K, self.D, self.N, self.H = (pr(getattr(s, k)) for k in "MCGKDNH")
            self.loads = np.column_stack([P.T @ s.U, P.T @ s.V, P.T @ s.L_Y, P.T @ s.L_Z])
        n = P.shape[1]
        self.n = n
        Mi = np.linalg.inv(self.M)
        self.Mi = Mi
        # a = Mi[−K q − Ω D q + Ω² N q − Ω̇ H q − C v − Ω G v + loads·(Ω² u, Ω̇ u, g_Y, g_Z)]
        self.big = np.hstack([Mi @ -self.K, Mi @ -self.D, Mi @ self.N, Mi @ -self.H, Mi @ -self.C, Mi @ -self.G, Mi @ self.loads])
        # Static correction of the truncated modes: F_res = K_Ω⁻¹ − φ (φᵀ K_Ω φ)⁻¹ φᵀ at the basis speed,
        # applied to the load columns (U, V, L_Y, L_Z) and to unit loads at the external-force DOFs.
        if force_dofs:
            unit = np.zeros((s.ndof, len(force_dofs)))
            unit[list(force_dofs), range(len(force_dofs))] = 1.0
            loads_full = np.column_stack([loads_full, unit])
        if basis is None:
            self.residual = None
        elif large:
            S = sparse_matrices(s)
            K_full = (S.K + speed * S.D - speed**2 * S.N).tocsc()
            K_red = basis.T @ (K_full @ basis)
            static = scipy.sparse.linalg.splu(K_full).solve(loads_full)
            self.residual = static - basis @ np.linalg.solve(K_red, basis.T @ loads_full)
        else:
            K_full = s.stiffness(speed)
            K_red = basis.T @ K_full @ basis
            self.residual = np.linalg.solve(K_full, loads_full) - basis @ np.linalg.solve(K_red, basis.T @ loads_full)

    def stiffness(self, speed: float, accel: float) -> np.ndarray:
        return self.K + speed * self.D - speed**2 * self.N + accel * self.H

    def damping(self, speed: float) -> np.ndarray:
        return self.C + speed * self.G

    def project(self, q_full: np.ndarray) -> np.ndarray:
        """Coordinates of a physical displacement (mass-weighted least squares for a basis)."""
        if self.basis is None:
            return q_full
        P, M = self.basis, self.system.M
        return np.linalg.solve(P.T @ M @ P, P.T @ M @ q_full)

    def physical(self, xi: np.ndarray, load_coeffs: np.ndarray | None = None) -> np.ndarray:
        """q = φ ξ (+ residual flexibility × loads); xi (k, n), load_coeffs (k, 4)."""
        if self.basis is None:
            return xi
        q = xi @ self.basis.T
        if load_coeffs is not None:
            q = q + load_coeffs @ self.residual.T
        return q


class Simulator:
    """Steps the rotor in time: the engine behind :func:`simulate` and the FMU.

    Parameters
    ----------
    system : System
        The assembled (full) system.
    modes : int
        Modes per plane of the reduced model (0 = full model).
    loads : Loads
    solver : SolverSettings
    refresh : float
        Reduced model only: rebuild the basis when |Ω − Ω_basis| exceeds
        ``refresh`` × max(|Ω_basis|, 1000 rpm) (Eq. 35 holds in between).
    polar_inertia : float or None
        For torque-driven runs (kg m²); None takes the rotor's own.
    """

    def __init__(
        self,
        system: System,
        *,
        modes: int = 0,
        loads: Loads = Loads(),
        solver: SolverSettings = SolverSettings(),
        refresh: float = 0.25,
        polar_inertia: float | None = None,
    ):
        if system.basis is not None:
            raise ValueError("pass the full system; the simulator reduces it itself (modes=r)")
        if modes < 0 or modes > system.half:
            raise ValueError(f"modes per plane must be 0 (full model) .. {system.half}, got {modes}")
        self.system, self.modes, self.loads, self.solver, self.refresh = system, modes, loads, solver, refresh
        self.polar_inertia = polar_inertia if polar_inertia is not None else system.polar_inertia
        self.unbalance_factor = 1.0 if loads.unbalance else 0.0
        self._force_dofs = [system.user_node_dofs(f.node)[[0, 2]] for f in loads.forces]
        self._aniso = [
            (dofs, Kd, Cd) for dofs, (Kd, Cd) in zip(system.bearing_dofs, system.bearing_deviatoric) if np.any(Kd) or np.any(Cd)
        ]
        self.coords: _Coordinates | None = None
        self.rhs_calls = 0
        #: The solve_ivp method used where the coefficients vary (see SolverSettings.method).
        self.ivp_method = solver.method if solver.method not in ("auto", "exact") else "DOP853"
        self._exact = None  # the exact propagator of the current coordinates, built on demand

    def exact_allowed(self) -> bool:
        """Whether constant-speed stretches may take the exact transition."""
        return self.solver.method in ("auto", "exact") and not self._aniso and all(f.function is None for f in self.loads.forces)

    def propagate_exact(self, x: np.ndarray, kinematics, times: np.ndarray) -> np.ndarray:
        """States at ``times`` (first = the current time) by the exact transition at constant speed.

        Notes
        -----
        With Ω̇ = 0 and isotropic bearings, Eq. (25) has constant coefficients in R and its loads
        are constant (unbalance) or 1× (gravity and stationary forces resolved in R), so the
        augmented state (x, 1, cos, sin) evolves by one matrix exponential per step length.
        """
        from .stepper import _ExactPropagator

        c = self.coords
        if self._exact is None or self._exact.c is not c:
            self._exact = _ExactPropagator(self, c, tuple(f.node for f in self.loads.forces))
        gy, gz = self.loads.gravity
        gc = [gy, gz]
        gs = [gz, -gy]
        for f in self.loads.forces:
            gc += [f.fy, f.fz]
            gs += [f.fz, -f.fy]
        gc, gs = np.array(gc), np.array(gs)
        out = np.empty((len(times), x.size))
        out[0] = x
        speed = kinematics.state(float(times[0]))[0]
        for k in range(1, len(times)):
            h = round(float(times[k] - times[k - 1]), 12)
            angle = kinematics.state(float(times[k - 1]))[2]
            x = self._exact.step_constant(x, speed, angle, h, self.unbalance_factor, gc, gs) if h > 0 else x
            out[k] = x
        return out

    # -- coordinates ------------------------------------------------------------------------
    def _coords_for(self, speed: float) -> _Coordinates:
        if self.modes == 0:
            if self.coords is None:
                self.coords = _Coordinates(self.system, None, 0.0)
            return self.coords
        c = self.coords
        scale = max(abs(c.speed), 1000 * math.pi / 30) if c is not None else 0.0
        if c is None or abs(speed - c.speed) > self.refresh * scale:
            force_dofs = tuple(int(d) for dofs in self._force_dofs for d in dofs)
            self.coords = _Coordinates(self.system, modal_basis(self.system, speed, self.modes), speed, force_dofs)
        return self.coords

    # -- right-hand side ------------------------------------------------------------------------
    def _rhs(self, c: _Coordinates, kinematics):
        n = c.n
        big = c.big
        gy, gz = self.loads.gravity
        ub = self.unbalance_factor
        forces = self.loads.forces
        torque = isinstance(kinematics, TorqueDrive)
        cos, sin, concat = math.cos, math.sin, np.concatenate
        ext = self._external_matrix(c) if forces or self._aniso else None
        Ip = self.polar_inertia

        state = None if torque else kinematics.compiled()

        def f(t, x):
            q, v = x[:n], x[n : 2 * n]
            if torque:
                th, om = x[2 * n], x[2 * n + 1]
                dom = kinematics.torque(t, om) / Ip
            else:
                om, dom, th = state(t)
            ct, st = cos(th), sin(th)
            om2 = om * om
            w = concat((q, om * q, om2 * q, dom * q, v, om * v, (om2 * ub, dom * ub, gy * ct + gz * st, gz * ct - gy * st)))
            a = big @ w
            if ext is not None:
                a = a + ext(t, q, v, om, ct, st)
            if torque:
                return concat((v, a, (om, dom)))
            return concat((v, a))

        return f

    def _external_matrix(self, c: _Coordinates):
        """Forces in the stationary frame and anisotropic bearings, as a closure in c's coordinates."""
        P, Mi = c.P, c.Mi
        rows = [(MiP, f) for MiP, f in zip((Mi @ P[dofs].T for dofs in self._force_dofs), self.loads.forces)]
        aniso = [(P[dofs], Mi @ P[dofs].T, Kd, Cd) for dofs, Kd, Cd in self._aniso]

        def ext(t, q, v, om, ct, st):
            out = 0.0
            for MiP, force in rows:
                fy, fz = force.function(t) if force.function is not None else (force.fy, force.fz)
                out = out + MiP @ np.array([ct * fy + st * fz, -st * fy + ct * fz])
            for Pb, MiPb, Kd, Cd in aniso:
                R = np.array([[ct, -st], [st, ct]])
                qb, vb = Pb @ q, Pb @ v
                F = -R.T @ (Kd @ (R @ qb) + Cd @ (R @ (vb + om * (J2 @ qb))))
                out = out + MiPb @ F
            return out

        return ext

    def _jacobian(self, c: _Coordinates, kinematics):
        n = c.n
        Mi = c.Mi
        MK, MD, MN, MH, MC, MG = (Mi @ A for A in (c.K, c.D, c.N, c.H, c.C, c.G))
        eye = np.eye(n)

        def jac(t, x):
            om, dom, _ = kinematics.state(t)
            J = np.zeros((2 * n, 2 * n))
            J[:n, n:] = eye
            J[n:, :n] = -(MK + om * MD - om * om * MN + dom * MH)
            J[n:, n:] = -(MC + om * MG)
            return J

        return jac

    # -- steady and static states ----------------------------------------------------------
    def static_sag(self, angle: float) -> np.ndarray:
        """Physical static deflection under gravity at standstill and spin angle θ, all bearing
        stiffness included (the anisotropic part turned into R at θ)."""
        s = self.system
        K = s.K.copy()
        c, sn = math.cos(angle), math.sin(angle)
        R = np.array([[c, -sn], [sn, c]])
        for dofs, Kd, _ in self._aniso:
            K[np.ix_(dofs, dofs)] += R.T @ Kd @ R
        return np.linalg.solve(K, s.gravity_load(angle, self.loads.gravity))

    def steady_state(self, speed: float, angle: float, accel: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Physical (q, q̇) of the steady unbalance + gravity response (Eqs. 36, 39) at (Ω, θ).

        For a reduced model it is the reduced model's own steady state, mapped back.
        """
        c = self._coords_for(speed)
        K = c.stiffness(speed, accel)
        u, v, ly, lz = c.loads.T
        q = np.linalg.solve(K, self.unbalance_factor * (speed**2 * u + accel * v))
        gy, gz = self.loads.gravity
        if gy or gz:
            Qc = gy * ly + gz * lz  # θ = 0
            Qs = gz * ly - gy * lz  # θ = π/2
            A = c.stiffness(speed, 0.0) - speed**2 * c.M - 1j * speed * c.damping(speed)
            qc = np.linalg.solve(A, Qc + 1j * Qs)
            q = q + qc.real * math.cos(angle) + qc.imag * math.sin(angle)
            dq = speed * (-qc.real * math.sin(angle) + qc.imag * math.cos(angle))
        else:
            dq = np.zeros_like(q)
        return c.P @ q, c.P @ dq

    # -- integration -------------------------------------------------------------------------
    def advance(self, t0: float, t1: float, x0: np.ndarray, kinematics, t_eval=None, atol=None):
        """Integrate from t0 to t1 from the integrated-coordinate state x0; returns solve_ivp's result.

        x0 is (q, q̇) in the coordinates of ``self.coords`` (plus (θ, Ω) for a torque drive).
        """
        c = self.coords
        f = self._rhs(c, kinematics)
        counter = [0]

        def fc(t, x):
            counter[0] += 1
            return f(t, x)

        kwargs = {}
        if self.ivp_method in ("Radau", "BDF", "LSODA") and not isinstance(kinematics, TorqueDrive):
            kwargs["jac"] = self._jacobian(c, kinematics)
        sol = solve_ivp(fc, (t0, t1), x0, method=self.ivp_method, t_eval=t_eval, rtol=self.solver.rtol, atol=atol, **kwargs)
        self.rhs_calls += counter[0]
        return sol


def default_atol(sim: Simulator, kinematics, rtol: float) -> np.ndarray:
    """Absolute tolerances scaled from the static response, per integrated coordinate."""
    c = sim.coords
    speed = kinematics.max_speed if isinstance(kinematics, SpeedTable) else max(abs(kinematics.initial_speed), 100.0)
    u, v, ly, lz = c.loads.T
    gy, gz = sim.loads.gravity
    Q = sim.unbalance_factor * max(speed, 1.0) ** 2 * (np.abs(u) + np.abs(v)) + math.hypot(gy, gz) * (np.abs(ly) + np.abs(lz))
    q = np.abs(np.linalg.solve(c.K + 1e-9 * np.trace(c.K) / c.n * np.eye(c.n), Q))
    scale = max(float(q.max()), 1e-12) if np.any(q) else 1e-9
    w = max(speed, float(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(c.M, c.K))).min())))
    atol_q = np.full(c.n, rtol * scale)
    return np.concatenate([atol_q, atol_q * w])


@dataclass
class Progress:
    """What a progress callback receives after each segment."""

    t: float
    t_end: float
    speed: float
    wall: float


def simulate(
    system: System,
    kinematics: SpeedTable | TorqueDrive,
    duration: float,
    *,
    sample_rate: float = 1000.0,
    t_eval: np.ndarray | None = None,
    modes: int = 0,
    loads: Loads = Loads(),
    solver: SolverSettings = SolverSettings(),
    initial: str = "steady",
    initial_state: tuple[np.ndarray, np.ndarray] | None = None,
    amplitude_limit: float = 0.01,
    nodes: Sequence[int] | None = None,
    refresh: float = 0.25,
    progress: Callable[[Progress], None] | None = None,
    sink: Callable[[SimulationResult], None] | None = None,
) -> SimulationResult:
    """Integrate the rotor over ``duration`` seconds and sample its motion.

    Parameters
    ----------
    system : System
        Full assembled system.
    kinematics : SpeedTable or TorqueDrive
        Spin-speed profile, or the drive that makes Ω a state.
    duration : float
        Simulated time (s), from t = 0.
    sample_rate : float
        Output samples per second (Hz), including t = 0 (ignored if ``t_eval``).
    modes : int
        Modes per plane of the reduced model, 0 = full model (Sec. 4).
    loads, solver : Loads, SolverSettings
    initial : {"steady", "sag", "rest"}
        Initial state: the steady unbalance and gravity response at the starting
        speed (Eqs. 36, 39; excites no free vibration at constant speed), the static
        gravity sag, or at rest (q = q̇ = 0).
    initial_state : (q, q̇), optional
        Physical rotating-frame initial state; overrides ``initial``.
    amplitude_limit : float
        Stop with status "unstable" when a node's stationary-frame radius exceeds
        this (m).
    nodes : sequence of int, optional
        1-based user nodes to record (default all).
    progress : callable, optional
        Called with a :class:`Progress` after each segment.
    sink : callable, optional
        Called with each segment's samples as a :class:`SimulationResult` (for logs
        written as the run goes).

    Returns
    -------
    SimulationResult
        Everything computed up to the end, or up to the stop (status "unstable" or
        "failed" with the time and speed in ``message``).
    """
    if duration <= 0:
        raise ValueError(f"duration must be > 0 s, got {duration}")
    if initial not in ("steady", "sag", "rest"):
        raise ValueError(f"initial must be 'steady', 'sag' or 'rest', got {initial!r}")
    if not system.is_isotropic and modes:
        raise ValueError("the reduced model needs isotropic bearings; use modes = 0 for anisotropic bearings")
    nodes = tuple(system.user_nodes if nodes is None else nodes)
    for k in nodes:
        if not 1 <= k <= len(system.user_nodes):
            raise ValueError(f"output node {k} does not exist; nodes are 1 .. {len(system.user_nodes)}")
    if t_eval is None:
        if sample_rate <= 0:
            raise ValueError(f"sample_rate must be > 0 Hz, got {sample_rate}")
        count = int(math.floor(duration * sample_rate + 1e-9)) + 1
        t_eval = np.arange(count) / sample_rate
    t_eval = np.asarray(t_eval, dtype=float)

    sim = Simulator(system, modes=modes, loads=loads, solver=solver, refresh=refresh)
    torque = isinstance(kinematics, TorqueDrive)
    if torque:
        speed0, angle0, accel0 = kinematics.initial_speed, kinematics.initial_angle, 0.0
        Ip = kinematics.polar_inertia or system.polar_inertia
        sim.polar_inertia = Ip
        accel0 = kinematics.torque(0.0, speed0) / Ip
    else:
        speed0, accel0, angle0 = kinematics.state(0.0)
    c = sim._coords_for(speed0)
    if initial_state is not None:
        q0, v0 = (np.asarray(a, dtype=float) for a in initial_state)
    elif initial == "rest":
        q0, v0 = np.zeros(system.ndof), np.zeros(system.ndof)
    elif initial == "sag":
        q0 = sim.static_sag(angle0)
        v0 = speed0 * _spin_velocity(q0, system.half)
    else:
        q0, v0 = sim.steady_state(speed0, angle0, accel0)
    x = np.concatenate([c.project(q0), c.project(v0)])
    if torque:
        x = np.concatenate([x, [angle0, speed0]])

    t_start_wall = time.perf_counter()
    blocks: list[SimulationResult] = []
    status, message = "ok", ""
    t = 0.0
    seg = solver.segment
    atol_user = solver.atol
    rec = _Recorder(system, nodes, loads, sim)
    while t < duration - 1e-12:
        t1 = min(duration, t + seg)
        if torque:
            speed_now = x[2 * c.n + 1]
        else:
            speed_now = kinematics.state(t)[0]
        c_new = sim._coords_for(speed_now)
        if c_new is not c:
            q_phys = c.physical(x[None, : c.n])[0]
            v_phys = c.physical(x[None, c.n : 2 * c.n])[0]
            tail = x[2 * c.n :]
            c = c_new
            x = np.concatenate([c.project(q_phys), c.project(v_phys), tail])
        atol = atol_user if atol_user is not None else default_atol(sim, kinematics, solver.rtol)
        if torque:
            atol = np.concatenate([np.broadcast_to(atol, (2 * c.n,)), [1e-9, 1e-9]])
        last = t1 >= duration - 1e-12
        te = t_eval[(t_eval >= t - 1e-12) & ((t_eval <= t1 + 1e-12) if last else (t_eval < t1 - 1e-12))]
        te = np.clip(te, t, t1)
        grid = te if te.size and te[-1] == t1 else np.append(te, t1)
        stop = None  # (status, message) ending the run once this segment's samples are kept
        speed_rpm = (x[2 * c.n + 1] if torque else kinematics.state(t)[0]) * 30 / math.pi
        if not torque and sim.exact_allowed() and _constant_speed(kinematics, t, t1):
            times = grid if grid[0] == t else np.concatenate([[t], grid])
            with np.errstate(over="ignore", invalid="ignore"):  # an overflow is detected below
                states = sim.propagate_exact(x, kinematics, times)
            states = states if grid[0] == t else states[1:]
            finite = np.all(np.isfinite(states), axis=1)
            k = te.size
            if not finite.all():
                bad = int(np.argmin(finite))
                stop = (
                    "unstable",
                    f"the motion grew beyond floating-point range at t = {grid[bad]:.6g} s, speed {speed_rpm:.1f} rpm "
                    "(far beyond the amplitude limit within one sample: a violent instability)",
                )
                k = min(k, bad)
            else:
                x = states[-1]
            block = rec.block(c, grid[:k], states[:k], kinematics, torque)
        else:
            try:
                sol = sim.advance(t, t1, x, kinematics, t_eval=grid, atol=atol)
            except (ValueError, np.linalg.LinAlgError, FloatingPointError) as exc:
                sol = None
                stop = ("failed", f"solver error at t = {t:.6g} s, speed {speed_rpm:.1f} rpm: {exc}")
            if sol is not None:
                sol.t = np.asarray(sol.t, dtype=float)  # a solver that fails at once leaves lists
                sol.y = np.asarray(sol.y, dtype=float).reshape(x.size, sol.t.size)
            if sol is not None and not sol.success:
                t_fail = sol.t[-1] if sol.t.size else t
                stop = ("failed", f"solver failed at t = {t_fail:.6g} s, speed {speed_rpm:.1f} rpm: {sol.message}")
            if sol is None:
                block = rec.block(c, grid[:0], np.zeros((0, x.size)), kinematics, torque)
            else:
                if sol.success:
                    x = sol.y[:, -1]
                # Everything the solver computed is kept, also in a segment that failed.
                k = min(te.size, sol.t.size)
                block = rec.block(c, sol.t[:k], sol.y[:, :k].T, kinematics, torque)
        # Amplitude limit
        if block.samples:
            radius = block.stationary.radius()
            bad = np.nonzero(radius.max(axis=1) > amplitude_limit)[0]
            if bad.size or not np.all(np.isfinite(radius)):
                i = int(bad[0]) if bad.size else int(np.nonzero(~np.isfinite(radius).all(axis=1))[0][0])
                block = _slice(block, i + 1)
                status = "unstable"
                message = (
                    f"amplitude {float(np.nan_to_num(radius[i].max(), nan=np.inf)):.4g} m at node "
                    f"{nodes[int(np.nanargmax(np.nan_to_num(radius[i], nan=np.inf)))]} passed the limit "
                    f"{amplitude_limit:g} m at t = {block.t[-1]:.6g} s, speed {block.speed[-1] * 30 / math.pi:.1f} rpm"
                )
                blocks.append(block)
                if sink is not None and block.samples:
                    sink(block)
                break
        blocks.append(block)
        if sink is not None and block.samples:
            sink(block)
        if stop is not None:
            status, message = stop
            break
        t = t1
        if progress is not None:
            progress(Progress(t, duration, float(block.speed[-1]) if block.samples else 0.0, time.perf_counter() - t_start_wall))
    result = _concat(blocks, nodes, system)
    info = {
        "rhs_calls": sim.rhs_calls,
        "wall_s": time.perf_counter() - t_start_wall,
        "modes": modes,
        "method": solver.method,
        "ivp_method": sim.ivp_method,
    }
    return SimulationResult(**{**result.__dict__, "status": status, "message": message, "info": info})


def _constant_speed(kinematics: SpeedTable, t0: float, t1: float) -> bool:
    """True if the piecewise-linear speed is the same at t0, t1 and every breakpoint between."""
    speed = kinematics.state(t0)[0]
    points = [t1] + [tk for tk in kinematics.times if t0 < tk < t1]
    return all(kinematics.state(tk)[0] == speed for tk in points) and kinematics.state(t0)[1] == 0.0


def _spin_velocity(q: np.ndarray, half: int) -> np.ndarray:
    """q̇_R of a motion fixed in S: −J q per node pair ((Y, Z) → (Z, −Y))."""
    return np.concatenate([q[half:], -q[:half]])


class _Recorder:
    """Turns integrated states into node motions in both frames and bearing forces."""

    def __init__(self, system: System, nodes, loads: Loads, sim: Simulator):
        self.system, self.nodes, self.loads, self.sim = system, tuple(nodes), loads, sim
        idx = np.array([system.station_fe_node[k - 1] for k in nodes])
        h = system.half
        self.iy, self.ig = 2 * idx, 2 * idx + 1
        self.iz, self.ib = h + 2 * idx, h + 2 * idx + 1
        self.bearing_nodes = tuple(b.node for b in system.bearings)
        self.bearing_dofs = system.bearing_dofs[: len(system.bearings)]  # pedestals' supports follow
        self.pedestal_dofs = system.bearing_pedestal_dofs or (None,) * len(system.bearings)
        self.bearing_coeffs = [stationary_coefficients(b) for b in system.bearings]

    def block(self, c: _Coordinates, t, X, kinematics, torque: bool) -> SimulationResult:
        n = c.n
        if torque:
            theta, speed = X[:, 2 * n], X[:, 2 * n + 1]
            accel = np.array([kinematics.torque(ti, om) for ti, om in zip(t, speed)]) / self.sim.polar_inertia
        else:
            speed, accel, theta = kinematics.arrays(t) if len(t) else (np.zeros(0),) * 3
        gy, gz = self.loads.gravity
        ub = self.sim.unbalance_factor
        ct, st = np.cos(theta), np.sin(theta)
        columns = [ub * speed**2, ub * accel, gy * ct + gz * st, gz * ct - gy * st]
        for force in self.sim.loads.forces:  # the forces resolved in R, for their static correction
            if force.function is not None:
                fy, fz = np.array([force.function(float(ti)) for ti in t], dtype=float).reshape(-1, 2).T
            else:
                fy, fz = force.fy, force.fz
            columns += [ct * fy + st * fz, -st * fy + ct * fz]
        coeffs = np.column_stack(np.broadcast_arrays(*columns)) if len(t) else np.zeros((0, len(columns)))
        q = c.physical(X[:, :n], coeffs)
        v = c.physical(X[:, n : 2 * n])  # the static correction's rate is not tracked
        h = self.system.half
        qs = to_stationary(q, theta, h)
        rot = NodeMotion(q[:, self.iy], q[:, self.iz], q[:, self.ig], q[:, self.ib])
        sta = NodeMotion(qs[:, self.iy], qs[:, self.iz], qs[:, self.ig], qs[:, self.ib])
        fy = np.zeros((len(t), len(self.bearing_nodes)))
        fz = np.zeros_like(fy)
        for j, (dofs, (Ks, Cs)) in enumerate(zip(self.bearing_dofs, self.bearing_coeffs)):
            Y, Z = q[:, dofs[0]], q[:, dofs[1]]
            vY, vZ = v[:, dofs[0]], v[:, dofs[1]]
            ped = self.pedestal_dofs[j]
            if ped is not None:  # a bearing on a pedestal acts on the relative motion
                Y, Z, vY, vZ = Y - q[:, ped[0]], Z - q[:, ped[1]], vY - v[:, ped[0]], vZ - v[:, ped[1]]
            dY, dZ = vY - speed * Z, vZ + speed * Y  # q̇ + Ω J q in R
            ys, zs = ct * Y - st * Z, st * Y + ct * Z
            vys, vzs = ct * dY - st * dZ, st * dY + ct * dZ
            fy[:, j] = -(Ks[0, 0] * ys + Ks[0, 1] * zs + Cs[0, 0] * vys + Cs[0, 1] * vzs)
            fz[:, j] = -(Ks[1, 0] * ys + Ks[1, 1] * zs + Cs[1, 0] * vys + Cs[1, 1] * vzs)
        return SimulationResult(
            t=np.asarray(t, dtype=float),
            speed=np.asarray(speed, dtype=float),
            angle=np.asarray(theta, dtype=float),
            acceleration=np.asarray(accel, dtype=float),
            stationary=sta,
            rotating=rot,
            bearing_fy=fy,
            bearing_fz=fz,
            nodes=self.nodes,
            bearing_nodes=self.bearing_nodes,
        )


def _slice(r: SimulationResult, stop: int) -> SimulationResult:
    cut = lambda m: NodeMotion(m.y[:stop], m.z[:stop], m.gamma[:stop], m.beta[:stop])  # noqa: E731
    return SimulationResult(
        t=r.t[:stop],
        speed=r.speed[:stop],
        angle=r.angle[:stop],
        acceleration=r.acceleration[:stop],
        stationary=cut(r.stationary),
        rotating=cut(r.rotating),
        bearing_fy=r.bearing_fy[:stop],
        bearing_fz=r.bearing_fz[:stop],
        nodes=r.nodes,
        bearing_nodes=r.bearing_nodes,
    )


def _concat(blocks: list[SimulationResult], nodes, system: System) -> SimulationResult:
    nb = len(system.bearings)
    if not blocks:
        e1, e2, e3 = np.zeros(0), np.zeros((0, len(nodes))), np.zeros((0, nb))
        m = NodeMotion(e2, e2, e2, e2)
        return SimulationResult(e1, e1, e1, e1, m, m, e3, e3, tuple(nodes), tuple(b.node for b in system.bearings))
    cat = lambda get: np.concatenate([get(b) for b in blocks])  # noqa: E731
    motion = lambda which: NodeMotion(  # noqa: E731
        *(cat(lambda b, k=k: getattr(getattr(b, which), k)) for k in ("y", "z", "gamma", "beta"))
    )
    return SimulationResult(
        t=cat(lambda b: b.t),
        speed=cat(lambda b: b.speed),
        angle=cat(lambda b: b.angle),
        acceleration=cat(lambda b: b.acceleration),
        stationary=motion("stationary"),
        rotating=motion("rotating"),
        bearing_fy=cat(lambda b: b.bearing_fy),
        bearing_fz=cat(lambda b: b.bearing_fz),
        nodes=blocks[0].nodes,
        bearing_nodes=blocks[0].bearing_nodes,
    )
