"""Reading what is left of a damaged or unfinished run log: the record scanner.

:func:`rotorsim.mcaplog.read_run` reads an intact file with the mcap project's own reader;
only when that reader fails (the writer was killed, the file was cut short or a byte is
damaged) does it come here. The scan reads the records from the start (it does not trust the
summary section at the end, which a killed writer never writes), validates the CRCs, drops
chunks that fail, skips damaged stretches up to the next intact chunk, and lists what
happened in ``problems``.
"""

from __future__ import annotations

import io
import struct
import zlib

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Footer, Header, Metadata, Schema

from .schema import ABORT_METADATA, MAGIC, OPCODE_NAMES, SCENARIO_MEDIA_TYPE, SUMMARY_METADATA

__all__ = ["Contents", "Scan"]

_CHUNK_FIXED = 8 + 8 + 8 + 4 + 4  # start, end, uncompressed size, crc, compression length
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log time, publish time


class Contents:
    """What one reading pass found in a file: the records, and what went wrong, in words."""

    def __init__(self) -> None:
        self.problems: list[str] = []
        self.metadata: dict[str, dict[str, str]] = {}
        self.attachments: list[Attachment] = []
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.messages: dict[int, list[tuple[int, int, memoryview | bytes]]] = {}  # channel -> (seq, log time, data)
        self.closed = False  # footer followed by the closing magic
        self.lost = False  # some samples were dropped or cut off
        self.damaged = False  # some record failed a check, without losing samples
        self.end_note: int | None = None  # index in problems of the note on how the file ends
        self.unvalidated_chunks = 0

    def add_metadata(self, name: str, values: dict[str, str], offset: int | None) -> None:
        if name in self.metadata:
            self.damaged = True
            where = f" at offset {offset}" if offset is not None else ""
            self.problems.append(f"metadata record {name!r}{where} repeats; the first is used")
        else:
            self.metadata[name] = values


class Scan(Contents):
    """One pass over the records of an MCAP file, from the start."""

    def __init__(self, buf, size: int):
        super().__init__()
        self.buf = buf
        self.size = size
        self.ends_with_magic = size >= 16 and bytes(buf[size - 8 : size]) == MAGIC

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
            known = opcode in OPCODE_NAMES
            if known and end > size and not self.ends_with_magic:
                self._cut(offset, OPCODE_NAMES[opcode] + " record", size - offset, 9 + length)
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
                if tail == MAGIC and end + 8 == size:
                    self.closed = True
                elif tail == MAGIC:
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
                self.add_metadata(record.name, record.metadata, offset)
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
            name = OPCODE_NAMES[opcode]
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
        if opcode not in OPCODE_NAMES or start + 9 + length > self.size:
            return False
        return opcode != Opcode.CHUNK or self._chunk_consistent(start)


class _Damaged(Exception):
    pass
