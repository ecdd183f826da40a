"""MCAP logging and replay of time-domain runs.

A run is one MCAP file: a ``rotorsim.run`` metadata record (the caller's metadata plus the
units, frame conventions and recorded nodes taken from :mod:`rotorsim.results`), the scenario
file as an attachment, one ``/rotor/state`` message per sample, and, if the run finished, a
``rotorsim.summary`` metadata record. :class:`RunRecorder` writes it, :func:`read_run` reads it
back into a :class:`~rotorsim.results.SimulationResult`, also when the writer was killed, the
file was cut short or a byte is damaged.

Encoding
--------
Messages are protobuf (schema ``rotorsim.RotorState``, registered as a FileDescriptorSet), so
Foxglove and any protobuf reader decode them, with message paths such as
``/rotor/state.nodes[0].y``. Field names, units and descriptions come from
:data:`~rotorsim.results.VARIABLES`, :data:`~rotorsim.results.NODE_VARIABLES` and
:data:`~rotorsim.results.BEARING_VARIABLES`; units and descriptions are comments in the
descriptor and a JSON table in the run metadata.

Building protobuf message objects costs about 30 µs a sample (JSON about 70 µs), far too much
for a logging overhead under 10 % of a simulation that takes about 1 s for 10,000 samples.
Every field is therefore written explicitly, zeros included (decoders accept this; proto3
encoders merely skip zeros), which gives all messages of a run one byte layout: constant tag
and length bytes with little-endian float64 payloads in between. A numpy structured dtype of
that layout encodes a whole block with a dozen array assignments. Node numbers are varints
padded to the width of the largest recorded node (one byte below 128, and then the encoding
is also the minimal one), so node submessages are uniform. For non-zero values the bytes are
the very bytes the official encoder writes; the tests check that, and decode the files with
``mcap_protobuf``'s decoder. The reader decodes with the same dtype after checking every
constant byte, and refuses (:class:`RunFormatError`) any message that differs.

Measured with ``benchmarks/mcap_encode.py`` (10,000 samples, 8 nodes, 2 bearings, blocks of
100, medians of 7 runs on a shared 2-core x86_64 machine; ``benchmarks/mcap_encode.json``):
encoding 0.25 µs a sample; the whole recorder 9 to 10 µs a sample, about 0.1 s for the 10,000,
of which 7.5 µs are ``mcap.Writer.add_message`` and its zstd compression; 6.0 MB on disk
(688-byte messages, 7.2 MB before compression: float64 mantissas hardly compress);
:func:`read_run` 0.045 s. In a real run (10 s run-up at 1 kHz, 6 nodes, 2 bearings, 4 modes, simulated in
2.2 s) recording added 2 to 5 %. Timings vary by up to 1.5× with the load of the machine.

Files
-----
zstd chunks of about 64 KiB; the chunk in progress is also closed at least every
``flush_every_s`` of simulated time, so a killed writer loses less than that (the
finished chunks are in the operating system's cache; there is no fsync, so a power failure
can lose more). Chunk and data-section CRCs are on.

Reading scans the records from the start (it does not trust the summary section at the end,
which a killed writer never writes), validates the CRCs, drops chunks that fail, skips damaged
stretches up to the next intact chunk, and lists what happened in
:attr:`ReplayedRun.problems`.
"""

from __future__ import annotations

import datetime
import errno
import hashlib
import io
import json
import math
import mmap
import os
import struct
import sys
import zlib
from dataclasses import dataclass, field
from typing import IO, Any

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Footer, Header, Metadata, Schema
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from rotorsim import __version__, results
from rotorsim.results import BEARING_VARIABLES, NODE_VARIABLES, VARIABLES, NodeMotion, SimulationResult

__all__ = [
    "TOPIC",
    "SCHEMA_NAME",
    "RUN_METADATA",
    "SUMMARY_METADATA",
    "ABORT_METADATA",
    "RunRecorder",
    "ReplayedRun",
    "RecordingError",
    "RunFormatError",
    "read_run",
    "export_csv",
    "summarize",
    "descriptor_set",
    "csv_columns",
    "run_metadata",
]

TOPIC = "/rotor/state"
SCHEMA_NAME = "rotorsim.RotorState"
RUN_METADATA = "rotorsim.run"
SUMMARY_METADATA = "rotorsim.summary"
#: Written instead of the summary when the run ends by an exception or without ``finish``.
ABORT_METADATA = "rotorsim.aborted"
SCENARIO_MEDIA_TYPE = "application/toml"
#: Version of the file layout (schema, metadata keys); bump when the tables change.
FORMAT_VERSION = "1"
CHUNK_SIZE = 64 * 1024

_PROTO_FILE = "rotorsim/rotor_state.proto"
_ROT = "_rot"
#: RotorState fields after the scalars: field numbers len(VARIABLES)+1 and +2.
_NODES_FIELD = "nodes"
_BEARINGS_FIELD = "bearings"
#: Keys of the run metadata that the recorder fills in itself.
_RESERVED_KEYS = (
    "format",
    "topic",
    "schema",
    "schema_sha256",
    "nodes",
    "bearing_nodes",
    "units",
    "variables",
    "conventions",
    "flush_every_s",
)
_MAGIC = b"\x89MCAP0\r\n"
_OPCODE_NAMES = {int(op): op.name.lower().replace("_", " ") for op in Opcode}


class RecordingError(OSError):
    """Writing the log failed (full disk, I/O error).

    The file keeps everything flushed before the failure; :func:`read_run` reads it.
    """


class RunFormatError(ValueError):
    """The file is not a rotorsim run, or a message does not have the RotorState layout."""


# ----------------------------------------------------------------------------------------------
# Schema and the fixed byte layout of a message


def _node_fields() -> tuple[str, ...]:
    return tuple(NODE_VARIABLES) + tuple(name + _ROT for name in NODE_VARIABLES)


def _bearing_fields() -> tuple[str, ...]:
    return tuple(BEARING_VARIABLES)


