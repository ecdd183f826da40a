"""The results table of a sweep: Parquet parts written as cases finish, one table at the end.

``DIR/parts/part-*.parquet`` receive the rows of finished cases as they arrive (a row is
on disk at most :data:`FLUSH_S` seconds after its case finished), each part written to a
temporary name and renamed, so a part on disk is always whole: a sweep killed at any moment keeps
every case of every part written.  ``DIR/results.parquet`` is the consolidated table, one
row per case of the sweep in case order, written at the end of a run (also an
interrupted one) and by ``--resume``; rows are matched to cases by the case's content
hash, and where a hash has several rows (a case re-run) the last written wins.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

#: Seconds between parts while rows arrive; a killed driver loses at most this much.
FLUSH_S = 1.0
#: Rows per part at most.
FLUSH_ROWS = 2000

RESULTS = "results.parquet"
FIRST = ("case", "hash")
STATUS = ("status", "error")
LAST = ("wall_s", "cpu_s")


def _pa():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - the sweep extra is missing
        raise ImportError('sweeps need pyarrow and dask: pip install "rotorsim[sweep]"') from None
    return pa, pq


def columns_in_order(rows: list[dict], keys: tuple[str, ...] = ()) -> list[str]:
    """case, hash, the varied keys, status, error, the summary numbers (first seen first), wall_s."""
    if not keys and rows and "hash" in rows[0] and "status" in rows[0]:  # a table read back: keys as stored
        first = list(rows[0])
        keys = tuple(first[first.index("hash") + 1 : first.index("status")])
    seen: dict[str, None] = {}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    head = [k for k in (*FIRST, *keys, *STATUS) if k in seen or k in FIRST + STATUS]
    tail = [k for k in LAST if k in seen]
    return head + [k for k in seen if k not in head and k not in tail] + tail


def to_table(rows: list[dict], keys: tuple[str, ...] = ()):
    """Rows (dicts) → a pyarrow Table; missing numbers are nulls."""
    pa, _ = _pa()
    cols = columns_in_order(rows, keys)
    return pa.table({c: pa.array([r.get(c) for r in rows]) for c in cols})


def _write_atomic(table, path: Path) -> None:
    _, pq = _pa()
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


class ResultStore:
    """The rows of a sweep in ``out_dir``: appended in parts, read back, consolidated."""

    def __init__(self, out_dir: str | os.PathLike, keys: tuple[str, ...] = ()):
        self.dir = Path(out_dir)
        self.parts = self.dir / "parts"
        self.keys = keys
        self.pending: list[dict] = []
        self.seq = 0
        self.lock = threading.Lock()
        self.timer: threading.Timer | None = None

    def has_results(self) -> bool:
        return (self.dir / RESULTS).exists() or any(self.parts.glob("part-*.parquet"))

    def add(self, row: dict) -> None:
        """Queue one finished case; it is on disk within :data:`FLUSH_S` seconds (a timer thread)."""
        with self.lock:
            self.pending.append(row)
            full = len(self.pending) >= FLUSH_ROWS
            if not full and self.timer is None:
                self.timer = threading.Timer(FLUSH_S, self.flush)
                self.timer.daemon = True
                self.timer.start()
        if full:
            self.flush()

    def flush(self) -> None:
        """Write the queued rows as one part."""
        with self.lock:
            if self.timer is not None:
                self.timer.cancel()
                self.timer = None
            if not self.pending:
                return
            self.parts.mkdir(parents=True, exist_ok=True)
            self.seq += 1
            name = f"part-{time.time_ns():020d}-{os.getpid()}-{self.seq:06d}.parquet"
            _write_atomic(to_table(self.pending, self.keys), self.parts / name)
            self.pending = []

    def _files(self) -> list[Path]:
        """The consolidated table first, then the parts in the order they were written."""
        files = [self.dir / RESULTS] if (self.dir / RESULTS).exists() else []
        return files + sorted(self.parts.glob("part-*.parquet"))

    def read_rows(self) -> dict[str, dict]:
        """Every row on disk by case hash (the last written where a hash has several)."""
        _, pq = _pa()
        out: dict[str, dict] = {}
        for f in self._files():
            for r in pq.read_table(f).to_pylist():
                out[r["hash"]] = {k: v for k, v in r.items() if v is not None}
        return out

    def consolidate(self, hashes: list[str] | None = None) -> Path | None:
        """Write ``results.parquet``: one row per case (by ``hashes``, in case order), then drop the parts.

        Rows on disk whose hash is not among ``hashes`` (a case of an earlier version of the
        sweep file) are moved to ``stale.parquet`` rather than lost.  ``hashes`` None keeps
        every row, in case order.
        """
        self.flush()
        files = self._files()
        if not files:
            return None
        rows = self.read_rows()
        if hashes is None:
            table_rows = sorted(rows.values(), key=lambda r: r["case"])
        else:
            index = {h: i for i, h in enumerate(hashes)}
            table_rows = sorted((dict(r, case=index[h]) for h, r in rows.items() if h in index), key=lambda r: r["case"])
            stale = [r for h, r in rows.items() if h not in index]
            if stale:
                old = []
                if (self.dir / "stale.parquet").exists():
                    _, pq = _pa()
                    old = pq.read_table(self.dir / "stale.parquet").to_pylist()
                _write_atomic(to_table(old + stale, self.keys), self.dir / "stale.parquet")
        _write_atomic(to_table(table_rows, self.keys), self.dir / RESULTS)
        for f in files:
            if f.parent == self.parts:
                f.unlink(missing_ok=True)
        return self.dir / RESULTS


def read_results(path: str | os.PathLike):
    """The results of a sweep as a pyarrow Table: a ``results.parquet`` file, or a sweep folder.

    A folder's parts (of a sweep still running or killed) are included, case by case the
    last row written, in case order.
    """
    path = Path(path)
    if path.is_file():
        _, pq = _pa()
        return pq.read_table(path)
    store = ResultStore(path)
    if not store._files():
        raise FileNotFoundError(f"{path}: no sweep results here (expected {RESULTS} or parts/part-*.parquet)")
    return to_table(sorted(store.read_rows().values(), key=lambda r: r["case"]))
