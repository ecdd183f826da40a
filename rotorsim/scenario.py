"""Scenario files (TOML) -> model and run settings, with the error messages.

Every problem is reported as one :class:`ScenarioError` naming the file, the key
(a path such as ``elements[3].length``) and what is allowed.  The schema is
documented in ``docs/scenario-format.md``; :data:`SCHEMA` below is the one source
of the keys, their units and their limits.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import sys
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .model import (
    Bearing,
    Disk,
    Material,
    ModelError,
    ModelOptions,
    Pedestal,
    PointMass,
    Rotor,
    ShaftElement,
    round_shear_factor,
)


class ScenarioError(ValueError):
    """A scenario that cannot be used: ``file: key: problem``."""

    def __init__(self, file: str, key: str, problem: str):
        self.file, self.key, self.problem = file, key, problem
        super().__init__(f"{file}: {key}: {problem}" if key else f"{file}: {problem}")


# Key specs: name -> (kind, limit, default, unit/description).  kinds: "float", "floats" (a number
# or a list of numbers), "int", "bool", "str", "vec2", "vec4", "table"; limits: ">0", ">=0", "any", a tuple of choices, or None.
_REQ = object()

SCHEMA: dict[str, dict[str, tuple]] = {
    "model": {
        "rotary_inertia": ("bool", None, True, "rotary inertia of the shaft sections"),
        "shear": ("bool", None, True, "transverse shear (Timoshenko)"),
        "hysteresis": ("str", ("paper", "complex"), "paper", "hysteretic damping model"),
        "gravity_load": ("str", ("lumped", "consistent"), "lumped", "shaft weight as in Eq. 22 or consistent"),
    },
    "material": {
        "young_modulus": ("float", ">0", _REQ, "Pa"),
        "density": ("float", ">0", _REQ, "kg/m3"),
        "poisson_ratio": ("float", (-1.0, 0.5), 0.3, "-"),
        "shear_modulus": ("float", ">0", None, "Pa (default E/(2(1+nu)))"),
    },
    "element": {
        "length": ("float", ">0", _REQ, "m"),
        "material": ("str", None, _REQ, "name of a [materials.NAME] table"),
        "radius": ("float", ">0", None, "m, solid round section (or give area, Iy, Iz)"),
        "inner_radius": ("float", ">=0", 0.0, "m, bore of a round section"),
        "area": ("float", ">0", None, "m2"),
        "Iy": ("float", ">0", None, "m4, second moment about the principal y axis"),
        "Iz": ("float", ">0", None, "m4, second moment about the principal z axis"),
        "shear_factor": ("float", ">0", None, "- (default Cowper round 6(1+nu)/(7+6nu))"),
        "principal_angle": ("float", "any", 0.0, "rad, Eq. B-3"),
        "principal_angle_deg": ("float", "any", None, "deg, alternative to principal_angle"),
        "internal_viscous": ("float", ">=0", 0.0, "s, eta_v of Eq. 19"),
        "loss_factor": ("float", ">=0", 0.0, "-, eta_h of Eq. 14"),
        "eccentricity": ("vec4", "any", (0.0, 0.0, 0.0, 0.0), "m, [Ym(0), Zm(0), Ym(l), Zm(l)] in R"),
        "subdivisions": ("int", ">0", 1, "equal finite elements in this element"),
        "count": ("int", ">0", 1, "repeat this element this many times in a row"),
        "layers": ("table", None, None, "[[elements.layers]]: round sections in parallel between the same nodes"),
    },
    "layer": {
        "material": ("str", None, _REQ, "name of a [materials.NAME] table"),
        "radius": ("float", ">0", _REQ, "m, outer radius of the layer"),
        "inner_radius": ("float", ">=0", 0.0, "m, bore of the layer"),
        "shear_factor": ("float", ">0", None, "- (default Cowper round 6(1+nu)/(7+6nu))"),
    },
    "disk": {
        "node": ("int", ">0", _REQ, "1-based node"),
        "mass": ("float", ">0", _REQ, "kg"),
        "Ix": ("float", ">=0", 0.0, "kg m2, polar"),
        "Iy": ("float", ">=0", 0.0, "kg m2"),
        "Iz": ("float", ">=0", 0.0, "kg m2"),
        "Iyz": ("float", "any", 0.0, "kg m2, product of inertia"),
        "eccentricity": ("vec2", "any", (0.0, 0.0), "m, [Ym, Zm] in R"),
    },
    "bearing": {
        "node": ("int", ">0", _REQ, "1-based node"),
        "k": ("floats", ">=0", None, "N/m, isotropic stiffness (Eq. 24)"),
        "c": ("floats", ">=0", None, "N s/m, isotropic damping"),
        "k_yz": ("floats", "any", None, "N/m, cross-coupled stiffness (k_zy = -k_yz)"),
        "c_yz": ("floats", "any", None, "N s/m, cross-coupled damping"),
        "kyy": ("floats", ">=0", None, "N/m, stationary frame"),
        "kzz": ("floats", ">=0", None, "N/m"),
        "kyz": ("floats", "any", None, "N/m"),
        "kzy": ("floats", "any", None, "N/m"),
        "cyy": ("floats", ">=0", None, "N s/m"),
        "czz": ("floats", ">=0", None, "N s/m"),
        "cyz": ("floats", "any", None, "N s/m"),
        "czy": ("floats", "any", None, "N s/m"),
        "speeds_rpm": ("floats", ">=0", None, "rpm, speeds of a coefficient table (then lists, one value per speed)"),
        "extrapolation": ("str", ("error", "hold", "linear"), "error", "outside the table: refuse, hold, extend"),
        "interpolation": ("str", ("linear", "pchip"), "linear", "between the table's speeds: linear or PCHIP"),
    },
    "point_mass": {
        "node": ("int", ">0", _REQ, "1-based node"),
        "mass": ("float", ">0", _REQ, "kg"),
        "polar_inertia": ("float", ">=0", 0.0, "kg m2, about the shaft axis"),
        "transverse_inertia": ("float", ">=0", 0.0, "kg m2, about a diameter"),
    },
    "spring": {
        "node": ("int", ">0", _REQ, "1-based node"),
        "k": ("float", ">=0", None, "N/m, isotropic stiffness to ground"),
        "kyy": ("float", ">=0", None, "N/m, stationary frame"),
        "kzz": ("float", ">=0", None, "N/m"),
        "kyz": ("float", "any", 0.0, "N/m"),
        "kzy": ("float", "any", 0.0, "N/m"),
    },
    "damper": {
        "node": ("int", ">0", _REQ, "1-based node"),
        "c": ("float", ">=0", None, "N s/m, isotropic damping to ground"),
        "cyy": ("float", ">=0", None, "N s/m, stationary frame"),
        "czz": ("float", ">=0", None, "N s/m"),
        "cyz": ("float", "any", 0.0, "N s/m"),
        "czy": ("float", "any", 0.0, "N s/m"),
    },
    "rigid_support": {
        "node": ("int", ">0", _REQ, "1-based node (translations held, rotations free)"),
    },
    "pedestal": {
        "node": ("int", ">0", _REQ, "1-based node whose support sits on the pedestal"),
        "mass": ("float", ">0", _REQ, "kg"),
        "k": ("float", ">0", None, "N/m, isotropic stiffness of the pedestal's support to ground"),
        "c": ("float", ">=0", None, "N s/m, isotropic damping to ground"),
        "kyy": ("float", ">0", None, "N/m, stationary frame"),
        "kzz": ("float", ">0", None, "N/m"),
        "kyz": ("float", "any", None, "N/m"),
        "kzy": ("float", "any", None, "N/m"),
        "cyy": ("float", ">=0", None, "N s/m"),
        "czz": ("float", ">=0", None, "N s/m"),
        "cyz": ("float", "any", None, "N s/m"),
        "czy": ("float", "any", None, "N s/m"),
    },
    "loads": {
        "gravity": ("vec2", "any", (-9.80665, 0.0), "m/s2, stationary (g_y, g_z); [0, 0] for none"),
        "unbalance_scale": ("float", "any", 1.0, "factor on every eccentricity"),
    },
}

#: Largest mesh accepted: 4 (n + 1) DOFs for n finite elements, held sparse, so that assembly,
#: the lowest modes and the reduced time domain grow linearly (benchmarks/scaling.py: 20000
#: elements assemble, give their lowest modes and a reduced run-up in a few hundred MB); the
#: analyses of every mode (dense eigenvalue problems, O((8 n)^3)) are for small meshes only.
MAX_FINITE_ELEMENTS = 20000

#: Deepest nesting of tables and arrays accepted (the format itself needs 4: simulation.table[i][j]).
MAX_NESTING = 16

_TOP = (
    "title", "description", "model", "materials", "elements", "disks", "point_masses", "bearings", "springs",
    "dampers", "rigid_supports", "pedestals", "loads", "simulation", "fmu",
)  # fmt: skip


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario: the rotor, its loads and the raw tables the runners read."""

    path: str
    text: str
    title: str
    rotor: Rotor
    gravity: tuple[float, float]
    unbalance_scale: float
    simulation: dict = field(default_factory=dict)
    fmu: dict = field(default_factory=dict)

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.text.encode()).hexdigest()


