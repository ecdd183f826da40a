"""Reading a run log back into a :class:`~rotorsim.results.SimulationResult`.

An intact file (footer, closing magic, every CRC right, a summary that agrees with the data)
is read by the mcap project's own stream reader with CRC validation
(:class:`mcap.stream_reader.StreamReader`), so that rotorsim accepts as intact exactly what
other MCAP readers accept. Anything else (a killed writer, a file cut short, a damaged byte, a
summary that disagrees with the records) is read by rotorsim's scanner
(:mod:`rotorsim.mcaplog.recovery`), which recovers every intact chunk and says what was lost.
Files that are not regular files, and files without a single rotorsim record, are refused
with one line.
"""

from __future__ import annotations

import json
import mmap
import os
import stat
import zlib
from dataclasses import dataclass, field

import numpy as np
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, ChunkIndex, Footer, Message, Metadata, Schema, Statistics

from rotorsim.results import NODE_VARIABLES, NodeMotion, SimulationResult

from .recovery import Contents, Scan
from .schema import (
    ABORT_METADATA,
    MAGIC,
    ROT,
    RUN_METADATA,
    SCENARIO_MEDIA_TYPE,
    SCHEMA_NAME,
    SUMMARY_METADATA,
    TOPIC,
    Layout,
    RunFormatError,
    descriptor_set,
)

__all__ = ["ReplayedRun", "read_run"]

_FOOTER_SIZE = 9 + 8 + 8 + 4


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


def read_run(path: str | os.PathLike) -> ReplayedRun:
    """Read a run written by :class:`~rotorsim.mcaplog.RunRecorder`, as far as it is intact.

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
        The path is not a regular file (a FIFO, a directory, ...), the file is not MCAP, holds
        no rotorsim record (empty, only the magic or the header), is not a rotorsim run, or its
        messages do not have the RotorState layout (a different writer or version).

    Notes
    -----
    mcap's stream reader reads the file first, with every CRC validated; if it fails, or the
    summary disagrees with the records, the records are scanned from the start
    (:mod:`~rotorsim.mcaplog.recovery`): chunks that fail their CRC are dropped and reported,
    damaged stretches are skipped up to the next intact chunk.
    """
    path = os.fspath(path)
    try:  # O_NONBLOCK: opening a FIFO must not wait for a writer
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise RunFormatError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise RunFormatError(f"{path}: is {_kind(st.st_mode)}, not an MCAP file; replay reads regular files only")
    with open(fd, "rb", closefd=True) as f:
        size = st.st_size
        head = f.read(8)
        if size == 0:
            raise RunFormatError(f"{path}: is empty: no record to replay (the writer did not get started)")
        if head != MAGIC[: len(head)]:
            raise RunFormatError(f"{path}: is not an MCAP file (it starts with {head!r})")
        if size < 8 + 9:
            raise RunFormatError(
                f"{path}: ends after {size} bytes, before the first record: no record to replay "
                "(the writer did not get started or the file was cut short)"
            )
        contents, lie = _read_intact(f, size)
        if contents is None:
            with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
                scan = Scan(mm, size)
                if lie:
                    scan.problems.append(lie)
                    scan.damaged = True
                scan.run()
                return _assemble(scan, path)
        return _assemble(contents, path)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):  # fmt: skip
        if test(mode):
            return name
    return "not a regular file"


