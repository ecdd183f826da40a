"""Safe outputs: nothing already written is lost or mixed, whatever happens while writing.

Every file rotorsim writes goes through this module:

- **Finished-file exports** (CSV, PNG, FMU) are written to a temporary file in the target's
  folder, ``.NAME.partial.EXT``, and renamed onto ``NAME.EXT`` when complete
  (:class:`AtomicOutput`, :func:`save_figure`). An interrupted or failing export leaves the
  target as it was: absent, or the previous file. Only a SIGKILL can leave the temporary file
  behind; the next export of the same target takes it over.
- **Logs that grow while a run goes** (the MCAP log) are created at the path the user gave and
  written there (:func:`open_exclusive`); their own format keeps them readable (see
  :mod:`rotorsim.mcaplog`).
- **One writer per output.** The temporary file of an export, and a growing log, are held under
  an exclusive ``flock`` while written: a second writer of the same output fails at once with
  :class:`OutputBusy`, instead of mixing its bytes with the first one's.
- **Outputs never overwrite inputs**, compared by device and inode (a symlink or hard link to
  the input is the input): :class:`SameAsInput`.
- **No silent overwrites** where the caller says so: with ``force=False`` an existing target is
  an :class:`OutputExists` error. The command line passes ``--force``; library functions
  overwrite (atomically) unless the caller sets a policy.

The policy (``force``, and the files that are inputs) is set once per command with
:func:`output_policy` and applies to every output written inside it, so that functions deep
in the call tree (a plot's ``save_figure``) follow the command's ``--force`` without being
passed it.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import signal
import stat
import threading
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

try:
    import fcntl
except ImportError:  # Windows: no flock; outputs are still atomic, only the busy check is lost
    fcntl = None

__all__ = [
    "OutputError",
    "OutputExists",
    "OutputBusy",
    "SameAsInput",
    "output_policy",
    "AtomicOutput",
    "atomic_output",
    "save_figure",
    "open_exclusive",
    "check_output",
    "record_outcome",
    "outcomes",
    "deferred_signals",
    "partial_name",
]

PARTIAL = ".partial"


class OutputError(OSError):
    """An output that cannot be written safely; the message is one line naming the file."""

    def __init__(self, err: int, message: str, filename: str | os.PathLike | None = None):
        super().__init__(err, message)
        self.path = None if filename is None else os.fspath(filename)

    def __str__(self) -> str:
        return str(self.strerror)


class OutputExists(OutputError):
    """The target exists and overwriting was not asked for (``--force``)."""


class OutputBusy(OutputError):
    """Another process is writing the same output right now."""


class SameAsInput(OutputError):
    """The target is one of the command's input files."""


@dataclass(frozen=True)
class _Policy:
    force: bool = True
    inputs: tuple[str, ...] = ()
    outcomes: list[str] = field(default_factory=list)  # what the command has written, in words


_LIBRARY = _Policy()  # outside a command: overwrite (atomically), no inputs known
_POLICY: contextvars.ContextVar[_Policy | None] = contextvars.ContextVar("rotorsim_output_policy", default=None)


@contextlib.contextmanager
def output_policy(*, force: bool, inputs: Iterable[str | os.PathLike] = ()) -> Iterator[list[str]]:
    """Within the block, outputs refuse existing targets unless ``force``, and never touch ``inputs``.

    Yields the list that :func:`outcomes` reads (what the command has written, in words); it
    stays readable after the block, for a report made outside it.

    Parameters
    ----------
    force : bool
        Overwrite existing targets (the command line's ``--force``).
    inputs : iterable of path
        Files the command reads; an output that is one of them (same device and inode) is refused.
    """
    policy = _Policy(bool(force), tuple(os.fspath(p) for p in inputs if p is not None))
    token = _POLICY.set(policy)
    try:
        yield policy.outcomes
    finally:
        _POLICY.reset(token)


def record_outcome(text: str) -> None:
    """Note an output that is complete (``"run.csv was written"``), for :func:`outcomes`."""
    policy = _POLICY.get()
    if policy is not None:
        policy.outcomes.append(text)


def outcomes() -> list[str]:
    """What the current command has written so far (within :func:`output_policy`), in words."""
    policy = _POLICY.get()
    return list(policy.outcomes) if policy is not None else []


