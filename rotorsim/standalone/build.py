"""Write a standalone FMI 2.0 co-simulation FMU: generated C data, the engine's sources, binaries.

``build_standalone_fmu`` reads the scenario and its ``[fmu]`` table (:mod:`rotorsim.fmubuild`),
takes the model data from :func:`rotorsim.standalone.model.model_data`, writes
``sources/rs_model_data.c`` (the matrices as exact hexadecimal floats, the variable table of
:func:`rotorsim.fmuspec.variables`) beside the engine's C sources (package data in
``rotorsim/standalone/c``), compiles the platform binary with the machine's C compiler, and
zips it with the modelDescription (sources listed in ``SourceFiles``, so an importer can
rebuild the binary).  Optional cross targets use ``python -m ziglang cc`` when the
``ziglang`` package is installed.  Details: docs/standalone-fmu.md.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, indent, tostring

from ..safeio import atomic_output, check_output
from .model import ModelData, model_data

C_DIR = Path(__file__).resolve().parent / "c"
SOURCES = ("rs_engine.c", "rs_linalg.c", "rs_fmu.c", "rs_model_data.c")
HEADERS = ("rs_engine.h", "rs_linalg.h", "rs_fmi2.h", "rs_model.h")
MODEL_IDENTIFIER = "RotorsimStandalone"
CFLAGS = ("-std=c99", "-O3", "-fPIC", "-shared", "-fvisibility=hidden")
#: Cross targets: name -> (zig target, FMI 2 platform folder, library suffix).
CROSS_TARGETS = {
    "windows": ("x86_64-windows-gnu", "win64", ".dll"),
    "macos": ("x86_64-macos", "darwin64", ".dylib"),
    "linux-aarch64": ("aarch64-linux-gnu", "aarch64-linux", ".so"),
}

ROLES = {
    "scenario": "RS_SCENARIO",
    "modes": "RS_MODES",
    "gravity": "RS_GRAVITY",
    "unbalance_scale": "RS_UNBALANCE_SCALE",
    "initial": "RS_INITIAL",
    "initial_speed": "RS_INITIAL_SPEED",
    "load_torque": "RS_LOAD_TORQUE",
    "load_viscous": "RS_LOAD_VISCOUS",
    "load_quadratic": "RS_LOAD_QUADRATIC",
    "drive_torque": "RS_DRIVE_TORQUE",
    "speed": "RS_SPEED",
    "acceleration": "RS_ACCELERATION",
    "spin_speed": "RS_SPIN_SPEED",
    "spin_angle": "RS_SPIN_ANGLE",
    "spin_acceleration": "RS_SPIN_ACCELERATION",
}
NODE_ROLES = {  # suffix -> (role, list in spec)
    "force_y": ("RS_FORCE_Y", "force_nodes"),
    "force_z": ("RS_FORCE_Z", "force_nodes"),
    "y": ("RS_SENSOR_Y", "sensor_nodes"),
    "z": ("RS_SENSOR_Z", "sensor_nodes"),
    "bearing_fy": ("RS_BEARING_FY", "bearing_nodes"),
    "bearing_fz": ("RS_BEARING_FZ", "bearing_nodes"),
}


class BuildError(OSError):
    """The FMU cannot be built here (no compiler, a failed compile); the message says what to do."""


def _platform_folder() -> str:
    system, machine = platform.system(), platform.machine().lower()
    bits64 = sys.maxsize > 2**32
    if system == "Linux":
        return "linux64" if machine in ("x86_64", "amd64") else f"{machine}-linux"
    if system == "Darwin":
        return "darwin64"
    if system == "Windows":
        return "win64" if bits64 else "win32"
    return f"{machine}-{system.lower()}"


def find_compiler() -> list[str]:
    """The C compiler command: $CC, else cc, gcc or clang on PATH; BuildError naming what was looked for."""
    cc = os.environ.get("CC")
    if cc:
        exe = shutil.which(cc.split()[0])
        if exe is None:
            raise BuildError(f"CC={cc!r} is not on PATH; unset it or point it at a C compiler")
        return cc.split()
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    raise BuildError(
        "no C compiler found: looked for $CC, cc, gcc and clang on PATH. Install one (Debian/Ubuntu: "
        "apt-get install gcc; macOS: xcode-select --install), or pip install ziglang and pass --target."
    )


def _c_double(x: float) -> str:
    return float(x).hex() if x else "0.0"


def _array(name: str, values, kind: str = "double") -> str:
    flat = list(values)
    if kind == "double":
        body = ",".join(_c_double(v) for v in flat) or "0.0"
    else:
        body = ",".join(str(int(v)) for v in flat) or "0"
    return f"static const {kind} {name}[{max(len(flat), 1)}] = {{{body}}};\n"


def _c_string(s: str) -> str:
    out = ['"']
    for ch in s.encode("utf-8"):
        c = chr(ch)
        out.append(c if 32 <= ch < 127 and c not in '"\\?' else f"\\{ch:03o}")
    out.append('"')
    return "".join(out)


def variable_table(spec: dict) -> list[tuple]:
    """(FmuVariable, role, index) per value reference; ValueError for a name the engine does not know."""
    from ..fmuspec import variables

    rows = []
    for v in variables(spec):
        if v.name in ROLES:
            rows.append((v, ROLES[v.name], 0))
            continue
        node, _, suffix = v.name.partition(".")
        if node.startswith("node") and suffix in NODE_ROLES:
            role, key = NODE_ROLES[suffix]
            k = int(node[4:])
            rows.append((v, role, list(spec[key]).index(k)))
            continue
        raise ValueError(f"the standalone engine has no meaning for FMU variable {v.name!r} (rotorsim.fmuspec changed?)")
    return rows


def generate_model_source(data: ModelData, spec: dict, guid: str) -> str:
    """rs_model_data.c: the model's arrays and variable table."""
    types = {"Real": "RS_REAL", "Integer": "RS_INTEGER", "Boolean": "RS_BOOLEAN", "String": "RS_STRING"}
    causalities = {"parameter": "RS_PARAMETER", "input": "RS_INPUT", "output": "RS_OUTPUT"}
    out = [
        "/* Generated by rotorsim (rotorsim.standalone.build) for one scenario: do not edit. */\n",
        '#include "rs_model.h"\n\n',
    ]
    for name in ("M", "C", "G", "K", "D", "N", "H"):
        out.append(_array(name, getattr(data, name).ravel()))
    for name, key in (("U", "U"), ("V", "V"), ("LY", "L_Y"), ("LZ", "L_Z")):
        out.append(_array(name, getattr(data, key)))
    out.append(_array("FORCE_DOFS", data.force_dofs.ravel(), "int"))
    out.append(_array("SENSOR_DOFS", data.sensor_dofs.ravel(), "int"))
    out.append(_array("BEARING_DOFS", data.bearing_dofs.ravel(), "int"))
    out.append(_array("BEARING_K", data.bearing_K.ravel()))
    out.append(_array("BEARING_C", data.bearing_C.ravel()))
    rows = variable_table(spec)
    out.append(f"static const rs_variable VARIABLES[{len(rows)}] = {{\n")
    for v, role, index in rows:
        real = float(v.start) if v.type == "Real" else 0.0
        integer = int(v.start) if v.type in ("Integer", "Boolean") else 0
        string = _c_string(str(v.start)) if v.type == "String" else '""'
        out.append(
            f"    {{{_c_string(v.name)}, {types[v.type]}, {causalities[v.causality]}, {role}, {index}, "
            f"{_c_double(real)}, {integer}, {string}}},\n"
        )
    out.append("};\n\n")
    out.append(
        "const rs_model RS_MODEL = {\n"
        f"    {_c_string(guid)}, {_c_string(data.title)},\n"
        f"    {data.ndof}, {data.ndof // 2},\n"
        "    M, C, G, K, D, N, H, U, V, LY, LZ,\n"
        f"    {len(data.force_dofs)}, FORCE_DOFS, {len(data.sensor_dofs)}, SENSOR_DOFS,\n"
        f"    {len(data.bearing_dofs)}, BEARING_DOFS, BEARING_K, BEARING_C,\n"
        f"    {_c_double(data.polar_inertia)}, {_c_double(data.gravity[0])}, {_c_double(data.gravity[1])},\n"
        f"    {1 if data.drive == 'torque' else 0},\n"
        f"    {_c_double(data.refresh)}, {_c_double(data.refresh_floor)}, {_c_double(data.refresh_interval)},\n"
        f"    {_c_double(data.max_substep_reduced)}, {_c_double(data.max_substep_full)},\n"
        f"    {len(rows)}, VARIABLES\n}};\n"
    )
    return "".join(out)


