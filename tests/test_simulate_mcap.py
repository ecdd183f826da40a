"""simulate -> MCAP -> replay, end to end through the library and the CLI.

Reference: the in-memory result of the same run (exact equality: the log stores float64).
Faults: SIGTERM and SIGKILL of a running ``rotorsim simulate --out`` leave a readable file.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np

from rotorsim.assembly import assemble
from rotorsim.mcaplog import RunRecorder, read_run, run_metadata
from rotorsim.scenario import load, run_settings
from rotorsim.simulate import simulate

from .conftest import SCENARIOS, cli_inprocess

RUNUP = SCENARIOS / "runup_general_rotor.toml"


def test_library_round_trip_is_exact(tmp_path):
    scenario = load(RUNUP)
    rs = run_settings(scenario)
    system = assemble(scenario.rotor)
    path = tmp_path / "run.mcap"
    with RunRecorder(
        path,
        nodes=rs.nodes,
        bearing_nodes=tuple(b.node for b in system.bearings),
        metadata=run_metadata(scenario, rs, 6),
        scenario_name=RUNUP.name,
        scenario_text=scenario.text,
    ) as rec:
        result = simulate(
            system,
            rs.kinematics,
            0.3,
            sample_rate=rs.sample_rate,
            modes=6,
            loads=rs.loads,
            initial=rs.initial,
            nodes=rs.nodes,
            sink=lambda b: rec.write_block(
                b.t, b.speed, b.angle, b.acceleration, b.stationary, b.rotating, b.bearing_fy, b.bearing_fz
            ),
        )
        rec.finish({"status": result.status, "samples": result.samples, "peaks": result.peaks()})
    run = read_run(path)
    assert run.complete and not run.problems
    r = run.result
    for name in ("t", "speed", "angle", "acceleration", "bearing_fy", "bearing_fz"):
        np.testing.assert_array_equal(getattr(r, name), getattr(result, name))
    for frame in ("stationary", "rotating"):
        for k in ("y", "z", "gamma", "beta"):
            np.testing.assert_array_equal(getattr(getattr(r, frame), k), getattr(getattr(result, frame), k))
    assert r.nodes == result.nodes and run.scenario_text == scenario.text
    assert run.summary["samples"] == result.samples


def short_scenario(tmp_path, duration=3.0, rate=2000.0, method=None):
    text = RUNUP.read_text().replace("duration = 2.0              # s: 10000 rpm/s", f"duration = {duration}")
    text = text.replace("sample_rate = 2000.0        # Hz", f"sample_rate = {rate}")
    text = re.sub(r"^modes = \d+ ", "modes = 0 ", text, count=1, flags=re.M)  # the full model: a run of seconds
    if method is not None:
        text = text.replace("modes = 0 ", f'method = "{method}"\nmodes = 0 ', 1)
    assert "modes = 0 " in text
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def cli(*args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "rotorsim.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw
    )


def wait_for_samples(path, minimum_bytes=200_000, timeout=60):
    end = time.time() + timeout
    while time.time() < end:
        if path.exists() and path.stat().st_size > minimum_bytes:
            return
        time.sleep(0.05)
    raise AssertionError("the run wrote nothing in time")


def test_cli_simulate_out_and_replay_json(tmp_path, capsys):
    log = tmp_path / "r.mcap"
    proc = subprocess.run(
        [sys.executable, "-m", "rotorsim.cli", "simulate", str(RUNUP), "--out", str(log), "--json", "--modes", "6"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "ok" and summary["samples"] == 4001 and summary["t_end_s"] == 2.0
    assert [p["node"] for p in summary["peaks"]] == [1, 4, 8]
    # How it was integrated (docs/time-integration.md §4): the ramp by Magnus maps on the reduced model.
    how = summary["integration"]
    assert how["modes"] == 6 and how["method"] == "auto"
    assert {s["propagator"] for s in how["stretches"]} == {"magnus"}
    assert {s["model"] for s in how["stretches"]} == {"6 modes/plane"}
    assert how["stretches"][0]["t_start_s"] == 0.0 and how["stretches"][-1]["t_end_s"] == 2.0
    rep = cli_inprocess(capsys, "replay", str(log), "--json")  # the reader, in this process
    info = json.loads(rep.stdout)
    assert info["status"] == "ok" and info["samples"] == 4001 and info["complete"]


def test_sigterm_closes_the_log(tmp_path):
    log = tmp_path / "term.mcap"
    proc = cli(
        "simulate", str(short_scenario(tmp_path, method="DOP853")), "--out", str(log), "--quiet"
    )  # still running when signalled
    wait_for_samples(log)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    run = read_run(log)
    assert run.summary is None and not run.complete and run.result.samples > 100
    # Closed properly: the file ends with a footer, so nothing but the missing summary is reported.
    assert all("footer" not in p for p in run.problems), run.problems


def test_sigkill_leaves_a_readable_prefix(tmp_path, capsys):
    log = tmp_path / "kill.mcap"
    proc = cli(
        "simulate", str(short_scenario(tmp_path, method="DOP853")), "--out", str(log), "--quiet"
    )  # still running when signalled
    wait_for_samples(log)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    rep = cli_inprocess(capsys, "replay", str(log), "--json")  # the reader, in this process
    assert rep.returncode == 0, rep.stderr
    info = json.loads(rep.stdout)
    assert not info["complete"] and info["samples"] > 100 and info["problems"]


def test_progress_bar_on_long_runs(tmp_path):
    """Runs longer than a second show a progress bar on stderr (forced on without a terminal)."""
    import os as _os

    env = dict(_os.environ, ROTORSIM_PROGRESS="1")
    proc = subprocess.run(
        # solve_ivp: a run of more than the bar's 1 s delay (the default Magnus maps take less)
        [
            sys.executable,
            "-m",
            "rotorsim.cli",
            "simulate",
            str(short_scenario(tmp_path, duration=1.5, method="DOP853")),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "%" in proc.stderr and "rpm" in proc.stderr and "[#" in proc.stderr
    assert json.loads(proc.stdout)["status"] == "ok"