def _resolve(force: bool | None, inputs: Iterable | None) -> tuple[bool, tuple[str, ...]]:
    policy = _POLICY.get() or _LIBRARY
    force = policy.force if force is None else bool(force)
    given = tuple(os.fspath(p) for p in inputs) if inputs is not None else ()
    return force, policy.inputs + given


def _identity(st: os.stat_result) -> tuple[int, int]:
    return st.st_dev, st.st_ino


def _check_not_input(path: str, inputs: tuple[str, ...]) -> None:
    try:
        target = _identity(os.stat(path))
    except OSError:
        return  # does not exist (yet): cannot be an input
    for source in inputs:
        try:
            same = _identity(os.stat(source)) == target
        except OSError:
            continue
        if same:
            how = "" if os.path.abspath(source) == os.path.abspath(path) else f" (the same file as {source})"
            raise SameAsInput(
                errno.EEXIST,
                f"{path}: is an input of this command{how}; writing it would destroy it: choose another output",
                path,
            )


def check_output(path: str | os.PathLike, *, force: bool | None = None, inputs: Iterable | None = None) -> None:
    """Raise now what writing ``path`` would raise at its start (for a command's early check).

    Raises
    ------
    SameAsInput, OutputExists, OutputError
    """
    path = os.fspath(path)
    force, inputs = _resolve(force, inputs)
    _check_not_input(path, inputs)
    _check_target(path, force)