def descriptor_set() -> bytes:
    """The serialized ``FileDescriptorSet`` of ``rotorsim.RotorState``.

    Built from the variable tables of :mod:`rotorsim.results`; units and descriptions are
    the fields' leading comments.
    """
    from google.protobuf import descriptor_pb2

    fdp = descriptor_pb2.FieldDescriptorProto
    proto = descriptor_pb2.FileDescriptorProto(name=_PROTO_FILE, package="rotorsim", syntax="proto3")
    comments: list[tuple[list[int], str]] = []

    def add(message, index, name, number, kind, comment, *, repeated=False, type_name=""):
        f = message.field.add(name=name, number=number, type=kind)
        f.label = fdp.LABEL_REPEATED if repeated else fdp.LABEL_OPTIONAL
        if type_name:
            f.type_name = type_name
        comments.append(([4, index, 2, len(message.field) - 1], comment))

    state = proto.message_type.add(name="RotorState")
    comments.append(([4, 0], " One sample of a rotorsim run (SI units)."))
    for number, (name, (unit, text)) in enumerate(VARIABLES.items(), start=1):
        add(state, 0, name, number, fdp.TYPE_DOUBLE, f" {text} [{unit}]")
    n_scalar = len(VARIABLES)
    add(state, 0, _NODES_FIELD, n_scalar + 1, fdp.TYPE_MESSAGE, " recorded nodes", repeated=True,
        type_name=".rotorsim.Node")  # fmt: skip
    add(state, 0, _BEARINGS_FIELD, n_scalar + 2, fdp.TYPE_MESSAGE, " bearings", repeated=True,
        type_name=".rotorsim.Bearing")  # fmt: skip

    node = proto.message_type.add(name="Node")
    comments.append(([4, 1], " Displacements of one node, stationary frame S then rotating frame R."))
    add(node, 1, "node", 1, fdp.TYPE_UINT32, " 1-based node number")
    number = 2
    for suffix, frame in (("", "stationary frame S"), (_ROT, "rotating frame R")):
        for name, (unit, text) in NODE_VARIABLES.items():
            add(node, 1, name + suffix, number, fdp.TYPE_DOUBLE, f" {text}, {frame} [{unit}]")
            number += 1

    bearing = proto.message_type.add(name="Bearing")
    comments.append(([4, 2], " Force of one bearing on the shaft."))
    add(bearing, 2, "node", 1, fdp.TYPE_UINT32, " 1-based node number of the bearing")
    for number, (name, (unit, text)) in enumerate(BEARING_VARIABLES.items(), start=2):
        add(bearing, 2, name, number, fdp.TYPE_DOUBLE, f" {text} [{unit}]")

    for path, text in comments:
        proto.source_code_info.location.add(path=path, span=[0, 0, 0], leading_comments=text)
    return descriptor_pb2.FileDescriptorSet(file=[proto]).SerializeToString(deterministic=True)


def _varint(value: int, width: int = 0) -> bytes:
    """Protobuf varint of ``value``, padded with continuation bytes to ``width`` bytes."""
    out = bytearray()
    while True:
        out.append(value & 0x7F)
        value >>= 7
        if not value:
            break
    while len(out) < width:
        out.append(0)
    for i in range(len(out) - 1):
        out[i] |= 0x80
    return bytes(out)


def _key(number: int, wire_type: int) -> bytes:
    return _varint(number << 3 | wire_type)


_DOUBLE = 1  # wire types
_VARINT = 0
_LENGTH = 2
#: A tag byte and a little-endian double: the repeating unit of every message.
_PAIR = np.dtype([("tag", "u1"), ("v", "<f8")])
_PAIR_MARK = np.dtype([("tag", "u1"), ("v", "<i8")])


class _Layout:
    """The byte layout shared by every message of a run with these nodes and bearings."""

    def __init__(self, nodes: tuple[int, ...], bearing_nodes: tuple[int, ...]):
        self.nodes = nodes
        self.bearing_nodes = bearing_nodes
        self.node_fields = _node_fields()
        self.bearing_fields = _bearing_fields()
        n_scalar = len(VARIABLES)
        for f in (VARIABLES, self.node_fields, self.bearing_fields):
            if len(f) + 2 > 15:
                raise NotImplementedError("field numbers above 15 need two-byte tags")
        self.dtype = self._dtype(_PAIR)
        self.size = self.dtype.itemsize
        template = np.zeros((), self.dtype)
        template["state"]["tag"] = [_key(i, _DOUBLE)[0] for i in range(1, n_scalar + 1)]
        blocks = (
            ("nodes", n_scalar + 1, nodes, self.node_fields),
            ("bearings", n_scalar + 2, bearing_nodes, self.bearing_fields),
        )
        for block, number, numbers, fields in blocks:
            if numbers:
                heads = self._heads(number, numbers, fields)
                template[block]["head"] = np.frombuffer(b"".join(heads), np.uint8).reshape(len(numbers), -1)
                template[block]["f"]["tag"] = [_key(i, _DOUBLE)[0] for i in range(2, len(fields) + 2)]
        self.template = template
        self.template_bytes = np.frombuffer(template.tobytes(), np.uint8)
        # The same layout with integer payloads marks the float64 bytes; all others are constant.
        marks = np.zeros((), self._dtype(_PAIR_MARK))
        marks["state"]["v"] = -1
        marks["nodes"]["f"]["v"] = -1
        marks["bearings"]["f"]["v"] = -1
        #: True where every message must hold the template's byte (tags, lengths, node numbers).
        self.constant = np.frombuffer(marks.tobytes(), np.uint8) == 0

    def _dtype(self, pair: np.dtype) -> np.dtype:
        n_scalar = len(VARIABLES)
        node_head = len(self._heads(n_scalar + 1, self.nodes or (1,), self.node_fields)[0])
        bear_head = len(self._heads(n_scalar + 2, self.bearing_nodes or (1,), self.bearing_fields)[0])
        node_dt = np.dtype([("head", "u1", (node_head,)), ("f", pair, (len(self.node_fields),))])
        bear_dt = np.dtype([("head", "u1", (bear_head,)), ("f", pair, (len(self.bearing_fields),))])
        return np.dtype(
            [
                ("state", pair, (n_scalar,)),
                ("nodes", node_dt, (len(self.nodes),)),
                ("bearings", bear_dt, (len(self.bearing_nodes),)),
            ]
        )

    @staticmethod
    def _heads(number: int, numbers: tuple[int, ...], fields: tuple[str, ...]) -> list[bytes]:
        """Key, length and node number of each submessage; node varints padded to one width."""
        width = len(_varint(max(numbers)))
        body = 1 + width + _PAIR.itemsize * len(fields)
        return [_key(number, _LENGTH) + _varint(body) + _key(1, _VARINT) + _varint(n, width) for n in numbers]

    def encode(self, values: dict[str, np.ndarray]) -> bytes:
        """Messages for k samples; ``values`` is keyed like the output of :meth:`decode`."""
        raw = np.empty((len(values["t"]), self.size), np.uint8)
        raw[:] = self.template_bytes  # much faster than assigning the structured template
        rec = raw.view(self.dtype)[:, 0]
        state = rec["state"]["v"]
        for j, name in enumerate(VARIABLES):
            state[:, j] = values[name]
        nodes = rec["nodes"]["f"]["v"]
        for j, name in enumerate(self.node_fields):
            nodes[:, :, j] = values[name]
        bearings = rec["bearings"]["f"]["v"]
        for j, name in enumerate(self.bearing_fields):
            bearings[:, :, j] = values["bearing_" + name]
        return raw.tobytes()

    @staticmethod
    def values(t, speed, angle, acceleration, stationary, rotating, bearing_fy, bearing_fz) -> dict:
        """The arguments of :meth:`RunRecorder.write_block`, keyed for :meth:`encode`."""
        out = {"t": t, "speed": speed, "angle": angle, "acceleration": acceleration}
        for name in NODE_VARIABLES:
            out[name] = getattr(stationary, name)
            out[name + _ROT] = getattr(rotating, name)
        out.update({"bearing_fy": bearing_fy, "bearing_fz": bearing_fz})
        return out

    def check(self, raw: np.ndarray, where) -> None:
        """Raise RunFormatError naming the first row of ``raw`` (n, size) that is not this layout."""
        bad = (raw != self.template_bytes) & self.constant
        rows = np.flatnonzero(bad.any(axis=1))
        if rows.size:
            i = int(rows[0])
            b = int(np.flatnonzero(bad[i])[0])
            raise RunFormatError(
                f"{where(i)} does not have the RotorState layout for nodes {list(self.nodes)} and bearings "
                f"at nodes {list(self.bearing_nodes)}: byte {b} is {raw[i, b]:#04x}, expected "
                f"{self.template_bytes[b]:#04x} ({rows.size} of {raw.shape[0]} messages differ); it was "
                "not written by this version of rotorsim.mcaplog"
            )

    def decode(self, raw: np.ndarray) -> dict[str, np.ndarray]:
        rec = raw.reshape(-1).view(self.dtype)
        state = rec["state"]["v"]
        nodes = rec["nodes"]["f"]["v"]
        bearings = rec["bearings"]["f"]["v"]

        def column(x):
            return np.array(x, dtype=np.float64, order="C", copy=True)

        out = {name: column(state[:, j]) for j, name in enumerate(VARIABLES)}
        for j, name in enumerate(self.node_fields):
            out[name] = column(nodes[:, :, j])
        for j, name in enumerate(self.bearing_fields):
            out["bearing_" + name] = column(bearings[:, :, j])
        return out


