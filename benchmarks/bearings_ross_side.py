"""ROSS (peer) side of the bearings benchmark: real bearings on an axisymmetric rotor.

The rotor of ``ross_side.py`` (Jei & Lee's Table 3 rotor with elements 3 and 4 made round,
ROSS has no Iy != Iz shaft) on two bearings that ROSS and rotorsim both model:

- node 1 (0-based; rotorsim's node 2): anisotropic, cross-coupled stiffness and damping,
  tabulated against the rotor speed (0, 10000, 20000, 30000 rpm), linear interpolation;
- node 6 (rotorsim's node 7): anisotropic, constant.

Analyses (ROSS call), lateral modes only as in ross_side.py:

1. ``modal``: damped whirl speeds and log decrements at 15000 rpm (between table points)
   and 20000 rpm (``Rotor.run_modal``);
2. ``critical_speeds``: ``Rotor.run_critical_speed(num_modes=20, rtol=1e-6)``;
3. ``campbell``: the first 8 lateral modes of ``run_modal`` at 31 speeds 0 .. 20000 rpm, sorted;
4. ``unbalance_response``: 1e-4 kg m at node 0, 200 speeds 0 .. 20000 rpm
   (``Rotor.run_unbalance_response``), complex x and y amplitudes at nodes 0 and 7.

Run inside the venv of ``setup_ross_env.sh``::

    ~/.cache/rotorsim-ross-venv/bin/python benchmarks/bearings_ross_side.py

Writes benchmarks/bearings_ross_results.json.  Speeds inside are rad/s; keys ending in
_rpm are rpm.  CPU times: ``time.process_time()``, median of repeats, a fresh rotor each
repeat (ROSS memoises run_modal per rotor).
"""

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import ross_side as base  # noqa: E402  (model data and helpers; imports ROSS lazily)

TABLE_SPEEDS_RPM = (0.0, 10000.0, 20000.0, 30000.0)
BEARING_TABLE = {  # 0-based node 1, ROSS names (x, y = rotorsim's y, z)
    "node": 1,
    "kxx": (0.30e8, 0.33e8, 0.36e8, 0.40e8),
    "kyy": (0.45e8, 0.50e8, 0.55e8, 0.60e8),
    "kxy": (0.0, 2.0e5, 4.0e5, 6.0e5),
    "kyx": (0.0, -2.0e5, -4.0e5, -6.0e5),
    "cxx": (1800.0, 1800.0, 1900.0, 2000.0),
    "cyy": (2500.0, 2400.0, 2300.0, 2200.0),
    "cxy": (0.0, 50.0, 100.0, 150.0),
    "cyx": (0.0, -50.0, -100.0, -150.0),
}
BEARING_CONSTANT = {"node": 6, "kxx": 0.25e8, "kyy": 0.40e8, "cxx": 1800.0, "cyy": 1200.0}
MODAL_SPEEDS_RPM = (15000.0, 20000.0)
MAX_SPEED_RPM = 20000.0


def build_rotor(rs, np):
    material = rs.Material(name="JeiLee_steel", rho=base.DENSITY, E=base.YOUNG_MODULUS, G_s=base.SHEAR_MODULUS)
    shaft = [
        rs.ShaftElement(
            L=length, idl=0.0, odl=diameter, material=material, shear_effects=True, rotary_inertia=True, gyroscopic=True
        )
        for length, diameter in zip(base.ELEMENT_LENGTHS, base.ELEMENT_OUTER_DIAMETERS, strict=True)
    ]
    disks = [rs.DiskElement(n=d["node"], m=d["mass"], Id=d["Id"], Ip=d["Ip"]) for d in base.DISKS]
    speeds = np.array(TABLE_SPEEDS_RPM) * np.pi / 30.0
    table = {k: np.array(v) for k, v in BEARING_TABLE.items() if k != "node"}
    bearings = [
        rs.BearingElement(n=BEARING_TABLE["node"], speed=speeds, interpolation="linear", **table),
        rs.BearingElement(n=BEARING_CONSTANT["node"], **{k: v for k, v in BEARING_CONSTANT.items() if k != "node"}),
    ]
    return rs.Rotor(shaft, disks, bearings)


