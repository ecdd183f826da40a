"""Order tracking of time-domain results in the stationary frame (1×, 2×, ... vs speed).

What a tracking filter on a run-up shows: at each sample, the complex amplitude of the
motion that turns ``n`` times per revolution of the shaft, read from a window of a few
revolutions centred on the sample.  Unbalance appears at 1×, the gravity response of an
asymmetric shaft at 2× (a static sag plus a 2× circle in S, Eq. 40), and the static sag,
start-up ringing and other orders are rejected by the window.

Conventions
-----------
* The stationary motion of a node is the complex position p = y + jz (m), with the
  positive sense from y to z, which is the sense of rotation.
* The ``n``× component is the coefficient c_n of p ≈ Σ c_n e^{j n θ}, θ = ∫Ω dt the spin
  angle (``result.angle``): a circle of radius |c_n| (``amplitude``, m) traversed n times
  per revolution in the sense of rotation (forward); a negative n is the backward circle
  (an elliptic orbit, e.g. with anisotropic bearings, is c_n plus c_−n).
* ``phase`` = arg c_n (rad, in (−π, π]): the angle from y towards z of the point of the
  n× circle at θ = 0 mod 2π, i.e. where the node is, in that component, when the
  rotor's reference axis Y points along y.  For 1× it is the angle of the rotating-frame
  offset atan2(Z, Y) (``NodeResponse.unbalance_phase`` of Eq. 36); a lag behind the
  unbalance shows as a phase that decreases with speed (by π across a critical speed).
  For the 2× gravity circle it is arg(A − jB) of Eq. 40 (``NodeResponse.gravity_2x_phase``).
* Window: a Hann window of :data:`WINDOW_REVOLUTIONS` revolutions (``revolutions``),
  centred on each sample and defined in the spin angle θ, not in time, so that it spans
  whole revolutions at any speed profile.  Integer orders other than n (the static sag
  among them) are rejected exactly at constant speed; content more than 2/revolutions
  orders away is attenuated by at least 31 dB.  Samples whose window does not fit in
  the record (the first and last revolutions/2 revolutions) are NaN.
* What the window costs: it averages the response over a speed span of standard
  deviation σ_Ω ≈ 0.18 · 2π·revolutions · Ω̇/Ω (rad/s), so a resonance peak of half-power
  half-width γ (the modal decay rate) reads low by about (σ_Ω/γ)²; what it buys: content
  Δ orders away (free vibration at a natural frequency ω is at order ω/Ω) is rejected
  once Δ > 2/revolutions.  The discrete window's own error falls as (samples per
  revolution)⁻³: about 1e-5 of the other components at 15 samples per revolution, 1e-6 at 30.
* Speeds in summaries are in rpm (``speed_rpm``), like :meth:`SimulationResult.peaks`;
  arrays are SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .results import SimulationResult
from .tables import Table, check_table

#: Default length of the tracking window (revolutions of the shaft).
WINDOW_REVOLUTIONS = 4.0

#: The orders every run summary reports.
DEFAULT_ORDERS = (1, 2)

RPM = 30.0 / np.pi


def order_label(order: float) -> str:
    """``1`` -> ``"1x"``, ``-1`` -> ``"-1x"``, ``0.5`` -> ``"0.5x"`` (keys of the JSON)."""
    return f"{order:g}x"


def order_table(track) -> Table:
    """:class:`OrderTrack`: one row per sample, amplitude and phase per node and order."""
    out = {"t_s": track.t, "speed_rad_s": track.speed, "angle_rad": track.angle}
    for j, node in enumerate(track.nodes):
        for order in track.orders:
            lab = order_label(order)
            out[f"node{node}_amplitude_{lab}_m"] = track.amplitude(order)[:, j]
            out[f"node{node}_phase_{lab}_rad"] = track.phase(order)[:, j]
    return check_table(out)


def window_description(revolutions: float = WINDOW_REVOLUTIONS) -> dict:
    """The window, as stated in every summary that reports tracked orders."""
    return {
        "type": "hann",
        "revolutions": float(revolutions),
        "centred": True,
        "domain": "spin angle",
        "frame": "stationary",
        "phase": "arg of c_n in p = y + jz ≈ Σ c_n e^{j n θ}; from y towards z (the sense of rotation) at θ = 0",
    }


@dataclass(frozen=True)
class OrderTrack:
    """Order-tracked components of a run, one complex coefficient per order, sample, node.

    Attributes
    ----------
    orders : tuple of float
        Tracked orders n (1 = once per revolution; negative = backward).
    nodes : tuple of int
        1-based node numbers of the columns.
    t, speed, angle : ndarray, shape (samples,)
        Time (s), spin speed Ω (rad/s) and spin angle θ (rad) at each window centre.
    coefficients : ndarray, complex, shape (orders, samples, nodes)
        c_n (m) of the module docstring; NaN where the window does not fit in the record.
    revolutions : float
        Length of the Hann window (revolutions).
    """

    orders: tuple[float, ...]
    nodes: tuple[int, ...]
    t: np.ndarray
    speed: np.ndarray
    angle: np.ndarray
    coefficients: np.ndarray
    revolutions: float = WINDOW_REVOLUTIONS

    def _index(self, order: float) -> int:
        try:
            return self.orders.index(order)
        except ValueError:
            raise KeyError(f"order {order:g} was not tracked; tracked: {list(self.orders)}") from None

    def coefficient(self, order: float = 1) -> np.ndarray:
        """c_n per sample and node (m, complex), shape (samples, nodes)."""
        return self.coefficients[self._index(order)]

    def amplitude(self, order: float = 1) -> np.ndarray:
        """Radius |c_n| of the ``order``× circle per sample and node (m); NaN outside the record."""
        return np.abs(self.coefficient(order))

    def phase(self, order: float = 1) -> np.ndarray:
        """arg c_n per sample and node (rad), see the module docstring for the convention."""
        return np.angle(self.coefficient(order))

    @property
    def valid(self) -> np.ndarray:
        """Samples whose whole window lies inside the record, shape (samples,)."""
        if not self.coefficients.size:
            return np.zeros(self.t.shape, dtype=bool)
        return np.isfinite(self.coefficients[0, :, 0])

    def peaks(self) -> list[dict]:
        """Largest tracked amplitude of every node and order: one record per (node, order).

        Each record: ``node``, ``order``, ``amplitude_m``, ``speed_rpm``, ``phase_rad``,
        ``t_s``, the values at the window centre where |c_n| is largest.  If no window
        fits in the record (a run shorter than ``revolutions``), the numbers are None.
        """
        out = []
        ok = self.valid
        for j, node in enumerate(self.nodes):
            for i, order in enumerate(self.orders):
                rec = {"node": node, "order": order, "amplitude_m": None, "speed_rpm": None, "phase_rad": None, "t_s": None}
                if ok.any():
                    c = self.coefficients[i, :, j]
                    k = int(np.flatnonzero(ok)[np.argmax(np.abs(c[ok]))])
                    rec.update(
                        amplitude_m=float(abs(c[k])),
                        speed_rpm=float(self.speed[k] * RPM),
                        phase_rad=float(np.angle(c[k])),
                        t_s=float(self.t[k]),
                    )
                out.append(rec)
        return out

    def thinned(self, step_revolutions: float = 1.0) -> OrderTrack:
        """The valid samples nearest to every ``step_revolutions`` of spin angle (for printing).

        A Hann window of R revolutions varies on a scale of R/2 revolutions, so a step of
        R/4 or less loses nothing the track resolves.
        """
        ok = np.flatnonzero(self.valid)
        if ok.size == 0:
            keep = ok
        else:
            th = self.angle[ok]
            grid = np.arange(th[0], th[-1] + 1e-9, 2 * np.pi * step_revolutions)
            keep = ok[np.unique(np.clip(np.searchsorted(th, grid), 0, ok.size - 1))]
        return OrderTrack(
            self.orders,
            self.nodes,
            self.t[keep],
            self.speed[keep],
            self.angle[keep],
            self.coefficients[:, keep],
            self.revolutions,
        )

    def to_dict(self, step_revolutions: float | None = 1.0) -> dict:
        """Plain values for JSON: arrays of shape (samples, nodes) per order, like ``rotorsim response``.

        Keys: ``window``, ``nodes``, ``t_s``, ``speed_rpm``, and per order ``amplitude_1x_m``,
        ``phase_1x_rad`` (``2x``, ...).  ``step_revolutions`` thins the samples (None keeps all).
        """
        tr = self if step_revolutions is None else self.thinned(step_revolutions)
        out = {
            "window": window_description(self.revolutions),
            "nodes": list(tr.nodes),
            "t_s": tr.t.tolist(),
            "speed_rpm": (tr.speed * RPM).tolist(),
        }
        for order in tr.orders:
            lab = order_label(order)
            out[f"amplitude_{lab}_m"] = tr.amplitude(order).tolist()
            out[f"phase_{lab}_rad"] = tr.phase(order).tolist()
        return out

    def to_dataframe(self):
        """A pandas DataFrame, one row per sample (needs pandas; see :mod:`rotorsim.tables`)."""
        from .tables import to_dataframe

        return to_dataframe(order_table(self))


def track_orders(
    result: SimulationResult,
    orders=DEFAULT_ORDERS,
    *,
    revolutions: float = WINDOW_REVOLUTIONS,
) -> OrderTrack:
    """Order-track the stationary motion of every recorded node of ``result``.

    Parameters
    ----------
    result : SimulationResult
        A run (``simulate``, ``read_run(...).result``); uses ``angle`` (θ, rad) and the
        stationary y, z of each node.
    orders : sequence of float
        Orders n to track (1 = once per revolution, forward; negative = backward).
    revolutions : float
        Length of the centred Hann window in revolutions (>= 2 rejects the neighbouring
        integer orders exactly at constant speed; longer windows separate non-integer
        content such as free vibration better but smooth the response over more speed).

    Returns
    -------
    OrderTrack

    Notes
    -----
    For each sample i with angle θ_i,
    c_n(θ_i) = Σ_k w(θ_k − θ_i) p_k e^{−jnθ_k} Δθ_k / Σ_k w(θ_k − θ_i) Δθ_k, the sums over
    the samples with |θ_k − θ_i| <= πR (trapezoidal weights Δθ_k in θ), with the Hann
    window w(u) = ½ + ½ cos(u/R).  Writing the cosine as two exponentials turns every
    windowed sum into a difference of three prefix sums, so the track costs O(samples)
    at any window length.  Normalising by the discrete sum of the weights makes a pure
    n× circle come out exactly at any sampling.  θ must not decrease (Ω >= 0); if it
    does, every coefficient is NaN.
    """
    orders = tuple(float(o) if not float(o).is_integer() else int(o) for o in np.atleast_1d(orders))
    if not revolutions > 0:
        raise ValueError(f"revolutions must be > 0, got {revolutions}")
    n, m = result.samples, len(result.nodes)
    theta = np.asarray(result.angle, dtype=float)
    coeffs = np.full((len(orders), n, m), np.nan + 0j)
    track = OrderTrack(orders, tuple(result.nodes), result.t, result.speed, theta, coeffs, float(revolutions))
    if n < 3 or m == 0 or np.any(np.diff(theta) < 0) or not np.all(np.isfinite(theta)):
        return track
    half = np.pi * revolutions
    d = np.diff(theta)
    dtheta = np.zeros(n)
    dtheta[:-1] += 0.5 * d
    dtheta[1:] += 0.5 * d
    centre = np.flatnonzero((theta - half >= theta[0] - 1e-12) & (theta + half <= theta[-1] + 1e-12))
    if centre.size == 0:
        return track
    lo = np.searchsorted(theta, theta[centre] - half, side="left")
    hi = np.searchsorted(theta, theta[centre] + half, side="right")
    beta = 1.0 / revolutions
    turn = np.exp(1j * beta * theta)  # e^{jβθ_k}
    back = np.exp(-1j * beta * theta[centre])[:, None]  # e^{−jβθ_i}

    def windowed(f: np.ndarray) -> np.ndarray:
        """Σ_k w(θ_k − θ_i) f_k over each window, for f of shape (samples, columns)."""

        def between(g):
            s = np.concatenate([np.zeros((1, g.shape[1]), dtype=g.dtype), np.cumsum(g, axis=0)])
            return s[hi] - s[lo]

        plus = back * between(f * turn[:, None])
        minus = np.conj(back) * between(f * np.conj(turn)[:, None])
        return 0.5 * between(f) + 0.25 * (plus + minus)

    norm = windowed(dtheta[:, None].astype(complex)).real  # (centres, 1)
    p = np.asarray(result.stationary.y) + 1j * np.asarray(result.stationary.z)
    for i, order in enumerate(orders):
        f = p * (np.exp(-1j * order * theta) * dtheta)[:, None]
        coeffs[i, centre] = windowed(f) / norm
    return track


def order_peaks(result: SimulationResult, orders=DEFAULT_ORDERS, *, revolutions: float = WINDOW_REVOLUTIONS) -> list[dict]:
    """Per node and order, the peak of the tracked amplitude: ``amplitude_m``, ``speed_rpm``, ``phase_rad``, ``t_s``.

    One record per (node, order), nodes in the result's order, orders as given (default
    1× and 2×); see :meth:`OrderTrack.peaks` and the module docstring for the window and
    the phase convention.  The stable entry point for run summaries.
    """
    return track_orders(result, orders, revolutions=revolutions).peaks()


def order_summary(result: SimulationResult, orders=DEFAULT_ORDERS, *, revolutions: float = WINDOW_REVOLUTIONS) -> dict:
    """``{"window": ..., "peaks": order_peaks(...)}``: what run summaries and logs carry."""
    return {"window": window_description(revolutions), "peaks": order_peaks(result, orders, revolutions=revolutions)}
