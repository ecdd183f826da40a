"""Build the rotor's FMI 2.0 co-simulation FMU from a scenario: `rotorsim fmu`.

The FMU's model is ``rotorsim/fmu/rotorsim_rotor.py`` (a thin adapter over
:class:`rotorsim.stepper.RotorStepper`, shipped as package data); its binary is
rotorsim's own FMI backend (:mod:`rotorsim.fmu.backend`).  This module reads the
scenario's ``[fmu]`` table, writes the FMU's interface (the drive, which nodes have
sensors, forces and bearings, the parameters' start values, the default experiment)
next to the scenario in the FMU's resources, and packages them.  The scenario itself is
only read by the FMU during initialisation.  Keys of ``[fmu]``: :data:`FMU_SCHEMA` and
docs/fmu.md; the variables: :func:`rotorsim.fmuspec.variables`.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

from .fmu import DRIVE_SCRIPT, ROTOR_SCRIPT
from .fmuspec import DRIVES
from .scenario import Scenario, ScenarioError, _Reader, load, run_settings

INTERFACE_FILE = "rotorsim_fmu.json"
SCENARIO_FILE = "scenario.toml"
RPM = math.pi / 30.0

#: [fmu] keys: name -> (kind, limit, default, unit/description); None defaults come from [simulation].
FMU_SCHEMA: dict[str, tuple] = {
    "sensor_nodes": ("table", None, None, "1-based nodes with displacement outputs (default: disk nodes and mid-span)"),
    "force_nodes": ("table", None, None, "1-based nodes with force inputs (default: the [[simulation.forces]] nodes)"),
    "drive": ("str", DRIVES, None, "drive mode, fixed at build (default torque for a torque profile, else kinematic)"),
    "modes": ("int", ">=0", None, "modes per plane, 0 = full model (default simulation.modes, else 0)"),
    "step": ("float", ">0", None, "s, DefaultExperiment stepSize (default 1/simulation.sample_rate, else 1e-3)"),
    "stop_time": ("float", ">0", None, "s, DefaultExperiment stopTime (default simulation.duration, else 1)"),
    "initial_rpm": ("float", ">=0", None, "rpm, start value of speed or initial_speed (default: see docs/fmu.md)"),
    "load_torque": ("float", ">=0", None, "N m, constant load torque of the torque drive"),
    "load_viscous": ("float", ">=0", None, "N m s/rad"),
    "load_quadratic": ("float", ">=0", None, "N m s2/rad2"),
}


@dataclass(frozen=True)
class FmuSettings:
    """What the FMU's interface and start values are built from (SI units)."""

    sensor_nodes: tuple[int, ...]
    force_nodes: tuple[int, ...]
    bearing_nodes: tuple[int, ...]
    drive: str
    modes: int
    step: float
    stop_time: float
    initial_speed: float
    acceleration: float
    drive_torque: float
    load_torque: float
    load_viscous: float
    load_quadratic: float
    initial: str
    gravity: bool
    unbalance: bool
    forces: tuple[tuple[float, float], ...]


def default_sensor_nodes(scenario: Scenario) -> tuple[int, ...]:
    """Every disk node and the node nearest the middle of the bearing span (of the shaft without two bearings)."""
    rotor = scenario.rotor
    x = [0.0]
    for e in rotor.elements:
        x.append(x[-1] + e.length)
    bearings = sorted(b.node for b in rotor.bearings)
    lo, hi = (x[bearings[0] - 1], x[bearings[-1] - 1]) if len(bearings) >= 2 else (x[0], x[-1])
    mid = min(range(1, len(x) + 1), key=lambda k: abs(x[k - 1] - 0.5 * (lo + hi)))
    return tuple(sorted({d.node for d in rotor.disks} | {mid}))


def _speed_after(kin, duration: float, polar_inertia: float) -> float:
    """Ω at the end of the scenario's run: of its speed table, or of its torque drive (RK4 on Ip Ω̇ = T)."""
    if hasattr(kin, "state"):
        return abs(kin.state(duration)[0])
    steps = 2000
    h, speed = duration / steps, kin.initial_speed
    for k in range(steps):
        t = k * h
        k1 = kin.torque(t, speed) / polar_inertia
        k2 = kin.torque(t + h / 2, speed + h / 2 * k1) / polar_inertia
        k3 = kin.torque(t + h / 2, speed + h / 2 * k2) / polar_inertia
        k4 = kin.torque(t + h, speed + h * k3) / polar_inertia
        speed += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return abs(speed)