if tuple(VARIABLES) != ("t", "speed", "angle", "acceleration") or tuple(BEARING_VARIABLES) != ("fy", "fz"):
    # write_block names these arguments; a new scalar or bearing variable needs a new argument there.
    raise ImportError("rotorsim.results.VARIABLES / BEARING_VARIABLES changed: update RunRecorder.write_block")


def _layout_metadata(nodes, bearing_nodes, flush_every_s: float, schema: bytes) -> dict[str, str]:
    """The recorder's part of the run metadata: format, layout, units and conventions."""
    units = {name: unit for name, (unit, _) in VARIABLES.items()}
    for suffix in ("", _ROT):
        units.update({f"{_NODES_FIELD}[].{name}{suffix}": unit for name, (unit, _) in NODE_VARIABLES.items()})
    units.update({f"{_BEARINGS_FIELD}[].{name}": unit for name, (unit, _) in BEARING_VARIABLES.items()})
    tables = {
        "VARIABLES": VARIABLES,
        "NODE_VARIABLES": NODE_VARIABLES,
        "BEARING_VARIABLES": BEARING_VARIABLES,
    }
    doc = results.__doc__ or ""
    conventions = doc.split("Conventions\n-----------\n", 1)[-1].strip()
    return {
        "format": f"rotorsim.mcaplog {FORMAT_VERSION}",
        "topic": TOPIC,
        "schema": SCHEMA_NAME,
        "schema_sha256": hashlib.sha256(schema).hexdigest(),
        "nodes": json.dumps(list(nodes)),
        "bearing_nodes": json.dumps(list(bearing_nodes)),
        "units": json.dumps(units, ensure_ascii=False),
        "variables": json.dumps(
            {k: {n: {"unit": u, "description": d} for n, (u, d) in v.items()} for k, v in tables.items()},
            ensure_ascii=False,
        ),
        "conventions": conventions + "\nNode fields without suffix are in S, with suffix _rot in R.",
        "flush_every_s": repr(flush_every_s),
    }


def _to_json(value: Any) -> str:
    def default(v):
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (tuple, set, frozenset)):
            return list(v)
        return str(v)

    return json.dumps(value, default=default, ensure_ascii=False, allow_nan=True)


def _node_tuple(values, what: str) -> tuple[int, ...]:
    out = tuple(int(v) for v in values)
    if any(v < 1 or v >= 2**32 for v in out) or any(int(v) != v for v in values):
        raise ValueError(f"{what} must be 1-based node numbers, got {list(values)}")
    if len(set(out)) != len(out):
        raise ValueError(f"{what} must not repeat a node, got {list(out)}")
    return out


# ----------------------------------------------------------------------------------------------
# Writing


def run_metadata(scenario, settings, modes: int | None = None) -> dict[str, str]:
    """The caller's part of the ``rotorsim.run`` record for a scenario run.

    Parameters
    ----------
    scenario : rotorsim.scenario.Scenario
        Gives ``title``, ``path`` and ``sha256`` of the scenario text.
    settings : rotorsim.scenario.RunSettings
        Solver and profile settings; its ``describe()`` is stored as JSON.
    modes : int, optional
        Number of modes actually used, if it overrides ``settings.modes``.

    Returns
    -------
    dict of str to str
        rotorsim version, scenario title/file/hash, solver settings and the wall-clock
        start (UTC, ISO 8601). Units and conventions are added by :class:`RunRecorder`.
    """
    solver = dict(settings.describe())
    if modes is not None:
        solver["modes"] = modes
    return {
        "rotorsim_version": __version__,
        "scenario_title": str(scenario.title),
        "scenario_file": os.path.basename(str(scenario.path)),
        "scenario_sha256": str(scenario.sha256),
        "solver": _to_json(solver),
        "wall_clock_start": datetime.datetime.now(datetime.UTC).isoformat(timespec="milliseconds"),
        "python": f"{sys.version_info.major}.{sys.version_info.minor}.{sys.version_info.micro}",
        "numpy": np.__version__,
    }


