"""The sweep driver: one Dask task per case, rows to the table as they finish.

On a local ``dask.distributed`` cluster sized to the machine (one single-threaded worker
process per core: a case is CPU-bound Python and NumPy on small matrices) or on an
existing cluster by its scheduler address.  The base model is one task of its own
(:func:`rotorsim.sweep.case.prepare`): every case task depends on it, so each worker gets
it once and keeps it, and the scheduler can rebuild it if the workers holding it die.  Case
tasks carry only their number.  At most a window of cases is in flight (a few per worker
thread), so that a sweep of 100,000 cases does not put 100,000 tasks on the scheduler at
once and an interrupted sweep has little to cancel.

Faults: a worker that dies takes its running case with it; the scheduler runs that case
again on another worker (``distributed.scheduler.allowed-failures`` times, 3 by default,
after which the case's row records the KilledWorker error).  A case is written to the
table once, when its task's result arrives, so a re-run case has one row.
"""

from __future__ import annotations

import logging
import math
import os
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .case import prepare, run_case
from .spec import Sweep, SweepError
from .store import ResultStore


@dataclass
class Progress:
    """Where a sweep is: passed to the ``progress`` callback after each finished case."""

    total: int
    done: int  # cases finished in this run
    skipped: int  # cases already in the table (--resume)
    counts: dict = field(default_factory=dict)  # status -> cases finished in this run
    elapsed_s: float = 0.0  # since the first case was submitted
    dashboard: str | None = None