def fmu_settings(scenario: Scenario, drive: str | None = None) -> FmuSettings:
    """Validate the scenario's [fmu] table (with defaults from [simulation]); raises ScenarioError.

    ``drive`` (``rotorsim fmu --drive``) overrides ``[fmu].drive``.  The start values make
    the FMU's DefaultExperiment a run of the scenario with the inputs held (docs/fmu.md,
    "The DefaultExperiment"): a torque drive gets the scenario's drive torque, or for a
    speed profile the torque Ip (Ω(T) − Ω(0)) / T that reaches the profile's final speed
    at its end time T; a kinematic drive runs at constant speed (acceleration 0) at the
    profile's start speed, or at the speed the run reaches at its end when it starts
    from rest or accelerates (a held acceleration with a held speed is a saw-tooth).
    """
    rd = _Reader(scenario.path)
    raw = dict(scenario.fmu)
    unknown = [k for k in raw if k not in FMU_SCHEMA]
    if unknown:
        raise rd.error(f"fmu.{unknown[0]}", f"unknown key; allowed keys: {', '.join(FMU_SCHEMA)}")
    f = {}
    for name, (kind, limit, default, unit) in FMU_SCHEMA.items():
        f[name] = rd.value(kind, limit, raw[name], f"fmu.{name}", unit) if name in raw else default
    n_nodes = scenario.rotor.n_nodes

    def node_list(key):
        value = f[key]
        if not isinstance(value, list):
            raise rd.error(f"fmu.{key}", f"must be a list of 1-based node numbers, got {value!r}")
        out = []
        for i, k in enumerate(value, start=1):
            rd.value("int", ">0", k, f"fmu.{key}[{i}]", "node")
            if not 1 <= k <= n_nodes:
                raise rd.error(f"fmu.{key}[{i}]", f"node {k} does not exist; this shaft has nodes 1 .. {n_nodes}")
            if k in out:
                raise rd.error(f"fmu.{key}[{i}]", f"node {k} is listed twice")
            out.append(k)
        return tuple(out)

    run = run_settings(scenario) if scenario.simulation else None
    sensors = node_list("sensor_nodes") if f["sensor_nodes"] is not None else default_sensor_nodes(scenario)
    if not sensors:
        raise rd.error("fmu.sensor_nodes", "must list at least one node")
    sim_forces = {fo.node: (fo.fy, fo.fz) for fo in run.loads.forces} if run else {}
    forces = node_list("force_nodes") if f["force_nodes"] is not None else tuple(sim_forces)

    from .profiles import TorqueDrive

    if drive is not None and drive not in DRIVES:
        raise ValueError(f"drive must be one of {', '.join(DRIVES)}, got {drive!r}")
    torque_profile = run is not None and isinstance(run.kinematics, TorqueDrive)
    drive = drive or f["drive"] or ("torque" if torque_profile else "kinematic")
    modes = f["modes"] if f["modes"] is not None else (run.modes if run else 0)
    half = 2 * (sum(e.subdivisions for e in scenario.rotor.elements) + 1)
    if modes > half:
        raise rd.error("fmu.modes", f"must be 0 (full model) .. {half} for this mesh, got {modes}")
    if modes and not all(b.is_isotropic for b in scenario.rotor.bearings):
        raise rd.error("fmu.modes", "the reduced model needs isotropic bearings; use modes = 0")
    if scenario.rotor.pedestals:
        raise rd.error("pedestals", "the FMU does not take pedestals yet (the engine, RotorStepper, does); use rotorsim simulate")
    step = f["step"] or (1.0 / run.sample_rate if run else 1e-3)
    stop = f["stop_time"] or (run.duration if run else 1.0)
    if step > stop:
        raise rd.error("fmu.step", f"is longer than stop_time {stop} s, got {step} s")

    speed0, accel0, torque0 = 0.0, 0.0, 0.0
    loads = (0.0, 0.0, 0.0)
    initial = run.initial if run else "steady"
    if run is not None:
        kin = run.kinematics
        if torque_profile:
            speed0, torque0 = kin.initial_speed, float(kin.drive_torque)
            loads = (kin.load_torque, kin.load_viscous, kin.load_quadratic)
        else:
            speed0, accel0, _ = kin.state(0.0)
        needs_inertia = (drive == "torque" and not torque_profile) or (drive == "kinematic" and (accel0 or not speed0))
        if needs_inertia:
            from .assembly import assemble

            inertia = assemble(scenario.rotor).polar_inertia
            final = _speed_after(kin, stop, inertia)
            if drive == "torque":  # the constant torque that ends the run at the profile's final speed
                torque0 = inertia * (final - speed0) / stop
            elif final > 0:  # constant speed: the run's end speed, in its steady state
                speed0, initial = final, "steady"
        accel0 = 0.0  # kinematic: held with a held speed it would be a saw-tooth; torque: not an input
    if f["initial_rpm"] is not None:
        speed0 = f["initial_rpm"] * RPM
    loads = tuple(f[k] if f[k] is not None else v for k, v in zip(("load_torque", "load_viscous", "load_quadratic"), loads))
    return FmuSettings(
        sensor_nodes=sensors,
        force_nodes=forces,
        bearing_nodes=tuple(b.node for b in scenario.rotor.bearings),
        drive=drive,
        modes=modes,
        step=step,
        stop_time=stop,
        initial_speed=speed0,
        acceleration=accel0,
        drive_torque=torque0,
        load_torque=loads[0],
        load_viscous=loads[1],
        load_quadratic=loads[2],
        initial=initial,
        gravity=(run.loads.gravity != (0.0, 0.0)) if run else True,
        unbalance=run.loads.unbalance if run else True,
        forces=tuple(sim_forces.get(k, (0.0, 0.0)) for k in forces),
    )


