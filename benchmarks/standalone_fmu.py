"""The standalone FMU's real-time factors, side by side with the pythonfmu FMU and `rotorsim simulate`.

    python benchmarks/standalone_fmu.py [--repeats 3] [--steps 1000]

The general rotor of fmu/scenarios/general_rotor_runup.toml (Table 3, 32 DOFs), reduced
(6 modes per plane) and full, gravity on, one force input; three drives: constant 300 rad/s,
a kinematic ramp 200 rad/s + 150 rad/s², the torque drive (1200 N m from 100 rad/s); steps of
1 ms and 0.1 ms.  In one run, per cell the median over ``--repeats`` of the CPU time per step (the machine is
shared: CPU time is the cost whatever else runs; wall time on an idle core is the same):

* standalone, C host: tests/fmu_hosts/standalone_host.c (no Python in the process) calls
  setReal (ramp), doStep and getReal of every output, as an importer does;
* standalone, FMPy: the same FMU through FMPy's FMU2Slave (Python's per-call cost included);
* pythonfmu FMU, FMPy: the FMU of `rotorsim fmu` (rotorsim's Python engine) the same way;
* simulate: `rotorsim.simulate.simulate` of the same case sampled every step (CPU / samples);
* floor: a bare x <- Phi x of the state's size with the FMU's own step kernel
  (benchmarks/standalone_floor.c), and the constant-speed step's product with its load columns.

Real-time factor = step / (CPU time per step).  Writes benchmarks/standalone_results.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SCENARIO = ROOT / "fmu" / "scenarios" / "general_rotor_runup.toml"
HOST = ROOT / "tests" / "fmu_hosts" / "standalone_host.c"
C_DIR = ROOT / "rotorsim" / "standalone" / "c"
DRIVES = {
    "constant 300 rad/s": ("kinematic", {"speed": 300.0, "acceleration": 0.0}, None),
    "ramp 200 rad/s + 150 rad/s²": ("kinematic", {"speed": 200.0, "acceleration": 150.0}, 150.0),
    "torque 1200 N m from 100 rad/s": ("torque", {"initial_speed": 100.0, "drive_torque": 1200.0}, None),
}


def sh(*args, **kw) -> str:
    run = subprocess.run([str(a) for a in args], capture_output=True, text=True, **kw)
    if run.returncode != 0:
        raise RuntimeError(f"{args[0]} failed: {run.stderr[-2000:]}")
    return run.stdout


def compile_tools(tmp: Path) -> tuple[Path, Path]:
    import fmpy

    host, floor = tmp / "host", tmp / "floor"
    sh("gcc", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o", host, HOST, "-ldl", "-lm")
    sh(
        "gcc",
        "-std=c99",
        "-O3",
        "-D_POSIX_C_SOURCE=199309L",
        f"-I{C_DIR}",
        "-o",
        floor,
        ROOT / "benchmarks" / "standalone_floor.c",
        C_DIR / "rs_linalg.c",
        "-lm",
    )
    return host, floor


def standalone_c(host, unzipped, modes, params, ramp, h, steps, repeats) -> float:
    args = [
        host,
        "time",
        unzipped,
        steps,
        h,
        repeats,
        f"modes={modes}",
        "node4.force_y=100",
        *(f"{k}={v}" for k, v in params.items()),
    ]
    if ramp is not None:
        args.append(f"ramp={ramp}")
    return float(sh(*args).split()[-1]) * 1e-9


def via_fmpy(fmu, modes, params, ramp, h, steps, repeats, drive) -> float:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    unz = extract(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    times = []
    for _ in range(repeats):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unz, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.setInteger([vr["modes"]], [modes])
        if "drive" in vr:  # a pythonfmu FMU that still chooses its drive at run time
            s.setString([vr["drive"]], [drive])
        for k, v in params.items():
            if k in vr:
                s.setReal([vr[k]], [v])
        s.setReal([vr["node4.force_y"]], [100.0])
        s.enterInitializationMode()
        s.exitInitializationMode()
        t0 = time.process_time()
        for k in range(steps):
            if ramp is not None:
                s.setReal([vr["speed"], vr["acceleration"]], [params["speed"] + ramp * k * h, ramp])
            s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            s.getReal(outs)
        times.append((time.process_time() - t0) / steps)
        s.terminate()
        s.freeInstance()
    return statistics.median(times)


def via_simulate(modes, params, ramp, h, steps, repeats, drive) -> float:
    from rotorsim.assembly import assemble
    from rotorsim.profiles import SpeedTable, TorqueDrive
    from rotorsim.scenario import load
    from rotorsim.simulate import Force, Loads, simulate

    sc = load(SCENARIO)
    system = assemble(sc.rotor)
    if drive == "torque":
        kin = TorqueDrive(params["drive_torque"], 0.0, 1.0, 0.0, initial_speed=params["initial_speed"])
    elif ramp is None:
        kin = SpeedTable.constant(params["speed"])
    else:
        kin = SpeedTable((0.0, steps * h), (params["speed"], params["speed"] + ramp * steps * h))
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        simulate(
            system,
            kin,
            steps * h,
            sample_rate=1.0 / h,
            modes=modes,
            loads=Loads(gravity=sc.gravity, forces=(Force(4, 100.0, 0.0),)),
            nodes=(1, 4, 8),
        )
        times.append((time.process_time() - t0) / steps)
    return statistics.median(times)


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def build_pythonfmu(tmp: Path, drive: str) -> Path:
    from rotorsim.fmubuild import build_fmu

    try:
        return build_fmu(SCENARIO, tmp / f"Py_{drive}.fmu", drive=drive)
    except TypeError:  # before the build-time drive: one FMU, drive set at run time
        return build_fmu(SCENARIO, tmp / f"Py_{drive}.fmu")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--skip-python", action="store_true", help="only the standalone FMU and the floor")
    args = ap.parse_args()
    from rotorsim.standalone import build_standalone_fmu

    load_start = os.getloadavg()
    rows = []
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        host, floor = compile_tools(tmp)
        fmus, unz, py = {}, {}, {}
        for drive in ("kinematic", "torque"):
            t0 = time.process_time() + _children_cpu()
            fmus[drive] = build_standalone_fmu(SCENARIO, tmp / f"SA_{drive}.fmu", drive=drive)
            build_s = time.process_time() + _children_cpu() - t0  # the compiler runs in a child process
            unz[drive] = tmp / f"SA_{drive}"
            with zipfile.ZipFile(fmus[drive]) as z:
                z.extractall(unz[drive])
            if not args.skip_python:
                py[drive] = build_pythonfmu(tmp, drive)
        for modes, label in ((6, "reduced r = 6"), (0, "full")):
            n = 12 if modes else 32
            R, S = 2 * n, 2 * n + 1 + 2 * 4
            fl = sh(floor, R, S, 20000, 5).split()
            floor_s, floor_step_s = float(fl[0]) * 1e-9, float(fl[1]) * 1e-9
            for h in (1e-3, 1e-4):
                steps = args.steps
                for name, (drive, params, ramp) in DRIVES.items():
                    c = standalone_c(host, unz[drive], modes, params, ramp, h, steps, args.repeats)
                    f = via_fmpy(fmus[drive], modes, params, ramp, h, steps, args.repeats, drive)
                    p = s = None
                    if not args.skip_python:
                        p_steps = steps if (modes or h == 1e-3) else steps // 4
                        p = via_fmpy(py[drive], modes, params, ramp, h, p_steps, max(1, args.repeats - 1), drive)
                        s = via_simulate(modes, params, ramp, h, steps, max(1, args.repeats - 1), drive)
                    rows.append(
                        {
                            "model": label,
                            "h": h,
                            "drive": name,
                            "standalone_c": c,
                            "standalone_fmpy": f,
                            "pythonfmu": p,
                            "simulate": s,
                            "floor": floor_s,
                            "floor_step": floor_step_s,
                            "state": R,
                        }
                    )
                    print(json.dumps(rows[-1]), flush=True)
    write(rows, args, load_start, os.getloadavg(), build_s)


def write(rows, args, load_start, load_end, build_s) -> None:
    def us(x):
        return "–" if x is None else f"{1e6 * x:.2f}"

    def rtf(h, x):
        if x is None:
            return "–"
        r = h / x
        return f"{r:,.0f}×" if r >= 10 else f"{r:.2g}×"

    lines = [
        "# Standalone FMU: real-time factors, side by side (one run)",
        "",
        f"`python benchmarks/standalone_fmu.py --repeats {args.repeats} --steps {args.steps}`; {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores shared with other work, load average {load_start[0]:.1f} at the start and {load_end[0]:.1f} at the end "
        f"(a load above the core count slows every column alike: compare ratios). Python {platform.python_version()}, "
        f"gcc -O3; the general rotor (Table 3, 32 DOFs), gravity on, one force input; medians of the CPU time per step "
        f"(setReal of the inputs, doStep, getReal of the 12 outputs). Build of one standalone FMU: {build_s:.1f} s of CPU "
        "(Python and the C compiler).",
        "",
        "| model | step | drive | standalone, C host: µs (RTF) | standalone, FMPy: µs (RTF) | pythonfmu FMU, FMPy: µs (RTF) | simulate(): µs per sample (RTF) | matvec floor: µs | standalone C / floor |",
        "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        h = r["h"]
        lines.append(
            f"| {r['model']} | {h * 1e3:g} ms | {r['drive']} | {us(r['standalone_c'])} ({rtf(h, r['standalone_c'])}) | "
            f"{us(r['standalone_fmpy'])} ({rtf(h, r['standalone_fmpy'])}) | {us(r['pythonfmu'])} ({rtf(h, r['pythonfmu'])}) | "
            f"{us(r['simulate'])} ({rtf(h, r['simulate'])}) | {us(r['floor'])} | {r['standalone_c'] / r['floor']:.1f} |"
        )
    lines += [
        "",
        "RTF = real-time factor (step / CPU time per step; on an idle core the wall time is the same). Floor: x ← Φ x of the state's size (24 reduced, 64 full) with "
        "the FMU's own step kernel, compiled from the same source in the same run; the constant-speed step multiplies the "
        "state and its 9 load columns (1, gravity and force cos/sin terms), which is the floor's product widened by the "
        "load columns, plus the outputs. While the speed changes, a step interpolates tabulated transitions (6 products "
        "reduced, 8 full) and the time includes building the table entries (one per 30 rad/s reduced, 80 rad/s "
        "full, and 6 again after each basis refresh of the reduced model) — see docs/standalone-fmu.md.",
        "",
    ]
    out = ROOT / "benchmarks" / "standalone_results.md"
    out.write_text("\n".join(lines), encoding="utf-8")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
