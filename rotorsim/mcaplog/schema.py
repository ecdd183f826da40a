"""The file layout of a rotorsim run log: names, the protobuf schema and its fixed byte layout.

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

The MCAP message records around them (opcode, length, channel, sequence, log and publish
time) have a fixed layout too: :meth:`Layout.records` builds a block of whole records at once.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np
from mcap.opcode import Opcode

from rotorsim import results
from rotorsim.results import BEARING_VARIABLES, NODE_VARIABLES, VARIABLES

TOPIC = "/rotor/state"
SCHEMA_NAME = "rotorsim.RotorState"
RUN_METADATA = "rotorsim.run"
SUMMARY_METADATA = "rotorsim.summary"
#: Written instead of the summary when the run ends by an exception or without ``finish``.
ABORT_METADATA = "rotorsim.aborted"
SCENARIO_MEDIA_TYPE = "application/toml"
#: Version of the file layout (schema, metadata keys); bump when the tables change.
FORMAT_VERSION = "1"
#: Uncompressed bytes of messages after which a chunk is written out.
CHUNK_SIZE = 64 * 1024
MAGIC = b"\x89MCAP0\r\n"
OPCODE_NAMES = {int(op): op.name.lower().replace("_", " ") for op in Opcode}

_PROTO_FILE = "rotorsim/rotor_state.proto"
ROT = results.ROT  # the rotating-frame column suffix, as in the CSV tables
#: RotorState fields after the scalars: field numbers len(VARIABLES)+1 and +2.
NODES_FIELD = "nodes"
BEARINGS_FIELD = "bearings"
#: Keys of the run metadata that the recorder fills in itself.
RESERVED_KEYS = (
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
#: Opcode, record length, channel id, sequence, log time, publish time: the head of a message record.
MESSAGE_HEAD = np.dtype(
    [("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")]
)


class RunFormatError(ValueError):
    """The file is not a rotorsim run, or a message does not have the RotorState layout."""


# ----------------------------------------------------------------------------------------------
# Schema and the fixed byte layout of a message


def _node_fields() -> tuple[str, ...]:
    return tuple(NODE_VARIABLES) + tuple(name + ROT for name in NODE_VARIABLES)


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
    add(state, 0, NODES_FIELD, n_scalar + 1, fdp.TYPE_MESSAGE, " recorded nodes", repeated=True,
        type_name=".rotorsim.Node")  # fmt: skip
    add(state, 0, BEARINGS_FIELD, n_scalar + 2, fdp.TYPE_MESSAGE, " bearings", repeated=True,
        type_name=".rotorsim.Bearing")  # fmt: skip

    node = proto.message_type.add(name="Node")
    comments.append(([4, 1], " Displacements of one node, stationary frame S then rotating frame R."))
    add(node, 1, "node", 1, fdp.TYPE_UINT32, " 1-based node number")
    number = 2
    for suffix, frame in (("", "stationary frame S"), (ROT, "rotating frame R")):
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


class Layout:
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
        #: A whole MCAP message record: its head, then the message.
        self.record_dtype = np.dtype([("head", MESSAGE_HEAD), ("data", "u1", (self.size,))])
        self.record_size = self.record_dtype.itemsize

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

    def records(self, values: dict[str, np.ndarray], channel: int, first_sequence: int, log_time: np.ndarray) -> np.ndarray:
        """MCAP message records of k samples, one row of :attr:`record_dtype` each.

        ``log_time = publish_time`` (ns); the sequence numbers count on from ``first_sequence``
        (modulo 2**32, their width in the record).
        """
        k = len(log_time)
        out = np.empty(k, self.record_dtype)
        head = out["head"]
        head["opcode"] = int(Opcode.MESSAGE)
        head["length"] = self.record_size - 9
        head["channel"] = channel
        head["sequence"] = (first_sequence + np.arange(k, dtype=np.int64)) & 0xFFFFFFFF
        head["log_time"] = log_time
        head["publish_time"] = log_time
        out["data"] = np.frombuffer(self.encode(values), np.uint8).reshape(k, self.size)
        return out

    @staticmethod
    def values(t, speed, angle, acceleration, stationary, rotating, bearing_fy, bearing_fz) -> dict:
        """The arguments of :meth:`rotorsim.mcaplog.RunRecorder.write_block`, keyed for :meth:`encode`."""
        out = {"t": t, "speed": speed, "angle": angle, "acceleration": acceleration}
        for name in NODE_VARIABLES:
            out[name] = getattr(stationary, name)
            out[name + ROT] = getattr(rotating, name)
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


def layout_metadata(nodes, bearing_nodes, flush_every_s: float, schema: bytes) -> dict[str, str]:
    """The recorder's part of the run metadata: format, layout, units and conventions."""
    units = {name: unit for name, (unit, _) in VARIABLES.items()}
    for suffix in ("", ROT):
        units.update({f"{NODES_FIELD}[].{name}{suffix}": unit for name, (unit, _) in NODE_VARIABLES.items()})
    units.update({f"{BEARINGS_FIELD}[].{name}": unit for name, (unit, _) in BEARING_VARIABLES.items()})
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


def to_json(value: Any) -> str:
    """``value`` as JSON text; numpy scalars and arrays become numbers and lists."""

    def default(v):
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (tuple, set, frozenset)):
            return list(v)
        return str(v)

    return json.dumps(value, default=default, ensure_ascii=False, allow_nan=True)


def node_tuple(values, what: str) -> tuple[int, ...]:
    """``values`` as a tuple of distinct 1-based node numbers that fit a uint32 field."""
    out = tuple(int(v) for v in values)
    if any(v < 1 or v >= 2**32 for v in out) or any(int(v) != v for v in values):
        raise ValueError(f"{what} must be 1-based node numbers, got {list(values)}")
    if len(set(out)) != len(out):
        raise ValueError(f"{what} must not repeat a node, got {list(out)}")
    return out