class _Reader:
    def __init__(self, file: str):
        self.file = file

    def error(self, key: str, problem: str) -> ScenarioError:
        return ScenarioError(self.file, key, problem)

    def table(self, data: Any, key: str) -> dict:
        if not isinstance(data, dict):
            raise self.error(key, f"must be a table, got {type(data).__name__}")
        return data

    def value(self, kind: str, limit, raw: Any, key: str, unit: str):
        def bad(what):
            return self.error(key, f"{what} ({unit})")

        if kind == "bool":
            if not isinstance(raw, bool):
                raise bad(f"must be true or false, got {raw!r}")
            return raw
        if kind == "str":
            if not isinstance(raw, str):
                raise bad(f"must be a string, got {raw!r}")
            if isinstance(limit, tuple) and raw not in limit:
                raise self.error(key, f"must be one of {', '.join(map(repr, limit))}, got {raw!r}")
            return raw
        if kind == "int_or_auto":
            if raw == "auto":
                return raw
            if isinstance(raw, bool) or not isinstance(raw, int):
                raise bad(f'must be an integer or "auto", got {raw!r}')
            return self.value("int", limit, raw, key, unit)
        if kind == "int":
            if isinstance(raw, bool) or not isinstance(raw, int):
                raise bad(f"must be an integer, got {raw!r}")
            if limit == ">0" and raw <= 0:
                raise bad(f"must be a positive integer, got {raw}")
            if limit == ">=0" and raw < 0:
                raise bad(f"must be >= 0, got {raw}")
            return raw
        if kind == "table":
            return raw
        if kind == "floats":
            if isinstance(raw, list):
                if not raw:
                    raise bad("must be a number or a non-empty list of numbers, got []")
                return tuple(self.value("float", limit, v, f"{key}[{i}]", unit) for i, v in enumerate(raw, start=1))
            return self.value("float", limit, raw, key, unit)
        if kind in ("vec2", "vec4"):
            n = 2 if kind == "vec2" else 4
            if not isinstance(raw, list) or len(raw) != n:
                raise bad(f"must be a list of {n} numbers, got {raw!r}")
            return tuple(self.value("float", "any", v, f"{key}[{i}]", unit) for i, v in enumerate(raw, start=1))
        # float
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise bad(f"must be a number, got {raw!r}")
        try:
            x = float(raw)
        except OverflowError:  # an integer beyond the float range
            raise bad(f"must be finite, got an integer of {len(str(abs(raw)))} digits") from None
        if not math.isfinite(x):
            raise bad(f"must be finite, got {raw!r}")
        if x != 0.0 and abs(x) < sys.float_info.min:
            # Subnormal: a few significant bits at most; products with it underflow to 0 and
            # the model comes out singular far from this key.
            least = (
                f"at least {sys.float_info.min:.3g}" if limit == ">0" else f"0 or at least {sys.float_info.min:.3g} in magnitude"
            )
            raise bad(f"must be {least} (a subnormal number has lost its precision), got {raw!r}")
        if limit == ">0" and not x > 0:
            raise bad(f"must be > 0, got {raw!r}")
        if limit == ">=0" and not x >= 0:
            raise bad(f"must be >= 0, got {raw!r}")
        if isinstance(limit, tuple) and not limit[0] < x < limit[1]:
            raise bad(f"must be between {limit[0]} and {limit[1]}, got {raw!r}")
        return x

    def fields(self, data: Any, spec: str, key: str) -> dict:
        data = self.table(data, key)
        schema = SCHEMA[spec]
        unknown = [k for k in data if k not in schema]
        if unknown:
            raise self.error(f"{key}.{unknown[0]}", f"unknown key; allowed keys: {', '.join(schema)}")
        out = {}
        for name, (kind, limit, default, unit) in schema.items():
            if name in data:
                out[name] = self.value(kind, limit, data[name], f"{key}.{name}", unit)
            elif default is _REQ:
                raise self.error(f"{key}.{name}", f"missing; required ({unit})")
            else:
                out[name] = default
        return out


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raises :class:`ScenarioError` on any problem."""
    path = Path(path)
    file = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(file, "", f"cannot read the file: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ScenarioError(file, "", "is not UTF-8 text") from None
    return loads(text, file)


def loads(text: str, file: str = "<scenario>") -> Scenario:
    """Validate scenario ``text``; ``file`` is the name used in error messages."""
    rd = _Reader(file)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(file, "", f"is not valid TOML: {exc}") from None
    except RecursionError:  # the parser recurses once per level of arrays or inline tables
        raise ScenarioError(
            file,
            "",
            f"is nested too deeply for the TOML parser (hundreds of arrays or tables inside one another); at most {MAX_NESTING} levels",
        ) from None
    _check_nesting(rd, data)
    unknown = [k for k in data if k not in _TOP]
    if unknown:
        raise rd.error(unknown[0], f"unknown top-level key; allowed: {', '.join(_TOP)}")

    opts = rd.fields(data.get("model", {}), "model", "model")
    options = ModelOptions(**opts)

    materials: dict[str, Material] = {}
    for name, table in rd.table(data.get("materials", {}), "materials").items():
        f = rd.fields(table, "material", f"materials.{name}")
        if f["shear_modulus"] is None:
            f.pop("shear_modulus")
        materials[name] = Material(name=name, **f)
    if not materials:
        raise rd.error("materials", "missing; define at least one [materials.NAME] table")

    loads_ = rd.fields(data.get("loads", {}), "loads", "loads")
    scale = loads_["unbalance_scale"]

    raw_elements = data.get("elements")
    if isinstance(raw_elements, dict):
        raise rd.error("elements", "must be an array of [[elements]] tables (double brackets), got a single table")
    if not isinstance(raw_elements, list) or not raw_elements:
        raise rd.error("elements", "missing or empty; give the shaft as [[elements]] tables in axial order")
    elements = []
    element_keys = []  # the table each element comes from, for error messages
    fe_total = 0
    for i, table in enumerate(raw_elements, start=1):
        key = f"elements[{i}]"
        f = rd.fields(table, "element", key)
        fe_total += f["count"] * f["subdivisions"]
        if fe_total > MAX_FINITE_ELEMENTS:
            given = [k for k in ("count", "subdivisions") if k in table]
            raise rd.error(
                f"{key}.{max(given, key=lambda k: f[k])}" if given else "elements",
                f"the mesh reaches {fe_total} finite elements at {key}; at most {MAX_FINITE_ELEMENTS} in all; "
                "use fewer count or subdivisions",
            )
        if f["material"] not in materials:
            raise rd.error(f"{key}.material", f"unknown material {f['material']!r}; defined: {', '.join(materials)}")
        mat = materials[f["material"]]
        if f["radius"] is not None:
            if any(f[k] is not None for k in ("area", "Iy", "Iz")):
                raise rd.error(key, "give either radius (round section) or area, Iy and Iz, not both")
            ro, ri = f["radius"], f["inner_radius"]
            if ri >= ro:
                raise rd.error(f"{key}.inner_radius", f"must be smaller than radius {ro} m, got {ri} m")
            try:
                area = math.pi * (ro**2 - ri**2)
                Iy = Iz = math.pi * (ro**4 - ri**4) / 4.0
            except OverflowError:
                raise rd.error(f"{key}.radius", f"too large: radius**4 overflows, got {ro!r} (m)") from None
            if not (area > 0 and Iy > 0):
                raise rd.error(f"{key}.radius", f"too small: the section area or inertia underflows to 0, got {ro!r} (m)")
            shear_factor = f["shear_factor"] or round_shear_factor(mat.poisson_ratio)
        else:
            if "inner_radius" in table:
                raise rd.error(f"{key}.inner_radius", "applies to a round section only; give radius, or leave it out")
            missing = [k for k in ("area", "Iy", "Iz") if f[k] is None]
            if missing:
                raise rd.error(f"{key}.{missing[0]}", "missing; give radius, or all of area, Iy and Iz")
            area, Iy, Iz = f["area"], f["Iy"], f["Iz"]
            if f["shear_factor"] is None and not options.shear:
                f["shear_factor"] = 1.0  # unused: shear is off
            if f["shear_factor"] is None:
                raise rd.error(f"{key}.shear_factor", "missing; required with area/Iy/Iz (Cowper: 13.0/15.3 rectangle)")
            shear_factor = f["shear_factor"]
        angle = f["principal_angle"]
        if f["principal_angle_deg"] is not None:
            if "principal_angle" in table:
                raise rd.error(key, "give principal_angle (rad) or principal_angle_deg, not both")
            angle = math.radians(f["principal_angle_deg"])
        element = ShaftElement(
            length=f["length"],
            area=area,
            Iy=Iy,
            Iz=Iz,
            material=mat,
            shear_factor=shear_factor,
            principal_angle=angle,
            internal_viscous=f["internal_viscous"],
            loss_factor=f["loss_factor"],
            eccentricity=_check_scaled(rd, f"{key}.eccentricity", tuple(scale * e for e in f["eccentricity"]), scale),
            subdivisions=f["subdivisions"],
        )
        if f["layers"] is not None:
            element = dataclasses.replace(element, layers=_layers(rd, key, f["layers"], element.length, materials))
        _check_element(rd, key, element, options)
        elements.extend([element] * f["count"])
        element_keys.extend([key] * f["count"])
    n_nodes = len(elements) + 1

    disks = []
    raw = data.get("disks", [])
    if not isinstance(raw, list):
        raise rd.error("disks", "must be an array of [[disks]] tables")
    for i, table in enumerate(raw, start=1):
        key = f"disks[{i}]"
        f = rd.fields(table, "disk", key)
        _check_node(rd, f"{key}.node", f["node"], n_nodes)
        if abs(f["Iyz"]) > math.sqrt(f["Iy"]) * math.sqrt(f["Iz"]):  # no overflow of Iyz**2
            raise rd.error(
                f"{key}.Iyz",
                f"|Iyz| must not exceed sqrt(Iy Iz) = {math.sqrt(f['Iy'] * f['Iz']):.6g} kg m2 (a positive "
                f"semi-definite inertia tensor), got {f['Iyz']!r}",
            )
        ecc = (scale * f["eccentricity"][0], scale * f["eccentricity"][1])
        _check_scaled(rd, f"{key}.eccentricity", ecc, scale)
        disks.append(Disk(f["node"], f["mass"], f["Ix"], f["Iy"], f["Iz"], f["Iyz"], ecc))

    bearings = []
    raw = data.get("bearings", [])
    if not isinstance(raw, list):
        raise rd.error("bearings", "must be an array of [[bearings]] tables")
    for i, table in enumerate(raw, start=1):
        key = f"bearings[{i}]"
        f = rd.fields(table, "bearing", key)
        _check_node(rd, f"{key}.node", f["node"], n_nodes)
        iso = [k for k in ("k", "c", "k_yz", "c_yz") if f[k] is not None]
        full = [k for k in ("kyy", "kzz", "kyz", "kzy", "cyy", "czz", "cyz", "czy") if f[k] is not None]
        if iso and full:
            raise rd.error(f"{key}.{full[0]}", "mixes the isotropic form (k, c, k_yz, c_yz) with the general one")
        speeds = f["speeds_rpm"]
        table = {"extrapolation": f["extrapolation"], "interpolation": f["interpolation"]}
        if speeds is not None:
            speeds = speeds if isinstance(speeds, tuple) else (speeds,)
            if any(b <= a for a, b in zip(speeds, speeds[1:])):
                raise rd.error(f"{key}.speeds_rpm", f"must increase strictly (rpm), got {list(speeds)}")
            table["speeds"] = tuple(v * math.pi / 30.0 for v in speeds)
        for name in iso + full:
            if isinstance(f[name], tuple):
                if speeds is None:
                    raise rd.error(f"{key}.{name}", "is a list, which needs speeds_rpm (one value per speed)")
                if len(f[name]) != len(speeds):
                    raise rd.error(f"{key}.{name}", f"has {len(f[name])} values for {len(speeds)} speeds_rpm; give one per speed")
        if full:
            missing = [k for k in ("kyy", "kzz") if f[k] is None]
            if missing:
                raise rd.error(f"{key}.{missing[0]}", "missing; the general form needs at least kyy and kzz (N/m)")
            g = {k: (0.0 if f[k] is None else f[k]) for k in ("kyy", "kzz", "kyz", "kzy", "cyy", "czz", "cyz", "czy")}
            bearings.append(Bearing(node=f["node"], **g, **table))
        else:
            if f["k"] is None:
                raise rd.error(f"{key}.k", "missing; give k (N/m) or the general kyy, kzz, ...")
            zero = lambda x: 0.0 if x is None else x  # noqa: E731
            bearings.append(Bearing.isotropic(f["node"], f["k"], zero(f["c"]), zero(f["k_yz"]), zero(f["c_yz"]), **table))
    nodes = [b.node for b in bearings]
    dup = sorted({n for n in nodes if nodes.count(n) > 1})
    if dup:
        raise rd.error("bearings", f"two bearings at node {dup[0]}; combine them into one")
    support_keys = [f"bearings[{i}]" for i in range(1, len(bearings) + 1)]
    point_masses, pedestals = _point_masses_and_supports(rd, data, n_nodes, elements, options, bearings, support_keys)

    for name in ("simulation", "fmu"):
        if name in data:
            rd.table(data[name], name)
    rotor = Rotor(tuple(elements), tuple(disks), tuple(bearings), options, tuple(point_masses), tuple(pedestals))
    for key in ("title", "description"):
        if key in data and not isinstance(data[key], str):
            raise rd.error(key, f"must be a string, got {data[key]!r}")
    _check_matrices(rd, rotor, element_keys, support_keys)
    title = data.get("title", Path(file).stem)
    return Scenario(
        path=file,
        text=text,
        title=title,
        rotor=rotor,
        gravity=loads_["gravity"],
        unbalance_scale=scale,
        simulation=data.get("simulation", {}),
        fmu=data.get("fmu", {}),
    )


def _array(rd: _Reader, data: dict, name: str) -> list:
    raw = data.get(name, [])
    if not isinstance(raw, list):
        raise rd.error(name, f"must be an array of [[{name}]] tables (double brackets)")
    return raw


def _point_masses_and_supports(rd, data, n_nodes, elements, options, bearings, support_keys):
    """[[point_masses]], [[springs]], [[dampers]], [[rigid_supports]] and [[pedestals]].

    Springs, dampers and rigid supports are appended to ``bearings`` (the same element,
    :attr:`Bearing.kind` tells them apart) and their keys to ``support_keys``; returns the
    point masses and the pedestals.
    """
    from .elements.bearing import rigid_support

    point_masses = []
    for i, table in enumerate(_array(rd, data, "point_masses"), start=1):
        key = f"point_masses[{i}]"
        f = rd.fields(table, "point_mass", key)
        _check_node(rd, f"{key}.node", f["node"], n_nodes)
        point_masses.append(PointMass(f["node"], f["mass"], f["polar_inertia"], f["transverse_inertia"]))

    for name, spec, symbol in (("springs", "spring", "k"), ("dampers", "damper", "c")):
        for i, table in enumerate(_array(rd, data, name), start=1):
            key = f"{name}[{i}]"
            f = rd.fields(table, spec, key)
            _check_node(rd, f"{key}.node", f["node"], n_nodes)
            yy, zz, yz, zy = (symbol + s for s in ("yy", "zz", "yz", "zy"))
            if f[symbol] is not None:
                given = [k for k in (yy, zz) if k in table]
                if given:
                    raise rd.error(f"{key}.{given[0]}", f"give {symbol} (isotropic) or {yy} and {zz}, not both")
                f[yy] = f[zz] = f[symbol]
            else:
                missing = [k for k in (yy, zz) if f[k] is None]
                if missing:
                    raise rd.error(f"{key}.{missing[0]}", f"missing; give {symbol} (isotropic) or both {yy} and {zz}")
            build = Bearing.spring if spec == "spring" else Bearing.damper
            bearings.append(build(f["node"], **{yy: f[yy], zz: f[zz], yz: f[yz], zy: f[zy]}))
            support_keys.append(key)

    for i, table in enumerate(_array(rd, data, "rigid_supports"), start=1):
        key = f"rigid_supports[{i}]"
        f = rd.fields(table, "rigid_support", key)
        _check_node(rd, f"{key}.node", f["node"], n_nodes)
        bearings.append(rigid_support(tuple(elements), f["node"], options))
        support_keys.append(key)

    # One support element per node: the outputs (bearing forces) are keyed by node.
    first: dict[int, str] = {}
    for b, key in zip(bearings, support_keys):
        if b.node in first:
            raise rd.error(
                f"{key}.node",
                f"node {b.node} already has a support ({first[b.node]}); one support element per node: give a "
                "bearing both k and c rather than a bearing and a spring or damper",
            )
        first[b.node] = key

    pedestals = []
    for i, table in enumerate(_array(rd, data, "pedestals"), start=1):
        key = f"pedestals[{i}]"
        f = rd.fields(table, "pedestal", key)
        _check_node(rd, f"{key}.node", f["node"], n_nodes)
        if f["node"] not in first:
            raise rd.error(
                f"{key}.node",
                f"no bearing, spring, damper or rigid support at node {f['node']} to sit on the pedestal",
            )
        if any(p.node == f["node"] for p in pedestals):
            raise rd.error(f"{key}.node", f"a second pedestal at node {f['node']}; at most one per node")
        sup = next(b for b in bearings if b.node == f["node"])
        if not sup.is_isotropic:
            raise rd.error(
                first[f["node"]],
                f"sits on {key} and is anisotropic: a support on a pedestal must be isotropic (kyy = kzz, "
                "kzy = -kyz, the same for c); give the anisotropy to the pedestal (kyy, kzz, ... of its support)",
            )
        iso = [k for k in ("k", "c") if f[k] is not None]
        full = [k for k in ("kyy", "kzz", "kyz", "kzy", "cyy", "czz", "cyz", "czy") if f[k] is not None]
        if iso and full:
            raise rd.error(f"{key}.{full[0]}", "mixes the isotropic form (k, c) with the general one (kyy, kzz, ...)")
        if full:
            missing = [k for k in ("kyy", "kzz") if f[k] is None]
            if missing:
                raise rd.error(f"{key}.{missing[0]}", "missing; the general form needs at least kyy and kzz (N/m)")
            g = {k: (0.0 if f[k] is None else f[k]) for k in ("kyy", "kzz", "kyz", "kzy", "cyy", "czz", "cyz", "czy")}
            pedestals.append(Pedestal(f["node"], f["mass"], **g))
        else:
            if f["k"] is None:
                raise rd.error(f"{key}.k", "missing; give k (N/m) or the general kyy, kzz, ... of the pedestal's support")
            pedestals.append(Pedestal.isotropic(f["node"], f["mass"], f["k"], f["c"] or 0.0))
    return point_masses, pedestals


def _check_nesting(rd: _Reader, data: dict) -> None:
    """Refuse tables and arrays nested beyond MAX_NESTING (walked without recursion)."""
    stack: list[tuple[Any, str, int]] = [(data, "", 0)]
    while stack:
        value, key, depth = stack.pop()
        if isinstance(value, dict):
            children = [(f"{key}.{k}" if key else str(k), v) for k, v in value.items()]
        elif isinstance(value, list):
            children = [(f"{key}[{i}]", v) for i, v in enumerate(value, start=1)]
        else:
            continue
        if depth >= MAX_NESTING:
            raise rd.error(
                key, f"tables and arrays are nested more than {MAX_NESTING} levels deep here; scenarios need at most 4"
            )
        stack.extend((v, k, depth + 1) for k, v in children)


def _check_node(rd: _Reader, key: str, node: int, n_nodes: int) -> None:
    if not 1 <= node <= n_nodes:
        raise rd.error(key, f"node {node} does not exist; this shaft has nodes 1 .. {n_nodes}")


def _check_scaled(rd: _Reader, key: str, ecc: tuple, scale: float) -> tuple:
    if not all(math.isfinite(x) for x in ecc):
        raise rd.error(key, f"times [loads].unbalance_scale = {scale!r} overflows to {ecc} (m)")
    return ecc


def _layers(rd: _Reader, key: str, raw, length: float, materials: dict) -> tuple[ShaftElement, ...]:
    """The [[elements.layers]] of an element: round sections of its length, assembled in parallel."""
    if not isinstance(raw, list):
        raise rd.error(f"{key}.layers", "must be an array of [[elements.layers]] tables")
    out = []
    for j, table in enumerate(raw, start=1):
        where = f"{key}.layers[{j}]"
        f = rd.fields(table, "layer", where)
        if f["material"] not in materials:
            raise rd.error(f"{where}.material", f"unknown material {f['material']!r}; defined: {', '.join(materials)}")
        mat = materials[f["material"]]
        ro, ri = f["radius"], f["inner_radius"]
        if ri >= ro:
            raise rd.error(f"{where}.inner_radius", f"must be smaller than radius {ro} m, got {ri} m")
        inertia = math.pi * (ro**4 - ri**4) / 4.0
        out.append(
            ShaftElement(
                length=length, area=math.pi * (ro**2 - ri**2), Iy=inertia, Iz=inertia, material=mat,
                shear_factor=f["shear_factor"] or round_shear_factor(mat.poisson_ratio),
            )
        )  # fmt: skip
    return tuple(out)


def _check_element(rd: _Reader, key: str, element: ShaftElement, options: ModelOptions) -> None:
    """Element matrices that overflow (or divide by an underflowed length) are reported here."""
    import numpy as np

    from .elements.shaft import shaft_matrices

    try:
        with np.errstate(all="ignore"):
            m = shaft_matrices(element.split()[0], options)
        finite = all(np.all(np.isfinite(getattr(m, k))) for k in ("M", "W", "N", "K", "C", "K_hyst", "U", "V", "L_Y", "L_Z"))
    except ArithmeticError:  # ZeroDivisionError, OverflowError in the scalar arithmetic
        finite = False
    if not finite:
        raise rd.error(
            key,
            f"the element matrices overflow (length {element.length:g} m, area {element.area:g} m2, Iy {element.Iy:g}, "
            f"Iz {element.Iz:g} m4, E {element.material.young_modulus:g} Pa, density {element.material.density:g} "
            "kg/m3): these values are beyond the range of double precision together",
        )


def _check_matrices(rd: _Reader, rotor: Rotor, element_keys: list[str], support_keys: list[str]) -> None:
    """Finite assembled matrices, and a mass matrix that is positive definite and not singular.

    A singular mass matrix comes from rotary inertia off with Euler beams (massless rotations),
    or from a shaft whose mass is negligible next to the disks'.
    """
    import numpy as np

    from .assembly import IllConditionedWarning, assemble, conditioning
    from .system import MATRIX_NAMES

    try:
        # The warning is for whoever assembles the accepted model (the CLI does), not for the check.
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", IllConditionedWarning)
            system = assemble(rotor)
    except ModelError as exc:
        raise rd.error("", str(exc)) from None
    names = ("M", "C", "G", "K", "D", "N", "H", "U", "V", "L_Y", "L_Z")

    def largest_key() -> str:
        """The element, disk or bearing with the largest entries: where to scale the values down."""
        with np.errstate(all="ignore"):
            f64 = np.float64
            sizes = [(max(f64(e.material.young_modulus) * max(e.Iy, e.Iz) / f64(e.length) ** 3, f64(e.material.density) * e.area), k)
                     for e, k in zip(rotor.elements, element_keys)]  # fmt: skip
            sizes += [(max(d.mass, d.Ix, d.Iy, d.Iz, abs(d.Iyz), *(f64(d.mass) * abs(x) for x in d.eccentricity)), f"disks[{i}]")
                      for i, d in enumerate(rotor.disks, start=1)]  # fmt: skip
            sizes += [(b.largest_coefficient(), k) for b, k in zip(rotor.bearings, support_keys)]
            sizes += [(p.mass, f"point_masses[{i}]") for i, p in enumerate(rotor.point_masses, start=1)]
            sizes += [(max(p.mass, p.support.largest_coefficient()), f"pedestals[{i}]")
                      for i, p in enumerate(rotor.pedestals, start=1)]  # fmt: skip
            return max(sizes, key=lambda sk: sk[0] if sk[0] == sk[0] else np.inf)[1]

    def values(k):  # the stored entries only: a large model's matrices are never made dense
        return system.sparse.__getattr__(k).data if k in MATRIX_NAMES else getattr(system, k)

    if not all(np.all(np.isfinite(values(k))) for k in names):
        # Each component is finite on its own (checked above); their sum overflowed: name the largest.
        raise rd.error(largest_key(), "the assembled matrices overflow (a sum beyond 1.8e308); scale the values down")
    # The analyses multiply these matrices together (norms, factorizations, M⁻¹K, eigenvalues):
    # entries beyond 1e100 overflow there although they are finite here.
    biggest = max(float(np.abs(values(k)).max(initial=0.0)) for k in names)
    if biggest > 1e100:
        raise rd.error(
            largest_key(),
            f"matrix entries reach {biggest:.3g}: beyond 1e100 the analyses overflow double precision; scale the values down",
        )
    with np.errstate(all="ignore"):
        cond = conditioning(system)[0]  # O(n), not the O(n^3) of an SVD
    if not np.isfinite(cond) or cond > 1e14:
        what = f"condition number {cond:.3g}" if np.isfinite(cond) else "not positive definite"
        if not rotor.options.rotary_inertia:
            raise rd.error(
                "model.rotary_inertia",
                f"the mass matrix is singular ({what}); massless rotations need "
                "rotary_inertia = true or disks with Iy, Iz > 0 at every node",
            )
        raise rd.error(
            "elements",
            f"the mass matrix is singular ({what}): the shaft's mass is negligible next to the disks' "
            "(check density, area, Iy and Iz against the disks' mass and inertia)",
        )


# -- [simulation] table ---------------------------------------------------------------------

#: Bounds on a run: samples (held in memory, about 300 bytes each for 3 nodes) and segments.
MAX_SAMPLES = 10_000_000
MAX_SEGMENTS = 1_000_000

SIMULATION_SCHEMA: dict[str, tuple] = {
    "duration": ("float", ">0", _REQ, "s, simulated time"),
    "sample_rate": ("float", ">0", 1000.0, "Hz, output samples"),
    "profile": ("str", ("constant", "ramp", "table", "torque"), _REQ, "spin-speed profile"),
    "speed_rpm": ("float", ">=0", None, "rpm, constant profile"),
    "start_rpm": ("float", ">=0", None, "rpm, ramp start"),
    "stop_rpm": ("float", ">=0", None, "rpm, ramp end"),
    "acceleration_rpm_per_s": ("float", ">0", None, "rpm/s, ramp rate (default: reach stop_rpm at duration)"),
    "table": ("table", None, None, "[[t_s, rpm], ...] piecewise-linear profile"),
    "drive_torque": ("float", "any", None, "N m, torque profile"),
    "load_torque": ("float", ">=0", 0.0, "N m, constant load torque"),
    "load_viscous": ("float", ">=0", 0.0, "N m s/rad"),
    "load_quadratic": ("float", ">=0", 0.0, "N m s2/rad2"),
    "initial_rpm": ("float", ">=0", 0.0, "rpm, torque profile start"),
    "modes": (
        "int_or_auto",
        ">=0",
        0,
        'modes per plane of the reduced model, 0 = full model, "auto" = those below 2 x order x the top speed',
    ),
    "method": (
        "str",
        ("auto", "exact", "DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"),
        "auto",
        "auto: exact transition at constant speed, Magnus where the speed changes, else solve_ivp; or a solve_ivp method",
    ),
    "ivp_method": (
        "str",
        ("auto", "DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"),
        "auto",
        "solve_ivp method where method = auto integrates with it: auto picks Radau for a stiff model, else DOP853",
    ),
    "rtol": ("float", (0.0, 1.0), 1e-7, "relative tolerance"),
    "atol": ("float", ">0", None, "absolute tolerance (default scaled from the static response)"),
    "initial": ("str", ("steady", "sag", "rest"), "steady", "initial state"),
    "amplitude_limit": ("float", ">0", 0.01, "m, stop as unstable beyond this radius"),
    "outputs": ("table", None, None, "list of 1-based nodes to record (default all)"),
    "gravity": ("bool", None, True, "apply [loads].gravity"),
    "unbalance": ("bool", None, True, "apply the eccentricities"),
    "forces": ("table", None, None, "[[simulation.forces]] node, fy, fz (N, stationary)"),
    "segment": ("float", ">0", 0.1, "s between progress reports, log flushes and limit checks"),
}

FORCE_SCHEMA = {
    "node": ("int", ">0", _REQ, "1-based node"),
    "fy": ("float", "any", 0.0, "N, stationary y"),
    "fz": ("float", "any", 0.0, "N, stationary z"),
}

SCHEMA["simulation"] = SIMULATION_SCHEMA
SCHEMA["force"] = FORCE_SCHEMA


@dataclass(frozen=True)
class RunSettings:
    """What ``rotorsim simulate`` runs: arguments of :func:`rotorsim.simulate.simulate`."""

    kinematics: Any
    duration: float
    sample_rate: float
    modes: int
    loads: Any
    solver: Any
    initial: str
    amplitude_limit: float
    nodes: tuple[int, ...] | None

    def describe(self) -> dict:
        """Plain values for logs and JSON."""
        return {
            "duration_s": self.duration,
            "sample_rate_hz": self.sample_rate,
            "modes": self.modes,
            "method": self.solver.method,
            "rtol": self.solver.rtol,
            "atol": self.solver.atol,
            "initial": self.initial,
            "amplitude_limit_m": self.amplitude_limit,
            "profile": type(self.kinematics).__name__,
        }


def run_settings(scenario: Scenario) -> RunSettings:
    """Validate the scenario's [simulation] table into :class:`RunSettings`."""
    from .profiles import SpeedTable, TorqueDrive
    from .simulate import Force, Loads, SolverSettings

    rd = _Reader(scenario.path)
    if not scenario.simulation:
        raise rd.error("simulation", "missing; this command needs a [simulation] table (see docs/scenario-format.md)")
    sim = dict(scenario.simulation)
    raw_table, raw_outputs, raw_forces = sim.pop("table", None), sim.pop("outputs", None), sim.pop("forces", None)
    f = rd.fields(sim, "simulation", "simulation")
    rpm = math.pi / 30.0
    n_nodes = scenario.rotor.n_nodes
    profile = f["profile"]
    # Bounds that keep a run finite: the samples are held in memory, and each segment is a solver call.
    if f["duration"] * f["sample_rate"] > MAX_SAMPLES:
        which = "sample_rate" if "sample_rate" in sim else "duration"
        raise rd.error(
            f"simulation.{which}",
            f"duration x sample_rate gives {f['duration'] * f['sample_rate']:.3g} samples; at most {MAX_SAMPLES:.0e} "
            "(they are held in memory)",
        )
    if f["duration"] * f["sample_rate"] < 1.0:
        raise rd.error(
            "simulation.duration",
            f"is shorter than one sample period (1/sample_rate = {1.0 / f['sample_rate']:.6g} s), got {f['duration']!r} s: "
            "the run would have a single sample",
        )
    if f["duration"] / f["segment"] > MAX_SEGMENTS:
        which = "segment" if "segment" in sim else "duration"
        raise rd.error(
            f"simulation.{which}",
            f"duration / segment gives {f['duration'] / f['segment']:.3g} segments; at most {MAX_SEGMENTS:.0e}",
        )

    def need(key):
        if f[key] is None:
            raise rd.error(f"simulation.{key}", f"missing; required by profile = {profile!r}")
        return f[key]

    if profile == "constant":
        kin = SpeedTable.constant(need("speed_rpm") * rpm)
    elif profile == "ramp":
        start, stop = need("start_rpm"), need("stop_rpm")
        acc = f["acceleration_rpm_per_s"] or abs(stop - start) / f["duration"]
        try:
            kin = SpeedTable.ramp(start * rpm, stop * rpm, max(acc, 1e-300) * rpm)
        except ValueError:  # a ramp so steep that its time underflows to 0
            key = "acceleration_rpm_per_s" if f["acceleration_rpm_per_s"] is not None else "stop_rpm"
            raise rd.error(
                f"simulation.{key}",
                f"a ramp from {start!r} to {stop!r} rpm at {acc!r} rpm/s takes no representable time; use a constant profile",
            ) from None
    elif profile == "table":
        if raw_table is None:
            raise rd.error("simulation.table", "missing; required by profile = 'table' as [[t_s, rpm], ...]")
        if not isinstance(raw_table, list) or not raw_table:
            raise rd.error("simulation.table", "must be a non-empty list of [t_s, rpm] pairs")
        pts = [rd.value("vec2", "any", p, f"simulation.table[{i + 1}]", "s, rpm") for i, p in enumerate(raw_table)]
        times = [p[0] for p in pts]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise rd.error("simulation.table", f"times must increase strictly, got {times}")
        if any(p[1] < 0 for p in pts):
            raise rd.error("simulation.table", "speeds must be >= 0 rpm")
        kin = SpeedTable(tuple(times), tuple(p[1] * rpm for p in pts))
    else:
        kin = TorqueDrive(
            drive_torque=need("drive_torque"),
            load_torque=f["load_torque"],
            load_viscous=f["load_viscous"],
            load_quadratic=f["load_quadratic"],
            initial_speed=f["initial_rpm"] * rpm,
        )
    for key in ("speed_rpm", "start_rpm", "stop_rpm", "acceleration_rpm_per_s", "drive_torque"):
        if f[key] is not None and key not in _PROFILE_KEYS[profile]:
            raise rd.error(f"simulation.{key}", f"does not apply to profile = {profile!r}")

    half = 2 * (sum(e.subdivisions for e in scenario.rotor.elements) + 1) + len(scenario.rotor.pedestals)
    if f["modes"] != "auto" and f["modes"] > half:
        raise rd.error("simulation.modes", f"must be 0 (full model) .. {half} for this mesh, got {f['modes']}")

    nodes = None
    if raw_outputs is not None:
        if not isinstance(raw_outputs, list) or not raw_outputs:
            raise rd.error("simulation.outputs", "must be a non-empty list of 1-based node numbers")
        nodes = []
        for i, k in enumerate(raw_outputs, start=1):
            key = f"simulation.outputs[{i}]"
            rd.value("int", ">0", k, key, "node")
            _check_node(rd, key, k, n_nodes)
            if k in nodes:
                raise rd.error(key, f"node {k} is listed twice")
            nodes.append(k)
        nodes = tuple(nodes)

    forces = []
    if raw_forces is not None:
        if not isinstance(raw_forces, list):
            raise rd.error("simulation.forces", "must be an array of [[simulation.forces]] tables")
        for i, table in enumerate(raw_forces, start=1):
            g = rd.fields(table, "force", f"simulation.forces[{i}]")
            _check_node(rd, f"simulation.forces[{i}].node", g["node"], n_nodes)
            forces.append(Force(g["node"], g["fy"], g["fz"]))
    gravity = scenario.gravity if f["gravity"] else (0.0, 0.0)
    loads = Loads(gravity=gravity, unbalance=f["unbalance"], forces=tuple(forces))
    solver = SolverSettings(method=f["method"], rtol=f["rtol"], atol=f["atol"], segment=f["segment"], ivp_method=f["ivp_method"])
    if not scenario.rotor.bearings or not all(b.is_isotropic for b in scenario.rotor.bearings):
        if f["modes"] not in (0, "auto") and scenario.rotor.bearings:
            raise rd.error("simulation.modes", "the reduced model needs isotropic bearings; use modes = 0")
    if f["modes"] not in (0, "auto") and not all(p.support.is_isotropic for p in scenario.rotor.pedestals):
        raise rd.error("simulation.modes", "the reduced model needs isotropic pedestals; use modes = 0")
    return RunSettings(kin, f["duration"], f["sample_rate"], f["modes"], loads, solver, f["initial"], f["amplitude_limit"], nodes)