class RunRecorder:
    """Write a run to an MCAP file as it is simulated.

    Parameters
    ----------
    path : str, os.PathLike or binary stream
        File to create (overwritten), or an open binary stream with ``write``, ``flush`` and
        ``tell`` (it is not closed).
    nodes : tuple of int
        1-based node numbers of the columns of the node arrays given to :meth:`write_block`.
    bearing_nodes : tuple of int
        1-based node number of each bearing column.
    metadata : dict of str to str
        Run description for the ``rotorsim.run`` record: rotorsim version, scenario hash,
        solver settings, wall-clock start, ... The recorder adds units, frame conventions and
        the layout under the keys ``format, topic, schema, schema_sha256, nodes, bearing_nodes,
        units, variables, conventions, flush_every_s``, which ``metadata`` must not use.
    scenario_name : str
        Attachment name of the scenario file (e.g. ``"jeffcott.toml"``).
    scenario_text : str
        The scenario file's text, attached as ``application/toml``.
    flush_every_s : float
        Longest stretch of simulated time (s) kept in memory: the chunk in progress is written
        out when its samples span this much, so a killed process loses less.

    Notes
    -----
    Use as a context manager and call :meth:`finish` at the end of a successful run. If the
    block exits with an exception (or without ``finish``), the file is closed properly but
    gets a ``rotorsim.aborted`` record instead of the summary, and every sample written so far
    is kept. A failing disk raises :class:`RecordingError` (an ``OSError``); the file then
    holds the samples up to the last chunk that reached it.
    """

    def __init__(
        self,
        path: str | os.PathLike | IO[bytes],
        *,
        nodes: tuple[int, ...],
        bearing_nodes: tuple[int, ...],
        metadata: dict[str, str],
        scenario_name: str,
        scenario_text: str,
        flush_every_s: float = 0.5,
    ):
        self._nodes = _node_tuple(nodes, "nodes")
        self._bearing_nodes = _node_tuple(bearing_nodes, "bearing_nodes")
        if not (math.isfinite(flush_every_s) and flush_every_s > 0):
            raise ValueError(f"flush_every_s must be a positive number of seconds, got {flush_every_s!r}")
        clash = sorted(set(metadata) & set(_RESERVED_KEYS))
        if clash:
            raise ValueError(f"metadata keys {clash} are filled in by the recorder; rename them")
        bad = [k for k, v in metadata.items() if not isinstance(k, str) or not isinstance(v, str)]
        if bad:
            raise TypeError(f"metadata must map str to str; not so for keys {bad}")
        self._layout = _Layout(self._nodes, self._bearing_nodes)
        self._flush_every_s = float(flush_every_s)
        self._samples = 0
        self._last_log_time = -1
        self._last_t = math.nan
        self._unflushed_since = math.nan  # t of the first sample not yet written out
        self._state = "open"
        if isinstance(path, (str, os.PathLike)):
            self._name = os.fspath(path)
            self._file: IO[bytes] = open(self._name, "wb")
            self._owns_file = True
        else:
            self._name = getattr(path, "name", repr(path))
            self._file = path
            self._owns_file = False
        schema = descriptor_set()
        record = dict(metadata)
        record.update(_layout_metadata(self._nodes, self._bearing_nodes, self._flush_every_s, schema))
        now_ns = int(datetime.datetime.now(datetime.UTC).timestamp() * 1e9)
        try:
            self._writer = Writer(
                self._file,
                chunk_size=CHUNK_SIZE,
                compression=CompressionType.ZSTD,
                enable_crcs=True,
                enable_data_crcs=True,
            )
            self._writer.start(profile="", library=f"rotorsim {__version__}; {LIBRARY_IDENTIFIER}")
            self._writer.add_metadata(RUN_METADATA, record)
            self._writer.add_attachment(
                create_time=now_ns,
                log_time=0,
                name=scenario_name,
                media_type=SCENARIO_MEDIA_TYPE,
                data=scenario_text.encode("utf-8"),
            )
            schema_id = self._writer.register_schema(SCHEMA_NAME, "protobuf", schema)
            self._channel = self._writer.register_channel(
                TOPIC,
                "protobuf",
                schema_id,
                {"nodes": record["nodes"], "bearing_nodes": record["bearing_nodes"]},
            )
            self._file.flush()
        except OSError as exc:
            self._fail(exc, "opening")

    # -- context manager -----------------------------------------------------------------
    def __enter__(self) -> RunRecorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self._state != "open":
            return False
        if exc_type is None:
            self.close()
            return False
        try:
            self._abort(f"{exc_type.__name__}: {exc}")
        except OSError as second:
            exc.add_note(f"closing the MCAP log {self._name} also failed: {second}")
        return False

    # -- public API ------------------------------------------------------------------------
    @property
    def samples(self) -> int:
        """Samples written so far."""
        return self._samples

    def write_block(
        self,
        t: np.ndarray,
        speed: np.ndarray,
        angle: np.ndarray,
        acceleration: np.ndarray,
        stationary: NodeMotion,
        rotating: NodeMotion,
        bearing_fy: np.ndarray,
        bearing_fz: np.ndarray,
    ) -> None:
        """Append k samples, one ``/rotor/state`` message each.

        Parameters
        ----------
        t, speed, angle, acceleration : array, shape (k,)
            Time (s, strictly increasing over the whole run, ≥ 0), spin speed Ω (rad/s), spin
            angle θ (rad), dΩ/dt (rad/s²).
        stationary, rotating : NodeMotion
            Node displacements in frames S and R, each array of shape (k, nodes).
        bearing_fy, bearing_fz : array, shape (k, bearings)
            Bearing forces on the shaft, stationary frame (N).

        Notes
        -----
        ``log_time = publish_time = round(t·1e9)`` ns and ``sequence`` is the running sample
        index. Call with blocks of samples (a solver output interval): the per-call cost is a
        few tens of µs, the per-sample cost a few µs.
        """
        self._require_open()
        t = np.asarray(t, dtype=np.float64)
        k = t.shape[0] if t.ndim == 1 else -1
        if k < 0:
            raise ValueError(f"t must have shape (k,), got {t.shape}")
        expected = {"speed": (k,), "angle": (k,), "acceleration": (k,)}
        given = {"speed": speed, "angle": angle, "acceleration": acceleration}
        for frame, motion in (("stationary", stationary), ("rotating", rotating)):
            for name in NODE_VARIABLES:
                expected[f"{frame}.{name}"] = (k, len(self._nodes))
                given[f"{frame}.{name}"] = getattr(motion, name)
        for name, value in (("bearing_fy", bearing_fy), ("bearing_fz", bearing_fz)):
            expected[name] = (k, len(self._bearing_nodes))
            given[name] = value
        for name, value in given.items():
            if np.shape(value) != expected[name]:
                raise ValueError(f"{name} has shape {np.shape(value)}, expected {expected[name]} (k = {k} samples)")
        if k == 0:
            return
        if not np.all(np.isfinite(t)) or t[0] < 0:
            raise ValueError("t must be finite and non-negative (MCAP times are unsigned nanoseconds)")
        log_time = np.rint(t * 1e9).astype(np.int64)
        if log_time[0] <= self._last_log_time or np.any(np.diff(log_time) <= 0):
            raise ValueError(
                "sample times must increase strictly, by at least 1 ns, over the whole run "
                f"(block starts at t = {t[0]!r} s, previous sample at t = {self._last_t!r} s)"
            )
        values = _Layout.values(t, speed, angle, acceleration, stationary, rotating, bearing_fy, bearing_fz)
        data = memoryview(self._layout.encode(values))
        size = self._layout.size
        add = self._writer.add_message
        channel = self._channel
        seq = self._samples
        since = self._unflushed_since
        lts = log_time.tolist()
        start = 0
        try:
            while start < k:
                if since != since:  # nan: nothing unflushed yet
                    since = float(t[start])
                due = np.flatnonzero(t[start:] - since >= self._flush_every_s)
                stop = start + int(due[0]) + 1 if due.size else k
                for i in range(start, stop):
                    add(channel, lts[i], data[i * size : (i + 1) * size], lts[i], (seq + i) & 0xFFFFFFFF)
                if due.size:
                    self._samples = seq + stop
                    self._writer.flush()
                    since = math.nan
                start = stop
        except OSError as exc:
            self._fail(exc, "writing")
        self._samples = seq + k
        self._unflushed_since = since
        self._last_log_time = int(log_time[-1])
        self._last_t = float(t[-1])

    def finish(self, summary: dict) -> None:
        """Write the ``rotorsim.summary`` record and close the file.

        Parameters
        ----------
        summary : dict
            Status, sample count, peak amplitudes, ... Each value is stored as JSON text
            (numpy scalars and arrays become numbers and lists); :func:`read_run` parses them
            back. The recorder adds ``recorded_samples``, its own count.
        """
        self._require_open()
        record = {str(key): _to_json(value) for key, value in summary.items()}
        record["recorded_samples"] = str(self._samples)
        try:
            self._writer.flush()
            self._writer.add_metadata(SUMMARY_METADATA, record)
            self._writer.finish()
            self._close_file()
        except OSError as exc:
            self._fail(exc, "finishing")
        self._state = "finished"

    def close(self) -> None:
        """Close without a summary (the run did not finish); a no-op after :meth:`finish`."""
        if self._state == "open":
            self._abort("recorder closed without finish()")

    # -- internals ---------------------------------------------------------------------------
    def _require_open(self) -> None:
        if self._state != "open":
            raise RuntimeError(f"the MCAP log {self._name} is {self._state}; nothing more can be written")

    def _abort(self, reason: str) -> None:
        try:
            self._writer.flush()
            self._writer.add_metadata(
                ABORT_METADATA,
                {"reason": reason, "samples": str(self._samples), "t_last": repr(self._last_t)},
            )
            self._writer.finish()
            self._close_file()
        except OSError as exc:
            self._fail(exc, "closing")
        self._state = "aborted"

    def _close_file(self) -> None:
        if self._owns_file:
            self._file.close()
        else:
            self._file.flush()

    def _close_quietly(self) -> None:
        try:
            self._file.close()
        except OSError:
            pass  # the buffered tail cannot be written either; the descriptor is closed anyway

    def _fail(self, exc: OSError, doing: str):
        self._state = "broken"
        if self._owns_file:
            self._close_quietly()
        t = f", last sample at t = {self._last_t:.6g} s" if self._samples else ""
        raise RecordingError(
            exc.errno if exc.errno is not None else errno.EIO,
            f"{doing} the MCAP log {self._name} failed after {self._samples} samples{t}: "
            f"{exc.strerror or exc}. The file keeps the samples up to the last chunk written; "
            "read it with rotorsim.mcaplog.read_run",
        ) from exc