def partial_name(path: str | os.PathLike) -> str:
    """The temporary file an export of ``path`` is written to: ``DIR/.NAME.partial.EXT``."""
    path = os.fspath(path)
    folder, name = os.path.split(path)
    stem, ext = os.path.splitext(name)
    return os.path.join(folder, f".{stem}{PARTIAL}{ext}")


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _check_target(path: str, force: bool) -> bool:
    """Whether ``path`` exists; raise if it is not a regular file, or exists without ``force``."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    except OSError as exc:
        raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be written: {exc.strerror}", path) from None
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(errno.EISDIR, f"{path}: is {_kind(st.st_mode)}, not a file that can be written", path)
    if not force:
        raise OutputExists(errno.EEXIST, f"{path}: exists; give --force to overwrite it", path)
    return True


def _lock(fd: int, path: str, what: str) -> None:
    if fcntl is None:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise OutputBusy(
            errno.EBUSY, f"{path}: {what} is being written by another process; wait for it or choose another output", path
        ) from None
    except OSError:
        pass  # a file system without locks: writing still works, only the busy check is lost


def _same_file(fd: int, path: str) -> bool:
    try:
        return _identity(os.stat(path)) == _identity(os.fstat(fd))
    except OSError:
        return False


def _sync_folder(folder: str) -> None:
    try:
        dfd = os.open(folder or ".", os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)


@contextlib.contextmanager
def deferred_signals(signums: tuple[int, ...] | None = None) -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then act on the first that came.

    For the few steps that must not be cut in two (closing a log, publishing an export). Only
    the main thread can change signal handlers; elsewhere this does nothing (signals are run
    in the main thread anyway).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if signums is None:
        signums = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s is not None)
    caught: list[int] = []
    previous: dict[int, object] = {}
    holding = [True]

    def deliver(signum: int) -> None:
        handler = previous.get(signum)
        if callable(handler):
            handler(signum, None)
        elif handler in (signal.SIG_DFL, None):
            signal.signal(signum, signal.SIG_DFL)
            signal.raise_signal(signum)

    def hold(signum, frame):
        if holding[0]:
            caught.append(signum)
        else:  # the block is over but this handler is still installed (a signal cut the restoring short)
            deliver(signum)

    try:
        for s in signums:
            previous[s] = signal.signal(s, hold)
        yield
    finally:
        holding[0] = False
        for s, handler in previous.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        if caught:
            deliver(caught[0])


class AtomicOutput:
    """Write ``path`` through a locked temporary file in its folder, renamed when complete.

    Use as a context manager: the block writes :attr:`temporary` (a path with the target's
    extension); when the block ends normally the file is flushed to disk and renamed onto
    ``path``. If the block raises (an error, Ctrl-C, SIGTERM turned into an exception), the
    temporary file is removed and ``path`` is untouched; :attr:`outcome` then says what the
    user has: nothing, or the previous file.

    Parameters
    ----------
    path : path
        The target.
    force, inputs
        As in :func:`output_policy`; None takes the current policy.

    Raises
    ------
    SameAsInput, OutputExists, OutputBusy, OutputError
        Before anything is written. An ``OSError`` while writing (full disk, file-size limit)
        is re-raised as :class:`OutputError` naming the target and saying what was kept.
    """

    def __init__(self, path: str | os.PathLike, *, force: bool | None = None, inputs: Iterable | None = None):
        self.path = os.fspath(path)
        self.force, self.inputs = _resolve(force, inputs)
        self.temporary = partial_name(self.path)
        self.existed = False
        self.written = False
        self._fd: int | None = None

    @property
    def outcome(self) -> str:
        """What ``path`` holds, in words, for messages."""
        if self.written:
            return f"{self.path} was written"
        if self.existed:
            return f"{self.path} was not written; the previous {os.path.basename(self.path)} is kept"
        return f"{self.path} was not written; nothing was left in its place"

    def __enter__(self) -> AtomicOutput:
        _check_not_input(self.path, self.inputs)
        self.existed = _check_target(self.path, self.force)
        folder = os.path.dirname(self.path)
        if folder:
            os.makedirs(folder, exist_ok=True)
        try:
            # Opening and locking the temporary file are one step for SIGINT and SIGTERM: a signal
            # between the two (case 170 of the slow random interrupts) left a descriptor that
            # nothing closed and a ``.partial`` file that nothing removed. Holding signals costs no
            # promptness: nothing in the step waits (the lock is tried, never waited for).
            with deferred_signals():
                self._fd = self._open_temporary()
            # From here the temporary file is ours (locked): an interrupt discards it.
            os.ftruncate(self._fd, 0)  # a stale temporary file from a killed export
            # The target may have appeared since the check above (another writer finished).
            self.existed = _check_target(self.path, self.force)
        except BaseException:
            self._discard()
            raise
        return self

    def _open_temporary(self) -> int:
        """Open :attr:`temporary` and lock it; returns the descriptor of a file that is ours alone.

        A file that another writer holds is left as it is (:class:`OutputBusy`): only a file we
        hold the lock of is ever removed.
        """
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        for _ in range(3):
            try:
                fd = os.open(self.temporary, flags, 0o666)
            except OSError as exc:
                raise OutputError(exc.errno or errno.EIO, f"{self.path}: cannot be written: {exc.strerror}", self.path) from None
            try:
                _lock(fd, self.path, "it")
                if _same_file(fd, self.temporary) and os.fstat(fd).st_nlink == 1:
                    return fd
                if _same_file(fd, self.temporary):  # a SIGKILL between link and unlink: it is the target too
                    with contextlib.suppress(OSError):
                        os.unlink(self.temporary)
            except BaseException:
                os.close(fd)
                raise
            # Renamed away by a writer that finished between our open and our lock, or unlinked
            # above: take a fresh one.
            os.close(fd)
        raise OutputBusy(errno.EBUSY, f"{self.path}: is being written by another process", self.path)

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            try:
                with deferred_signals():
                    self._publish()
            except BaseException as failure:
                self._discard()
                if isinstance(failure, OSError) and not isinstance(failure, OutputError):
                    raise self._failed(failure) from failure
                if not isinstance(failure, OutputError):
                    failure.add_note(self.outcome)
                raise
            return False
        self._discard()
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise self._failed(exc) from exc
        if exc is not None and not isinstance(exc, OutputError):
            exc.add_note(self.outcome)  # what an interrupt left (the command line prints it)
        return False

    def _failed(self, exc: OSError) -> OutputError:
        return OutputError(
            exc.errno or errno.EIO, f"writing {self.path} failed: {exc.strerror or exc}; {self.outcome}", self.path
        )

    def _publish(self) -> None:
        fd = self._fd
        try:
            os.fsync(fd)
        except OSError as exc:
            if exc.errno not in (errno.EINVAL, errno.ENOTSUP, errno.EROFS):
                raise
        _check_not_input(self.path, self.inputs)
        if self.force:
            os.replace(self.temporary, self.path)
        else:
            try:  # link(2) does not replace: a file that appeared meanwhile is not clobbered
                os.link(self.temporary, self.path)
            except FileExistsError:
                raise OutputExists(
                    errno.EEXIST, f"{self.path}: appeared while it was written; give --force to overwrite it", self.path
                ) from None
            except OSError:  # no hard links on this file system
                if os.path.lexists(self.path):
                    raise OutputExists(errno.EEXIST, f"{self.path}: exists; give --force to overwrite it", self.path) from None
                os.rename(self.temporary, self.path)
            else:
                os.unlink(self.temporary)
        self.written = True
        record_outcome(self.outcome)
        _sync_folder(os.path.dirname(self.path))
        self._fd = None
        os.close(fd)

    def _discard(self) -> None:
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if _same_file(fd, self.path):
                self.written = True  # interrupted after the rename: the target is complete
            if _same_file(fd, self.temporary):
                os.unlink(self.temporary)
        except OSError:
            pass
        finally:
            os.close(fd)


def atomic_output(path: str | os.PathLike, *, force: bool | None = None, inputs: Iterable | None = None) -> AtomicOutput:
    """:class:`AtomicOutput` for ``path`` (``with atomic_output(p) as out: write(out.temporary)``)."""
    return AtomicOutput(path, force=force, inputs=inputs)


def save_figure(
    fig, path: str | os.PathLike, *, force: bool | None = None, inputs: Iterable | None = None, dpi: int = 110
) -> str:
    """Save a matplotlib figure to ``path`` atomically (see :class:`AtomicOutput`).

    The figure is saved as it is laid out (rotorsim's plots use constrained layout) and is not
    closed: rotorsim's figures are not managed by pyplot, so saving never touches the user's
    backend.

    The format comes from the extension of ``path`` (PNG for ``.png``). Returns ``path``.
    """
    path = os.fspath(path)
    with atomic_output(path, force=force, inputs=inputs) as out:
        fmt = os.path.splitext(path)[1].lstrip(".").lower() or "png"
        fig.savefig(out.temporary, dpi=dpi, format=fmt)
    return path


def open_exclusive(path: str | os.PathLike, *, force: bool | None = None, inputs: Iterable | None = None) -> int:
    """Create ``path`` for a file that grows in place (a log) and hold it under an exclusive lock.

    Returns a descriptor open for reading and writing, at offset 0 of an empty file at
    ``path``; the lock is held until it is closed. An existing target is refused without
    ``force``; with it, a fresh file is renamed onto the path (a reader of the old file keeps
    its data), after making sure that no other process is writing the old one.

    Raises
    ------
    SameAsInput, OutputExists, OutputBusy, OutputError
    """
    path = os.fspath(path)
    force, inputs = _resolve(force, inputs)
    _check_not_input(path, inputs)
    folder = os.path.dirname(path)
    cloexec = getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL | cloexec, 0o666)
    except FileExistsError:
        fd = None
    except OSError as exc:
        raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be created: {exc.strerror}", path) from None
    if fd is not None:
        try:
            _lock(fd, path, "this log")
            if not _same_file(fd, path):
                raise OutputBusy(errno.EBUSY, f"{path}: was replaced by another process while being created", path)
        except BaseException:
            os.close(fd)
            raise
        return fd
    _check_target(path, force)
    try:
        old = os.open(path, os.O_RDONLY | os.O_NONBLOCK | cloexec)
    except OSError as exc:
        raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be opened: {exc.strerror}", path) from None
    try:
        if not stat.S_ISREG(os.fstat(old).st_mode):
            raise OutputError(errno.EISDIR, f"{path}: is {_kind(os.fstat(old).st_mode)}, not a file that can be written", path)
        _lock(old, path, "this log")  # the writer of the old file, if any, still holds it
        if not _same_file(old, path):
            raise OutputBusy(errno.EBUSY, f"{path}: was replaced by another process while being opened", path)
        temporary = os.path.join(folder, f".{os.path.basename(path)}.{os.getpid()}.new")
        try:
            fd = os.open(temporary, os.O_RDWR | os.O_CREAT | os.O_EXCL | cloexec, 0o666)
        except OSError as exc:
            raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be created: {exc.strerror}", path) from None
        try:
            _lock(fd, path, "this log")
            os.replace(temporary, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            os.close(fd)
            raise
        return fd
    finally:
        os.close(old)
