"""rotorsim's FMI 2.0 co-simulation backend: its binary, and FMUs written around a pythonfmu model.

The backend is ``fmi2_backend.c`` (the FMU's binary, C99) and ``fmi2_loader.py`` (its
Python half); why it replaces pythonfmu's binary is in docs/fmu.md.  The package ships
``binaries/linux64/rotorsim_fmi2.so``, compiled from that source by::

    python -m rotorsim.fmu.backend            # rebuild the shipped binary (needs cc)
    python -m rotorsim.fmu.backend --check    # is the shipped binary built from the shipped source?

which runs ``cc`` with :data:`CFLAGS` in this folder.  The source's SHA-256 is compiled
into the binary, so :func:`binary` can refuse a binary that does not match its source.
:func:`write_fmu` packages a model (an ``Fmi2Slave`` subclass in one file) with the
backend into an FMI 2.0 co-simulation FMU; pythonfmu provides the base class and the
modelDescription, not the binary.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import os
import re
import shlex
import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree.ElementTree import tostring

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "fmi2_backend.c"
LOADER = HERE / "fmi2_loader.py"
PREBUILT = HERE / "binaries" / "linux64" / "rotorsim_fmi2.so"
BUILD_FILE = "fmi2_build.json"
CONFIG_FILE = "fmi2_backend.cfg"
MARKER = b"rotorsim-fmi2-backend source-sha256="
#: Compiler flags of the shipped binary (C99, position independent, only the FMI
#: functions exported, every warning an error, no symbol table).
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-s")
#: The capability flags of every FMU (modelDescription CoSimulation attributes).
CAPABILITIES = {
    "needsExecutionTool": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "false",
}


class BackendError(OSError):
    """The backend binary cannot be built or does not match its source (an OSError: the CLI reports it in one line)."""


def source_sha256() -> str:
    return hashlib.sha256(SOURCE.read_bytes()).hexdigest()


def embedded_sha256(binary: Path) -> str | None:
    """The source hash compiled into ``binary`` (None if it has none)."""
    m = re.search(re.escape(MARKER) + rb"([0-9a-f]{64})", Path(binary).read_bytes())
    return m.group(1).decode() if m else None


def compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def compile_backend(output: Path, cc: str | None = None, extra: tuple[str, ...] = ()) -> Path:
    """Compile :data:`SOURCE` into the shared library ``output`` with ``cc`` (default $CC, cc, gcc)."""
    cc = cc or compiler()
    if not cc:
        raise BackendError("no C compiler found (set CC, or install cc/gcc) to compile the FMU backend")
    output = Path(output).resolve()
    output.parent.mkdir(parents=True, exist_ok=True)
    cmd = [*shlex.split(cc), *CFLAGS, *extra, f'-DROTORSIM_FMI2_SOURCE_SHA256="{source_sha256()}"']
    cmd += ["-o", str(output), SOURCE.name, "-lpthread"]
    try:
        run = subprocess.run(cmd, cwd=HERE, capture_output=True, text=True)
    except OSError as exc:
        raise BackendError(f"cannot run the C compiler {cc!r} to compile the FMU backend: {exc.strerror or exc}") from None
    if run.returncode != 0:
        raise BackendError(f"compiling the FMU backend failed ({' '.join(cmd)}):\n{run.stderr.strip()}")
    return output


def binary(compile: bool = False, directory: Path | None = None) -> tuple[Path, str]:
    """The Linux x86_64 backend binary for an FMU, and how it was obtained.

    ``compile=False``: the shipped binary, refused if it was not built from the shipped
    source.  ``compile=True``: compiled now with the machine's C compiler into
    ``directory``.
    """
    if compile:
        return compile_backend(Path(directory or tempfile.mkdtemp()) / "rotorsim_fmi2.so"), "compiled at FMU build time"
    if not PREBUILT.is_file():
        raise BackendError(f"the backend binary {PREBUILT} is missing; build it: python -m rotorsim.fmu.backend")
    if embedded_sha256(PREBUILT) != source_sha256():
        raise BackendError(
            f"the backend binary {PREBUILT} was not built from {SOURCE.name} as shipped; "
            "rebuild it (python -m rotorsim.fmu.backend) or build the FMU with --compile-backend"
        )
    return PREBUILT, "shipped with rotorsim"


# -- what the FMU records about the Python that built it ----------------------------------------
def libpython() -> str:
    """The shared libpython of this Python ("" if it has none: then C hosts must name one)."""
    v = sysconfig.get_config_var
    name = v("INSTSONAME") or v("LDLIBRARY") or ""
    if not name.endswith((".so", ".so.1.0")) and ".so." not in name:
        return ""
    for folder in (v("LIBDIR"), os.path.join(v("LIBDIR") or "", v("MULTIARCH") or ""), v("LIBPL")):
        if folder and os.path.isfile(os.path.join(folder, name)):
            return os.path.join(folder, name)
    return ""


def install_spec(distribution: str) -> str:
    """How pip installs ``distribution`` as it is installed here (editable source, wheel, or by version)."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import distribution as dist

    try:
        d = dist(distribution)
    except PackageNotFoundError:
        return distribution
    try:
        url = json.loads(d.read_text("direct_url.json") or "null")
    except ValueError:
        url = None
    if url and url.get("url", "").startswith("file://"):
        from urllib.parse import unquote, urlparse

        path = unquote(urlparse(url["url"]).path)
        if url.get("dir_info", {}).get("editable"):
            return f"-e {shlex.quote(path)}"
        return shlex.quote(path)
    return f"{distribution}=={d.version}"


