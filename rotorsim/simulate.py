"""Batch runs: a speed profile (or a torque drive) in, sampled motion out (a driver of rotorsim.timedomain).

The run is cut into solver segments (amplitude limit, progress, log writes) and, within
them, into stretches, each advanced by the propagator that fits it best
(docs/time-integration.md): the exact transition where the speed is constant, Magnus
step maps interpolated in speed where a speed table ramps or a constant torque drives the
spin, solve_ivp for the rest.  What was picked is reported in ``result.info["stretches"]``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .profiles import SpeedTable, TorqueDrive
from .results import NodeMotion, SimulationResult
from .system import System
from .timedomain import choice
from .timedomain.equations import Coordinates, rotating_loads, stationary_loads
from .timedomain.model import REFRESH, TimeDomainModel, spin_velocity
from .timedomain.output import OutputMap, load_coefficients
from .timedomain.propagators import Augmented, Ramp, SpeedInterpolated, TooStiff, Torque, crossing_map, kink_speeds
from .timedomain.settings import METHODS, STANDARD_GRAVITY, Force, Loads, SimulationError, SolverSettings

__all__ = [
    "METHODS",
    "STANDARD_GRAVITY",
    "Force",
    "Loads",
    "Progress",
    "SimulationError",
    "SolverSettings",
    "simulate",
]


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
    modes: int | str = 0,
    loads: Loads = Loads(),
    solver: SolverSettings = SolverSettings(),
    initial: str = "steady",
    initial_state: tuple[np.ndarray, np.ndarray] | None = None,
    amplitude_limit: float = 0.01,
    nodes: Sequence[int] | None = None,
    refresh: float = REFRESH,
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
    modes : int or "auto"
        Modes per plane of the reduced model, 0 = full model (Sec. 4); "auto" keeps the
        modes below the cutoff of :func:`rotorsim.timedomain.choice.auto_modes` (margin
        × highest excitation order × top speed) with the static correction.  An explicit
        count that keeps a mode far above that cutoff warns (ModeSelectionWarning).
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
    refresh : float
        Reduced model: relative speed drift from the basis speed that rebuilds the basis.
    progress : callable, optional
        Called with a :class:`Progress` after each segment.
    sink : callable, optional
        Called with each segment's samples as a :class:`SimulationResult` (for logs
        written as the run goes).

    Returns
    -------
    SimulationResult
        Everything computed up to the end, or up to the stop (status "unstable" or
        "failed" with the time and speed in ``message``).  ``info`` holds what the run
        used: ``stretches`` (t_start_s, t_end_s, propagator, …), ``modes``,
        ``ivp_method`` where solve_ivp ran, ``rhs_calls``, ``wall_s``.
    """
    if duration <= 0:
        raise ValueError(f"duration must be > 0 s, got {duration}")
    if initial not in ("steady", "sag", "rest"):
        raise ValueError(f"initial must be 'steady', 'sag' or 'rest', got {initial!r}")
    torque = isinstance(kinematics, TorqueDrive)
    top_speed = _top_speed(system, kinematics, duration)
    if modes == "auto":
        if not system.is_isotropic:
            modes = 0  # the reduced model needs isotropic bearings
        else:
            modes = choice.auto_modes(system, top_speed, loads)
    elif isinstance(modes, str):
        raise ValueError(f"modes must be an integer (0 = full model) or 'auto', got {modes!r}")
    else:
        choice.check_modes(system, modes, top_speed, loads)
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

    model = TimeDomainModel(system, modes=modes, loads=loads, solver=solver, refresh=refresh)
    if torque:
        Ip = kinematics.polar_inertia or system.polar_inertia
        model.polar_inertia = Ip
        speed0, angle0 = kinematics.initial_speed, kinematics.initial_angle
        accel0 = kinematics.torque(0.0, speed0) / Ip
    else:
        speed0, accel0, angle0 = kinematics.state(0.0)
    c = model.coordinates(speed0)
    if initial_state is not None:
        q0, v0 = (np.asarray(a, dtype=float) for a in initial_state)
    elif initial == "rest":
        q0, v0 = np.zeros(system.ndof), np.zeros(system.ndof)
    elif initial == "sag":
        q0 = model.static_sag(angle0)
        v0 = speed0 * spin_velocity(q0, system.half)
    else:
        q0, v0 = model.steady_state(speed0, angle0, accel0)
    x = np.concatenate([c.project(q0), c.project(v0)])
    spin = np.array([angle0, speed0])  # torque drive: (θ, Ω) at the current time

    runner = _Runner(model, kinematics, nodes)
    t_start_wall = time.perf_counter()
    blocks: list[SimulationResult] = []
    status, message = "ok", ""
    t, index = 0.0, 0
    seg = solver.segment
    while t < duration - 1e-12:
        index += 1
        t1 = min(duration, index * seg)  # multiples of the segment: no drift against the sample grid
        speed_now = spin[1] if torque else kinematics.state(t)[0]
        c_new = model.coordinates(speed_now)
        x = TimeDomainModel.rebase(x, c, c_new)
        c = c_new
        last = t1 >= duration - 1e-12
        te = t_eval[(t_eval >= t - 1e-12) & ((t_eval <= t1 + 1e-12) if last else (t_eval < t1 - 1e-12))]
        te = np.clip(te, t, t1)
        grid = te if te.size and te[-1] == t1 else np.append(te, t1)
        speed_rpm = speed_now * 30 / math.pi
        stop = None  # (status, message) ending the run once this segment's samples are kept
        try:
            with np.errstate(over="ignore", invalid="ignore"):  # an overflow is detected below
                times, X, kin = runner.advance(c, t, x, spin, grid)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError, SimulationError) as exc:
            times, X, kin = np.zeros(0), np.zeros((0, x.size)), None
            stop = ("failed", f"solver error at t = {t:.6g} s, speed {speed_rpm:.1f} rpm: {exc}")
        if runner.failure is not None:
            stop = ("failed", runner.failure)
            runner.failure = None
        finite = np.all(np.isfinite(X), axis=1)
        k = min(te.size, len(times))
        if not finite.all():
            bad = int(np.argmin(finite))
            if stop is None:
                stop = (
                    "unstable",
                    f"the motion grew beyond floating-point range at t = {times[bad]:.6g} s, speed {speed_rpm:.1f} rpm "
                    "(far beyond the amplitude limit within one sample: a violent instability)",
                )
            k = min(k, bad)
        elif stop is None and len(times):
            x = X[-1]
            if torque:
                spin = np.array([kin[2][-1], kin[0][-1]])
        block = runner.record(c, times[:k], X[:k], kin, k)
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
        "rhs_calls": model.rhs_calls,
        "wall_s": time.perf_counter() - t_start_wall,
        "modes": modes,
        "method": solver.method,
        "ivp_method": runner.ivp_used,
        "stretches": runner.stretches,
        "exponentials": runner.exponentials,
    }
    return SimulationResult(**{**result.__dict__, "status": status, "message": message, "info": info})


