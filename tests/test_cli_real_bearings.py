"""The CLI on rotors with real bearings (as users run it: the console entry point's function, rotorsim.cli.main).

Contract: every analysis command accepts anisotropic, cross-coupled and speed-dependent
bearings and says in its JSON which formulation it used and its convergence figure;
``critical`` lists each speed once with its multiplicity (the two planes of a round rotor
give one entry of multiplicity 2, whose value is Eq. 41's double root, checked against the
library call).  The physics behind each number is pinned in tests/test_floquet.py,
test_stationary_frame.py, test_harmonic_balance.py and test_critical_speed_definitions.py.
"""

import json

import numpy as np
import pytest

from rotorsim.analysis.modal import undamped_whirl
from rotorsim.assembly import assemble
from rotorsim.scenario import load

from .conftest import RPM, SCENARIOS, cli_inprocess

REAL = str(SCENARIOS / "general_rotor_real_bearings.toml")

ROUND = """
title = "round rotor"
[materials.steel]
young_modulus = 2.078e11
density = 7806.0
[[elements]]
length = 0.4
radius = 0.05
material = "steel"
count = 3
[[disks]]
node = 2
mass = 40.0
Ix = 0.5
Iy = 0.3
Iz = 0.3
[[bearings]]
node = 1
k = 3e7
c = 1000.0
[[bearings]]
node = 4
{second}
"""


def run(capsys, *args):
    """``rotorsim ARGS --json`` through rotorsim.cli.main in this process (what it prints, not the process)."""
    proc = cli_inprocess(capsys, *args, "--json")
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_critical_lists_each_speed_once_with_multiplicity(tmp_path, capsys):
    path = tmp_path / "round.toml"
    path.write_text(ROUND.format(second="k = 2e7\nc = 1000.0"))
    out = run(capsys, "critical", str(path), "--count", "4")
    speeds = [c["speed_rpm"] for c in out["critical_speeds"]]
    assert len(set(np.round(speeds, 3))) == len(speeds) == 4
    assert all(c["multiplicity"] == 2 and c["whirl"] == "forward" for c in out["critical_speeds"])
    roots = undamped_whirl(assemble(load(path).rotor), 0.0) * RPM
    np.testing.assert_allclose(speeds, roots[:8:2], rtol=1e-9)
    assert out["definition"].startswith("Eq. 41") and out["method"] == "rotating-frame LTI"
    # Anisotropic second bearing: stationary-frame definition, forward and backward branches.
    path.write_text(ROUND.format(second="kyy = 2e7\nkzz = 4e7\ncyy = 1000.0\nczz = 1000.0"))
    out = run(capsys, "critical", str(path), "--count", "4")
    assert out["method"] == "stationary-frame LTI" and "stationary frame" in out["definition"]
    assert {c["whirl"].split()[0] for c in out["critical_speeds"]} <= {"forward", "backward", "mixed"}
    damped = run(capsys, "critical", str(path), "--count", "4", "--definition", "damped")
    assert damped["definition"].startswith("damped 1x crossings") and all(
        c["log_decrement"] > 0 for c in damped["critical_speeds"]
    )


@pytest.mark.slow  # five CLI runs of Floquet analyses (~60 s); the dispatch is pinned in the default run by test_floquet.py
def test_every_command_says_its_method_and_convergence(capsys):
    whirl = run(capsys, "whirl", REAL, "--speed", "15000", "--count", "5")
    assert whirl["method"].startswith("Floquet") and whirl["convergence"] <= 1e-9
    crit = run(capsys, "critical", REAL, "--count", "2")
    assert crit["method"] == "Floquet" and crit["definition"].startswith("Eq. 41 by harmonic balance")
    assert crit["harmonics"] >= 1 and crit["convergence"] <= 1e-9
    stab = run(capsys, "stability", REAL, "--speeds", "5000:15000:3")
    assert stab["method"].startswith("Floquet") and stab["convergence"] <= 1e-4 and stab["log_decrement_frame"] == "stationary"
    camp = run(capsys, "campbell", REAL, "--speeds", "5000:15000:3", "--count", "4")
    assert camp["method"] == "Floquet" and "sorted" in camp["tracking"] and len(camp["growth_rate_per_s"]) == 3
    resp = run(capsys, "response", REAL, "--speeds", "3000:9000:2", "--nodes", "1", "8")
    assert resp["method"].startswith("harmonic balance") and resp["convergence"] <= 1e-10
    assert {"1", "-1", "3"} <= set(resp["unbalance_orders"]) and {"0", "2", "-2"} <= set(resp["gravity_orders"])
    iso = run(capsys, "whirl", str(SCENARIOS / "jei_lee_general_rotor.toml"), "--speed", "20000", "--count", "2")
    assert iso["method"] == "rotating-frame LTI" and iso["convergence"] is None