_PROFILE_KEYS = {
    "constant": ("speed_rpm",),
    "ramp": ("start_rpm", "stop_rpm", "acceleration_rpm_per_s"),
    "table": (),
    "torque": ("drive_torque",),
}


def schema_markdown() -> str:
    """The key tables of docs/scenario-format.md, generated from :data:`SCHEMA`."""
    sections = [
        ("model", "[model]"),
        ("material", "[materials.NAME]"),
        ("element", "[[elements]]"),
        ("layer", "[[elements.layers]]"),
        ("disk", "[[disks]]"),
        ("point_mass", "[[point_masses]]"),
        ("bearing", "[[bearings]]"),
        ("spring", "[[springs]]"),
        ("damper", "[[dampers]]"),
        ("rigid_support", "[[rigid_supports]]"),
        ("pedestal", "[[pedestals]]"),
        ("loads", "[loads]"),
        ("simulation", "[simulation]"),
        ("force", "[[simulation.forces]]"),
    ]
    out = []
    for key, title in sections:
        out.append(f"### `{title}`\n\n| key | type | allowed | default | unit / meaning |\n|---|---|---|---|---|")
        for name, (kind, limit, default, unit) in SCHEMA[key].items():
            d = "required" if default is _REQ else ("—" if default is None else repr(default).replace("|", "/"))
            lim = "" if limit is None else (", ".join(map(str, limit)) if isinstance(limit, tuple) else limit)
            out.append(f"| `{name}` | {kind} | {lim} | {d} | {unit} |")
        out.append("")
    return "\n".join(out)