def _top_speed(system: System, kinematics, duration: float) -> float:
    """The highest |Ω| of the run (a torque drive: its bound from the drive and load torques)."""
    if isinstance(kinematics, SpeedTable):
        return kinematics.max_speed
    Ip = kinematics.polar_inertia or system.polar_inertia
    if callable(kinematics.drive_torque):
        return abs(kinematics.initial_speed)  # unknown: the modes are chosen at the start speed
    # |Ω̇| ≤ |T − T_load(Ω)|/Ip ≤ (|T| + T_0)/Ip: the speed stays within that slope over the run.
    return abs(kinematics.initial_speed) + (abs(kinematics.drive_torque) + abs(kinematics.load_torque)) / Ip * duration


class _Runner:
    """Advances the state over one segment's sample grid with the propagators that fit each stretch."""

    def __init__(self, model: TimeDomainModel, kinematics, nodes):
        self.model, self.kinematics, self.nodes = model, kinematics, tuple(nodes)
        self.torque = isinstance(kinematics, TorqueDrive)
        self.gc, self.gs = stationary_loads(model.loads.gravity, [(f.fy, f.fz) for f in model.loads.forces])
        self.fast = model.fast_allowed() and not (self.torque and callable(kinematics.drive_torque))
        self.stretches: list[dict] = []
        self.ivp_used: str | None = None
        self.failure: str | None = None
        self.exponentials = 0
        self._aug: Augmented | None = None
        self._interp: dict = {}
        self._outmap: OutputMap | None = None

    # -- bookkeeping ------------------------------------------------------------------------
    def _report(self, t0: float, t1: float, propagator: str, **details) -> None:
        model = self.model
        entry = {"propagator": propagator, "model": "full" if model.modes == 0 else f"{model.modes} modes/plane", **details}
        last = self.stretches[-1] if self.stretches else None
        if last is not None and abs(last["t_end_s"] - t0) < 1e-12 and all(last.get(k) == v for k, v in entry.items()):
            last["t_end_s"] = float(t1)
            return
        self.stretches.append({"t_start_s": float(t0), "t_end_s": float(t1), **entry})

    def _augmented(self, c: Coordinates) -> Augmented:
        if self._aug is None or self._aug.c is not c:
            self._aug = Augmented(c, self.model.unbalance)
            self._interp = {}
        return self._aug

    def _kinks(self, aug: Augmented) -> np.ndarray:
        hit = self._interp.get("kinks")
        if hit is None:
            hit = self._interp["kinks"] = kink_speeds(aug.c)
        return hit

    def _loads(self, theta: np.ndarray) -> np.ndarray:
        """(1, p, r) of the load states at each angle: (k, 1 + 2 mr)."""
        ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
        return np.column_stack(
            [np.ones(len(theta)), rotating_loads(self.gc, self.gs, ct, st), rotating_loads(self.gc, self.gs, st, -ct)]
        )

    # -- one segment --------------------------------------------------------------------------
    def advance(self, c: Coordinates, t: float, x: np.ndarray, spin: np.ndarray, grid: np.ndarray):
        """States at the grid times from x at t: (times, X (k, 2n), (speed, accel, angle) arrays)."""
        if self.fast:
            try:
                if self.torque:
                    return self._torque_fast(c, t, x, spin, grid)
                return self._kinematic_fast(c, t, x, grid)
            except TooStiff:
                # Too stiff for Magnus steps at this sample rate: the general integrator from here on.
                self.fast = False
                self.stretches = [s for s in self.stretches if s["t_end_s"] <= t + 1e-12]
        return self._ivp(c, t, x, spin, grid)

    def _ivp(self, c, t, x, spin, grid):
        model = self.model
        kin = self.kinematics
        x0 = np.concatenate([x, spin]) if self.torque else x
        atol = model.solver.atol
        if atol is None:
            atol = model.default_atol(kin, model.solver.rtol)
        if self.torque:
            atol = np.concatenate([np.broadcast_to(atol, (2 * c.n,)), [1e-9, 1e-9]])
        sol = model.integrate(t, grid[-1], x0, kin, t_eval=grid, atol=atol)
        method = model.ivp_method(kin)
        self.ivp_used = method
        times = np.asarray(sol.t, dtype=float)
        Y = np.asarray(sol.y, dtype=float).reshape(x0.size, times.size).T
        if not sol.success:
            t_fail = times[-1] if times.size else t
            self.failure = (
                f"solver failed at t = {t_fail:.6g} s, speed {self._speed_at(t, spin) * 30 / math.pi:.1f} rpm: {sol.message}"
            )
        self._report(t, times[-1] if times.size else t, "solve_ivp", method=method)
        if self.torque:
            Ip = model.polar_inertia
            speed, angle = Y[:, 2 * c.n + 1], Y[:, 2 * c.n]
            accel = np.array([kin.torque(ti, om) for ti, om in zip(times, speed)]) / Ip
            return times, Y[:, : 2 * c.n], (speed, accel, angle)
        return times, Y, _kinematics_arrays(kin, times)

    def _speed_at(self, t, spin):
        return spin[1] if self.torque else self.kinematics.state(t)[0]

    def _kinematic_fast(self, c, t, x, grid):
        kin: SpeedTable = self.kinematics
        aug = self._augmented(c)
        times = grid if grid[0] == t else np.concatenate([[t], grid])
        speed, accel, angle = _kinematics_arrays(kin, times)
        L = self._loads(angle)
        n2 = 2 * c.n
        out = np.empty((len(times), n2))
        out[0] = x
        breaks = np.asarray(kin.times)
        slopes = np.concatenate([[0.0], np.asarray(kin.slopes, dtype=float), [0.0]])
        # Per step: its length, the piece of the table it starts in, whether it crosses a breakpoint.
        dt = np.diff(times)
        piece = np.searchsorted(breaks, times[:-1] + 1e-12, side="right")
        crosses = piece != np.searchsorted(breaks, times[1:] - 1e-12, side="right")
        step_accel = slopes[piece]
        k = 0
        rtol = self.model.solver.rtol
        while k < len(times) - 1:
            h = round(float(dt[k]), 12)
            if h <= 0.0:  # a sample at the segment's start (round-off of the grid): nothing to do
                out[k + 1] = out[k]
                k += 1
                continue
            # The stretch: steps of the same length inside one linear piece of the table.
            j = k
            if not crosses[k]:
                same = (np.abs(dt[k:] - h) <= 1e-9 * h) & ~crosses[k:] & (piece[k:] == piece[k])
                j = k + (int(np.argmin(same)) if not same.all() else same.size)
            a0 = float(step_accel[k])
            if j == k:  # a step across a breakpoint of the table: composed from its pieces
                out[k + 1] = self._composite(aug, kin, float(times[k]), float(times[k + 1]), out[k], L[k], rtol)
                self._report(times[k], times[k + 1], "magnus", composite=True)
                k += 1
                continue
            if a0 == 0.0:
                T = aug.exact(float(speed[k]), h)
                Tx, Tl = T[:, :n2], T[:, n2:]
                base = L[k:j] @ Tl.T
                xs = out[k]
                for i in range(k, j):
                    xs = Tx @ xs + base[i - k]
                    out[i + 1] = xs
                self._report(times[k], times[j], "exact")
            else:
                key = (h, a0)
                interp = self._interp.get(key)
                if interp is None:
                    interp = self._interp[key] = SpeedInterpolated(aug, Ramp(a0), h, rtol)
                i = k
                while i < j:
                    if interp.crosses(speed[i]):  # the step passes a kink of a bearing table: split there
                        T = crossing_map(aug, Ramp(a0), float(speed[i]), h, rtol, interp.kinks)
                        out[i + 1] = aug.physical(T) @ np.concatenate([out[i], L[i]])
                        self.exponentials += 1
                        i += 1
                        continue
                    if not interp.contains(speed[i]):
                        # Fit over the rest of this piece of the table: the speeds of the steps to come.
                        piece_end = _piece_end_speed(kin, float(times[i]), h)
                        before = interp.exponentials
                        interp.fit(float(speed[i]), piece_end, at=float(speed[i]))
                        self.exponentials += interp.exponentials - before
                    e = i
                    while e < j and interp.contains(speed[e]) and not interp.crosses(speed[e]):
                        e += 1
                    out[i + 1 : e + 1] = interp.run(out[i], speed[i:e], L[i:e])
                    i = e
                self._report(times[k], times[j], "magnus", substeps=interp.substeps, terms=interp.terms)
            k = j
        if grid[0] != t:
            times, out = times[1:], out[1:]
            speed, accel, angle = speed[1:], accel[1:], angle[1:]
        return times, out, (speed, accel, angle)

    def _composite(self, aug: Augmented, kin: SpeedTable, t0: float, t1: float, x, l, rtol) -> np.ndarray:
        """One step across breakpoints: the product of each linear piece's own (error-controlled) map."""
        cuts = [t0] + [tb for tb in kin.times if t0 < tb < t1] + [t1]
        T = np.eye(aug.size)
        for a_, b_ in zip(cuts[:-1], cuts[1:]):
            om, acc, _ = kin.state(0.5 * (a_ + b_))
            start = kin.state(a_)[0] if acc == 0.0 else om - acc * 0.5 * (b_ - a_)
            T = crossing_map(aug, Ramp(acc), start, b_ - a_, rtol, self._kinks(aug)) @ T
            self.exponentials += 1
        return aug.physical(T) @ np.concatenate([x, l])

    def _torque_fast(self, c, t, x, spin, grid):
        kin: TorqueDrive = self.kinematics
        model = self.model
        aug = self._augmented(c)
        times = grid if grid[0] == t else np.concatenate([[t], grid])
        steps = np.diff(times)
        h = round(float(steps[0]), 12) if steps.size else 0.0
        if steps.size and np.any(np.abs(steps - h) > 1e-9 * h):
            # A non-uniform grid: the general integrator.
            return self._ivp(c, t, x, spin, grid)
        drive = Torque(float(kin.drive_torque), model.polar_inertia, kin.load_torque, kin.load_viscous, kin.load_quadratic)
        key = ("torque", h)
        interp = self._interp.get(key)
        if interp is None:
            interp = self._interp[key] = SpeedInterpolated(aug, drive, h, model.solver.rtol)
        n2 = 2 * c.n
        count = len(times)
        speed, angle = np.empty(count), np.empty(count)
        speed[0], angle[0] = spin[1], spin[0]
        out = np.empty((count, n2))
        out[0] = x
        k = 0
        while k < count - 1:
            if interp.crosses(speed[k]):  # the step passes a kink of a bearing table: split there
                T = crossing_map(aug, drive, float(speed[k]), h, model.solver.rtol, interp.kinks)
                speed[k + 1], dth = drive.advance(float(speed[k]), h, 1)
                angle[k + 1] = angle[k] + dth
                out[k + 1] = aug.physical(T) @ np.concatenate([out[k], self._loads(angle[k : k + 1])[0]])
                self.exponentials += 1
                k += 1
                continue
            if not interp.contains(speed[k]):
                # The speeds ahead, from a coarse spin run over the rest of the segment (padded).
                ahead = [speed[k]]
                w = speed[k]
                for _ in range(count - 1 - k):
                    w, _ = drive.advance(w, h, 1)
                    ahead.append(w)
                lo, hi = min(ahead), max(ahead)
                pad = 0.02 * (hi - lo) + 1e-3 * max(1.0, abs(hi))
                lo, hi = lo - pad, hi + pad
                if drive.load_torque and lo < 0.0 < hi:  # friction's sign(Ω) is not smooth at rest
                    lo, hi = (0.0, hi) if speed[k] >= 0 else (lo, 0.0)
                before = interp.exponentials
                interp.fit(lo, hi, at=float(speed[k]))
                self.exponentials += interp.exponentials - before
            # The spin of the steps the fit covers: one RK4 step through the Gauss points, as the stepper.
            e = k
            while e < count - 1 and interp.contains(speed[e]) and not interp.crosses(speed[e]):
                speed[e + 1], dth = drive.advance(float(speed[e]), h, 1)
                angle[e + 1] = angle[e] + dth
                e += 1
            L = self._loads(angle[k:e])
            out[k + 1 : e + 1] = interp.run(out[k], speed[k:e], L)
            k = e
        self._report(times[0], times[-1], "magnus", substeps=interp.substeps, terms=interp.terms, drive="torque")
        accel = np.array([kin.torque(0.0, w) for w in speed]) / model.polar_inertia
        if grid[0] != t:
            times, out, speed, accel, angle = times[1:], out[1:], speed[1:], accel[1:], angle[1:]
        return times, out, (speed, accel, angle)

    # -- samples ------------------------------------------------------------------------------
    def record(self, c: Coordinates, t: np.ndarray, X: np.ndarray, kin, k: int) -> SimulationResult:
        om = self._outmap
        if om is None or om.coords is not c:
            om = self._outmap = OutputMap(c, self.nodes)
        if kin is None or k == 0:
            speed = accel = angle = np.zeros(0)
        else:
            speed, accel, angle = (np.asarray(a, dtype=float)[:k] for a in kin)
        forces = []
        for f in self.model.loads.forces:
            if f.function is not None:
                fy, fz = np.array([f.function(float(ti)) for ti in t], dtype=float).reshape(-1, 2).T
            else:
                fy, fz = f.fy, f.fz
            forces.append((fy, fz))
        coeffs = load_coefficients(speed, accel, angle, self.model.unbalance, self.model.loads.gravity, forces) if k else None
        X = X[:k, : 2 * c.n]
        r = om.record(X, speed, accel, angle, coeffs)
        rot = NodeMotion(r["rotating"].real, r["rotating"].imag, r["rotating_tilt"].real, r["rotating_tilt"].imag)
        sta = NodeMotion(r["stationary"].real, r["stationary"].imag, r["stationary_tilt"].real, r["stationary_tilt"].imag)
        return SimulationResult(
            t=np.asarray(t, dtype=float),
            speed=speed,
            angle=angle,
            acceleration=accel,
            stationary=sta,
            rotating=rot,
            bearing_fy=np.asarray(r["fy"]).reshape(k, len(self.model.system.bearings)),
            bearing_fz=np.asarray(r["fz"]).reshape(k, len(self.model.system.bearings)),
            nodes=self.nodes,
            bearing_nodes=tuple(b.node for b in self.model.system.bearings),
        )


def _piece_end_speed(kin: SpeedTable, t: float, h: float) -> float:
    """Speed at the start of the last step of the linear piece of the table that holds t."""
    import bisect

    i = bisect.bisect_right(kin.times, t)
    if i >= len(kin.times):
        return kin.speeds[-1]
    t_end = kin.times[i]
    return kin.state(max(t, t_end - h))[0]


def _kinematics_arrays(kin: SpeedTable, t: np.ndarray):
    if len(t) == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    return kin.arrays(t)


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
