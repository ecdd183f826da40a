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

EPILOG = "Speeds on the command line are in rpm. Scenario format: docs/scenario-format.md."


class CliError(Exception):
    """A usage problem: printed as one line, exit status 2."""


def _speeds(text: str) -> np.ndarray:
    try:
        start, stop, count = text.split(":")
        start, stop, count = float(start), float(stop), int(count)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:STOP:COUNT in rpm, e.g. 0:20000:101, got {text!r}") from None
    if count < 1 or start < 0 or stop < start or not math.isfinite(stop):
        raise argparse.ArgumentTypeError(f"need 0 <= START <= STOP and COUNT >= 1, got {text!r}")
    return np.linspace(start, stop, count)


def _load(path):
    from .assembly import assemble
    from .scenario import load

    scenario = load(path)
    return scenario, assemble(scenario.rotor)


def _emit(args, payload: dict, table: str) -> None:
    if args.json:
        print(json.dumps(payload))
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

    scenario, system = _load(args.scenario)
    speed = args.speed / RPM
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
        if args.frame == "rotating":
            w, ld, share = modes.whirl_speeds * RPM, modes.log_decrements, modes.forward_relative
        else:
            st = modes.stationary()
            w, ld, share = st.whirl_speeds * RPM, st.log_decrements, st.forward.astype(float)
    else:
        found = whirl_modes(system, speed)
        method, convergence = found.method, found.convergence
        if args.frame == "rotating":
            order = np.argsort(found.rotating_rad_s, kind="stable")
            w, share = found.rotating_rad_s[order] * RPM, found.forward_relative_share[order]
            ld = found.log_decrements("rotating")[order]
        else:
            w, ld, share = np.abs(found.stationary_rad_s) * RPM, found.log_decrements("stationary"), found.forward_share
    label = "relative to R" if args.frame == "rotating" else "stationary"
    n = min(args.count, len(w)) if args.count else len(w)
    if args.plot:
        if kind != ROTATING_LTI:
            raise CliError("--plot draws rotating-frame mode shapes: it needs isotropic bearings")
        from . import plot

        plot.mode_shapes(
            system, modes, args.plot, count=min(4, len(modes.whirl_speeds)), title=f"Mode shapes at {args.speed:g} rpm"
        )
    rows = [f"{'mode':>4}  {'whirl speed (rpm)':>18}  {'log decrement':>14}  direction ({label})"]
    for i in range(n):
        rows.append(f"{i + 1:>4}  {w[i]:>18.2f}  {ld[i]:>14.4e}  {_direction(share[i])}")
    head = f"{scenario.title}: whirl speeds at {args.speed:g} rpm, {args.frame} frame, {method}" + (
        f", reduced model r = {args.modes}" if args.modes else ""
    )
    if convergence is not None:
        head += f", convergence {convergence:.1e}"
    _emit(
        args,
        {
            "speed_rpm": args.speed,
            "frame": args.frame,
            "method": method,
            "convergence": convergence,
            "modes_per_plane": args.modes or None,
            "whirl_speeds_rpm": [float(x) for x in w[:n]],
            "log_decrements": [float(x) for x in ld[:n]],
            "directions": ["forward" if f >= 0.5 else "backward" for f in share[:n]],
            "forward_share": [float(x) for x in share[:n]],
        },
        head + "\n" + "\n".join(rows),
    )


