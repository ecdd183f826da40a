"""``rotorsim sweep`` and ``rotorsim sweep-plot``: argument parsing and printing only."""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

EPILOG = "Sweep file format: docs/sweep-format.md. Scenario keys as in docs/scenario-format.md (indices 1-based)."


def add_sweep_commands(sub) -> None:
    """Add ``sweep`` and ``sweep-plot`` to the ``rotorsim`` sub-command parser ``sub``."""
    s = sub.add_parser(
        "sweep",
        help="parameter sweep or Monte Carlo over scenario keys, on Dask (local cluster or --scheduler)",
        description="Run every case of a sweep file (grids and seeded random draws over the base scenario's keys, "
        "with the chosen analyses per case) as one Dask task each, on a local cluster sized to the machine or an "
        "existing one, writing one row per case to DIR/results.parquet as cases finish.",
        epilog=EPILOG,
    )
    s.add_argument("sweep", metavar="SWEEP", help="sweep file (TOML)")
    s.add_argument("--out", metavar="DIR", help="results folder (default ./SWEEP-NAME-results)")
    s.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler to use, e.g. tcp://head:8786 (default: a local cluster)"
    )
    s.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default one per core)")
    s.add_argument("--resume", action="store_true", help="continue the sweep in DIR: skip cases already in its table")
    s.add_argument("--rerun-failed", action="store_true", help="with --resume, run again cases whose status is not ok/unstable")
    s.add_argument("--time-limit", type=float, metavar="S", help="per-case time limit in s (default [run] time_limit_s)")
    s.add_argument("--case", type=int, metavar="I", help="print case I's scenario (TOML) and exit, to run it directly")
    s.add_argument("--list", action="store_true", help="list the cases and their values, and exit")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sweep)

    s = sub.add_parser(
        "sweep-plot",
        help="plot chosen outputs of a sweep against its varied parameters",
        description="Scatter plots of result columns (--y) against varied keys (--x) from a sweep's results "
        "(a results folder, also of a sweep still running, or a results.parquet file).",
        epilog=EPILOG,
    )
    s.add_argument("results", metavar="RESULTS", help="results folder or results.parquet")
    s.add_argument("--x", action="append", metavar="KEY", help="varied key on the x axis (repeatable; default every varied key)")
    s.add_argument("--y", action="append", metavar="COLUMN", help="result column (repeatable; default the 1x run-up peaks)")
    s.add_argument("--color", metavar="KEY", help="colour the points by this column")
    s.add_argument("-o", "--output", metavar="FILE.png", help="figure (default RESULTS/sweep.png)")
    s.set_defaults(func=cmd_sweep_plot)


class _Bar:
    def __init__(self, enabled: bool):
        self.enabled, self.shown, self.start = enabled, False, time.perf_counter()

    def __call__(self, p) -> None:
        if not self.enabled:
            return
        todo = p.total - p.skipped
        frac = p.done / todo if todo else 1.0
        rate = p.done / p.elapsed_s if p.elapsed_s > 0 else 0.0
        eta = (todo - p.done) / rate if rate > 0 else math.inf
        bad = sum(v for k, v in p.counts.items() if k not in ("ok", "unstable"))
        line = f"\r[{'#' * int(30 * frac):<30}] {p.done}/{todo} cases, {bad} not ok, {rate:.2f}/s, ETA {eta:.0f} s"
        sys.stderr.write(line)
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")


