"""Step-by-step driving of the time-integration core, for co-simulation (the FMU) and control loops.

Between two communication points the inputs are held: in kinematic mode the speed
follows Ω(t) = Ω_k + Ω̇_k (t − t_k) with θ integrated exactly, so the Ω̇ terms are
right within the step (an importer that leaves Ω̇ at 0 while changing Ω makes a
staircase of speeds: each step then has Ω̇ = 0 and the jumps excite nothing through
the Ω̇ terms, but the unbalance force jumps); in torque mode the spin speed is a
state driven by the held drive torque.  External forces (stationary frame) are held.

How a step is integrated (``method="exact"``, the default, isotropic bearings; see
docs/time-integration.md):

* Ω̇ = 0: the exact transition expm(𝒜 h) of the augmented system, cached per (Ω, h);
  a staircase of new speeds takes the exact maps interpolated in speed instead;
* Ω̇ ≠ 0 held (kinematic ramp) or a held drive torque: Magnus step maps interpolated in
  the speed at the step's start (:class:`rotorsim.timedomain.propagators.SpeedInterpolated`),
  fitted once per (h, Ω̇) or (h, torque) to the solver's rtol, so that a step is two
  small products; in torque mode (θ, Ω) are advanced by the same RK4 sub-steps the maps
  assume (the spin does not depend on the lateral motion);
* an Ω̇ or torque input that changes at every step: direct Magnus steps (error-controlled
  sub-steps, one exponential each).

``method="solve_ivp"`` keeps the reference path: one solve_ivp call per step.
Anisotropic bearings and forces given as functions always use it.

The reduced model's basis is checked for a refresh at the same instants as
:func:`rotorsim.simulate.simulate` checks it (every ``refresh_interval`` s, the
solver's segment by default), so that both give the same results.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict

import numpy as np

from .profiles import SpeedTable, TorqueDrive, friction_torque
from .system import System
from .timedomain.equations import stationary_loads
from .timedomain.model import TimeDomainModel, spin_velocity
from .timedomain.output import OutputMap, load_coefficients
from .timedomain.propagators import (
    Augmented,
    Ramp,
    SpeedInterpolated,
    TooStiff,
    Torque,
    crossed_kinks,
    crossing_map,
    direct_map,
    expm_taylor,
    fold,
    kink_speeds,
)
from .timedomain.settings import Force, Loads, SolverSettings

METHODS = ("exact", "solve_ivp")
#: Width (rad/s) of the speed cells the step maps are fitted on (each may be halved by the fit),
#: and the Chebyshev degree of a cell (the general rotor needs 8 terms on a cell at rtol 1e-8).
CELL = 512.0
CELL_DEGREE = 10
#: What the last step held (saved with the state, so that a restored step takes the same path).
HELD_NONE, HELD_SPEED, HELD_ACCEL, HELD_TORQUE = 0, 1, 2, 3

__all__ = ["METHODS", "RotorStepper", "expm_taylor"]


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
        ``rtol`` is the tolerance of the fast propagators' fits and of solve_ivp; its
        ``segment`` is the default refresh interval.
    method : {"exact", "solve_ivp"}
        How a step is integrated (see the module docstring).
    refresh_interval : float or None
        Reduced model: simulated time between checks of the basis speed (s); None takes
        ``solver.segment`` as :func:`rotorsim.simulate.simulate` does, 0 checks every step.
    max_substep : float or None
        Longest Magnus sub-step (s) when the speed changes within a step; None leaves the
        number of sub-steps to the error control alone.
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
        if max_substep is not None and not max_substep > 0:
            raise ValueError(f"max_substep must be > 0 s, got {max_substep}")
        self.system, self.drive = system, drive
        self.loads = loads
        self.load_model = (load_torque, load_viscous, load_quadratic)
        self.model = TimeDomainModel(system, modes=modes, loads=loads, solver=solver, unbalance_scale=unbalance_scale)
        self.sensor_nodes = tuple(sensor_nodes or system.user_nodes)
        self.method = method if self.model.fast_allowed() else "solve_ivp"
        self.refresh_interval = solver.segment if refresh_interval is None else float(refresh_interval)
        self.max_substep = None if max_substep is None else float(max_substep)
        self.force_nodes = tuple(f.node for f in loads.forces)
        #: Speed (rad/s) that scales the default absolute tolerance (the largest expected).
        self.reference_speed = 1000.0
        self._atol: dict = {}
        self._aug: Augmented | None = None
        self._outmap: OutputMap | None = None
        self._interp: OrderedDict = OrderedDict()
        self._held = (HELD_NONE, 0.0)
        self._loads_key = None
        self._folded: OrderedDict = OrderedDict()
        self._torque_drive: Torque | None = None
        self._bearing_nodes = tuple(b.node for b in system.bearings)
        self._v: np.ndarray | None = None  # work array of the fast steps
        self._memo = None  # the last fast step's map (see _step_fast)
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
            self.accel = self._spin_torque(self.speed) / self.model.polar_inertia
        else:
            self.accel = float(acceleration)
        self.model.coords = None
        self._checked = 0
        self._held = (HELD_NONE, 0.0)
        self._memo = None
        c = self.model.coordinates(self.speed)
        if initial == "rest":
            q, v = np.zeros(self.system.ndof), np.zeros(self.system.ndof)
        elif initial == "sag":
            q = self.model.static_sag(angle)
            v = self.speed * spin_velocity(q, self.system.half)
        else:
            q, v = self.model.steady_state(self.speed, self.angle, self.accel)
        self.x = np.concatenate([c.project(q), c.project(v)])
        self._forces = {f.node: (f.fy, f.fz) for f in self.loads.forces}
        self._loads_key = None

    @property
    def sim(self) -> TimeDomainModel:
        """The time-domain model (coordinates, solve_ivp) this stepper drives."""
        return self.model

    def get_state(self) -> dict:
        """Everything needed to restore this instant exactly (the basis included)."""
        c = self.model.coords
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
            "held": self._held,
        }

    def set_state(self, state: dict) -> None:
        self.t, self.speed, self.angle, self.accel = state["t"], state["speed"], state["angle"], state["accel"]
        self.x = np.array(state["x"], dtype=float)
        self.model.coords = state["coords"]
        self._forces = dict(state["forces"])
        self._loads_key = None
        self.drive_torque = state["drive_torque"]
        self._checked = int(
            state.get("checked", math.floor(self.t / self.refresh_interval + 1e-9) if self.refresh_interval else 0)
        )
        self._held = tuple(state.get("held", (HELD_NONE, 0.0)))
        self._memo = None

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
                *state.get("held", (HELD_NONE, 0.0)),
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
        if arr.size != 3 + nh + nx + 3 * nf or nh != 9:
            raise ValueError("serialized state is damaged or from another version")
        t, speed, angle, accel, basis_speed, torque, checked, held_kind, held_value = arr[3 : 3 + nh]
        x = arr[3 + nh : 3 + nh + nx]
        forces = arr[3 + nh + nx :].reshape(nf, 3)
        if {int(k) for k in forces[:, 0]} != set(self._forces):
            raise ValueError("serialized state has other force nodes than this model")
        self.model.coords = None
        c = self.model.coordinates(basis_speed)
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
                "held": (int(held_kind), float(held_value)),
            }
        )

    # -- inputs and stepping ------------------------------------------------------------------
    def set_force(self, node: int, fy: float, fz: float) -> None:
        if node not in self._forces:
            raise KeyError(f"node {node} takes no force input; force nodes: {sorted(self._forces)}")
        if not (math.isfinite(fy) and math.isfinite(fz)):
            raise ValueError(f"force at node {node} must be finite, got ({fy}, {fz}) N")
        if self._forces[node] != (float(fy), float(fz)):
            self._forces[node] = (float(fy), float(fz))
            self._loads_key = None  # the folded maps hold the loads: fold again

    def _spin_torque(self, speed: float) -> float:
        """Net torque on the spin (N m), as :meth:`rotorsim.profiles.TorqueDrive.torque`."""
        T0, c1, c2 = self.load_model
        return self.drive_torque - friction_torque(T0, speed, self.drive_torque) - c1 * speed - c2 * speed * abs(speed)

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
            try:
                self._step_fast(dt, speed, acceleration)
            except TooStiff:
                # Too stiff for Magnus steps of this length: the general integrator from here on.
                self.method = "solve_ivp"
                self._step_solve_ivp(dt, speed, acceleration)
        else:
            self._step_solve_ivp(dt, speed, acceleration)
        self._check_refresh(self.speed)

    def _check_refresh(self, speed: float) -> None:
        """Refresh the reduced basis at the instants simulate() would: segment starts.

        simulate() checks at t = k × segment before recording the sample at t, so the
        check follows the step that reaches t and the outputs at t are in the new basis.
        """
        if not self.model.modes:
            return
        if self.refresh_interval > 0:
            k = math.floor(self.t / self.refresh_interval + 1e-9)
            if k <= self._checked:
                return
            self._checked = k
        c = self.model.coords
        self.x = TimeDomainModel.rebase(self.x, c, self.model.coordinates(speed))

    def _step_solve_ivp(self, dt: float, speed, acceleration) -> None:
        t0, t1 = self.t, self.t + dt
        model = self.model
        model.loads = dataclasses.replace(self.loads, forces=tuple(Force(k, *v) for k, v in sorted(self._forces.items())))
        n = model.coords.n
        if self.drive == "kinematic":
            kin = SpeedTable((t0, t1), (speed, speed + acceleration * dt), angle0=self.angle)
            x0 = self.x[: 2 * n]
        else:
            T0, c1, c2 = self.load_model
            kin = TorqueDrive(
                self.drive_torque,
                T0,
                c1,
                c2,
                initial_speed=self.speed,
                initial_angle=self.angle,
                polar_inertia=model.polar_inertia,
            )
            x0 = np.concatenate([self.x[: 2 * n], [self.angle, self.speed]])
        atol = model.solver.atol
        if atol is None:
            atol = self._atol.get(id(model.coords))
            if atol is None:
                # 1e-3 of simulate()'s floor: a fresh start of the error control every step lets the
                # absolute floor dominate (over 120 steps at rtol 1e-11: 1.2e-7 of the orbit with the
                # same floor as simulate(), 6e-10 with this one, tests/test_time_domain_propagators.py).
                atol = 1e-3 * model.default_atol(max(abs(self.speed), self.reference_speed), model.solver.rtol)
                if self.drive == "torque":
                    atol = np.concatenate([atol, [1e-9, 1e-9]])
                self._atol = {id(model.coords): atol}
        sol = model.integrate(t0, t1, x0, kin, atol=atol)
        if not sol.success or not np.all(np.isfinite(sol.y[:, -1])):
            raise RuntimeError(f"integration failed at t = {t0:.6g} s: {sol.message}")
        xe = sol.y[:, -1]
        self.x = xe[: 2 * n]
        if self.drive == "kinematic":
            self.speed, _, self.angle = kin.state(t1)
            self.accel = acceleration  # the held input (the table holds its end speed after t1)
        else:
            self.angle, self.speed = float(xe[2 * n]), float(xe[2 * n + 1])
            self.accel = kin.torque(t1, self.speed) / model.polar_inertia
        self.t = t1

    # -- the fast propagators -----------------------------------------------------------------
    def _augmented(self) -> Augmented:
        c = self.model.coords
        if self._aug is None or self._aug.c is not c:
            self._aug = Augmented(c, self.model.unbalance)
            self._interp = OrderedDict()
        return self._aug

    def _held_loads(self) -> tuple[np.ndarray, np.ndarray]:
        """(g_c, g_s) of the held gravity and forces (made again when a force input changes)."""
        if self._loads_key is None:
            self._loads_key = tuple(self._forces[node] for node in self.force_nodes)
            self._gcs = stationary_loads(self.loads.gravity, list(self._loads_key))
            self._folded = OrderedDict()
        return self._gcs

    def _fold(self, key, T: np.ndarray) -> np.ndarray:
        """T acting on (x, 1, cos θ, sin θ) for the held loads, cached per key (and loads)."""
        gc, gs = self._held_loads()
        hit = self._folded.get(key)
        if hit is None or hit[0] is not T:
            hit = self._folded[key] = (T, fold(T, 2 * self.model.coords.n, gc, gs))
            if len(self._folded) > 64:
                self._folded.popitem(last=False)
        return hit[1]

    def _interpolated(self, key, drive, dt: float, speed: float) -> SpeedInterpolated:
        """The fitted maps of (dt, drive) on the cell of :data:`CELL` rad/s that holds ``speed``."""
        interp = self._interp.get(key)
        if interp is None:
            interp = SpeedInterpolated(
                self._augmented(), drive, dt, self.model.solver.rtol, degree=CELL_DEGREE, substeps=self._first_substeps(dt)
            )
            self._interp[key] = interp
            if len(self._interp) > 8:
                self._interp.popitem(last=False)
        else:
            self._interp.move_to_end(key)
        if not interp.contains(speed):
            interp.fit_cell(speed, CELL)
        return interp

    def _first_substeps(self, dt: float) -> int:
        return 1 if self.max_substep is None else max(1, math.ceil(dt / self.max_substep - 1e-9))

    def _direct(self, drive, dt: float, speed: float) -> tuple[np.ndarray, int]:
        """Physical step map (2n × size) of error-controlled Magnus sub-steps, for an input just changed
        or a step that passes a kink speed of a bearing table (split there)."""
        aug = self._augmented()
        rtol, m = self.model.solver.rtol, self._first_substeps(dt)
        kinks = self._kinks()
        if kinks.size and crossed_kinks(kinks, drive, speed, dt).size:
            return aug.physical(crossing_map(aug, drive, speed, dt, rtol, kinks, m)), m
        T, m = direct_map(aug, drive, speed, dt, rtol, m, speed_ref=abs(speed) + 100.0)
        return aug.physical(T), m

    def _kinks(self) -> np.ndarray:
        aug = self._augmented()
        hit = self.__dict__.get("_kink_cache")
        if hit is None or hit[0] is not aug:
            hit = self._kink_cache = (aug, kink_speeds(aug.c))
        return hit[1]

    def _step_fast(self, dt: float, speed, acceleration) -> None:
        """One step by the fast propagators; which one depends only on the inputs of this and the last step."""
        aug = self._augmented()
        n2 = self.x.shape[0]
        v = self._v
        if v is None or v.shape[0] != n2 + 3:
            v = self._v = np.empty(n2 + 3)
            v[n2] = 1.0
        # v = (x, 1, cos θ, sin θ) in a work array (the maps' products make new arrays).
        v[:n2] = self.x
        v[n2 + 1], v[n2 + 2] = math.cos(self.angle), math.sin(self.angle)
        held = self._held
        # The last step's map, when this step takes the same path with the same map (the held input
        # and step unchanged, the same coordinates and loads): what the lookups below would return.
        memo = self._memo
        if memo is not None and (memo[1] is not aug or memo[2] is not self._folded or self._loads_key is None):
            memo = self._memo = None
        if self.drive == "kinematic":
            if acceleration == 0.0:
                if held[0] == HELD_SPEED and held[1] != speed:
                    # The held speed changed since the last step (a staircase): the exact maps
                    # interpolated in speed rather than one exponential per new speed.
                    interp = self._interpolated(("staircase", dt), Ramp(0.0), dt, speed)
                    x = interp.step_folded(self._fold(("staircase", dt), interp.B), v, speed)
                    self._memo = None
                else:
                    tag = ("exact", speed, dt)
                    if memo is not None and memo[0] == tag:
                        F = memo[3]
                    else:
                        T = aug.exact(speed, dt)  # constant speed: the cached exact transition
                        F = self._fold(tag, T)
                        self._memo = (tag, aug, self._folded, F)
                    x = F.dot(v)
                new_speed, dth = speed, speed * dt
                self._held = (HELD_SPEED, speed)
            else:
                tag = ("ramp", dt, acceleration)
                if (
                    memo is not None
                    and memo[0] == tag
                    and memo[4].contains(speed)
                    and not memo[6]
                    and held == (HELD_ACCEL, acceleration)
                ):
                    x = memo[4].step_folded(memo[3], v, speed)
                else:
                    drive = Ramp(acceleration)
                    if held == (HELD_ACCEL, acceleration) and not crossed_kinks(self._kinks(), drive, speed, dt).size:
                        interp = self._interpolated(tag, drive, dt, speed)
                        B = self._fold(tag, interp.B)
                        x = interp.step_folded(B, v, speed)
                        self._memo = (tag, aug, self._folded, B, interp, None, bool(self._kinks().size))
                    else:  # Ω̇ just set: a direct step (a fit pays off once the input is held)
                        x = self._fold(None, self._direct(drive, dt, speed)[0]).dot(v)
                        self._memo = None
                new_speed, dth = speed + acceleration * dt, speed * dt + 0.5 * acceleration * dt * dt
                self._held = (HELD_ACCEL, acceleration)
            self.accel = acceleration
        else:
            drive = self._torque_drive
            if drive is None or drive.torque != self.drive_torque or drive.polar_inertia != self.model.polar_inertia:
                drive = self._torque_drive = Torque(self.drive_torque, self.model.polar_inertia, *self.load_model)
            tag = ("torque", dt, self.drive_torque)
            if (
                memo is not None
                and memo[0] == tag
                and memo[5] is drive
                and memo[4].contains(self.speed)
                and not memo[6]
                and held == (HELD_TORQUE, self.drive_torque)
            ):
                x = memo[4].step_folded(memo[3], v, self.speed)
            elif held == (HELD_TORQUE, self.drive_torque) and not crossed_kinks(self._kinks(), drive, self.speed, dt).size:
                interp = self._interpolated(tag, drive, dt, self.speed)
                B = self._fold(tag, interp.B)
                x = interp.step_folded(B, v, self.speed)
                self._memo = (tag, aug, self._folded, B, interp, drive, bool(self._kinks().size))
            else:
                T, m = self._direct(drive, dt, self.speed)
                x = self._fold(None, T).dot(v)
                self._memo = None
            # The spin by one RK4 step through the Gauss points (the maps' own sub-steps differ from it by
            # O(h⁵ Ω⁽⁵⁾), far below the tolerance; simulate() advances it the same way).
            new_speed, dth = drive.advance(self.speed, dt, 1)
            self._held = (HELD_TORQUE, self.drive_torque)
            self.accel = self._spin_torque(new_speed) / self.model.polar_inertia
        if not math.isfinite(np.add.reduce(x)):  # one reduction: an inf or nan anywhere shows in the sum
            raise RuntimeError(f"the state is no longer finite after the step at t = {self.t:.6g} s")
        self.x, self.speed = x, new_speed
        self.angle += dth
        self.t += dt

    # -- outputs -------------------------------------------------------------------------------
    def _output_map(self) -> OutputMap:
        c = self.model.coords
        om = self._outmap
        if om is None or om.coords is not c:
            om = self._outmap = OutputMap(c, self.sensor_nodes, slopes=False)
        return om

    def _coefficients(self):
        forces = [self._forces[node] for node in self.force_nodes]
        return load_coefficients(self.speed, self.accel, self.angle, self.model.unbalance, self.loads.gravity, forces)

    def outputs(self) -> dict:
        """Stationary displacements of the sensor nodes (m), bearing forces (N), speed, angle.

        The output map of :mod:`rotorsim.timedomain.output` (the static correction of a
        reduced model included), for one sample.
        """
        om = self._output_map()
        gc, gs = self._held_loads()
        key = ("outputs", id(om))
        hit = self._folded.get(key)
        if hit is None or hit[0] is not om:
            O = om.folded(self.model.unbalance, gc, gs)
            S = om.stacked(O)
            n2 = 2 * self.model.coords.n
            hit = self._folded[key] = (om, O, S, np.empty(n2 + 4), np.empty(4), n2)
        _, O, S, v, kappa, n2 = hit
        v[:n2] = self.x
        v[n2], v[n2 + 1], v[n2 + 2], v[n2 + 3] = self.speed * self.speed, self.accel, math.cos(self.angle), math.sin(self.angle)
        if S is None:  # speed-dependent bearings: their coefficients at Ω
            y, z, fy, fz = om.sample_folded(O, v, self.speed, self.angle)
        else:
            out = om.sample_stacked(S, v, self.speed, self.angle, kappa)
            ns, nb = om.ns, om.nb
            y, z, fy, fz = out[:ns], out[ns : 2 * ns], out[2 * ns : 2 * ns + nb], out[2 * ns + nb :]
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
            "bearing_nodes": self._bearing_nodes,
        }

    def recorded_outputs(self) -> dict:
        """:meth:`outputs` through the batch recorder's path (the reference for tests)."""
        om = OutputMap(self.model.coords, self.sensor_nodes)
        r = om.record(
            self.x[None, :], np.array([self.speed]), np.array([self.accel]), np.array([self.angle]), self._coefficients()
        )
        s = r["stationary"][0]
        return {
            "t": self.t,
            "speed": self.speed,
            "angle": self.angle,
            "acceleration": self.accel,
            "y": s.real.copy(),
            "z": s.imag.copy(),
            "bearing_fy": np.asarray(r["fy"][0]).copy(),
            "bearing_fz": np.asarray(r["fz"][0]).copy(),
            "nodes": self.sensor_nodes,
            "bearing_nodes": tuple(b.node for b in self.system.bearings),
        }