def cmd_critical(args) -> None:
    from .analysis.critical import critical_speed_table

    scenario, system = _load(args.scenario)
    table = critical_speed_table(system, count=args.count or None, definition=args.definition)

    def records(items):
        return [
            {
                "speed_rpm": float(c.speed * RPM),
                "multiplicity": c.multiplicity,
                "whirl": c.whirl,
                "plane": c.plane,
                "order": c.order,
                "log_decrement": c.log_decrement,
            }
            for c in items
        ]

    rows = [f"{'':>4}  {'speed (rpm)':>12}  {'mult.':>5}  {'whirl':<22}  {'plane':<10}  log dec"]
    for i, c in enumerate(table.speeds, start=1):
        ld = f"{c.log_decrement:.4e}" if c.log_decrement is not None else ""
        rows.append(f"{i:>4}  {c.speed * RPM:>12.2f}  {c.multiplicity:>5}  {c.whirl or '':<22}  {c.plane or '':<10}  {ld}")
    if not table.speeds:
        rows.append("  (none)")
    for name, items in table.also.items():
        rows.append(f"also, {name}: " + (", ".join(f"{c.speed * RPM:.2f}" for c in items) or "none"))
    rows += [f"note: {note}" for note in table.notes]
    head = f"{scenario.title}: critical speeds, {table.definition}; {table.method}"
    if table.convergence is not None:
        head += f", {table.harmonics} harmonic pairs, convergence {table.convergence:.1e}"
    _emit(
        args,
        {
            "definition": table.definition,
            "method": table.method,
            "critical_speeds_rpm": [float(c.speed * RPM) for c in table.speeds],
            "critical_speeds": records(table.speeds),
            "also": {name: records(items) for name, items in table.also.items()},
            "complex_roots_rpm": [[float(z.real * RPM), float(z.imag * RPM)] for z in table.complex_roots_rad_s],
            "harmonics": table.harmonics,
            "convergence": table.convergence,
            "notes": table.notes,
        },
        head + "\n" + "\n".join(rows),
    )


def cmd_campbell(args) -> None:
    from .analysis.critical import critical_speeds
    from .analysis.modal import campbell

    scenario, system = _load(args.scenario)
    data = campbell(system, args.speeds / RPM, n_modes=args.count)
    stat = data["stationary_rad_s"] * RPM
    if args.plot:
        from . import plot

        plot.campbell(data, args.plot, critical_speeds(system) * RPM, title=f"Campbell diagram: {scenario.title}")
    payload = {
        "speed_rpm": [float(s) for s in args.speeds],
        "method": data["method"],
        "convergence": data["convergence"],
        "tracking": data["tracking"],
        "whirl_speeds_rpm": np.abs(stat).tolist(),
        "forward": (stat >= 0).tolist(),
        "rotating_whirl_speeds_rpm": (data["rotating_rad_s"] * RPM).tolist(),
        "log_decrements": data["log_decrements"].tolist(),
        "log_decrement_frame": data["log_decrement_frame"],
    }
    if "growth_rate_per_s" in data:
        payload["growth_rate_per_s"] = data["growth_rate_per_s"].tolist()
        payload["share"] = data["share"].tolist()
    rows = [f"{data['method']}; speed (rpm) | stationary whirl speeds (rpm), b = backward"]
    for s, row in zip(args.speeds, stat):
        rows.append(f"{s:>10.1f} | " + " ".join(f"{abs(w):9.1f}{'b' if w < 0 else ' '}" for w in row))
    if args.plot:
        rows.append(f"plot: {args.plot}")
    _emit(args, payload, "\n".join(rows))


def cmd_stability(args) -> None:
    from .analysis.stability import stability_map

    scenario, system = _load(args.scenario)
    data = stability_map(system, args.speeds / RPM)
    regions = [[a * RPM, b * RPM] for a, b in data["regions_rad_s"]]
    if args.plot:
        from . import plot

        plot.stability(data, args.plot, title=f"Stability: {scenario.title}")
    payload = {
        "speed_rpm": [float(s) for s in args.speeds],
        "method": data["method"],
        "convergence": data["convergence"],
        "growth_rate_per_s": data["growth_rate_per_s"].tolist(),
        "min_log_decrement": [float(x) if np.isfinite(x) else None for x in data["min_log_decrement"]],
        "log_decrement_frame": data["log_decrement_frame"],
        "unstable_regions_rpm": regions,
    }
    rows = [data["method"] + (f", growth rates to {data['convergence']:.1e} 1/s" if data["convergence"] is not None else "")]
    rows.append(f"{'speed (rpm)':>12}  {'max Re λ (1/s)':>15}  {'min log dec':>12}")
    for s, g, d in zip(args.speeds, data["growth_rate_per_s"], data["min_log_decrement"]):
        rows.append(f"{s:>12.1f}  {g:>15.4g}  {d:>12.4g}{'  UNSTABLE' if g > 0 else ''}")
    rows.append("unstable: " + (", ".join(f"{a:.1f} - {b:.1f} rpm" for a, b in regions) if regions else "none in this range"))
    _emit(args, payload, "\n".join(rows))