# ----------------------------------------------------------------------------------------------
# Reading


@dataclass(frozen=True)
class ReplayedRun:
    """A run read back from an MCAP file.

    Attributes
    ----------
    result : SimulationResult
        The recovered samples, arrays shaped and typed as the simulator's. ``status`` and
        ``message`` come from the summary; without one, status is ``"failed"`` and the
        message says why the recording ended.
    metadata : dict of str to str
        The ``rotorsim.run`` record as written ({} if it was lost).
    summary : dict or None
        The ``rotorsim.summary`` record with its JSON values parsed; None if the run did not
        finish.
    scenario_name, scenario_text : str
        The attached scenario file ("" if it was lost).
    complete : bool
        True only if the writer finished (summary, footer and closing magic present) and
        nothing was lost or damaged.
    problems : list of str
        What went wrong, in words: truncation, chunks dropped for CRC failures, gaps, ...
    """

    result: SimulationResult
    metadata: dict
    summary: dict | None
    scenario_name: str
    scenario_text: str
    complete: bool
    problems: list[str] = field(default_factory=list)


_CHUNK_FIXED = 8 + 8 + 8 + 4 + 4  # start, end, uncompressed size, crc, compression length
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log time, publish time


class _Scan:
    """One pass over the records of an MCAP file, from the start."""

    def __init__(self, buf, size: int):
        self.buf = buf
        self.size = size
        self.problems: list[str] = []
        self.metadata: dict[str, dict[str, str]] = {}
        self.attachments: list[Attachment] = []
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.messages: dict[int, list[tuple[int, int, memoryview]]] = {}  # channel -> (seq, log time, data)
        self.closed = False  # footer followed by the closing magic
        self.lost = False  # some samples were dropped or cut off
        self.damaged = False  # some record failed a check, without losing samples
        self.end_note: int | None = None  # index in problems of the note on how the file ends
        self.unvalidated_chunks = 0
        self.ends_with_magic = size >= 16 and bytes(buf[size - 8 : size]) == _MAGIC

    def run(self) -> None:
        buf, size = self.buf, self.size
        offset = 8
        previous = 7  # start of the last record read (7: none yet, search from the first record)
        while offset < size:
            if size - offset < 9:
                self._cut(offset, "record header", size - offset, 9)
                return
            opcode, length = struct.unpack_from("<BQ", buf, offset)
            end = offset + 9 + length
            known = opcode in _OPCODE_NAMES
            if known and end > size and not self.ends_with_magic:
                self._cut(offset, _OPCODE_NAMES[opcode] + " record", size - offset, 9 + length)
                return
            if not known or end > size or (opcode == Opcode.CHUNK and not self._chunk_consistent(offset)):
                offset = self._resync(offset, previous)
                if offset is None:
                    return
                continue
            previous = offset
            body = buf[offset + 9 : end]
            try:
                self._record(opcode, offset, body)
            except _Damaged as damage:
                self.problems.append(str(damage))
                self.lost = True
            if opcode == Opcode.FOOTER:
                tail = bytes(buf[end : end + 8])
                if tail == _MAGIC and end + 8 == size:
                    self.closed = True
                elif tail == _MAGIC:
                    self.problems.append(f"{size - end - 8} bytes after the closing magic were ignored")
                else:
                    self.problems.append(
                        f"file ends {size - end} bytes after the footer without the closing magic "
                        f"({len(tail)} of 8 bytes present): it was cut short"
                    )
                return
            if opcode == Opcode.DATA_END:
                self._check_data_crc(offset, body)
            offset = end
        self.end_note = len(self.problems)
        self.problems.append(
            f"file ends without footer at byte {size}: the writer did not finish (killed, crashed or still writing)"
        )

    # -- records ----------------------------------------------------------------------------
    def _record(self, opcode: int, offset: int, body: memoryview) -> None:
        if opcode == Opcode.CHUNK:
            self._chunk(offset, body)
        elif opcode == Opcode.MESSAGE:
            self._message(offset, body)
        elif opcode in (
            Opcode.SCHEMA,
            Opcode.CHANNEL,
            Opcode.METADATA,
            Opcode.ATTACHMENT,
            Opcode.HEADER,
            Opcode.FOOTER,
        ):
            record = self._parse(opcode, offset, body)
            if isinstance(record, Schema):
                self.schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                self.channels.setdefault(record.id, record)
            elif isinstance(record, Metadata):
                if record.name in self.metadata:
                    self.damaged = True
                    self.problems.append(f"metadata record {record.name!r} at offset {offset} repeats; the first is used")
                else:
                    self.metadata[record.name] = record.metadata
            elif isinstance(record, Attachment):
                stored = struct.unpack_from("<I", body, len(body) - 4)[0]
                computed = zlib.crc32(body[:-4])
                if stored not in (0, computed):
                    raise _Damaged(
                        f"attachment {record.name!r} at offset {offset} failed its CRC check "
                        f"(stored {stored:#010x}, computed {computed:#010x}): it was dropped"
                    )
                self.attachments.append(record)
        # indexes, statistics, summary offsets and unknown records carry nothing we need

    def _parse(self, opcode: int, offset: int, body: memoryview):
        readers = {
            Opcode.SCHEMA: Schema.read,
            Opcode.CHANNEL: Channel.read,
            Opcode.METADATA: Metadata.read,
            Opcode.ATTACHMENT: Attachment.read,
            Opcode.HEADER: Header.read,
            Opcode.FOOTER: Footer.read,
        }
        try:
            return readers[opcode](ReadDataStream(io.BytesIO(body)))
        except Exception as exc:  # EndOfFile, struct.error, UnicodeDecodeError: a damaged record
            name = _OPCODE_NAMES[opcode]
            raise _Damaged(f"{name} record at offset {offset} is damaged ({exc!r}): it was ignored") from exc

    def _chunk_consistent(self, offset: int) -> bool:
        buf, size = self.buf, self.size
        if offset + 9 + _CHUNK_FIXED > size:
            return False
        length = struct.unpack_from("<Q", buf, offset + 1)[0]
        clen = struct.unpack_from("<I", buf, offset + 9 + _CHUNK_FIXED - 4)[0]
        head = _CHUNK_FIXED + clen + 8
        if clen > 16 or offset + 9 + head > size:
            return False
        records = struct.unpack_from("<Q", buf, offset + 9 + _CHUNK_FIXED + clen)[0]
        return head + records == length and offset + 9 + length <= size

    def _chunk(self, offset: int, body: memoryview) -> None:
        start, end, usize, crc, clen = struct.unpack_from("<QQQII", body, 0)
        compression = bytes(body[_CHUNK_FIXED : _CHUNK_FIXED + clen]).decode("ascii", "replace")
        data = body[_CHUNK_FIXED + clen + 8 :]
        span = f"messages (t = {start / 1e9:.6g} s to {end / 1e9:.6g} s by its header) were"
        try:
            if compression == "zstd":
                import zstandard

                raw = zstandard.ZstdDecompressor().decompress(data, max_output_size=usize)
            elif compression == "lz4":
                import lz4.frame

                raw = lz4.frame.decompress(data)
            elif compression == "":
                raw = bytes(data)
            else:
                raise _Damaged(f"chunk at offset {offset} has unknown compression {compression!r}: {span} dropped")
        except _Damaged:
            raise
        except Exception as exc:
            raise _Damaged(f"chunk at offset {offset} could not be decompressed ({exc}): its {span} dropped") from exc
        if crc == 0:
            self.unvalidated_chunks += 1
        else:
            computed = zlib.crc32(raw)
            if computed != crc:
                raise _Damaged(
                    f"chunk at offset {offset} failed CRC check (stored {crc:#010x}, "
                    f"computed {computed:#010x}): its {span} dropped"
                )
        if len(raw) != usize:
            self.damaged = True
            self.problems.append(f"chunk at offset {offset} holds {len(raw)} bytes, its header says {usize}")
        found: dict[int, list] = {}
        schemas, channels = [], []
        view = memoryview(raw)
        pos, n = 0, len(raw)
        times = []
        while pos < n:
            if n - pos < 9:
                raise _Damaged(f"chunk at offset {offset} ends inside a record although its CRC passed: dropped")
            opcode, length = struct.unpack_from("<BQ", view, pos)
            stop = pos + 9 + length
            if stop > n:
                raise _Damaged(f"chunk at offset {offset} ends inside a record although its CRC passed: dropped")
            if opcode == Opcode.MESSAGE:
                if length < 22:
                    raise _Damaged(f"chunk at offset {offset} holds a message record too short to parse: dropped")
                _, _, channel, seq, log_time, _ = _MESSAGE_HEAD.unpack_from(view, pos)
                found.setdefault(channel, []).append((seq, log_time, view[pos + 31 : stop]))
                times.append(log_time)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                record = self._parse(opcode, offset, view[pos + 9 : stop])
                (schemas if opcode == Opcode.SCHEMA else channels).append(record)
            pos = stop
        for s in schemas:
            self.schemas.setdefault(s.id, s)
        for c in channels:
            self.channels.setdefault(c.id, c)
        for channel, items in found.items():
            self.messages.setdefault(channel, []).extend(items)
        if times and (min(times) != start or max(times) != end):
            self.damaged = True
            self.problems.append(
                f"chunk at offset {offset}: its header gives t = {start / 1e9:.6g} .. {end / 1e9:.6g} s, "
                f"its messages t = {min(times) / 1e9:.6g} .. {max(times) / 1e9:.6g} s (damaged header; "
                "the messages passed the CRC check and were kept)"
            )

    def _message(self, offset: int, body: memoryview) -> None:
        if len(body) < 22:
            raise _Damaged(f"message record at offset {offset} is too short: ignored")
        channel, seq, log_time, _ = struct.unpack_from("<HIQQ", body, 0)
        self.messages.setdefault(channel, []).append((seq, log_time, body[22:]))

    def _check_data_crc(self, offset: int, body: memoryview) -> None:
        if len(body) < 4:
            return
        stored = struct.unpack_from("<I", body, 0)[0]
        if stored == 0:
            return
        computed = zlib.crc32(self.buf[:offset])
        if computed != stored:
            if self.lost or self.damaged:
                why = "expected after the damage above; records without a CRC of their own (metadata, indexes) may be damaged too"
            else:
                why = (
                    "a record without a CRC of its own (metadata, message index) is damaged; the chunks "
                    "passed their CRC checks, so the samples are intact, but metadata may be wrong"
                )
            self.damaged = True
            self.problems.append(f"data section CRC check failed (stored {stored:#010x}, computed {computed:#010x}): {why}")

    # -- damage and truncation ---------------------------------------------------------------
    def _cut(self, offset: int, what: str, present: int, needed: int) -> None:
        self.lost = True
        lost = ""
        if what.startswith("chunk") and present >= 9 + 16:
            start, end = struct.unpack_from("<QQ", self.buf, offset + 9)
            lost = f"; its messages from t = {start / 1e9:.6g} s to {end / 1e9:.6g} s are lost"
        self.end_note = len(self.problems)
        self.problems.append(
            f"file ends inside a {what} at offset {offset} ({present} of {needed} bytes present): the writer did not finish{lost}"
        )

    def _resync(self, bad: int, after: int) -> int | None:
        """Start of the first intact-looking record after ``after`` (the last record read).

        ``bad`` is where parsing failed. The search starts right after the last good record,
        not at ``bad``, because it may have been that record's length that was damaged.
        Candidates are chunks, our attachment, our summary/abort metadata and the footer.
        """
        self.lost = True
        buf, size = self.buf, self.size

        def first(pattern: bytes, start_of):
            pos = after
            while (pos := buf.find(pattern, pos + 1)) >= 0:
                start = start_of(pos)
                if start is not None and after < start and self._plausible(start):
                    return start
            return None

        def attachment_start(pos):
            # media type length at start + 29 + len(name); name length at start + 25
            for name_len in range(0, min(pos - after, 4096)):
                start = pos - 29 - name_len
                if start > after and struct.unpack_from("<I", buf, start + 25)[0] == name_len:
                    if buf[start] == Opcode.ATTACHMENT:
                        return start
            return None

        candidates = [
            first(b"\x04\x00\x00\x00zstd", lambda pos: pos - (9 + _CHUNK_FIXED - 4)),
            first(struct.pack("<I", len(SCENARIO_MEDIA_TYPE)) + SCENARIO_MEDIA_TYPE.encode(), attachment_start),
        ]
        for name in (SUMMARY_METADATA, ABORT_METADATA):
            candidates.append(first(struct.pack("<I", len(name)) + name.encode(), lambda pos: pos - 9))
        footer = size - 8 - 29
        if self.ends_with_magic and footer > after and buf[footer] == Opcode.FOOTER:
            candidates.append(footer)
        target = min((c for c in candidates if c is not None), default=None)
        if target is None:
            self.problems.append(
                f"bytes from offset {bad} to the end ({size - bad} bytes) could not be parsed (damaged): their data were dropped"
            )
        elif target > bad:
            self.problems.append(
                f"bytes {bad} to {target} could not be parsed (damaged record): their data were dropped; "
                f"reading resumed at offset {target}"
            )
        else:
            self.problems.append(
                f"the record at offset {after} has a damaged length (at offset {bad}, where it claims to "
                f"end, no record starts): reading resumed at offset {target}"
            )
        return target

    def _plausible(self, start: int) -> bool:
        """A known record whose length fits in the file (and, for a chunk, matches its fields)."""
        if start + 9 > self.size:
            return False
        opcode, length = struct.unpack_from("<BQ", self.buf, start)
        if opcode not in _OPCODE_NAMES or start + 9 + length > self.size:
            return False
        return opcode != Opcode.CHUNK or self._chunk_consistent(start)