def _read_intact(f, size: int) -> tuple[Contents | None, str]:
    """The records of ``f`` as mcap's stream reader (CRCs on) gives them, if the file is intact.

    Returns ``(None, "")`` if the reader fails (no footer, a CRC, a cut), ``(None, why)`` if it
    reads the file but the summary section disagrees with the records or fails its CRC.
    """
    from mcap.stream_reader import StreamReader

    contents = Contents()
    statistics = None
    footer = None
    chunk_indexes = 0
    records = {"metadata": 0, "attachments": 0}
    # Without the closing magic and a footer before it the stream reader must fail at the end:
    # go straight to the scanner rather than read the file twice.
    if size < 2 * len(MAGIC) + _FOOTER_SIZE:
        return None, ""
    f.seek(size - len(MAGIC) - _FOOTER_SIZE)
    tail = f.read(_FOOTER_SIZE + len(MAGIC))
    if tail[0] != Opcode.FOOTER or tail[-len(MAGIC) :] != MAGIC:
        return None, ""
    f.seek(0)
    try:
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, Message):
                contents.messages.setdefault(record.channel_id, []).append((record.sequence, record.log_time, record.data))
            elif isinstance(record, Schema):
                contents.schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                contents.channels.setdefault(record.id, record)
            elif isinstance(record, Metadata):
                records["metadata"] += 1
                contents.add_metadata(record.name, record.metadata, None)
            elif isinstance(record, Attachment):
                records["attachments"] += 1
                contents.attachments.append(record)
            elif isinstance(record, Statistics):
                statistics = record
            elif isinstance(record, ChunkIndex):
                chunk_indexes += 1
            elif isinstance(record, Footer):
                footer = record
    except Exception:  # EndOfFile, CRCValidationError, InvalidMagic, McapError, struct.error, ...: not intact
        return None, ""
    if footer is None or f.tell() != size:
        return None, ""
    # The summary CRC covers the summary section and the footer's fields before it.
    footer_at = size - len(MAGIC) - _FOOTER_SIZE
    if footer.summary_crc:
        f.seek(footer.summary_start or footer_at)
        covered = f.read(footer_at + _FOOTER_SIZE - 4 - (footer.summary_start or footer_at))
        if zlib.crc32(covered) != footer.summary_crc:
            return None, "the summary section failed its CRC check: it was ignored"
    if statistics is not None:
        counts = {cid: len(items) for cid, items in contents.messages.items()}
        found = {
            "messages": (statistics.message_count, sum(counts.values())),
            "metadata records": (statistics.metadata_count, records["metadata"]),
            "attachments": (statistics.attachment_count, records["attachments"]),
            "chunks": (statistics.chunk_count, chunk_indexes),
        }
        for cid in {**counts, **statistics.channel_message_counts}:
            found[f"messages on channel {cid}"] = (statistics.channel_message_counts.get(cid, 0), counts.get(cid, 0))
        for what, (says, holds) in found.items():
            if what == "chunks" and not chunk_indexes:
                continue  # chunk indexes are optional
            if says != holds:
                return None, f"the summary section says {says} {what}, the file holds {holds}: the summary was ignored"
    contents.closed = True
    return contents, ""


def _assemble(scan: Contents, path: str) -> ReplayedRun:
    problems = scan.problems
    if RUN_METADATA not in scan.metadata and not any(scan.messages.values()):
        why = f" ({problems[0]})" if problems else ""
        raise RunFormatError(f"{path}: holds no rotorsim record (no run description, no sample){why}: nothing to replay")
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
        try:  # both lists or neither: a damaged entry must not leave one half set
            found = tuple(int(n) for n in json.loads(source["nodes"]))
            found_bearings = tuple(int(n) for n in json.loads(source["bearing_nodes"]))
        except (KeyError, ValueError, TypeError):
            continue
        nodes, bearing_nodes = found, found_bearings
        break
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
    layout = Layout(tuple(nodes), tuple(bearing_nodes))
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
    rotating = NodeMotion(*(values[name + ROT] for name in NODE_VARIABLES))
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


def _empty_result(nodes, bearing_nodes, status: str, message: str) -> SimulationResult:
    def a(*shape):
        return np.zeros(shape, dtype=np.float64)

    motion = [NodeMotion(*(a(0, len(nodes)) for _ in NODE_VARIABLES)) for _ in range(2)]
    return SimulationResult(
        a(0), a(0), a(0), a(0), motion[0], motion[1], a(0, len(bearing_nodes)), a(0, len(bearing_nodes)),
        tuple(nodes), tuple(bearing_nodes), status, message,
    )  # fmt: skip
