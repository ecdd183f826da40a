"""rotorsim.safeio, the one module every output goes through: its rules one by one.

References: the file system itself (inodes, contents, which names exist) before and after,
and the signal the process sends itself. The command-line behaviour built on these rules is
tested in test_hardening_interrupts.py with real processes.
"""

from __future__ import annotations

import errno
import os
import signal
from pathlib import Path

import pytest

from rotorsim import safeio


@pytest.fixture(autouse=True)
def python_sigint_handler():
    """The Ctrl-C rules are those of a process with Python's own SIGINT handler (KeyboardInterrupt).

    A test run started in the background by a shell without job control (``cmd &`` in a script)
    inherits SIGINT ignored (POSIX), and Python then leaves it ignored: there a Ctrl-C rightly
    raises nothing, which :func:`test_deferred_signals_keep_an_ignored_sigint_ignored` checks.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_an_export_appears_whole_or_not_at_all(tmp_path):
    target = tmp_path / "out.csv"
    with safeio.atomic_output(target) as out:
        Path(out.temporary).write_text("a,b\n1,2\n")
        assert not target.exists() and Path(out.temporary).name == ".out.partial.csv"
    assert target.read_text() == "a,b\n1,2\n" and not os.path.exists(out.temporary)
    assert out.outcome == f"{target} was written"


@pytest.mark.parametrize("existed", [False, True])
def test_an_interrupted_export_leaves_the_old_file_and_says_so(tmp_path, existed):
    target = tmp_path / "out.csv"
    if existed:
        target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt) as info:
        with safeio.atomic_output(target, force=True) as out:
            Path(out.temporary).write_text("half of the new")
            raise KeyboardInterrupt
    assert not os.path.exists(out.temporary)
    if existed:
        assert target.read_text() == "old\n"
        assert info.value.__notes__ == [f"{target} was not written; the previous out.csv is kept"]
    else:
        assert not target.exists()
        assert info.value.__notes__ == [f"{target} was not written; nothing was left in its place"]


def test_a_failing_disk_names_the_output_and_what_was_kept(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(safeio.OutputError) as info:
        with safeio.atomic_output(target, force=True):
            raise OSError(errno.ENOSPC, "No space left on device")
    assert (
        str(info.value)
        == f"writing {target} failed: No space left on device; {target} was not written; the previous out.csv is kept"
    )
    assert info.value.errno == errno.ENOSPC and target.read_text() == "old\n"


def test_an_existing_output_needs_force(tmp_path):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    with pytest.raises(safeio.OutputExists, match="exists; give --force to overwrite it"):
        with safeio.atomic_output(target, force=False):
            pytest.fail("must not start")
    with safeio.output_policy(force=False):
        with pytest.raises(safeio.OutputExists):
            safeio.check_output(target)
    assert target.read_bytes() == b"old"


def test_inputs_are_compared_by_inode(tmp_path):
    source = tmp_path / "s.toml"
    source.write_text("x = 1\n")
    (tmp_path / "link.toml").symlink_to(source)
    os.link(source, tmp_path / "hard.toml")
    with safeio.output_policy(force=True, inputs=[source]):
        for name in ("s.toml", "link.toml", "hard.toml"):
            with pytest.raises(safeio.SameAsInput, match="is an input of this command"):
                safeio.check_output(tmp_path / name)
            with pytest.raises(safeio.SameAsInput):
                safeio.open_exclusive(tmp_path / name)
    assert source.read_text() == "x = 1\n"


def test_one_writer_per_output(tmp_path):
    target = tmp_path / "out.csv"
    with safeio.atomic_output(target) as first:
        Path(first.temporary).write_text("first")
        with pytest.raises(safeio.OutputBusy, match="is being written by another process"):
            with safeio.atomic_output(target):
                pass
    assert target.read_text() == "first"
    fd = safeio.open_exclusive(tmp_path / "run.mcap")
    try:
        with pytest.raises(safeio.OutputBusy, match="this log is being written by another process"):
            safeio.open_exclusive(tmp_path / "run.mcap", force=True)
    finally:
        os.close(fd)


def test_a_forced_log_is_a_fresh_file_and_a_reader_of_the_old_keeps_it(tmp_path):
    log = tmp_path / "run.mcap"
    log.write_bytes(b"old log")
    with open(log, "rb") as reader:
        with pytest.raises(safeio.OutputExists):
            safeio.open_exclusive(log, force=False)
        fd = safeio.open_exclusive(log, force=True)
        os.write(fd, b"new")
        os.close(fd)
        assert reader.read() == b"old log"
    assert log.read_bytes() == b"new" and sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_a_directory_or_fifo_is_not_an_output(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    for path in (tmp_path, tmp_path / "fifo"):
        with pytest.raises(safeio.OutputError, match="not a file that can be written"):
            safeio.check_output(path, force=True)


def test_deferred_signals_hold_sigint_until_the_block_ends():
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with safeio.deferred_signals():
            os.kill(os.getpid(), signal.SIGINT)
            reached.append("the end of the block")  # not cut short
    assert reached == ["the end of the block"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_deferred_signals_keep_an_ignored_sigint_ignored():
    """A process that ignores SIGINT (started in the background by a script, under nohup) gets no
    KeyboardInterrupt from a held one, and keeps ignoring it after the block."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with safeio.deferred_signals() as caught:
        os.kill(os.getpid(), signal.SIGINT)
        assert caught == [signal.SIGINT]
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN


