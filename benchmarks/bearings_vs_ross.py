"""rotorsim side of the bearings benchmark against ROSS 3.1 (benchmarks/bearings_ross_side.py).

The rotor of vs_ross.py (Table 3 with elements 3 and 4 round) on the bearings of
bearings_ross_side.py: at node 2 anisotropic, cross-coupled stiffness and damping
tabulated against speed (linear interpolation, as ROSS's interpolation="linear"), at node
7 anisotropic and constant.  An axisymmetric rotor on such bearings is time-invariant in the
stationary frame, so rotorsim analyses it there (stationary-frame LTI).  Compared with the
ROSS results of the same run (--ross-json):

1. modal: damped whirl speeds and log decrements (first 8 lateral modes) at 15000 rpm
   (between table points) and 20000 rpm;
2. critical speeds by ROSS's definition (damped 1x crossings of the sorted branches);
3. Campbell: the first 8 whirl speeds at 31 speeds 0 .. 20000 rpm, sorted at each speed;
4. unbalance response: 1e-4 kg m at node 1, 200 speeds 0 .. 20000 rpm, the complex y and z
   amplitudes at nodes 1 and 8 (relative to the peak).

    ~/.cache/rotorsim-ross-venv/bin/python benchmarks/bearings_ross_side.py
    python benchmarks/bearings_vs_ross.py [--ross-json benchmarks/bearings_ross_results.json]

Writes benchmarks/bearings_vs_ross.json and benchmarks/bearings_vs_ross.md.  CPU times are
time.process_time(), medians of repeats, one BLAS thread on both sides.
"""

from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import bearings_ross_side as peer  # noqa: E402  (data only)
import vs_ross  # noqa: E402  (the rotor, measure(), relative())

RPM = 30.0 / math.pi
NAMES = {"kxx": "kyy", "kyy": "kzz", "kxy": "kyz", "kyx": "kzy", "cxx": "cyy", "cyy": "czz", "cxy": "cyz", "cyx": "czy"}


def build_system():
    from rotorsim.assembly import assemble
    from rotorsim.model import Bearing

    table = {NAMES[k]: tuple(v) for k, v in peer.BEARING_TABLE.items() if k != "node"}
    speeds = tuple(s / RPM for s in peer.TABLE_SPEEDS_RPM)
    const = {NAMES[k]: v for k, v in peer.BEARING_CONSTANT.items() if k != "node"}
    bearings = (
        Bearing(peer.BEARING_TABLE["node"] + 1, speeds=speeds, **table),
        Bearing(peer.BEARING_CONSTANT["node"] + 1, **const),
    )
    return assemble(dataclasses.replace(vs_ross.build_rotor(), bearings=bearings))


def run(ross, repeats):
    import numpy as np

    from rotorsim.analysis.critical import damped_crossings
    from rotorsim.analysis.forced import response_sweep
    from rotorsim.analysis.method import formulation, whirl_modes
    from rotorsim.analysis.modal import campbell

    system = build_system()
    count = vs_ross.peer.NUM_LATERAL_MODES
    out = {"method": formulation(system), "analyses": {}}
    rows = []

    def compare(name, rotorsim_call, timing, ross_record, agreement):
        rec = {"rotorsim_call": rotorsim_call, **timing, "agreement": agreement}
        if ross_record:
            rec["ross_call"] = ross_record["ross_call"]
            rec["ross_cpu_median_s"] = ross_record["cpu_median_s"]
        out["analyses"][name] = rec
        rows.append((name, rec))

    for speed_rpm in peer.MODAL_SPEEDS_RPM:
        modes, timing = vs_ross.measure(lambda s=speed_rpm: whirl_modes(system, s / RPM), repeats)
        w = np.abs(modes.stationary_rad_s[:count])
        ld = modes.log_decrements("stationary")[:count]
        agreement = {"whirl_rpm": (w * RPM).tolist(), "log_dec": ld.tolist()}
        r = ross["analyses"]["modal"][str(speed_rpm)] if ross else None
        if r:
            agreement["max_relative_frequency_difference"] = vs_ross.relative(w, r["wd_rad_s"])
            agreement["max_relative_log_dec_difference"] = vs_ross.relative(ld, r["log_dec"])
        compare(f"modal {speed_rpm:.0f} rpm", "whirl_modes(system, speed)", timing, r, agreement)

    crit, timing = vs_ross.measure(lambda: damped_crossings(system, count=count + 1), repeats)
    speeds = np.array([c.speed for c in crit]) * RPM
    agreement = {"speeds_rpm": speeds.tolist(), "whirl": [c.whirl for c in crit]}
    r = ross["analyses"]["critical_speeds"] if ross else None
    if r:
        lateral = np.array([v for v, keep in zip(r["wd_rpm"], r["is_lateral"]) if keep])
        agreement["ross_lateral_rpm"] = lateral.tolist()
        k = min(len(lateral), len(speeds))
        agreement["compared"] = k
        agreement["max_relative_difference"] = vs_ross.relative(speeds[:k], lateral[:k])
        agreement["ross_non_lateral_dropped_rpm"] = [v for v, keep in zip(r["wd_rpm"], r["is_lateral"]) if not keep]
    compare("critical speeds (damped 1x crossings)", "damped_crossings(system, count=9)", timing, r, agreement)

    grid = np.linspace(0.0, peer.MAX_SPEED_RPM / RPM, 31)
    data, timing = vs_ross.measure(lambda: campbell(system, grid, n_modes=count), repeats)
    ours = np.abs(data["stationary_rad_s"])
    agreement = {"tracking": data["tracking"]}
    r = ross["analyses"]["campbell"] if ross else None
    if r:
        ref = np.array(r["wd_rad_s"])
        agreement["max_relative_frequency_difference"] = float(np.max(np.abs(ours - ref) / ref))
        agreement["max_relative_log_dec_difference"] = float(
            np.max(np.abs(data["log_decrements"] - np.array(r["log_dec"])) / np.abs(np.array(r["log_dec"])))
        )
    compare("Campbell, 31 speeds", "campbell(system, speeds, n_modes=8)", timing, r, agreement)

    grid = np.linspace(0.0, peer.MAX_SPEED_RPM / RPM, 200)
    resp, timing = vs_ross.measure(lambda: response_sweep(system, grid, nodes=vs_ross.OUTPUT_NODES, gravity=(0.0, 0.0)), repeats)
    a1, am1 = resp.unbalance_orders[1], resp.unbalance_orders[-1]
    # y + jz = a_1 e^{jθ} + a_−1 e^{−jθ}  ⇔  y = Re(Y e^{jθ}), z = Re(Z e^{jθ}) with Y = a_1 + ā_−1, Z = −j(a_1 − ā_−1)
    Y, Z = a1 + np.conj(am1), -1j * (a1 - np.conj(am1))
    agreement = {"peak_semi_major_m": resp.unbalance.max(axis=0).tolist()}
    r = ross["analyses"]["unbalance_response"] if ross else None
    if r:
        worst = 0.0
        for j, node in enumerate(vs_ross.OUTPUT_NODES):
            n = r["nodes_0based"][f"node{node - 1}"]
            x_ref = np.array(n["x_re"]) + 1j * np.array(n["x_im"])
            y_ref = np.array(n["y_re"]) + 1j * np.array(n["y_im"])
            peak = max(np.abs(x_ref).max(), np.abs(y_ref).max())
            worst = max(worst, float(max(np.abs(Y[:, j] - x_ref).max(), np.abs(Z[:, j] - y_ref).max()) / peak))
        agreement["max_difference_relative_to_peak"] = worst
    compare("unbalance response, 200 speeds", "response_sweep(system, speeds, gravity=(0, 0))", timing, r, agreement)
    return out, rows