def model_description(spec: dict, guid: str, title: str) -> bytes:
    """modelDescription.xml: the variables of rotorsim.fmuspec, units, default experiment, sources."""
    from .. import __version__
    from ..fmuspec import UNITS, variables

    root = Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": "RotorsimRotor",
            "guid": guid,
            "description": f"Asymmetric rotor-bearing system (Jei & Lee finite elements), standalone C: {title}",
            "author": "rotorsim",
            "generationTool": f"rotorsim {__version__} (standalone C)",
            "generationDateAndTime": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    cs = SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": MODEL_IDENTIFIER,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true",
            "canInterpolateInputs": "false",
            "maxOutputDerivativeOrder": "0",
            "canRunAsynchronuously": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "true",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
            "providesDirectionalDerivative": "false",
        },
    )
    files = SubElement(cs, "SourceFiles")
    for name in SOURCES:
        SubElement(files, "File", {"name": name})
    units = SubElement(root, "UnitDefinitions")
    for name, (exps, displays) in UNITS.items():
        u = SubElement(units, "Unit", {"name": name})
        SubElement(u, "BaseUnit", {k: str(e) for k, e in zip(("kg", "m", "s", "rad"), exps) if e})
        for dname, factor in displays:
            SubElement(u, "DisplayUnit", {"name": dname, "factor": repr(factor)})
    cats = SubElement(root, "LogCategories")
    for name, text in (
        ("logStatusError", "Refused calls and failed steps (always logged)"),
        ("logStatusWarning", "Warnings"),
        ("logAll", "All messages"),
    ):
        SubElement(cats, "Category", {"name": name, "description": text})
    SubElement(
        root,
        "DefaultExperiment",
        {"startTime": "0.0", "stopTime": repr(float(spec["stop_time"])), "stepSize": repr(float(spec["step"]))},
    )
    mv = SubElement(root, "ModelVariables")
    outputs = []
    for vr, v in enumerate(variables(spec)):
        sv = SubElement(
            mv,
            "ScalarVariable",
            {
                "name": v.name,
                "valueReference": str(vr),
                "description": v.description,
                "causality": v.causality,
                "variability": v.variability,
            },
        )
        attrib = {}
        if v.causality != "output":
            if v.type == "Real":
                attrib["start"] = repr(float(v.start))
            elif v.type == "Boolean":
                attrib["start"] = "true" if v.start else "false"
            else:
                attrib["start"] = str(v.start)
        if v.type == "Real" and v.unit:
            attrib["unit"] = v.unit
            if v.display_unit:
                attrib["displayUnit"] = v.display_unit
        SubElement(sv, v.type, attrib)
        if v.causality == "output":
            outputs.append(vr + 1)
    ms = SubElement(root, "ModelStructure")
    o = SubElement(ms, "Outputs")
    for i in outputs:
        SubElement(o, "Unknown", {"index": str(i)})
    iu = SubElement(ms, "InitialUnknowns")
    for i in outputs:
        SubElement(iu, "Unknown", {"index": str(i)})
    indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


