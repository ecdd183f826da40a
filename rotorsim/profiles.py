"""Spin-speed profiles: the kinematics Ω(t), Ω̇(t), θ(t) = ∫Ω dt, or a torque-driven spin.

A kinematic profile is a piecewise-linear table of (t, Ω); constant speed and a
linear ramp are special cases.  θ is integrated exactly (trapezoids of a linear
Ω), never taken as Ω t.  Before the first and after the last point the speed is
held.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SpeedTable:
    """Piecewise-linear spin speed through the points (times, speeds).

    Parameters
    ----------
    times : tuple of float
        Strictly increasing times (s).
    speeds : tuple of float
        Spin speed Ω at each time (rad/s).
    angle0 : float
        Spin angle θ at ``times[0]`` (rad).
    """

    times: tuple[float, ...]
    speeds: tuple[float, ...]
    angle0: float = 0.0

    def __post_init__(self):
        if len(self.times) != len(self.speeds) or not self.times:
            raise ValueError("a speed table needs as many times as speeds, and at least one point")
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"speed table times must increase strictly, got {list(self.times)}")
        # Angle at each point (exact for linear segments).
        th = [self.angle0]
        for i in range(1, len(self.times)):
            th.append(th[-1] + 0.5 * (self.speeds[i] + self.speeds[i - 1]) * (self.times[i] - self.times[i - 1]))
        object.__setattr__(self, "_angles", tuple(th))
        slopes = [(self.speeds[i + 1] - self.speeds[i]) / (self.times[i + 1] - self.times[i]) for i in range(len(self.times) - 1)]
        object.__setattr__(self, "_slopes", tuple(slopes))

    @classmethod
    def constant(cls, speed: float, angle0: float = 0.0) -> SpeedTable:
        """Constant speed Ω (rad/s)."""
        return cls((0.0,), (float(speed),), angle0)

    @classmethod
    def ramp(cls, start: float, stop: float, acceleration: float, t0: float = 0.0) -> SpeedTable:
        """From Ω = start to stop (rad/s) at |acceleration| (rad/s²) beginning at t0, then held."""
        if acceleration <= 0:
            raise ValueError(f"ramp acceleration must be > 0 rad/s2, got {acceleration}")
        if start == stop:
            return cls((t0,), (start,))
        return cls((t0, t0 + abs(stop - start) / acceleration), (float(start), float(stop)))

    @property
    def final_time(self) -> float:
        return self.times[-1]

    def _segment(self, t: float) -> int:
        return bisect.bisect_right(self.times, t) - 1

    def state(self, t: float) -> tuple[float, float, float]:
        """(Ω, Ω̇, θ) at time t: the hot path of the right-hand side."""
        i = self._segment(t)
        if i < 0:
            return self.speeds[0], 0.0, self.angle0 + self.speeds[0] * (t - self.times[0])
        if i >= len(self._slopes):
            return self.speeds[-1], 0.0, self._angles[-1] + self.speeds[-1] * (t - self.times[-1])
        a = self._slopes[i]
        dt = t - self.times[i]
        w0 = self.speeds[i]
        return w0 + a * dt, a, self._angles[i] + w0 * dt + 0.5 * a * dt * dt

    def compiled(self) -> Callable[[float], tuple[float, float, float]]:
        """:meth:`state` as a closure over local constants, for the right-hand side's hot path."""
        if len(self.times) == 1:
            t0, w, a0 = self.times[0], self.speeds[0], self.angle0
            return lambda t: (w, 0.0, a0 + w * (t - t0))
        if len(self.times) == 2:
            t0, t1 = self.times
            w0, w1 = self.speeds
            a, th0, th1 = self._slopes[0], self._angles[0], self._angles[1]

            def state(t):
                if t <= t0:
                    return w0, 0.0, th0 + w0 * (t - t0)
                if t >= t1:
                    return w1, 0.0, th1 + w1 * (t - t1)
                dt = t - t0
                return w0 + a * dt, a, th0 + w0 * dt + 0.5 * a * dt * dt

            return state
        return self.state

    @property
    def slopes(self) -> tuple[float, ...]:
        """Ω̇ on each linear piece between consecutive points (rad/s²)."""
        return self._slopes

    def arrays(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`state` over sample times: (Ω, Ω̇, θ) arrays."""
        t = np.asarray(t, dtype=float).ravel()
        times, speeds, angles = np.asarray(self.times), np.asarray(self.speeds), np.asarray(self._angles)
        slopes = np.concatenate([[0.0], np.asarray(self._slopes, dtype=float), [0.0]])
        i = np.searchsorted(times, t, side="right")  # piece: 0 before the first point, len after the last
        start = np.clip(i - 1, 0, len(times) - 1)
        dt = t - times[start]
        a = slopes[i]
        w0 = speeds[start]
        return w0 + a * dt, a, angles[start] + w0 * dt + 0.5 * a * dt * dt

    @property
    def max_speed(self) -> float:
        return max(abs(s) for s in self.speeds)


@dataclass(frozen=True)
class TorqueDrive:
    """Spin speed as a state: Ip Ω̇ = T_drive(t, Ω) − (T_0 + c_1 Ω + c_2 Ω |Ω|).

    The lateral motion does not feed back on the spin (no unbalance torque): the
    drive sees the rotor as its polar inertia Ip and the load torque.

    Parameters
    ----------
    drive_torque : float or callable (t, Ω) -> float
        Drive torque (N m).
    load_torque : float
        Constant load (friction) torque T_0 (N m), opposing the spin
        (:func:`friction_torque`).
    load_viscous : float
        Viscous load coefficient c_1 (N m s/rad).
    load_quadratic : float
        Quadratic (fan) load coefficient c_2 (N m s²/rad²).
    initial_speed : float
        Ω at t = 0 (rad/s).
    initial_angle : float
        θ at t = 0 (rad).
    polar_inertia : float or None
        Ip (kg m²); None takes the rotor's own.
    """

    drive_torque: float | Callable[[float, float], float]
    load_torque: float = 0.0
    load_viscous: float = 0.0
    load_quadratic: float = 0.0
    initial_speed: float = 0.0
    initial_angle: float = 0.0
    polar_inertia: float | None = None

    def torque(self, t: float, speed: float) -> float:
        """Net torque on the spin (N m)."""
        drive = self.drive_torque(t, speed) if callable(self.drive_torque) else self.drive_torque
        return (
            drive
            - friction_torque(self.load_torque, speed, drive)
            - self.load_viscous * speed
            - self.load_quadratic * speed * abs(speed)
        )


def friction_torque(load_torque: float, speed, drive):
    """The constant load torque T_0 against the spin (N m): T_0 sign Ω, and at rest the part of the
    drive torque it holds, clip(T, −T_0, T_0) (Coulomb friction: a rotor at rest starts only when
    |T| > T_0, and the friction torque does not jump as it starts).

    ``speed`` and ``drive`` may be arrays (broadcast).
    """
    if (type(speed) is float and type(drive) is float) or (np.ndim(speed) == 0 and np.ndim(drive) == 0):
        if speed > 0:
            return load_torque
        if speed < 0:
            return -load_torque
        return min(max(drive, -load_torque), load_torque)
    return np.where(speed != 0, load_torque * np.sign(speed), np.clip(drive, -load_torque, load_torque))