def cmd_response(args) -> None:
    from .analysis.critical import critical_speeds
    from .analysis.forced import response_sweep

    scenario, system = _load(args.scenario)
    nodes = args.nodes or None
    resp = response_sweep(system, args.speeds / RPM, nodes=nodes, gravity=scenario.gravity)
    if args.plot:
        from . import plot

        plot.response(resp, args.plot, critical_rpm=critical_speeds(system) * RPM, title=f"Response: {scenario.title}")

    def orders(store):
        return {str(k): {"amplitude_m": np.abs(a).tolist(), "phase_rad": np.angle(a).tolist()} for k, a in sorted(store.items())}

    payload = {
        "speed_rpm": [float(s) for s in args.speeds],
        "nodes": list(resp.nodes),
        "method": resp.method,
        "convergence": resp.convergence,
        "harmonics": resp.harmonics,
        "unbalance_amplitude_m": resp.unbalance.tolist(),
        "unbalance_phase_rad": resp.unbalance_phase.tolist(),
        "gravity_2x_amplitude_m": resp.gravity_2x.tolist(),
        "gravity_static_y_m": resp.gravity_static_y.tolist(),
        "gravity_static_z_m": resp.gravity_static_z.tolist(),
        "gravity_rotating_y_amplitude_m": resp.gravity_rotating_y.tolist(),
        "gravity_rotating_z_amplitude_m": resp.gravity_rotating_z.tolist(),
        "unbalance_orders": orders(resp.unbalance_orders),
        "gravity_orders": orders(resp.gravity_orders),
    }
    rows = [
        resp.method
        + (f", convergence {resp.convergence:.1e} ({resp.harmonics} harmonics)" if resp.convergence is not None else "")
    ]
    rows.append(f"{'speed (rpm)':>11}  " + "  ".join(f"{'node ' + str(k) + ' 1x / 2x (m)':>24}" for k in resp.nodes))
    for i, s in enumerate(args.speeds):
        rows.append(
            f"{s:>11.1f}  "
            + "  ".join(f"{resp.unbalance[i, j]:>11.4e} {resp.gravity_2x[i, j]:>11.4e}" for j in range(len(resp.nodes)))
        )
    _emit(args, payload, "\n".join(rows))


class _ProgressBar:
    """A one-line progress bar on stderr, shown for runs longer than a second."""

    def __init__(self, enabled: bool):
        self.enabled, self.start, self.shown = enabled, time.perf_counter(), False

    def __call__(self, p) -> None:
        if not self.enabled or time.perf_counter() - self.start < 1.0:
            return
        frac = min(1.0, p.t / p.t_end)
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {p.t:.3f} s  {p.speed * RPM:8.0f} rpm")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


class Terminated(BaseException):
    """SIGTERM during a run: unwinds like Ctrl-C so that logs are closed properly."""


def _on_sigterm(signum, frame):
    raise Terminated()


def cmd_simulate(args) -> None:
    import signal

    from .runs import run_scenario, run_summary

    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, _on_sigterm)

    scenario, system = _load(args.scenario)
    bar = _ProgressBar(enabled=not args.quiet and (sys.stderr.isatty() or os.environ.get("ROTORSIM_PROGRESS") == "1"))
    try:
        result = run_scenario(scenario, modes=args.modes, out=args.out, progress=bar, system=system)
    finally:
        bar.close()
    summary = run_summary(result)
    if args.out:
        summary["log"] = args.out
    if args.plot:
        from . import plot
        from .analysis.critical import critical_speeds

        crit = critical_speeds(system) * RPM if system.is_isotropic else None
        plot.runup(result, args.plot, critical_rpm=crit, title=scenario.title)
        summary["plot"] = args.plot
    rows = [f"{scenario.title}: {result.status}, {result.samples} samples to t = {summary['t_end_s']:.4g} s"]
    if result.message:
        rows.append(result.message)
    rows.append(f"{'node':>5}  {'peak radius (m)':>16}  {'at t (s)':>9}  {'speed (rpm)':>11}")
    for p in summary["peaks"]:
        rows.append(f"{p['node']:>5}  {p['amplitude_m']:>16.6e}  {p['t_s']:>9.4f}  {p['speed_rpm']:>11.1f}")
    for key in ("log", "plot"):
        if key in summary:
            rows.append(f"{key}: {summary[key]}")
    _emit(args, summary, "\n".join(rows))
    if result.status == "failed":
        raise SystemExit(1)