def markdown(out, rows) -> str:
    lines = [
        "## Real bearings vs ROSS 3.1 (axisymmetric rotor, anisotropic, cross-coupled, speed-dependent bearings)",
        "",
        "The rotor of the comparison above (Table 3 with elements 3 and 4 round) on bearings ROSS and rotorsim both "
        "model: at node 2 anisotropic, cross-coupled stiffness and damping tabulated at 0, 10000, 20000, 30000 rpm "
        '(linear interpolation; ROSS `interpolation="linear"`), at node 7 anisotropic and constant; '
        "`benchmarks/bearings_ross_side.py` and `benchmarks/bearings_vs_ross.py`. rotorsim's formulation: "
        f"{out['method']}. Ratio = ROSS CPU / rotorsim CPU.",
        "",
        "| analysis | ROSS call | ROSS CPU (s) | rotorsim call | rotorsim CPU (s) | ratio | agreement |",
        "|---|---|---:|---|---:|---:|---|",
    ]
    for name, rec in rows:
        a = rec["agreement"]
        if "max_relative_frequency_difference" in a:
            text = f"whirl speeds {a['max_relative_frequency_difference']:.1e}, log dec {a.get('max_relative_log_dec_difference', float('nan')):.1e} (relative)"
        elif "max_difference_relative_to_peak" in a:
            text = f"complex y, z amplitudes at nodes 1, 8: {a['max_difference_relative_to_peak']:.1e} of the peak"
        elif "max_relative_difference" in a:
            text = f"{a['compared']} lateral speeds: {a['max_relative_difference']:.1e} (ROSS rtol 1e-6; its non-lateral {', '.join(f'{v:.0f}' for v in a['ross_non_lateral_dropped_rpm'])} rpm dropped)"
        else:
            text = "–"
        ross_cpu = rec.get("ross_cpu_median_s")
        ratio = f"{ross_cpu / rec['cpu_median_s']:.1f}" if ross_cpu else "–"
        lines.append(
            f"| {name} | `{rec.get('ross_call', '–')}` | {ross_cpu if ross_cpu is None else f'{ross_cpu:.3g}'} | "
            f"`{rec['rotorsim_call']}` | {rec['cpu_median_s']:.3g} | {ratio} | {text} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ross-json", type=Path, default=HERE / "bearings_ross_results.json")
    parser.add_argument("--out", type=Path, default=HERE / "bearings_vs_ross.json")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    ross = json.loads(args.ross_json.read_text()) if args.ross_json.exists() else None
    out, rows = run(ross, args.repeats)
    out["environment"] = {
        "python": platform.python_version(),
        "load_average": os.getloadavg(),
        "ross": ross and ross.get("ross_version"),
    }
    args.out.write_text(json.dumps(out, indent=1))
    md = markdown(out, rows)
    args.out.with_suffix(".md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
