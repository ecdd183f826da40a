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
from collections.abc import Callable, Iterable, Iterator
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
def deferred_signals(signums: tuple[int, ...] | None = None) -> Iterator[list[int]]:
    """Hold SIGINT and SIGTERM until the block ends, then act on the first that came.

    For the few steps that must not be cut in two (closing a log, publishing an export). Only
    the main thread can change signal handlers; elsewhere this does nothing (signals are run
    in the main thread anyway).

    Yields the list of the signals held so far (it grows while the block runs), for a block
    that would rather not take a step it cannot undo once a signal has come
    (:func:`open_exclusive`). Nested, the inner block hands what it held to the outer one.
    """
    if threading.current_thread() is not threading.main_thread():
        yield []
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
        yield caught
    finally:
        # The handlers are put back with the signals blocked: one landing between two of them ran
        # its handler then and there (a KeyboardInterrupt), and the next one stayed ``hold``.
        # Blocked, it waits in the kernel and goes to the restored handler as they are unblocked.
        block = getattr(signal, "pthread_sigmask", None)
        mask = block(signal.SIG_BLOCK, signums) if block is not None else None
        holding[0] = False
        try:
            for s, handler in previous.items():
                signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        finally:
            if mask is not None:
                block(signal.SIG_SETMASK, mask)
        if caught:
            deliver(caught[0])


def _one_line(failure: BaseException) -> str:
    text = str(failure) if isinstance(failure, OutputError) else f"{type(failure).__name__}: {failure}".rstrip(": ")
    return text.splitlines()[0] if text else type(failure).__name__


