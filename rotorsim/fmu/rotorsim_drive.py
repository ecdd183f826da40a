"""Example drive FMU (pythonfmu): a PI speed controller and a torque-limited motor.

Kept next to the rotor's FMU source as the other half of the co-simulation example
(fmu/README.md, fmu/cosim_runup.py): connect ``drive_torque`` to the rotor FMU's
``drive_torque`` input (rotor in torque mode) and the rotor's ``spin_speed`` to
``speed``.  The set point ramps from 0 at ``setpoint_rate`` up to ``setpoint``.

Controller (discrete, per communication step h, inputs held):
    e = Ω_set − Ω,   T_cmd = k_p e + k_i ∫e dt,   T_ref = clip(T_cmd, ±T_max)
with clamping anti-windup (the integral stops while the command saturates in the
direction of e), and a first-order motor lag T' = (T_ref − T)/τ_m, solved exactly
over the step.  Built with ``rotorsim fmu --drive-example -o Drive.fmu``; it needs only
the standard library (and pythonfmu, which the FMU bundles) in the importer's Python.
A refused call raises :class:`FmuError` (``fmi2Error`` with its text, see
rotorsim_rotor.py).
"""

from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment

#: The drive's units (its N.m/rad gain is not among the rotor's units of rotorsim.fmuspec).
UNITS = {
    "rad/s": ((0, 0, -1, 1), (("rpm", 30.0 / math.pi),)),
    "rad/s2": ((0, 0, -2, 1), (("rpm/s", 30.0 / math.pi),)),
    "N.m": ((1, 2, -2, 0), ()),
    "N.m.s/rad": ((1, 2, -1, -1), ()),
    "N.m/rad": ((1, 2, -2, -1), ()),
    "s": ((0, 0, 1, 0), ()),
}


class FmuError(Exception):
    """A refused call: fmi2Error with this text as the log message."""

    fmi_refusal = True


class RotorsimDrive(Fmi2Slave):
    author = "rotorsim contributors"
    license = "MIT"
    copyright = "Copyright (c) rotorsim contributors, MIT license"
    version = "1.0"
    description = "PI speed controller and torque-limited motor (rotorsim co-simulation example)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = "RotorsimDrive"
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=1e-3)
        self.units = {}
        self.values = {}
        self.integral = 0.0
        self.time = 0.0
        self.started = False
        par, inp, out = Fmi2Causality.parameter, Fmi2Causality.input, Fmi2Causality.output
        self._add("setpoint", par, 450.0, "rad/s", "final speed set point")
        self._add("setpoint_rate", par, 150.0, "rad/s2", "rate of the set-point ramp from 0")
        self._add("kp", par, 60.0, "N.m.s/rad", "proportional gain k_p")
        self._add("ki", par, 150.0, "N.m/rad", "integral gain k_i")
        self._add("torque_limit", par, 1500.0, "N.m", "motor torque limit T_max")
        self._add("motor_time_constant", par, 0.01, "s", "first-order motor torque lag tau_m")
        self._add("speed", inp, 0.0, "rad/s", "measured spin speed")
        self._add("drive_torque", out, 0.0, "N.m", "motor torque on the rotor")
        self._add("speed_setpoint", out, 0.0, "rad/s", "current speed set point")
        self._add("speed_error", out, 0.0, "rad/s", "set point minus measured speed")

    def _add(self, name, causality, start, unit, description):
        self.values[name] = start
        self.units[name] = unit
        variability = Fmi2Variability.fixed if causality == Fmi2Causality.parameter else Fmi2Variability.continuous
        setter = None if causality == Fmi2Causality.output else (lambda v, n=name: self._set(n, v))
        var = Real(
            name,
            causality=causality,
            variability=variability,
            description=description,
            getter=lambda n=name: self.values[n],
            setter=setter,
        )
        self.register_variable(var, nested=False)

    def _set(self, name, value):
        if not math.isfinite(value):
            raise FmuError(f"{name} must be finite, got {value}")
        self.values[name] = value

    def exit_initialization_mode(self):
        v = self.values
        for name in ("setpoint_rate", "torque_limit", "motor_time_constant"):
            if not v[name] > 0:
                raise FmuError(f"parameter {name} must be > 0, got {v[name]}")
        self.started = True
        self._outputs(0.0)

    def _setpoint(self, t):
        v = self.values
        return math.copysign(min(abs(v["setpoint"]), v["setpoint_rate"] * t), v["setpoint"])

    def _outputs(self, t):
        v = self.values
        v["speed_setpoint"] = self._setpoint(t)
        v["speed_error"] = v["speed_setpoint"] - v["speed"]

    def do_step(self, current_time, step_size):
        if not self.started:
            raise FmuError("doStep before exitInitializationMode")
        if not (step_size > 0 and math.isfinite(step_size)):
            raise FmuError(f"communication step size must be positive and finite, got {step_size}")
        v = self.values
        self._outputs(current_time)
        e = v["speed_error"]
        limit = v["torque_limit"]
        command = v["kp"] * e + v["ki"] * self.integral
        saturated = abs(command) >= limit and command * e > 0
        if not saturated:
            self.integral += e * step_size
            command = v["kp"] * e + v["ki"] * self.integral
        reference = max(-limit, min(limit, command))
        lag = math.exp(-step_size / v["motor_time_constant"])
        v["drive_torque"] = reference + (v["drive_torque"] - reference) * lag
        self.time = current_time + step_size
        self._outputs(self.time)
        return True

    def _get_fmu_state(self):
        return {"values": dict(self.values), "integral": self.integral, "time": self.time, "started": self.started}

    def _set_fmu_state(self, state):
        self.values.update(state["values"])
        self.integral, self.time, self.started = state["integral"], state["time"], state["started"]

    def to_xml(self, model_options=None):
        from xml.etree.ElementTree import Element, SubElement

        root = super().to_xml(model_options or {})
        root.set("generationTool", "rotorsim (rotorsim FMI 2.0 backend; pythonfmu model description)")
        units = Element("UnitDefinitions")
        for name, (exps, displays) in UNITS.items():
            u = SubElement(units, "Unit", {"name": name})
            SubElement(u, "BaseUnit", {k: str(e) for k, e in zip(("kg", "m", "s", "rad"), exps) if e})
            for dname, factor in displays:
                SubElement(u, "DisplayUnit", {"name": dname, "factor": repr(factor)})
        root.insert(list(root).index(root.find("CoSimulation")) + 1, units)
        for sv in root.find("ModelVariables"):
            sv.find("Real").set("unit", self.units[sv.get("name")])
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for unknown in structure.find("Outputs"):
            SubElement(initial, "Unknown", {"index": unknown.get("index")})
        return root
