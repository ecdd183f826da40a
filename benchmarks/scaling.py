"""Scaling with the mesh: the analyses of benchmarks/vs_ross.py on a uniform asymmetric shaft.

The shaft is the uniform asymmetric shaft of Jei & Lee, Sec. 6 (ℓ = 1.5 m, A = 0.01131 m²,
Iy = 0.8482e-5 m⁴, Iz = 0.1188e-4 m⁴, rotary inertia on, shear off, bearings 0.2089e8 and
0.4178e8 N/m at the ends), here with bearing damping 0.18e4 N s/m (so that responses
settle) and a distributed mass eccentricity of 10 µm along Y (the unbalance).  It is two
user elements (nodes 1, 2 = midspan, 3) meshed with n/2 finite elements each, for
n = 10 .. 20000 (44 .. 80004 DOFs); the analyses of every mode (dense) stop at small meshes.

Each analysis runs in a fresh process per mesh (so that its memory is its own): CPU time
(time.process_time; the median of 3 runs when a run is under a second, one run
otherwise), whether any dense n × n matrix was made (System.M etc. on access), the peak resident
memory of the process and its growth during the analysis, and the exponent p of
time ∝ n^p fitted over n ≥ 50 (the sizes where fixed costs no longer dominate).
Analyses whose cost grows too fast for the time budget stop at a smaller mesh.

    python benchmarks/scaling.py [--sizes 10,20,50,100,200,400] [--out benchmarks/scaling.json]
"""

from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

SIZES = (10, 20, 50, 100, 200, 400, 1000, 2000, 5000, 10000, 20000)
SPEED_RPM = 15000.0  # Table 1's speed; stable (between the 2nd and 3rd pairs of critical speeds)
RPM = 30.0 / math.pi
MARKER = "SCALING_RESULT "

#: name -> (description, largest mesh it runs on)
ANALYSES = {
    "assemble": ("assemble(rotor): sparse M, C, G, K, D, N, H", 20000),
    "modal_lowest": ("lowest_modes(system, 15000 rpm, 10): the 10 lowest whirl speeds", 20000),
    "modal_all_dense": ("whirl(system, 15000 rpm): every mode, dense eig of the 2n state matrix", 100),
    "critical_lowest": ("lowest_critical_speeds(system, 8)", 20000),
    "critical_all_dense": ("critical_speeds(system): every root, dense QZ", 100),
    "campbell": ("campbell(system, 31 speeds 0-15000 rpm, n_modes=8)", 2000),
    "unbalance": ("response_sweep(system, 200 speeds, nodes=(2,), gravity=(0, 0))", 2000),
    "time_reduced": ("1 s at 15000 rpm from rest: simulate(), 10 modes/plane, default (exact transition)", 20000),
    "time_stepper_reduced": ("same, RotorStepper, 10 modes/plane, 1 ms steps", 20000),
    "time_stepper_full": ("same, RotorStepper, full model, 1 ms steps", 100),
    "time_full": ("same, simulate(), full model, default (exact transition)", 200),
    "run_up_reduced": ("run-up 0-15000 rpm in 2 s from rest: simulate(), 10 modes/plane, default (Magnus maps)", 20000),
    "pipeline": ("assemble + 10 lowest whirl speeds + the reduced run-up above, in one process", 20000),
}


def uniform_shaft(n: int):
    from rotorsim.model import Bearing, Material, ModelOptions, Rotor, ShaftElement

    material = Material("steel", 2.078e11, 7806.0, 0.3)
    half = ShaftElement(
        length=0.75,
        area=0.01131,
        Iy=0.8482e-5,
        Iz=0.1188e-4,
        material=material,
        shear_factor=0.85,  # unused: shear off
        eccentricity=(1e-5, 0.0, 1e-5, 0.0),
        subdivisions=n // 2,
    )
    bearings = (Bearing.isotropic(1, 0.2089e8, 0.18e4), Bearing.isotropic(3, 0.4178e8, 0.18e4))
    return Rotor((half, half), (), bearings, ModelOptions(rotary_inertia=True, shear=False))


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _analysis(name: str, system):
    """A zero-argument callable running the analysis on ``system``."""
    import numpy as np

    from rotorsim.analysis.critical import critical_speeds, lowest_critical_speeds
    from rotorsim.analysis.forced import response_sweep
    from rotorsim.analysis.modal import campbell, lowest_modes, whirl
    from rotorsim.assembly import assemble
    from rotorsim.profiles import SpeedTable
    from rotorsim.simulate import Loads, SolverSettings, simulate
    from rotorsim.stepper import RotorStepper

    speed = SPEED_RPM / RPM
    loads = Loads(gravity=(0.0, 0.0))

    def sim(kinematics, duration, modes, rtol):
        return lambda: simulate(
            system, kinematics, duration, modes=modes, loads=loads, solver=SolverSettings(rtol=rtol), initial="rest", nodes=(2,)
        )

    def pipeline():
        fresh = assemble(system.rotor)
        lowest_modes(fresh, speed, 10)
        simulate(
            fresh,
            SpeedTable.ramp(0.0, speed, speed / 2.0),
            2.0,
            modes=10,
            loads=loads,
            solver=SolverSettings(rtol=1e-7),
            initial="rest",
            nodes=(2,),
        )

    def stepper(modes):
        def run():
            s = RotorStepper(system, modes=modes, loads=loads, sensor_nodes=(2,))
            s.reset(speed=speed, initial="rest")
            for _ in range(1000):
                s.step(1e-3, speed=speed)
                s.outputs()

        return run

    table = {
        "assemble": lambda: assemble(system.rotor),  # (the first one, before timing, set the memory)
        "modal_lowest": lambda: lowest_modes(system, speed, 10),
        "modal_all_dense": lambda: whirl(system, speed),
        "critical_lowest": lambda: lowest_critical_speeds(system, 8),
        "critical_all_dense": lambda: critical_speeds(system),
        "campbell": lambda: campbell(system, np.linspace(0.0, speed, 31), n_modes=8),
        "unbalance": lambda: response_sweep(system, np.linspace(0.0, speed, 200), nodes=(2,), gravity=(0.0, 0.0)),
        "time_reduced": sim(SpeedTable.constant(speed), 1.0, 10, 1e-8),
        "time_stepper_reduced": stepper(10),
        "time_stepper_full": stepper(0),
        "time_full": sim(SpeedTable.constant(speed), 1.0, 0, 1e-8),
        "run_up_reduced": sim(SpeedTable.ramp(0.0, speed, speed / 2.0), 2.0, 10, 1e-7),
        "pipeline": pipeline,
    }
    return table[name]


