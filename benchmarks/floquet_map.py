"""Floquet stability map of the Table 3 rotor on anisotropic bearings: CPU and where it goes.

The general rotor of Jei & Lee (Table 3, asymmetric elements 3 and 4) on the anisotropic,
cross-coupled, speed-dependent bearings of scenarios/general_rotor_real_bearings.toml:
periodic coefficients, so rotorsim's stability map takes Floquet multipliers of the
monodromy over half a revolution at each speed (rotorsim.analysis.stability.stability_map).

Measured, one BLAS thread (the matrices are 64 × 64):
- the map over 200 speeds 1000 .. 30000 rpm without the band-edge refinement: CPU median of
  repeats, the Magnus step counts chosen and the largest estimated growth-rate error;
- the same with the band edges refined by root finding (once);
- where the time goes: a cProfile of one map, by function group;
- the scale: the same map of the rotor on the isotropic parts of its bearings (rotating-frame
  LTI, one eigenvalue problem per speed), side by side in this process.

    python benchmarks/floquet_map.py            # writes floquet_map.json and floquet_map.md
"""

from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import cProfile  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import pstats  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
RPM = 30.0 / math.pi


def system_on(bearings="scenario"):
    from rotorsim.assembly import assemble
    from rotorsim.elements.bearing import split_isotropic
    from rotorsim.model import Bearing
    from rotorsim.scenario import load

    rotor = load(ROOT / "scenarios" / "general_rotor_real_bearings.toml").rotor
    if bearings == "isotropic":  # the isotropic parts at 15000 rpm, constant
        iso = []
        for b in rotor.bearings:
            K, C, _, _ = split_isotropic(b, 15000 / RPM)
            iso.append(Bearing.isotropic(b.node, K[0, 0], C[0, 0], K[0, 1], C[0, 1]))
        rotor = dataclasses.replace(rotor, bearings=tuple(iso))
    return assemble(rotor)


def timed(function, repeats):
    cpu, result = [], None
    for _ in range(repeats):
        c0 = time.process_time()
        result = function()
        cpu.append(time.process_time() - c0)
    return result, {"repeats": repeats, "cpu_s": cpu, "cpu_median_s": statistics.median(cpu)}


def profile_groups(function):
    """Seconds of one call by part: inclusive times of the parts' functions, nested ones subtracted."""
    prof = cProfile.Profile()
    prof.enable()
    function()
    prof.disable()
    stats = pstats.Stats(prof)
    total = max(v[3] for v in stats.stats.values())  # the outermost call's cumulative time

    def inclusive(*names):
        return sum(v[3] for (file, _, func), v in stats.stats.items() if f"{Path(file).name}:{func}" in names)

    expm = inclusive("floquet.py:expm_batch")
    steps = inclusive("floquet.py:_step_propagators")
    mono = inclusive("floquet.py:monodromy")
    modes = inclusive("floquet.py:floquet_modes")
    eig = inclusive("_decomp.py:eig")  # eigvals calls eig
    model = inclusive("floquet.py:rotating_model")
    parts = {
        "matrix exponentials of the Magnus generators (batched Taylor, 12 products each)": expm,
        "the generators (six fixed matrices per speed, weights per step)": steps - expm,
        "products of the step propagators (Φ(T))": mono - steps,
        "eigenvalues and vectors of the monodromy matrices (LAPACK)": eig,
        "mode frequencies (propagation over the period, FFT)": modes,
        "the rotating-frame model at each speed (bearings at Ω, M⁻¹)": model,
    }
    parts["other (Python, the map's bookkeeping)"] = total - sum(parts.values())
    return {"profiled_total_s": total, "parts_s": parts}


def main(argv=None):
    import numpy as np

    from rotorsim.analysis.stability import stability_map

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=HERE / "floquet_map.json")
    args = parser.parse_args(argv)
    load_start = os.getloadavg()
    speeds = np.linspace(1000.0, 30000.0, 200) / RPM
    periodic = system_on()
    iso = system_on("isotropic")
    data, timing = timed(lambda: stability_map(periodic, speeds, refine=False), args.repeats)
    lti, timing_lti = timed(lambda: stability_map(iso, speeds, refine=False), args.repeats)
    refined, timing_refined = timed(lambda: stability_map(periodic, speeds, refine=True), 1)
    groups = profile_groups(lambda: stability_map(periodic, speeds, refine=False))
    out = {
        "rotor": "Jei & Lee Table 3 (asymmetric) on scenarios/general_rotor_real_bearings.toml",
        "speeds_rpm": [1000.0, 30000.0, 200],
        "method": data["method"],
        "floquet_map": {**timing, "largest_growth_rate_error_per_s": data["convergence"]},
        "floquet_map_refined": {**timing_refined, "regions_rpm": [[a * RPM, b * RPM] for a, b in refined["regions_rad_s"]]},
        "isotropic_parts_lti_map": {**timing_lti, "method": lti["method"]},
        "ratio_floquet_to_lti": timing["cpu_median_s"] / timing_lti["cpu_median_s"],
        "where_the_time_goes": groups,
        "regions_rpm_unrefined": [[a * RPM, b * RPM] for a, b in data["regions_rad_s"]],
        "environment": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "load_average_start": load_start,
            "load_average_end": os.getloadavg(),
            "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        },
    }
    args.out.write_text(json.dumps(out, indent=1))
    inc = groups["parts_s"]
    total = groups["profiled_total_s"]
    md = [
        "## Floquet stability map (asymmetric rotor on anisotropic bearings)",
        "",
        f"The Table 3 rotor on the anisotropic, cross-coupled, speed-dependent bearings of "
        f"`scenarios/general_rotor_real_bearings.toml`, 200 speeds 1000 .. 30000 rpm, `stability_map` "
        f"({data['method']}): `benchmarks/floquet_map.py`, one BLAS thread, load average "
        f"{load_start[0]:.1f} at the start, {out['environment']['load_average_end'][0]:.1f} at the end (2 cores).",
        "",
        "| run | CPU median (s) | note |",
        "|---|---:|---|",
        f"| Floquet map, 200 speeds | {timing['cpu_median_s']:.2f} | growth rates to {data['convergence']:.1e} 1/s (estimated) |",
        f"| same, band edges refined | {timing_refined['cpu_median_s']:.2f} | bands: "
        + ", ".join(f"{a:.0f}-{b:.0f}" for a, b in out["floquet_map_refined"]["regions_rpm"])
        + " rpm |",
        f"| the rotor on the isotropic parts of its bearings (rotating-frame LTI) | {timing_lti['cpu_median_s']:.2f} | "
        f"Floquet / LTI = {out['ratio_floquet_to_lti']:.0f} |",
        "",
        f"Where the time goes (cProfile of one map, {total:.2f} s under the profiler):",
        "",
        "| part | s | share |",
        "|---|---:|---:|",
    ]
    for label, seconds in inc.items():
        md.append(f"| {label} | {seconds:.2f} | {100 * seconds / total:.0f} % |")
    text = "\n".join(md) + "\n"
    args.out.with_suffix(".md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