def test_deferred_signals_give_sigterm_to_its_own_handler():
    seen = []
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    try:
        with safeio.deferred_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            assert seen == []
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_outcomes_are_recorded_within_a_command(tmp_path):
    with safeio.output_policy(force=False):
        with safeio.atomic_output(tmp_path / "a.csv") as out:
            Path(out.temporary).write_text("a")
        assert safeio.outcomes() == [f"{tmp_path / 'a.csv'} was written"]
    assert safeio.outcomes() == []


# -- a signal at every step of opening an export --------------------------------------------------


class _SignalAfterCall:
    """Sends this process a real SIGINT as the k-th watched call returns (or raises): a Ctrl-C landing
    right after that step. Watched: every ``os`` and ``signal`` function rotorsim.safeio calls, and its
    own helpers (``_check_target``, ``_lock``, ``_same_file`` ...), while :attr:`armed`. Python runs the
    handler then and there (``raise_signal`` checks at once), so the handler in place decides: the
    default one raises KeyboardInterrupt out of the call, as at the next bytecode after it."""

    HELPERS = ("_check_not_input", "_check_target", "_lock", "_same_file", "_sync_folder")

    def __init__(self, monkeypatch, k: int):
        self.k, self.calls, self.armed, self.fired = k, 0, False, None
        self.names: list[str] = []  # the watched calls so far, the k-th included
        for name in self.HELPERS:
            monkeypatch.setattr(safeio, name, self._watch(name, getattr(safeio, name)))
        monkeypatch.setattr(safeio, "os", self._module(os))
        monkeypatch.setattr(safeio, "signal", self._module(signal))

    def _watch(self, name, function):
        def watched(*args, **kwargs):
            try:
                return function(*args, **kwargs)
            finally:
                if self.armed and self.calls < self.k:
                    self.calls += 1
                    self.names.append(name)
                    if self.calls == self.k:
                        self.fired = name
                        signal.raise_signal(signal.SIGINT)

        return watched

    def _module(self, module):
        trap = self

        class Watched:
            def __getattr__(self, name):
                value = getattr(module, name)
                return trap._watch(f"{module.__name__}.{name}", value) if callable(value) and name[0] != "_" else value

        return Watched()


