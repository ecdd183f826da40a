"""Nothing written is lost or mixed: interrupts at random moments, two writers, outputs that are inputs.

SIGINT, SIGTERM and SIGKILL are sent at random moments (reproducible seeds) to real
processes running ``rotorsim simulate --out``, ``rotorsim replay --csv`` and ``rotorsim fmu``
(forked from a warm interpreter, tests/hardening/forkserver.py, so that hundreds are
affordable; the cold ``python -m rotorsim.cli`` is interrupted in test_hardening_faults.py).
After each, the outputs are checked against references that do not come from the code under
test's own reading:

- the log with the mcap project's own readers, CRCs validated (tests/hardening/logcheck.py):
  closed with a summary that counts exactly the records on disk, or closed without a summary,
  or (SIGKILL only) ending after whole records; and rotorsim's reader must return exactly the
  messages mcap's reader returns, each equal bit for bit to the same run without interrupt;
- an export (CSV, PNG, FMU) is absent, the file that was there before (byte for byte), or
  complete: the CSV byte for byte that of the same export without interrupt, the FMU a zip
  with the same members, the PNG a whole PNG;
- the one line on stderr: an interrupted command says what it left, and the sample count it
  gives is the count in the file.

Counts: tests/hardening/counts.py (docs/reliability.md). The default run draws the same
moments every time; ``-m slow`` draws more; ``ROTORSIM_FRESH_FUZZ=1`` draws fresh ones (the
seed is in the failure message; ``ROTORSIM_FUZZ_SEED=N`` replays it).
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import re
import secrets
import signal
import stat
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rotorsim import mcaplog
from rotorsim.safeio import partial_name

from .hardening import counts
from .hardening.forkserver import ForkServer
from .hardening.logcheck import mcap_view
from .test_hardening_faults import FAULT_SCENARIO, assert_prefix, reference_run

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
COMMANDS = ("simulate", "simulate", "replay", "fmu")  # the log is the delicate one: half the cases
OLD = b"the previous file\n"
#: Deterministic cases below, for docs/reliability.md: the two-writer, same-file, refusal and full-disk tests.
DETERMINISTIC_CASES = 30


def seed(slow: bool) -> int:
    if "ROTORSIM_FUZZ_SEED" in os.environ:
        return int(os.environ["ROTORSIM_FUZZ_SEED"])
    if slow and os.environ.get("ROTORSIM_FRESH_FUZZ") == "1":
        if not hasattr(seed, "fresh"):
            seed.fresh = secrets.randbits(32)
        return seed.fresh
    return 20260 + int(slow)  # derandomized: the same moments in every run, another set with -m slow


class Bench:
    """The scenario, its reference run and exports, the fork server and the time each command takes."""

    def __init__(self, directory: Path):
        self.dir = directory
        self.server = ForkServer()
        self.scenario = directory / "run.toml"
        self.scenario.write_text(FAULT_SCENARIO.format(duration=1.5))
        self.reference = reference_run(self.scenario, 1.5)
        # Uninterrupted runs: the references for the exports, and how long each command takes.
        self.log = directory / "reference.mcap"
        status, err, _ = self.run(["--version"])  # the server is ready once it has imported everything
        assert status == 0, err
        self.seconds = {}
        for name, args in {
            "simulate": ["simulate", self.scenario, "--out", self.log, "--quiet"],
            "simulate --plot": [
                "simulate",
                self.scenario,
                "--out",
                directory / "plotted.mcap",
                "--quiet",
                "--plot",
                directory / "p.png",
            ],
            "replay": ["replay", self.log, "--csv", directory / "reference.csv"],
            "fmu": ["fmu", self.scenario, "-o", directory / "Reference.fmu"],
        }.items():
            status, err, self.seconds[name] = self.run(args)
            assert status == 0, err
        self.csv = (directory / "reference.csv").read_bytes()
        self.fmu_members = sorted(zipfile.ZipFile(directory / "Reference.fmu").namelist())
        self.log_sha = hashlib.sha256(self.log.read_bytes()).hexdigest()
        assert mcaplog.read_run(self.log).complete

    def run(self, args, signum=None, delay=0.0) -> tuple[int, str, float]:
        """Run ``rotorsim args`` in the bench folder, signalled ``delay`` s after its start."""
        out, err = self.dir / "stdout.txt", self.dir / "stderr.txt"
        t0 = time.perf_counter()
        pid = self.server.start(args, self.dir, out, err)
        if signum is not None:
            time.sleep(delay)
            try:
                os.kill(pid, signum)
            except ProcessLookupError:
                pass  # already done (not yet reaped: a zombie takes signals, so rarely seen)
        status = self.server.wait(pid)
        return status, err.read_text(), time.perf_counter() - t0


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    b = Bench(tmp_path_factory.mktemp("interrupts"))
    yield b
    b.server.close()


# -- the checks -----------------------------------------------------------------------------------


def one_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def check_log(bench: Bench, log: Path, status: int, line: str | None, old: bytes | None) -> int:
    """The log after an interrupt; returns the samples it keeps."""
    data = log.read_bytes() if log.exists() else None
    if data is None or data == old or not data:
        assert status != 0, "a run that finished left no log"
        return 0
    view = mcap_view(log)  # CRCs, and a summary that counts the records on disk (asserted inside)
    if status in (0, 130):  # Python saw the signal (or none): the file must be closed
        assert view.closed, "a handled interrupt must leave a closed log (footer and magic)"
    try:
        run = mcaplog.read_run(log)
    except mcaplog.RunFormatError as refused:  # stopped before the run description reached the disk
        assert view.messages == 0 and "\n" not in str(refused)
        return 0
    n = run.result.samples
    assert n == view.messages, (n, view.messages, run.problems)  # no finished chunk lost, nothing invented
    assert_prefix(run.result, bench.reference, n)
    if status == 0:
        assert run.complete and n == bench.reference.samples
    if line is not None and "keeps" in line:
        said = re.search(r"the log \S+ was closed (with|without) .*? and keeps (\d+) samples", line)
        assert said and int(said.group(2)) == n, line  # the message counts what the file keeps
    return n


def check_export(target: Path, status: int, line: str | None, old: bytes | None, complete) -> str:
    """An export after an interrupt: absent, the old file, or complete; never partial."""
    if status in (0, 130):
        assert not os.path.exists(partial_name(target)), "the temporary file of an export was left behind"
    if not target.exists():
        assert old is None, "the previous file was lost"
        what = "absent"
    elif target.read_bytes() == old:
        what = "old"
    else:
        complete(target)
        what = "complete"
    if status == 0:
        assert what == "complete"
    if status == 130 and line is not None:
        name = re.escape(str(target))
        if what == "complete":
            assert re.search(f"{name} was written", line), line
        elif what == "old":
            assert re.search(f"{name} was not written; the previous {re.escape(target.name)} is kept", line) or (
                f"{target}" not in line and "no output was written" in line
            ), line
        else:
            assert re.search(f"{name} was not written; nothing was left in its place", line) or str(target) not in line, line
    return what


def complete_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-12:-8] == b"\x00\x00\x00\x00" and data[-8:-4] == b"IEND", path


def check_status(status: int, signum: int, err: str) -> str | None:
    """The exit status and the one line; returns the line (None when there is none to check)."""
    if status == -signal.SIGKILL:
        assert signum == signal.SIGKILL
        return None
    if status == -signum or (status == 1 and "KeyboardInterrupt" in err):
        return None  # the signal came before the command installed its handlers: nothing written yet (checked)
    if status == 0:
        return None
    assert status == 130, (status, err)
    line = one_line(err)
    assert line.startswith("rotorsim: interrupted; "), line
    return line


# -- the random interrupts --------------------------------------------------------------------------


def interrupt_case(bench: Bench, case: int, slow: bool) -> None:
    s = seed(slow)
    rng = np.random.default_rng([s, case])
    command = COMMANDS[case % len(COMMANDS)]
    signum = SIGNALS[(case // len(COMMANDS)) % len(SIGNALS)]
    keep_old = bool(rng.integers(2))
    plot = command == "simulate" and rng.random() < 0.25
    # Anywhere from the start to a little after the end: loading, writing, closing, reporting.
    delay = float(rng.uniform(0.0, 1.1 * bench.seconds[command + (" --plot" if plot else "")]))
    where = f"case {case}, seed {s}: {signal.Signals(signum).name} {delay:.3f} s into {command}{' --plot' if plot else ''}"
    folder = bench.dir / f"case{case}"
    folder.mkdir()
    old = OLD if keep_old else None
    if command == "simulate":
        log, png = folder / "run.mcap", folder / "run.png"
        if old:
            log.write_bytes(old)
        args = ["simulate", bench.scenario, "--out", log, "--quiet", "--force"] + (["--plot", png] if plot else [])
    elif command == "replay":
        target = folder / "run.csv"
        args = ["replay", bench.log, "--csv", target, "--force"]
    else:
        target = folder / "Rotor.fmu"
        args = ["fmu", bench.scenario, "-o", target, "--force"]
    if command != "simulate" and old:
        target.write_bytes(old)
    status, err, _ = bench.run(args, signum, delay)
    try:
        line = check_status(status, signum, err)
        if command == "simulate":
            check_log(bench, log, status, line, old)
            if plot:
                check_export(png, status, line, None, complete_png)
        elif command == "replay":
            check_export(target, status, line, old, lambda p: p.read_bytes() == bench.csv or pytest.fail(f"{p} is partial"))
            assert hashlib.sha256(bench.log.read_bytes()).hexdigest() == bench.log_sha, "replay changed its input"
        else:

            def complete_fmu(p):
                with zipfile.ZipFile(p) as z:
                    assert z.testzip() is None and sorted(z.namelist()) == bench.fmu_members

            check_export(target, status, line, old, complete_fmu)
    except AssertionError as failure:
        raise AssertionError(f"{where} (exit {status}, stderr {err!r}): {failure}") from None


@pytest.mark.parametrize("case", range(counts.examples("test_random_interrupts")))
def test_random_interrupts(bench, case):
    interrupt_case(bench, case, slow=False)


@pytest.mark.slow
@pytest.mark.parametrize("case", range(counts.examples("test_random_interrupts_slow", slow=True)))
def test_random_interrupts_slow(bench, case):
    interrupt_case(bench, case, slow=True)


# -- one writer per output, outputs never inputs ----------------------------------------------------


def wait_for_bytes(path: Path, minimum: int, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and path.stat().st_size >= minimum:
            return
        time.sleep(0.005)
    raise AssertionError(f"{path} did not grow")


@pytest.fixture(scope="module")
def long_scenario(bench):
    """A run of 3 s simulated, a second or more of wall time: long enough for a second writer to meet the first."""
    path = bench.dir / "long.toml"
    path.write_text(FAULT_SCENARIO.format(duration=3.0))
    return path


@pytest.mark.parametrize("force", [False, True], ids=["plain", "--force"])
def test_two_writers_of_one_log(bench, long_scenario, tmp_path, force):
    """Two ``simulate --out same.mcap`` at once: once both exited 0 with a silent mix of both runs."""
    log = tmp_path / "same.mcap"
    args = ["simulate", long_scenario, "--out", log, "--quiet"] + (["--force"] if force else [])
    first = bench.server.start(args, tmp_path, tmp_path / "o1", tmp_path / "e1")
    wait_for_bytes(log, 1000)  # the first has its lock and is writing
    # Held still while the second tries: on an idle machine the first could otherwise finish
    # before the second has started, and the test would race instead of testing the lock.
    os.kill(first, signal.SIGSTOP)
    try:
        status2 = bench.server.wait(bench.server.start(args, tmp_path, tmp_path / "o2", tmp_path / "e2"))
    finally:
        os.kill(first, signal.SIGCONT)
    status1 = bench.server.wait(first)
    assert status1 == 0, (tmp_path / "e1").read_text()
    assert status2 == 2
    line = one_line((tmp_path / "e2").read_text())
    if force:
        assert line == (
            f"rotorsim: error: {log}: this log is being written by another process; wait for it or choose another output"
        )
    else:
        assert line == f"rotorsim: error: {log}: exists; give --force to overwrite it"
    run = mcaplog.read_run(log)  # the first run's log, whole
    assert run.complete and not run.problems
    assert mcap_view(log).summary_messages == run.result.samples == 6001
    n = bench.reference.samples - 1  # its first 1.5 s are the reference run's (whose last t is the exact end), bit for bit
    assert_prefix(dataclasses.replace(run.result, **_head(run.result, n)), bench.reference, n)


def test_two_writers_of_one_export(bench, tmp_path):
    """``replay --csv same.csv --force`` while another process writes same.csv: refused, the other's file whole."""
    from rotorsim.safeio import atomic_output

    csv = tmp_path / "same.csv"
    with atomic_output(csv, force=True) as other:  # another writer, in this process: holds the lock
        Path(other.temporary).write_bytes(b"the other writer's data\n")
        status, err, _ = bench.run(["replay", bench.log, "--csv", csv, "--force"])
    assert status == 2, err
    assert (
        one_line(err) == f"rotorsim: error: {csv}: it is being written by another process; wait for it or choose another output"
    )
    assert csv.read_bytes() == b"the other writer's data\n" and not os.path.exists(partial_name(csv))


