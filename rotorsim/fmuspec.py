"""The rotor FMU's interface: one list of variables for every FMU rotorsim builds.

Both the Python FMU (``rotorsim/fmu/rotorsim_rotor.py``) and the standalone compiled FMU
take their variables from :func:`variables`, so that an importer can swap one for the
other: the same names, value references (their order here), types, causalities,
variabilities, start values, units and descriptions.  The list depends only on the
interface description written at build time (:func:`rotorsim.fmubuild.interface`,
a JSON-able dict): the drive is chosen when the FMU is built and only that drive's
inputs and parameters exist.

Units are the FMI unit names of :data:`UNITS` (SI; display units rpm and deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .results import BEARING_VARIABLES, NODE_VARIABLES, VARIABLES

DRIVES = ("kinematic", "torque")
INITIAL_STATES = ("steady", "sag", "rest")

#: FMI unit name -> ((kg, m, s, rad) exponents, display units ((name, factor), ...)).
UNITS: dict[str, tuple[tuple[int, int, int, int], tuple[tuple[str, float], ...]]] = {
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

#: Display unit of a Real variable, by its unit.
DISPLAY_UNITS = {"rad/s": "rpm", "rad/s2": "rpm/s"}


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of the FMU.

    Attributes
    ----------
    name : str
        FMI name (``nodeK.y`` style for per-node variables, K the 1-based node).
    type : {"Real", "Integer", "Boolean", "String"}
    causality : {"parameter", "input", "output"}
    variability : {"fixed", "discrete", "continuous"}
    start : float, int, bool or str
        Start value (outputs: the value before initialisation).
    unit : str or None
        FMI unit name (Real only).
    description : str
    """

    name: str
    type: str
    causality: str
    variability: str
    start: object
    unit: str | None
    description: str

    @property
    def display_unit(self) -> str | None:
        return DISPLAY_UNITS.get(self.unit) if self.unit else None


def variables(spec: dict) -> list[FmuVariable]:
    """The FMU's variables in value-reference order (value reference = list index).

    Parameters
    ----------
    spec : dict
        The interface description (:func:`rotorsim.fmubuild.interface`): ``drive``,
        ``modes``, ``gravity``, ``unbalance``, ``initial``, ``initial_speed``,
        ``acceleration``, ``drive_torque``, ``load_torque``, ``load_viscous``,
        ``load_quadratic``, ``force_nodes``, ``forces``, ``sensor_nodes``, ``bearing_nodes``.
    """
    drive = spec["drive"]
    if drive not in DRIVES:
        raise ValueError(f"drive must be one of {', '.join(DRIVES)}, got {drive!r}")
    out: list[FmuVariable] = []

    def add(type_, name, causality, start, unit, description):
        if causality == "parameter":
            variability = "fixed"
        elif type_ == "Real":
            variability = "continuous"
        else:
            variability = "discrete"
        out.append(FmuVariable(name, type_, causality, variability, start, unit if type_ == "Real" else None, description))

    par, inp, outp = "parameter", "input", "output"
    add(
        "String",
        "scenario",
        par,
        "",
        None,
        "scenario: empty = the one embedded at build time, else a TOML file path or TOML text",
    )
    add("Integer", "modes", par, int(spec["modes"]), None, "modes per plane of the reduced model, 0 = full model")
    add("Boolean", "gravity", par, bool(spec["gravity"]), None, "apply the scenario's gravity")
    add("Real", "unbalance_scale", par, 1.0 if spec["unbalance"] else 0.0, "1", "factor on the scenario's unbalance")
    add("String", "initial", par, spec["initial"], None, "initial state: steady, sag or rest")
    if drive == "torque":
        add("Real", "initial_speed", par, float(spec["initial_speed"]), "rad/s", "spin speed at the start time")
        add("Real", "load_torque", par, float(spec["load_torque"]), "N.m", "constant load torque T_0 (against the spin)")
        add("Real", "load_viscous", par, float(spec["load_viscous"]), "N.m.s/rad", "viscous load coefficient c_1 (torque c_1 Ω)")
        add(
            "Real",
            "load_quadratic",
            par,
            float(spec["load_quadratic"]),
            "N.m.s2/rad2",
            "quadratic load coefficient c_2 (torque c_2 Ω|Ω|)",
        )
        add("Real", "drive_torque", inp, float(spec["drive_torque"]), "N.m", "drive torque on the spin, held over a step")
    else:
        add("Real", "speed", inp, float(spec["initial_speed"]), "rad/s", VARIABLES["speed"][1] + " at the start of a step")
        add(
            "Real",
            "acceleration",
            inp,
            float(spec["acceleration"]),
            "rad/s2",
            VARIABLES["acceleration"][1] + ", held over a step",
        )
    for node, (fy, fz) in zip(spec["force_nodes"], spec["forces"]):
        add("Real", f"node{node}.force_y", inp, float(fy), "N", f"external force at node {node} along y, stationary frame")
        add("Real", f"node{node}.force_z", inp, float(fz), "N", f"external force at node {node} along z, stationary frame")
    for node in spec["sensor_nodes"]:
        for k in ("y", "z"):
            unit, text = NODE_VARIABLES[k]
            add("Real", f"node{node}.{k}", outp, 0.0, unit, f"node {node}: {text}, stationary frame")
    for node in spec["bearing_nodes"]:
        for k in ("fy", "fz"):
            unit, text = BEARING_VARIABLES[k]
            add("Real", f"node{node}.bearing_{k}", outp, 0.0, unit, f"bearing at node {node}: {text}")
    for k, name in (("speed", "spin_speed"), ("angle", "spin_angle"), ("acceleration", "spin_acceleration")):
        unit, text = VARIABLES[k]
        add("Real", name, outp, 0.0, unit, text)
    return out