def _descriptors() -> set[str]:
    return set(os.listdir("/proc/self/fd"))


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd") or safeio.fcntl is None, reason="needs /proc/self/fd and flock")
@pytest.mark.parametrize("before", ["nothing", "a previous file", "a stale temporary", "another writer"])
def test_ctrl_c_at_any_step_of_opening_an_export_leaves_no_temporary(tmp_path, monkeypatch, before):
    """A SIGINT after each step of ``AtomicOutput.__enter__`` in turn (random interrupts of
    ``replay --csv`` found one that left ``.run.partial.csv``, case 170 of the slow run).

    Reference: the file system before and after. The target is as it was; no temporary file of
    ours is left; a temporary file that another writer holds (locked) is never removed nor
    changed; our descriptor is closed. Every step is tried, until __enter__ runs to its end with
    no signal, and then the export must work."""
    k = 0
    while True:
        k += 1
        folder = tmp_path / f"k{k}"
        folder.mkdir()
        target = folder / "run.csv"
        temporary = Path(safeio.partial_name(target))
        other = None
        if before == "a previous file":
            target.write_bytes(b"the previous file\n")
        elif before == "a stale temporary":
            temporary.write_bytes(b"left by a killed export\n")
        elif before == "another writer":
            other = safeio.atomic_output(target, force=True).__enter__()
            temporary.write_bytes(b"the other writer's data\n")
            other_inode = temporary.stat().st_ino
        target_before = target.read_bytes() if target.exists() else None
        temporary_before = temporary.read_bytes() if temporary.exists() else None
        fds = _descriptors()
        trap = _SignalAfterCall(monkeypatch, k)
        out = safeio.atomic_output(target, force=True)
        trap.armed = True
        try:
            out.__enter__()
        except (KeyboardInterrupt, safeio.OutputBusy) as exc:
            trap.armed = False
            where = f"SIGINT after call {k} ({trap.fired}), {before}: {exc!r}"
            assert isinstance(exc, KeyboardInterrupt) or before == "another writer", where
            assert (target.read_bytes() if target.exists() else None) == target_before, where
            if before == "another writer":
                assert temporary.stat().st_ino == other_inode, where
                assert temporary.read_bytes() == temporary_before, where
            elif before == "a stale temporary":
                assert not temporary.exists() or temporary.read_bytes() == temporary_before, where
            else:
                assert not temporary.exists(), f"{where}: the temporary file was left"
            assert _descriptors() == fds, f"{where}: a descriptor was left open"
            if other is not None:
                other.__exit__(None, None, None)
                assert target.read_bytes() == b"the other writer's data\n" and not temporary.exists(), where
            if trap.fired is None:  # every step was tried: busy without a signal
                assert isinstance(exc, safeio.OutputBusy), where
                break
            continue
        finally:
            trap.armed = False
            monkeypatch.undo()
        assert trap.fired is None and before != "another writer"  # every step was tried
        temporary.write_bytes(b"the new file\n")
        out.__exit__(None, None, None)
        assert target.read_bytes() == b"the new file\n" and not temporary.exists()
        break
    assert k > 5


def _handlers() -> tuple:
    return signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd") or safeio.fcntl is None, reason="needs /proc/self/fd and flock")
@pytest.mark.parametrize("force", [False, True], ids=["no force", "force"])
@pytest.mark.parametrize("previous", [False, True], ids=["no log", "a previous log"])
def test_ctrl_c_at_any_step_of_opening_a_log_undoes_it(tmp_path, monkeypatch, force, previous):
    """A SIGINT after each step of ``open_exclusive`` (the MCAP log's creation) in turn.

    Reference: the file system and the descriptor table before and after. Before the fix, a
    SIGINT after ``os.open`` of ``.run.mcap.PID.new`` left it behind and its descriptor open
    (force), and one after creating ``run.mcap`` left it empty (no force). Now: without force no
    new file; with force the previous log as it was, no ``.new`` file; no descriptor; the signal
    handlers as they were; the exception's note says what ``run.mcap`` holds. One case only
    cannot keep the previous log: a signal landing in the rename onto it (or after it, as the
    call ends) finds it replaced; the fresh file is removed and the note says so. Every step
    is tried, until the call runs to its end with no signal."""
    k = 0
    while True:
        k += 1
        folder = tmp_path / f"k{k}"
        folder.mkdir()
        log = folder / "run.mcap"
        if previous:
            log.write_bytes(b"the previous log\n")
        fds, handlers = _descriptors(), _handlers()
        trap = _SignalAfterCall(monkeypatch, k)
        trap.armed = True
        try:
            fd = safeio.open_exclusive(log, force=force)
        except (KeyboardInterrupt, safeio.OutputExists) as exc:
            trap.armed = False
            where = f"SIGINT after call {k} ({trap.fired}), {'force' if force else 'no force'}, {previous=}: {exc!r}"
            replaced = previous and force and "os.replace" in trap.names
            left = sorted(p.name for p in folder.iterdir())
            assert left == (["run.mcap"] if previous and not replaced else []), f"{where}: left {left}"
            if previous and not replaced:
                assert log.read_bytes() == b"the previous log\n", where
            assert _descriptors() == fds, f"{where}: a descriptor was left open"
            assert _handlers() == handlers, f"{where}: the signal handlers were not restored"
            if trap.fired is None:  # every step was tried: refused without a signal
                assert isinstance(exc, safeio.OutputExists) and previous and not force, where
                break
            assert isinstance(exc, KeyboardInterrupt), where
            said = "was replaced as the interrupt came" if replaced else "is kept" if previous else "nothing was left"
            notes = getattr(exc, "__notes__", ())
            assert not notes or any(said in note for note in notes), where
            if "os.open" in trap.names:  # from here it may have made something: it says what is left
                assert notes, f"{where}: no note of what {log.name} holds"
            continue
        finally:
            trap.armed = False
            monkeypatch.undo()
        assert trap.fired is None and not (previous and not force), f"call {k} ({trap.fired})"
        try:
            assert os.fstat(fd).st_ino == log.stat().st_ino and log.read_bytes() == b""
            assert sorted(p.name for p in folder.iterdir()) == ["run.mcap"]
        finally:
            os.close(fd)
        assert _descriptors() == fds and _handlers() == handlers
        break
    assert k > 5