def test_ctrl_c_of_a_second_export_leaves_the_first_writers_temporary_file(bench, tmp_path):
    """``replay --csv same.csv --force`` sent SIGINT while another process writes same.csv (held
    still with SIGSTOP, so that it holds its lock the whole time): each ends, interrupted or
    refused, and the other's temporary file is the same file, unchanged, published whole later.

    The lock is tried, never waited for (safeio.AtomicOutput), so the second command ends at its
    refusal; the SIGINT lands anywhere from its start to then, around the temporary file's
    opening and locking among others (the steps one by one: tests/test_safeio.py)."""
    csv = tmp_path / "same.csv"
    temporary = Path(partial_name(csv))
    args = ["replay", bench.log, "--csv", csv, "--force"]
    first = bench.server.start(args, tmp_path, tmp_path / "o1", tmp_path / "e1")
    wait_for_bytes(temporary, 10_000)
    os.kill(first, signal.SIGSTOP)
    try:
        held = temporary.stat()
        status, err, seconds = bench.run(args)
        assert status == 2, err
        assert one_line(err) == (
            f"rotorsim: error: {csv}: it is being written by another process; wait for it or choose another output"
        )
        for delay in np.linspace(0.0, seconds, 8):
            status, err, _ = bench.run(args, signal.SIGINT, delay)
            where = f"SIGINT {delay:.3f} s into the second writer (exit {status}, stderr {err!r})"
            if status == 130:
                assert one_line(err).startswith("rotorsim: interrupted; "), where
            else:  # refused before the signal, or signalled before the command installed its handlers
                assert status in (2, -signal.SIGINT) or (status == 1 and "KeyboardInterrupt" in err), where
            now = temporary.stat()
            assert (now.st_ino, now.st_size, now.st_mtime_ns) == (held.st_ino, held.st_size, held.st_mtime_ns), where
            assert not csv.exists(), where
    finally:
        os.kill(first, signal.SIGCONT)
    assert bench.server.wait(first) == 0, (tmp_path / "e1").read_text()
    assert csv.read_bytes() == bench.csv and not temporary.exists()


