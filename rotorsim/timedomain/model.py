"""A rotor and its loads in the time domain: what both drivers (batch and step by step) share.

:class:`TimeDomainModel` holds the coordinates (the full model, or a modal basis refreshed
when the speed has drifted from the basis speed, Eq. 35 in between), the right-hand side
and Jacobian handed to ``solve_ivp`` (the general integrator and the reference of every
fast path), the absolute tolerances, and the steady and static states a run starts from.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse.linalg
from scipy.integrate import solve_ivp

from ..analysis.reduction import modal_basis
from ..elements.bearing import J2, split_isotropic
from ..profiles import SpeedTable, TorqueDrive
from ..system import System
from . import choice
from .equations import Coordinates, full_stiffness, rotating_blocks, rotating_loads, stationary_loads, supports
from .settings import IVP_METHODS, Loads, SolverSettings

#: The reduced model's basis is rebuilt when |Ω − Ω_basis| > REFRESH × max(|Ω_basis|, REFRESH_FLOOR)
#: (Eq. 35 holds in between); the defaults of both drivers and of the standalone FMU.
REFRESH = 0.25
REFRESH_FLOOR = 1000 * math.pi / 30  # rad/s (1000 rpm)


class TimeDomainModel:
    """The rotor of a run in the integrated coordinates.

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
    unbalance_scale : float
        Factor on the unbalance loads (U, V are linear in the eccentricities).
    """

    def __init__(
        self,
        system: System,
        *,
        modes: int = 0,
        loads: Loads = Loads(),
        solver: SolverSettings = SolverSettings(),
        refresh: float = REFRESH,
        polar_inertia: float | None = None,
        unbalance_scale: float = 1.0,
    ):
        if system.basis is not None:
            raise ValueError("pass the full system; the time domain reduces it itself (modes=r)")
        if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) or not 0 <= modes <= system.half:
            raise ValueError(f"modes per plane must be 0 (full model) .. {system.half}, got {modes!r}")
        if not math.isfinite(unbalance_scale):
            raise ValueError(f"unbalance_scale must be finite, got {unbalance_scale}")
        self.system, self.modes, self.loads, self.solver, self.refresh = system, int(modes), loads, solver, refresh
        self.polar_inertia = polar_inertia if polar_inertia is not None else system.polar_inertia
        self.unbalance = (1.0 if loads.unbalance else 0.0) * float(unbalance_scale)
        self.force_dofs = tuple(int(d) for f in loads.forces for d in system.user_node_dofs(f.node)[[0, 2]])
        self.anisotropic = any(not b.is_isotropic for b, *_ in supports(system))
        self.callable_forces = any(f.function is not None for f in loads.forces)
        self.coords: Coordinates | None = None
        self.rhs_calls = 0
        self._ivp_method: str | None = None

    # -- which propagators apply ------------------------------------------------------------
    def fast_allowed(self) -> bool:
        """Whether the exact and Magnus propagators may be used (linear, isotropic, held forces)."""
        return self.solver.fast and not self.anisotropic and not self.callable_forces

    def ivp_method(self, kinematics=None) -> str:
        """The solve_ivp method of this run: the forced one, or what ``solver.ivp_method`` "auto" picks."""
        if self.solver.method in IVP_METHODS:
            return self.solver.method
        if self.solver.ivp_method != "auto":
            return self.solver.ivp_method
        if self._ivp_method is None:
            self._ivp_method = choice.ivp_method(self.coordinates(0.0) if self.coords is None else self.coords, kinematics)
        return self._ivp_method

    # -- coordinates ------------------------------------------------------------------------
    def coordinates(self, speed: float) -> Coordinates:
        """The coordinates at speed Ω: the same object until the reduced basis needs a refresh."""
        if self.modes == 0:
            if self.coords is None:
                self.coords = Coordinates(self.system, None, 0.0, self.force_dofs)
            return self.coords
        c = self.coords
        scale = max(abs(c.speed), REFRESH_FLOOR) if c is not None else 0.0
        if c is None or abs(speed - c.speed) > self.refresh * scale:
            self.coords = Coordinates(self.system, modal_basis(self.system, speed, self.modes), speed, self.force_dofs)
        return self.coords

    @staticmethod
    def rebase(x: np.ndarray, old: Coordinates, new: Coordinates) -> np.ndarray:
        """A state (q, q̇, [θ, Ω]) in ``old`` coordinates expressed in ``new`` ones."""
        if new is old:
            return x
        q, v = old.physical(x[: old.n]), old.physical(x[old.n : 2 * old.n])
        return np.concatenate([new.project(q), new.project(v), x[2 * old.n :]])

    # -- right-hand side and Jacobian for solve_ivp ----------------------------------------
    def rhs(self, c: Coordinates, kinematics):
        """f(t, x) of ẋ = f for x = (q, q̇) (plus (θ, Ω) for a torque drive), in c's coordinates."""
        n = c.n
        varying = [f for f in self.loads.forces if f.function is not None]
        # The load columns: M⁻¹[U, V, L_Y, L_Z, forces' (Y, Z)], the held forces with their values.
        gc, gs = stationary_loads(
            self.loads.gravity, [(f.fy, f.fz) if f.function is None else (0.0, 0.0) for f in self.loads.forces]
        )
        # a = M⁻¹[−K q − Ω D q + Ω² N q − Ω̇ H q − C v − Ω G v + (uΩ², uΩ̇) (U, V) + Σ (g_c cos θ + g_s sin θ) L]
        columns = np.column_stack([c.Mloads, c.Mi @ c.force_P.T])
        big = np.hstack([c.MK, c.MD, c.MN, c.MH, c.MC, c.MG, columns[:, :2], columns[:, 2:] @ np.column_stack([gc, gs])])
        ub = self.unbalance
        torque = isinstance(kinematics, TorqueDrive)
        cos, sin, concat = math.cos, math.sin, np.concatenate
        ext = self._external(c, varying) if (varying or c.anisotropic or c.varying) else None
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
            w = concat((q, om * q, om2 * q, dom * q, v, om * v, (om2 * ub, dom * ub, ct, st)))
            a = big @ w
            if ext is not None:
                a = a + ext(t, q, v, om, ct, st)
            if torque:
                return concat((v, a, (om, dom)))
            return concat((v, a))

        return f

    def _external(self, c: Coordinates, varying_forces):
        """Forces given as functions of t, anisotropic and speed-dependent bearings, in c's coordinates."""
        index = [i for i, f in enumerate(self.loads.forces) if f.function is not None]
        cols = [2 * i + k for i in index for k in (0, 1)]
        MiF = (c.Mi @ c.force_P.T)[:, cols]  # (n, 2 f) of the forces given as functions

        def ext(t, q, v, om, ct, st):
            out = 0.0
            if varying_forces:
                gc, gs = stationary_loads((0.0, 0.0), [f.function(t) for f in varying_forces])
                out = out + MiF @ rotating_loads(gc, gs, ct, st)[2:]
            for term in c.varying:  # Eq. (24) at Ω in place of the assembled blocks
                Cb, Kb, Db, _, _ = rotating_blocks(term.bearing, om)
                C0, K0, D0 = term.assembled
                qb, vb = term.P @ q, term.P @ v
                out = out - term.MiP @ (((Kb - K0) + om * (Db - D0)) @ qb + (Cb - C0) @ vb)
            for term in c.anisotropic:  # the periodic part, applied in S
                Kd, Cd = term.deviatoric if not term.varying else split_isotropic(term.bearing, om)[2:]
                R = np.array([[ct, -st], [st, ct]])
                qb, vb = term.P @ q, term.P @ v
                F = -R.T @ (Kd @ (R @ qb) + Cd @ (R @ (vb + om * (J2 @ qb))))
                out = out + term.MiP @ F
            return out

        return ext

    def jacobian(self, c: Coordinates, kinematics):
        """∂f/∂x of :meth:`rhs` for a kinematic drive (the linear part; bearings at Ω included)."""
        n = c.n
        eye = np.eye(n)

        def jac(t, x):
            om, dom, th = kinematics.state(t)
            Kq, Cv = c.lower(om, dom)
            J = np.zeros((2 * n, 2 * n))
            J[:n, n:] = eye
            J[n:, :n] = Kq
            J[n:, n:] = Cv
            if c.anisotropic:
                # The periodic part applied in S (see _external): −Rᵀ K_dev R q_b − Rᵀ C_dev R (q̇_b + Ω J q_b).
                # Left out, a stiff anisotropic bearing makes Radau's Newton iteration stall.
                ct, st = math.cos(th), math.sin(th)
                R = np.array([[ct, -st], [st, ct]])
                for term in c.anisotropic:
                    Kd, Cd = term.deviatoric if not term.varying else split_isotropic(term.bearing, om)[2:]
                    CR = R.T @ Cd @ R
                    KR = R.T @ Kd @ R + om * (CR @ J2)
                    J[n:, :n] -= term.MiP @ KR @ term.P
                    J[n:, n:] -= term.MiP @ CR @ term.P
            return J

        return jac

    def integrate(self, t0: float, t1: float, x0: np.ndarray, kinematics, t_eval=None, atol=None):
        """solve_ivp from t0 to t1 from the state x0 in the current coordinates; returns its result."""
        c = self.coords
        f = self.rhs(c, kinematics)
        counter = [0]

        def fc(t, x):
            counter[0] += 1
            return f(t, x)

        method = self.ivp_method(kinematics)
        kwargs = {}
        if method in ("Radau", "BDF", "LSODA") and not isinstance(kinematics, TorqueDrive):
            kwargs["jac"] = self.jacobian(c, kinematics)
        sol = solve_ivp(fc, (t0, t1), x0, method=method, t_eval=t_eval, rtol=self.solver.rtol, atol=atol, **kwargs)
        self.rhs_calls += counter[0]
        return sol

    def default_atol(self, kinematics, rtol: float) -> np.ndarray:
        """Absolute tolerances scaled from the static response, per integrated coordinate (q, q̇)."""
        c = self.coords
        if isinstance(kinematics, SpeedTable):
            speed = kinematics.max_speed
        elif isinstance(kinematics, TorqueDrive):
            speed = max(abs(kinematics.initial_speed), 100.0)
        else:
            speed = float(kinematics)
        u, v, ly, lz = c.loads.T
        gy, gz = self.loads.gravity
        Q = self.unbalance * max(speed, 1.0) ** 2 * (np.abs(u) + np.abs(v)) + math.hypot(gy, gz) * (np.abs(ly) + np.abs(lz))
        q = np.abs(np.linalg.solve(c.regularized_stiffness(), Q))
        scale = max(float(q.max()), 1e-12) if np.any(q) else 1e-9
        w = max(speed, c.lowest_frequency())
        atol_q = np.full(c.n, rtol * scale)
        return np.concatenate([atol_q, atol_q * w])

    # -- steady and static states ----------------------------------------------------------
    def static_sag(self, angle: float) -> np.ndarray:
        """Physical static deflection under gravity at standstill and spin angle θ, all bearing
        stiffness included (the anisotropic part turned into R at θ)."""
        s = self.system
        K = full_stiffness(s, 0.0).tolil()
        c, sn = math.cos(angle), math.sin(angle)
        R = np.array([[c, -sn], [sn, c]])
        for bearing, dofs, _, _, _ in supports(s):
            if not bearing.is_isotropic:  # never on a pedestal (assembly._check)
                Kd = split_isotropic(bearing, 0.0)[2]
                K[np.ix_(dofs, dofs)] = K[np.ix_(dofs, dofs)].toarray() + R.T @ Kd @ R
        return scipy.sparse.linalg.spsolve(K.tocsc(), s.gravity_load(angle, self.loads.gravity))

    def steady_state(self, speed: float, angle: float, accel: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Physical (q, q̇) of the steady unbalance + gravity response (Eqs. 36, 39) at (Ω, θ).

        For a reduced model it is the reduced model's own steady state, mapped back.
        """
        c = self.coordinates(speed)
        K = c.stiffness(speed, accel)
        u, v, ly, lz = c.loads.T
        q = np.linalg.solve(K, self.unbalance * (speed**2 * u + accel * v))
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
        return c.physical(q), c.physical(dq)


def spin_velocity(q: np.ndarray, half: int) -> np.ndarray:
    """q̇_R of a motion fixed in S: −J q per node pair ((Y, Z) → (Z, −Y))."""
    return np.concatenate([q[half:], -q[:half]])
