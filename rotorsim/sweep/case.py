"""One case of a sweep: the varied scenario, its analyses, its summary numbers, its time limit.

This is what a Dask worker runs for each case, and what a plain loop runs too: the same
calls as the command line (:func:`rotorsim.scenario.loads`, :func:`rotorsim.runs.run_scenario`,
the analysis functions), so a case's numbers are those of a direct run of its scenario.

Summary numbers carry their unit in the column name (``_m``, ``_rpm``, ``_per_s``, ``_s``,
``_rad``; log decrements are dimensionless).  A case's row holds ``status``: ``ok``,
``unstable`` (the run-up stopped at ``simulation.amplitude_limit``: its peaks are those up to
the stop), ``failed`` (the run-up's solver failed), ``error`` (the case raised: its scenario
was refused or an analysis does not apply) or ``timeout``; and ``error``, one line saying why
for every status but ``ok``.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# Imported here, not in the case: a worker's first case must not spend its time limit on imports.
from ..analysis import RPM
from ..analysis.critical import critical_speeds
from ..analysis.forced import response_sweep
from ..analysis.modal import whirl
from ..analysis.stability import stability_map
from ..assembly import assemble
from ..model import Rotor
from ..results import SimulationResult
from ..runs import run_scenario
from ..scenario import loads
from ..system import System
from .spec import Sweep


class CaseTimeout(BaseException):
    """Raised in a case's thread when it passes its time limit.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` on the way (a
    solver's error handling) takes it for a failure of its own; the MCAP recorder closes
    its log as for Ctrl-C.
    """


@contextlib.contextmanager
def time_limit(seconds: float | None):
    """Raise :class:`CaseTimeout` in this thread if the block runs longer than ``seconds``.

    A timer thread raises the exception asynchronously in this thread
    (``PyThreadState_SetAsyncExc``): it takes effect at the next Python bytecode, so
    solver loops, analyses over speeds and the loader are interrupted within
    milliseconds; a single native call (one LAPACK factorisation) finishes first.  Unlike
    a signal this works in any thread, which is where Dask runs its tasks.  The lock makes
    sure the exception can only land inside the block: after it the timer is disarmed and
    any exception still pending is withdrawn.
    """
    if not seconds:
        yield
        return
    tid = threading.get_ident()
    lock = threading.Lock()
    state = {"armed": True}

    def fire():
        with lock:
            if state["armed"]:
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(tid), ctypes.py_object(CaseTimeout))

    timer = threading.Timer(seconds, fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        with lock:
            state["armed"] = False
            ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(tid), None)  # withdraw a pending one
        timer.cancel()


# -- summary numbers ------------------------------------------------------------------------------


def runup_summary(result: SimulationResult, nodes=None, orders=(1, 2)) -> dict:
    """The summary numbers of a run-up: order-tracked peaks per sensor node, and the overall peak.

    For each node ``n`` and order ``k``, from :func:`rotorsim.orders.order_peaks` (the
    numbers ``rotorsim simulate --json`` prints under ``orders.peaks``):
    ``runup_node{n}_{k}x_peak_m``, ``..._speed_rpm`` and ``..._phase_rad`` (NaN if the run
    is shorter than the tracking window); ``runup_node{n}_peak_m`` and
    ``..._peak_speed_rpm`` from :meth:`SimulationResult.peaks` (the largest raw radius);
    ``runup_t_end_s``.  The one function that turns a run into its summary numbers.
    """
    from ..orders import order_peaks

    nodes = tuple(result.nodes if nodes is None else nodes)
    for n in nodes:
        result.node_index(n)  # KeyError naming the recorded nodes
    out: dict = {"runup_t_end_s": float(result.t[-1]) if result.samples else 0.0}
    peaks = {p["node"]: p for p in result.peaks()}
    for rec in order_peaks(result, tuple(orders)):
        if rec["node"] in nodes:
            pre = f"runup_node{rec['node']}_{rec['order']}x_peak"
            for suffix, key in (("_m", "amplitude_m"), ("_speed_rpm", "speed_rpm"), ("_phase_rad", "phase_rad")):
                out[pre + suffix] = math.nan if rec[key] is None else float(rec[key])
    for n in nodes:
        out[f"runup_node{n}_peak_m"] = peaks[n]["amplitude_m"]
        out[f"runup_node{n}_peak_speed_rpm"] = peaks[n]["speed_rpm"]
    return out


def _speeds(spec) -> np.ndarray:
    """[start, stop, count] in rpm → rad/s, computed as the command line's ``--speeds`` is."""
    start, stop, count = spec
    return np.linspace(start, stop, count) / RPM


def stability_summary(data: dict) -> dict:
    """``stability_map`` → the largest growth rate, the smallest log decrement, the unstable bands."""
    bands = [(a * RPM, b * RPM) for a, b in data["regions_rad_s"]]
    logdec = data["min_log_decrement"]
    finite = logdec[np.isfinite(logdec)]
    return {
        "stability_max_growth_rate_per_s": float(np.max(data["growth_rate_per_s"])),
        "stability_min_log_decrement": float(finite.min()) if finite.size else math.nan,
        "stability_bands": len(bands),
        "stability_first_band_start_rpm": bands[0][0] if bands else math.nan,
        "stability_first_band_stop_rpm": bands[0][1] if bands else math.nan,
        "stability_unstable_width_rpm": float(sum(b - a for a, b in bands)),
    }


