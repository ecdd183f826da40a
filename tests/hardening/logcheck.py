"""What the mcap project's own readers make of a log, with every CRC validated.

Reference for the interrupt tests: a log must be valid for mcap's readers whatever stopped its
writer. Either it is closed (footer and closing magic), and then mcap's stream reader reads it
to the end with every CRC right, and the seeking reader's summary, if there is one, counts
exactly the messages and chunks that are there; or (SIGKILL, a full disk) it ends without a
footer, and then the stream reader reads whole records up to where the file ends, with no CRC
failure on the way.
"""

from __future__ import annotations

import io
import struct
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer, Message
from mcap.stream_reader import StreamReader


@dataclass(frozen=True)
class McapView:
    closed: bool  # footer and closing magic: read to the end
    messages: int  # messages the stream reader returned (all of them, or those of the whole chunks)
    summary_messages: int | None  # the summary's message count (None: no summary)
    summary_chunks: int | None


def mcap_view(path) -> McapView:
    """Read ``path`` with mcap's stream reader and, if it is closed, its seeking reader (CRCs on).

    Raises AssertionError for anything a valid log cannot do: a CRC that fails, a summary
    whose counts disagree with the records, bytes after the closing magic.
    """
    data = Path(path).read_bytes()
    messages = chunks = 0
    footer = None
    try:
        for record in StreamReader(io.BytesIO(data), validate_crcs=True, emit_chunks=False).records:
            if isinstance(record, Message):
                messages += 1
            elif isinstance(record, Footer):
                footer = record
    except (EndOfFile, struct.error):  # where a killed writer's file ends (struct.error: inside a record head)
        pass
    if footer is None:
        return McapView(False, messages, None, None)
    for record in StreamReader(io.BytesIO(data), validate_crcs=True, emit_chunks=True).records:
        chunks += isinstance(record, Chunk)
        if isinstance(record, DataEnd):
            assert record.data_section_crc != 0, "the data-section CRC is off"
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        if summary is None:
            return McapView(True, messages, None, None)
        indexed = sum(1 for _ in reader.iter_messages(log_time_order=False))
    stats = summary.statistics
    assert stats.message_count == messages == indexed, (stats.message_count, messages, indexed)
    assert sum(stats.channel_message_counts.values()) == messages, stats.channel_message_counts
    assert stats.chunk_count == len(summary.chunk_indexes) == chunks, (stats.chunk_count, len(summary.chunk_indexes), chunks)
    return McapView(True, messages, stats.message_count, stats.chunk_count)