class _Damaged(Exception):
    pass


def _empty_result(nodes, bearing_nodes, status: str, message: str) -> SimulationResult:
    def a(*shape):
        return np.zeros(shape, dtype=np.float64)

    motion = [NodeMotion(*(a(0, len(nodes)) for _ in NODE_VARIABLES)) for _ in range(2)]
    return SimulationResult(
        a(0), a(0), a(0), a(0), motion[0], motion[1], a(0, len(bearing_nodes)), a(0, len(bearing_nodes)),
        tuple(nodes), tuple(bearing_nodes), status, message,
    )  # fmt: skip


def read_run(path: str | os.PathLike) -> ReplayedRun:
    """Read a run written by :class:`RunRecorder`, as far as it is intact.

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file. It may be cut short (killed writer, truncated copy) or damaged.

    Returns
    -------
    ReplayedRun
        The samples of every intact chunk, with what was lost in ``problems``.

    Raises
    ------
    RunFormatError
        The file is not MCAP, not a rotorsim run, or its messages do not have the RotorState
        layout (a different writer or version).

    Notes
    -----
    The records are scanned from the start (the summary section that a seeking reader needs
    is missing when the writer was killed). Chunks that fail their CRC are dropped and
    reported, damaged stretches are skipped up to the next intact chunk.
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        head = f.read(8)
        if head != _MAGIC[: len(head)]:
            raise RunFormatError(f"{path} is not an MCAP file (it starts with {head!r})")
        if size < 8 + 9:
            problem = (
                f"file ends after {size} bytes, before the first record: nothing was recorded "
                "(the writer did not get started or the file was cut short)"
            )
            empty = _empty_result((), (), "failed", problem)
            return ReplayedRun(empty, {}, None, "", "", False, [problem])
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            scan = _Scan(mm, size)
            scan.run()
            return _assemble(scan, path)


def _assemble(scan: _Scan, path: str) -> ReplayedRun:
    problems = scan.problems
    metadata = scan.metadata.get(RUN_METADATA)
    if metadata is None:
        problems.append(f"no {RUN_METADATA!r} metadata record: run description lost")
        metadata = {}
    summary = None
    if SUMMARY_METADATA in scan.metadata:
        summary = {}
        for key, text in scan.metadata[SUMMARY_METADATA].items():
            try:
                summary[key] = json.loads(text)
            except ValueError:
                summary[key] = text
    aborted = scan.metadata.get(ABORT_METADATA)
    if aborted is not None:
        problems.append(f"the run did not finish: {aborted.get('reason', 'no reason given')} (no summary record)")
    elif summary is None and scan.closed:
        problems.append("the file was closed without a summary record: the run did not finish")
    scenario = next((a for a in scan.attachments if a.media_type == SCENARIO_MEDIA_TYPE), None)
    if scenario is None:
        problems.append("the scenario attachment is missing")

    # which channel, which layout
    topic_ids = [cid for cid, c in scan.channels.items() if c.topic == TOPIC]
    others = {cid: len(m) for cid, m in scan.messages.items() if cid not in topic_ids}
    if topic_ids:
        channel_id = topic_ids[0]
        channel = scan.channels[channel_id]
        schema = scan.schemas.get(channel.schema_id)
        if channel.message_encoding != "protobuf" or (
            schema is not None and (schema.name != SCHEMA_NAME or schema.encoding != "protobuf")
        ):
            found = f"{channel.message_encoding} / {schema.name if schema else '?'}"
            raise RunFormatError(f"{path}: channel {TOPIC} carries {found}, not protobuf {SCHEMA_NAME}")
        if schema is None:
            problems.append(f"the schema record of {TOPIC} was lost; messages decoded by their checked layout")
    elif len(others) == 1 and RUN_METADATA in scan.metadata:
        channel_id = next(iter(others))
        problems.append(f"the channel record of {TOPIC} was lost; channel {channel_id} messages decoded by their layout")
    elif scan.messages:
        raise RunFormatError(f"{path}: no {TOPIC} channel; this is not a rotorsim run")
    else:
        channel_id = None
    for cid, count in others.items():
        if cid != channel_id:
            problems.append(f"{count} messages on channel {cid} (not {TOPIC}) were ignored")

    nodes = bearing_nodes = None
    for source in (metadata, scan.channels.get(channel_id).metadata if channel_id in scan.channels else {}):
        try:
            nodes = tuple(json.loads(source["nodes"]))
            bearing_nodes = tuple(json.loads(source["bearing_nodes"]))
            break
        except (KeyError, ValueError, TypeError):
            continue
    items = scan.messages.get(channel_id, [])
    if nodes is None:
        if items:
            nodes, bearing_nodes = _layout_from_message(bytes(items[0][2]))
            problems.append("recorded nodes taken from the first message (run metadata lost)")
        else:
            nodes, bearing_nodes = (), ()

    status = "failed"
    message = problems[0] if problems else "recording ended without a summary"
    if summary is not None:
        status = str(summary.get("status", "ok"))
        message = str(summary.get("message", ""))
    if not items:
        result = _empty_result(nodes, bearing_nodes, status, message)
    else:
        result = _decode(items, nodes, bearing_nodes, status, message, path, problems, scan)

    if summary is not None and "recorded_samples" in summary:
        try:
            written = int(summary["recorded_samples"])
        except (TypeError, ValueError):
            written = None
        if written is not None and written != result.samples:
            problems.append(f"the writer recorded {written} samples, {result.samples} were recovered")
            scan.lost = True
    if scan.unvalidated_chunks:
        problems.append(f"{scan.unvalidated_chunks} chunks carry no CRC and could not be validated")
    recovered = f"{result.samples} samples recovered" + (f" up to t = {result.t[-1]:.6g} s" if result.samples else "")
    if scan.end_note is not None:
        problems[scan.end_note] += f"; {recovered}"
    elif problems:
        problems.append(recovered)
    complete = scan.closed and summary is not None and aborted is None and not (scan.lost or scan.damaged)
    return ReplayedRun(
        result=result,
        metadata=dict(metadata),
        summary=summary,
        scenario_name=scenario.name if scenario else "",
        scenario_text=scenario.data.decode("utf-8", "replace") if scenario else "",
        complete=complete,
        problems=list(problems),
    )


def _layout_from_message(data: bytes) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Node and bearing numbers of one message, parsed by the official protobuf decoder."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for fd in descriptor_pb2.FileDescriptorSet.FromString(descriptor_set()).file:
        pool.Add(fd)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(SCHEMA_NAME))
    msg = cls.FromString(data)
    return tuple(n.node for n in msg.nodes), tuple(b.node for b in msg.bearings)


def _decode(items, nodes, bearing_nodes, status, message, path, problems, scan) -> SimulationResult:
    layout = _Layout(tuple(nodes), tuple(bearing_nodes))
    seq = np.fromiter((s for s, _, _ in items), dtype=np.int64, count=len(items))
    log_time = np.fromiter((lt for _, lt, _ in items), dtype=np.int64, count=len(items))

    def where(i):
        return f"{path}: message {int(seq[i])} (log time {int(log_time[i])} ns)"

    for i, (_, _, data) in enumerate(items):
        if len(data) != layout.size:
            raise RunFormatError(
                f"{where(i)} is {len(data)} bytes long; the RotorState layout for {len(nodes)} nodes and "
                f"{len(bearing_nodes)} bearings is {layout.size} bytes"
            )
    raw = np.frombuffer(b"".join(data for _, _, data in items), dtype=np.uint8).reshape(len(items), layout.size)
    layout.check(raw, where)
    if np.any(np.diff(log_time) <= 0):
        problems.append("messages are not in strictly increasing log time; they were sorted")
        order = np.argsort(log_time, kind="stable")
        raw, seq, log_time = raw[order], seq[order], log_time[order]
    values = layout.decode(raw)
    t = values["t"]
    if not np.array_equal(np.rint(t * 1e9).astype(np.int64), log_time):
        problems.append("some log times differ from round(t·1e9): the file was not written by RunRecorder")
    step = np.diff(seq) % 2**32
    gaps = np.flatnonzero(step != 1)
    if seq[0] != 0:
        problems.append(f"samples 0 to {int(seq[0]) - 1} are missing (before t = {t[0]:.6g} s)")
        scan.lost = True
    for g in gaps[:20]:
        problems.append(
            f"samples {int(seq[g]) + 1} to {int(seq[g + 1]) - 1} are missing (between t = {t[g]:.6g} s and t = {t[g + 1]:.6g} s)"
        )
    if gaps.size > 20:
        problems.append(f"... and {gaps.size - 20} more gaps")
    if gaps.size:
        scan.lost = True
    stationary = NodeMotion(*(values[name] for name in NODE_VARIABLES))
    rotating = NodeMotion(*(values[name + _ROT] for name in NODE_VARIABLES))
    return SimulationResult(
        t=t,
        speed=values["speed"],
        angle=values["angle"],
        acceleration=values["acceleration"],
        stationary=stationary,
        rotating=rotating,
        bearing_fy=values["bearing_fy"],
        bearing_fz=values["bearing_fz"],
        nodes=tuple(nodes),
        bearing_nodes=tuple(bearing_nodes),
        status=status,
        message=message,
    )


# ----------------------------------------------------------------------------------------------
# Exports


def csv_columns(nodes: tuple[int, ...], bearing_nodes: tuple[int, ...]) -> list[str]:
    """Column names of :func:`export_csv`: scalars, stationary then rotating node fields, bearings."""
    columns = list(VARIABLES)
    for suffix in ("", _ROT):
        columns += [f"{name}{suffix}_{node}" for node in nodes for name in NODE_VARIABLES]
    columns += [f"{name}_{node}" for node in bearing_nodes for name in BEARING_VARIABLES]
    return columns


def export_csv(run: ReplayedRun | SimulationResult, path: str | os.PathLike) -> None:
    """Write one row per sample, with a header line of :func:`csv_columns`.

    Values are written with 17 significant digits, so they read back to the same float64. SI
    units as in :mod:`rotorsim.results`.
    """
    result = run.result if isinstance(run, ReplayedRun) else run
    blocks = [getattr(result, name)[:, None] for name in VARIABLES]
    for motion in (result.stationary, result.rotating):
        stacked = np.stack([getattr(motion, name) for name in NODE_VARIABLES], axis=-1)  # (k, nodes, vars)
        blocks.append(stacked.reshape(result.samples, -1))
    stacked = np.stack([getattr(result, "bearing_" + name) for name in BEARING_VARIABLES], axis=-1)
    blocks.append(stacked.reshape(result.samples, -1))
    table = np.hstack(blocks) if result.samples else np.zeros((0, len(csv_columns(result.nodes, result.bearing_nodes))))
    header = ",".join(csv_columns(result.nodes, result.bearing_nodes))
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        np.savetxt(f, table, fmt="%.17g", delimiter=",", header=header, comments="")


def summarize(replayed: ReplayedRun) -> dict:
    """Short description of a replayed run for ``rotorsim replay``.

    ``status`` is the summary's status, or ``"incomplete"`` when the run did not finish.
    """
    result = replayed.result
    return {
        "scenario_name": replayed.scenario_name,
        "status": result.status if replayed.summary is not None else "incomplete",
        "samples": result.samples,
        "t_start": float(result.t[0]) if result.samples else None,
        "t_end": float(result.t[-1]) if result.samples else None,
        "complete": replayed.complete,
        "problems": list(replayed.problems),
    }
