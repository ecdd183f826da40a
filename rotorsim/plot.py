"""Matplotlib figures of rotorsim results. Nothing in the library imports this module.

Every function returns a :class:`matplotlib.figure.Figure` and saves nothing: write it
with ``fig.savefig(path)`` (the CLI does so for ``--plot``), show it in a notebook, or
add to it.  The figures are built without pyplot, so the caller's backend and pyplot's
list of open figures are left alone (``plt.show()`` does not show them; in a notebook
the returned figure displays itself).  Inputs are SI (speeds in rad/s); ``speed_unit``
chooses the unit of the speed axes: ``"rpm"`` (default) or ``"rad/s"``.
"""

from __future__ import annotations

import numpy as np

from .analysis import RPM

SPEED_UNITS = {"rpm": RPM, "rad/s": 1.0}


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=110, layout="constrained")


def _scale(speed_unit: str) -> float:
    try:
        return SPEED_UNITS[speed_unit]
    except KeyError:
        raise ValueError(f"speed_unit must be one of {sorted(SPEED_UNITS)}, got {speed_unit!r}") from None


def _groups(values: np.ndarray, rel: float = 0.01) -> list[list[float]]:
    """Sorted values grouped where neighbours are within ``rel`` (degenerate pairs share a label)."""
    out: list[list[float]] = []
    for v in np.sort(np.asarray(values, dtype=float)):
        if out and v <= out[-1][-1] * (1 + rel):
            out[-1].append(float(v))
        else:
            out.append([float(v)])
    return out


def _color(i: int) -> str:
    """The i-th colour of the user's property cycle (one colour per node across panels)."""
    import matplotlib

    colors = matplotlib.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
    return colors[i % len(colors)]


def _speed_lines(ax, speeds, lo: float, hi: float, fmt: str, color="0.35", label=None) -> None:
    """Dotted vertical lines at the speeds in [lo, hi], labelled at the top of ``ax`` (near-equal ones share a line)."""
    first = True
    for group in _groups(speeds):
        x = float(np.mean(group))
        if not lo <= x <= hi:
            continue
        ax.axvline(x, color=color, ls=":", lw=0.9, label=label if first else None)
        first = False
        text = "/".join(format(g, fmt) for g in group)
        ax.annotate(
            text,
            xy=(x, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-2, -3),
            textcoords="offset points",
            rotation=90,
            ha="right",
            va="top",
            fontsize=7,
            color=color,
        )


