"""Runs that go wrong: solver failure, instability, Ctrl-C, SIGTERM, SIGKILL, a full disk.

References:

- the same run without the fault (the simulation is deterministic, so the samples of an
  interrupted run must equal the first samples of the uninterrupted one, bit for bit);
- for files cut short (SIGKILL, full disk), the messages of the chunks that the mcap
  project's own stream reader reads completely: replay must recover exactly those;
- the contract of ``rotorsim simulate`` (README): errors are one line on stderr, exit 2;
  an interrupted run exits 130 and leaves its log closed.

Bugs outside the files this hardening may change are pinned as strict xfails; see the list
in docs/reliability.md. Example counts: tests/hardening/counts.py.
"""

from __future__ import annotations

import dataclasses
import errno
import importlib.util
import io
import json
import linecache
import math
import os
import re
import resource
import signal
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mcap
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.exceptions import EndOfFile
from mcap.records import Message
from mcap.stream_reader import StreamReader

import rotorsim.timedomain.model as integrator_module  # where simulate()'s solve_ivp is called
from rotorsim import mcaplog, safeio
from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.profiles import SpeedTable
from rotorsim.scenario import load, run_settings
from rotorsim.simulate import Force, Loads, SolverSettings, simulate

from .conftest import RPM, SCENARIOS
from .hardening import counts
from .hardening.logcheck import mcap_view

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("mcap_crash_writer", Path(__file__).with_name("mcap_crash_writer.py"))
crash_writer = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(crash_writer)

#: Faults injected by the deterministic tests below, and MCAP files read back after a fault
#: (docs/reliability.md; the hypothesis tests add their example counts).
DETERMINISTIC_FAULTS = 30
RECOVERED_FILES = 23

# A constant-speed run of the general rotor with unbalance and gravity, reduced model: about
# 4 s of simulated time per second on the test machine, 5 kB per simulated ms in the log.
# solve_ivp (DOP853), not the default exact transition, which runs it ~100 times faster: the
# faults below need a run that is still going when they strike (a second writer, a signal).
FAULT_SCENARIO = (
    (SCENARIOS / "runup_general_rotor.toml").read_text().split("[simulation]")[0]
    + """[simulation]
profile = "constant"
speed_rpm = 3000.0
duration = {duration}
sample_rate = 2000.0
modes = 6
method = "DOP853"
initial = "steady"
outputs = [1, 4, 8]
"""
)


def write_scenario(directory: Path, duration: float) -> Path:
    path = directory / "fault.toml"
    path.write_text(FAULT_SCENARIO.format(duration=duration))
    return path


def reference_run(path: Path, duration: float):
    """The run that ``rotorsim simulate path`` makes, in this process, cut to ``duration``."""
    scenario = load(path)
    rs = dataclasses.replace(run_settings(scenario), duration=duration)
    system = assemble(scenario.rotor)
    return simulate(
        system,
        rs.kinematics,
        rs.duration,
        sample_rate=rs.sample_rate,
        modes=rs.modes,
        loads=rs.loads,
        solver=rs.solver,
        initial=rs.initial,
        amplitude_limit=rs.amplitude_limit,
        nodes=rs.nodes,
    )


def assert_prefix(result, reference, n):
    assert result.samples == n
    if n == 0:
        return  # without the run metadata the node count is unknown: shapes (0, 0)
    for name in ("t", "speed", "angle", "bearing_fy", "bearing_fz"):
        np.testing.assert_array_equal(getattr(result, name), getattr(reference, name)[:n])
    for frame in ("stationary", "rotating"):
        for k in ("y", "z", "gamma", "beta"):
            np.testing.assert_array_equal(getattr(getattr(result, frame), k), getattr(getattr(reference, frame), k)[:n])


def messages_in_whole_chunks(path) -> int:
    """What the mcap project's stream reader gets out of a file that may be cut short."""
    count = 0
    try:
        for record in StreamReader(io.BytesIO(Path(path).read_bytes()), validate_crcs=True).records:
            count += isinstance(record, Message)
    except (EndOfFile, struct.error):  # where the file was cut (struct.error: inside a message index)
        pass
    return count