def interface(scenario: Scenario, settings: FmuSettings) -> dict:
    """The FMU's interface description (JSON): fixed at build time, checked again at initialisation.

    The input of :func:`rotorsim.fmuspec.variables` (every rotor FMU's variables).
    """
    return {
        "format": 1,
        "title": scenario.title,
        "scenario_file": SCENARIO_FILE,
        "scenario_sha256": scenario.sha256,
        **asdict(settings),
    }


def rotor_requirements() -> dict:
    """What the importer's Python needs for the rotor FMU, with the versions it is built with."""
    from .fmu.backend import requirement

    return {"rotorsim": requirement("rotorsim"), "numpy": requirement("numpy", "numpy"), "scipy": requirement("scipy", "scipy")}


def build_fmu(
    scenario_path: str | Path,
    output: str | Path = "Rotor.fmu",
    *,
    drive: str | None = None,
    module_name: str | None = None,
    compile_backend: bool = False,
) -> Path:
    """Build the rotor FMU of ``scenario_path`` at ``output``; returns the FMU's path.

    ``drive`` ("kinematic" or "torque") overrides the scenario's ``[fmu].drive``.
    ``module_name`` is the model module's name (default ``rotorsim_rotor_<hash>`` of the
    scenario and interface): unique per build, so that FMUs built from different
    scenarios load side by side in one process.  ``compile_backend`` compiles the
    backend with the machine's C compiler instead of using the shipped binary.
    """
    from .fmu.backend import write_fmu

    scenario = load(scenario_path)
    settings = fmu_settings(scenario, drive)
    desc = interface(scenario, settings)
    text = json.dumps(desc, indent=1)
    module_name = module_name or "rotorsim_rotor_" + hashlib.sha256((scenario.text + text).encode()).hexdigest()[:10]
    return write_fmu(
        output,
        ROTOR_SCRIPT,
        "RotorsimRotor",
        module=module_name,
        files={SCENARIO_FILE: scenario.text, INTERFACE_FILE: text},
        requires=rotor_requirements(),
        compile_backend=compile_backend,
    )


def build_drive_fmu(output: str | Path = "Drive.fmu", *, compile_backend: bool = False) -> Path:
    """Build the example drive FMU (PI speed controller and torque-limited motor)."""
    from .fmu.backend import write_fmu

    return write_fmu(output, DRIVE_SCRIPT, "RotorsimDrive", compile_backend=compile_backend)


def cmd_fmu(args) -> None:
    if args.drive_example:
        if args.scenario or args.drive:
            raise ValueError("--drive-example builds the example drive FMU: it takes no SCENARIO and no --drive")
        path = build_drive_fmu(args.output or "Drive.fmu", compile_backend=args.compile_backend)
    else:
        if not args.scenario:
            raise ValueError("give a SCENARIO, or --drive-example")
        path = build_fmu(args.scenario, args.output or "Rotor.fmu", drive=args.drive, compile_backend=args.compile_backend)
    print(f"wrote {path}")


def add_fmu_command(subparsers) -> argparse.ArgumentParser:
    """Add ``rotorsim fmu SCENARIO [-o Rotor.fmu]`` to the CLI's subparsers."""
    s = subparsers.add_parser(
        "fmu",
        help="build an FMI 2.0 co-simulation FMU with the scenario embedded (docs/fmu.md)",
        description="Build an FMI 2.0 co-simulation FMU of the scenario's rotor; the scenario is embedded in the FMU's "
        "resources and read when the FMU initialises. The FMU (Linux x86_64) runs in the importer's Python and imports "
        "numpy, scipy and rotorsim from it; C hosts need no Python set-up (docs/fmu.md).",
    )
    s.add_argument("scenario", metavar="SCENARIO", nargs="?", help="scenario file (TOML) with an optional [fmu] table")
    s.add_argument("-o", "--output", metavar="FILE.fmu", help="where to write the FMU (default Rotor.fmu, Drive.fmu)")
    s.add_argument(
        "--drive",
        choices=DRIVES,
        help="the drive, fixed in the FMU: kinematic (inputs speed, acceleration) or torque (input drive_torque); "
        "default [fmu].drive, else torque for a torque profile, else kinematic",
    )
    s.add_argument("--drive-example", action="store_true", help="build the example drive FMU (PI speed control) instead")
    s.add_argument(
        "--compile-backend",
        action="store_true",
        help="compile the FMU's binary from rotorsim's C source with the machine's cc instead of the shipped one",
    )
    s.set_defaults(func=cmd_fmu)
    return s


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rotorsim.fmubuild")
    add_fmu_command(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["fmu", *(sys.argv[1:] if argv is None else argv)])
    try:
        args.func(args)
    except (ScenarioError, ValueError, OSError) as exc:
        print(f"rotorsim: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
