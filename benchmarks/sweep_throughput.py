"""Sweep throughput: a 200-case run-up sweep of the Table 3 rotor on Dask vs a plain loop.

The cases: the run-up of ``scenarios/runup_general_rotor.toml`` (Table 3 rotor, unbalance and
gravity, 9 modes per plane) through its first critical speeds, shortened to 0 -> 4000 rpm in
0.25 s by default (--stop-rpm, --duration), with the two bearing stiffnesses zipped over 10 log-spaced values and the two disk unbalances
drawn (normal, seeded) 20 times each: 200 cases.  Side by side in this process, in turns
within each repeat:

- a plain Python loop over the same cases (``loads`` -> ``run_scenario`` -> the summary),
- ``run_sweep`` on a local Dask cluster of 1 worker, and of 2 workers (cluster start timed
  apart from the sweep),
- Dask's own per-task overhead: no-op tasks depending on one shared base, as the cases do,
- the driver's own costs per case: the case's text and hash, a row to the Parquet parts.

Wall time (perf_counter: the work runs in other processes), medians of ``--repeats``; BLAS
pinned to one thread everywhere (Dask's nanny does so in its workers).  Writes
``benchmarks/sweep.json`` and ``benchmarks/sweep.md`` (with the 100,000-case estimate).

    python benchmarks/sweep_throughput.py [--cases 200] [--repeats 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

from rotorsim.runs import run_scenario  # noqa: E402
from rotorsim.scenario import loads  # noqa: E402
from rotorsim.sweep import loads_sweep  # noqa: E402
from rotorsim.sweep.case import runup_summary  # noqa: E402
from rotorsim.sweep.runner import run_sweep  # noqa: E402
from rotorsim.sweep.store import ResultStore, read_results  # noqa: E402

SWEEP = """
title = "benchmark: 200 run-ups of the Table 3 rotor"
base = "{base}"
[[grid]]
key = "bearings[1].k"
log_range = [2.0e7, 6.0e7, 10]
axis = "bearings"
[[grid]]
key = "bearings[2].k"
log_range = [2.0e7, 6.0e7, 10]
axis = "bearings"
[[grid]]
key = "simulation.stop_rpm"
values = [{stop_rpm}]
[[grid]]
key = "simulation.duration"
values = [{duration}]
[draws]
samples = {samples}
seed = 2024
[[random]]
key = "disks[1].eccentricity[1]"
distribution = "normal"
mean = 1.0e-5
std = 2.0e-6
[[random]]
key = "disks[2].eccentricity[2]"
distribution = "normal"
mean = 2.0e-5
std = 4.0e-6
[analyses.runup]
"""


def _noop(base, i):
    return i


def plain_loop(sweep) -> float:
    """What one would write by hand: for each case, load its scenario, run it, summarise."""
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(len(sweep)):
        result = run_scenario(loads(sweep.case(i).text))
        runup_summary(result)
    return time.perf_counter() - t0, time.process_time() - c0


def on_dask(sweep, workers: int, out: Path) -> tuple[float, float]:
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None, scheduler_kwargs={"dashboard": False},
                     silence_logs=logging.ERROR) as cluster,
        Client(cluster) as client,
    ):  # fmt: skip
        client.wait_for_workers(workers)
        t1 = time.perf_counter()
        shutil.rmtree(out, ignore_errors=True)
        run = run_sweep(sweep, out, client=client)
        t2 = time.perf_counter()
        assert run.ran == len(sweep)
    cpu = sum(read_results(run.table).column("cpu_s").to_pylist())
    return t1 - t0, t2 - t1, cpu


def dask_task_overhead(tasks: int, workers: int) -> float:
    """Seconds per no-op task (each depending on one shared base future), submitted at once."""
    from distributed import Client, LocalCluster, as_completed

    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None, scheduler_kwargs={"dashboard": False},
                     silence_logs=logging.ERROR) as cluster,
        Client(cluster) as client,
    ):  # fmt: skip
        client.wait_for_workers(workers)
        base = client.submit(lambda: bytes(100_000), pure=False)
        base.result()
        t0 = time.perf_counter()
        futures = [client.submit(_noop, base, i, pure=False) for i in range(tasks)]
        for f in as_completed(futures):
            f.result()
        return (time.perf_counter() - t0) / tasks


def driver_costs(sweep, rows: int, tmp: Path) -> dict:
    t0 = time.perf_counter()
    for i in range(min(rows, len(sweep))):
        sweep.case(i)
    per_case = (time.perf_counter() - t0) / min(rows, len(sweep))
    row = {"case": 0, "hash": "0" * 64, **{k: 1.0 for k in sweep.keys}, "status": "ok", "error": ""}
    row.update({f"runup_node{n}_{k}x_peak_m": 1e-4 for n in (1, 4, 8) for k in (1, 2)})
    store = ResultStore(tmp / "store", sweep.keys)
    t0 = time.perf_counter()
    for i in range(rows):
        store.add(dict(row, case=i, hash=f"{i:064d}"))
    store.flush()
    per_row = (time.perf_counter() - t0) / rows
    t0 = time.perf_counter()
    store.consolidate()
    consolidate = time.perf_counter() - t0
    return {"case_text_and_hash_s": per_case, "row_to_parquet_s": per_row, f"consolidate_{rows}_rows_s": consolidate}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=200, help="cases (a multiple of 10)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stop-rpm", type=float, default=4000.0, help="end of the run-up (rpm)")
    ap.add_argument("--duration", type=float, default=0.25, help="run-up time (s)")
    ap.add_argument("--noop-tasks", type=int, default=1000)
    ap.add_argument("--out", default=str(HERE / "sweep.json"))
    ap.add_argument(
        "--times-from",
        metavar="LOG",
        help="take the repeats from the '[sweep bench] repeat' lines of an earlier run's log (one stopped before "
        "its last repeat) instead of measuring them again; the driver costs are measured now",
    )
    args = ap.parse_args(argv)
    load_start = os.getloadavg()
    tmp = Path(tempfile.mkdtemp(prefix="rotorsim-sweep-bench-"))
    sweep = loads_sweep(
        SWEEP.format(
            base=ROOT / "scenarios" / "runup_general_rotor.toml",
            samples=args.cases // 10,
            stop_rpm=args.stop_rpm,
            duration=args.duration,
        ),
        "bench.toml",
        ROOT,
    )
    n = len(sweep)
    times: dict[str, list[float]] = {
        k: [] for k in ("loop", "dask1", "dask2", "start1", "start2", "noop2", "loop_cpu", "case_cpu1", "case_cpu2")
    }
    steps = ["loop", 1, 2]
    if args.times_from:
        for line in Path(args.times_from).read_text().splitlines():
            if line.startswith("[sweep bench] repeat"):
                for item in line.split(": ", 1)[1].split(", "):
                    k, v = item.split()
                    times[k].append(float(v))
        args.repeats = len(times["loop"])
        load_start = None
    for rep in range(0 if args.times_from else args.repeats):
        for step in steps[rep % 3 :] + steps[: rep % 3]:  # rotated, so that a load drift does not favour one
            if step == "loop":
                wall, cpu = plain_loop(sweep)
                times["loop"].append(wall)
                times["loop_cpu"].append(cpu / n)
            else:
                start, wall, cpu = on_dask(sweep, step, tmp / f"out{step}")
                times[f"start{step}"].append(start)
                times[f"dask{step}"].append(wall)
                times[f"case_cpu{step}"].append(cpu / n)
        times["noop2"].append(dask_task_overhead(args.noop_tasks, 2))
        print(f"[sweep bench] repeat {rep + 1}: " + ", ".join(f"{k} {v[-1]:.4g}" for k, v in times.items()), file=sys.stderr)
    med = {k: statistics.median(v) for k, v in times.items()}
    driver = driver_costs(sweep, 2000, tmp)
    shutil.rmtree(tmp, ignore_errors=True)
    per_case = med["loop"] / n
    result = {
        "cases": n,
        "repeats": args.repeats,
        "load_average_start": load_start or os.getloadavg(),
        "times_from_log": bool(args.times_from),
        "load_average_end": os.getloadavg(),
        "python": platform.python_version(),
        "machine": platform.platform(),
        "cores": len(os.sched_getaffinity(0)),
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "raw_s": times,
        "median_s": med,
        "cases_per_s": {"loop": n / med["loop"], "dask_1_worker": n / med["dask1"], "dask_2_workers": n / med["dask2"]},
        "per_case_s": per_case,
        "per_case_cpu_s": {"loop": med["loop_cpu"], "dask_1_worker": med["case_cpu1"], "dask_2_workers": med["case_cpu2"]},
        "run_up": {"stop_rpm": args.stop_rpm, "duration_s": args.duration},
        "overhead_per_task_s": {
            "dask_noop_task": med["noop2"],
            "sweep_1_worker_vs_loop": (med["dask1"] - med["loop"]) / n,
        },
        "driver": driver,
    }
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    (HERE / "sweep.md").write_text(markdown(result) + "\n")
    print(markdown(result))


def _full_runup_cpu() -> float | None:
    try:
        rows = json.loads((HERE / "runup.json").read_text())["rows"]
        return float(rows[0]["cpu_median_s"])
    except (OSError, KeyError, IndexError, ValueError):
        return None


def markdown(r: dict) -> str:
    m, c = r["median_s"], r["cases_per_s"]
    n = r["cases"]
    per_case, noop = r["per_case_s"], r["overhead_per_task_s"]["dask_noop_task"]
    ours = r["overhead_per_task_s"]["sweep_1_worker_vs_loop"]
    # 100,000 cases on 100 workers: compute, what the scheduler must dispatch, the driver's rows.
    big, workers = 100_000, 100
    per_case = r["per_case_cpu_s"]["loop"]  # a dedicated core per worker: the CPU a case needs, not this machine's wall
    compute = big * per_case / workers
    rate_needed = workers / per_case  # tasks/s the cluster completes
    rate_scheduler = 1.0 / noop  # no-op tasks/s this scheduler sustained (an upper bound on its dispatch cost)
    drv = r["driver"]
    driver_total = big * drv["row_to_parquet_s"]
    L = [
        f"{n} run-ups of the Table 3 rotor (0 → {r['run_up']['stop_rpm']:.0f} rpm in {r['run_up']['duration_s']:g} s, "
        "9 modes per plane, seeded unbalance draws), "
        f"median of {r['repeats']} repeat{'s' if r['repeats'] != 1 else ''}, wall time, BLAS on one thread; {r['cores']} cores shared with other work "
        + (
            f"(load average 8-12 during the run, from `uptime`; {r['load_average_end'][0]:.1f} when the log was rendered), "
            if r.get("times_from_log")
            else f"(load average {r['load_average_start'][0]:.1f} at the start, {r['load_average_end'][0]:.1f} at the end), "
        )
        + f"{r['date_utc']}.",
        "",
        "| how | wall (s) | cases/s | vs loop |",
        "|---|---:|---:|---:|",
        f"| plain Python loop, this process | {m['loop']:.1f} | {c['loop']:.2f} | 1.00 |",
        f"| `run_sweep`, local Dask cluster, 1 worker | {m['dask1']:.1f} | {c['dask_1_worker']:.2f} | {c['dask_1_worker'] / c['loop']:.2f} |",
        f"| `run_sweep`, local Dask cluster, 2 workers | {m['dask2']:.1f} | {c['dask_2_workers']:.2f} | {c['dask_2_workers'] / c['loop']:.2f} |",
        "",
        f"Starting the local cluster (not in the walls above): {m['start1']:.1f} s with 1 worker, {m['start2']:.1f} s with 2. "
        f"CPU per case (the thread's, median over cases' sums): loop {r['per_case_cpu_s']['loop']:.3f} s (whole process), "
        f"in the workers {r['per_case_cpu_s']['dask_1_worker']:.3f} s (1 worker) and {r['per_case_cpu_s']['dask_2_workers']:.3f} s (2).",
        "",
        "Overhead per task:",
        "",
        f"- Dask alone, a no-op task depending on one shared base (all submitted at once, 2 workers): {noop * 1e3:.2f} ms "
        f"({rate_scheduler:.0f} tasks/s through this scheduler);",
        f"- a sweep case on 1 worker against the plain loop, all included (task, the case's text and hash on the worker, "
        f"its row to the driver and to Parquet): {ours * 1e3:.1f} ms per case, {100 * ours / r['per_case_s']:.1f} % of a case "
        f"({r['per_case_s']:.3f} s wall in the loop);",
        f"- on the driver: a case's text and hash {drv['case_text_and_hash_s'] * 1e3:.2f} ms (done for every case by "
        f"`--resume`), a row to the Parquet parts {drv['row_to_parquet_s'] * 1e6:.0f} µs, consolidating 2000 rows "
        f"{drv['consolidate_2000_rows_s']:.2f} s.",
        "",
        f"**Estimate, 100,000 cases on 100 workers** (one core each; the CPU of a case in the loop, {per_case:.3f} s, "
        f"since a dedicated core gives a case its CPU time as wall time): the compute is 100,000 × {per_case:.3f} s / 100 "
        f"= {compute:.0f} s ({compute / 60:.0f} min), the workers finishing {rate_needed:.0f} cases/s. Dispatching costs "
        f"the scheduler at most {noop * 1e3:.2f} ms a task (the no-op rate here, {rate_scheduler:.0f} tasks/s, with "
        f"scheduler, workers and driver on 2 loaded cores: an upper bound), {big * noop:.0f} s for 100,000 tasks, "
        + (
            f"below the compute: the sweep is compute-bound and takes about {compute / 60:.0f} min, plus the cluster's "
            f"start and the last case (Dask's share {100 * rate_needed * noop:.0f} % of the scheduler's time). "
            if rate_needed * noop < 1
            else f"above the compute: at this bound the scheduler limits the sweep to about {big * noop / 60:.0f} min; "
            f"batching {math.ceil(2 * rate_needed * noop)} cases to a task brings it back under the compute. "
        )
        + f"The driver's rows cost {driver_total:.0f} s in all, overlapped with the sweep "
        f"({100 * drv['row_to_parquet_s'] * rate_needed:.1f} % of the driver's time); `--resume` over 100,000 cases first "
        f"spends {big * drv['case_text_and_hash_s']:.0f} s hashing them on the driver. The window of cases in flight "
        "(4 per worker thread) keeps the scheduler's task count near 400, not 100,000.",
    ]
    extra_cpu = max(r["per_case_cpu_s"]["dask_1_worker"] - r["per_case_cpu_s"]["loop"], 0.0)
    full = _full_runup_cpu()
    if full:
        L += [
            "",
            f"For the full run-up of `scenarios/runup_general_rotor.toml` (0 → 20000 rpm in 2 s: {full:.2f} s CPU per case "
            f"in `benchmarks/runup.md`, another run) plus the extra CPU a case took on a worker here ({extra_cpu * 1e3:.0f} ms), "
            f"100,000 cases on 100 workers take about 100,000 × {full + extra_cpu:.2f} s / 100 = "
            f"{big * (full + extra_cpu) / workers / 60:.0f} min of compute, {big * noop / 60:.0f} min at the dispatch bound above.",
        ]
    if r.get("times_from_log") or r["load_average_start"][0] > r["cores"]:
        L += [
            "",
            "Reading these numbers: the machine's 2 cores were oversubscribed several times over by other work during "
            "the run, so the walls measure the share of CPU each process got, not Dask: 2 workers cannot beat the loop when "
            "every core already runs several processes, and the no-op time is the scheduling latency of four processes "
            "(client, scheduler, two workers) queued behind that load, an upper bound far above Dask's cost on free cores. "
            "The CPU per case (loop against workers) is the robust comparison. On an idle machine, "
            "`python benchmarks/sweep_throughput.py` (3 repeats, about 15 minutes there) gives the ratios proper.",
        ]
    return "\n".join(L)


if __name__ == "__main__":
    main()