def _head(result, n: int) -> dict:
    """The array fields of ``result`` cut to its first ``n`` samples."""
    from rotorsim.results import NodeMotion

    out = {k: getattr(result, k)[:n] for k in ("t", "speed", "angle", "acceleration", "bearing_fy", "bearing_fz")}
    for frame in ("stationary", "rotating"):
        out[frame] = NodeMotion(*(getattr(getattr(result, frame), k)[:n] for k in ("y", "z", "gamma", "beta")))
    return out


def links(tmp_path: Path, source: Path, suffix: str) -> dict[str, Path]:
    """The source itself, a symlink and a hard link to it (same inode, other names)."""
    symlink, hardlink = tmp_path / f"symlink{suffix}", tmp_path / f"hardlink{suffix}"
    symlink.symlink_to(source)
    os.link(source, hardlink)
    return {"itself": source, "symlink": symlink, "hard link": hardlink}


@pytest.mark.parametrize("how", ["itself", "symlink", "hard link"])
@pytest.mark.parametrize("command", ["simulate --out", "simulate --plot", "replay --csv", "replay --plot", "fmu -o"])
def test_an_output_never_overwrites_an_input(bench, tmp_path, command, how):
    """``replay run.mcap --csv run.mcap`` and ``simulate s.toml --out s.toml`` destroyed their input."""
    kind, option = command.split()
    if kind == "fmu" and how == "itself":
        pytest.skip("the FMU must end in .fmu, which a scenario does not")
    source = tmp_path / ("s.toml" if kind != "replay" else "run.mcap")
    source.write_bytes(bench.scenario.read_bytes() if kind != "replay" else bench.log.read_bytes())
    before = source.read_bytes()
    target = links(tmp_path, source, ".fmu" if kind == "fmu" else source.suffix)[how]
    args = {"simulate": ["simulate", source, option, target, "--quiet"], "replay": ["replay", source, option, target],
            "fmu": ["fmu", source, option, target]}[kind]  # fmt: skip
    status, err, _ = bench.run([*args, "--force"])  # even with --force
    assert status == 2, err
    line = one_line(err)
    assert line.startswith(f"rotorsim: error: {target}: ") and "input" in line, line
    assert source.read_bytes() == before
    assert not os.path.exists(partial_name(target))


