"""The rotor as an FMI 2.0 co-simulation slave (pythonfmu): a thin adapter over rotorsim.

No physics here: every step is :meth:`rotorsim.stepper.RotorStepper.step`.  The
build (``rotorsim fmu SCENARIO``, :mod:`rotorsim.fmubuild`) copies this file under a
unique module name next to the scenario and the interface file ``rotorsim_fmu.json``;
the variables come from the interface file, the scenario is read in
``exit_initialization_mode``.  numpy, scipy and rotorsim are imported from the
importer's Python.  Variables, units and error handling: docs/fmu.md.

Two pythonfmu 0.7.0 defects are worked around here (see docs/fmu.md):

* its class lookup ``Py_DECREF``s the module's ``__dict__``, a borrowed reference, once
  per instantiation, which frees the dict early and corrupts the heap when a host
  finalises Python (the crash at exit of C hosts): each instance holds one reference
  to give back;
* a Python exception becomes ``fmi2Fatal`` after the binary has already released its
  references to the class, the instance and the log queue (and it releases them
  again in ``fmi2FreeInstance``): every exception that leaves this class first stores
  one more reference to each, so the importer survives.
"""

from __future__ import annotations

import json
import math
import os
import traceback
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

INTERFACE_FILE = "rotorsim_fmu.json"

#: References kept for the lifetime of the process (see the module docstring).
_KEEPALIVE: list = []

#: name -> (kg, m, s, rad) exponents, display units (name, factor).
UNITS = {
    "s": ((0, 0, 1, 0), ()),
    "m": ((0, 1, 0, 0), ()),
    "N": ((1, 1, -2, 0), ()),
    "rad": ((0, 0, 0, 1), (("deg", 180.0 / math.pi),)),
    "rad/s": ((0, 0, -1, 1), (("rpm", 30.0 / math.pi),)),
    "rad/s2": ((0, 0, -2, 1), (("rpm/s", 30.0 / math.pi),)),
    "N.m": ((1, 2, -2, 0), ()),
    "N.m.s/rad": ((1, 2, -1, -1), ()),
    "N.m.s2/rad2": ((1, 2, 0, -2), ()),
    "1": ((0, 0, 0, 0), ()),
}
DISPLAY = {"rad/s": "rpm", "rad/s2": "rpm/s"}


class FmuError(Exception):
    """A refused call: bad parameter, non-finite input, negative step, call out of order."""


