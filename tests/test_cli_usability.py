"""The command line as an engineer uses it: units, CSV and DataFrames, plots, pipes, install.

References: the library results of the same analyses (the CLI only converts units and
formats), the unit definitions (1 rpm = π/30 rad/s, f = ω/2π), the harmonic balance
(Eqs. 39-40) for the gravity 2× peak a run-up reports, and the files themselves.
"""

import json
import math
import re
import subprocess
import sys
import tomllib
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from rotorsim.cli import Units, main

from .conftest import ROOT, SCENARIOS

RPM = 30 / math.pi
GENERAL = str(SCENARIOS / "jei_lee_general_rotor.toml")


def run_json(capsys, *argv):
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr()
    return json.loads(out.out), out.err


def assert_same_in_other_units(a, b):
    """``a`` (rpm keys) and ``b`` (rad/s keys) hold the same values, at any depth of the payload."""
    if isinstance(a, dict):
        for key, value in a.items():
            if key.endswith("_rpm"):
                other = b[key[:-4] + "_rad_s"]
                if value is None or other is None:
                    assert value is other, key
                    continue
                np.testing.assert_allclose(np.array(other, dtype=float), np.array(value, dtype=float) / RPM, rtol=1e-9)
            else:
                assert_same_in_other_units(value, b[key])
    elif isinstance(a, list) and any(isinstance(v, (dict, list)) for v in a):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same_in_other_units(x, y)
    else:
        assert json.dumps(b) == json.dumps(a) or np.allclose(np.array(b, float), np.array(a, float))


@pytest.mark.parametrize(
    "command",
    [
        ["whirl", GENERAL, "--speed", "{s}", "--count", "4"],
        ["critical", GENERAL, "--count", "4"],
        ["campbell", GENERAL, "--speeds", "0:{s}:3", "--count", "3"],
        ["stability", GENERAL, "--speeds", "0:{s}:5"],
        ["response", GENERAL, "--speeds", "0:{s}:4", "--nodes", "1", "8"],
    ],
)
def test_si_units_equal_rpm_converted(capsys, command):
    rpm = [c.format(s=10000) for c in command]
    si = [c.format(s=repr(10000 / RPM)) for c in command]
    a, _ = run_json(capsys, *rpm)
    b, _ = run_json(capsys, *si, "--units", "si")
    assert not [k for k in b if k.endswith("_rpm")] and not [k for k in a if k.endswith("_rad_s")]
    assert_same_in_other_units(a, b)
    for key in b:
        if key.endswith("_hz"):  # "Hz where natural": whirl and critical frequencies
            stem = key.replace("frequencies_hz", "speeds_rad_s")
            np.testing.assert_allclose(b[key], np.array(b[stem]) / (2 * math.pi))


def test_units_helper_converts_every_speed_key():
    u = Units("rpm")
    out = u.keys(
        {"speed_rad_s": np.array([0.0, math.pi]), "nested": [{"x_rad_s": 1.0}], "a_rad_s2": 2.0, "g_per_s": float("nan")}
    )
    assert out == {"speed_rpm": [0.0, 30.0], "nested": [{"x_rpm": 30 / math.pi}], "a_rpm_per_s": 60 / math.pi, "g_per_s": None}
    assert Units("si").keys({"speed_rpm": 30.0}) == {"speed_rad_s": math.pi}


@pytest.mark.parametrize(
    "command,rows,column",
    [
        (["whirl", GENERAL, "--speed", "20000", "--count", "5"], 5, "whirl_speed_rpm"),
        (["critical", GENERAL, "--count", "8"], 8, "critical_speed_rpm"),
        (["campbell", GENERAL, "--speeds", "0:10000:6", "--count", "3"], 6, "mode1_whirl_speed_rpm"),
        (["stability", GENERAL, "--speeds", "0:10000:11"], 11, "growth_rate_per_s"),
        (["response", GENERAL, "--speeds", "0:10000:7"], 7, "node8_gravity_2x_amplitude_m"),
    ],
)
def test_csv_of_every_analysis_reads_back_as_the_json(tmp_path, capsys, command, rows, column):
    import pandas as pd

    path = tmp_path / "out.csv"
    payload, err = run_json(capsys, *command, "--csv", str(path))
    assert f"wrote {path}" in err
    df = pd.read_csv(path)
    assert len(df) == rows and column in df.columns
    assert all(
        re.search(
            r"_(rpm|m|rad|per_s|hz)$|^(mode|number|direction|unstable|log_decrement|forward_share|multiplicity|whirl|plane|order)$|log_decrement$",
            c,
        )
        for c in df.columns
    )
    if command[0] == "whirl":
        np.testing.assert_array_equal(df["whirl_speed_rpm"].to_numpy(), payload["whirl_speeds_rpm"])
    if command[0] == "response":
        np.testing.assert_array_equal(
            df["node8_gravity_2x_amplitude_m"].to_numpy(), np.array(payload["gravity_2x_amplitude_m"])[:, 7]
        )