def measure(rs, np, analysis, repeats):
    cpu, wall, result = [], [], None
    for _ in range(repeats):
        rotor = build_rotor(rs, np)
        c0, w0 = time.process_time(), time.perf_counter()
        result = analysis(rotor)
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return result, {
        "repeats": repeats,
        "cpu_s": cpu,
        "cpu_median_s": statistics.median(cpu),
        "wall_median_s": statistics.median(wall),
    }


def lateral(np, rotor, modal, count):
    rows = [r for r in base.modal_table(np, rotor, modal) if r["is_lateral"]][:count]
    return {k: [r[k] for r in rows] for k in ("wd_rad_s", "log_dec", "whirl")}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=HERE / "bearings_ross_results.json")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ[variable] = "1"
    import numpy as np
    import ross as rs

    base.warm_up(np, rs)
    out = {"ross_version": rs.__version__, "table_speeds_rpm": list(TABLE_SPEEDS_RPM), "analyses": {}}
    modal = {}
    for speed_rpm in MODAL_SPEEDS_RPM:
        w = speed_rpm * np.pi / 30.0
        result, timing = measure(rs, np, lambda rotor, w=w: rotor.run_modal(w, num_modes=24), args.repeats)
        modal[str(speed_rpm)] = {**lateral(np, build_rotor(rs, np), result, base.NUM_LATERAL_MODES), **timing,
                                 "ross_call": "rotor.run_modal(speed, num_modes=24)"}  # fmt: skip
    out["analyses"]["modal"] = modal
    crit, timing = measure(rs, np, lambda rotor: rotor.run_critical_speed(num_modes=20, rtol=1e-6), args.repeats)
    whirl = [None if w is None else str(w) for w in crit.whirl_direction]
    out["analyses"]["critical_speeds"] = {
        "ross_call": "rotor.run_critical_speed(num_modes=20, rtol=1e-6)",
        **timing,
        "wd_rpm": [float(v) for v in crit.wd("RPM")],
        "whirl": whirl,
        "is_lateral": [w in ("Forward", "Backward", "Mixed") for w in whirl],
    }
    speeds = np.linspace(0.0, MAX_SPEED_RPM * np.pi / 30.0, 31)

    def campbell(rotor):
        return [rotor.run_modal(w, num_modes=24) for w in speeds]

    results, timing = measure(rs, np, campbell, 1)
    rotor = build_rotor(rs, np)
    out["analyses"]["campbell"] = {
        "ross_call": "rotor.run_modal(speed, num_modes=24) at each of 31 speeds",
        **timing,
        "speeds_rpm": (speeds * 30 / np.pi).tolist(),
        "wd_rad_s": [lateral(np, rotor, m, base.NUM_LATERAL_MODES)["wd_rad_s"] for m in results],
        "log_dec": [lateral(np, rotor, m, base.NUM_LATERAL_MODES)["log_dec"] for m in results],
    }
    speeds = np.linspace(0.0, MAX_SPEED_RPM * np.pi / 30.0, 200)
    response, timing = measure(
        rs,
        np,
        lambda rotor: rotor.run_unbalance_response(base.UNBALANCE_NODE, base.UNBALANCE_MAGNITUDE, 0.0, speeds),
        args.repeats,
    )
    nodes = {}
    for node in base.RESPONSE_NODES:
        x, y = response.forced_resp[6 * node], response.forced_resp[6 * node + 1]
        nodes[f"node{node}"] = {
            "x_re": x.real.tolist(),
            "x_im": x.imag.tolist(),
            "y_re": y.real.tolist(),
            "y_im": y.imag.tolist(),
        }
    out["analyses"]["unbalance_response"] = {
        "ross_call": "rotor.run_unbalance_response(0, 1e-4, 0, speeds)",
        **timing,
        "speeds_rpm": (speeds * 30 / np.pi).tolist(),
        "nodes_0based": nodes,
    }
    args.out.write_text(json.dumps(out, indent=1))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
