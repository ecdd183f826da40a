"""Step-by-step driving of the simulator, for co-simulation (the FMU) and control loops.

Between two communication points the inputs are held: in kinematic mode the speed
follows Ω(t) = Ω_k + Ω̇_k (t − t_k) with θ integrated exactly, so the Ω̇ terms are
right within the step (an importer that leaves Ω̇ at 0 while changing Ω makes a
staircase of speeds: each step then has Ω̇ = 0 and the jumps excite nothing through
the Ω̇ terms, but the unbalance force jumps); in torque mode the spin speed is a
state driven by the held drive torque.  External forces (stationary frame) are held.

How a step is integrated (``method="exact"``, the default, isotropic bearings)
-------------------------------------------------------------------------------
Within a step the equation of :mod:`rotorsim.simulate` is linear in x = (q, q̇)
with held inputs, and its loads are constants or turn with θ:

    ẋ = A(Ω, Ω̇) x + b(Ω, Ω̇) + B_r (g_c cos θ + g_s sin θ),

where B_r holds M⁻¹ times the gravity and force load vectors and (g_c, g_s) their
stationary-frame coefficients.  cos θ and sin θ obey a linear ODE themselves
(ċ = −Ω s, ṡ = Ω c), so the augmented state (x, load states) is linear too:

* Ω̇ = 0 (constant speed): the augmented matrix is constant and the step is the
  exact discrete transition expm(𝒜 h) (Van Loan), cached per (Ω, h, basis); the
  load coefficients stay outside the cached matrix, so any held forces reuse it.
* Ω̇ ≠ 0 (kinematic ramp, torque drive): a fourth-order Magnus step with two Gauss
  points on the compact augmented matrix (x, cos θ, sin θ, 1), in sub-steps of at
  most ``max_substep``; in torque mode (θ, Ω) are integrated first with classical
  RK4 through the Gauss points (the spin does not depend on the lateral motion).

``method="solve_ivp"`` keeps the reference path: one solve_ivp call per step.
Anisotropic bearings (periodic coefficients) always use it.

The reduced model's basis is checked for a refresh at the same instants as
:func:`rotorsim.simulate.simulate` checks it (every ``refresh_interval`` s, the
solver's segment by default), so that both give the same results.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict

import numpy as np
import scipy.linalg

from .profiles import SpeedTable, TorqueDrive
from .simulate import Force, Loads, Simulator, SolverSettings, _Recorder, default_atol
from .system import System

_GAUSS = (0.5 - math.sqrt(3.0) / 6.0, 0.5 + math.sqrt(3.0) / 6.0)
_MAGNUS_C = math.sqrt(3.0) / 12.0
METHODS = ("exact", "solve_ivp")
_TAYLOR = [1.0 / math.factorial(k) for k in range(17)]
_PS_COEFFS = np.array([_TAYLOR[4 * k : 4 * k + 4] for k in range(4)])


def expm_taylor(X: np.ndarray) -> np.ndarray:
    """exp(X) by scaling and squaring of the degree-16 Taylor polynomial (matrix products only).

    After scaling to ‖X/2^s‖₁ ≤ 1 the truncation error is below 1/17! ≈ 3e-15, as
    accurate as scipy's Padé expm here and faster for the small matrices of a step
    (no LU solve, whose LAPACK call dominates at this size, and fewer array calls).
    """
    N = X.shape[0]
    norm = float(np.abs(X).sum(axis=0).max())
    s = max(0, math.ceil(math.log2(norm))) if norm > 1.0 else 0
    powers = np.empty((4, N, N))
    powers[0] = np.eye(N)
    Y = powers[1]
    np.multiply(X, 0.5**s, out=Y)
    np.matmul(Y, Y, out=powers[2])
    np.matmul(powers[2], Y, out=powers[3])
    Y4 = powers[2] @ powers[2]
    # Paterson-Stockmeyer in Y⁴: B_k = c_k I + c_{k+1} Y + c_{k+2} Y² + c_{k+3} Y³ (one product),
    # then (((B12 + c16 Y⁴) Y⁴ + B8) Y⁴ + B4) Y⁴ + B0.
    B = (_PS_COEFFS @ powers.reshape(4, -1)).reshape(4, N, N)
    E = B[3] + _TAYLOR[16] * Y4
    for k in (2, 1, 0):
        E = E @ Y4
        E += B[k]
    for _ in range(s):
        E = E @ E
    return E


class _ExactPropagator:
    """The linear-in-a-step form of one set of coordinates: blocks of A, load matrices, caches.

    Rotating-frame loads: gravity g_Y L_Y + g_Z L_Z and forces (F_Y, F_Z) at the force
    nodes, each a column of ``Br`` with coefficients g_c cos θ + g_s sin θ.
    """

    def __init__(self, sim: Simulator, c, force_nodes: tuple[int, ...], cache_size: int = 64):
        n = c.n
        self.n, self.c = n, c
        Mi = c.Mi
        self.MK, self.MD, self.MN, self.MH = -Mi @ c.K, -Mi @ c.D, Mi @ c.N, -Mi @ c.H
        self.MC, self.MG = -Mi @ c.C, -Mi @ c.G
        u, v, ly, lz = c.loads.T
        self.MU, self.MV = Mi @ u, Mi @ v
        cols = [Mi @ ly, Mi @ lz]
        for node in force_nodes:
            dofs = sim.system.user_node_dofs(node)[[0, 2]]
            MiP = Mi @ c.P[dofs].T  # (n, 2): forces along rotating Y and Z
            cols += [MiP[:, 0], MiP[:, 1]]
        self.Br = np.column_stack(cols)  # (n, mr), acceleration rows only
        self.mr = self.Br.shape[1]
        self.cache_size = cache_size
        self._cache: OrderedDict = OrderedDict()
        # Balancing frequency of the Magnus exponential: sqrt of the largest stiffness/mass ratio.
        self.velocity_scale = math.sqrt(max(float(np.abs(self.MK).sum(axis=1).max()), 1.0))
        size = 2 * n + 3
        self._template = np.zeros((size, size))
        self._template[:n, n : 2 * n] = self.velocity_scale * np.eye(n)

    # -- matrices ----------------------------------------------------------------------------
    def lower(self, speed: float, accel: float) -> tuple[np.ndarray, np.ndarray]:
        """Acceleration rows of A: (∂a/∂q, ∂a/∂q̇) at (Ω, Ω̇)."""
        return self.MK + speed * self.MD + speed * speed * self.MN + accel * self.MH, self.MC + speed * self.MG

    def _constant_speed(self, speed: float, h: float, ub: float):
        key = (speed, h, ub)
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        n, mr = self.n, self.mr
        size = 2 * n + 1 + 2 * mr
        Aug = np.zeros((size, size))
        Kq, Cv = self.lower(speed, 0.0)
        Aug[:n, n : 2 * n] = np.eye(n)
        Aug[n : 2 * n, :n] = Kq
        Aug[n : 2 * n, n : 2 * n] = Cv
        Aug[n : 2 * n, 2 * n] = ub * speed * speed * self.MU
        i_c, i_s = 2 * n + 1, 2 * n + 1 + mr
        Aug[n : 2 * n, i_c:i_s] = self.Br
        Aug[i_c:i_s, i_s:] = -speed * np.eye(mr)
        Aug[i_s:, i_c:i_s] = speed * np.eye(mr)
        E = scipy.linalg.expm(Aug * h)
        # One matrix acting on (x, 1, a, b): x(h) = Φ x + ψ + Ψ_c a + Ψ_s b.
        T = E[: 2 * n, :].copy()
        self._cache[key] = T
        if len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return T

    # -- steps -------------------------------------------------------------------------------
    def step_constant(self, x: np.ndarray, speed: float, angle: float, h: float, ub: float, gc: np.ndarray, gs: np.ndarray):
        """Exact step at constant Ω from x with rotating-load coefficients (g_c, g_s)."""
        T = self._constant_speed(speed, h, ub)
        c0, s0 = math.cos(angle), math.sin(angle)
        a = gc * c0 + gs * s0
        b = gc * s0 - gs * c0
        return T @ np.concatenate((x, (1.0,), a, b))

    def step_magnus(self, x: np.ndarray, angle: float, h: float, ub: float, gc, gs, kin1, kin2) -> np.ndarray:
        """Fourth-order Magnus step; kin1, kin2 = (Ω, Ω̇) at the two Gauss points.

        The exponential is taken in balanced coordinates (q, q̇/ω_s) with ω_s ≈ the
        highest natural frequency, so that its norm is ≈ ω_max h instead of ω_max² h.
        """
        n, w_s = self.n, self.velocity_scale
        bc, bs = (self.Br @ gc) / w_s, (self.Br @ gs) / w_s

        def aug(speed, accel):
            A = self._template.copy()
            Kq, Cv = self.lower(speed, accel)
            A[n : 2 * n, :n] = Kq / w_s
            A[n : 2 * n, n : 2 * n] = Cv
            A[n : 2 * n, 2 * n] = bc
            A[n : 2 * n, 2 * n + 1] = bs
            A[n : 2 * n, 2 * n + 2] = (ub / w_s) * (speed * speed * self.MU + accel * self.MV)
            A[2 * n, 2 * n + 1] = -speed
            A[2 * n + 1, 2 * n] = speed
            return A

        A1, A2 = aug(*kin1), aug(*kin2)
        Om = (0.5 * h) * (A1 + A2) + (_MAGNUS_C * h * h) * (A2 @ A1 - A1 @ A2)
        w0 = np.concatenate((x[:n], x[n:] / w_s, (math.cos(angle), math.sin(angle), 1.0)))
        w = expm_taylor(Om) @ w0
        return np.concatenate((w[:n], w[n : 2 * n] * w_s))


class _OutputMap:
    """The rows of q and q̇ the outputs need, for one set of coordinates (same formulas as the recorder)."""

    def __init__(self, c, recorder: _Recorder):
        self.c = c
        ns, nb = len(recorder.iy), len(recorder.bearing_dofs)
        rows = np.concatenate([recorder.iy, recorder.iz] + [np.asarray(d[:2]) for d in recorder.bearing_dofs]).astype(int)
        self.ns, self.nb = ns, nb
        P = np.eye(c.system.ndof) if c.basis is None else c.basis
        self.Pq = P[rows]
        self.Pv = P[rows[2 * ns :]]
        self.residual = None if c.residual is None else c.residual[rows]
        self.coeffs = [(Ks, Cs) for Ks, Cs in recorder.bearing_coeffs]

    def __call__(self, x: np.ndarray, speed: float, accel: float, angle: float, ub: float, gravity, forces=()) -> tuple:
        n = self.c.n
        ct, st = math.cos(angle), math.sin(angle)
        q = self.Pq @ x[:n]
        if self.residual is not None:
            gy, gz = gravity
            coeffs = [ub * speed * speed, ub * accel, gy * ct + gz * st, gz * ct - gy * st]
            for fy, fz in forces:  # the external forces resolved in R, as in the recorder
                coeffs += [ct * fy + st * fz, -st * fy + ct * fz]
            q = q + self.residual @ np.array(coeffs)
        v = self.Pv @ x[n : 2 * n]
        ns = self.ns
        qy, qz = q[:ns], q[ns : 2 * ns]
        y, z = ct * qy - st * qz, st * qy + ct * qz
        fy, fz = np.zeros(self.nb), np.zeros(self.nb)
        for j, (Ks, Cs) in enumerate(self.coeffs):
            Y, Z = q[2 * ns + 2 * j], q[2 * ns + 2 * j + 1]
            dY, dZ = v[2 * j] - speed * Z, v[2 * j + 1] + speed * Y
            ys, zs = ct * Y - st * Z, st * Y + ct * Z
            vys, vzs = ct * dY - st * dZ, st * dY + ct * dZ
            fy[j] = -(Ks[0, 0] * ys + Ks[0, 1] * zs + Cs[0, 0] * vys + Cs[0, 1] * vzs)
            fz[j] = -(Ks[1, 0] * ys + Ks[1, 1] * zs + Cs[1, 0] * vys + Cs[1, 1] * vzs)
        return y, z, fy, fz


class RotorStepper:
    """Advance a rotor one communication step at a time.

    Parameters
    ----------
    system : System
        Full assembled system.
    modes : int
        Modes per plane of the reduced model (0 = full).
    loads : Loads
        Gravity and unbalance; ``forces`` lists the nodes that take external force inputs.
    drive : {"kinematic", "torque"}
    load_torque, load_viscous, load_quadratic : float
        Load torque model of the torque drive (see :class:`rotorsim.profiles.TorqueDrive`).
    sensor_nodes : sequence of int
        1-based nodes whose stationary displacements are reported.
    solver : SolverSettings
        Used by ``method="solve_ivp"``; its ``segment`` is the default refresh interval.
    method : {"exact", "solve_ivp"}
        How a step is integrated (see the module docstring).
    refresh_interval : float or None
        Reduced model: simulated time between checks of the basis speed (s); None takes
        ``solver.segment`` as :func:`rotorsim.simulate.simulate` does, 0 checks every step.
    max_substep : float or None
        Longest Magnus sub-step when the speed changes within a step (s).  None takes
        0.5 ms for a reduced model and 0.25 ms for the full one: the Magnus error goes as
        h⁴, and these keep the general rotor's run-ups within 1e-7 .. 3e-7 of simulate()
        at rtol 1e-12 (tests/test_fmu_stepper.py).
    unbalance_scale : float
        Factor on the unbalance loads (U, V are linear in the eccentricities).
    """

    def __init__(
        self,
        system: System,
        *,
        modes: int = 0,
        loads: Loads = Loads(),
        drive: str = "kinematic",
        load_torque: float = 0.0,
        load_viscous: float = 0.0,
        load_quadratic: float = 0.0,
        sensor_nodes=None,
        solver: SolverSettings = SolverSettings(rtol=1e-8),
        method: str = "exact",
        refresh_interval: float | None = None,
        max_substep: float | None = None,
        unbalance_scale: float = 1.0,
    ):
        if drive not in ("kinematic", "torque"):
            raise ValueError(f"drive must be 'kinematic' or 'torque', got {drive!r}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
        if max_substep is None:
            max_substep = 5e-4 if modes else 2.5e-4
        if not max_substep > 0:
            raise ValueError(f"max_substep must be > 0 s, got {max_substep}")
        if system.pedestals:  # its bearing-force outputs read the shaft's motion alone
            nodes = [p.node for p in system.pedestals]
            raise ValueError(
                f"the step-by-step engine (FMU) does not take pedestals yet (pedestals at nodes {nodes}); use simulate"
            )
        self.system, self.drive = system, drive
        self.loads = loads
        self.load_model = (load_torque, load_viscous, load_quadratic)
        self.sim = Simulator(system, modes=modes, loads=loads, solver=solver)
        if not math.isfinite(unbalance_scale):
            raise ValueError(f"unbalance_scale must be finite, got {unbalance_scale}")
        self.sim.unbalance_factor *= float(unbalance_scale)
        self.sensor_nodes = tuple(sensor_nodes or system.user_nodes)
        self.recorder = _Recorder(system, self.sensor_nodes, loads, self.sim)
        self.method = method if not self.sim._aniso else "solve_ivp"
        self.refresh_interval = solver.segment if refresh_interval is None else float(refresh_interval)
        self.max_substep = float(max_substep)
        self.force_nodes = tuple(f.node for f in loads.forces)
        #: Speed (rad/s) that scales the default absolute tolerance (the largest expected).
        self.reference_speed = 1000.0
        self._atol: dict = {}
        self._propagators: dict = {}
        self._outmap: _OutputMap | None = None
        self.reset()

    # -- state ---------------------------------------------------------------------------
    def reset(
        self,
        speed: float = 0.0,
        angle: float = 0.0,
        initial: str = "steady",
        *,
        acceleration: float = 0.0,
        drive_torque: float | None = None,
    ) -> None:
        """Start at time 0 at (Ω, θ) in the steady state ("steady"), static sag or at rest.

        ``acceleration`` (kinematic) or ``drive_torque`` (torque mode) set Ω̇ at t = 0,
        which enters the steady state as in :func:`rotorsim.simulate.simulate`.
        """
        if initial not in ("steady", "sag", "rest"):
            raise ValueError(f"initial must be 'steady', 'sag' or 'rest', got {initial!r}")
        self.t, self.speed, self.angle = 0.0, float(speed), float(angle)
        self.drive_torque = 0.0 if drive_torque is None else float(drive_torque)
        if self.drive == "torque":
            self.accel = self._spin_torque(self.speed) / self.sim.polar_inertia
        else:
            self.accel = float(acceleration)
        self.sim.coords = None
        self._propagators = {}
        self._checked = 0
        c = self.sim._coords_for(self.speed)
        if initial == "rest":
            q, v = np.zeros(self.system.ndof), np.zeros(self.system.ndof)
        elif initial == "sag":
            q = np.linalg.solve(self.system.K, self.system.gravity_load(angle, self.loads.gravity))
            v = self.speed * np.concatenate([q[self.system.half :], -q[: self.system.half]])
        else:
            q, v = self.sim.steady_state(self.speed, self.angle, self.accel)
        self.x = np.concatenate([c.project(q), c.project(v)])
        self._forces = {f.node: (f.fy, f.fz) for f in self.loads.forces}

    def get_state(self) -> dict:
        """Everything needed to restore this instant exactly (the basis included)."""
        c = self.sim.coords
        return {
            "t": self.t,
            "speed": self.speed,
            "angle": self.angle,
            "accel": self.accel,
            "x": self.x.copy(),
            "basis_speed": c.speed,
            "coords": c,
            "forces": dict(self._forces),
            "drive_torque": self.drive_torque,
            "checked": self._checked,
        }

    def set_state(self, state: dict) -> None:
        self.t, self.speed, self.angle, self.accel = state["t"], state["speed"], state["angle"], state["accel"]
        self.x = np.array(state["x"], dtype=float)
        self.sim.coords = state["coords"]
        self._forces = dict(state["forces"])
        self.drive_torque = state["drive_torque"]
        self._checked = int(
            state.get("checked", math.floor(self.t / self.refresh_interval + 1e-9) if self.refresh_interval else 0)
        )

    @staticmethod
    def state_to_bytes(state: dict) -> bytes:
        """A :meth:`get_state` dict as bytes (the basis is kept as its speed)."""
        head = np.array(
            [
                state["t"],
                state["speed"],
                state["angle"],
                state["accel"],
                state["basis_speed"],
                state["drive_torque"],
                state.get("checked", 0),
            ]
        )
        forces = np.array([[k, *v] for k, v in sorted(state["forces"].items())], dtype=float).reshape(-1, 3)
        sizes = np.array([len(state["x"]), len(forces), len(head)], dtype=float)
        return np.concatenate([sizes, head, state["x"], forces.ravel()]).tobytes()

    def serialize(self) -> bytes:
        """The state as bytes (the basis is rebuilt from its speed on restore)."""
        return self.state_to_bytes(self.get_state())

    def deserialize(self, data: bytes) -> None:
        arr = np.frombuffer(data, dtype=float)
        if arr.size < 3:
            raise ValueError("serialized state is too short")
        nx, nf, nh = int(arr[0]), int(arr[1]), int(arr[2])
        if arr.size != 3 + nh + nx + 3 * nf or nh != 7:
            raise ValueError("serialized state is damaged or from another version")
        t, speed, angle, accel, basis_speed, torque, checked = arr[3 : 3 + nh]
        x = arr[3 + nh : 3 + nh + nx]
        forces = arr[3 + nh + nx :].reshape(nf, 3)
        if {int(k) for k in forces[:, 0]} != set(self._forces):
            raise ValueError("serialized state has other force nodes than this model")
        self.sim.coords = None
        c = self.sim._coords_for(basis_speed)
        if 2 * c.n != nx:
            raise ValueError("serialized state does not match this model")
        self.set_state(
            {
                "t": float(t),
                "speed": float(speed),
                "angle": float(angle),
                "accel": float(accel),
                "x": x,
                "coords": c,
                "forces": {int(k): (fy, fz) for k, fy, fz in forces},
                "drive_torque": float(torque),
                "checked": int(checked),
            }
        )

    # -- inputs and stepping ------------------------------------------------------------------
    def set_force(self, node: int, fy: float, fz: float) -> None:
        if node not in self._forces:
            raise KeyError(f"node {node} takes no force input; force nodes: {sorted(self._forces)}")
        if not (math.isfinite(fy) and math.isfinite(fz)):
            raise ValueError(f"force at node {node} must be finite, got ({fy}, {fz}) N")
        self._forces[node] = (float(fy), float(fz))

    def _spin_torque(self, speed: float) -> float:
        """Net torque on the spin (N m), as :meth:`rotorsim.profiles.TorqueDrive.torque`."""
        T0, c1, c2 = self.load_model
        friction = T0 * (math.copysign(1.0, speed) if speed != 0 else 0.0)
        return self.drive_torque - friction - c1 * speed - c2 * speed * abs(speed)

    def step(
        self, dt: float, *, speed: float | None = None, acceleration: float = 0.0, drive_torque: float | None = None
    ) -> None:
        """Advance by dt (s) with the inputs held; kinematic mode takes (speed, acceleration)."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"step size must be a positive finite number of seconds, got {dt}")
        if self.drive == "kinematic":
            if speed is None or not math.isfinite(speed) or not math.isfinite(acceleration):
                raise ValueError(f"kinematic drive needs finite speed and acceleration inputs, got {speed}, {acceleration}")
            speed, acceleration = float(speed), float(acceleration)
        elif drive_torque is not None:
            if not math.isfinite(drive_torque):
                raise ValueError(f"drive torque must be finite, got {drive_torque}")
            self.drive_torque = float(drive_torque)
        if self.method == "exact":
            self._step_exact(dt, speed, acceleration)
        else:
            self._step_solve_ivp(dt, speed, acceleration)
        self._check_refresh(self.speed)

    def _check_refresh(self, speed: float) -> None:
        """Refresh the reduced basis at the instants simulate() would: segment starts.

        simulate() checks at t = k × segment before recording the sample at t, so the
        check follows the step that reaches t and the outputs at t are in the new basis.
        """
        if not self.sim.modes:
            return
        if self.refresh_interval > 0:
            k = math.floor(self.t / self.refresh_interval + 1e-9)
            if k <= self._checked:
                return
            self._checked = k
        self._maybe_refresh(speed)

    def _step_solve_ivp(self, dt: float, speed, acceleration) -> None:
        t0, t1 = self.t, self.t + dt
        sim = self.sim
        sim.loads = dataclasses.replace(self.loads, forces=tuple(Force(k, *v) for k, v in sorted(self._forces.items())))
        n = sim.coords.n
        if self.drive == "kinematic":
            kin = SpeedTable((t0, t1), (speed, speed + acceleration * dt), angle0=self.angle)
            x0 = self.x[: 2 * n]
        else:
            T0, c1, c2 = self.load_model
            kin = TorqueDrive(self.drive_torque, T0, c1, c2, polar_inertia=sim.polar_inertia)
            x0 = np.concatenate([self.x[: 2 * n], [self.angle, self.speed]])
        atol = sim.solver.atol
        if atol is None:
            atol = self._atol.get(id(sim.coords))
            if atol is None:
                probe = SpeedTable.constant(max(abs(self.speed), self.reference_speed))
                atol = default_atol(sim, probe, sim.solver.rtol)
                if self.drive == "torque":
                    atol = np.concatenate([atol, [1e-9, 1e-9]])
                self._atol = {id(sim.coords): atol}
        sol = sim.advance(t0, t1, x0, kin, atol=atol)
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
            raise RuntimeError(f"integration failed at t = {t0:.6g} s: {sol.message}")
        xe = sol.y[:, -1]
        self.x = xe[: 2 * n]
        if self.drive == "kinematic":
            self.speed, self.accel, self.angle = kin.state(t1)
        else:
            self.angle, self.speed = float(xe[2 * n]), float(xe[2 * n + 1])
            self.accel = kin.torque(t1, self.speed) / sim.polar_inertia
        self.t = t1

    def _propagator(self) -> _ExactPropagator:
        c = self.sim.coords
        p = self._propagators.get(id(c))
        if p is None or p.c is not c:
            p = _ExactPropagator(self.sim, c, self.force_nodes)
            self._propagators = {id(c): p}
        return p

    def _load_coefficients(self) -> tuple[np.ndarray, np.ndarray]:
        """(g_c, g_s) of the rotating-frame loads: gravity, then (F_Y, F_Z) per force node."""
        gy, gz = self.loads.gravity
        gc, gs = [gy, gz], [gz, -gy]
        for node in self.force_nodes:
            fy, fz = self._forces[node]
            gc += [fy, fz]
            gs += [fz, -fy]
        return np.array(gc), np.array(gs)

    def _step_exact(self, dt: float, speed, acceleration) -> None:
        p = self._propagator()
        ub = self.sim.unbalance_factor
        gc, gs = self._load_coefficients()
        if self.drive == "kinematic" and acceleration == 0.0:
            x = p.step_constant(self.x, speed, self.angle, dt, ub, gc, gs)
            if not np.all(np.isfinite(x)):
                raise RuntimeError(f"the state is no longer finite after the step at t = {self.t:.6g} s")
            self.x, self.speed, self.accel = x, speed, 0.0
            self.angle += speed * dt
            self.t += dt
            return
        count = max(1, math.ceil(dt / self.max_substep - 1e-9))
        h = dt / count
        x, angle = self.x, self.angle
        om = speed if self.drive == "kinematic" else self.speed
        Ip = self.sim.polar_inertia
        for _ in range(count):
            if self.drive == "kinematic":
                a = acceleration
                kin1 = (om + a * _GAUSS[0] * h, a)
                kin2 = (om + a * _GAUSS[1] * h, a)
                x = p.step_magnus(x, angle, h, ub, gc, gs, kin1, kin2)
                angle += om * h + 0.5 * a * h * h
                om += a * h
            else:
                # Spin first: RK4 on (θ, Ω) through the Gauss points, then the lateral Magnus step.
                marks = (0.0, _GAUSS[0] * h, _GAUSS[1] * h, h)
                th_k, om_k, kins = angle, om, []
                for lo, hi in zip(marks[:-1], marks[1:]):
                    th_k, om_k = self._rk4_spin(th_k, om_k, hi - lo, Ip)
                    kins.append((om_k, self._spin_torque(om_k) / Ip))
                x = p.step_magnus(x, angle, h, ub, gc, gs, kins[0], kins[1])
                angle, om = th_k, om_k
        if not np.all(np.isfinite(x)):
            raise RuntimeError(f"the state is no longer finite after the step at t = {self.t:.6g} s")
        self.x, self.angle, self.speed = x, angle, om
        self.accel = acceleration if self.drive == "kinematic" else self._spin_torque(om) / Ip
        self.t += dt

    def _rk4_spin(self, theta: float, speed: float, h: float, Ip: float) -> tuple[float, float]:
        f = self._spin_torque
        k1 = f(speed) / Ip
        k2 = f(speed + 0.5 * h * k1) / Ip
        k3 = f(speed + 0.5 * h * k2) / Ip
        k4 = f(speed + h * k3) / Ip
        w1, w2, w3 = speed + 0.5 * h * k1, speed + 0.5 * h * k2, speed + h * k3
        theta = theta + h / 6.0 * (speed + 2 * w1 + 2 * w2 + w3)
        return theta, speed + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def _maybe_refresh(self, speed: float) -> None:
        c = self.sim.coords
        c_new = self.sim._coords_for(speed)
        if c_new is not c:
            q, v = c.physical(self.x[None, : c.n])[0], c.physical(self.x[None, c.n : 2 * c.n])[0]
            self.x = np.concatenate([c_new.project(q), c_new.project(v)])

    # -- outputs -------------------------------------------------------------------------------
    def outputs(self) -> dict:
        """Stationary displacements of the sensor nodes (m), bearing forces (N), speed, angle.

        The same formulas as the recorder of :func:`rotorsim.simulate.simulate` (the
        static correction of a reduced model included), on the needed rows only.
        """
        c = self.sim.coords
        om = self._outmap
        if om is None or om.c is not c:
            om = self._outmap = _OutputMap(c, self.recorder)
        forces = [self._forces[f.node] for f in self.sim.loads.forces]
        y, z, fy, fz = om(self.x, self.speed, self.accel, self.angle, self.sim.unbalance_factor, self.loads.gravity, forces)
        return {
            "t": self.t,
            "speed": self.speed,
            "angle": self.angle,
            "acceleration": self.accel,
            "y": y,
            "z": z,
            "bearing_fy": fy,
            "bearing_fz": fz,
            "nodes": self.sensor_nodes,
            "bearing_nodes": self.recorder.bearing_nodes,
        }

    def recorded_outputs(self) -> dict:
        """:meth:`outputs` through the simulator's recorder (slower; the reference for tests)."""
        c = self.sim.coords
        X = self.x[None, :]
        if self.drive == "torque":
            X = np.concatenate([X, [[self.angle, self.speed]]], axis=1)
            kin = TorqueDrive(self.drive_torque, *self.load_model, polar_inertia=self.sim.polar_inertia)
        else:
            # The held profile through t: its Ω̇ is the last acceleration input.
            kin = SpeedTable((self.t, self.t + 1.0), (self.speed, self.speed + self.accel), angle0=self.angle)
        block = self.recorder.block(c, np.array([self.t]), X, kin, self.drive == "torque")
        return {
            "t": self.t,
            "speed": self.speed,
            "angle": self.angle,
            "acceleration": self.accel,
            "y": block.stationary.y[0].copy(),
            "z": block.stationary.z[0].copy(),
            "bearing_fy": block.bearing_fy[0].copy(),
            "bearing_fz": block.bearing_fz[0].copy(),
            "nodes": self.sensor_nodes,
            "bearing_nodes": block.bearing_nodes,
        }