@dataclass
class SweepRun:
    """What :func:`run_sweep` did."""

    total: int
    ran: int
    skipped: int
    workers: int
    wall_s: float
    table: Path | None
    interrupted: bool = False


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM turned into it) during a sweep, after the table was written."""

    def __init__(self, run: SweepRun):
        super().__init__("sweep interrupted")
        self.run = run


def _have_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def local_cluster(workers: int | None = None):
    """A ``LocalCluster`` of ``workers`` single-threaded worker processes (default: one per core)."""
    from distributed import LocalCluster

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    # A free port for the scheduler's HTTP server (8787 may be another cluster's); the dashboard needs bokeh.
    dashboard = (
        {"dashboard_address": ":0"} if _have_bokeh() else {"dashboard_address": ":0", "scheduler_kwargs": {"dashboard": False}}
    )
    return LocalCluster(n_workers=workers or cores, threads_per_worker=1, processes=True, silence_logs=logging.ERROR, **dashboard)


def _failed_row(sweep: Sweep, index: int, exc: BaseException) -> dict:
    """The row of a case whose task did not return (its worker died too often, or it was lost)."""
    case = sweep.case(index)
    text = " ".join(str(exc).split())
    return {
        "case": index,
        "hash": case.hash,
        **case.values,
        "status": "error",
        "error": f"{type(exc).__name__}: {text}" if text else type(exc).__name__,
    }


def run_sweep(
    sweep: Sweep,
    out_dir: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    resume: bool = False,
    rerun_failed: bool = False,
    time_limit_s: float | None = None,
    progress: Callable[[Progress], None] | None = None,
    on_row: Callable[[dict], None] | None = None,
) -> SweepRun:
    """Run every case of ``sweep`` not yet in ``out_dir``'s table, on Dask; write the table.

    Parameters
    ----------
    sweep : Sweep
    out_dir : path
        Results folder: ``results.parquet``, ``parts/``, ``sweep.toml`` and ``base.toml``
        (copies of the inputs), ``logs/`` (per-case MCAP logs if kept).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); default a local cluster.
    workers : int, optional
        Worker processes of the local cluster (default one per core).
    client : distributed.Client, optional
        An existing client to use (it is left open).
    resume : bool
        Continue a sweep in ``out_dir``: cases whose content hash is in the table are skipped.
        Without it a folder that holds results is refused.
    rerun_failed : bool
        With ``resume``, run again the cases whose status is not ``ok`` or ``unstable``.
    time_limit_s : float, optional
        Per-case limit (default the sweep file's ``[run] time_limit_s``; none if neither).
    progress, on_row : callable, optional
        Called after each finished case with a :class:`Progress`, and with the case's row.

    Raises
    ------
    SweepError
        ``out_dir`` holds results and ``resume`` is not set.
    SweepInterrupted
        On Ctrl-C, after writing every finished case and the table and closing the cluster.
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    store = ResultStore(out, sweep.keys)
    if store.has_results() and not resume:
        raise SweepError(
            str(out), "", "holds the results of a sweep already; use --resume to continue it, or another --out folder"
        )
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.toml").write_text(sweep.text, encoding="utf-8")
    (out / "base.toml").write_text(sweep.base_text, encoding="utf-8")
    limit = time_limit_s if time_limit_s is not None else sweep.time_limit_s

    hashes = None
    todo = list(range(len(sweep)))
    skipped = 0
    if resume and store.has_results():
        hashes = [sweep.case(i).hash for i in todo]
        done = store.read_rows()
        if rerun_failed:
            done = {h: r for h, r in done.items() if r.get("status") in ("ok", "unstable")}
        todo = [i for i in todo if hashes[i] not in done]
        skipped = len(sweep) - len(todo)

    own_cluster = own_client = None
    interrupted = False
    n_workers = 0
    ran = 0
    try:
        if todo:
            from distributed import Client, as_completed

            if client is None:
                if scheduler:
                    own_client = client = Client(scheduler, timeout=30)
                else:
                    own_cluster = local_cluster(workers)
                    own_client = client = Client(own_cluster)
            threads = sum(client.nthreads().values()) or 1
            n_workers = len(client.nthreads())
            dashboard = client.dashboard_link if _have_bokeh() else None
            tag = uuid.uuid4().hex[:8]
            base = client.submit(prepare, sweep, key=f"rotorsim-base-{tag}", pure=False)
            try:  # a cluster whose workers cannot run rotorsim fails here once, not in every case's row
                base.result()
            except Exception as exc:
                where = scheduler or "the local cluster"
                raise SweepError(
                    where,
                    "",
                    f"the workers cannot prepare the base model ({type(exc).__name__}: {exc}); "
                    'they need rotorsim with its sweep extra: pip install "rotorsim[sweep]"',
                ) from None
            t_cases = time.perf_counter()  # rates and ETAs from here, not from the cluster's start
            window = max(16, 4 * threads)
            queue = iter(todo)
            in_flight: dict = {}
            ac = as_completed()

            def submit_next() -> bool:
                i = next(queue, None)
                if i is None:
                    return False
                fut = client.submit(run_case, base, i, str(out.resolve()), limit, key=f"rotorsim-case-{i}-{tag}", pure=False)
                in_flight[fut.key] = (fut, i)
                ac.add(fut)
                return True

            for _ in range(window):
                if not submit_next():
                    break
            counts: dict[str, int] = {}
            last_size = time.monotonic()
            for fut in ac:
                _, i = in_flight.pop(fut.key)
                try:
                    row = fut.result()
                except Exception as exc:  # KilledWorker after allowed-failures, a lost task
                    row = _failed_row(sweep, i, exc)
                fut.release()
                store.add(row)
                ran += 1
                counts[row["status"]] = counts.get(row["status"], 0) + 1
                if on_row is not None:
                    on_row(row)
                if progress is not None:
                    progress(Progress(len(sweep), ran, skipped, dict(counts), time.perf_counter() - t_cases, dashboard))
                if time.monotonic() - last_size > 5.0:  # the cluster may have grown or shrunk
                    last_size = time.monotonic()
                    window = max(16, 4 * (sum(client.nthreads().values()) or 1))
                    n_workers = max(n_workers, len(client.nthreads()))
                while len(in_flight) < window and submit_next():
                    pass
            base.release()
    except KeyboardInterrupt:
        interrupted = True
    finally:
        store.flush()
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
        if hashes is None and resume:
            hashes = [sweep.case(i).hash for i in range(len(sweep))]
        table = store.consolidate(hashes)
        run = SweepRun(len(sweep), ran, skipped, n_workers, time.perf_counter() - t0, table, interrupted=interrupted)
        if interrupted:
            raise SweepInterrupted(run) from None
    return run


def run_serial(sweep: Sweep, out_dir: str | os.PathLike | None = None, time_limit_s: float | None = None) -> list[dict]:
    """Every case in a plain loop in this process, without Dask: the rows, in case order."""
    base = prepare(sweep)
    return [run_case(base, i, None if out_dir is None else str(out_dir), time_limit_s) for i in range(len(sweep))]


def summarize(sweep: Sweep, table) -> dict:
    """Counts by status, the worst case of the report column, the share of unstable cases."""
    rows = table.to_pylist()
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    out: dict = {"cases": len(rows), "counts": counts}
    column = sweep.worst
    names = table.column_names
    if column is None:
        column = next((c for c in names if c.startswith("runup_") and c.endswith("_1x_peak_m")), None) or next(
            (c for c in names if c.endswith("_peak_m")), None
        )
    if column is not None:
        if column not in names:
            raise SweepError(
                sweep.path, "report.worst", f"{column!r} is not a column of the results; columns: {', '.join(names)}"
            )
        vals = [(r[column], r) for r in rows if isinstance(r.get(column), (int, float)) and math.isfinite(r[column])]
        if vals:
            pick = max if sweep.worst_is == "max" else min
            value, r = pick(vals, key=lambda vr: vr[0])
            out["worst"] = {"column": column, "is": sweep.worst_is, "value": value, "case": r["case"],
                            "values": {k: r[k] for k in sweep.keys}}  # fmt: skip
    if "stability_bands" in names:
        judged = [r for r in rows if r.get("stability_bands") is not None]
        out["unstable_cases"] = sum(1 for r in judged if r["stability_bands"] > 0)
        out["stability_cases"] = len(judged)
    errors = [r for r in rows if r["status"] not in ("ok",)]
    out["first_problems"] = [{"case": r["case"], "status": r["status"], "error": r["error"]} for r in errors[:5]]
    return out