def test_dataframes_from_the_library(general_system):
    import pandas as pd

    from rotorsim.analysis.forced import response_sweep
    from rotorsim.orders import track_orders
    from rotorsim.profiles import SpeedTable
    from rotorsim.simulate import simulate

    resp = response_sweep(general_system, np.array([1000.0, 2000.0]) / RPM, nodes=[1, 8])
    df = resp.to_dataframe()
    assert isinstance(df, pd.DataFrame) and list(df["speed_rad_s"]) == [1000 / RPM, 2000 / RPM]
    assert df["node8_unbalance_phase_rad"].tolist() == resp.unbalance_phase[:, 1].tolist()
    run = simulate(general_system, SpeedTable.constant(3000 / RPM), 0.05, sample_rate=2000, modes=6, nodes=[1, 4])
    frame = run.to_dataframe()
    assert len(frame) == run.samples and frame["y_4"].tolist() == run.stationary.y[:, 1].tolist()
    tracked = track_orders(run).to_dataframe()
    assert {"t_s", "speed_rad_s", "node1_amplitude_1x_m", "node4_phase_2x_rad"} <= set(tracked.columns)


def test_plot_paths_are_printed(tmp_path, capsys):
    for argv in (
        ["whirl", GENERAL, "--speed", "20000"],
        ["campbell", GENERAL, "--speeds", "0:8000:5", "--count", "3"],
        ["stability", GENERAL, "--speeds", "0:8000:5"],
        ["response", GENERAL, "--speeds", "0:8000:5"],
    ):
        path = tmp_path / f"{argv[0]}.png"
        assert main([*argv, "--plot", str(path)]) == 0
        err = capsys.readouterr().err
        assert f"wrote {path}" in err and path.read_bytes()[:4] == b"\x89PNG"