def python_info() -> dict:
    return {
        "version": sys.version.split()[0],
        "executable": sys.executable,
        "prefix": sys.prefix,
        "base_prefix": sys.base_prefix,
        "site": [p for p in [*site.getsitepackages(), site.getusersitepackages() if site.ENABLE_USER_SITE else ""] if p],
        "libpython": libpython(),
        "stdlib": sysconfig.get_path("stdlib"),
    }


def requirement(name: str, install: str | None = None) -> dict:
    from importlib.metadata import version

    return {"version": version(name), "install": install or install_spec(name)}


# -- writing an FMU -------------------------------------------------------------------------------
def _pythonfmu_copy(dest: Path) -> None:
    """pythonfmu's Python modules (its base class) into the FMU, for importers that lack pythonfmu."""
    import pythonfmu

    dest.mkdir()
    for f in Path(pythonfmu.__file__).parent.glob("*.py"):
        shutil.copy2(f, dest / f.name)


def _model_description(script: Path, module: str, class_name: str, resources: Path) -> tuple[str, object]:
    """Create the model once (as at instantiation, resources staged) and take its modelDescription."""
    spec = importlib.util.spec_from_file_location(module, script)
    mod = importlib.util.module_from_spec(spec)
    saved = sys.modules.get(module)
    sys.modules[module] = mod
    try:
        spec.loader.exec_module(mod)
        model = getattr(mod, class_name)(instance_name="build", resources=str(resources))
        root = model.to_xml({})
    finally:
        if saved is None:
            sys.modules.pop(module, None)
        else:
            sys.modules[module] = saved
    return model.modelName, root


def write_fmu(
    output: str | Path,
    script: Path,
    class_name: str,
    *,
    module: str | None = None,
    files: dict[str, str | bytes] | None = None,
    requires: dict[str, dict] | None = None,
    compile_backend: bool = False,
) -> Path:
    """Write the FMI 2.0 co-simulation FMU of the model ``class_name`` in ``script`` at ``output``.

    ``files`` (resources name -> text or bytes) are staged next to the model before it is
    created for its modelDescription; ``requires`` (package -> {"version", "install"}) are
    checked in the importer's Python before the model is imported.  The FMU is written to
    a temporary file in the output's folder and renamed at the end: an existing file is
    replaced whole or not at all.
    """
    output = Path(output)
    if output.suffix != ".fmu":
        raise ValueError(f"the output must end in .fmu, got {output}")
    module = module or Path(script).stem
    if not module.isidentifier():
        raise ValueError(f"module name must be a Python identifier, got {module!r}")
    output.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="rotorsim_fmu_") as tmp:
        stage = Path(tmp)
        res = stage / "resources"
        res.mkdir()
        shutil.copy2(script, res / f"{module}.py")
        shutil.copy2(LOADER, res / LOADER.name)
        _pythonfmu_copy(res / "pythonfmu")
        for name, content in (files or {}).items():
            (res / name).write_bytes(content.encode("utf-8") if isinstance(content, str) else content)
        identifier, root = _model_description(res / f"{module}.py", module, class_name, res)
        cosim = root.find("CoSimulation")
        cosim.set("modelIdentifier", identifier)
        for key, value in CAPABILITIES.items():
            cosim.set(key, value)
        guid = root.get("guid")
        lib, origin = binary(compile_backend, stage)
        info = python_info()
        build = {
            "format": 1,
            "module": module,
            "class": class_name,
            "guid": guid,
            "python": info,
            "requires": requires or {},
            "backend": {"source_sha256": source_sha256(), "binary": origin},
        }
        (res / BUILD_FILE).write_text(json.dumps(build, indent=1), encoding="utf-8")
        cfg = {"guid": guid, "libpython": info["libpython"], "home": sys.base_prefix, "stdlib": info["stdlib"]}
        (res / CONFIG_FILE).write_text("".join(f"{k}={v}\n" for k, v in cfg.items()), encoding="utf-8")
        xml = parseString(tostring(root, "UTF-8")).toprettyxml(encoding="UTF-8")
        from ..safeio import atomic_output

        # Complete or not at all, under an exclusive lock, never onto an input, --force honoured.
        with atomic_output(output) as out, zipfile.ZipFile(out.temporary, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            z.write(lib, f"binaries/linux64/{identifier}.so")
            for f in sorted(res.rglob("*")):
                if f.is_file() and "__pycache__" not in f.parts:
                    z.write(f, f"resources/{f.relative_to(res).as_posix()}")
    return output


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m rotorsim.fmu.backend", description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="only check that the shipped binary matches the source")
    p.add_argument("-o", "--output", type=Path, default=PREBUILT, help=f"where to write the binary (default {PREBUILT})")
    p.add_argument("--cc", help="C compiler (default $CC, cc, gcc)")
    args = p.parse_args(argv)
    if args.check:
        got, want = embedded_sha256(PREBUILT) if PREBUILT.is_file() else None, source_sha256()
        print(f"{PREBUILT}: source sha256 {got}; {SOURCE.name}: {want}: {'match' if got == want else 'MISMATCH'}")
        return 0 if got == want else 1
    try:
        out = compile_backend(args.output, args.cc)
    except BackendError as exc:
        print(f"rotorsim: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out} (source sha256 {source_sha256()})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