def campbell(data: dict, critical_speeds=None, title="Campbell diagram", speed_unit="rpm"):
    """Stationary-frame whirl speeds vs spin speed, forward solid, backward dashed, with the 1× and 2× lines.

    ``data`` as :func:`rotorsim.analysis.modal.campbell` returns it; ``critical_speeds``
    (rad/s) are marked on the 1× line.
    """
    s = _scale(speed_unit)
    fig = _figure(7, 5)
    ax = fig.add_subplot()
    sp = data["speed_rad_s"] * s
    stat = data["stationary_rad_s"] * s
    # Branches sorted at each speed (not tracked) are drawn as points: a line would join different modes.
    sorted_only = str(data.get("tracking", "")).startswith("sorted")
    for k in range(stat.shape[1]):
        w = stat[:, k]
        fwd = np.where(w >= 0, np.abs(w), np.nan)
        bwd = np.where(w < 0, np.abs(w), np.nan)
        if sorted_only:
            ax.plot(sp, fwd, "o", ms=3, color="C0")
            ax.plot(sp, bwd, "o", ms=3, mfc="none", color="C1")
            continue
        (line,) = ax.plot(sp, fwd, "-", lw=1.5)
        ax.plot(sp, bwd, "--", lw=1.2, color=line.get_color())
    if "growth_rate_per_s" in data:  # a Floquet rotor: mark the growing modes (the resonance bands)
        grow = data["growth_rate_per_s"] > 0
        rows = np.nonzero(grow)
        ax.plot(sp[rows[0]], np.abs(stat[grow]), "r.", ms=4, label="growing (unstable)")
    ax.plot(sp, sp, "k:", lw=1, label="1× (synchronous)")
    ax.plot(sp, 2 * sp, color="0.6", ls=":", lw=1, label="2×")
    if critical_speeds is not None:
        c = np.asarray(critical_speeds) * s
        c = c[(c >= sp[0]) & (c <= sp[-1])]
        ax.plot(c, c, "ko", ms=4, label="major critical speeds")
    if sorted_only:
        ax.plot([], [], "o", ms=3, color="C0", label="forward whirl")
        ax.plot([], [], "o", ms=3, mfc="none", color="C1", label="backward whirl")
    else:
        ax.plot([], [], "k-", label="forward whirl")
        ax.plot([], [], "k--", label="backward whirl")
    ax.set_xlabel(f"spin speed ({speed_unit})")
    ax.set_ylabel(f"whirl speed, stationary frame ({speed_unit})")
    ax.set_xlim(sp[0], sp[-1])
    top = np.nanmax(np.abs(stat)) if np.isfinite(stat).any() else 1
    ax.set_ylim(0, min(top * 1.05, 3 * sp[-1] if sp[-1] > 0 else top))
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def stability(data: dict, title="Stability map", speed_unit="rpm"):
    """Smallest log decrement and largest growth rate vs speed, unstable bands shaded."""
    s = _scale(speed_unit)
    fig = _figure(7, 5.5)
    a1, a2 = fig.subplots(2, 1, sharex=True)
    sp = data["speed_rad_s"] * s
    a1.plot(sp, data["min_log_decrement"], "b-")
    a1.axhline(0, color="k", lw=0.8)
    a1.set_ylabel("min log decrement (-)")
    a2.plot(sp, data["growth_rate_per_s"], "r-")
    a2.axhline(0, color="k", lw=0.8)
    a2.set_ylabel("max Re λ (1/s)")
    a2.set_xlabel(f"spin speed ({speed_unit})")
    for i, (lo, hi) in enumerate(data["regions_rad_s"]):
        for a in (a1, a2):
            a.axvspan(lo * s, hi * s, color="r", alpha=0.15, label="unstable" if i == 0 and a is a1 else None)
    if len(data["regions_rad_s"]):
        a1.legend(fontsize=8)
    a1.set_title(title)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return fig


def _phase_deg(phase: np.ndarray) -> np.ndarray:
    """Phase in degrees wrapped to (−180, 180], with a NaN at each wrap so that no line crosses the panel."""
    d = np.degrees(np.angle(np.exp(1j * np.asarray(phase, dtype=float))))
    jump = np.flatnonzero(np.abs(np.diff(d)) > 180.0)
    return np.insert(d, jump + 1, np.nan)


