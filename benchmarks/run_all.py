"""Regenerate every number of benchmarks/RESULTS.md, and RESULTS.md itself, in one run.

    python benchmarks/run_all.py            # about 10 minutes on 2 cores
    python benchmarks/run_all.py --render   # only rebuild RESULTS.md from the JSON files

Steps, one after another (never two at a time: both sides must see the same machine):

1. ``bash benchmarks/setup_ross_env.sh``: the ROSS 3.1 venv (Python 3.13), kept if present;
2. ROSS side: ``<venv>/bin/python benchmarks/ross_side.py`` -> ross_results.json;
3. rotorsim side: ``benchmarks/vs_ross.py`` (reads that JSON) -> vs_ross.json;
4. ``benchmarks/floor.py`` -> floor.json;
5. ``benchmarks/scaling.py`` -> scaling.json;
6. ``benchmarks/runup.py`` -> runup.json, runup.md;
7. ``benchmarks/fmu_step.py --direct-only`` -> stepper.json (RotorStepper at 1 ms steps);
8. RESULTS.md from the JSON files.

Every script pins BLAS to one thread.  Set ROSS_VENV / ROSS_PYTHON as for setup_ross_env.sh.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
VENV = Path(os.environ.get("ROSS_VENV", Path.home() / ".cache" / "rotorsim-ross-venv"))
RPM = 30.0 / math.pi


def run(command, **kwargs):
    print(f"[run_all] $ {' '.join(str(c) for c in command)}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    subprocess.run([str(c) for c in command], check=True, cwd=ROOT, **kwargs)
    return time.perf_counter() - t0


def machine():
    info = {"platform": platform.platform(), "cpu_count": os.cpu_count()}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["processor"] = line.split(":", 1)[1].strip()
                break
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                info["memory_GB"] = int(line.split()[1]) / 2**20
                break
    except OSError:
        pass
    info["load_average"] = os.getloadavg()
    return info


# --------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------


def fmt_s(x):
    if x is None:
        return "–"
    if x >= 10:
        return f"{x:.1f}"
    if x >= 0.1:
        return f"{x:.2f}"
    if x >= 0.01:
        return f"{x:.3f}"
    return f"{x:.4f}"


def fmt_e(x):
    return "–" if x is None else f"{x:.1e}"


def ratio(ross, ours):
    return "–" if not ross or not ours else f"{ross / ours:.1f}"


def render(meta):
    vs = json.loads((HERE / "vs_ross.json").read_text())
    ross = json.loads((HERE / "ross_results.json").read_text())
    floor = json.loads((HERE / "floor.json").read_text())
    scaling = json.loads((HERE / "scaling.json").read_text())
    runup_md = (HERE / "runup.md").read_text() if (HERE / "runup.md").exists() else ""
    a = vs["analyses"]
    env, renv = vs["environment"], ross["environment"]
    L = []
    w = L.append
    w("# Benchmarks")
    w("")
    w(
        "Every number below comes from one run of `python benchmarks/run_all.py` "
        f"({meta.get('total_wall_s', 0) / 60:.1f} min wall on this machine; `--render` rebuilds this file from the JSON "
        "files). Both programs ran on the same machine in that run, one after the other, each with one BLAS thread."
    )
    w("")
    w("## Machine")
    w("")
    m = meta.get("machine", {})
    w("| | |")
    w("|---|---|")
    w(
        f"| processor | {m.get('processor', env.get('processor'))}, {m.get('cpu_count', env.get('cpu_count'))} cores (shared with other work) |"
    )
    if "memory_GB" in m:
        w(f"| memory | {m['memory_GB']:.0f} GB |")
    w(f"| system | {m.get('platform', env.get('platform'))} |")
    load = m.get("load_average")
    if load:
        w(f"| load average at the start | {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f} (1, 5, 15 min) |")
    w(f"| rotorsim side | Python {env['python_version']}, numpy {env['numpy_version']}, scipy {env['scipy_version']} |")
    w(
        f"| ROSS side | ross-rotordynamics {renv['ross_version']}, Python {renv['python_version']}, numpy {renv['numpy_version']}, "
        f"scipy {renv['scipy_version']}, numba {renv['numba_version']} (venv of `setup_ross_env.sh`) |"
    )
    w(f"| date (UTC) | {env['date_utc']} |")
    w(
        "| timer | `time.process_time()` (CPU of the process), median of repeats (5 for fast analyses, 3 for time responses and cold starts) |"
    )
    w("")
    w(
        "The machine is shared: CPU seconds are less disturbed than wall seconds, but single numbers can still move by "
        "10-30 % between runs; ratios of 3× or more are robust."
    )
    w("")

    # ---- main table
    w("## rotorsim vs ROSS 3.1")
    w("")
    w(
        "The general rotor of Jei & Lee, Table 3, with elements 3 and 4 made round (r = 0.1 m: the paper's A and mean "
        "(Iy + Iz)/2; ROSS has no Iy ≠ Iz shaft), the round shear factor 7.8/8.8 on every element (as ROSS), disks as in "
        "Table 3, bearings 0.33e8 N/m and 0.18e4 N s/m at nodes 2 and 7, gyroscopics on, unbalance 1e-4 kg m at node 1, "
        "no gravity. ROSS: `benchmarks/ross_side.py` (6 DOF per node, 48 DOF; lateral modes only are compared); "
        f"rotorsim: `benchmarks/vs_ross.py` ({vs['model']['ndof']} DOF, 4 per node). Ratio = ROSS CPU / rotorsim CPU "
        "(> 1: rotorsim faster)."
    )
    w("")
    w("| analysis | ROSS call | ROSS CPU (s) | rotorsim call | rotorsim CPU (s) | ratio | agreement |")
    w("|---|---|---:|---|---:|---:|---|")
    b = vs["build"]
    w(
        f"| build the model | `rs.Rotor(...)` | {fmt_s(b['ross_cpu_median_s'])} | `assemble(rotor)` | {fmt_s(b['cpu_median_s'])} | {ratio(b['ross_cpu_median_s'], b['cpu_median_s'])} | – |"
    )
    r = a["modal"]
    ag = r["agreement"]
    w(
        f"| modal, 20000 rpm | `run_modal(w, num_modes=24)` | {fmt_s(r['ross_cpu_median_s'])} | `whirl(system, w).stationary()` | "
        f"{fmt_s(r['cpu_median_s'])} | {ratio(r['ross_cpu_median_s'], r['cpu_median_s'])} | first 8 lateral modes: frequency "
        f"{fmt_e(ag['max_relative_frequency_difference'])}, log dec {fmt_e(ag['max_relative_log_dec_difference'])} (relative), "
        f"whirl sense {'same' if ag['whirl_directions_agree'] else 'DIFFERENT'} |"
    )
    r = a["critical_speeds"]
    ag = r["agreement"]
    w(
        f"| critical speeds (ROSS's definition: damped 1X crossings, every branch) | `run_critical_speed(num_modes=20, rtol=1e-6)` | "
        f"{fmt_s(r['ross_cpu_median_s'])} | `whirl` + secant from Eq. 30 roots (`vs_ross.damped_one_x_crossings`) | "
        f"{fmt_s(r['cpu_median_s'])} | {ratio(r['ross_cpu_median_s'], r['cpu_median_s'])} | {ag['rotorsim_count']} lateral speeds "
        f"(ROSS's torsional {', '.join(f'{v:.0f}' for v in ag['ross_non_lateral_dropped_rpm'])} rpm dropped): "
        f"{fmt_e(ag['max_relative_difference'])}, same whirl senses |"
    )
    e41 = r["eq41"]
    diffs = e41.get("vs_ross_forward_damped", {}).get("relative_differences") or []
    w(
        f"| critical speeds, Eq. 41 (undamped, forward synchronous) | – | – | `critical_speeds(system)` | {fmt_s(e41['cpu_median_s'])} | "
        "– (another definition) | vs ROSS's 4 forward damped ones: "
        f"{', '.join(f'{d:+.1e}' for d in diffs)} (damping left out, see below) |"
    )
    r = a["campbell"]
    ag = r["agreement"]
    off = ag["speeds_off_by_more_than_1e-6_rpm"]
    w(
        f"| Campbell, 31 speeds | `run_campbell(speeds, frequencies=12)` | {fmt_s(r['ross_cpu_median_s'])} | `campbell(system, speeds, 10)` | "
        f"{fmt_s(r['cpu_median_s'])} | {ratio(r['ross_cpu_median_s'], r['cpu_median_s'])} | the modes at every speed: "
        f"{fmt_e(ag['per_speed_modes_max_relative_difference'])}; tracked branches: {fmt_e(ag['max_relative_frequency_difference'])}"
        + (f" at {', '.join(f'{v:.0f}' for v in off)} rpm (a tracking fault, see below) |" if off else " |")
    )
    r = a["unbalance_response"]
    w(
        f"| unbalance response, 200 speeds | `run_unbalance_response(...)` | {fmt_s(r['ross_cpu_median_s'])} | "
        f"`response_sweep(system, speeds, gravity=(0, 0))` | {fmt_s(r['cpu_median_s'])} | {ratio(r['ross_cpu_median_s'], r['cpu_median_s'])} | "
        f"orbit radius at nodes 1, 8: {fmt_e(r['agreement']['max_difference_relative_to_peak'])} of the peak |"
    )
    tr = a["time_response"]["paths"]
    ross_lsim = next(p for p in tr if p["program"] == "ROSS" and "lsim" in p["path"])
    for p in tr:
        if p["program"] != "rotorsim" or ("RotorStepper" not in p["path"] and "default" not in p["path"]):
            continue
        w(
            f"| 1 s at 20000 rpm from rest, 1 kHz out | `run_time_response` (lsim, dt 1e-5 s) | {fmt_s(ross_lsim['cpu_median_s'])} | "
            f"{p['path']} | {fmt_s(p['cpu_median_s'])} | {ratio(ross_lsim['cpu_median_s'], p['cpu_median_s'])} | error vs exact: "
            f"rotorsim {fmt_e(p['error'])}, ROSS {fmt_e(ross_lsim['error'])} |"
        )
    ru = a["run_up"]["paths"]
    ross_nm = next(p for p in ru if p["program"] == "ROSS" and "Newmark" in p["path"])
    conv = a["run_up"].get("ross_convention_check", {})
    ross_sign = conv.get("one_sided_negated (ROSS's Ksdt sign)", {}).get("vs_ross")
    for p in ru:
        if p["program"] != "rotorsim" or ("RotorStepper" not in p["path"] and "default method" not in p["path"]):
            continue
        w(
            f"| run-up 0 → 20000 rpm in 2 s, 1 kHz out | `run_time_response(speeds, F, t)` (Newmark, dt 1e-5 s) | {fmt_s(ross_nm['cpu_median_s'])} | "
            f"{p['path']} | {fmt_s(p['cpu_median_s'])} | {ratio(ross_nm['cpu_median_s'], p['cpu_median_s'])} | error vs reference: rotorsim "
            f"{fmt_e(p['error'])}, ROSS {fmt_e(ross_nm['error'])} (ROSS's Ω̇ sign; {fmt_e(ross_sign)} against the same physics with that sign) |"
        )
    cs = a["cold_start"]
    w(
        f"| cold start: fresh process, import to first modal result | `import ross` … `run_modal` | {fmt_s(cs['ross_cpu_median_s'])} | "
        f"`import rotorsim` … `whirl` | {fmt_s(cs['cpu_median_s'])} | {ratio(cs['ross_cpu_median_s'], cs['cpu_median_s'])} | whole process: "
        f"ROSS {fmt_s(cs['ross_process_cpu_s_median'])} s, rotorsim {fmt_s(cs['process_cpu_s_median'])} s CPU |"
    )
    w("")

    # ---- time-domain detail
    w("### Time-domain paths, with the floor")
    w("")
    fl = floor["floor"]
    w(
        "Error = largest distance between the orbit and the reference at the 1 kHz samples, over the reference's largest "
        "radius, worst of nodes 1 and 8. Constant speed: the reference is the exact transition (the floor below); run-up: "
        f"rotorsim's full model, DOP853 rtol 1e-11 ({fmt_s(a['run_up']['reference']['cpu_median_s'])} s). Floor: the exact "
        f"transition z_(k+1) = Φ z_k, {fl['state_size']} states, {fl['samples']} samples: {fl['loop_cpu_median_s'] * 1e3:.2f} ms "
        f"({fl['per_sample_us']:.2f} µs per sample; Φ = expm(𝒜h) once: {fl['setup_cpu_median_s'] * 1e3:.2f} ms). For the run-up "
        "there is no single Φ (the speed changes every step); its column compares with the same per-sample cost "
        f"({fl['run_up_samples']} samples) as a scale only."
    )
    w("")
    w("| analysis | program | path | CPU (s) | error | × floor |")
    w("|---|---|---|---:|---:|---:|")
    for p in floor["paths"]:
        label = "1 s, 20000 rpm" if p["analysis"] == "time_response" else "run-up, 2 s"
        w(
            f"| {label} | {p['program']} | {p['path']} | {fmt_s(p['cpu_median_s'])} | {fmt_e(p['error'])} | {p['ratio_to_floor_loop']:.0f} |"
        )
    w("")
    peaks_ref = a["run_up"]["reference"]["peaks"]
    w(
        "Run-up peaks (reference): "
        + ", ".join(f"node {q['node']} {q['amplitude_m']:.4e} m at {q['speed_rpm']:.0f} rpm" for q in peaks_ref)
        + "; ROSS: "
        + ", ".join(f"node {q['node']} {q['amplitude_m']:.4e} m at {q['speed_rpm']:.0f} rpm" for q in ross_nm["peaks"])
        + "."
    )
    w("")
    if conv:
        w("ROSS's angular-acceleration term, checked on the independent stationary-frame model of the test suite:")
        w("")
        w("| Ω̇ term in the stationary model | vs ROSS's run-up | vs rotorsim's reference |")
        w("|---|---:|---:|")
        w(
            f"| ½ G (rotorsim's rotation-vector convention: the equations of rotorsim's reference) | {fmt_e(ross_nm['error'])} | "
            "same equations (`tests/test_time_domain.py` pins the two models together) |"
        )
        for label, v in conv.items():
            if isinstance(v, dict):
                w(f"| {label} | {fmt_e(v['vs_ross'])} | {fmt_e(v['vs_rotorsim_reference'])} |")
        w("")

    # ---- notes on the comparison
    def path(rows, program, key):
        return next(p for p in rows if p["program"] == program and key in p["path"])

    default_c = path(tr, "rotorsim", "full model, default method")
    forced_c = path(tr, "rotorsim", "solve_ivp forced")
    reduced_c = path(tr, "rotorsim", "10 modes")
    consistent = conv.get("one_sided (Lagrange-consistent sign)", {}).get("vs_rotorsim_reference")
    peak_diff = [abs(q["amplitude_m"] / p["amplitude_m"] - 1) for q, p in zip(ross_nm["peaks"], peaks_ref)]
    mod = a["modal"]
    w("### Notes")
    w("")
    w(
        "- **Agreement of the models.** Same Timoshenko element (shear factor 7.8/8.8 throughout), same disks and bearings: "
        f"the lateral whirl speeds agree to {fmt_e(mod['agreement']['max_relative_frequency_difference'])} and the log "
        f"decrements to {fmt_e(mod['agreement']['max_relative_log_dec_difference'])}, so the time-domain differences below "
        "are the integration (and, in the run-up, ROSS's Ω̇ term), not the model."
    )
    if diffs:
        w(
            "- **Critical speeds.** ROSS's are the damped 1X crossings of every sorted branch, forward and backward (and its "
            "torsional mode); rotorsim's `critical_speeds` is Eq. 41, the undamped major critical speeds: synchronous forward "
            "whirl, constant in rotating coordinates, with ΩD and damping left out as in the paper. Like with like, the same "
            "damped crossings computed from rotorsim's `whirl` agree with ROSS's to its rtol. Eq. 41 differs from the damped "
            f"forward crossings by the bearing damping's effect, {min(map(abs, diffs)):.0e} to {max(map(abs, diffs)):.0e}, "
            "and does not list backward crossings (an isotropic rotor's unbalance cannot excite them)."
        )
    if off:
        w(
            f"- **Campbell tracking (rotorsim).** At {', '.join(f'{v:.0f}' for v in off)} rpm the tracked branches differ "
            "from ROSS's sorted ones by more than 1e-6 rpm: look at the two branches there before trusting either."
        )
    w(
        f"- **Time response at constant speed.** ROSS's `lsim` is exact for a piecewise-linear force, so its "
        f"{fmt_e(ross_lsim['error'])} error is the first-order hold of the 333 Hz force at 1e-5 s; its Newmark starts with an "
        "inconsistent acceleration (F(0) ≠ 0 at rest) and is "
        f'{100 * path(tr, "ROSS", "newmark")["error"]:.0f} % off. rotorsim\'s default (`method = "auto"`) takes the exact '
        "state transition on stretches at constant speed (isotropic bearings, constant forces): "
        f"{ross_lsim['cpu_median_s'] / default_c['cpu_median_s']:.0f}× faster than `lsim`, error {fmt_e(default_c['error'])}, "
        f"{default_c['cpu_median_s'] / fl['total_cpu_median_s']:.0f}× the floor (the rest is Python bookkeeping per sample "
        "and the output of every node in both frames). Forcing `solve_ivp` (DOP853) instead costs "
        f"{forced_c['cpu_median_s']:.1f} s: started from rest every mode up to the highest ({mod['highest_whirl_rpm']:.1e} "
        f"rpm) rings and must be resolved ({forced_c['rhs_calls']:.1e} right-hand sides for 1 s). The reduced model keeps the "
        f"truncation error of a start from rest ({100 * reduced_c['error']:.1f} %)."
    )
    w(
        f"- **Run-up.** The two programs differ by {100 * ross_nm['error']:.0f} % of the orbit (worst node) because ROSS's "
        "angular-acceleration term has the opposite sign to its gyroscopic term: its disk has G[α, β] = +Ip, G[β, α] = −Ip "
        "but Kdt[β, α] = +Ip, while Lagrange's equations give the Ω̇ entry the sign of G's entry at the same place. The "
        "independent stationary-frame model of the test suite, integrated with ROSS's sign, reproduces ROSS's run-up to "
        f"{fmt_e(ross_sign)}; with the consistent one-sided sign it stays within {fmt_e(consistent)} of rotorsim (the rest "
        "is the convention for the small tilt angles). The peaks differ by "
        f"{', '.join(f'{100 * d:.1f} %' for d in peak_diff)} (nodes 1, 8). The fastest accurate run-up is `RotorStepper`'s "
        "Magnus steps on the full model; `simulate()` with 10 modes per plane is the default-style path."
    )
    w("")

    # ---- scaling
    baseline = min(r["peak_rss_MB"] for r in scaling["rows"])
    p_time = scaling["summary"].get("time_reduced", {}).get("time_exponent")
    p_runup = scaling["summary"].get("run_up_reduced", {}).get("time_exponent")
    w("## Scaling with the mesh")
    w("")
    w(
        "The uniform asymmetric shaft of Jei & Lee Sec. 6 (rotary inertia on, shear off), bearing damping 0.18e4 N s/m "
        "added, distributed eccentricity 10 µm, meshed with n elements (4(n + 1) DOFs): `benchmarks/scaling.py`. Each cell "
        "runs in a fresh process; CPU seconds (median of 3 under 1 s, else one run) / peak resident memory of that process "
        f"(MB; the interpreter with numpy and scipy is ~{baseline:.0f} MB). p: exponent of time ∝ n^p fitted over n ≥ 50 "
        "(over all sizes where fewer). Frequency-domain analyses switch to the sparse paths from 200 DOFs (n ≥ 50)."
    )
    w("")
    sizes = scaling["sizes"]
    w("| analysis | " + " | ".join(f"n = {n}" for n in sizes) + " | p |")
    w("|---|" + "---:|" * len(sizes) + "---:|")
    for name, info in scaling["summary"].items():
        cells = []
        for n in sizes:
            row = next((r for r in scaling["rows"] if r["analysis"] == name and r["elements"] == n), None)
            cells.append("–" if row is None else f"{fmt_s(row['cpu_median_s'])} / {row['peak_rss_MB']:.0f}")
        p = info["time_exponent"]
        w(f"| {info['description']} | " + " | ".join(cells) + f" | {'–' if p is None else f'{p:.2f}'} |")
    w("")
    w("Where it does not grow linearly, and why:")
    w("")
    pipe = [r for r in scaling["rows"] if r["analysis"] == "pipeline"]
    at2000 = next((r for r in pipe if r["elements"] == 2000), None)
    dense_made = sorted({(r["analysis"], r["elements"]) for r in scaling["rows"] if r.get("dense_matrices_made")})
    if at2000:
        w(
            f"- **The 2000-element shaft** (8004 DOFs): assemble, its 10 lowest whirl speeds and the reduced run-up in one process "
            f"take {fmt_s(at2000['cpu_median_s'])} s CPU ({fmt_s(at2000.get('wall_median_s'))} s wall) and {at2000['peak_rss_MB']:.0f} MB "
            "peak (aim: within 30 s and 1 GB)."
        )
    w(
        "- **Memory is linear**: the System holds its matrices sparse (element matrices scattered as triplets into CSC); a "
        "dense n × n array is made only when an analysis asks for `system.M` (the dense eigenvalue problems, small models). "
        + (
            "No analysis of the linear rows made one."
            if not any(
                a in ("assemble", "modal_lowest", "critical_lowest", "run_up_reduced", "pipeline", "time_reduced")
                for a, _ in dense_made
            )
            else f"Dense arrays were made in: {dense_made}."
        )
    )
    w(
        f"- **The reduced time domain grows about linearly** (p = {p_time:.2f} at constant speed, {p_runup:.2f} for the "
        "run-up): O(n) work per basis (sparse shift-invert Lanczos per plane, sparse projections, a sparse LU for the "
        "static correction), then the integration of 2 × 10 modal coordinates, whose cost does not depend on n."
    )
    w(
        "- **The full model in the time domain is not linear and cannot be**: its exact transition is the exponential of "
        "the dense 2n state matrix (O(n³) once, O(n²) per sample), and any explicit integrator's step shrinks with the "
        "highest natural frequency, which grows with n. Large models belong to the reduced path."
    )
    w(
        "- **The dense whirl and Eq. 41 (every mode, every root) are O(n³)** by nature; `lowest_modes` and "
        "`lowest_critical_speeds` solve for the lowest ones only, by sparse shift-invert (ARPACK), O(n) per solve."
    )
    w("")
    stepper_path = HERE / "stepper.json"
    if stepper_path.exists():
        st = json.loads(stepper_path.read_text())
        w("## RotorStepper (the FMU's engine) at 1 ms steps")
        w("")
        w(
            f"`benchmarks/fmu_step.py --direct-only`: the general rotor of `{st['scenario']}` (32 DOFs), sensors at nodes 1, "
            "4, 8, one force input; `RotorStepper.step` + `outputs()` per 1 ms step, wall time, median of "
            f"{st['repeats']} runs of {st['steps']} steps (full model: a quarter). Aims (issue #12): ≥ 50× real time for the "
            "reduced model in every drive, ≥ 5× for the full model while the speed changes. The FMU wrapper's own cost "
            "(pythonfmu, FMPy) comes on top: benchmarks/fmu_results.md."
        )
        w("")
        w("| model | drive | µs per step | real-time factor | per-step solve_ivp (µs) |")
        w("|---|---|---:|---:|---:|")
        for r in st["rows"]:
            model = f"reduced r = {r['modes']}" if r["modes"] else "full"
            w(
                f"| {model} | {r['drive']} | {r['direct_us']:.0f} | {r['real_time_factor_direct']:.0f}× | {r['solve_ivp_us']:.0f} |"
            )
        w("")
    if runup_md:
        w("## Run-up benchmark (benchmarks/runup.py)")
        w("")
        w(
            "The run-up scenario `scenarios/runup_general_rotor.toml` (Table 3 rotor as published, 0 → 20000 rpm in 2 s, "
            "unbalance and gravity, from the static sag), every solution path of `simulate()`, regenerated in the same run:"
        )
        w("")
        L.extend(runup_md.rstrip().splitlines())
        w("")
    sweep_md = HERE / "sweep.md"  # benchmarks/sweep_throughput.py, run on its own (about 30 min)
    if sweep_md.exists():
        w("## Sweeps on Dask (benchmarks/sweep_throughput.py)")
        w("")
        L.extend(sweep_md.read_text().rstrip().splitlines())
        w("")
    w("## Files")
    w("")
    w(
        "`run_all.py` (this run), `ross_side.py` + `setup_ross_env.sh` + `ROSS-NOTES.md` (ROSS side), `vs_ross.py`, "
        "`floor.py`, `scaling.py`, `runup.py`, `fmu_step.py`; results in `ross_results.json`, `vs_ross.json`, `floor.json`, "
        "`scaling.json`, `runup.json` / `runup.md`, `stepper.json`. The equivalence of the fast (sparse) paths with the "
        "dense ones is pinned by `tests/test_perf_equivalence.py`, every fast time-domain propagator against solve_ivp by "
        "`tests/test_time_domain_propagators.py`."
    )
    w("")
    w(
        "The standalone FMU (the rotor compiled to C) against the pythonfmu FMU, `simulate()` and the matvec floor: "
        "[standalone_results.md](standalone_results.md) (`python benchmarks/standalone_fmu.py`, its own run)."
    )
    (HERE / "RESULTS.md").write_text("\n".join(L) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--render", action="store_true", help="only rebuild RESULTS.md from the JSON files")
    args = ap.parse_args(argv)
    meta_path = HERE / "run_all.json"
    if args.render:
        render(json.loads(meta_path.read_text()) if meta_path.exists() else {})
        return
    t0 = time.perf_counter()
    meta = {"machine": machine(), "steps_wall_s": {}}
    steps = meta["steps_wall_s"]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    steps["setup_ross_env"] = run(["bash", HERE / "setup_ross_env.sh"], env=env)
    steps["ross_side"] = run([VENV / "bin" / "python", HERE / "ross_side.py", "--out", HERE / "ross_results.json"], env=env)
    steps["vs_ross"] = run([sys.executable, HERE / "vs_ross.py", "--ross-json", HERE / "ross_results.json"], env=env)
    steps["floor"] = run([sys.executable, HERE / "floor.py"], env=env)
    steps["scaling"] = run([sys.executable, HERE / "scaling.py"], env=env)
    steps["runup"] = run([sys.executable, HERE / "runup.py"], env=env, stdout=subprocess.DEVNULL)
    steps["stepper"] = run([sys.executable, HERE / "fmu_step.py", "--direct-only"], env=env, stdout=subprocess.DEVNULL)
    meta["total_wall_s"] = time.perf_counter() - t0
    meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    render(meta)
    print(f"[run_all] done in {meta['total_wall_s'] / 60:.1f} min; wrote {HERE / 'RESULTS.md'}", file=sys.stderr)


if __name__ == "__main__":
    main()
