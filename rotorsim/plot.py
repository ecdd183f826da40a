"""Matplotlib figures (static PNG). Nothing in the library imports this module."""

from __future__ import annotations

import numpy as np

from .analysis import RPM


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def campbell(data: dict, path, critical_rpm=None, title="Campbell diagram"):
    """Stationary-frame whirl speeds vs spin speed, forward solid, backward dashed, with the 1× line."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 5))
    sp = data["speed_rad_s"] * RPM
    stat = data["stationary_rad_s"] * RPM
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
    if critical_rpm is not None:
        for c in critical_rpm:
            if sp[0] <= c <= sp[-1]:
                ax.plot([c], [c], "ko", ms=4)
    if sorted_only:
        ax.plot([], [], "o", ms=3, color="C0", label="forward whirl")
        ax.plot([], [], "o", ms=3, mfc="none", color="C1", label="backward whirl")
    else:
        ax.plot([], [], "k-", label="forward whirl")
        ax.plot([], [], "k--", label="backward whirl")
    ax.set_xlabel("spin speed (rpm)")
    ax.set_ylabel("whirl speed, stationary frame (rpm)")
    ax.set_xlim(sp[0], sp[-1])
    top = np.nanmax(np.abs(stat)) if np.isfinite(stat).any() else 1
    ax.set_ylim(0, min(top * 1.05, 3 * sp[-1] if sp[-1] > 0 else top))
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def stability(data: dict, path, title="Stability map"):
    """Smallest log decrement and largest growth rate vs speed, unstable bands shaded."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    sp = data["speed_rad_s"] * RPM
    a1.plot(sp, data["min_log_decrement"], "b-")
    a1.axhline(0, color="k", lw=0.8)
    a1.set_ylabel("min log decrement (-)")
    a2.plot(sp, data["growth_rate_per_s"], "r-")
    a2.axhline(0, color="k", lw=0.8)
    a2.set_ylabel("max Re λ (1/s)")
    a2.set_xlabel("spin speed (rpm)")
    for lo, hi in data["regions_rad_s"]:
        for a in (a1, a2):
            a.axvspan(lo * RPM, hi * RPM, color="r", alpha=0.15)
    a1.set_title(title)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return _save(fig, path)


def response(resp, path, nodes=None, critical_rpm=None, title="Forced response"):
    """Bode-style unbalance (1×) and gravity (2×) amplitudes vs speed, stationary frame."""
    plt = _plt()
    has_unbalance = bool(np.any(resp.unbalance > 0))
    has_gravity = bool(np.any(resp.gravity_2x > 0))
    panels = [p for p, on in (("unbalance", has_unbalance), ("gravity", has_gravity)) if on] or ["unbalance"]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 3.2 * len(panels)), sharex=True, squeeze=False)
    sp = resp.speed * RPM
    cols = range(len(resp.nodes)) if nodes is None else [resp.nodes.index(k) for k in nodes]
    for ax, panel in zip(axes[:, 0], panels):
        data = resp.unbalance if panel == "unbalance" else resp.gravity_2x
        for k in cols:
            ax.semilogy(sp, np.maximum(data[:, k], 1e-15), label=f"node {resp.nodes[k]}")
        ax.set_ylabel("unbalance 1× amplitude (m)" if panel == "unbalance" else "gravity 2× amplitude (m)")
        if critical_rpm is not None:
            for c in critical_rpm:
                x = c if panel == "unbalance" else c / 2
                if sp[0] <= x <= sp[-1]:
                    ax.axvline(x, color="0.5", ls=":", lw=0.8)
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].legend(fontsize=8, ncol=2)
    axes[0, 0].set_title(title + "  (dotted: critical speeds, ½ of them for 2×)", fontsize=10)
    axes[-1, 0].set_xlabel("spin speed (rpm)")
    return _save(fig, path)