class RotorsimRotor(Fmi2Slave):
    author = "rotorsim"
    description = "Asymmetric rotor-bearing system (Jei & Lee finite elements), rotorsim adapter"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        _KEEPALIVE.append(globals())  # gives back the reference pythonfmu's class lookup takes
        with open(os.path.join(self.resources, INTERFACE_FILE), encoding="utf-8") as fh:
            self.interface = spec = json.load(fh)
        self.modelName = "RotorsimRotor"
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=spec["stop_time"], step_size=spec["step"])
        self.phase = "instantiated"
        self.start_time = 0.0
        self.stepper = None
        self.units: dict[str, str] = {}
        self.causalities: dict[str, Fmi2Causality] = {}
        self.values: dict[str, object] = {}
        from rotorsim.results import BEARING_VARIABLES, NODE_VARIABLES, VARIABLES

        par, inp, out = Fmi2Causality.parameter, Fmi2Causality.input, Fmi2Causality.output
        # Parameters (fixed once initialised).
        self._add(String, "scenario", par, "", "1", "scenario: empty = the embedded one, else a TOML file path or TOML text")
        self._add(Integer, "modes", par, spec["modes"], "1", "modes per plane of the reduced model, 0 = full model")
        self._add(Boolean, "gravity", par, spec["gravity"], "1", "apply the scenario's gravity")
        self._add(Real, "unbalance_scale", par, 1.0 if spec["unbalance"] else 0.0, "1", "factor on the scenario's unbalance")
        self._add(String, "drive", par, spec["drive"], "1", "drive mode: kinematic (inputs speed, acceleration) or torque")
        self._add(String, "initial", par, spec["initial"], "1", "initial state: steady, sag or rest")
        self._add(Real, "initial_speed", par, spec["initial_speed"], "rad/s", "torque drive: spin speed at the start time")
        self._add(Real, "load_torque", par, spec["load_torque"], "N.m", "torque drive: constant load torque T_0")
        self._add(Real, "load_viscous", par, spec["load_viscous"], "N.m.s/rad", "torque drive: viscous load coefficient c_1")
        self._add(Real, "load_quadratic", par, spec["load_quadratic"], "N.m.s2/rad2", "torque drive: quadratic load c_2")
        # Inputs.
        self._add(Real, "speed", inp, spec["initial_speed"], "rad/s", "kinematic drive: " + VARIABLES["speed"][1])
        self._add(Real, "acceleration", inp, spec["acceleration"], "rad/s2", "kinematic drive: " + VARIABLES["acceleration"][1])
        self._add(Real, "drive_torque", inp, spec["drive_torque"], "N.m", "torque drive: drive torque on the spin")
        for node, (fy, fz) in zip(spec["force_nodes"], spec["forces"]):
            self._add(Real, f"node{node}.force_y", inp, fy, "N", f"external force at node {node} along y, stationary frame")
            self._add(Real, f"node{node}.force_z", inp, fz, "N", f"external force at node {node} along z, stationary frame")
        # Outputs.
        for node in spec["sensor_nodes"]:
            for k in ("y", "z"):
                unit, text = NODE_VARIABLES[k]
                self._add(Real, f"node{node}.{k}", out, 0.0, unit, f"node {node}: {text}, stationary frame")
        for node in spec["bearing_nodes"]:
            for k in ("fy", "fz"):
                unit, text = BEARING_VARIABLES[k]
                self._add(Real, f"node{node}.bearing_{k}", out, 0.0, unit, f"bearing at node {node}: {text}")
        for k, name in (("speed", "spin_speed"), ("angle", "spin_angle"), ("acceleration", "spin_acceleration")):
            unit, text = VARIABLES[k]
            self._add(Real, name, out, 0.0, unit, text)

    def _add(self, kind, name, causality, start, unit, description):
        self.values[name] = start
        self.units[name] = unit
        self.causalities[name] = causality
        kwargs = {"causality": causality, "description": description}
        if causality == Fmi2Causality.parameter:
            kwargs["variability"] = Fmi2Variability.fixed
        elif kind is not Real:
            kwargs["variability"] = Fmi2Variability.discrete
        else:
            kwargs["variability"] = Fmi2Variability.continuous
        setter = None if causality == Fmi2Causality.output else (lambda v, n=name: self._set(n, v))
        self.register_variable(kind(name, getter=lambda n=name: self.values[n], setter=setter, **kwargs), nested=False)

    # -- errors ----------------------------------------------------------------------------
    def _fail(self, message: str):
        """Log ``message`` and raise: pythonfmu turns it into fmi2Fatal (see the module docstring)."""
        self.log(message, Fmi2Status.error)
        _KEEPALIVE.append((type(self), self, self.log_queue))
        raise FmuError(message)

    def _guard(self, what: str, func, *args):
        try:
            return func(*args)
        except FmuError:
            raise
        except Exception as exc:  # an unexpected failure: report it with its traceback
            self.log(f"{what}: {type(exc).__name__}: {exc}\n{traceback.format_exc()}", Fmi2Status.error)
            _KEEPALIVE.append((type(self), self, self.log_queue))
            raise

    # -- variables ----------------------------------------------------------------------------
    def _set(self, name, value):
        if self.phase == "terminated":
            self._fail(f"cannot set {name}: the instance is terminated")
        if self.causalities[name] == Fmi2Causality.parameter and self.phase == "stepping":
            self._fail(f"cannot set parameter {name} after initialisation (it is fixed); set it before exitInitializationMode")
        if isinstance(value, float) and not math.isfinite(value):
            self._fail(f"{name} must be finite, got {value}")
        self.values[name] = value

    def get_real(self, vrs):
        return self._guard("getReal", super().get_real, vrs)

    def get_integer(self, vrs):
        return self._guard("getInteger", super().get_integer, vrs)

    def get_boolean(self, vrs):
        return self._guard("getBoolean", super().get_boolean, vrs)

    def get_string(self, vrs):
        return self._guard("getString", super().get_string, vrs)

    def set_real(self, vrs, values):
        return self._guard("setReal", super().set_real, vrs, values)

    def set_integer(self, vrs, values):
        return self._guard("setInteger", super().set_integer, vrs, values)

    def set_boolean(self, vrs, values):
        return self._guard("setBoolean", super().set_boolean, vrs, values)

    def set_string(self, vrs, values):
        return self._guard("setString", super().set_string, vrs, values)

    # -- FMI -----------------------------------------------------------------------------------
    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None):
        if self.phase != "instantiated":
            self._fail(f"setupExperiment called in the {self.phase} phase; it must come right after instantiation")
        if not math.isfinite(start_time):
            self._fail(f"start time must be finite, got {start_time}")
        self.start_time = float(start_time)

    def enter_initialization_mode(self):
        if self.phase != "instantiated":
            self._fail(f"enterInitializationMode called in the {self.phase} phase")
        self.phase = "initialization"

    def exit_initialization_mode(self):
        if self.phase != "initialization":
            self._fail(f"exitInitializationMode called in the {self.phase} phase")
        self._guard("exitInitializationMode", self._initialise)
        self.phase = "stepping"

    def _initialise(self):
        from rotorsim.assembly import assemble
        from rotorsim.scenario import ScenarioError, load, loads
        from rotorsim.simulate import Force, Loads
        from rotorsim.stepper import RotorStepper

        spec, v = self.interface, self.values
        source = str(v["scenario"])
        try:
            if not source:
                scenario = load(os.path.join(self.resources, spec["scenario_file"]))
            elif "\n" in source:
                scenario = loads(source, "<scenario parameter>")
            else:
                scenario = load(source)
        except ScenarioError as exc:
            self._fail(f"parameter scenario: {exc}")
        if v["drive"] not in ("kinematic", "torque"):
            self._fail(f"parameter drive must be 'kinematic' or 'torque', got {v['drive']!r}")
        if v["initial"] not in ("steady", "sag", "rest"):
            self._fail(f"parameter initial must be 'steady', 'sag' or 'rest', got {v['initial']!r}")
        bearings = tuple(b.node for b in scenario.rotor.bearings)
        if bearings != tuple(spec["bearing_nodes"]):
            self._fail(f"the scenario's bearings are at nodes {list(bearings)}, this FMU's outputs at {spec['bearing_nodes']}")
        n_nodes = scenario.rotor.n_nodes
        for node in (*spec["sensor_nodes"], *spec["force_nodes"]):
            if node > n_nodes:
                self._fail(f"node {node} of this FMU's interface does not exist in the scenario (nodes 1 .. {n_nodes})")
        system = assemble(scenario.rotor)
        modes = v["modes"]
        if not 0 <= modes <= system.half:
            self._fail(f"parameter modes must be 0 (full model) .. {system.half}, got {modes}")
        if modes and not system.is_isotropic:
            self._fail("parameter modes: the reduced model needs isotropic bearings; use modes = 0")
        for name in ("load_torque", "load_viscous", "load_quadratic"):
            if v[name] < 0:
                self._fail(f"parameter {name} must be >= 0, got {v[name]}")
        forces = tuple(Force(n, v[f"node{n}.force_y"], v[f"node{n}.force_z"]) for n in spec["force_nodes"])
        gravity = scenario.gravity if v["gravity"] else (0.0, 0.0)
        self.stepper = RotorStepper(
            system,
            modes=modes,
            loads=Loads(gravity=gravity, unbalance=True, forces=forces),
            drive=v["drive"],
            load_torque=v["load_torque"],
            load_viscous=v["load_viscous"],
            load_quadratic=v["load_quadratic"],
            sensor_nodes=tuple(spec["sensor_nodes"]),
            unbalance_scale=v["unbalance_scale"],
        )
        if v["drive"] == "torque":
            self.stepper.reset(v["initial_speed"], 0.0, v["initial"], drive_torque=v["drive_torque"])
        else:
            self.stepper.reset(v["speed"], 0.0, v["initial"], acceleration=v["acceleration"])
        self._publish()

    def _publish(self):
        o = self.stepper.outputs()
        v = self.values
        for k, node in enumerate(o["nodes"]):
            v[f"node{node}.y"], v[f"node{node}.z"] = float(o["y"][k]), float(o["z"][k])
        for k, node in enumerate(o["bearing_nodes"]):
            v[f"node{node}.bearing_fy"], v[f"node{node}.bearing_fz"] = float(o["bearing_fy"][k]), float(o["bearing_fz"][k])
        v["spin_speed"], v["spin_angle"], v["spin_acceleration"] = o["speed"], o["angle"], o["acceleration"]

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self.phase != "stepping":
            self._fail(f"doStep called in the {self.phase} phase; call exitInitializationMode first")
        if not (step_size > 0 and math.isfinite(step_size)):
            self._fail(f"communication step size must be a positive finite number of seconds, got {step_size}")
        st, v = self.stepper, self.values
        now = self.start_time + st.t
        if not abs(current_time - now) <= 1e-9 * max(1.0, abs(now)):
            self._fail(f"doStep at t = {current_time!r} s, but this instance is at t = {now!r} s (restore a state first)")
        self._guard("doStep", self._step, st, v, step_size)
        return True

    def _step(self, st, v, step_size):
        for node in self.interface["force_nodes"]:
            st.set_force(node, v[f"node{node}.force_y"], v[f"node{node}.force_z"])
        if st.drive == "torque":
            st.step(step_size, drive_torque=v["drive_torque"])
        else:
            st.step(step_size, speed=v["speed"], acceleration=v["acceleration"])
        self._publish()

    def terminate(self):
        self.phase = "terminated"

    # -- state: the stepper's numpy state is saved with the variables ----------------------------
    def _get_fmu_state(self):
        return {
            "values": dict(self.values),
            "phase": self.phase,
            "start_time": self.start_time,
            "stepper": None if self.stepper is None else self.stepper.get_state(),
        }

    def _set_fmu_state(self, state):
        def restore():
            if (state["stepper"] is None) != (self.stepper is None) and state.get("stepper_bytes") is None:
                self._fail("this FMU state was saved before (or after) initialisation and cannot be restored here")
            self.values.update(state["values"])
            self.phase, self.start_time = state["phase"], state["start_time"]
            if state.get("stepper_bytes") is not None:
                if self.stepper is None:
                    self._fail("restore a serialized state after initialisation (exitInitializationMode)")
                import base64

                self.stepper.deserialize(base64.b64decode(state["stepper_bytes"]))
            elif state["stepper"] is not None:
                self.stepper.set_state(state["stepper"])

        self._guard("setFMUstate", restore)

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        import base64

        from rotorsim.stepper import RotorStepper

        st = state["stepper"]
        data = {k: state[k] for k in ("values", "phase", "start_time")}
        data["stepper_bytes"] = None if st is None else base64.b64encode(RotorStepper.state_to_bytes(st)).decode()
        if data["stepper_bytes"] is None and state.get("stepper_bytes") is not None:
            data["stepper_bytes"] = state["stepper_bytes"]
        return json.dumps(data).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        state = json.loads(bytes(data).decode("utf-8"))
        state["stepper"] = None
        return state

    # -- modelDescription.xml: units, InitialUnknowns (pythonfmu 0.7.0 writes neither) ----------
    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        cosim = root.find("CoSimulation")
        units = Element("UnitDefinitions")
        for name, (exps, displays) in UNITS.items():
            u = SubElement(units, "Unit", {"name": name})
            attrib = {k: str(e) for k, e in zip(("kg", "m", "s", "rad"), exps) if e}
            SubElement(u, "BaseUnit", attrib)
            for dname, factor in displays:
                SubElement(u, "DisplayUnit", {"name": dname, "factor": repr(factor)})
        root.insert(list(root).index(cosim) + 1, units)
        for sv in root.find("ModelVariables"):
            real = sv.find("Real")
            if real is not None:
                unit = self.units[sv.get("name")]
                real.set("unit", unit)
                if unit in DISPLAY:
                    real.set("displayUnit", DISPLAY[unit])
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        if outputs is not None:
            initial = SubElement(structure, "InitialUnknowns")
            for unknown in outputs:
                SubElement(initial, "Unknown", {"index": unknown.get("index")})
        return root