def compile_binary(sources: Path, out: Path, command: list[str], extra: tuple[str, ...] = ()) -> None:
    """Compile the FMU's sources into the shared library ``out``; BuildError with the compiler's output."""
    out.parent.mkdir(parents=True, exist_ok=True)
    args = [*command, *CFLAGS, *extra, f"-I{sources}", "-o", str(out), *(str(sources / s) for s in SOURCES)]
    if not any(a.endswith("windows-gnu") for a in extra):
        args.append("-lm")
    try:
        run = subprocess.run(args, capture_output=True, text=True, timeout=1800)
    except OSError as exc:
        raise BuildError(f"cannot run the C compiler {command[0]!r}: {exc}") from exc
    except subprocess.TimeoutExpired as exc:
        raise BuildError(f"the C compiler {' '.join(command)} did not finish within {exc.timeout:.0f} s") from exc
    if run.returncode != 0:
        raise BuildError(f"compiling the FMU failed ({' '.join(command)}):\n{run.stderr[-4000:]}")


def zig_command() -> list[str] | None:
    """``python -m ziglang cc`` if the ziglang package is installed (the optional cross compiler)."""
    import importlib.util

    return [sys.executable, "-m", "ziglang", "cc"] if importlib.util.find_spec("ziglang") else None


def build_standalone_fmu(
    scenario_path: str | Path,
    output: str | Path = "Rotor.fmu",
    *,
    modes: int | None = None,
    drive: str | None = None,
    targets: tuple[str, ...] = (),
    compile_host: bool = True,
    defines: dict[str, str] | None = None,
) -> Path:
    """Build the standalone FMU of ``scenario_path`` at ``output``; returns its path.

    Parameters
    ----------
    modes : int, optional
        Start value of ``modes`` (modes per plane, 0 = full model); default the scenario's [fmu].
    drive : {"kinematic", "torque"}, optional
        The drive compiled in; default the scenario's [fmu].
    targets : tuple of str
        Extra platforms cross-compiled with ziglang (keys of :data:`CROSS_TARGETS`).
    compile_host : bool
        Compile the binary of this machine (False: sources only, for an importer to compile).
    defines : dict, optional
        Preprocessor definitions for the engine's tuning constants (RS_GRID_PHASE, RS_INTERP_POINTS:
        see rs_engine.c); for studies of the scheme, not for use.
    """
    from ..fmubuild import fmu_settings, interface
    from ..scenario import load

    scenario = load(scenario_path)
    if drive is not None and "drive" in inspect.signature(fmu_settings).parameters:
        settings = fmu_settings(scenario, drive=drive)  # the drive decides the start values there
    else:
        settings = fmu_settings(scenario)
    half = 2 * (sum(e.subdivisions for e in scenario.rotor.elements) + 1)
    if modes is not None:
        if not 0 <= modes <= half:
            raise ValueError(f"--modes must be 0 (full model) .. {half} for this mesh, got {modes}")
        settings = dataclasses.replace(settings, modes=modes)
    if drive is not None:
        if drive not in ("kinematic", "torque"):
            raise ValueError(f"--drive must be kinematic or torque, got {drive!r}")
        settings = dataclasses.replace(settings, drive=drive)
    for t in targets:
        if t not in CROSS_TARGETS:
            raise ValueError(f"unknown target {t!r}; choose from {', '.join(CROSS_TARGETS)}")
    spec = interface(scenario, settings)
    data = model_data(scenario, spec)
    digest = hashlib.sha256(repr((scenario.text, sorted(spec.items()))).encode() + data.K.tobytes() + data.M.tobytes())
    guid = "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"
    output = Path(output)
    if output.suffix != ".fmu":
        raise ValueError(f"the output must end in .fmu, got {output}")
    check_output(output)  # an existing output without --force is refused before the compiler runs
    cross = None
    if targets:
        cross = zig_command()
        if cross is None:
            raise BuildError(
                f"cross-compiling for {', '.join(targets)} needs the ziglang package (pip install ziglang, or "
                "pip install 'rotorsim[cross]'); it is not installed here"
            )
    host = find_compiler() if compile_host else None
    with tempfile.TemporaryDirectory(prefix="rotorsim_sa_") as tmp:
        stage = Path(tmp)
        src = stage / "sources"
        src.mkdir()
        for name in SOURCES[:-1] + HEADERS:
            shutil.copy2(C_DIR / name, src / name)
        (src / "rs_model_data.c").write_text(generate_model_source(data, spec, guid), encoding="utf-8")
        (stage / "modelDescription.xml").write_bytes(model_description(spec, guid, data.title))
        doc = stage / "documentation"
        doc.mkdir()
        (doc / "index.html").write_text(_documentation(scenario, spec, data), encoding="utf-8")
        if host is not None:
            suffix = {"Windows": ".dll", "Darwin": ".dylib"}.get(platform.system(), ".so")
            extra = tuple(f"-D{k}={v}" for k, v in (defines or {}).items())
            compile_binary(src, stage / "binaries" / _platform_folder() / (MODEL_IDENTIFIER + suffix), host, extra)
        for t in targets:
            target, folder, suffix = CROSS_TARGETS[t]
            compile_binary(src, stage / "binaries" / folder / (MODEL_IDENTIFIER + suffix), cross, ("-target", target))
        output.parent.mkdir(parents=True, exist_ok=True)
        # Complete or not at all, under an exclusive lock, never onto an input, --force honoured.
        with atomic_output(output) as out, zipfile.ZipFile(out.temporary, "w", zipfile.ZIP_DEFLATED) as z:
            for path in sorted(stage.rglob("*")):
                if path.is_file():
                    z.write(path, path.relative_to(stage).as_posix())
    return output


def _documentation(scenario, spec: dict, data: ModelData) -> str:
    import html

    return (
        "<html><body><h1>rotorsim standalone rotor FMU</h1>"
        f"<p>{html.escape(scenario.title)} ({data.ndof} DOFs), drive: {html.escape(spec['drive'])}, "
        f"modes per plane: {spec['modes']} (0 = full model). The rotor is compiled in: no Python is needed. "
        "See rotorsim's docs/standalone-fmu.md.</p></body></html>\n"
    )