def cmd_replay(args) -> None:
    from .mcaplog import export_csv, read_run, summarize

    run = read_run(args.log)
    info = summarize(run)
    res = run.result
    out = dict(info)
    if run.summary is not None:
        out["peaks"] = run.summary.get("peaks")
    if args.csv:
        export_csv(run, args.csv)
        out["csv"] = args.csv
    if args.plot and res.samples:
        from . import plot

        base = args.plot[:-4] if args.plot.endswith(".png") else args.plot
        speed_rpm = res.speed * RPM
        if res.samples > 1 and np.ptp(speed_rpm) > 1.0:
            plot.runup(res, args.plot, title=f"Replay: {run.scenario_name}")
        else:
            plot.traces(res, args.plot, title=f"Replay: {run.scenario_name}")
        plot.orbit(res, base + "-orbit.png", node=res.nodes[len(res.nodes) // 2], title=f"Orbit: {run.scenario_name}")
        out["plots"] = [args.plot, base + "-orbit.png"]
    rows = [
        f"{args.log}: {run.scenario_name}",
        f"  status:  {info['status']}{'' if run.complete else '  (the run did not finish or the file is damaged)'}",
        f"  samples: {info['samples']}, t = {info['t_start']} .. {info['t_end']} s",
    ]
    rows += [f"  problem: {p}" for p in run.problems]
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
    from .analysis.modal import campbell
    from .assembly import assemble
    from .runs import run_scenario
    from .scenario import load, run_settings

    t_start = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scen_path = out / "demo.toml"
    scen_path.write_text(files("rotorsim.data").joinpath("demo.toml").read_text(encoding="utf-8"), encoding="utf-8")
    scenario = load(scen_path)
    rs = run_settings(scenario)
    system = assemble(scenario.rotor)
    crit = critical_speeds(system) * RPM
    log = out / "demo-runup.mcap"
    bar = _ProgressBar(enabled=not args.quiet and sys.stderr.isatty())
    try:
        result = run_scenario(scenario, out=log, progress=bar, system=system)
    finally:
        bar.close()
    files_out = {"scenario": str(scen_path), "log": str(log)}
    files_out["runup_plot"] = plot.runup(result, out / "runup.png", critical_rpm=crit, title="Run-up 0-8000 rpm, 1× amplitude")
    camp = campbell(system, np.linspace(0, 10000, 51) / RPM, n_modes=8)
    files_out["campbell_plot"] = plot.campbell(
        camp, out / "campbell.png", crit, title="Campbell diagram, general rotor (Table 3)"
    )
    fmu_note = ""
    try:
        from .fmubuild import build_fmu

        files_out["fmu"] = str(build_fmu(scen_path, out / "Rotor.fmu"))
    except Exception as exc:  # the FMU is optional for the demo; say why it is missing
        fmu_note = f"FMU not built: {exc}"
    files_out = {k: str(v) for k, v in files_out.items()}
    summary = {
        "status": result.status,
        "samples": result.samples,
        "critical_speeds_rpm": [float(c) for c in crit[:8]],
        "peaks": result.peaks(),
        "files": files_out,
        "wall_s": round(time.perf_counter() - t_start, 2),
    }
    if fmu_note:
        summary["fmu_note"] = fmu_note
    rows = [
        "rotorsim demo: the Jei & Lee general rotor (Table 3), run up 0 -> 8000 rpm in 1 s with unbalance and gravity",
        "  major critical speeds (rpm): " + ", ".join(f"{c:.0f}" for c in crit[:6]),
        f"  run: {result.status}, {result.samples} samples, {rs.modes} modes per plane",
    ]
    for p in result.peaks():
        rows.append(f"  node {p['node']}: peak radius {p['amplitude_m'] * 1e6:7.1f} um at {p['speed_rpm']:6.0f} rpm")
    rows.append("  files:")
    rows += [f"    {k:14s} {v}" for k, v in files_out.items()]
    if fmu_note:
        rows.append("  " + fmu_note)
    rows.append(f"  done in {summary['wall_s']} s. Next: rotorsim replay {log} --plot replay.png")
    _emit(args, summary, "\n".join(rows))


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

    def add(name, func, help_, speeds=False, plot=False):
        s = sub.add_parser(name, help=help_, description=help_, epilog=EPILOG)
        s.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML)")
        if speeds:
            s.add_argument("--speeds", type=_speeds, required=True, metavar="START:STOP:COUNT", help="spin speeds in rpm")
        if plot:
            s.add_argument("--plot", metavar="FILE.png", help="write a PNG figure")
        s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        s.set_defaults(func=func)
        return s

    s = add("whirl", cmd_whirl, "damped whirl speeds and log decrements at one spin speed (Eqs. 26-29)", plot=True)
    s.add_argument("--speed", type=float, required=True, metavar="RPM", help="spin speed (rpm)")
    s.add_argument("--frame", choices=("rotating", "stationary"), default="rotating", help="reference frame (default rotating)")
    s.add_argument("--modes", type=int, default=0, metavar="R", help="modal transform with R modes per plane (Sec. 4); 0 = full")
    s.add_argument("--count", type=int, default=0, metavar="N", help="print only the lowest N modes")
    s = add(
        "critical",
        cmd_critical,
        "critical speeds, each once with its multiplicity (Eq. 41 or, for real bearings, its counterparts)",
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
        "campbell", cmd_campbell, "Campbell diagram: tracked stationary-frame whirl speeds vs spin speed", speeds=True, plot=True
    )
    s.add_argument("--count", type=int, default=8, metavar="N", help="number of modes tracked (default 8)")
    add("stability", cmd_stability, "growth rates, log decrements and instability regions vs speed", speeds=True, plot=True)
    s = add("response", cmd_response, "unbalance (Eq. 36) and gravity (Eq. 39) steady response vs speed", speeds=True, plot=True)
    s.add_argument("--nodes", type=int, nargs="+", metavar="NODE", help="1-based nodes to report (default all)")
    s = add("simulate", cmd_simulate, "time-domain run of the scenario's [simulation] table", plot=True)
    s.add_argument("--out", metavar="RUN.mcap", help="record the run to an MCAP log as it goes")
    s.add_argument("--modes", type=int, default=None, metavar="R", help="override simulation.modes (0 = full model)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s = sub.add_parser(
        "demo",
        help="the main job on an embedded default: run-up with MCAP log, run-up and Campbell plots, FMU",
        description="Run the general rotor of the paper (Table 3) up through its first critical speeds with "
        "gravity and unbalance, log it to MCAP, draw the run-up and the Campbell diagram, build the FMU, "
        "and print where everything is.",
        epilog=EPILOG,
    )
    s.add_argument("--out", default="rotorsim-demo", metavar="DIR", help="output folder (default ./rotorsim-demo)")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_demo)
    s = sub.add_parser(
        "replay",
        help="summarise, export and plot a recorded MCAP run (also one cut short)",
        description="Read an MCAP log written by 'rotorsim simulate --out' (also one that was cut short or "
        "damaged: it is read up to the last intact chunk and what was lost is reported).",
        epilog=EPILOG,
    )
    s.add_argument("log", metavar="RUN.mcap", help="MCAP log")
    s.add_argument("--csv", metavar="OUT.csv", help="export every sample to CSV")
    s.add_argument("--plot", metavar="OUT.png", help="amplitude vs speed (run-ups) or time traces, plus an orbit")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.set_defaults(func=cmd_replay)
    add_fmu_command(sub)
    return p


def main(argv=None) -> int:
    from .model import ModelError
    from .scenario import ScenarioError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        args.func(args)
    except (ScenarioError, ModelError, CliError, ValueError, OSError) as exc:
        print(f"rotorsim: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, Terminated):
        print("rotorsim: interrupted; any log written so far was closed and stays readable", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