@contextlib.contextmanager
def _cleaning_up_after(failure: BaseException | None, outcome: Callable[[], str]) -> Iterator[None]:
    """Run the block, a cleanup after ``failure`` (on its way out), as one step for SIGINT and SIGTERM.

    A signal that comes during the cleanup is acted on once it is done, so that it cannot cut
    the cleanup in two (a ``.partial`` file left). Its exception is then the one that goes on
    and that the user sees (a Ctrl-C is obeyed: the command line says "interrupted" and exits
    130), with ``failure`` as its ``__context__``; it carries what ``failure`` would have told:
    its notes, its message if it was an error (not itself an interrupt), and ``outcome()``,
    what the output holds after the cleanup.
    """
    try:
        with deferred_signals():
            yield
    except BaseException as interrupt:
        if failure is not None and interrupt is not failure:
            notes = list(getattr(failure, "__notes__", ()))
            if isinstance(failure, Exception):
                notes.append(f"after the error {_one_line(failure)}")
            notes.append(outcome())
            for note in notes:
                if note not in getattr(interrupt, "__notes__", ()):
                    interrupt.add_note(note)
        raise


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
        except BaseException as failure:
            self._discard(failure)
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
                told = self._discard(failure)
                if told is failure:
                    raise
                raise told from failure
            return False
        told = self._discard(exc)
        if told is not exc:
            raise told from exc
        return False

    def _told(self, failure: BaseException | None) -> BaseException | None:
        """``failure`` as the user is to see it: an ``OSError`` becomes an :class:`OutputError` naming
        the target and saying what was kept; an interrupt gets a note saying so (the command line
        prints it)."""
        if failure is None or isinstance(failure, OutputError):
            return failure
        if isinstance(failure, OSError):
            return self._failed(failure)
        failure.add_note(self.outcome)
        return failure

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

    def _discard(self, failure: BaseException | None = None) -> BaseException | None:
        """Remove the temporary file and close it after ``failure``; returns ``failure`` as told
        (:meth:`_told`). One step for SIGINT and SIGTERM, the telling included.

        A second signal landing here (between the identity check and the unlink) left
        ``.partial`` behind, and one here or just after replaced ``failure`` before its note
        was added. It is now acted on after the cleanup, and carries ``failure``'s notes and
        message and :attr:`outcome` (:func:`_cleaning_up_after`).
        """
        with _cleaning_up_after(failure, lambda: self.outcome):
            fd, self._fd = self._fd, None
            if fd is not None:
                try:
                    if _same_file(fd, self.path):
                        self.written = True  # interrupted after the rename: the target is complete
                    if _same_file(fd, self.temporary):
                        os.unlink(self.temporary)
                except OSError:
                    pass
                finally:
                    os.close(fd)
            return self._told(failure)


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
    ``force``; with it, a fresh file ``.NAME.PID.new`` is renamed onto the path (a reader of the
    old file keeps its data), after making sure that no other process is writing the old one.

    Raises
    ------
    SameAsInput, OutputExists, OutputBusy, OutputError

    Notes
    -----
    The steps are one step for SIGINT and SIGTERM (held for it: nothing in it waits, the locks
    are tried and the old file is opened without blocking). A signal that came is acted on at
    the end, after undoing what the call made, so that a Ctrl-C anywhere in it leaves no new
    file without ``force``, the previous log untouched with it, no ``.new`` file and no open
    descriptor; its exception has a note saying what ``path`` holds. With ``force`` the rename
    is not made once a signal has come; one that lands in the rename itself (after the last
    look) finds the previous log replaced: the fresh file is removed too, and the note says so.
    """
    path = os.fspath(path)
    force, inputs = _resolve(force, inputs)
    _check_not_input(path, inputs)
    while True:
        log = _NewLog(path)
        try:
            with deferred_signals() as caught:
                log.make(force, caught)
                if caught:
                    log.undo()  # acted on as the block ends
        except BaseException as failure:
            log.undo(failure)
            if not isinstance(failure, OutputError):
                failure.add_note(log.outcome)
            raise
        if log.fd is not None:
            return log.fd
        # A signal came and was undone, but its handler let the program go on: start again.


class _NewLog:
    """What :func:`open_exclusive` has made so far, to undo it."""

    def __init__(self, path: str):
        self.path = path
        self.fd: int | None = None  # the new log, once created
        self.name = path  # where the new log is: ``path``, or the ``.new`` file until the rename
        self.ours = False  # locked by us and still at ``name``: ours to remove
        self.old: int | None = None  # the previous log (with force), locked until the rename
        self.existed = False
        self.replaced = False

    @property
    def outcome(self) -> str:
        """What ``path`` holds after an undo, in words, for messages."""
        if self.replaced:
            return f"{self.path} was not written; the previous {os.path.basename(self.path)} was replaced as the interrupt came, and nothing was left in its place"
        if self.existed:
            return f"{self.path} was not written; the previous {os.path.basename(self.path)} is kept"
        return f"{self.path} was not written; nothing was left in its place"

    def make(self, force: bool, caught: list[int]) -> None:
        path = self.path
        cloexec = getattr(os, "O_CLOEXEC", 0)
        try:
            self.fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL | cloexec, 0o666)
        except FileExistsError:
            self.existed = True
        except OSError as exc:
            raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be created: {exc.strerror}", path) from None
        if self.fd is not None:
            _lock(self.fd, path, "this log")
            if not _same_file(self.fd, path):
                raise OutputBusy(errno.EBUSY, f"{path}: was replaced by another process while being created", path)
            self.ours = True
            return
        self.existed = _check_target(path, force)
        try:
            self.old = os.open(path, os.O_RDONLY | os.O_NONBLOCK | cloexec)
        except OSError as exc:
            raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be opened: {exc.strerror}", path) from None
        mode = os.fstat(self.old).st_mode
        if not stat.S_ISREG(mode):
            raise OutputError(errno.EISDIR, f"{path}: is {_kind(mode)}, not a file that can be written", path)
        _lock(self.old, path, "this log")  # the writer of the old file, if any, still holds it
        if not _same_file(self.old, path):
            raise OutputBusy(errno.EBUSY, f"{path}: was replaced by another process while being opened", path)
        self.name = os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.{os.getpid()}.new")
        try:
            self.fd = os.open(self.name, os.O_RDWR | os.O_CREAT | os.O_EXCL | cloexec, 0o666)
        except OSError as exc:
            raise OutputError(exc.errno or errno.EIO, f"{path}: cannot be created: {exc.strerror}", path) from None
        self.ours = True
        _lock(self.fd, path, "this log")  # a file no other process knows of: never busy
        if caught:
            return  # a Ctrl-C came: the previous log stays (the caller undoes the fresh file)
        os.replace(self.name, path)
        self.name, self.replaced = path, True
        old, self.old = self.old, None
        os.close(old)

    def undo(self, failure: BaseException | None = None) -> None:
        """Remove the new file if it is ours and close what is open; one step for SIGINT and SIGTERM."""
        with _cleaning_up_after(failure, lambda: self.outcome):
            fd, self.fd = self.fd, None
            old, self.old = self.old, None
            try:
                if fd is not None and self.ours and _same_file(fd, self.name):
                    os.unlink(self.name)
            except OSError:
                pass
            finally:
                for descriptor in (fd, old):
                    if descriptor is not None:
                        with contextlib.suppress(OSError):
                            os.close(descriptor)
