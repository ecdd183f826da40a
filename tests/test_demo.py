"""The newcomer's path: `rotorsim demo` runs the main job and leaves every file it names.

Reference: the files themselves (PNG signatures, a complete MCAP log read back by
rotorsim.mcaplog) and the paper's Table 5 critical speeds in the summary.
"""

import json
import subprocess
import sys
from pathlib import Path

from rotorsim.mcaplog import read_run


def test_demo(tmp_path):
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


def test_help_is_complete():
    """Every subcommand has a help line and its own --help (the CLI contract)."""
    top = subprocess.run([sys.executable, "-m", "rotorsim.cli", "--help"], capture_output=True, text=True).stdout
    for cmd in ("whirl", "critical", "campbell", "stability", "response", "simulate", "replay", "demo"):
        assert cmd in top
        sub = subprocess.run([sys.executable, "-m", "rotorsim.cli", cmd, "--help"], capture_output=True, text=True)
        assert sub.returncode == 0 and "usage: rotorsim " + cmd in sub.stdout