def _with_gaps(x: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """The x values matching :func:`_phase_deg` (a NaN inserted at each wrap)."""
    d = np.degrees(np.angle(np.exp(1j * np.asarray(phase, dtype=float))))
    jump = np.flatnonzero(np.abs(np.diff(d)) > 180.0)
    return np.insert(np.asarray(x, dtype=float), jump + 1, np.nan)


def _phase_plot(ax, x, phase, style, color, lw) -> None:
    ax.plot(_with_gaps(x, phase), _phase_deg(phase), style, color=color, lw=lw)


def _local_peaks(y: np.ndarray, prominence: float = 0.25, decades: float | None = None) -> np.ndarray:
    """Indices of the local maxima of ``y`` (NaN gaps allowed) that stand out of their surroundings.

    By ``prominence`` × the largest value, or with ``decades`` by that many decades (for log axes).
    """
    from scipy.signal import find_peaks

    ok = np.isfinite(y) & (y > 0)
    if not ok.any():
        return np.array([], dtype=int)
    if decades is not None:
        floor = np.log10(y[ok].min()) - decades
        v, need = np.where(ok, np.log10(np.where(ok, y, 1.0)), floor), decades
    else:
        v = np.where(ok, y, 0.0)
        need = prominence * v.max()
    idx, _ = find_peaks(v, prominence=need)
    # a maximum beside a gap (a masked band) or near the ends of the data is an edge, not a resonance
    inner = ok[np.maximum(idx - 1, 0)] & ok[np.minimum(idx + 1, len(y) - 1)]
    valid = np.flatnonzero(ok)
    margin = 0.02 * (valid[-1] - valid[0])
    inner &= (idx - valid[0] > margin) & (valid[-1] - idx > margin)
    return idx[inner]


def _amplitude_limits(ax, data: list[np.ndarray], decades: float = 4.0) -> None:
    """Log amplitude axis from the data's largest value down ``decades`` (or to the smallest value, if higher)."""
    vals = np.concatenate([d[np.isfinite(d) & (d > 0)].ravel() for d in data] or [np.array([])])
    if vals.size:
        top = vals.max()
        ax.set_ylim(max(vals.min(), top * 10**-decades) / 1.5, top * 1.5)


def response(resp, critical_speeds=None, unstable_regions=(), nodes=None, title="Forced response", speed_unit="rpm"):
    """Bode plot of the steady response (Eqs. 36-40): amplitude and phase vs speed, stationary frame.

    Unbalance 1× solid, gravity 2× dashed, one colour per node (``nodes``, default all);
    the 2× peaks are marked (▼): an asymmetric shaft's 2× peaks where a rotating-frame
    whirl speed equals the spin speed (Eq. 30, σ = 1), not at half of every critical speed.  Dotted lines: the major ``critical_speeds`` (rad/s).  Inside ``unstable_regions``
    ((lo, hi) pairs in rad/s) no steady state exists: the bands are shaded and the steady
    curves masked there.
    """
    s = _scale(speed_unit)
    fig = _figure(7.5, 6)
    a1, a2 = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    sp = resp.speed * s
    cols = range(len(resp.nodes)) if nodes is None else [resp.nodes.index(k) for k in nodes]
    masked = np.zeros(sp.shape, dtype=bool)
    for lo, hi in unstable_regions:
        masked |= (resp.speed >= lo) & (resp.speed <= hi)
    has_gravity = bool(np.any(resp.gravity_2x > 0))
    shown = []
    has_unbalance = bool(np.any(resp.unbalance > 0))
    a1.set_yscale("log")
    for i, k in enumerate(cols):
        c = _color(i)
        if has_unbalance:
            u = np.where(masked, np.nan, resp.unbalance[:, k])
            a1.plot(sp, u, "-", color=c, lw=1.4, label=f"node {resp.nodes[k]}, 1× (unbalance)")
            shown.append(u)
            _phase_plot(a2, sp, np.where(masked | ~(u > 0), np.nan, resp.unbalance_phase[:, k]), "-", c, 1.2)
        if has_gravity:
            g = np.where(masked, np.nan, resp.gravity_2x[:, k])
            a1.plot(sp, g, "--", color=c, lw=1.2, label=f"node {resp.nodes[k]}, 2× (gravity)")
            shown.append(g)
            _phase_plot(a2, sp, np.where(masked | ~(g > 0), np.nan, resp.gravity_2x_phase[:, k]), "--", c, 1.0)
            pk = _local_peaks(g, decades=0.5)
            a1.plot(sp[pk], g[pk], "v", color=c, ms=6, mec="k", mew=0.5)
    if has_gravity:
        a1.plot([], [], "kv", ms=6, label="2× peaks")
    _amplitude_limits(a1, shown)
    lo_hi = (sp[0], sp[-1])
    if critical_speeds is not None:
        _speed_lines(
            a1, np.asarray(critical_speeds) * s, *lo_hi, ".0f" if speed_unit == "rpm" else ".1f", label="critical speeds"
        )
    for i, (lo, hi) in enumerate(unstable_regions):
        for a in (a1, a2):
            a.axvspan(
                lo * s,
                hi * s,
                color="r",
                alpha=0.12,
                label="unstable band: steady response masked" if i == 0 and a is a1 else None,
            )
    a1.set_ylabel("amplitude, stationary frame (m)")
    a2.set_ylabel("phase (deg)")
    a2.set_ylim(-185, 185)
    a2.set_yticks([-180, -90, 0, 90, 180])
    a2.set_xlabel(f"spin speed ({speed_unit})")
    a1.set_xlim(*lo_hi)
    fig.legend(*a1.get_legend_handles_labels(), fontsize=7, ncol=4, loc="outside lower center")
    a1.set_title(title, fontsize=10)
    a2.set_title("phase of the 1× (solid) and 2× (dashed) circles at θ = 0, from y towards z", fontsize=8)
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    return fig


def runup(result, critical_speeds=None, nodes=None, title="Run-up", speed_unit="rpm", revolutions=None):
    """Order-tracked 1× and 2× amplitude and phase vs spin speed (Bode plot of a run-up).

    Amplitudes on a log axis (the 2× is often a hundredth of the 1×), the raw stationary
    radius (static sag and transients included) faint behind them; dotted lines mark the
    major ``critical_speeds`` (rad/s) and ▼ the 2× peaks.  The tracking window
    (:mod:`rotorsim.orders`) is stated on the figure.  Runs whose speed does not
    increase are drawn against time.
    """
    from .orders import WINDOW_REVOLUTIONS, track_orders

    s = _scale(speed_unit)
    revolutions = WINDOW_REVOLUTIONS if revolutions is None else revolutions
    track = track_orders(result, (1, 2), revolutions=revolutions)
    fig = _figure(7.5, 6.5)
    a1, a2 = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    a1.set_yscale("log")
    sp = result.speed * s
    rad = result.stationary.radius()
    cols = range(len(result.nodes)) if nodes is None else [result.node_index(k) for k in nodes]
    monotonic = bool(result.samples > 1 and np.all(np.diff(sp) >= -1e-9) and sp[-1] > sp[0])
    x = sp if monotonic else result.t
    ok = track.valid
    shown = []
    # a phase is drawn only where its order carries motion: 1e-3 of the largest tracked amplitude
    floor = 1e-3 * max((np.nanmax(track.amplitude(n)[ok]) for n in (1, 2)), default=0.0) if ok.any() else 0.0
    for i, k in enumerate(cols):
        c = _color(i)
        one, two = (np.where(ok, track.amplitude(n)[:, k], np.nan) for n in (1, 2))
        a1.plot(x, one, "-", color=c, lw=1.4, label=f"node {result.nodes[k]}, 1×")
        a1.plot(x, two, "--", color=c, lw=1.1, label=f"node {result.nodes[k]}, 2×")
        a1.plot(x, rad[:, k], lw=0.5, alpha=0.25, color=c)
        shown += [one, two, rad[:, k]]
        for order, amp, style in ((1, one, "-"), (2, two, "--")):
            _phase_plot(a2, x, np.where(amp > floor, track.phase(order)[:, k], np.nan), style, c, 1.0)
        pk = _local_peaks(two, prominence=0.5)
        a1.plot(x[pk], two[pk], "v", color=c, ms=6, mec="k", mew=0.5)
    a1.plot([], [], color="0.5", lw=0.5, alpha=0.5, label="raw radius (incl. sag)")
    a1.plot([], [], "kv", ms=6, label="2× peaks")
    _amplitude_limits(a1, shown, decades=3.0)
    if critical_speeds is not None and monotonic:
        fmt = ".0f" if speed_unit == "rpm" else ".1f"
        _speed_lines(a1, np.asarray(critical_speeds) * s, sp.min(), sp.max(), fmt, label="critical speeds")
    a1.set_ylabel("amplitude, stationary frame (m)")
    a2.set_ylabel("phase (deg)")
    a2.set_ylim(-185, 185)
    a2.set_yticks([-180, -90, 0, 90, 180])
    a2.set_xlabel(f"spin speed ({speed_unit})" if monotonic else "time (s)")
    a1.set_xlim(x[0], x[-1]) if result.samples > 1 else None
    fig.legend(*a1.get_legend_handles_labels(), fontsize=7, ncol=4, loc="outside lower center")
    a1.set_title(title, fontsize=10)
    a2.set_title(
        f"order tracking in the stationary frame, Hann window of {revolutions:g} revolutions; "
        "phase of the 1× (solid) and 2× (dashed) at θ = 0",
        fontsize=8,
    )
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    return fig


def orbit(result, node, revolutions: float = 10.0, title="Orbit", points_per_revolution: int = 72):
    """y against z in the stationary frame for one node over the last ``revolutions`` revolutions.

    The samples are interpolated (cubic spline in time) to ``points_per_revolution``
    points per revolution, so the orbit is drawn smooth however coarse the sampling;
    the samples themselves are dotted.  The time and speed window is in the title.
    """
    from scipy.interpolate import CubicSpline

    k = result.node_index(node)
    fig = _figure(5.5, 5.5)
    ax = fig.add_subplot()
    t, th = result.t, result.angle
    sel = np.ones(result.samples, dtype=bool)
    if result.samples > 1 and th[-1] > th[0]:
        sel = th >= th[-1] - 2 * np.pi * revolutions
    ts, ys, zs = t[sel], result.stationary.y[sel, k], result.stationary.z[sel, k]
    window = ""
    if ts.size:
        turns = (th[sel][-1] - th[sel][0]) / (2 * np.pi)
        rpm = result.speed[sel] * RPM
        window = f"t = {ts[0]:.4g} .. {ts[-1]:.4g} s, {turns:.3g} revolutions at {rpm.min():.0f} .. {rpm.max():.0f} rpm"
    if ts.size > 3 and np.all(np.diff(ts) > 0):
        n = max(int(points_per_revolution * max(turns, 1.0)), 4 * ts.size)
        tf = np.linspace(ts[0], ts[-1], n)
        ax.plot(CubicSpline(ts, zs)(tf) * 1e6, CubicSpline(ts, ys)(tf) * 1e6, lw=0.9, label="interpolated")
        ax.plot(zs * 1e6, ys * 1e6, ".", ms=2, color="0.3", label="samples")
        ax.legend(fontsize=7, loc="upper right")
    else:
        ax.plot(zs * 1e6, ys * 1e6, lw=0.9)
    ax.set_xlabel("z (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_aspect("equal", "datalim")
    ax.set_title(f"{title}, node {node}\n{window}", fontsize=9)
    ax.grid(alpha=0.3)
    return fig


def traces(result, nodes=None, title="Time traces", speed_unit="rpm"):
    """y and z of chosen nodes and the speed vs time."""
    s = _scale(speed_unit)
    fig = _figure(7, 5)
    a1, a2 = fig.subplots(2, 1, sharex=True)
    cols = range(len(result.nodes)) if nodes is None else [result.node_index(k) for k in nodes]
    for k in cols:
        a1.plot(result.t, result.stationary.y[:, k] * 1e6, lw=0.8, label=f"y node {result.nodes[k]}")
        a1.plot(result.t, result.stationary.z[:, k] * 1e6, lw=0.8, ls="--", label=f"z node {result.nodes[k]}")
    a1.set_ylabel("displacement (µm)")
    a1.legend(fontsize=7, ncol=2)
    a2.plot(result.t, result.speed * s, "k-")
    a2.set_ylabel(f"speed ({speed_unit})")
    a2.set_xlabel("time (s)")
    a1.set_title(title)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return fig


def mode_shapes(system, modes, count=4, title="Mode shapes", speed_unit="rpm"):
    """Deflected shape of the lowest modes along the shaft, rotating frame, normalised.

    Each mode is turned to the instant of its largest deflection and scaled to a largest
    translation of 1; Y (blue) and Z (red) are drawn at that instant (solid) and a
    quarter period later (dashed), interpolated inside each element with its shape
    functions (App. B).  Nodes are dots; bearings (▲) and disks (bars) are drawn on the
    axis.
    """
    from .assembly import deflected_shape

    s = _scale(speed_unit)
    count = max(1, min(count, modes.shapes.shape[1]))
    fig = _figure(7, 1.9 * count + 0.6)
    axes = np.atleast_1d(fig.subplots(count, 1, sharex=True))
    xn = system.node_x
    bearing_x = [xn[system.station_fe_node[b.node - 1]] for b in system.bearings]
    disk_x = [xn[system.station_fe_node[d.node - 1]] for d in system.rotor.inertias]
    fwd = modes.forward_relative >= 0.5
    for i, ax in enumerate(axes):
        q = modes.shapes[:, i] if system.basis is None else system.basis @ modes.shapes[:, i]
        x, Y, Z = deflected_shape(system, q)
        u = np.concatenate([Y, Z])
        phase = -0.5 * np.angle(u @ u)  # maximises |Re(u e^{jφ})|
        peak = np.abs((u * np.exp(1j * phase)).real).max()
        scale = np.exp(1j * phase) / (peak if peak > 0 else 1.0)
        h = q.shape[0] // 2
        for shift, style in ((1.0, "-"), (1j, "--")):
            ax.plot(
                x, (Y * scale * shift).real, "b" + style, lw=1.3 if style == "-" else 0.9, label="Y" if style == "-" else None
            )
            ax.plot(
                x, (Z * scale * shift).real, "r" + style, lw=1.3 if style == "-" else 0.9, label="Z" if style == "-" else None
            )
        shaft = 2 * system.n_fe_nodes  # the shaft's nodes (pedestals follow them)
        ax.plot(xn, (q[0:shaft:2] * scale).real, "b.", ms=4)
        ax.plot(xn, (q[h : h + shaft : 2] * scale).real, "r.", ms=4)
        ax.axhline(0, color="k", lw=0.5)
        ax.plot(bearing_x, np.full(len(bearing_x), -1.1), "k^", ms=7, label="bearing" if i == 0 else None)
        for j, xd in enumerate(disk_x):
            ax.plot(
                [xd, xd],
                [-0.35, 0.35],
                color="0.3",
                lw=4,
                alpha=0.6,
                solid_capstyle="butt",
                label="disk" if i == 0 and j == 0 else None,
            )
        ax.set_ylim(-1.25, 1.25)
        ax.set_ylabel("normalised\ndeflection", fontsize=8)
        whirl = modes.whirl_speeds[i] * s
        ld = modes.log_decrements[i]
        ax.set_title(
            f"mode {i + 1}: {whirl:.1f} {speed_unit} ({'forward' if fwd[i] else 'backward'} relative to R), log decrement {ld:.3g}",
            fontsize=8,
        )
        ax.grid(alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=7, ncol=4, loc="outside lower center")
    fig.suptitle(f"{title} (rotating frame; dashed: a quarter period later)", fontsize=10)
    axes[-1].set_xlabel("axial position (m)")
    return fig


def sweep(table, xs, ys, color=None, title=None):
    """Design-study scatter plots: each result column in ``ys`` against each varied key in ``xs``.

    ``table`` is a sweep's results (pyarrow Table, one row per case); cases without a value
    (failed) are left out and counted in the title. Log axes where a column spans more
    than two decades of positive values.
    """
    cols = {c: table.column(c).to_pylist() for c in {*xs, *ys, *([color] if color else [])}}
    status = table.column("status").to_pylist()

    def num(v):
        return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else np.nan

    def logscale(v):
        v = v[np.isfinite(v)]
        return v.size > 1 and v.min() > 0 and v.max() / v.min() > 100

    fig = _figure(4.2 * len(xs), 3.2 * len(ys))
    axes = fig.subplots(len(ys), len(xs), squeeze=False)
    c = np.array([num(v) for v in cols[color]]) if color else None
    for i, yname in enumerate(ys):
        y = np.array([num(v) for v in cols[yname]])
        for j, xname in enumerate(xs):
            ax = axes[i, j]
            x = np.array([num(v) for v in cols[xname]])
            ok = np.isfinite(x) & np.isfinite(y)
            colours = {} if c is None else {"c": c[ok], "cmap": "viridis"}
            sc = ax.scatter(x[ok], y[ok], s=14, alpha=0.8, **colours)
            bad = [k for k in range(len(status)) if status[k] not in ("ok", "unstable")]
            if bad and np.isfinite(x[bad]).any():
                ax.plot(x[bad], np.full(len(bad), np.nanmin(y) if np.isfinite(y).any() else 0), "rx", ms=5, label="not ok")
                ax.legend(fontsize=7)
            if logscale(x):
                ax.set_xscale("log")
            if logscale(y):
                ax.set_yscale("log")
            ax.set_xlabel(xname, fontsize=8)
            ax.set_ylabel(yname, fontsize=8)
            ax.grid(alpha=0.3)
            if c is not None and j == len(xs) - 1:
                fig.colorbar(sc, ax=ax, label=color)
    n_bad = sum(1 for s in status if s not in ("ok", "unstable"))
    fig.suptitle((title or "Sweep") + f": {len(status)} cases" + (f", {n_bad} not ok (red x)" if n_bad else ""), fontsize=10)
    return fig
