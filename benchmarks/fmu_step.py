"""Per-step cost of the rotor FMU against calling the stepper directly; real-time factors at 1 ms.

    OPENBLAS_NUM_THREADS=1 python benchmarks/fmu_step.py [--repeats 5] [--steps 1000] [--direct-only]

For the general rotor (fmu/scenarios/general_rotor_runup.toml), full (r = 0) and reduced
(r = 6 modes per plane), in three drives: constant speed (kinematic, Ω̇ = 0: the cached
exact transition), a kinematic ramp and the torque drive (Ω̇ ≠ 0: Magnus sub-steps).
Each cell is the median of ``--repeats`` runs of ``--steps`` steps of 1 ms:

* direct: RotorStepper.step + outputs() in this process, a new stepper per run (its first
  direct step and speed fit are in the time); also after 20 untimed steps of the same
  stepper (without them; a reduced model's basis refreshes and their refits stay in);
* FMU: FMPy's FMU2Slave, per step one setReal of the drive input, doStep, one getReal
  of every output (12 values), the way an importer uses it;
* solve_ivp: the stepper's previous per-step solve_ivp call (method="solve_ivp").

Real-time factor = 1 ms / (wall time per step).  Writes benchmarks/fmu_results.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SCENARIO = ROOT / "fmu" / "scenarios" / "general_rotor_runup.toml"
H = 1e-3
DRIVES = {
    "constant 300 rad/s": ("kinematic", lambda k: (300.0, 0.0)),
    "ramp 200 rad/s + 150 rad/s²": ("kinematic", lambda k: (200.0 + 150.0 * k * H, 150.0)),
    "torque 1200 N m": ("torque", None),
}


def direct(system, sc, modes, drive, profile, steps, method="exact", warm=0):
    """Wall time per step of ``steps`` steps of a new stepper, after ``warm`` untimed steps of the same one."""
    from rotorsim.simulate import Force, Loads
    from rotorsim.stepper import RotorStepper

    st = RotorStepper(
        system,
        modes=modes,
        loads=Loads(gravity=sc.gravity, forces=(Force(4),)),
        drive=drive,
        load_viscous=1.0,
        sensor_nodes=(1, 4, 8),
        method=method,
    )
    st.reset(200.0 if drive == "kinematic" else 100.0, drive_torque=1200.0)
    for k in range(warm + steps):
        if k == warm:
            t0 = time.perf_counter()
        if drive == "torque":
            st.step(H, drive_torque=1200.0)
        else:
            speed, accel = profile(k)
            st.step(H, speed=speed, acceleration=accel)
        st.outputs()
    return (time.perf_counter() - t0) / steps


def via_fmu(fmu_path, unzipped, md, modes, drive, profile, steps):
    """Steps of the FMU built for ``drive`` (the drive is chosen at build time, rotorsim.fmuspec)."""
    from fmpy.fmi2 import FMU2Slave

    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.setInteger([vr["modes"]], [modes])
    if drive == "torque":
        s.setReal([vr["initial_speed"], vr["load_viscous"]], [100.0, 1.0])
    else:
        s.setReal([vr["speed"]], [200.0])
    s.enterInitializationMode()
    s.exitInitializationMode()
    t = 0.0
    t0 = time.perf_counter()
    for k in range(steps):
        if drive == "torque":
            s.setReal([vr["drive_torque"]], [1200.0])
        else:
            s.setReal([vr["speed"], vr["acceleration"]], list(profile(k)))
        s.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        t += H
        s.getReal(outs)
    wall = (time.perf_counter() - t0) / steps
    s.terminate()
    s.freeInstance()
    return wall


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "fmu_results.md")
    p.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "stepper.json")
    p.add_argument("--direct-only", action="store_true", help="the stepper alone: no FMU build, no FMPy")
    args = p.parse_args(argv)

    from rotorsim.assembly import assemble
    from rotorsim.scenario import load

    sc = load(SCENARIO)
    system = assemble(sc.rotor)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        fmus = {}
        if not args.direct_only:
            from fmpy import extract, read_model_description

            from rotorsim.fmubuild import build_fmu

            for drive in sorted({d for d, _ in DRIVES.values()}):  # one FMU per drive (chosen at build time)
                fmu = build_fmu(SCENARIO, Path(tmp) / f"Rotor_{drive}.fmu", drive=drive)
                fmus[drive] = fmu, read_model_description(fmu), extract(fmu)
        for modes in (6, 0):
            for name, (drive, profile) in DRIVES.items():
                steps = args.steps if modes else max(200, args.steps // 4)
                direct(system, sc, modes, drive, profile, 20)  # warm-up: imports, first fits
                d = statistics.median(direct(system, sc, modes, drive, profile, steps) for _ in range(args.repeats))
                # The same after 20 untimed steps of the same stepper: without its first direct step and fit
                # (the basis refreshes of a reduced model stay in).
                w = statistics.median(direct(system, sc, modes, drive, profile, steps, warm=20) for _ in range(args.repeats))
                f = None
                if not args.direct_only:
                    fmu, md, unzipped = fmus[drive]
                    f = statistics.median(via_fmu(fmu, unzipped, md, modes, drive, profile, steps) for _ in range(args.repeats))
                ivp_steps = max(50, steps // 10)
                s = statistics.median(
                    direct(system, sc, modes, drive, profile, ivp_steps, "solve_ivp") for _ in range(max(1, args.repeats // 2))
                )
                rows.append((modes, name, d, f, s, w))
                shown = "" if f is None else f", FMU {f * 1e6:.0f} us"
                print(
                    f"r={modes} {name}: direct {d * 1e6:.0f} us (after the first fit {w * 1e6:.0f} us){shown}, "
                    f"solve_ivp {s * 1e6:.0f} us",
                    flush=True,
                )
    record = {
        "scenario": str(SCENARIO.relative_to(ROOT)),
        "steps": args.steps,
        "repeats": args.repeats,
        "timer": "time.perf_counter, wall per 1 ms step incl. outputs(), median of the repeats; direct_us: a new "
        "stepper (its first direct step and fit included), direct_after_first_fit_us: after 20 untimed steps",
        "load_average": os.getloadavg(),
        "rows": [
            {
                "modes": modes,
                "drive": name,
                "direct_us": d * 1e6,
                "real_time_factor_direct": H / d,
                "direct_after_first_fit_us": w * 1e6,
                "fmu_us": None if f is None else f * 1e6,
                "solve_ivp_us": s * 1e6,
            }
            for modes, name, d, f, s, w in rows
        ],
    }
    args.json.write_text(json.dumps(record, indent=1) + "\n")
    if args.direct_only:
        print(f"wrote {args.json}")
        return 0
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    lines = [
        "# Rotor FMU: per-step cost and real-time factor (1 ms communication step)",
        "",
        f"`python benchmarks/fmu_step.py --repeats {args.repeats} --steps {args.steps}`, OPENBLAS_NUM_THREADS={threads}, "
        f"{os.cpu_count()} cores, Python {sys.version.split()[0]}; general rotor (8 nodes, 32 DOFs), sensors at nodes 1, 4, 8, "
        "one force input. Median of the repeats; wall time per 1 ms step.",
        "",
        "| model | drive | direct stepper (µs) | FMU via FMPy (µs) | FMU overhead (µs) | real-time factor, FMU | solve_ivp per step (µs) |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for modes, name, d, f, s, _ in rows:
        model = f"reduced r = {modes}" if modes else "full"
        lines.append(f"| {model} | {name} | {d * 1e6:.0f} | {f * 1e6:.0f} | {(f - d) * 1e6:.0f} | {H / f:.1f}× | {s * 1e6:.0f} |")
    lines += [
        "",
        "Direct = `RotorStepper.step` + `outputs()`; FMU = setReal of the inputs, doStep, getReal of the 12 outputs through "
        'FMPy and pythonfmu; solve_ivp = the per-step `solve_ivp` path (`method="solve_ivp"`, rtol 1e-8). '
        "Constant speed uses the cached exact transition; ramp and torque use 4th-order Magnus step maps interpolated in "
        "the speed (docs/time-integration.md), fitted once per held input.",
    ]
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
