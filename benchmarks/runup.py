"""Run-up benchmark (issue: time-domain simulator, "Speed"; issue #12, the default path).

The 0 -> 20000 rpm run-up of the Table 3 rotor in 2 s from the static sag, with unbalance and
gravity (scenarios/runup_general_rotor.toml), by every solution path; accuracy against a
tight-tolerance full-model reference (DOP853, rtol 1e-11) at the same 2 kHz samples; CPU time
(process_time, median of --repeats runs in this process); a profile of the default path.
The default method ("auto") integrates a ramp by Magnus step maps interpolated in speed
(docs/time-integration.md); "solve_ivp forced" rows are the general integrator.

    python benchmarks/runup.py [--repeats 3] [--out benchmarks/runup.json]

Writes the JSON and a Markdown table (benchmarks/runup.md) that RESULTS.md includes.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import platform
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rotorsim.assembly import assemble  # noqa: E402
from rotorsim.scenario import load, run_settings  # noqa: E402
from rotorsim.simulate import SolverSettings, simulate  # noqa: E402

SCENARIO = ROOT / "scenarios" / "runup_general_rotor.toml"
PATHS = [
    # name, modes, method, rtol
    ("scenario default: 9 modes/plane, auto (Magnus maps), rtol 1e-7", 9, "auto", 1e-7),
    ("modes = auto, auto (Magnus maps), rtol 1e-7", "auto", "auto", 1e-7),
    ("full, auto (Magnus maps), rtol 1e-7", 0, "auto", 1e-7),
    ("full, auto (Magnus maps), rtol 1e-9", 0, "auto", 1e-9),
    ("10 modes/plane, auto (Magnus maps), rtol 1e-7", 10, "auto", 1e-7),
    ("9 modes/plane, DOP853, rtol 1e-7 (solve_ivp forced)", 9, "DOP853", 1e-7),
    ("10 modes/plane, DOP853, rtol 1e-7 (solve_ivp forced)", 10, "DOP853", 1e-7),
    ("full, DOP853, rtol 1e-7 (solve_ivp forced)", 0, "DOP853", 1e-7),
    ("full, Radau + Jacobian, rtol 1e-7 (solve_ivp forced)", 0, "Radau", 1e-7),
]


def run(system, rs, modes, method, rtol):
    return simulate(
        system,
        rs.kinematics,
        rs.duration,
        sample_rate=rs.sample_rate,
        modes=modes,
        loads=rs.loads,
        solver=SolverSettings(method=method, rtol=rtol),
        initial=rs.initial,
        nodes=rs.nodes,
    )


def peak_error(result, reference):
    """Largest relative error of the peak stationary radius over the recorded nodes."""
    a = np.array([p["amplitude_m"] for p in result.peaks()])
    b = np.array([p["amplitude_m"] for p in reference.peaks()])
    return float(np.max(np.abs(a / b - 1)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "runup.json"))
    ap.add_argument("--skip-slow", action="store_true", help="leave out the forced solve_ivp paths of the full model")
    args = ap.parse_args(argv)

    scenario = load(SCENARIO)
    rs = run_settings(scenario)
    system = assemble(scenario.rotor)

    t0 = time.process_time()
    reference = run(system, rs, 0, "DOP853", 1e-11)
    ref_cpu = time.process_time() - t0
    rows = []
    for name, modes, method, rtol in PATHS:
        if args.skip_slow and method != "auto" and modes == 0:
            continue
        cpu, result = [], None
        for _ in range(args.repeats):
            t0 = time.process_time()
            result = run(system, rs, modes, method, rtol)
            cpu.append(time.process_time() - t0)
        err = peak_error(result, reference)
        rms = float(
            np.sqrt(np.mean((result.stationary.radius() - reference.stationary.radius()) ** 2))
            / reference.stationary.radius().max()
        )
        rows.append(
            {
                "path": name,
                "modes": modes,
                "method": method,
                "rtol": rtol,
                "cpu_s": cpu,
                "cpu_median_s": statistics.median(cpu),
                "rhs_calls": result.info["rhs_calls"],
                "modes_used": result.info["modes"],
                "propagators": sorted({st["propagator"] for st in result.info["stretches"]}),
                "peak_error": err,
                "rms_error": rms,
            }
        )
        print(
            f"{name:48s} {statistics.median(cpu):7.3f} s  calls {result.info['rhs_calls']:8d}  peak err {err:.2e}  rms {rms:.2e}"
        )

    prof = cProfile.Profile()
    prof.enable()
    run(system, rs, *PATHS[0][1:])
    prof.disable()
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("tottime").print_stats(8)
    profile = s.getvalue()

    out = {
        "machine": {"python": platform.python_version(), "platform": platform.platform(), "processor": platform.processor()},
        "reference": {"path": "full, DOP853, rtol 1e-11", "cpu_s": ref_cpu, "peaks": reference.peaks()},
        "rows": rows,
        "profile_default": profile,
    }
    Path(args.out).write_text(json.dumps(out, indent=1))
    md = [
        "| path | modes used | propagators | CPU median (s) | RHS calls | peak error vs reference | RMS error |",
        "|---|---:|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        md.append(
            f"| {r['path']} | {r['modes_used']} | {', '.join(r['propagators'])} | {r['cpu_median_s']:.3f} | {r['rhs_calls']} | "
            f"{r['peak_error']:.1e} | {r['rms_error']:.1e} |"
        )
    md.append("")
    md.append(
        f"Reference: full model, DOP853, rtol 1e-11, {ref_cpu:.1f} s CPU. Peaks: "
        + ", ".join(f"node {p['node']} {p['amplitude_m']:.4e} m at {p['speed_rpm']:.0f} rpm" for p in reference.peaks())
    )
    md.append("")
    md.append("Profile of the default path (top functions by own time):")
    md.append("")
    md.append("```")
    md.extend(line for line in profile.splitlines() if line.strip())
    md.append("```")
    Path(args.out).with_suffix(".md").write_text("\n".join(md) + "\n")
    print(profile)


if __name__ == "__main__":
    main()