def runup(result, path, nodes=None, critical_rpm=None, title="Run-up"):
    """Order-tracked 1× amplitude vs spin speed (the raw stationary radius faint behind it)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    sp = result.speed * RPM
    rad = result.stationary.radius()
    amp = result.order_amplitude(1)
    cols = range(len(result.nodes)) if nodes is None else [result.node_index(k) for k in nodes]
    monotonic = bool(np.all(np.diff(sp) >= -1e-9) and sp[-1] > sp[0])
    x = sp if monotonic else result.t
    for k in cols:
        (line,) = ax.plot(x, amp[:, k] * 1e6, lw=1.4, label=f"node {result.nodes[k]}, 1×")
        ax.plot(x, rad[:, k] * 1e6, lw=0.5, alpha=0.25, color=line.get_color())
    if critical_rpm is not None and monotonic:
        for c in critical_rpm:
            if sp.min() <= c <= sp.max():
                ax.axvline(c, color="0.4", ls=":", lw=0.9)
    ax.set_xlabel("spin speed (rpm)" if monotonic else "time (s)")
    ax.set_ylabel("amplitude, stationary frame (µm)")
    note = "  (dotted: major critical speeds; faint: radius incl. sag)" if critical_rpm is not None and monotonic else ""
    ax.set_title(title + note, fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def orbit(result, path, node, last_seconds=None, title="Orbit"):
    """y against z in the stationary frame for one node."""
    plt = _plt()
    k = result.node_index(node)
    sel = slice(None)
    if last_seconds is None and result.samples > 1 and result.speed[-1] > 0:
        last_seconds = min(result.t[-1] - result.t[0], 10 * 2 * np.pi / result.speed[-1])  # last ten revolutions
    if last_seconds is not None:
        sel = result.t >= result.t[-1] - last_seconds
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(result.stationary.z[sel, k] * 1e6, result.stationary.y[sel, k] * 1e6, lw=0.8)
    ax.set_xlabel("z (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_aspect("equal", "datalim")
    ax.set_title(f"{title}, node {node}")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def traces(result, path, nodes=None, title="Time traces"):
    """y and z of chosen nodes and the speed vs time."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    cols = range(len(result.nodes)) if nodes is None else [result.node_index(k) for k in nodes]
    for k in cols:
        a1.plot(result.t, result.stationary.y[:, k] * 1e6, lw=0.8, label=f"y node {result.nodes[k]}")
        a1.plot(result.t, result.stationary.z[:, k] * 1e6, lw=0.8, ls="--", label=f"z node {result.nodes[k]}")
    a1.set_ylabel("displacement (µm)")
    a1.legend(fontsize=7, ncol=2)
    a2.plot(result.t, result.speed * RPM, "k-")
    a2.set_ylabel("speed (rpm)")
    a2.set_xlabel("time (s)")
    a1.set_title(title)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return _save(fig, path)


def mode_shapes(system, modes, path, count=4, title="Mode shapes"):
    """Deflected shape of the lowest modes along the shaft: Y and Z translations at the instant
    of largest deflection (solid) and a quarter period later (dashed), rotating frame."""
    plt = _plt()
    fig, axes = plt.subplots(count, 1, figsize=(7, 1.8 * count), sharex=True)
    axes = np.atleast_1d(axes)
    x = system.node_x
    for i, ax in enumerate(axes):
        if i >= modes.shapes.shape[1]:
            break
        q = modes.shapes[:, i] if system.basis is None else system.basis @ modes.shapes[:, i]
        h = q.shape[0] // 2
        u = np.concatenate([q[0:h:2], q[h::2]])  # translations only
        phase = -0.5 * np.angle(u @ u)  # maximises |Re(u e^{jφ})|
        for shift, style in ((0.0, "-"), (0.5 * np.pi, "--")):
            d = (q * np.exp(1j * (phase + shift))).real
            ax.plot(x, d[0:h:2], "b" + style, marker="." if shift == 0 else None, label="Y" if shift == 0 else None)
            ax.plot(x, d[h::2], "r" + style, marker="." if shift == 0 else None, label="Z" if shift == 0 else None)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel(f"{modes.whirl_speeds[i] * RPM:.0f} rpm", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title + " (rotating frame; dashed: a quarter period later)", fontsize=10)
    axes[-1].set_xlabel("axial position (m)")
    return _save(fig, path)