def cli(*args, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "rotorsim.cli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        **kwargs,
    )


def replay_json(path) -> dict:
    proc = subprocess.run(
        [sys.executable, "-m", "rotorsim.cli", "replay", str(path), "--json"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    return json.loads(proc.stdout)


def wait_for_bytes(path: Path, minimum: int, proc, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if path.exists() and path.stat().st_size >= minimum:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the run ended early: {proc.stderr.read()}")
        time.sleep(0.02)
    raise AssertionError("the run wrote too little in time")


# -- solver failure and instability (library) -----------------------------------------------------


#: The integrator of the tests about its failures ("auto" takes the exact transition at constant speed).
DOP853 = SolverSettings(method="DOP853")


@pytest.fixture(scope="module")
def uniform():
    return assemble(load(SCENARIOS / "jei_lee_uniform_shaft.toml").rotor)


def test_solver_failure_is_reported_with_time_and_speed(uniform, monkeypatch):
    real = integrator_module.solve_ivp

    def failing(fun, span, y0, **kw):
        sol = real(fun, span, y0, **kw)
        if span[1] > 0.25:  # the third segment fails, as an integrator that gives up
            sol.success, sol.message = False, "Required step size is less than spacing between numbers."
        return sol

    monkeypatch.setattr(integrator_module, "solve_ivp", failing)
    result = simulate(
        uniform, SpeedTable.constant(1000 / RPM), 1.0, sample_rate=200.0, modes=4, loads=Loads(), initial="sag", solver=DOP853
    )
    assert result.status == "failed"
    assert "solver failed at t = 0.3 s, speed 1000.0 rpm" in result.message, result.message
    assert "spacing between numbers" in result.message
    # Every sample the solver returned is kept, those of the failing segment too.
    assert result.samples == 60 and result.t[-1] == pytest.approx(0.295)


def nan_force(after: float):
    return Force(3, function=lambda t: (math.nan, 0.0) if t > after else (0.0, 0.0))


def test_nan_in_the_equations_is_a_failure_not_a_nan_result(uniform):
    result = simulate(
        uniform,
        SpeedTable.constant(1000 / RPM),
        0.3,
        sample_rate=500.0,
        modes=4,
        loads=Loads(forces=(nan_force(0.15),)),
        solver=DOP853,
    )
    assert result.status == "failed", result.message
    assert "t = 0.148 s, speed 1000.0 rpm" in result.message, result.message
    assert np.all(np.isfinite(result.stationary.y))


def test_failed_run_keeps_the_samples_before_the_failure(uniform):
    result = simulate(
        uniform,
        SpeedTable.constant(1000 / RPM),
        0.3,
        sample_rate=500.0,
        modes=4,
        loads=Loads(forces=(nan_force(0.15),)),
        solver=DOP853,
    )
    assert result.status == "failed"
    assert result.samples >= 75  # 0 .. 0.148 s at 500 Hz


def test_failure_before_the_first_sample_of_a_segment_is_reported(uniform):
    result = simulate(
        uniform,
        SpeedTable.constant(1000 / RPM),
        0.3,
        sample_rate=500.0,
        modes=4,
        loads=Loads(forces=(nan_force(0.0),)),
        solver=DOP853,
    )
    assert result.status == "failed" and "rpm" in result.message


def test_solver_exception_is_reported_with_time_and_speed(uniform, monkeypatch):
    real = integrator_module.solve_ivp

    def raising(fun, span, y0, **kw):
        if span[0] > 0.15:
            raise np.linalg.LinAlgError("Singular matrix")
        return real(fun, span, y0, **kw)

    monkeypatch.setattr(integrator_module, "solve_ivp", raising)
    result = simulate(
        uniform, SpeedTable.constant(1000 / RPM), 0.5, sample_rate=200.0, modes=4, loads=Loads(), initial="sag", solver=DOP853
    )
    assert result.status == "failed"
    assert "t = 0.2 s" in result.message and "1000.0 rpm" in result.message, result.message


def test_violent_instability_is_reported_as_unstable_with_time_and_speed(uniform):
    """A cross-coupled bearing stiffness of 1e10 N/m: growth rate 2.8e4 1/s at 1000 rpm."""
    rotor = dataclasses.replace(
        uniform.rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, 0.0, 1e10) for b in uniform.bearings)
    )
    result = simulate(assemble(rotor), SpeedTable.constant(1000 / RPM), 0.5, sample_rate=1000.0, initial="rest")
    assert result.status == "unstable" and "speed 1000.0 rpm" in result.message, result.message
    assert result.samples >= 1


def test_instability_is_reported_with_time_and_speed(uniform):
    """4500 rpm is inside the instability band 4368 .. 4724 rpm of this shaft (Table 2)."""
    result = simulate(
        uniform, SpeedTable.constant(4500 / RPM), 2.0, sample_rate=500.0, modes=4, initial="sag", amplitude_limit=1e-3
    )
    assert result.status == "unstable"
    assert "passed the limit 0.001 m at t = " in result.message and "speed 4500.0 rpm" in result.message, result.message
    radius = result.stationary.radius().max(axis=1)
    assert radius[-1] > 1e-3 and np.all(radius[:-1] <= 1e-3)  # the run stops at the sample that crossed
    assert f"t = {result.t[-1]:.6g} s" in result.message


# -- interrupts ------------------------------------------------------------------------------------


def recorder_for(path, scenario, rs, system, flush_every_s=0.5):
    return mcaplog.RunRecorder(
        path,
        nodes=tuple(rs.nodes),
        bearing_nodes=tuple(b.node for b in system.bearings),
        metadata=mcaplog.run_metadata(scenario, rs, rs.modes),
        scenario_name="fault.toml",
        scenario_text=scenario.text,
        flush_every_s=flush_every_s,
    )


def test_keyboard_interrupt_inside_simulate_keeps_the_log(tmp_path):
    """Ctrl-C lands in the solver (in the right-hand side) of a run recorded as it goes."""
    scenario = load(write_scenario(tmp_path, 0.6))
    rs = run_settings(scenario)
    system = assemble(scenario.rotor)

    def run(force, sink=None):
        return simulate(
            system, rs.kinematics, rs.duration, sample_rate=rs.sample_rate, modes=rs.modes, initial=rs.initial,
            loads=dataclasses.replace(rs.loads, forces=(force,)), nodes=rs.nodes, sink=sink,
        )  # fmt: skip

    def ctrl_c(t):
        if t > 0.35:
            raise KeyboardInterrupt
        return (0.0, 0.0)

    reference = run(Force(4, function=lambda t: (0.0, 0.0)))
    path = tmp_path / "interrupted.mcap"
    with pytest.raises(KeyboardInterrupt):
        with recorder_for(path, scenario, rs, system, flush_every_s=100.0) as recorder:  # all in one open chunk

            def sink(b):
                recorder.write_block(b.t, b.speed, b.angle, b.acceleration, b.stationary, b.rotating, b.bearing_fy, b.bearing_fz)

            run(Force(4, function=ctrl_c), sink)
    written = recorder.samples
    assert written == 600  # the three segments before the one interrupted
    run_back = mcaplog.read_run(path)
    assert run_back.summary is None and not run_back.complete
    assert any("KeyboardInterrupt" in p for p in run_back.problems), run_back.problems
    assert_prefix(run_back.result, reference, written)
    view = mcap_view(path)  # closed properly: footer and a summary that counts what is there
    assert view.closed and view.summary_messages == view.messages == written


@pytest.fixture(scope="module")
def long_run(tmp_path_factory):
    directory = tmp_path_factory.mktemp("long")
    return directory, write_scenario(directory, 60.0)


#: The line ``rotorsim simulate --out`` prints when interrupted: how many samples the log keeps.
INTERRUPTED = re.compile(
    r"rotorsim: interrupted; the log (?P<log>.+) was closed without a summary \(the run did not finish\) and keeps "
    r"(?P<samples>\d+) samples( \(t = \S+ \.\. \S+ s\))?; it is readable by any MCAP reader"
)


@pytest.mark.parametrize("sig, name", [(signal.SIGINT, "KeyboardInterrupt"), (signal.SIGTERM, "Terminated")])
def test_interrupted_cli_run_closes_its_log(long_run, sig, name):
    directory, scenario = long_run
    log = directory / f"{name}.mcap"
    # SIGINT is ignored in children of a non-interactive shell; give the child Python's default.
    proc = cli("simulate", scenario, "--out", log, "--quiet", preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    wait_for_bytes(log, 400_000, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    (line,) = err.splitlines()
    said = INTERRUPTED.fullmatch(line)
    assert said and said["log"] == str(log), line
    run = mcaplog.read_run(log)
    assert run.summary is None and not run.complete and any(name in p for p in run.problems), run.problems
    assert int(said["samples"]) == run.result.samples  # the message counts what the file keeps
    view = mcap_view(log)  # footer and a summary that agrees with the records: any reader works
    assert view.closed and view.summary_messages == view.messages == run.result.samples
    assert_prefix(run.result, reference_run(scenario, run.result.t[-1] + 0.01), run.result.samples)
    assert replay_json(log)["samples"] == run.result.samples


def test_sigkilled_cli_run_is_replayed_up_to_the_last_chunk(long_run):
    directory, scenario = long_run
    log = directory / "killed.mcap"
    proc = cli("simulate", scenario, "--out", log, "--quiet")
    wait_for_bytes(log, 400_000, proc)
    proc.kill()
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    whole = messages_in_whole_chunks(log)
    run = mcaplog.read_run(log)
    assert whole > 500 and run.result.samples == whole
    assert "the writer did not finish" in " ".join(run.problems)
    assert_prefix(run.result, reference_run(scenario, run.result.t[-1] + 0.01), whole)
    info = replay_json(log)
    assert info["samples"] == whole and info["status"] == "incomplete" and not info["complete"]


# -- a full disk ------------------------------------------------------------------------------------


def limited(n_bytes: int):
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (n_bytes, n_bytes))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() then fails with EFBIG instead of killing

    return preexec


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    directory = tmp_path_factory.mktemp("short")
    scenario = write_scenario(directory, 3.0)
    return directory, scenario, reference_run(scenario, 3.0)


@pytest.mark.parametrize("limit", [150, 40_000, 300_000], ids=["in the header", "in the first chunk", "after 4 chunks"])
def test_full_disk_stops_the_run_with_one_line_and_keeps_what_was_written(short_run, limit):
    directory, scenario, reference = short_run
    log = directory / f"full-{limit}.mcap"
    proc = cli("simulate", scenario, "--out", log, "--quiet", preexec_fn=limited(limit))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert "Traceback" not in err
    (line,) = err.splitlines()
    assert line.startswith(f"rotorsim: error: [Errno {errno.EFBIG}] ") and "File too large" in line and str(log) in line, line
    assert log.stat().st_size <= limit
    view = mcap_view(log)  # closed as far as the limit allowed, or cut after a whole record; no CRC fails
    kept = int(re.search(r"The file keeps (\d+) samples", line).group(1))
    assert kept == view.messages  # the message counts what the file keeps
    if limit == 150:  # the run description did not fit: nothing to replay, said in one line
        assert kept == 0
        with pytest.raises(mcaplog.RunFormatError, match="holds no rotorsim record"):
            mcaplog.read_run(log)
        return
    run = mcaplog.read_run(log)
    assert run.result.samples == kept
    assert_prefix(run.result, reference, kept)
    assert replay_json(log)["samples"] == kept
    if limit == 300_000:
        assert kept > 500


ENOSPC_WRAPPER = ROOT / "tests" / "hardening" / "full_disk_cli.py"


def test_no_space_left_on_device_stops_the_run_cleanly(short_run):
    """ENOSPC, the full disk proper: the wrapper script makes the log's file fail after N bytes."""
    directory, scenario, reference = short_run
    log = directory / "enospc.mcap"
    proc = subprocess.run(
        [sys.executable, str(ENOSPC_WRAPPER), "200000", "simulate", str(scenario), "--out", str(log), "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert "No space left on device" in line and "read_run" in line, line
    view = mcap_view(log)
    kept = int(re.search(r"The file keeps (\d+) samples", line).group(1))
    assert kept == view.messages > 200
    run = mcaplog.read_run(log)
    assert_prefix(run.result, reference, kept)


# -- injected at any line of the writer -------------------------------------------------------------

_WATCHED = (os.path.dirname(mcap.__file__), os.path.dirname(os.path.abspath(mcaplog.__file__)), os.path.abspath(safeio.__file__))
_SOURCE = crash_writer.indexed_run(0, 600)


class _Interrupt:
    """A trace function that raises KeyboardInterrupt at the k-th line run in mcap, rotorsim.mcaplog
    or rotorsim.safeio, or at the first line for which ``when(frame)`` is true: an asynchronous
    interrupt (Ctrl-C, SIGTERM turned into an exception) landing on that line."""

    def __init__(self, k: int = 0, when=None):
        self.k, self.when, self.lines, self.fired, self.where = k, when, 0, False, None

    def calls(self, frame, event, arg):
        if not self.fired and frame.f_code.co_filename.startswith(_WATCHED):
            return self.each_line
        return None

    def each_line(self, frame, event, arg):
        if self.fired:
            return None
        if event == "line":
            self.lines += 1
            if self.lines == self.k or (self.when is not None and self.when(frame)):
                self.fired, self.where = True, frame.f_code.co_name
                raise KeyboardInterrupt(f"at line {frame.f_lineno} of {frame.f_code.co_name}")
        return self.each_line


def _record_with_interrupt(path: str, trap: _Interrupt, arm_at_block: int = -1) -> tuple[int, int]:
    """Write _SOURCE in blocks of 50 (a chunk every 101 samples) under ``trap``, armed from
    block ``arm_at_block`` on. Returns the samples of the write_block calls that returned, and
    the samples the recorder had accepted (part of an interrupted block may be)."""
    returned = 0
    recorder = None
    if arm_at_block < 0:  # from the opening of the log on
        sys.settrace(trap.calls)
    try:
        with mcaplog.RunRecorder(
            path, nodes=_SOURCE.nodes, bearing_nodes=_SOURCE.bearing_nodes, metadata={"purpose": "interrupt"},
            scenario_name="s.toml", scenario_text=crash_writer.SCENARIO, flush_every_s=0.1,
        ) as recorder:  # fmt: skip
            try:
                for block, start in enumerate(range(0, _SOURCE.samples, 50)):
                    if block == arm_at_block:
                        sys.settrace(trap.calls)
                    recorder.write_block(*crash_writer.block_args(_SOURCE, start, start + 50))
                    returned = start + 50
                recorder.finish({"status": "ok"})
            finally:
                sys.settrace(None)
    except KeyboardInterrupt:
        assert trap.fired
    finally:
        sys.settrace(None)
    return returned, recorder.samples if recorder is not None else 0


def _lines_in_a_run() -> int:
    if not hasattr(_lines_in_a_run, "count"):
        with tempfile.TemporaryDirectory() as tmp:
            trap = _Interrupt(k=10**12)
            _record_with_interrupt(os.path.join(tmp, "count.mcap"), trap)
            _lines_in_a_run.count = trap.lines
    return _lines_in_a_run.count


def check_interrupted_log(path, returned: int, accepted: int, trap: _Interrupt) -> None:
    """The file of an interrupted recorder: valid for mcap's readers (CRCs on, a summary that
    counts what is there, or none) and holding every accepted sample, bit for bit."""
    if not os.path.exists(path) or not os.path.getsize(path):  # interrupted before the first byte: nothing to read
        assert accepted == 0
        return
    view = mcap_view(path)
    assert view.closed, "an interrupt that Python sees must leave a closed file"
    try:
        run = mcaplog.read_run(path)
    except mcaplog.RunFormatError:  # interrupted before the run description was written
        assert accepted == 0 and view.messages == 0
        return
    n = run.result.samples
    assert n == view.messages  # rotorsim reads what mcap reads: nothing more, nothing less
    assert returned <= accepted == n <= _SOURCE.samples, (trap.k, trap.where, returned, accepted, n, run.problems)
    np.testing.assert_array_equal(run.result.t, _SOURCE.t[:n])
    np.testing.assert_array_equal(run.result.rotating.beta, _SOURCE.rotating.beta[:n])
    if view.summary_messages is not None:
        assert view.summary_messages == n
    if not trap.fired:
        assert run.complete and n == _SOURCE.samples


def check_interrupt_at(fraction: float) -> None:
    trap = _Interrupt(k=1 + int(fraction * (_lines_in_a_run() - 1)))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.mcap")
        returned, accepted = _record_with_interrupt(path, trap)
        check_interrupted_log(path, returned, accepted, trap)


@settings(
    max_examples=counts.examples("test_interrupt_at_any_line_of_the_writer"), derandomize=True, deadline=None, database=None
)
@given(st.floats(0.0, 1.0))
def test_interrupt_at_any_line_of_the_writer(fraction):
    check_interrupt_at(fraction)


@pytest.mark.slow
@settings(max_examples=counts.examples("test_interrupt_at_any_line_of_the_writer_slow", slow=True), deadline=None, database=None)
@given(st.floats(0.0, 1.0))
def test_interrupt_at_any_line_of_the_writer_slow(fraction):
    check_interrupt_at(fraction)


def _in(function: str, path_part: str, source: str = ""):
    def when(frame):
        code = frame.f_code
        line = linecache.getline(code.co_filename, frame.f_lineno)
        return code.co_name == function and path_part in code.co_filename and source in line

    return when


def test_ctrl_c_in_the_middle_of_a_record_keeps_the_samples_accepted(tmp_path):
    """Ctrl-C while a block's records go into the chunk in progress: the earlier blocks are all kept
    (it was a strict xfail with mcap's Writer, whose add_message could leave half a record)."""
    trap = _Interrupt(when=_in("write_block", os.path.join("mcaplog", "writer.py"), "buffer +="))
    returned, accepted = _record_with_interrupt(str(tmp_path / "cut.mcap"), trap, arm_at_block=11)
    assert trap.fired and returned == accepted == 550
    check_interrupted_log(tmp_path / "cut.mcap", returned, accepted, trap)


#: Lines where an interrupt once did harm, or could: the end of finish(), a record written but not
#: yet accounted for, a write cut in two, mcap's record builder swapping its buffer, the closing,
#: the chunk index, each in the first block and in the twelfth; and the header, before any byte
#: (armed from the opening on).
_WRITER = os.path.join("mcaplog", "writer.py")
_DELICATE = {
    f"{name}, block {block}": (function, path_part, line, block)
    for name, function, path_part, line in [
        ("end of finish", "finish", _WRITER, '_state = "finished"'),
        ("written not counted", "_commit", _WRITER, "sink.flush()"),
        ("write cut", "write", _WRITER, "view = view[n:]"),
        ("buffer swap", "end", os.path.join("mcap", "data_stream.py"), "BytesIO()"),
        ("closing", "_close", _WRITER, "closed=True"),
        ("index", "_write_chunk", _WRITER, "self._chunk_indexes.append("),
    ]
    for block in (0, 11)
}
_DELICATE["header, opening"] = ("_write_header", _WRITER, "self._commit(", -1)


@pytest.mark.parametrize("function, path_part, line, arm_at_block", list(_DELICATE.values()), ids=list(_DELICATE))
def test_ctrl_c_anywhere_in_the_writer_is_still_a_keyboard_interrupt(tmp_path, function, path_part, line, arm_at_block):
    """Ctrl-C at these lines: still a KeyboardInterrupt (once a ValueError, I/O on a closed file,
    a strict xfail), and the file is valid for mcap's readers with every accepted sample."""
    trap = _Interrupt(when=_in(function, path_part, line))
    returned, accepted = _record_with_interrupt(str(tmp_path / "end.mcap"), trap, arm_at_block=arm_at_block)
    assert trap.fired, "the line was never reached"
    check_interrupted_log(tmp_path / "end.mcap", returned, accepted, trap)


# -- damaged logs ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cli_log(short_run):
    directory, scenario, reference = short_run
    log = directory / "complete.mcap"
    proc = cli("simulate", scenario, "--out", log, "--quiet")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    return _Log(log.read_bytes(), reference)


class _Log:
    """A log and the run it holds, short in a failure report (hypothesis prints the arguments)."""

    def __init__(self, data: bytes, reference):
        self.data, self.reference = data, reference

    def __repr__(self):
        return f"<log of {len(self.data)} bytes>"


@st.composite
def damage(draw, size: int):
    """A cut, flipped bytes and zeroed stretches, anywhere in a file of ``size`` bytes."""
    cut = draw(st.one_of(st.just(size), st.integers(0, size)))
    flips = draw(st.lists(st.tuples(st.integers(0, size - 1), st.integers(1, 255)), max_size=4))
    zeros = draw(st.lists(st.tuples(st.integers(0, size - 1), st.integers(1, 4096)), max_size=2))
    return cut, flips, zeros


def check_damaged(data: bytes, reference, how) -> None:
    cut, flips, zeros = how
    damaged = bytearray(data)
    for at, mask in flips:
        damaged[at] ^= mask
    for at, length in zeros:
        damaged[at : at + length] = bytes(len(damaged[at : at + length]))
    damaged = bytes(damaged[:cut])
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "damaged.mcap")
        Path(path).write_bytes(damaged)
        try:
            run = mcaplog.read_run(path)
        except mcaplog.RunFormatError as err:  # a file that no longer is a rotorsim run: one clear line
            assert "\n" not in str(err)
            return
    result = run.result
    if damaged == data:
        assert run.complete and result.samples == reference.samples
        return
    assert not run.complete and run.problems
    if result.samples == 0:
        return
    # Every sample recovered is one the writer wrote, bit for bit (damaged chunks are dropped).
    index = np.searchsorted(reference.t, result.t)
    assert np.all(index < reference.samples)
    np.testing.assert_array_equal(reference.t[index], result.t)
    np.testing.assert_array_equal(reference.stationary.y[index], result.stationary.y)
    np.testing.assert_array_equal(reference.bearing_fz[index], result.bearing_fz)


def test_damaged_bearing_list_alone_falls_back_to_the_first_message(cli_log):
    """Found by the hypothesis test below: a flipped byte that spoils only the bearing-node
    list of the run and channel metadata (their node lists intact) left the reader with one
    half of the layout and a TypeError. Both halves now come from one place."""
    damaged = bytearray(cli_log.data)
    key = b"bearing_nodes"
    at = 0
    while (at := damaged.find(key, at)) >= 0:
        value = at + len(key) + 4  # the 4-byte length of the value follows the key
        assert damaged[value : value + 1] == b"["
        damaged[value] = ord("{")  # no longer a JSON list
        at = value
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "damaged.mcap")
        Path(path).write_bytes(bytes(damaged))
        run = mcaplog.read_run(path)
    assert "recorded nodes taken from the first message (run metadata lost)" in run.problems
    assert run.result.samples == cli_log.reference.samples
    np.testing.assert_array_equal(run.result.bearing_fz, cli_log.reference.bearing_fz)


@settings(
    max_examples=counts.examples("test_damaged_log_is_read_or_refused_cleanly"),
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_damaged_log_is_read_or_refused_cleanly(cli_log, data):
    check_damaged(cli_log.data, cli_log.reference, data.draw(damage(len(cli_log.data))))


@pytest.mark.slow
@settings(
    max_examples=counts.examples("test_damaged_log_is_read_or_refused_cleanly_slow", slow=True),
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_damaged_log_is_read_or_refused_cleanly_slow(cli_log, data):
    check_damaged(cli_log.data, cli_log.reference, data.draw(damage(len(cli_log.data))))
