"""The Python half of rotorsim's FMI 2.0 backend: runs in the importer's Python, inside the FMU.

The FMU's binary (``fmi2_backend.c``) executes this file from the FMU's resources in a
fresh namespace (never under a shared module name) when an instance is created, and
calls :func:`open_instance`; every later FMI call is a method of the returned
:class:`Instance`.  Everything crosses the C boundary as bytes: value references as
C ``unsigned int`` arrays, Reals as ``double``, Integers and Booleans as ``int``,
strings UTF-8 and ``\\0``-separated.  A Python exception becomes ``fmi2Error`` with
:func:`describe`'s text as its one log message.

The model is a pythonfmu ``Fmi2Slave`` subclass (``resources/<module>.py``); this file
uses its public protocol (variables in ``vars``, ``get_real`` ..., ``do_step``,
``_get_fmu_state`` ..., ``log_queue``).  Before importing it, :func:`check_requirements`
makes sure the importer's Python has what the FMU was built with (``fmi2_build.json``)
and otherwise refuses with one message that says which Python was found, what is
missing and the pip command that fixes it.

Standard library only: it must run in any Python 3.8+ that loads the FMU.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import traceback
from array import array

BUILD_FILE = "fmi2_build.json"
STATE_HEADER = b"rotorsim-fmu-state 1 "


class Refusal(Exception):
    """A refused call: its text is the whole log message (no traceback)."""

    fmi_refusal = True


def describe(call: bytes, exc: BaseException, tb=None) -> bytes:
    """The log message of an exception raised by an FMI call (``fmi2DoStep: ...``).

    Exceptions whose class sets ``fmi_refusal = True`` (the model's refusals: bad
    parameter, call out of order ...) give their text only; any other exception is a
    bug or an environment problem and gives its type, text and traceback.
    """
    name = call.decode("ascii", "replace")
    if getattr(type(exc), "fmi_refusal", False):
        text = f"{name}: {exc}"
    else:
        lines = traceback.format_exception(type(exc), exc, tb)
        text = f"{name}: {type(exc).__name__}: {exc}\n" + "".join(lines[-12:]).rstrip()
    return text.replace("\0", "\\0").encode("utf-8", "replace")


def open_instance(resources: bytes, name: bytes, visible: int, embedded: int, logging_on: int = 0) -> Instance:
    """fmi2Instantiate: check the environment, import the model, create it."""
    return Instance(os.fsdecode(resources), name.decode("utf-8", "replace"), bool(visible), bool(embedded))


def _version(name: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(name)
    except Exception:  # not installed as a distribution (a source tree on sys.path)
        module = sys.modules.get(name)
        return getattr(module, "__version__", None)


def check_requirements(info: dict, embedded: bool) -> list[str]:
    """Refuse (:class:`Refusal`) when a required package is missing; return notes on version differences."""
    required = info.get("requires", {})
    missing, notes = [], []
    for name, want in required.items():
        if importlib.util.find_spec(name) is None:
            missing.append(name)
            continue
        have = _version(name)
        if want.get("version") and have != want["version"]:
            notes.append(f"{name} {have} (the FMU was built with {want['version']})")
    if not missing:
        return notes
    built = info.get("python", {})
    here = f"Python {sys.version.split()[0]} at {sys.prefix}"
    if embedded:
        where = f"the {here}, started by the FMU in {sys.executable or 'this program'}"
        pip = built.get("executable") or "python"
    else:
        where = f"the importing program's {here} ({sys.executable})"
        pip = sys.executable or "python"
    lacks = ", ".join(f"{name} (the FMU was built with {required[name].get('version', '?')})" for name in missing)
    install = " ".join(required[name].get("install") or name for name in missing)
    raise Refusal(
        f"this FMU runs inside {where}, which lacks {lacks}. "
        f'Install them into that Python: "{pip}" -m pip install {install}'
        f" -- or run the importer with the Python the FMU was built with: {built.get('executable', '?')}"
        f" (Python {built.get('version', '?')})."
    )


def _add_site_dirs(info: dict) -> None:
    """A C host: Python was started by the FMU; make the build environment's packages importable."""
    import site

    for path in info.get("python", {}).get("site", []):
        if os.path.isdir(path) and path not in sys.path:
            site.addsitedir(path)  # processes .pth files: editable installs work


def _import_model(resources: str, module: str):
    """The model's module, from ``resources/<module>.py`` (once per file and process)."""
    path = os.path.join(resources, module + ".py")
    loaded = sys.modules.get(module)
    if loaded is not None and os.path.realpath(getattr(loaded, "__file__", "") or "") == os.path.realpath(path):
        return loaded
    if resources not in sys.path:  # the bundled pythonfmu, after any installed one
        sys.path.append(resources)
    spec = importlib.util.spec_from_file_location(module, path)
    if spec is None or spec.loader is None:
        raise Refusal(f"the FMU's model {path} cannot be imported")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[module] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(module, None)
        raise
    return mod


