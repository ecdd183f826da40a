"""Co-simulation example: the drive FMU runs the rotor FMU up through its first critical speeds (libcosim).

    python fmu/cosim_runup.py [--rotor Rotor.fmu] [--drive Drive.fmu] [--stop 3.0] [--csv runup.csv]

Builds the two FMUs if they are not given (rotorsim.fmubuild), connects them

    drive.drive_torque -> rotor.drive_torque      rotor.spin_speed -> drive.speed

and runs them with libcosim (libcosimpy; times in integer nanoseconds) at a 1 ms
communication step.  Prints a JSON summary (last line); ``--csv`` writes the samples.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
RPM = 30.0 / math.pi
CHANNELS = ("spin_speed", "node1.y", "node1.z", "node4.y", "node4.z", "node8.y", "node8.z")


def variables(execution, index) -> dict:
    """name -> value reference of one slave."""
    return {v.name.decode(): v.reference for v in execution.slave_variables(index)}


def run(rotor: Path, drive: Path, stop: float = 3.0, step: float = 1e-3, setpoint: float = 450.0, rate: float = 150.0) -> dict:
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    step_ns = int(round(step * 1e9))  # libcosim steps in integer nanoseconds
    execution = CosimExecution.from_step_size(step_size=step_ns)
    r = execution.add_local_slave(CosimLocalSlave(fmu_path=str(rotor), instance_name="rotor"))
    d = execution.add_local_slave(CosimLocalSlave(fmu_path=str(drive), instance_name="drive"))
    rv, dv = variables(execution, r), variables(execution, d)
    if "drive_torque" not in rv:
        raise ValueError(f"{rotor} is not a torque-drive rotor FMU: build it with `rotorsim fmu SCENARIO --drive torque`")
    execution.real_initial_value(d, dv["setpoint"], setpoint)
    execution.real_initial_value(d, dv["setpoint_rate"], rate)
    execution.connect_real_variables(d, dv["drive_torque"], r, rv["drive_torque"])
    execution.connect_real_variables(r, rv["spin_speed"], d, dv["speed"])
    count = int(round(stop / step))
    observer = CosimObserver.create_time_series(buffer_size=count + 10)
    execution.add_observer(observer)
    for name in CHANNELS:
        observer.start_time_series(r, rv[name], CosimVariableType.REAL)
    for name in ("speed_setpoint", "drive_torque"):
        observer.start_time_series(d, dv[name], CosimVariableType.REAL)
    if not execution.simulate_until(target_time=count * step_ns):
        raise RuntimeError("libcosim stopped before the end time (see the FMUs' log messages)")
    series = {}
    for index, names in ((r, CHANNELS), (d, ("speed_setpoint", "drive_torque"))):
        refs = rv if index == r else dv
        for name in names:
            times, _, values = observer.time_series_real_samples(index, refs[name], from_step=0, sample_count=count + 5)
            series[name] = list(values)
            series["t"] = [t * 1e-9 for t in times]
    return series


def summary(series: dict) -> dict:
    n = min(len(v) for v in series.values())
    speed = series["spin_speed"][:n]
    radius = {k: [math.hypot(y, z) for y, z in zip(series[f"node{k}.y"][:n], series[f"node{k}.z"][:n])] for k in (1, 4, 8)}
    peaks = {}
    for k, rad in radius.items():
        i = max(range(n), key=rad.__getitem__)
        peaks[k] = {"radius_m": rad[i], "speed_rpm": speed[i] * RPM, "t_s": series["t"][i]}
    return {"samples": n, "t_end_s": series["t"][n - 1], "final_speed_rpm": speed[-1] * RPM, "peaks": peaks}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--rotor", type=Path, help="torque-drive rotor FMU (default: build it from fmu/scenarios/general_rotor_runup.toml)"
    )
    p.add_argument("--drive", type=Path, help="drive FMU (default: build it, rotorsim fmu --drive-example)")
    p.add_argument("--stop", type=float, default=3.0, help="simulated time (s)")
    p.add_argument("--csv", type=Path, help="write the samples here")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        from rotorsim.fmubuild import build_drive_fmu, build_fmu

        scenario = HERE / "scenarios" / "general_rotor_runup.toml"
        rotor = args.rotor or build_fmu(scenario, Path(tmp) / "Rotor.fmu", drive="torque")
        drive = args.drive or build_drive_fmu(Path(tmp) / "Drive.fmu")
        series = run(rotor, drive, stop=args.stop)
    if args.csv:
        names = ["t", *CHANNELS, "speed_setpoint", "drive_torque"]
        n = min(len(series[k]) for k in names)
        rows = [",".join(names)] + [",".join(f"{series[k][i]:.10g}" for k in names) for i in range(n)]
        args.csv.write_text("\n".join(rows) + "\n")
    print(json.dumps({"summary": summary(series), "series": series}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
