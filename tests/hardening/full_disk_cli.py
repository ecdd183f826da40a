"""``python tests/hardening/full_disk_cli.py N_BYTES rotorsim-args...``: the rotorsim command line
with a disk that holds only N_BYTES of the MCAP log (ENOSPC), no LD_PRELOAD needed.

Writes to the log's file descriptor fail with ``OSError(ENOSPC)`` once the file would grow
beyond N_BYTES (the bytes that fit are written, as a real full disk does); cutting the file
back frees the room again, as on a real disk. Everything else is the real CLI.
"""

from __future__ import annotations

import errno
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from rotorsim import cli  # noqa: E402
from rotorsim.mcaplog import writer  # noqa: E402


def main() -> int:
    budget = int(sys.argv[1])
    real_write = writer._FileSink.write

    def write(self, data) -> None:
        room = budget - self.position()
        if room < len(data):
            real_write(self, bytes(data[: max(room, 0)]))
            raise OSError(errno.ENOSPC, "No space left on device")
        real_write(self, data)

    writer._FileSink.write = write
    return cli.main(sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