def test_broken_pipe_ends_quietly():
    # 2001 speeds x 8 nodes: megabytes of JSON into a reader that stops after 100 bytes
    proc = subprocess.Popen(
        [sys.executable, "-m", "rotorsim", "response", GENERAL, "--speeds", "0:10000:2001", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.read(100)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "error" not in err, err
    assert proc.returncode in (0, 141)


def test_python_dash_m_rotorsim():
    proc = subprocess.run([sys.executable, "-m", "rotorsim", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.startswith("rotorsim ")


def test_install_metadata():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    required = " ".join(meta["dependencies"])
    for optional in ("fmpy", "libcosimpy", "ruff", "pandas"):
        assert optional not in required
    extras = meta["optional-dependencies"]
    assert any(d.startswith("fmpy") for d in extras["fmi"]) and any(d.startswith("libcosimpy") for d in extras["fmi"])
    assert {"fmpy", "libcosimpy", "pandas"} <= {re.split(r"[<>=]", d)[0] for d in extras["test"]}
    assert any(d.startswith("ruff") for d in extras["dev"])
    assert "pythonfmu>=0.7,<0.8" in meta["dependencies"]
    licence = (ROOT / "LICENSE").read_text()
    assert meta["license"]["text"] == "MIT" and licence.startswith("MIT License") and "rotorsim developers" in licence
    assert files("rotorsim").joinpath("py.typed").is_file()
    assert "/rotorsim-demo/" in (ROOT / ".gitignore").read_text().split()


def test_main_job_does_not_import_fmpy():
    code = (
        "import sys\n"
        "import rotorsim.cli, rotorsim.runs, rotorsim.fmubuild, rotorsim.plot, rotorsim.orders, rotorsim.mcaplog\n"
        "rotorsim.cli.build_parser()\n"
        "print(sorted(m for m in ('fmpy', 'libcosimpy', 'pandas') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == "[]", proc.stderr


def short_gravity_runup(tmp_path, start=2100.0, stop=2450.0, rate=350.0) -> Path:
    text = (SCENARIOS / "gravity_2x_runup.toml").read_text()
    text = re.sub(r"^start_rpm = .*$", f"start_rpm = {start}", text, flags=re.M)
    text = re.sub(r"^stop_rpm = .*$", f"stop_rpm = {stop}", text, flags=re.M)
    text = re.sub(r"^duration = .*$", f"duration = {(stop - start) / rate}", text, flags=re.M)
    path = tmp_path / "runup.toml"
    path.write_text(text)
    return path


def steady_2x_peak(capsys, scenario, node=3):
    resp, _ = run_json(capsys, "response", str(scenario), "--speeds", "2000:2600:601", "--nodes", str(node))
    g = np.array(resp["gravity_2x_amplitude_m"])[:, 0]
    i = int(np.argmax(g))
    return resp["speed_rpm"][i], g[i]


def check_2x_peak(capsys, scenario, lag_rpm, amplitude_rel):
    summary, _ = run_json(capsys, "simulate", str(scenario), "--quiet")
    peak = next(p for p in summary["orders"]["peaks"] if p["node"] == 3 and p["order"] == 2)
    speed, amplitude = steady_2x_peak(capsys, scenario)
    assert 0 < peak["speed_rpm"] - speed < lag_rpm  # later than the steady peak: the sweep lags
    assert peak["amplitude_m"] == pytest.approx(amplitude, rel=amplitude_rel)
    assert summary["orders"]["window"]["revolutions"] == 4.0 and summary["orders"]["window"]["type"] == "hann"
    track = summary["orders"]["track"]
    assert len(track["speed_rpm"]) == len(track["amplitude_2x_m"]) and track["nodes"] == [2, 3, 4]
    return summary


def test_gravity_2x_peak_is_read_from_simulate_json(tmp_path, capsys):
    # 350 rpm/s: the tracked peak lags the steady one by about 27 rpm and reads 5 % low
    summary = check_2x_peak(capsys, short_gravity_runup(tmp_path), lag_rpm=40.0, amplitude_rel=0.1)
    raw = next(p for p in summary["peaks"] if p["node"] == 3)
    assert raw["amplitude_m"] > 2 * summary["orders"]["peaks"][3]["amplitude_m"]  # the raw radius carries the sag


@pytest.mark.slow
def test_gravity_2x_peak_of_the_shipped_scenario(capsys):
    # 200 rpm/s: 15 rpm of lag, 1 % low (the scenario's header)
    check_2x_peak(capsys, SCENARIOS / "gravity_2x_runup.toml", lag_rpm=25.0, amplitude_rel=0.03)


def test_simulate_and_replay_share_the_order_summary(tmp_path, capsys):
    scenario = short_gravity_runup(tmp_path, 2200.0, 2300.0, 1000.0)
    log = tmp_path / "run.mcap"
    sim, _ = run_json(capsys, "simulate", str(scenario), "--quiet", "--out", str(log), "--units", "si")
    rep, _ = run_json(capsys, "replay", str(log), "--units", "si")
    assert rep["orders"]["peaks"] == sim["orders"]["peaks"] and "speed_rad_s" in rep["orders"]["peaks"][0]
    assert rep["t_start_s"] == 0.0 and rep["t_end_s"] == pytest.approx(0.1)
    from rotorsim.mcaplog import read_run

    logged = read_run(log).summary  # the log's summary record holds the order peaks too (rpm, SI inside)
    assert [p["phase_rad"] for p in logged["orders"]["peaks"]] == [p["phase_rad"] for p in sim["orders"]["peaks"]]
    assert main(["replay", str(log)]) == 0
    text = capsys.readouterr().out
    assert "t = 0 .. 0.1 s" in text and "order-tracked peaks" in text
