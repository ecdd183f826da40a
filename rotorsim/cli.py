"""Command line: argument parsing and printing only."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

from . import __version__
from .analysis import RPM

EPILOG = (
    "Speeds on the command line and in the output are in rpm, or in rad/s with --units si (JSON keys and CSV "
    "columns carry the unit). Scenario format: docs/scenario-format.md."
)
FORCE_HELP = "overwrite output files that exist (never the input files)"


class CliError(Exception):
    """A usage problem: printed as one line, exit status 2."""


def _speeds(text: str) -> np.ndarray:
    try:
        start, stop, count = text.split(":")
        start, stop, count = float(start), float(stop), int(count)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP:COUNT, e.g. 0:20000:101, got {text!r}") from None
    if count < 1 or start < 0 or stop < start or not math.isfinite(stop):
        raise argparse.ArgumentTypeError(f"need 0 <= START <= STOP and COUNT >= 1, got {text!r}")
    return np.linspace(start, stop, count)


class Units:
    """The speed unit at the command line's edge: ``rpm`` (default) or ``si`` (rad/s, Hz for frequencies).

    Everything inside is SI.  :meth:`speed` converts rad/s for printing, :meth:`to_si`
    converts what the user typed, and :meth:`keys` rewrites every speed key of a JSON
    payload or CSV table (``*_rad_s`` or ``*_rpm``, ``*_rpm_per_s``) into the chosen unit.
    """

    _SUFFIXES = (
        ("_rpm_per_s", 1 / RPM, "accel"),
        ("_rad_s2", 1.0, "accel"),
        ("_rpm", 1 / RPM, "speed"),
        ("_rad_s", 1.0, "speed"),
    )

    def __init__(self, name: str = "rpm"):
        self.si = name == "si"
        self.name = "rad/s" if self.si else "rpm"
        self.factor = 1.0 if self.si else RPM  # rad/s -> shown unit
        self._suffix = {"speed": "_rad_s" if self.si else "_rpm", "accel": "_rad_s2" if self.si else "_rpm_per_s"}

    def speed(self, value):
        """rad/s -> the shown unit (arrays and scalars)."""
        return value * self.factor

    def to_si(self, value):
        """The shown unit -> rad/s (what the user typed on the command line)."""
        return value / self.factor

    def key(self, key: str, value):
        """(key, value) in the shown unit for a speed key; other keys unchanged."""
        for suffix, to_si, kind in self._SUFFIXES:
            if key.endswith(suffix):
                return key[: -len(suffix)] + self._suffix[kind], _scaled(value, to_si * self.factor)
        return key, value

    def keys(self, obj):
        """``obj`` (dicts, lists, arrays) with every speed key converted and NaN as None (for JSON)."""
        if isinstance(obj, dict):
            return dict(self.key(str(k), self.keys(v)) for k, v in obj.items())
        if isinstance(obj, (list, tuple)):
            return [self.keys(v) for v in obj]
        if isinstance(obj, np.ndarray):
            return self.keys(obj.tolist())
        if isinstance(obj, np.generic):
            obj = obj.item()
        if isinstance(obj, float) and not math.isfinite(obj):
            return None
        return obj


def _scaled(value, factor: float):
    if factor == 1.0 or value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, (list, tuple)):
        return [_scaled(v, factor) for v in value]
    if isinstance(value, np.ndarray):
        return value * factor if value.dtype.kind in "fiu" else value
    return value * factor if isinstance(value, (int, float, np.number)) else value


def _units(args) -> Units:
    return Units(getattr(args, "units", "rpm"))


def _save_figure(fig, path) -> str:
    """Write a figure atomically (:func:`rotorsim.safeio.save_figure`, which follows the
    command's --force and input check) and say where (stderr, so that stdout stays one table
    or one JSON object)."""
    from .safeio import save_figure

    save_figure(fig, path)
    print(f"rotorsim: wrote {path}", file=sys.stderr)
    return str(path)


def _write_csv(args, table: dict) -> None:
    """``--csv FILE``: the command's table (:mod:`rotorsim.tables`) with speeds in the chosen unit."""
    if getattr(args, "csv", None):
        from .safeio import atomic_output
        from .tables import write_csv

        u = _units(args)
        with atomic_output(args.csv) as out:
            write_csv(dict(u.key(k, v) for k, v in table.items()), out.temporary)
        print(f"rotorsim: wrote {args.csv}", file=sys.stderr)


def _load(path):
    from .assembly import assemble
    from .scenario import load

    scenario = load(path)
    return scenario, assemble(scenario.rotor)


def _emit(args, payload: dict, table: str) -> None:
    """Print the text table, or with --json the payload with its speed keys in the chosen unit."""
    if args.json:
        print(json.dumps(_units(args).keys(payload)))
    else:
        print(table)


