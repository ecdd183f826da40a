"""Rotors saved by ROSS (``rotor.save("rotor.toml")``, or ``.json``) as rotorsim scenarios.

ROSS (ross-rotordynamics) saves a rotor as a TOML file with one table per element,
named ``"<Class>_<tag>"``, holding the element's constructor arguments.  This module reads
that file with :mod:`tomllib` (ROSS is not imported) and writes the same rotor as a
rotorsim scenario (docs/scenario-format.md); docs/ross-import.md says what maps to what.

Conventions (benchmarks/ROSS-NOTES.md):

- ROSS's shaft axis is z, its lateral axes x (horizontal) and y (vertical); rotorsim's are
  X and Y, Z.  ROSS's (x, y, z) is rotorsim's (Y, Z, X): a cyclic permutation, so both are
  right-handed and the spin (x towards y in ROSS) is the same sense (Y towards Z).  A
  bearing's force is −K q on (x, y) in ROSS and −K_s q on (y, z) here, so
  ``kxx, kxy, kyx, kyy`` are ``kyy, kyz, kzy, kzz`` (and the same for c).  ROSS's gravity
  acts along −y: rotorsim's −z.
- ROSS's nodes are 0-based (element ``n`` joins nodes n and n + 1); rotorsim's are 1-based.
- ROSS's element is the Timoshenko beam with Cowper's (or Hutchinson's) shear factor of
  the hollow section, κ(ν, id/od); rotorsim's is the same beam, given that κ explicitly.
- Lateral motion only: ROSS's axial and torsional DOFs (``kzz``, ``czz``, ``mz``) are not
  converted; they do not couple with the lateral ones in these elements.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

#: Element classes that convert; every other ``<Class>_`` table is refused.
SUPPORTED = ("ShaftElement", "DiskElement", "BearingElement", "SealElement", "PointMass")

#: Why the ROSS elements that do not convert are refused (other classes: "not supported").
REFUSED = {
    "MagneticBearingElement": "an active magnetic bearing (a controller with its own states)",
    "MotorElement": "an electric motor (electrical states and torque)",
    "CouplingElement": "a coupling between shafts (torsional and lateral stiffness of its own)",
    "GearElement": "a gear (multi-shaft rotors)",
    "GearElementTVMS": "a gear (multi-shaft rotors)",
    "BallBearingElement": "a ball bearing built from its geometry (save it as a BearingElement table)",
    "RollerBearingElement": "a roller bearing built from its geometry (save it as a BearingElement table)",
    "LabyrinthSeal": "a seal with a solver of its own (save its coefficients as a SealElement table)",
    "HoleyPlateSeal": "a seal with a solver of its own (save its coefficients as a SealElement table)",
    "HybridSeal": "a seal with a solver of its own (save its coefficients as a SealElement table)",
}

#: ROSS's coefficient names (x, y) and rotorsim's (y, z): the same matrix entry, the same sign.
COEFFICIENTS = {
    "kxx": "kyy",
    "kxy": "kyz",
    "kyx": "kzy",
    "kyy": "kzz",
    "cxx": "cyy",
    "cxy": "cyz",
    "cyx": "czy",
    "cyy": "czz",
}
_AXIAL = ("kzz", "czz")
_MASS = ("mxx", "mxy", "myx", "myy", "mzz")
_RPM = 30.0 / math.pi


class RossImportError(ValueError):
    """A ROSS file that cannot be converted; the message names the file, the element and why."""


def _error(file: str, where: str, problem: str) -> RossImportError:
    return RossImportError(f"{file}: {where}: {problem}")


def _number(file: str, where: str, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _error(file, where, f"{key} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise _error(file, where, f"{key} must be finite, got {value!r}")
    return value


def _numbers(file: str, where: str, key: str, value) -> list[float]:
    values = value if isinstance(value, list) else [value]
    return [_number(file, where, f"{key}[{i}]" if isinstance(value, list) else key, v) for i, v in enumerate(values)]


def _fmt(x: float) -> str:
    """A float as TOML, exactly (repr round-trips)."""
    return repr(float(x))


def _list(values) -> str:
    return "[" + ", ".join(_fmt(v) for v in values) + "]"


def cowper_shear_factor(poisson_ratio: float, diameter_ratio: float) -> float:
    """Cowper's shear factor of a hollow circular section, as ROSS's ShaftElement uses it.

    κ = 6 (1 + ν)(1 + m²)² / ((7 + 6ν)(1 + m²)² + (20 + 12ν) m²), m = inner/outer diameter
    (Cowper 1966); 6(1+ν)/(7+6ν) for a solid section (:func:`rotorsim.model.round_shear_factor`).
    """
    m2 = diameter_ratio**2
    r12 = (1.0 + m2) ** 2
    nu = poisson_ratio
    return 6.0 * r12 * (1.0 + nu) / (r12 * (7.0 + 6.0 * nu) + m2 * (20.0 + 12.0 * nu))


def hutchinson_shear_factor(poisson_ratio: float, diameter_ratio: float) -> float:
    """Hutchinson's (2001) shear factor of a hollow circular section, as ROSS's ShaftElement uses it."""
    m2 = diameter_ratio**2
    r12 = (1.0 + m2) ** 2
    nu = poisson_ratio
    return 6.0 * r12 * (1.0 + nu) / (r12 * (7.0 + 12.0 * nu + 4.0 * nu**2) + 4.0 * m2 * (5.0 + 6.0 * nu + 2.0 * nu**2))


def read(path: str | Path) -> dict:
    """The tables of a ROSS rotor file, checked to be one (RossImportError otherwise)."""
    file = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise RossImportError(f"{file}: cannot read: {exc.strerror or exc}") from None
    if Path(path).suffix.lower() == ".json":  # ROSS writes JSON for a .json name, the same tables
        try:
            data = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            raise RossImportError(f"{file}: not a JSON file ({exc}); expected a rotor saved by ROSS's Rotor.save") from None
        if not isinstance(data, dict):
            raise RossImportError(f"{file}: not a ROSS rotor file: expected a JSON object of element tables")
    else:
        try:
            data = tomllib.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise RossImportError(f"{file}: not a TOML file ({exc}); expected a rotor saved by ROSS's Rotor.save") from None
    elements = [k for k, v in data.items() if isinstance(v, dict) and "_" in k and k not in ("parameters",)]
    if "ross_version" not in data or not any(k.startswith("ShaftElement_") for k in elements):
        raise RossImportError(
            f"{file}: not a ROSS rotor file: expected ross_version and ShaftElement_... tables "
            '(a file written by ROSS\'s Rotor.save("rotor.toml"))'
        )
    return data


def scenario_text(path: str | Path, *, check: bool = True) -> str:
    """The rotorsim scenario (TOML text) of a rotor saved by ROSS.

    Parameters
    ----------
    path : str or Path
        A ``.toml`` file written by ROSS's ``Rotor.save``.
    check : bool
        Load the result with :func:`rotorsim.scenario.loads` before returning it, so that a
        file that converts but is not a valid scenario is refused here.

    Raises
    ------
    RossImportError
        The file is not a ROSS rotor, or holds something rotorsim does not model (named).
    """
    data = read(path)
    text = convert(data, str(path))
    if check:
        from .scenario import ScenarioError, loads

        try:
            loads(text, file=f"{path} (converted)")
        except ScenarioError as exc:
            raise RossImportError(f"{path}: the converted scenario is not valid: {exc}") from None
    return text


def convert(data: dict, file: str = "<ross>") -> str:
    """The scenario text of a parsed ROSS rotor file (``data`` as :func:`read` returns it)."""
    _check_parameters(data.get("parameters", {}), file)
    shafts, disks, bearings, masses = [], [], [], []
    for key, table in data.items():
        if key in ("ross_version", "parameters") or key.startswith("_"):
            continue
        if not isinstance(table, dict):
            raise _error(file, key, "unexpected top-level value; a ROSS rotor file has only element tables")
        cls = key.split("_")[0]
        where = f"element {key!r} ({cls})"
        if cls not in SUPPORTED:
            reason = REFUSED.get(cls, "not an element rotorsim models")
            raise _error(file, where, f"cannot be converted: {reason}; rotorsim converts {', '.join(SUPPORTED)}")
        {"ShaftElement": shafts, "DiskElement": disks, "PointMass": masses}.get(cls, bearings).append((key, where, table))

    elements, materials, model = _shafts(shafts, file)
    n_nodes = len(elements) + 1  # ROSS nodes 0 .. n_nodes - 1
    out = [
        f"# Converted from {Path(file).name} by rotorsim import-ross (ROSS {data['ross_version']}).",
        "# ROSS's x, y, z (lateral horizontal, lateral vertical, axial) are rotorsim's y, z, x;",
        "# ROSS's node n is rotorsim's node n + 1; lateral motion only (axial and torsional DOFs dropped).",
        f'title = "{_escape(Path(file).stem)}"',
        f'description = "ROSS {_escape(str(data["ross_version"]))} rotor {_escape(Path(file).name)}, converted"',
        "",
        "[model]",
        f"shear = {str(model['shear']).lower()}",
        f"rotary_inertia = {str(model['rotary_inertia']).lower()}",
        "",
        "[loads]",
        "gravity = [0.0, -9.80665]  # ROSS's weight acts along -y, rotorsim's z",
        "",
    ]
    for name, m in materials.items():
        out += [f"[materials.{name}]", *(f"{k} = {_fmt(v)}" for k, v in m.items()), ""]
    for e, layers in elements:
        out += ["[[elements]]", *(f"{k} = {v}" for k, v in e.items()), ""]
        for layer in layers:  # ROSS elements sharing this element's nodes: in parallel
            out += ["[[elements.layers]]", *(f"{k} = {v}" for k, v in layer.items()), ""]
    for node, mass, Ip, Id, key in _disks(disks, masses, n_nodes, file):
        out += ["[[disks]]", f"# {key}", f"node = {node + 1}", f"mass = {_fmt(mass)}"]
        if Ip or Id:
            out += [f"Ix = {_fmt(Ip)}", f"Iy = {_fmt(Id)}", f"Iz = {_fmt(Id)}"]
        out.append("")
    for b in _bearings(bearings, n_nodes, file):
        out += ["[[bearings]]", *b, ""]
    return "\n".join(out)


def _escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"')


def _check_parameters(parameters, file: str) -> None:
    if not isinstance(parameters, dict):
        raise _error(file, "parameters", "must be a table")
    for key, value in parameters.items():
        if key in ("alpha", "beta", "default_damping_ratio"):
            if value not in (0, 0.0, None):
                raise _error(
                    file,
                    f"parameters.{key}",
                    f"global proportional (Rayleigh) damping {key} = {value!r} cannot be converted: rotorsim's damping "
                    "is in the bearings and the shaft material (internal_viscous, loss_factor), not alpha M + beta K",
                )
        elif key == "modal_damping_ratio":
            if value not in (None, [], 0, 0.0):
                raise _error(file, "parameters.modal_damping_ratio", "modal damping cannot be converted (no rotorsim equivalent)")
        elif key != "tag":
            raise _error(file, f"parameters.{key}", f"unknown rotor parameter {value!r}; it cannot be converted")


def _shafts(shafts, file: str):
    if not shafts:
        raise _error(file, "ShaftElement", "no shaft elements")
    rows = []
    for key, where, t in shafts:
        for k in ("L", "idl", "odl", "n", "material"):
            if k not in t:
                raise _error(file, where, f"missing {k}")
        n = t["n"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise _error(file, where, f"n must be a node number >= 0, got {n!r}")
        L = _number(file, where, "L", t["L"])
        idl, odl = _number(file, where, "idl", t["idl"]), _number(file, where, "odl", t["odl"])
        idr = _number(file, where, "idr", t.get("idr", idl))
        odr = _number(file, where, "odr", t.get("odr", odl))
        if (idl, odl) != (idr, odr):
            raise _error(
                file, where, f"a tapered element (idl, odl = {idl}, {odl} m; idr, odr = {idr}, {odr} m) cannot be converted: "
                "rotorsim's elements are uniform; mesh the taper with uniform elements in ROSS",
            )  # fmt: skip
        for k in ("axial_force", "torque", "alpha", "beta"):
            if _number(file, where, k, t.get(k, 0.0)) != 0.0:
                raise _error(
                    file, where, f"{k} = {t[k]!r} cannot be converted (rotorsim has no "
                    + ("geometric stiffness of axial loads" if k in ("axial_force", "torque") else "element proportional damping")
                    + ")",
                )  # fmt: skip
        mat = t["material"]
        if not isinstance(mat, dict) or any(k not in mat for k in ("rho", "E", "G_s")):
            raise _error(file, where, "material must be a table with rho, E and G_s")
        rho, E, G = (_number(file, f"{where}.material", k, mat[k]) for k in ("rho", "E", "G_s"))
        flags = {k: t.get(k, True) for k in ("shear_effects", "rotary_inertia", "gyroscopic")}
        if any(not isinstance(v, bool) for v in flags.values()):
            raise _error(file, where, f"shear_effects, rotary_inertia and gyroscopic must be true or false, got {flags}")
        if flags["rotary_inertia"] != flags["gyroscopic"]:
            raise _error(
                file, where, f"rotary_inertia = {str(flags['rotary_inertia']).lower()} with gyroscopic = "
                f"{str(flags['gyroscopic']).lower()} cannot be converted: rotorsim's section keeps or drops both together",
            )  # fmt: skip
        method = t.get("shear_method_calc", "cowper")
        if method not in ("cowper", "hutchinson"):
            raise _error(file, where, f"shear_method_calc must be cowper or hutchinson, got {method!r}")
        if not (odl > 0 and 0 <= idl < odl and L > 0 and rho > 0 and E > 0 and G > 0):
            raise _error(file, where, f"needs L > 0, 0 <= idl < odl, rho, E, G_s > 0; got L={L}, idl={idl}, odl={odl}")
        rows.append((n, key, where, L, idl, odl, (str(mat.get("name", "material")), rho, E, G), flags, method))
    rows.sort(key=lambda r: r[0])  # stable: parallel elements keep their order in the file
    groups: dict[int, list] = {}
    for r in rows:
        groups.setdefault(r[0], []).append(r)
    for i, n in enumerate(sorted(groups)):
        if n != i:
            raise _error(
                file, groups[n][0][2], f"shaft elements must join nodes 0, 1, 2 ... in a chain; expected n = {i}, got {n}"
            )
        lengths = {r[3] for r in groups[n]}
        if len(lengths) > 1:
            raise _error(
                file, groups[n][1][2], f"shares n = {n} with {groups[n][0][1]!r} but has another length ({sorted(lengths)} m): "
                "elements in parallel must join the same two nodes",
            )  # fmt: skip
    for flag, name in (("shear_effects", "shear"), ("rotary_inertia", "rotary_inertia")):
        values = {r[7][flag] for r in rows}
        if len(values) > 1:
            first = next(r for r in rows if r[7][flag] != rows[0][7][flag])
            raise _error(file, first[2], f"{flag} differs between elements; rotorsim's [model].{name} applies to the whole shaft")
    model = {"shear": rows[0][7]["shear_effects"], "rotary_inertia": rows[0][7]["rotary_inertia"]}

    materials: dict[str, dict[str, float]] = {}
    names: dict[tuple, str] = {}

    def section(row) -> dict[str, str]:
        n, key, where, L, idl, odl, (mname, rho, E, G), flags, method = row
        ident = (rho, E, G)
        if ident not in names:
            base = re.sub(r"[^A-Za-z0-9_-]", "_", mname) or "material"
            name, k = base, 2
            while name in materials:
                name, k = f"{base}_{k}", k + 1
            names[ident] = name
            entry = {"young_modulus": E, "density": rho, "shear_modulus": G}
            nu = E / (2.0 * G) - 1.0  # ROSS's Poisson ratio
            if -1.0 < nu < 0.5:
                entry["poisson_ratio"] = nu
            materials[name] = entry
        nu = E / (2.0 * G) - 1.0
        kappa = (hutchinson_shear_factor if method == "hutchinson" else cowper_shear_factor)(nu, idl / odl)
        e = {"material": f'"{names[ident]}"', "radius": _fmt(odl / 2.0)}
        if idl > 0:
            e["inner_radius"] = _fmt(idl / 2.0)
        e["shear_factor"] = _fmt(kappa) + f"  # {method.capitalize()}, as ROSS; {key}"
        return e

    elements = []
    for n in sorted(groups):
        first, *parallel = groups[n]
        elements.append(({"length": _fmt(first[3]), **section(first)}, [section(r) for r in parallel]))
    return elements, materials, model


def _node(file: str, where: str, t: dict, n_nodes: int, what: str) -> int:
    n = t.get("n")
    if isinstance(n, float) and n.is_integer():
        n = int(n)
    if isinstance(n, bool) or not isinstance(n, int):
        raise _error(file, where, f"n must be a node number, got {n!r}")
    if not 0 <= n < n_nodes:
        raise _error(
            file, where, f"node n = {n} is not on the shaft (nodes 0 .. {n_nodes - 1}): {what}"
        )  # fmt: skip
    return n


def _disks(disks, masses, n_nodes: int, file: str):
    out = []
    for key, where, t in disks:
        n = _node(file, where, t, n_nodes, "rotorsim's disks sit on shaft nodes")
        m = _number(file, where, "m", t.get("m"))
        Id, Ip = _number(file, where, "Id", t.get("Id", 0.0)), _number(file, where, "Ip", t.get("Ip", 0.0))
        if m <= 0 or Id < 0 or Ip < 0:
            raise _error(file, where, f"needs m > 0, Id, Ip >= 0; got m={m}, Id={Id}, Ip={Ip}")
        out.append((n, m, Ip, Id, key))
    for key, where, t in masses:
        n = _node(
            file, where, t, n_nodes, "a point mass off the shaft is a support (pedestal) mass, linked by a bearing's "
            "n_link, which rotorsim does not model yet",
        )  # fmt: skip
        m = t.get("m")
        mx = _number(file, where, "mx", t.get("mx", m))
        my = _number(file, where, "my", t.get("my", m))
        if mx != my:
            raise _error(file, where, f"mx = {mx} differs from my = {my} kg: rotorsim's point masses are the same in y and z")
        if mx <= 0:
            raise _error(file, where, f"mass must be > 0, got {mx}")
        out.append((n, mx, 0.0, 0.0, f"{key}: point mass (a disk without inertia)"))
    return out


def _bearings(bearings, n_nodes: int, file: str):
    by_node: dict[int, tuple] = {}
    for key, where, t in bearings:
        if t.get("n_link") is not None:
            raise _error(
                file,
                where,
                f"n_link = {t['n_link']!r}: a bearing on a support with its own DOFs (pedestal) cannot be converted yet",
            )
        n = _node(file, where, t, n_nodes, "a bearing must be on the shaft")
        if t.get("frequency") is not None:
            raise _error(
                file, where, "coefficients tabulated against the whirl frequency cannot be converted: rotorsim's tables are "
                "against the spin speed",
            )  # fmt: skip
        speed = t.get("speed")
        speeds = None if speed is None else _numbers(file, where, "speed", speed)
        if speeds is not None and len(speeds) <= 1:
            speeds = None  # one point: a constant
        values = {}
        for name in (*COEFFICIENTS, *_AXIAL, *_MASS):
            raw = t.get(name, 0.0)
            v = _numbers(file, where, name, raw)
            if speeds is None:
                if len(v) != 1:
                    raise _error(file, where, f"{name} has {len(v)} values but the bearing has no speed table")
            elif len(v) == 1:
                v = v * len(speeds)
            elif len(v) != len(speeds):
                raise _error(file, where, f"{name} has {len(v)} values for {len(speeds)} speeds")
            values[name] = v
        for name in _MASS:
            if any(values[name]):
                raise _error(file, where, f"{name} = {t[name]!r}: bearing mass coefficients cannot be converted (rotorsim's "
                             "bearings have stiffness and damping only)")  # fmt: skip
        for name in ("kxx", "kyy", "cxx", "cyy"):
            if min(values[name]) < 0:
                raise _error(file, where, f"{name} = {t[name]!r}: rotorsim needs direct coefficients >= 0")
        interpolation = t.get("interpolation", "pchip")
        if interpolation not in ("pchip", "linear"):
            raise _error(file, where, f"interpolation must be pchip or linear, got {interpolation!r}")
        if speeds is not None and any(b <= a for a, b in zip(speeds, speeds[1:])):
            raise _error(file, where, f"speed must increase strictly, got {speeds}")
        entry = (key, speeds, values, interpolation)
        if n in by_node:
            entry = _combine(by_node[n], entry, file, where)
        by_node[n] = entry
    out = []
    for n in sorted(by_node):
        key, speeds, values, interpolation = by_node[n]
        lines = [f"# {key}", f"node = {n + 1}"]
        if speeds is not None:
            lines += [
                f"speeds_rpm = {_list(s * _RPM for s in speeds)}",
                f'interpolation = "{interpolation}"',
                'extrapolation = "linear"  # as ROSS (along the end slopes)',
            ]
        for ross_name, name in COEFFICIENTS.items():
            v = values[ross_name]
            lines.append(f"{name} = {_fmt(v[0]) if speeds is None else _list(v)}")
        out.append(lines)
    return out


def _combine(a, b, file: str, where: str):
    """Two bearings (or seals) at one node as one: exact for constants and for same-axis linear tables."""
    (ka, sa, va, ia), (kb, sb, vb, ib) = a, b
    if sa is not None and sb is not None and (sa != sb or ia != "linear" or ib != "linear"):
        raise _error(
            file, where, f"shares its node with {ka!r}; rotorsim combines two tables at a node only if both are "
            "linear on the same speeds (the PCHIP of a sum is not the sum of the PCHIPs)",
        )  # fmt: skip
    speeds = sa if sa is not None else sb
    interpolation = ia if sa is not None else ib
    n = 1 if speeds is None else len(speeds)

    def full(v):
        return v if len(v) == n else v * n

    values = {k: [x + y for x, y in zip(full(va[k]), full(vb[k]))] for k in va}
    return (f"{ka} + {kb}", speeds, values, interpolation)
