"""The rotor as an FMI 2.0 co-simulation model: a thin adapter over rotorsim's stepper.

No physics here: every step is :meth:`rotorsim.stepper.RotorStepper.step`.  The build
(``rotorsim fmu SCENARIO``, :mod:`rotorsim.fmubuild`) copies this file into the FMU's
resources under a module name unique to the build, next to the scenario and the
interface file ``rotorsim_fmu.json``; the FMU's binary (rotorsim's own FMI backend,
``fmi2_backend.c`` and ``fmi2_loader.py``) creates :class:`RotorsimRotor` in the
importer's Python, which must have rotorsim, numpy and scipy.

The variables are :func:`rotorsim.fmuspec.variables` of the interface (the drive is
fixed at build time); the scenario is read in ``exit_initialization_mode``.  A refused
call raises :class:`FmuError`: the backend answers ``fmi2Error`` with its text as the
one log message, and the instance is unchanged.  Variables, units, errors: docs/fmu.md.
"""

from __future__ import annotations

import base64
import json
import math
import os
import stat
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment

INTERFACE_FILE = "rotorsim_fmu.json"
#: At most this many bytes of a scenario file or text are read (scenarios are a few kB).
MAX_SCENARIO_BYTES = 1 << 20
KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
FILE_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"),
              (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))  # fmt: skip


class FmuError(Exception):
    """A refused call (bad parameter, non-finite input, call out of order): fmi2Error with this text."""

    fmi_refusal = True  # the backend logs the text alone, without a traceback


