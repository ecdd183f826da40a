"""The newcomer's path: `rotorsim demo` runs the main job and leaves every file it names.

Reference: the files themselves (PNG signatures, a complete MCAP log read back by
rotorsim.mcaplog), the paper's Table 5 critical speeds in the summary, and the order
tracking of the logged samples (rotorsim.orders) for the order-tracked peaks it prints.
"""

import json
import subprocess
import sys
from pathlib import Path

from rotorsim.mcaplog import read_run
from rotorsim.orders import order_summary

from .conftest import cli_inprocess


def test_demo(tmp_path, capsys):
    proc = subprocess.run(
        [sys.executable, "-m", "rotorsim.cli", "demo", "--out", str(tmp_path / "d"), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["status"] == "ok"
    assert abs(summary["critical_speeds_rpm"][0] - 2555.86) < 1.0
    files = summary["files"]
    for key in ("runup_plot", "campbell_plot"):
        assert Path(files[key]).read_bytes()[:4] == b"\x89PNG"
    run = read_run(files["log"])
    assert run.complete and run.result.samples == summary["samples"]
    if "fmu" in files:
        assert Path(files["fmu"]).read_bytes()[:2] == b"PK"
    # the order-tracked 1x peaks lie near the first critical speeds, not at the raw radius peaks
    assert summary["orders"] == run.summary["orders"] == order_summary(run.result)
    one = {p["node"]: p for p in summary["orders"]["peaks"] if p["order"] == 1}
    assert 2556 < one[1]["speed_rpm"] < 2556 + 300  # the big disk at the first pair, lagging at 1500 rpm/s
    assert 3792 < one[8]["speed_rpm"] < 3802 + 300  # the small disk at the second pair
    # the suggested next commands write into the demo folder, and run
    out = tmp_path / "d"
    for command in summary["next"]:
        argv = command.split()
        assert argv[0] == "rotorsim" and all(Path(a).parent == out for a in argv if a.endswith((".png", ".csv", ".mcap")))
    # (in this process: the demo itself ran as a process above; `python -m rotorsim` is pinned by test_cli_usability)
    replay = cli_inprocess(capsys, *summary["next"][0].split()[1:])
    assert replay.returncode == 0, replay.stderr
    assert (out / "replay.png").read_bytes()[:4] == b"\x89PNG" and (out / "replay-orbit.png").is_file()


def test_help_is_complete(capsys):
    """Every subcommand has a help line and its own --help (the CLI contract), through
    rotorsim.cli.main in this process (argparse's exit 0 is caught as the status)."""
    top = cli_inprocess(capsys, "--help").stdout
    for cmd in ("whirl", "critical", "campbell", "stability", "response", "simulate", "replay", "demo"):
        assert cmd in top
        sub = cli_inprocess(capsys, cmd, "--help")
        assert sub.returncode == 0 and "usage: rotorsim " + cmd in sub.stdout