def _chain(exc: BaseException) -> list[BaseException]:
    seen = []
    while exc is not None and exc not in seen:
        seen.append(exc)
        exc = exc.__context__
    return seen


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd") or safeio.fcntl is None, reason="needs /proc/self/fd and flock")
@pytest.mark.parametrize("previous", [False, True], ids=["no target", "a previous file"])
@pytest.mark.parametrize("first", ["ValueError", "OSError", "KeyboardInterrupt"])
def test_ctrl_c_at_any_step_of_discarding_a_failed_export(tmp_path, monkeypatch, previous, first):
    """The block fails (an error, a full disk, a Ctrl-C), then a second SIGINT lands after each
    step of ``AtomicOutput``'s cleanup in turn.

    Reference: the file system before and after, and the exception. Before the fix, a SIGINT
    between the identity check and the unlink left ``.partial`` behind, and any of them replaced
    the first exception before its note was added. Now: the target is as it was, no temporary
    file, no descriptor, the handlers restored; the second interrupt is what goes on (Ctrl-C is
    obeyed), with the first as its ``__context__``, and it carries the first one's message (if
    it was an error) and what the target holds, which the command line prints."""
    failures = {
        "ValueError": lambda: ValueError("the block failed"),
        "OSError": lambda: OSError(errno.ENOSPC, "No space left on device"),
        "KeyboardInterrupt": KeyboardInterrupt,
    }
    k = 0
    while True:
        k += 1
        folder = tmp_path / f"k{k}"
        folder.mkdir()
        target = folder / "run.csv"
        if previous:
            target.write_bytes(b"the previous file\n")
        fds, handlers = _descriptors(), _handlers()
        trap = _SignalAfterCall(monkeypatch, k)
        failure = failures[first]()
        seen = None
        try:
            with safeio.atomic_output(target, force=True) as out:
                Path(out.temporary).write_bytes(b"half a file\n")
                trap.armed = True
                raise failure
        except BaseException as exc:  # noqa: BLE001 - KeyboardInterrupt is what is tested
            seen = exc
        finally:
            trap.armed = False
            monkeypatch.undo()
        where = f"{first}, then SIGINT after call {k} ({trap.fired}), {previous=}: {seen!r}"
        assert sorted(p.name for p in folder.iterdir()) == (["run.csv"] if previous else []), where
        if previous:
            assert target.read_bytes() == b"the previous file\n", where
        assert _descriptors() == fds, f"{where}: a descriptor was left open"
        assert _handlers() == handlers, f"{where}: the signal handlers were not restored"
        kept = "the previous run.csv is kept" if previous else "nothing was left in its place"
        notes = getattr(seen, "__notes__", ())
        if trap.fired is None:  # every step was tried: the first exception, as without a signal
            if first == "OSError":
                assert isinstance(seen, safeio.OutputError) and seen.__cause__ is failure, where
                assert str(seen).endswith(kept), where
            else:
                assert seen is failure and any(kept in note for note in notes), where
            break
        assert isinstance(seen, KeyboardInterrupt) and seen is not failure, where
        assert failure in _chain(seen), f"{where}: the first exception is not in the chain"
        assert any(kept in note for note in notes), f"{where}: no note of what the target holds"
        if first != "KeyboardInterrupt":
            assert any(note.startswith("after the error ") and first in note for note in notes), where
    assert k > 5