def test_an_existing_output_needs_force(bench, tmp_path):
    csv = tmp_path / "run.csv"
    csv.write_bytes(OLD)
    status, err, _ = bench.run(["replay", bench.log, "--csv", csv])
    assert status == 2 and one_line(err) == f"rotorsim: error: {csv}: exists; give --force to overwrite it"
    assert csv.read_bytes() == OLD
    status, err, _ = bench.run(["replay", bench.log, "--csv", csv, "--force"])
    assert status == 0, err
    assert csv.read_bytes() == bench.csv


def test_two_options_naming_one_file_are_refused(bench, tmp_path):
    out = tmp_path / "a.png"
    status, err, _ = bench.run(["replay", bench.log, "--csv", out, "--plot", out, "--force"])
    assert (
        status == 2 and one_line(err) == f"rotorsim: error: --csv and --plot name the same file {out}; give them different names"
    )
    assert not out.exists()


def test_a_killed_export_leaves_its_temporary_file_and_the_next_takes_it_over(bench, tmp_path):
    csv = tmp_path / "run.csv"
    csv.write_bytes(OLD)
    pid = bench.server.start(["replay", bench.log, "--csv", csv, "--force"], tmp_path, tmp_path / "o", tmp_path / "e")
    wait_for_bytes(Path(partial_name(csv)), 10_000)
    os.kill(pid, signal.SIGKILL)
    assert bench.server.wait(pid) == -signal.SIGKILL
    assert csv.read_bytes() == OLD and os.path.exists(partial_name(csv))  # the old file, untouched
    status, err, _ = bench.run(["replay", bench.log, "--csv", csv, "--force"])
    assert status == 0, err
    assert csv.read_bytes() == bench.csv and not os.path.exists(partial_name(csv))