def _direction(share: float) -> str:
    """forward / backward, with the share when the whirl is mixed (anisotropic bearings)."""
    if 0.02 < share < 0.98:
        return f"{'forward' if share >= 0.5 else 'backward'} ({100 * max(share, 1 - share):.0f} %)"
    return "forward" if share >= 0.5 else "backward"


def cmd_whirl(args) -> None:
    from .analysis.method import ROTATING_LTI, formulation, whirl_modes
    from .analysis.modal import whirl
    from .analysis.reduction import reduced
    from .tables import whirl_table

    u = _units(args)
    scenario, system = _load(args.scenario)
    speed = u.to_si(args.speed)
    kind = formulation(system.at_speed(speed))
    if args.modes:
        system.require_isotropic("whirl speed analysis")
        if args.modes > system.half:
            raise CliError(f"--modes must be 1 .. {system.half} for this model, got {args.modes}")
        system = reduced(system.at_speed(speed), speed, args.modes)
    convergence = None
    if kind == ROTATING_LTI:
        modes = whirl(system, speed)
        method = kind
        table = whirl_table(modes, args.frame)
        if args.frame == "rotating":
            share = modes.forward_relative
        else:
            share = modes.stationary().forward.astype(float)
    else:
        found = whirl_modes(system, speed)
        method, convergence = found.method, found.convergence
        if args.frame == "rotating":
            order = np.argsort(found.rotating_rad_s, kind="stable")
            w, share = found.rotating_rad_s[order], found.forward_relative_share[order]
            ld = found.log_decrements("rotating")[order]
        else:
            w, ld, share = np.abs(found.stationary_rad_s), found.log_decrements("stationary"), found.forward_share
        table = {
            "mode": np.arange(1, len(w) + 1),
            "whirl_speed_rad_s": np.asarray(w, dtype=float),
            "log_decrement": np.asarray(ld, dtype=float),
            "direction": np.where(np.asarray(share) >= 0.5, "forward", "backward"),
        }
    table["forward_share"] = np.asarray(share, dtype=float)
    label = "relative to R" if args.frame == "rotating" else "stationary"
    n = min(args.count, len(table["mode"])) if args.count else len(table["mode"])
    table = {k: v[:n] for k, v in table.items()}
    w, ld, share = table["whirl_speed_rad_s"], table["log_decrement"], table["forward_share"]
    if args.plot:
        if kind != ROTATING_LTI:
            raise CliError("--plot draws rotating-frame mode shapes: it needs isotropic bearings")
        from . import plot

        fig = plot.mode_shapes(
            system,
            modes,
            count=min(4, len(modes.whirl_speeds)),
            title=f"Mode shapes at {args.speed:g} {u.name}",
            speed_unit=u.name,
        )
        _save_figure(fig, args.plot)
    _write_csv(args, table)
    hz = f"  {'(Hz)':>10}" if u.si else ""
    rows = [f"{'mode':>4}  {'whirl speed (' + u.name + ')':>18}{hz}  {'log decrement':>14}  direction ({label})"]
    for i in range(n):
        f_hz = f"  {w[i] / (2 * math.pi):>10.3f}" if u.si else ""
        rows.append(f"{i + 1:>4}  {u.speed(w[i]):>18.2f}{f_hz}  {ld[i]:>14.4e}  {_direction(share[i])}")
    head = f"{scenario.title}: whirl speeds at {args.speed:g} {u.name}, {args.frame} frame, {method}" + (
        f", reduced model r = {args.modes}" if args.modes else ""
    )
    if convergence is not None:
        head += f", convergence {convergence:.1e}"
    payload = {
        "speed_rad_s": speed,
        "frame": args.frame,
        "method": method,
        "convergence": convergence,
        "modes_per_plane": args.modes or None,
        "whirl_speeds_rad_s": w,
        "log_decrements": ld,
        "directions": table["direction"].tolist(),
        "forward_share": share,
    }
    if u.si:
        payload["whirl_frequencies_hz"] = w / (2 * math.pi)
    _emit(args, payload, head + "\n" + "\n".join(rows))