def child(n: int, name: str) -> None:
    from rotorsim.assembly import assemble

    rotor = uniform_shaft(n)
    if name in ("assemble", "pipeline"):  # memory from before the System exists
        rss_before = _rss_bytes()
        system = assemble(rotor)
        run = _analysis(name, system)
    else:
        system = assemble(rotor)
        run = _analysis(name, system)
        rss_before = _rss_bytes()
    cpu, wall = [], []
    for _ in range(3):
        c0, w0 = time.process_time(), time.perf_counter()
        run()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
        if cpu[0] >= 1.0:
            break
    dense = [k for k in system.__dict__ if k.startswith("_dense_")]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    record = {
        "elements": n,
        "ndof": system.ndof,
        "analysis": name,
        "cpu_s": cpu,
        "cpu_median_s": statistics.median(cpu),
        "wall_median_s": statistics.median(wall),
        "dense_matrices_made": dense,
        "peak_rss_MB": peak / 2**20,
        "rss_before_MB": rss_before / 2**20,
        "rss_growth_MB": max(0.0, peak - rss_before) / 2**20,
    }
    print(MARKER + json.dumps(record), flush=True)


def exponent(points):
    """Least-squares slope of log(time) against log(n) over n ≥ 50 (all points if fewer than 2)."""
    import numpy as np

    chosen = [(n, t) for n, t in points if n >= 50] or points
    if len(chosen) < 2:
        chosen = points
    if len(chosen) < 2:
        return None
    x, y = np.log([n for n, _ in chosen]), np.log([t for _, t in chosen])
    return float(np.polyfit(x, y, 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default=",".join(map(str, SIZES)))
    ap.add_argument("--only", default="", help="comma-separated analyses (default all)")
    ap.add_argument("--out", default=str(HERE / "scaling.json"))
    ap.add_argument("--child", nargs=2, metavar=("ELEMENTS", "ANALYSIS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(int(args.child[0]), args.child[1])
        return
    sizes = [int(s) for s in args.sizes.split(",")]
    names = [s for s in args.only.split(",") if s] or list(ANALYSES)
    rows = []
    for name in names:
        description, largest = ANALYSES[name]
        for n in sizes:
            if n > largest:
                continue
            done = subprocess.run([sys.executable, __file__, "--child", str(n), name], capture_output=True, text=True, check=True)
            line = [x for x in done.stdout.splitlines() if x.startswith(MARKER)][-1]
            record = json.loads(line[len(MARKER) :])
            rows.append(record)
            print(
                f"[scaling] {name:22s} n={n:5d}  {record['cpu_median_s']:8.3f} s  peak {record['peak_rss_MB']:7.1f} MB",
                file=sys.stderr,
                flush=True,
            )
    summary = {}
    for name in names:
        points = [(r["elements"], r["cpu_median_s"]) for r in rows if r["analysis"] == name]
        summary[name] = {"description": ANALYSES[name][0], "largest_mesh": ANALYSES[name][1], "time_exponent": exponent(points)}
    out = {
        "model": "uniform asymmetric shaft of Jei & Lee Sec. 6, 2 user elements meshed n/2 each; bearing damping 0.18e4 N s/m; eccentricity 10 um",
        "speed_rpm": SPEED_RPM,
        "sizes": sizes,
        "rows": rows,
        "summary": summary,
    }
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