class Instance:
    """One FMU instance: the model object and the FMI calls on it."""

    def __init__(self, resources: str, name: str, visible: bool, embedded: bool):
        self.resources, self.embedded = resources, embedded
        self.notes: list[tuple[int, str, str]] = []
        with open(os.path.join(resources, BUILD_FILE), encoding="utf-8") as fh:
            self.info = info = json.load(fh)
        if embedded:
            _add_site_dirs(info)
        for note in check_requirements(info, embedded):
            self.notes.append((0, "logAll", f"running with {note}"))
        self.cls = getattr(_import_model(resources, info["module"]), info["class"])
        self.kwargs = {"instance_name": name, "resources": resources, "visible": visible}
        self.model = self.cls(**self.kwargs)

    # -- log ------------------------------------------------------------------------------
    def take_log(self) -> bytes:
        """The queued messages as status byte, category \\0, message \\0 records."""
        out = bytearray()
        records = self.notes
        self.notes = []
        queue = getattr(getattr(self, "model", None), "log_queue", None)
        if queue:
            records = records + [(int(m.status), m.category or "logAll", str(m.msg)) for m in queue]
            queue.clear()
        for status, category, message in records:
            out.append(min(max(int(status), 0), 5))
            out += category.replace("\0", "").encode("utf-8", "replace") + b"\0"
            out += message.replace("\0", "\\0").encode("utf-8", "replace") + b"\0"
        return bytes(out)

    def check_categories(self, data: bytes) -> None:
        known = getattr(self.model, "log_categories", {})
        for raw in data.split(b"\0")[:-1]:
            category = raw.decode("utf-8", "replace")
            if category not in known:
                raise Refusal(f"unknown log category {category!r}; this FMU's categories: {', '.join(known)}")

    # -- variables ------------------------------------------------------------------------
    def _variables(self, vrs: bytes, kind: str, setting: bool) -> list[int]:
        refs = array("I", vrs).tolist()
        variables = self.model.vars
        for vr in refs:
            var = variables.get(vr)
            if var is None:
                raise Refusal(f"value reference {vr} does not exist; this FMU has 0 .. {len(variables) - 1}")
            if type(var).__name__ != kind:
                raise Refusal(f"value reference {vr} is {var.name}, a {type(var).__name__} variable, not {kind}")
            if setting and var.setter is None:
                causality = var.causality.name if var.causality is not None else "local"
                raise Refusal(f"{var.name} is an {causality}: only parameters and inputs can be set")
        return refs

    def get_real(self, vrs: bytes) -> bytes:
        return array("d", self.model.get_real(self._variables(vrs, "Real", False))).tobytes()

    def get_integer(self, vrs: bytes) -> bytes:
        return array("i", self.model.get_integer(self._variables(vrs, "Integer", False))).tobytes()

    def get_boolean(self, vrs: bytes) -> bytes:
        return array("i", [1 if b else 0 for b in self.model.get_boolean(self._variables(vrs, "Boolean", False))]).tobytes()

    def get_string(self, vrs: bytes) -> bytes:
        values = self.model.get_string(self._variables(vrs, "String", False))
        return b"".join(str(v).replace("\0", "").encode("utf-8") + b"\0" for v in values)

    def set_real(self, vrs: bytes, values: bytes) -> None:
        self.model.set_real(self._variables(vrs, "Real", True), array("d", values).tolist())

    def set_integer(self, vrs: bytes, values: bytes) -> None:
        self.model.set_integer(self._variables(vrs, "Integer", True), array("i", values).tolist())

    def set_boolean(self, vrs: bytes, values: bytes) -> None:
        self.model.set_boolean(self._variables(vrs, "Boolean", True), [v != 0 for v in array("i", values)])

    def set_string(self, vrs: bytes, data: bytes) -> None:
        refs = self._variables(vrs, "String", True)
        values = []
        for vr, raw in zip(refs, data.split(b"\0")):
            try:
                values.append(raw.decode("utf-8"))
            except UnicodeDecodeError as exc:
                raise Refusal(f"the value of {self.model.vars[vr].name} is not UTF-8 text ({exc.reason})") from None
        self.model.set_string(refs, values)

    # -- the calling sequence -----------------------------------------------------------------
    def setup_experiment(self, start: float, has_stop: int, stop: float, has_tolerance: int, tolerance: float) -> None:
        self.model.setup_experiment(start, stop if has_stop else None, tolerance if has_tolerance else None)

    def enter_initialization_mode(self) -> None:
        self.model.enter_initialization_mode()

    def exit_initialization_mode(self) -> None:
        self.model.exit_initialization_mode()

    def do_step(self, current_time: float, step_size: float) -> bool:
        result = self.model.do_step(current_time, step_size)
        return True if result is None else bool(result)

    def terminate(self) -> None:
        self.model.terminate()

    def reset(self) -> None:
        """fmi2Reset: a new model object, as right after fmi2Instantiate."""
        self.take_log()
        self.model = self.cls(**self.kwargs)

    def free(self) -> None:
        if self.embedded:  # nobody else flushes them: Python is never finalised
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except Exception:
                    pass

    # -- states -------------------------------------------------------------------------------
    def get_state(self):
        return (self.cls, self.model._get_fmu_state())

    def set_state(self, state) -> None:
        cls, data = state
        if cls is not self.cls:
            raise Refusal(f"this FMU state belongs to another model ({cls.__module__}.{cls.__qualname__})")
        self.model._set_fmu_state(data)

    def serialize(self, state) -> bytes:
        cls, data = state
        head = STATE_HEADER + f"{cls.__qualname__} {self.info.get('guid', '')}\n".encode()
        return head + bytes(cls._fmu_state_to_bytes(data))

    def deserialize(self, blob: bytes):
        head, _, payload = blob.partition(b"\n")
        want = STATE_HEADER + f"{self.cls.__qualname__} {self.info.get('guid', '')}".encode()
        if not head.startswith(STATE_HEADER):
            raise Refusal("these bytes are not a serialised state of a rotorsim FMU")
        if head != want:
            raise Refusal(f"this state was serialised by another FMU ({head[len(STATE_HEADER) :].decode(errors='replace')})")
        return (self.cls, self.cls._fmu_state_from_bytes(payload))