def _fmt(v) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def cmd_sweep(args) -> None:
    import signal

    from .spec import load_sweep

    sweep = load_sweep(args.sweep)
    if args.case is not None:
        try:
            sys.stdout.write(sweep.case(args.case).text)
        except IndexError as exc:
            raise ValueError(f"{args.sweep}: --case: {exc}") from None
        return
    if args.list:
        rows = []
        for i in range(len(sweep)):
            values, _ = sweep.case_values(i)
            rows.append({"case": i, **values})
        if args.json:
            print(json.dumps({"cases": rows}))
        else:
            print(f"{sweep.title}: {len(sweep)} cases")
            for r in rows:
                print(f"{r['case']:>6}  " + ", ".join(f"{k} = {_fmt(v)}" for k, v in r.items() if k != "case"))
        return
    if args.rerun_failed and not args.resume:
        raise ValueError("--rerun-failed applies with --resume only")
    try:
        import distributed  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError:
        raise ValueError('rotorsim sweep needs Dask and pyarrow: pip install "rotorsim[sweep]"') from None
    from .runner import SweepInterrupted, run_sweep, summarize
    from .store import read_results

    out = Path(args.out or f"{Path(args.sweep).stem}-results")

    def on_term(signum, frame):
        raise KeyboardInterrupt

    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, on_term)
    bar = _Bar(enabled=not args.quiet and (sys.stderr.isatty() or os.environ.get("ROTORSIM_PROGRESS") == "1"))
    first = {"shown": False}

    def progress(p):
        if not first["shown"] and p.dashboard and bar.enabled:
            sys.stderr.write(f"dashboard: {p.dashboard}\n")
        first["shown"] = True
        bar(p)

    try:
        run = run_sweep(
            sweep,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            rerun_failed=args.rerun_failed,
            time_limit_s=args.time_limit,
            progress=progress,
        )
    except SweepInterrupted as stop:
        bar.close()
        r = stop.run
        print(
            f"rotorsim: sweep interrupted: {r.ran} cases finished in this run are in {r.table}; "
            f"continue with: rotorsim sweep {args.sweep} --out {out} --resume",
            file=sys.stderr,
        )
        raise SystemExit(130) from None
    bar.close()
    table = read_results(run.table) if run.table else None
    info = summarize(sweep, table) if table is not None else {"cases": 0, "counts": {}}
    payload = {
        "title": sweep.title,
        "cases": run.total,
        "ran": run.ran,
        "skipped": run.skipped,
        "workers": run.workers,
        "wall_s": round(run.wall_s, 3),
        "table": str(run.table) if run.table else None,
        **{k: v for k, v in info.items() if k != "cases"},
    }
    if args.json:
        print(json.dumps(payload))
    else:
        rate = f", {run.ran / run.wall_s:.3g} cases/s" if run.ran and run.wall_s > 0 else ""
        rows = [
            f"{sweep.title}: {run.total} cases, {run.ran} run now on {run.workers} worker{'s' if run.workers != 1 else ''} "
            f"in {run.wall_s:.1f} s{rate}" + (f", {run.skipped} already done" if run.skipped else ""),
            "  status: " + ", ".join(f"{k} {v}" for k, v in sorted(info["counts"].items())),
        ]
        if "worst" in info:
            w = info["worst"]
            vals = ", ".join(f"{k} = {_fmt(v)}" for k, v in w["values"].items())
            rows.append(f"  worst ({w['is']} {w['column']}): {_fmt(w['value'])} in case {w['case']} ({vals})")
        if "unstable_cases" in info:
            n, m = info["unstable_cases"], info["stability_cases"]
            rows.append(f"  unstable within the stability speed range: {n} of {m} cases ({100 * n / m if m else 0:.1f} %)")
        for p in info["first_problems"]:
            rows.append(f"  case {p['case']} {p['status']}: {p['error']}")
        rows.append(f"  table: {run.table}")
        print("\n".join(rows))
    if any(k not in ("ok", "unstable") for k in info["counts"]):
        raise SystemExit(1)


def cmd_sweep_plot(args) -> None:
    from .. import plot
    from .store import read_results

    table = read_results(args.results)
    names = table.column_names
    keys = names[names.index("hash") + 1 : names.index("status")]
    xs = args.x or keys
    ys = (
        args.y
        or [c for c in names if c.startswith("runup_") and c.endswith("_1x_peak_m")]
        or [c for c in names if c.endswith("_peak_m")][:4]
    )
    for c in [*xs, *ys, *([args.color] if args.color else [])]:
        if c not in names:
            raise ValueError(f"{args.results}: no column {c!r}; columns: {', '.join(names)}")
    if not ys:
        raise ValueError(f"{args.results}: no result column to plot; give --y COLUMN")
    default = Path(args.results) / "sweep.png" if Path(args.results).is_dir() else Path(args.results).with_suffix(".png")
    title = None
    folder = Path(args.results) if Path(args.results).is_dir() else Path(args.results).parent
    if (folder / "sweep.toml").exists():  # the copy the sweep keeps of its file
        import tomllib

        try:
            title = tomllib.loads((folder / "sweep.toml").read_text(encoding="utf-8")).get("title")
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            title = None
    fig = plot.sweep(table, xs, ys, color=args.color, title=title if isinstance(title, str) else None)
    from ..safeio import save_figure

    path = save_figure(fig, args.output or default)
    print(f"plot: {path}")