def cmd_critical(args) -> None:
    from .analysis.critical import critical_speed_table
    from .tables import critical_table

    u = _units(args)
    scenario, system = _load(args.scenario)
    table = critical_speed_table(system, count=args.count or None, definition=args.definition)
    _write_csv(args, critical_table(table))

    def records(items):
        return [
            {
                "speed_rad_s": float(c.speed),
                "multiplicity": c.multiplicity,
                "whirl": c.whirl,
                "plane": c.plane,
                "order": c.order,
                "log_decrement": c.log_decrement,
            }
            for c in items
        ]

    hz = f"  {'(Hz)':>10}" if u.si else ""
    rows = [f"{'':>4}  {'speed (' + u.name + ')':>14}{hz}  {'mult.':>5}  {'whirl':<22}  {'plane':<10}  log dec"]
    for i, c in enumerate(table.speeds, start=1):
        ld = f"{c.log_decrement:.4e}" if c.log_decrement is not None else ""
        f_hz = f"  {c.speed / (2 * math.pi):>10.3f}" if u.si else ""
        rows.append(
            f"{i:>4}  {u.speed(c.speed):>14.2f}{f_hz}  {c.multiplicity:>5}  {c.whirl or '':<22}  {c.plane or '':<10}  {ld}"
        )
    if not table.speeds:
        rows.append("  (none)")
    for name, items in table.also.items():
        rows.append(f"also, {name}: " + (", ".join(f"{u.speed(c.speed):.2f}" for c in items) or "none") + f" {u.name}")
    rows += [f"note: {note}" for note in table.notes]
    head = f"{scenario.title}: critical speeds, {table.definition}; {table.method}; speeds in {u.name}"
    if table.convergence is not None:
        head += f", {table.harmonics} harmonic pairs, convergence {table.convergence:.1e}"
    crit = np.array([c.speed for c in table.speeds], dtype=float)
    payload = {
        "definition": table.definition,
        "method": table.method,
        "critical_speeds_rad_s": crit,
        "critical_speeds": records(table.speeds),
        "also": {name: records(items) for name, items in table.also.items()},
        "complex_roots_rad_s": [[float(z.real), float(z.imag)] for z in table.complex_roots_rad_s],
        "harmonics": table.harmonics,
        "convergence": table.convergence,
        "notes": table.notes,
    }
    if u.si:
        payload["critical_frequencies_hz"] = crit / (2 * math.pi)
    _emit(args, payload, head + "\n" + "\n".join(rows))


def cmd_campbell(args) -> None:
    from .analysis.critical import critical_speeds
    from .analysis.method import campbell
    from .tables import campbell_table

    u = _units(args)
    scenario, system = _load(args.scenario)
    speeds = u.to_si(args.speeds)
    data = campbell(system, speeds, n_modes=args.count)
    stat = data["stationary_rad_s"]
    if args.plot:
        from . import plot

        fig = plot.campbell(data, critical_speeds(system), title=f"Campbell diagram: {scenario.title}", speed_unit=u.name)
        _save_figure(fig, args.plot)
    _write_csv(args, campbell_table(data))
    payload = {
        "speed_rad_s": speeds,
        "method": data["method"],
        "convergence": data["convergence"],
        "tracking": data["tracking"],
        "whirl_speeds_rad_s": np.abs(stat),
        "forward": (stat >= 0).tolist(),
        "rotating_whirl_speeds_rad_s": data["rotating_rad_s"],
        "log_decrements": data["log_decrements"],
        "log_decrement_frame": data["log_decrement_frame"],
    }
    if "growth_rate_per_s" in data:
        payload["growth_rate_per_s"] = data["growth_rate_per_s"]
        payload["share"] = data["share"]
    rows = [f"{data['method']}; speed ({u.name}) | stationary whirl speeds ({u.name}), b = backward"]
    for sp, row in zip(speeds, stat):
        rows.append(f"{u.speed(sp):>10.1f} | " + " ".join(f"{abs(u.speed(w)):9.1f}{'b' if w < 0 else ' '}" for w in row))
    _emit(args, payload, "\n".join(rows))


def cmd_stability(args) -> None:
    from .analysis.stability import stability_map
    from .tables import stability_table

    u = _units(args)
    scenario, system = _load(args.scenario)
    speeds = u.to_si(args.speeds)
    data = stability_map(system, speeds)
    regions = [[a, b] for a, b in data["regions_rad_s"]]
    if args.plot:
        from . import plot

        _save_figure(plot.stability(data, title=f"Stability: {scenario.title}", speed_unit=u.name), args.plot)
    _write_csv(args, stability_table(data))
    payload = {
        "speed_rad_s": speeds,
        "method": data["method"],
        "convergence": data["convergence"],
        "growth_rate_per_s": data["growth_rate_per_s"],
        "min_log_decrement": data["min_log_decrement"],
        "log_decrement_frame": data["log_decrement_frame"],
        "unstable_regions_rad_s": regions,
    }
    rows = [data["method"] + (f", growth rates to {data['convergence']:.1e} 1/s" if data["convergence"] is not None else "")]
    rows.append(f"{'speed (' + u.name + ')':>12}  {'max Re λ (1/s)':>15}  {'min log dec':>12}")
    for sp, g, d in zip(speeds, data["growth_rate_per_s"], data["min_log_decrement"]):
        rows.append(f"{u.speed(sp):>12.1f}  {g:>15.4g}  {d:>12.4g}{'  UNSTABLE' if g > 0 else ''}")
    rows.append(
        "unstable: "
        + (", ".join(f"{u.speed(a):.1f} - {u.speed(b):.1f} {u.name}" for a, b in regions) if regions else "none in this range")
    )
    _emit(args, payload, "\n".join(rows))