def _analyse(name: str, opts: dict, scenario, system: System, mcap: Path | None) -> tuple[dict, str, str]:
    """Run one analysis: (summary numbers, status, message)."""
    if name == "runup":
        result = run_scenario(scenario, system=system, out=mcap)
        numbers = {"runup_status": result.status, **runup_summary(result, opts["nodes"], opts["orders"])}
        return numbers, result.status, result.message
    if name == "stability":
        return stability_summary(stability_map(system, _speeds(opts["speeds_rpm"]), refine=opts["refine"])), "ok", ""
    if name == "critical":
        crit = critical_speeds(system) * RPM
        return {f"critical_{i + 1}_rpm": float(crit[i]) if i < len(crit) else math.nan for i in range(opts["count"])}, "ok", ""
    if name == "whirl":
        out = {}
        for s in opts["speeds_rpm"]:
            modes = whirl(system, s / RPM)
            w, ld = modes.whirl_speeds * RPM, modes.log_decrements
            for i in range(opts["count"]):
                out[f"whirl_{s:g}rpm_mode{i + 1}_rpm"] = float(w[i]) if i < len(w) else math.nan
                out[f"whirl_{s:g}rpm_mode{i + 1}_log_decrement"] = float(ld[i]) if i < len(ld) else math.nan
        return out, "ok", ""
    # response
    system.require_isotropic("forced response")
    resp = response_sweep(system, _speeds(opts["speeds_rpm"]), nodes=opts["nodes"], gravity=scenario.gravity)
    sp = resp.speed * RPM
    out = {}
    for j, n in enumerate(resp.nodes):
        for label, amp in (("1x", resp.unbalance[:, j]), ("2x", resp.gravity_2x[:, j])):
            i = int(np.argmax(amp))
            out[f"response_node{n}_{label}_peak_m"] = float(amp[i])
            out[f"response_node{n}_{label}_peak_speed_rpm"] = float(sp[i])
    return out, "ok", ""


# -- one case --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Base:
    """What every case of a sweep shares: the sweep and the assembled base rotor.

    Built once (a Dask task of its own, so that the cluster can rebuild it if a worker
    holding it dies) and handed to every case task by reference; a case whose rotor equals
    the base's (only ``[simulation]`` keys varied) reuses the assembled matrices.
    """

    sweep: Sweep
    rotor: Rotor
    system: System


def prepare(sweep: Sweep) -> Base:
    """Load and assemble the base scenario."""
    rotor = loads(sweep.base_text, sweep.base_path).rotor
    return Base(sweep, rotor, assemble(rotor))


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if not isinstance(exc, ValueError) or not text else text


_RANK = {"ok": 0, "unstable": 1, "failed": 2, "error": 3, "timeout": 4}


def run_case(base: Base, index: int, out_dir: str | None = None, time_limit_s: float | None = None) -> dict:
    """Run case ``index`` of ``base.sweep``: its row of the results table.

    Never raises for a problem of the case: the row records ``status`` and a one-line
    ``error``.  ``out_dir`` is where per-case MCAP logs go (``[keep] mcap = true``).
    """
    sweep = base.sweep
    t0, c0 = time.perf_counter(), time.thread_time()
    case = sweep.case(index)
    row: dict = {"case": index, "hash": case.hash, **case.values, "status": "ok", "error": ""}
    numbers: dict = {}
    current = ""
    try:
        with time_limit(time_limit_s):
            current = "scenario"
            scenario = sweep.load_case(case)
            system = base.system if scenario.rotor == base.rotor else assemble(scenario.rotor)
            for name, opts in sweep.analyses.items():
                current = name
                mcap = None
                if name == "runup" and sweep.keep_mcap and out_dir is not None:
                    mcap = Path(out_dir) / "logs" / f"case-{index:06d}.mcap"
                    mcap.parent.mkdir(parents=True, exist_ok=True)
                got, status, message = _analyse(name, opts, scenario, system, mcap)
                numbers.update(got)
                if _RANK[status] > _RANK[row["status"]]:
                    row["status"], row["error"] = status, f"{name}: {' '.join(message.split())}"
    except CaseTimeout:
        row["status"] = "timeout"
        row["error"] = f"{current}: passed the time limit of {time_limit_s:g} s per case"
    except Exception as exc:  # the case's own problem: recorded in its row, the sweep goes on
        row["status"] = "error"
        where = "" if current == "scenario" else f"{current}: "
        row["error"] = where + _one_line(exc)
    row.update(numbers)
    row["wall_s"] = time.perf_counter() - t0
    row["cpu_s"] = time.thread_time() - c0  # this thread's CPU: the case's cost, whatever the load
    return row