# -- replay of things that are not logs --------------------------------------------------------------


def not_logs(tmp_path: Path, bench: Bench) -> dict[str, Path]:
    fifo = tmp_path / "fifo.mcap"
    os.mkfifo(fifo)
    data = bench.log.read_bytes()
    header_end = 8 + 9 + int.from_bytes(data[9:17], "little")
    files = {"empty": b"", "magic only": data[:8], "half a header": data[:12], "header only": data[:header_end]}
    out = {"FIFO": fifo, "directory": tmp_path, "character device": Path(os.devnull)}
    for name, content in files.items():
        path = tmp_path / (name.replace(" ", "_") + ".mcap")
        path.write_bytes(content)
        out[name] = path
    return out


@pytest.mark.parametrize("what", ["FIFO", "directory", "character device", "empty", "magic only", "half a header", "header only"])
def test_replay_refuses_what_is_not_a_log(bench, tmp_path, what):
    """An empty or magic-only file gave exit 0 "incomplete, 0 samples"; a FIFO blocked forever."""
    path = not_logs(tmp_path, bench)[what]
    status, err, seconds = bench.run(["replay", path])
    assert status == 2, err
    line = one_line(err)
    assert line.startswith(f"rotorsim: error: {path}: "), line
    if what in ("FIFO", "directory", "character device"):
        assert "not an MCAP file; replay reads regular files only" in line, line
        assert stat.S_ISFIFO(os.stat(path).st_mode) == (what == "FIFO")
    else:
        assert "no record" in line or "empty" in line or "holds no rotorsim record" in line, line


# -- full disk during an export ------------------------------------------------------------------------


def test_full_disk_during_csv_export_names_the_csv_and_keeps_the_old_file(bench, tmp_path):
    """Under a file-size limit ``replay --csv`` said "File too large" without naming the CSV and left half of it."""
    csv = tmp_path / "run.csv"
    csv.write_bytes(OLD)

    pid = bench.server.start(
        ["replay", bench.log, "--csv", csv, "--force"], tmp_path, tmp_path / "o", tmp_path / "e", fsize=200_000
    )
    status, err = bench.server.wait(pid), (tmp_path / "e").read_text()
    assert status == 2, err
    line = one_line(err)
    assert line == (
        f"rotorsim: error: writing {csv} failed: File too large; {csv} was not written; the previous run.csv is kept"
    ), line
    assert csv.read_bytes() == OLD and not os.path.exists(partial_name(csv))


def test_a_temporary_file_that_is_also_the_target_is_not_reused(tmp_path):
    """A SIGKILL between publishing (link) and removing the temporary name leaves two names for the
    finished file: the next export must not truncate it through the temporary name."""
    from rotorsim.safeio import atomic_output

    target = tmp_path / "run.csv"
    target.write_bytes(OLD)
    os.link(target, partial_name(target))
    with pytest.raises(RuntimeError):
        with atomic_output(target, force=True) as out:
            Path(out.temporary).write_bytes(b"new, but the export fails\n")
            raise RuntimeError("the export fails")
    assert target.read_bytes() == OLD and not os.path.exists(partial_name(target))