def read_scenario_text(path: str, what: str) -> str:
    """The UTF-8 text of the regular file ``path``, at most :data:`MAX_SCENARIO_BYTES`.

    Refuses (FmuError) what is not a regular file: a FIFO would block the importer, a
    device such as /dev/zero would be read forever.  The file is opened non-blocking
    and checked on the open descriptor, so that it cannot be swapped after the check.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise FmuError(f"{what}: cannot read the file {path!r}: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((name for test, name in FILE_KINDS if test(mode)), "not a regular file")
            raise FmuError(f"{what}: {path!r} is {kind}; give the path of a TOML file, or TOML text")
        data = b""
        while len(data) <= MAX_SCENARIO_BYTES:
            chunk = os.read(fd, MAX_SCENARIO_BYTES + 1 - len(data))
            if not chunk:
                break
            data += chunk
    finally:
        os.close(fd)
    if len(data) > MAX_SCENARIO_BYTES:
        raise FmuError(f"{what}: {path!r} is longer than {MAX_SCENARIO_BYTES} bytes; a scenario is a small TOML file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise FmuError(f"{what}: {path!r} is not UTF-8 text") from None


class RotorsimRotor(Fmi2Slave):
    """The rotor FMU's model (pythonfmu's Fmi2Slave protocol, driven by rotorsim's backend)."""

    author = "rotorsim contributors"
    license = "MIT"
    copyright = "Copyright (c) rotorsim contributors, MIT license"
    description = "Asymmetric rotor-bearing system (Jei & Lee finite elements, rotating frame): rotorsim co-simulation FMU"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        import rotorsim
        from rotorsim.fmuspec import variables

        with open(os.path.join(self.resources, INTERFACE_FILE), encoding="utf-8") as fh:
            self.interface = spec = json.load(fh)
        self.modelName = "RotorsimRotor"
        self.version = rotorsim.__version__
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=spec["stop_time"], step_size=spec["step"])
        self.drive = spec["drive"]
        self.phase = "instantiated"
        self.start_time = 0.0
        self.now = 0.0  # the stepper's time (its outputs' "t"), from the start time
        self.stepper = None
        self.spec_variables = {v.name: v for v in variables(spec)}
        self.values: dict[str, object] = {}
        for v in self.spec_variables.values():
            self.values[v.name] = v.start
            setter = None if v.causality == "output" else (lambda value, n=v.name: self._set(n, value))
            var = KINDS[v.type](
                v.name,
                causality=Fmi2Causality[v.causality],
                variability=Fmi2Variability[v.variability],
                description=v.description,
                getter=lambda n=v.name: self.values[n],
                setter=setter,
            )
            self.register_variable(var, nested=False)

    # -- variables --------------------------------------------------------------------------
    def _set(self, name: str, value) -> None:
        v = self.spec_variables[name]
        if self.phase == "terminated":
            raise FmuError(f"cannot set {name}: the instance is terminated (fmi2Reset it, or free it)")
        if v.causality == "parameter" and self.phase == "stepping":
            raise FmuError(f"cannot set parameter {name} after initialisation: it is fixed; set it before exitInitializationMode")
        if v.type == "Real":
            if not math.isfinite(value):
                raise FmuError(f"{name} must be finite, got {value}")
            if name.startswith("load_") and value < 0:
                raise FmuError(f"parameter {name} must be >= 0 {v.unit}, got {value}")
        elif name == "modes" and value < 0:
            raise FmuError(f"parameter modes must be >= 0 (0 = the full model), got {value}")
        elif name == "initial" and value not in ("steady", "sag", "rest"):
            raise FmuError(f"parameter initial must be 'steady', 'sag' or 'rest', got {value!r}")
        elif name == "scenario" and len(value) > MAX_SCENARIO_BYTES:
            raise FmuError(f"parameter scenario: the text is longer than {MAX_SCENARIO_BYTES} characters")
        self.values[name] = value

    # -- the calling sequence ---------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None):
        if self.phase != "instantiated":
            raise FmuError(f"setupExperiment called in the {self.phase} phase; it must come right after instantiation")
        if not math.isfinite(start_time):
            raise FmuError(f"start time must be finite, got {start_time}")
        self.start_time = float(start_time)

    def enter_initialization_mode(self):
        if self.phase != "instantiated":
            raise FmuError(f"enterInitializationMode called in the {self.phase} phase (once, after setupExperiment)")
        self.phase = "initialization"

    def exit_initialization_mode(self):
        if self.phase != "initialization":
            raise FmuError(f"exitInitializationMode called in the {self.phase} phase; call enterInitializationMode first")
        self._initialise()  # a refusal leaves the phase: fix the parameter and call again
        self.phase = "stepping"

    def _scenario(self):
        from rotorsim.scenario import ScenarioError, loads

        source = str(self.values["scenario"])
        try:
            if not source:
                path = os.path.join(self.resources, self.interface["scenario_file"])
                return loads(read_scenario_text(path, "the embedded scenario"), path)
            if "\n" in source:
                return loads(source, "<scenario parameter>")
            return loads(read_scenario_text(source, "parameter scenario"), source)
        except ScenarioError as exc:
            raise FmuError(f"parameter scenario: {exc}") from None

    def _initialise(self):
        from rotorsim.assembly import assemble
        from rotorsim.simulate import Force, Loads
        from rotorsim.stepper import RotorStepper

        spec, v = self.interface, self.values
        scenario = self._scenario()
        bearings = tuple(b.node for b in scenario.rotor.bearings)
        if bearings != tuple(spec["bearing_nodes"]):
            raise FmuError(
                f"parameter scenario: its bearings are at nodes {list(bearings)}, this FMU's bearing outputs at "
                f"{spec['bearing_nodes']}; build an FMU from that scenario"
            )
        n_nodes = scenario.rotor.n_nodes
        for node in (*spec["sensor_nodes"], *spec["force_nodes"]):
            if node > n_nodes:
                raise FmuError(f"parameter scenario: node {node} of this FMU's interface does not exist (nodes 1 .. {n_nodes})")
        system = assemble(scenario.rotor)
        modes = v["modes"]
        if not 0 <= modes <= system.half:
            raise FmuError(f"parameter modes must be 0 (full model) .. {system.half} for this scenario, got {modes}")
        if modes and not system.is_isotropic:
            raise FmuError("parameter modes: the reduced model needs isotropic bearings; set modes = 0")
        forces = tuple(Force(n, v[f"node{n}.force_y"], v[f"node{n}.force_z"]) for n in spec["force_nodes"])
        gravity = scenario.gravity if v["gravity"] else (0.0, 0.0)
        torque = self.drive == "torque"
        stepper = RotorStepper(
            system,
            modes=modes,
            loads=Loads(gravity=gravity, unbalance=True, forces=forces),
            drive=self.drive,
            load_torque=v["load_torque"] if torque else 0.0,
            load_viscous=v["load_viscous"] if torque else 0.0,
            load_quadratic=v["load_quadratic"] if torque else 0.0,
            sensor_nodes=tuple(spec["sensor_nodes"]),
            unbalance_scale=v["unbalance_scale"],
        )
        if torque:
            stepper.reset(v["initial_speed"], 0.0, v["initial"], drive_torque=v["drive_torque"])
        else:
            stepper.reset(v["speed"], 0.0, v["initial"], acceleration=v["acceleration"])
        self.stepper = stepper
        self._publish()

    def _publish(self):
        o = self.stepper.outputs()
        v = self.values
        self.now = o["t"]
        for k, node in enumerate(o["nodes"]):
            v[f"node{node}.y"], v[f"node{node}.z"] = float(o["y"][k]), float(o["z"][k])
        for k, node in enumerate(o["bearing_nodes"]):
            v[f"node{node}.bearing_fy"], v[f"node{node}.bearing_fz"] = float(o["bearing_fy"][k]), float(o["bearing_fz"][k])
        v["spin_speed"], v["spin_angle"], v["spin_acceleration"] = o["speed"], o["angle"], o["acceleration"]

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.phase != "stepping":
            raise FmuError(f"doStep called in the {self.phase} phase; call exitInitializationMode first")
        if not (step_size > 0 and math.isfinite(step_size)):
            raise FmuError(f"communication step size must be a positive finite number of seconds, got {step_size}")
        st, v = self.stepper, self.values
        now = self.start_time + self.now
        if not abs(current_time - now) <= 1e-9 * max(1.0, abs(now)):
            raise FmuError(f"doStep at t = {current_time!r} s, but this instance is at t = {now!r} s (restore a state first)")
        for node in self.interface["force_nodes"]:
            st.set_force(node, v[f"node{node}.force_y"], v[f"node{node}.force_z"])
        if self.drive == "torque":
            st.step(step_size, drive_torque=v["drive_torque"])
        else:
            st.step(step_size, speed=v["speed"], acceleration=v["acceleration"])
        self._publish()
        return True

    def terminate(self):
        self.phase = "terminated"

    # -- states: the stepper's state is saved with the variables ------------------------------
    def _get_fmu_state(self):
        st = self.stepper
        return {
            "values": dict(self.values),
            "phase": self.phase,
            "start_time": self.start_time,
            "stepper": None if st is None else st.get_state(),
            "stepper_bytes": None if st is None else st.serialize(),
        }

    def _set_fmu_state(self, state):
        if (state["stepper"] is None and state["stepper_bytes"] is None) != (self.stepper is None):
            when = "before" if self.stepper is not None else "after"
            raise FmuError(f"this FMU state was saved {when} initialisation; restore it in the same phase")
        if state["stepper"] is not None:
            self.stepper.set_state(state["stepper"])
        elif state["stepper_bytes"] is not None:
            try:
                self.stepper.deserialize(state["stepper_bytes"])
            except ValueError as exc:
                raise FmuError(f"the serialised FMU state does not fit this instance: {exc}") from None
        self.values.update(state["values"])
        self.phase, self.start_time = state["phase"], state["start_time"]
        if self.stepper is not None:
            self._publish()  # the restored time; the outputs are the saved ones again

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        data = {k: state[k] for k in ("values", "phase", "start_time")}
        raw = state["stepper_bytes"]
        data["stepper_bytes"] = None if raw is None else base64.b64encode(raw).decode("ascii")
        return json.dumps(data).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        try:
            state = json.loads(bytes(data).decode("utf-8"))
            raw = state["stepper_bytes"]
            state["stepper_bytes"] = None if raw is None else base64.b64decode(raw)
            state["stepper"] = None
            state["values"], state["phase"], state["start_time"]  # noqa: B018 (present)
        except (ValueError, KeyError, TypeError) as exc:
            raise FmuError(f"the serialised FMU state is damaged: {exc}") from None
        return state

    # -- modelDescription.xml: units, exact starts, InitialUnknowns (pythonfmu writes none) -----
    def to_xml(self, model_options=None):
        from rotorsim.fmuspec import UNITS

        root = super().to_xml(model_options or {})
        root.set("generationTool", f"rotorsim {self.version} (rotorsim FMI 2.0 backend; pythonfmu model description)")
        units = Element("UnitDefinitions")
        for name, (exps, displays) in UNITS.items():
            u = SubElement(units, "Unit", {"name": name})
            SubElement(u, "BaseUnit", {k: str(e) for k, e in zip(("kg", "m", "s", "rad"), exps) if e})
            for dname, factor in displays:
                SubElement(u, "DisplayUnit", {"name": dname, "factor": repr(factor)})
        root.insert(list(root).index(root.find("CoSimulation")) + 1, units)  # FMI 2 schema order
        for sv in root.find("ModelVariables"):
            real = sv.find("Real")
            v = self.spec_variables[sv.get("name")]
            if real is not None and v.unit:
                real.set("unit", v.unit)
                if v.display_unit:
                    real.set("displayUnit", v.display_unit)
            if real is not None and real.get("start") is not None:  # pythonfmu writes 16 digits: not round-trip
                real.set("start", repr(float(self.values[v.name])))
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None:
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs:
                SubElement(initial, "Unknown", {"index": unknown.get("index")})
        return root