def _plot_nodes(system, nodes, most: int = 4) -> list[int]:
    """The nodes a figure shows: all if few, else the disk nodes and the middle node (at most ``most``)."""
    nodes = list(nodes)
    if len(nodes) <= most:
        return nodes
    picked = [d.node for d in system.rotor.disks if d.node in nodes]
    middle = nodes[len(nodes) // 2]
    if middle not in picked:
        picked.append(middle)
    return sorted(picked[:most]) or nodes[:most]


def cmd_response(args) -> None:
    from .analysis.critical import critical_speeds
    from .analysis.forced import response_sweep
    from .tables import response_table

    u = _units(args)
    scenario, system = _load(args.scenario)
    nodes = args.nodes or None
    speeds = u.to_si(args.speeds)
    resp = response_sweep(system, speeds, nodes=nodes, gravity=scenario.gravity)
    if args.plot:
        from . import plot
        from .analysis.stability import stability_map

        # no steady state inside an instability band: the plot masks the steady curves there
        regions = stability_map(system, speeds)["regions_rad_s"] if len(speeds) > 1 else []
        fig = plot.response(
            resp,
            critical_speeds(system),
            unstable_regions=regions,
            nodes=_plot_nodes(system, resp.nodes),
            title=f"Response: {scenario.title}",
            speed_unit=u.name,
        )
        _save_figure(fig, args.plot)
    _write_csv(args, response_table(resp))

    def orders(store):
        return {str(k): {"amplitude_m": np.abs(a), "phase_rad": np.angle(a)} for k, a in sorted(store.items())}

    payload = {
        "speed_rad_s": speeds,
        "nodes": list(resp.nodes),
        "method": resp.method,
        "convergence": resp.convergence,
        "harmonics": resp.harmonics,
        "unbalance_amplitude_m": resp.unbalance,
        "unbalance_phase_rad": resp.unbalance_phase,
        "gravity_2x_amplitude_m": resp.gravity_2x,
        "gravity_2x_phase_rad": resp.gravity_2x_phase,
        "gravity_static_y_m": resp.gravity_static_y,
        "gravity_static_z_m": resp.gravity_static_z,
        "gravity_rotating_y_amplitude_m": resp.gravity_rotating_y,
        "gravity_rotating_z_amplitude_m": resp.gravity_rotating_z,
        "unbalance_orders": orders(resp.unbalance_orders),
        "gravity_orders": orders(resp.gravity_orders),
    }
    rows = [
        resp.method
        + (f", convergence {resp.convergence:.1e} ({resp.harmonics} harmonics)" if resp.convergence is not None else "")
    ]
    rows.append(f"{'speed (' + u.name + ')':>11}  " + "  ".join(f"{'node ' + str(k) + ' 1x / 2x (m)':>24}" for k in resp.nodes))
    for i, sp in enumerate(speeds):
        rows.append(
            f"{u.speed(sp):>11.1f}  "
            + "  ".join(f"{resp.unbalance[i, j]:>11.4e} {resp.gravity_2x[i, j]:>11.4e}" for j in range(len(resp.nodes)))
        )
    _emit(args, payload, "\n".join(rows))


class _ProgressBar:
    """A one-line progress bar on stderr, shown for runs longer than a second."""

    def __init__(self, enabled: bool, units: Units | None = None):
        self.enabled, self.start, self.shown = enabled, time.perf_counter(), False
        self.units = units or Units()

    def __call__(self, p) -> None:
        if not self.enabled or time.perf_counter() - self.start < 1.0:
            return
        frac = min(1.0, p.t / p.t_end)
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {p.t:.3f} s  {self.units.speed(p.speed):8.0f} {self.units.name}")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


class Terminated(BaseException):
    """SIGTERM during a command: unwinds like Ctrl-C so that logs are closed and exports discarded."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _orders(result, revolutions: float) -> dict:
    """The order-tracked 1× and 2× of a run for --json: window, peaks and the track, one sample per revolution."""
    from .orders import track_orders, window_description

    track = track_orders(result, (1, 2), revolutions=revolutions)
    return {"window": window_description(revolutions), "peaks": track.peaks(), "track": track.to_dict(step_revolutions=1.0)}


def _peak_rows(u: Units, peaks: list[dict], order_peaks: list[dict], indent: str = "") -> list[str]:
    """Text table of the raw radius peaks and the order-tracked 1×/2× peaks, per node."""
    rows = [
        f"{indent}{'node':>5}  {'peak radius (m)':>16}  {'at t (s)':>9}  {'speed (' + u.name + ')':>12}   raw: incl. sag, transients"
    ]
    for p in peaks:
        rows.append(
            f"{indent}{p['node']:>5}  {p['amplitude_m']:>16.6e}  {p['t_s']:>9.4f}  {u.speed(p['speed_rpm'] / RPM):>12.1f}"
        )
    rows.append(
        f"{indent}{'node':>5}  {'order':>5}  {'amplitude (m)':>13}  {'speed (' + u.name + ')':>12}  {'phase (deg)':>11}   order-tracked peaks"
    )
    for p in order_peaks:
        if p["amplitude_m"] is None:
            rows.append(f"{indent}{p['node']:>5}  {p['order']:>4}x  {'(run shorter than the window)':>40}")
            continue
        rows.append(
            f"{indent}{p['node']:>5}  {p['order']:>4}x  {p['amplitude_m']:>13.4e}  {u.speed(p['speed_rpm'] / RPM):>12.1f}"
            f"  {math.degrees(p['phase_rad']):>11.1f}"
        )
    return rows


def _window_line(window: dict) -> str:
    return f"order tracking: stationary frame, Hann window of {window['revolutions']:g} revolutions centred on each sample"


def _distinct_outputs(**paths) -> None:
    """Refuse two options that name the same output file (one would overwrite the other)."""
    seen: dict[str, str] = {}
    for option, path in paths.items():
        if not path:
            continue
        real = os.path.realpath(path)
        if real in seen:
            raise CliError(f"--{seen[real]} and --{option} name the same file {path}; give them different names")
        seen[real] = option


def _check_outputs(*paths) -> None:
    """Refuse, before any work, outputs that exist (without --force) or that are inputs."""
    from .safeio import check_output

    for path in paths:
        if path:
            check_output(path)


def cmd_simulate(args) -> None:
    from .runs import run_scenario, run_summary

    _distinct_outputs(out=args.out, plot=args.plot)
    _check_outputs(args.out, args.plot)
    u = _units(args)
    scenario, system = _load(args.scenario)
    bar = _ProgressBar(enabled=not args.quiet and (sys.stderr.isatty() or os.environ.get("ROTORSIM_PROGRESS") == "1"), units=u)
    try:
        result = run_scenario(scenario, modes=args.modes, out=args.out, progress=bar, system=system)
    finally:
        bar.close()
    summary = run_summary(result)
    summary["orders"] = _orders(result, args.window)
    if args.out:
        summary["log"] = args.out
    if args.plot:
        from . import plot
        from .analysis.critical import critical_speeds

        crit = critical_speeds(system) if system.is_isotropic else None
        fig = plot.runup(result, critical_speeds=crit, title=scenario.title, speed_unit=u.name, revolutions=args.window)
        summary["plot"] = _save_figure(fig, args.plot)
    rows = [f"{scenario.title}: {result.status}, {result.samples} samples to t = {summary['t_end_s']:.4g} s"]
    if result.message:
        rows.append(result.message)
    rows += _peak_rows(u, summary["peaks"], summary["orders"]["peaks"])
    rows.append(_window_line(summary["orders"]["window"]) + " (--json gives the tracks)")
    for key in ("log", "plot"):
        if key in summary:
            rows.append(f"{key}: {summary[key]}")
    _emit(args, summary, "\n".join(rows))
    if result.status == "failed":
        raise SystemExit(1)


def _time_range(info: dict) -> str:
    if info["t_start"] is None:
        return "no samples"
    return f"t = {info['t_start']:.6g} .. {info['t_end']:.6g} s"


def _logged_critical_speeds(run):
    """Critical speeds (rad/s) of the scenario attached to a log, or None if it is missing or not usable."""
    from .analysis.critical import critical_speeds
    from .assembly import assemble
    from .model import ModelError
    from .scenario import ScenarioError, loads

    if not run.scenario_text:
        return None
    try:
        system = assemble(loads(run.scenario_text, file=run.scenario_name or "<attached scenario>").rotor)
    except (ScenarioError, ModelError, ValueError):
        return None
    return critical_speeds(system) if system.is_isotropic else None


def cmd_replay(args) -> None:
    from .mcaplog import export_csv, read_run, summarize

    orbit = None
    if args.plot:
        orbit = (args.plot[:-4] if args.plot.endswith(".png") else args.plot) + "-orbit.png"
    _distinct_outputs(csv=args.csv, plot=args.plot, orbit=orbit)
    _check_outputs(args.csv, args.plot, orbit)
    u = _units(args)
    run = read_run(args.log)
    info = summarize(run)
    res = run.result
    out = {k: v for k, v in info.items() if k not in ("t_start", "t_end")}
    out["t_start_s"], out["t_end_s"] = info["t_start"], info["t_end"]
    out["peaks"] = res.peaks() if run.summary is None else run.summary.get("peaks")
    out["orders"] = _orders(res, args.window)  # from the samples: also for logs cut short or older than order tracking
    if args.csv:
        export_csv(run, args.csv)
        out["csv"] = args.csv
    if args.plot and res.samples:
        from . import plot

        if res.samples > 1 and np.ptp(res.speed * RPM) > 1.0:
            crit = _logged_critical_speeds(run)
            fig = plot.runup(
                res, critical_speeds=crit, title=f"Replay: {run.scenario_name}", speed_unit=u.name, revolutions=args.window
            )
        else:
            fig = plot.traces(res, title=f"Replay: {run.scenario_name}", speed_unit=u.name)
        out["plots"] = [_save_figure(fig, args.plot)]
        fig = plot.orbit(res, node=res.nodes[len(res.nodes) // 2], title=f"Orbit: {run.scenario_name}")
        out["plots"].append(_save_figure(fig, orbit))
    rows = [
        f"{args.log}: {run.scenario_name}",
        f"  status:  {info['status']}{'' if run.complete else '  (the run did not finish or the file is damaged)'}",
        f"  samples: {info['samples']}, {_time_range(info)}",
    ]
    rows += [f"  problem: {p}" for p in run.problems]
    if res.samples and out["peaks"]:
        rows += _peak_rows(u, out["peaks"], out["orders"]["peaks"], indent="  ")
        rows.append("  " + _window_line(out["orders"]["window"]))
    for key in ("csv", "plots"):
        if key in out:
            rows.append(f"  {key}: {out[key]}")
    _emit(args, out, "\n".join(rows))


def cmd_demo(args) -> None:
    """The main job on the embedded default: run-up with a log, plots, the FMU, a summary."""
    from importlib.resources import files
    from pathlib import Path

    from . import plot
    from .analysis.critical import critical_speeds
    from .analysis.method import campbell
    from .assembly import assemble
    from .orders import WINDOW_REVOLUTIONS
    from .runs import run_scenario
    from .safeio import atomic_output
    from .scenario import load, run_settings

    u = _units(args)
    t_start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scen_path = out / "demo.toml"
    with atomic_output(scen_path) as written:
        Path(written.temporary).write_text(
            files("rotorsim.data").joinpath("demo.toml").read_text(encoding="utf-8"), encoding="utf-8"
        )
    scenario = load(scen_path)
    rs = run_settings(scenario)
    system = assemble(scenario.rotor)
    crit = critical_speeds(system)
    log = out / "demo-runup.mcap"
    bar = _ProgressBar(enabled=not args.quiet and sys.stderr.isatty(), units=u)
    try:
        result = run_scenario(scenario, out=log, progress=bar, system=system)
    finally:
        bar.close()
    files_out = {"scenario": str(scen_path), "log": str(log)}
    top = u.speed(float(result.speed.max())) if result.samples else 0.0
    fig = plot.runup(result, critical_speeds=crit, title=f"{scenario.title}: order-tracked 1× and 2×", speed_unit=u.name)
    files_out["runup_plot"] = _save_figure(fig, out / "runup.png")
    camp = campbell(system, np.linspace(0, 1.25 * float(result.speed.max() if result.samples else 1.0), 51), n_modes=8)
    fig = plot.campbell(camp, crit, title="Campbell diagram, general rotor (Table 3)", speed_unit=u.name)
    files_out["campbell_plot"] = _save_figure(fig, out / "campbell.png")
    fmu_note = ""
    try:
        from .fmubuild import build_fmu

        files_out["fmu"] = str(build_fmu(scen_path, out / "Rotor.fmu"))
    except Exception as exc:  # the FMU is optional for the demo; say why it is missing
        fmu_note = f"FMU not built: {exc}"
    from .orders import order_summary

    orders = order_summary(result)
    summary = {
        "status": result.status,
        "samples": result.samples,
        "critical_speeds_rad_s": crit[:8],
        "peaks": result.peaks(),
        "orders": orders,
        "files": files_out,
        "next": [
            f"rotorsim replay {log} --plot {out / 'replay.png'}",
            f"rotorsim replay {log} --csv {out / 'replay.csv'}",
        ],
        "wall_s": round(time.perf_counter() - t_start, 2),
    }
    if fmu_note:
        summary["fmu_note"] = fmu_note
    kin = rs.kinematics
    ramp = getattr(kin, "speeds", ())
    accel = u.speed((ramp[1] - ramp[0]) / (kin.times[1] - kin.times[0])) if len(ramp) > 1 else None
    rows = [
        f"rotorsim demo: the Jei & Lee general rotor (Table 3), run up 0 -> {top:.0f} {u.name} in {rs.duration:g} s"
        + (f" ({accel:.0f} {u.name}/s)" if accel else "")
        + " with unbalance and gravity",
        f"  major critical speeds ({u.name}): " + ", ".join(f"{u.speed(c):.0f}" for c in crit[:6]),
        f"  run: {result.status}, {result.samples} samples, {rs.modes} modes per plane",
    ]
    rows += _peak_rows(u, summary["peaks"], orders["peaks"], indent="  ")
    rows.append("  " + _window_line(orders["window"] if orders else {"revolutions": WINDOW_REVOLUTIONS}))
    rows.append("  files:")
    rows += [f"    {k:14s} {v}" for k, v in files_out.items()]
    if fmu_note:
        rows.append("  " + fmu_note)
    rows.append(f"  done in {summary['wall_s']} s. Next:")
    rows += [f"    {c}" for c in summary["next"]]
    _emit(args, summary, "\n".join(rows))


def cmd_import_ross(args) -> None:
    """A rotor saved by ROSS (``Rotor.save``) as a rotorsim scenario (:func:`rotorsim.ross.scenario_text`)."""
    from pathlib import Path

    from .ross import scenario_text
    from .safeio import atomic_output, check_output

    check_output(args.out)  # before the work: an existing file without --force is refused
    text = scenario_text(args.rotor)
    with atomic_output(args.out) as written:
        Path(written.temporary).write_text(text, encoding="utf-8")
    if args.json:
        print(json.dumps({"rotor": args.rotor, "scenario": args.out}))
    else:
        print(f"wrote {args.out} (from the ROSS rotor {args.rotor})")


def _common(s, csv=False) -> None:
    """Options every command shares: the unit, --json, and (analyses) --csv."""
    s.add_argument(
        "--units",
        choices=("rpm", "si"),
        default="rpm",
        help="speeds typed and printed in rpm (default) or rad/s (si; frequencies also in Hz)",
    )
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    if csv:
        s.add_argument("--csv", metavar="FILE.csv", help="also write the results as a CSV table (units in the column names)")


def _force(s, help_=FORCE_HELP) -> None:
    s.add_argument("--force", action="store_true", help=help_)


def _modes_or_auto(text: str):
    """``--modes`` of simulate: an integer or "auto" (rotorsim.timedomain.choice.auto_modes)."""
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be an integer or "auto", got {text!r}') from None


def _window(s) -> None:
    from .orders import WINDOW_REVOLUTIONS

    s.add_argument(
        "--window",
        type=float,
        default=WINDOW_REVOLUTIONS,
        metavar="REVS",
        help=f"order-tracking window in revolutions (Hann, centred; default {WINDOW_REVOLUTIONS:g})",
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rotorsim",
        description="Finite-element simulator of asymmetrical rotor-bearing systems (Jei & Lee): whirl speeds, "
        "critical speeds, stability, forced response, run-up transients, MCAP logs and an FMI 2.0 FMU.",
        epilog=EPILOG,
    )
    p.add_argument("--version", action="version", version=f"rotorsim {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    from .fmubuild import add_fmu_command

    def add(name, func, help_, speeds=False, plot=False, csv=False):
        s = sub.add_parser(name, help=help_, description=help_, epilog=EPILOG)
        s.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML)")
        if speeds:
            s.add_argument(
                "--speeds",
                type=_speeds,
                required=True,
                metavar="START:STOP:COUNT",
                help="spin speeds (rpm, or rad/s with --units si)",
            )
        if plot:
            s.add_argument("--plot", metavar="FILE.png", help="write a figure (the format follows the extension)")
        _common(s, csv=csv)
        if plot or csv:
            _force(s)
        s.set_defaults(func=func)
        return s

    s = add("whirl", cmd_whirl, "damped whirl speeds and log decrements at one spin speed (Eqs. 26-29)", plot=True, csv=True)
    s.add_argument("--speed", type=float, required=True, metavar="SPEED", help="spin speed (rpm, or rad/s with --units si)")
    s.add_argument("--frame", choices=("rotating", "stationary"), default="rotating", help="reference frame (default rotating)")
    s.add_argument("--modes", type=int, default=0, metavar="R", help="modal transform with R modes per plane (Sec. 4); 0 = full")
    s.add_argument("--count", type=int, default=0, metavar="N", help="print only the lowest N modes")
    s = add(
        "critical",
        cmd_critical,
        "critical speeds, each once with its multiplicity (Eq. 41 or, for real bearings, its counterparts)",
        csv=True,
    )
    s.add_argument("--count", type=int, default=0, metavar="N", help="print only the lowest N")
    s.add_argument(
        "--definition",
        choices=("auto", "eq41", "damped"),
        default="auto",
        help="auto (default): Eq. 41 or its stationary-frame / harmonic-balance form, damped 1x crossings for "
        "cross-coupled bearings; eq41; damped (ROSS's definition)",
    )
    s = add(
        "campbell",
        cmd_campbell,
        "Campbell diagram: tracked stationary-frame whirl speeds vs spin speed",
        speeds=True,
        plot=True,
        csv=True,
    )
    s.add_argument("--count", type=int, default=8, metavar="N", help="number of modes tracked (default 8)")
    add(
        "stability",
        cmd_stability,
        "growth rates, log decrements and instability regions vs speed",
        speeds=True,
        plot=True,
        csv=True,
    )
    s = add(
        "response",
        cmd_response,
        "unbalance (Eq. 36) and gravity (Eq. 39) steady response vs speed",
        speeds=True,
        plot=True,
        csv=True,
    )
    s.add_argument("--nodes", type=int, nargs="+", metavar="NODE", help="1-based nodes to report (default all)")
    s = add(
        "simulate",
        cmd_simulate,
        "time-domain run of the scenario's [simulation] table, with the order-tracked 1× and 2× per node",
        plot=True,
    )
    s.add_argument("--out", metavar="RUN.mcap", help="record the run to an MCAP log as it goes")
    s.add_argument(
        "--modes",
        type=_modes_or_auto,
        default=None,
        metavar="R",
        help='override simulation.modes (0 = full model, "auto" = the modes below 2 x order x the top speed)',
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    _window(s)
    s = sub.add_parser(
        "demo",
        help="the main job on an embedded default: run-up with MCAP log, run-up and Campbell plots, FMU",
        description="Run the general rotor of the paper (Table 3) up through its first critical speeds with "
        "gravity and unbalance, log it to MCAP, draw the order-tracked run-up and the Campbell diagram, build "
        "the FMU, and print where everything is.",
        epilog=EPILOG,
    )
    s.add_argument("--out", default="rotorsim-demo", metavar="DIR", help="output folder (default ./rotorsim-demo)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    _force(s, "overwrite the files of an earlier demo in DIR")
    _common(s)
    s.set_defaults(func=cmd_demo)
    s = sub.add_parser(
        "replay",
        help="summarise, order-track, export and plot a recorded MCAP run (also one cut short)",
        description="Read an MCAP log written by 'rotorsim simulate --out' (also one that was cut short or "
        "damaged: it is read up to the last intact chunk and what was lost is reported).",
        epilog=EPILOG,
    )
    s.add_argument("log", metavar="RUN.mcap", help="MCAP log")
    s.add_argument("--csv", metavar="OUT.csv", help="export every sample to CSV")
    s.add_argument("--plot", metavar="OUT.png", help="order-tracked amplitude vs speed (run-ups) or time traces, plus an orbit")
    _common(s)
    _force(s)
    _window(s)
    s.set_defaults(func=cmd_replay)
    s = sub.add_parser(
        "import-ross",
        help="convert a rotor saved by ROSS (rotor.save('rotor.toml')) into a scenario",
        description="Convert a rotor saved by ROSS (ross-rotordynamics, rotor.save('rotor.toml')) into a rotorsim "
        "scenario: shaft elements, disks, point masses, bearings and seals (constant or tabulated against speed). "
        "Elements rotorsim does not model are refused by name. See docs/ross-import.md.",
        epilog=EPILOG,
    )
    s.add_argument("rotor", metavar="ROTOR.toml", help="a rotor file written by ROSS's Rotor.save")
    s.add_argument("-o", "--out", required=True, metavar="SCENARIO.toml", help="the scenario to write")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    _force(s)
    s.set_defaults(func=cmd_import_ross)
    from .standalone.cli import add_standalone_options

    s = add_fmu_command(sub)
    add_standalone_options(s)  # rotorsim fmu ... --standalone
    if not any("--force" in a.option_strings for a in s._actions):
        _force(s)
    # -- design studies: sweep, sweep-plot (handlers in rotorsim/sweep/cli.py) --
    from .sweep.cli import add_sweep_commands

    add_sweep_commands(sub)
    return p


def _inputs(args) -> list[str]:
    """The files a command reads: no output may be one of them (compared by inode)."""
    names = ("scenario", "log", "rotor")
    return [p for p in (getattr(args, name, None) for name in names) if isinstance(p, str)]


def _interrupted(exc: BaseException, written: list[str] | None = None) -> str:
    """One line on what an interrupted command leaves: the outputs it completed (``written``,
    default the current policy's), and the notes that the outputs in progress added to the
    exception (the log closed, an export discarded)."""
    from .safeio import outcomes

    said = []
    for text in [*(outcomes() if written is None else written), *getattr(exc, "__notes__", ())]:
        if text and "\n" not in text and text not in said:
            said.append(text)
    return "rotorsim: interrupted; " + ("; ".join(said) if said else "no output was written")


def main(argv=None) -> int:
    import signal

    from .model import ModelError
    from .safeio import output_policy
    from .scenario import ScenarioError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except (AttributeError, ValueError):  # no SIGTERM, or not the main thread
        previous = None
    written: list[str] = []  # what the command completed, for a report made outside the policy
    try:
        with output_policy(force=getattr(args, "force", False), inputs=_inputs(args)) as written:
            try:
                args.func(args)
            except (KeyboardInterrupt, Terminated) as exc:
                print(_interrupted(exc), file=sys.stderr)  # inside the policy: it knows what was written
                return 130
        sys.stdout.flush()  # a closed pipe shows here, not at exit
    except BrokenPipeError:
        # `rotorsim ... | head`: the reader has gone; end quietly, as other command-line tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE
    except (ScenarioError, ModelError, CliError, ValueError, OSError) as exc:
        print(f"rotorsim: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Terminated) as exc:
        # Outside the command itself: entering or leaving the output policy, flushing stdout, or a
        # second interrupt while the first was reported. The same one line, from what was written.
        print(_interrupted(exc, written), file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return 0


if __name__ == "__main__":
    sys.exit(main())
