"""``python tests/hardening/full_disk_cli.py N_BYTES rotorsim-args...``: the rotorsim command line
with a disk that is full after N_BYTES of the MCAP log (ENOSPC), no LD_PRELOAD needed.

The log's file object is replaced by one that writes the first N_BYTES to the real file and
then raises ``OSError(ENOSPC)``, as a full disk does; everything else is the real CLI.
"""

from __future__ import annotations

import errno
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from rotorsim import cli, mcaplog  # noqa: E402


class FullDisk:
    """A binary file that takes ``budget`` bytes and then fails like a full disk."""

    def __init__(self, path, budget: int):
        self.file = open(path, "wb")  # noqa: SIM115
        self.name = str(path)
        self.budget, self.written = budget, 0

    def write(self, data) -> int:
        room = self.budget - self.written
        if room < len(data):
            self.file.write(bytes(data[: max(room, 0)]))
            self.file.flush()
            self.written = self.budget
            raise OSError(errno.ENOSPC, "No space left on device")
        self.file.write(data)
        self.written += len(data)
        return len(data)

    def tell(self) -> int:
        return self.written

    def flush(self) -> None:
        self.file.flush()

    def close(self) -> None:
        self.file.close()


def main() -> int:
    budget = int(sys.argv[1])
    mcaplog.open = lambda path, mode="r", *a, **k: FullDisk(path, budget) if "w" in mode else open(path, mode, *a, **k)
    return cli.main(sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
