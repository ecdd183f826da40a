"""Bad scenario input gets one clear error naming the file, the key and what is allowed
(a catalogue of the messages), and the CLI exits non-zero with no traceback."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rotorsim.scenario import ScenarioError, load, loads, run_settings

from .conftest import SCENARIOS, cli_inprocess

GOOD = (SCENARIOS / "jei_lee_general_rotor.toml").read_text()

CATALOGUE = [
    # (edit, expected key, expected fragment of the problem)
    (lambda t: t.replace("length = 0.26", "length = -0.26"), "elements[1].length", "must be > 0"),
    (lambda t: t.replace("length = 0.26", "lenght = 0.26"), "elements[1].lenght", "unknown key; allowed keys: length"),
    (
        lambda t: t.replace('material = "steel"', 'material = "titanium"', 1),
        "elements[1].material",
        "unknown material 'titanium'; defined: steel",
    ),
    (lambda t: t.replace("node = 8", "node = 12"), "disks[2].node", "node 12 does not exist; this shaft has nodes 1 .. 8"),
    (lambda t: t.replace("mass = 196.2", 'mass = "heavy"'), "disks[1].mass", "must be a number"),
    (lambda t: t.replace("k = 0.33e8      # N/m", "k = nan"), "bearings[1].k", "must be finite"),
    (lambda t: t.replace("[materials.steel]", "[materials.steel]\ncolour = 'grey'"), "materials.steel.colour", "unknown key"),
    (lambda t: t.replace("young_modulus = 2.078e11   # Pa\n", ""), "materials.steel.young_modulus", "missing; required (Pa)"),
    (lambda t: t + "\n[bogus]\nx = 1\n", "bogus", "unknown top-level key"),
    (
        lambda t: t.replace("[model]", "[model]\nhysteresis = 'magic'\n", 1).replace(
            "rotary_inertia = true\nshear = true", "rotary_inertia = true"
        ),
        "model.hysteresis",
        "must be one of 'paper', 'complex'",
    ),
    (lambda t: t.replace("node = 7", "node = 2"), "bearings", "two bearings at node 2"),
    (lambda t: t.replace("Iy = 6.545e-5\n", ""), "elements[3].Iy", "missing; give radius, or all of area, Iy and Iz"),
    (lambda t: t.replace("count = 2", "count = 0"), "elements[3].count", "positive integer"),
    (lambda t: t.replace("radius = 0.05", "radius = 0.05\narea = 0.1", 1), "elements[1]", "either radius"),
    (lambda t: "this is = not toml [", "", "is not valid TOML"),
]


@pytest.mark.parametrize("edit, key, fragment", CATALOGUE)
def test_error_catalogue(edit, key, fragment):
    with pytest.raises(ScenarioError) as info:
        loads(edit(GOOD), "bad.toml")
    err = info.value
    assert err.file == "bad.toml" and err.key == key, str(err)
    assert fragment in err.problem, str(err)
    assert str(err).startswith("bad.toml: ")


def test_singular_mass_matrix_is_reported():
    text = GOOD.replace("shear = true", "shear = true\nrotary_inertia = false", 1).replace("rotary_inertia = true\n", "", 1)
    # Rotary inertia off still leaves the consistent translational mass on the rotations, so
    # make every element massless to get a singular M.
    text = text.replace("density = 7806.0", "density = 1e-300")
    with pytest.raises(ScenarioError, match="mass matrix is singular"):
        loads(text, "massless.toml")


def test_missing_file():
    with pytest.raises(ScenarioError, match="cannot read the file"):
        load("no/such/file.toml")


SIM = """
[simulation]
duration = 0.1
profile = "ramp"
start_rpm = 0
stop_rpm = 1000
"""


@pytest.mark.parametrize(
    "extra, key, fragment",
    [
        ("", None, None),
        ("speed_rpm = 3\n", "simulation.speed_rpm", "does not apply to profile = 'ramp'"),
        ("modes = 99\n", "simulation.modes", "must be 0 (full model) .. 16"),
        ("outputs = [1, 9]\n", "simulation.outputs[2]", "node 9 does not exist"),
        ("method = 'Euler'\n", "simulation.method", "must be one of"),
        ("solver = 'x'\n", "simulation.solver", "unknown key"),
    ],
)
def test_simulation_table_errors(extra, key, fragment):
    scenario = loads(GOOD + SIM + extra, "sim.toml")
    if key is None:
        assert run_settings(scenario).duration == 0.1
        return
    with pytest.raises(ScenarioError) as info:
        run_settings(scenario)
    assert info.value.key == key and fragment in info.value.problem, str(info.value)


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rotorsim.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_cli_error_is_one_line_without_traceback(tmp_path):
    """In a subprocess: what the user's terminal shows, the interpreter's traceback included.
    The other CLI tests below run ``rotorsim.cli.main`` in this process (the same code)."""
    bad = tmp_path / "bad.toml"
    bad.write_text(GOOD.replace("length = 0.26", "length = -1"))
    proc = run_cli("critical", str(bad))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "elements[1].length" in lines[0] and str(bad) in lines[0]


def test_cli_bad_speeds_argument(capsys):
    proc = cli_inprocess(capsys, "campbell", str(SCENARIOS / "jei_lee_general_rotor.toml"), "--speeds", "0:100")
    assert proc.returncode == 2 and "START:STOP:COUNT" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_anisotropic_bearing_is_analysed_and_says_how(tmp_path, capsys):
    text = GOOD.replace("k = 0.33e8      # N/m\nc = 0.18e4      # N s/m", "kyy = 0.33e8\nkzz = 0.5e8\ncyy = 0.18e4\nczz = 0.18e4")
    path = tmp_path / "aniso.toml"
    path.write_text(text)
    proc = cli_inprocess(capsys, "whirl", str(path), "--speed", "12000", "--count", "4", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["method"].startswith("Floquet") and out["convergence"] <= 1e-9 and len(out["whirl_speeds_rpm"]) == 4


def test_bearing_table_keys(tmp_path, capsys):
    table = "speeds_rpm = [0, 10000, 20000]\nkyy = [0.3e8, 0.33e8, 0.36e8]\nkzz = 0.5e8\ncyy = 0.18e4"
    path = tmp_path / "table.toml"
    path.write_text(GOOD.replace("k = 0.33e8      # N/m\nc = 0.18e4      # N s/m", table, 1))
    from rotorsim.scenario import load

    bearing = load(path).rotor.bearings[0]
    assert bearing.is_speed_dependent and bearing.kyy == (0.3e8, 0.33e8, 0.36e8) and bearing.kzz == (0.5e8,) * 3
    for bad, key, problem in (
        ("kyy = [0.3e8, 0.33e8]", "bearings[1].kyy", "has 2 values for 3 speeds_rpm"),
        ("speeds_rpm = [0, 20000, 10000]", "bearings[1].speeds_rpm", "must increase strictly"),
        ("extrapolation = 'cubic'", "bearings[1].extrapolation", "must be one of"),
        ("kyy = [-1.0, 0.33e8, 0.36e8]", "bearings[1].kyy[1]", "must be >= 0"),
    ):
        name = bad.split(" =")[0]
        lines = [line for line in table.splitlines() if not line.startswith(name + " =")] + [bad]
        path.write_text(GOOD.replace("k = 0.33e8      # N/m\nc = 0.18e4      # N s/m", "\n".join(lines), 1))
        proc = cli_inprocess(capsys, "critical", str(path))
        assert proc.returncode == 2 and key in proc.stderr and problem in proc.stderr, proc.stderr
    path.write_text(GOOD.replace("k = 0.33e8      # N/m\nc = 0.18e4      # N s/m", "k = [0.33e8, 0.4e8]", 1))
    proc = cli_inprocess(capsys, "critical", str(path))
    assert proc.returncode == 2 and "bearings[1].k" in proc.stderr and "needs speeds_rpm" in proc.stderr


def test_cli_contract_json(capsys):
    scen = str(SCENARIOS / "jei_lee_general_rotor.toml")
    out = json.loads(cli_inprocess(capsys, "whirl", scen, "--speed", "20000", "--json").stdout)
    assert set(out) >= {"speed_rpm", "frame", "whirl_speeds_rpm", "log_decrements"}
    assert out["whirl_speeds_rpm"] == sorted(out["whirl_speeds_rpm"]) and min(out["whirl_speeds_rpm"]) > 0
    assert abs(out["whirl_speeds_rpm"][0] - 3113.55) < 0.5
    st = json.loads(cli_inprocess(capsys, "whirl", scen, "--speed", "20000", "--frame", "stationary", "--json").stdout)
    assert st["frame"] == "stationary" and st["whirl_speeds_rpm"] == sorted(st["whirl_speeds_rpm"])
    crit = json.loads(cli_inprocess(capsys, "critical", scen, "--json").stdout)["critical_speeds_rpm"]
    assert abs(crit[0] - 2555.86) < 0.5 and crit == sorted(crit)
    camp = json.loads(cli_inprocess(capsys, "campbell", scen, "--speeds", "0:20000:5", "--json").stdout)
    assert len(camp["speed_rpm"]) == 5 and len(camp["whirl_speeds_rpm"]) == 5
    stab = json.loads(
        cli_inprocess(
            capsys, "stability", str(SCENARIOS / "jei_lee_uniform_shaft.toml"), "--speeds", "4000:5000:11", "--json"
        ).stdout
    )
    ((lo, hi),) = stab["unstable_regions_rpm"]
    assert abs(lo - 4368.09) < 0.1 and abs(hi - 4723.59) < 0.1
    resp = json.loads(cli_inprocess(capsys, "response", scen, "--speeds", "1000:3000:3", "--json").stdout)
    assert len(resp["unbalance_amplitude_m"]) == 3 and resp["nodes"] == list(range(1, 9))


@pytest.mark.slow  # three CLI plots (~15 s); plot structure is pinned by tests/test_plots.py, paths by test_cli_usability
def test_cli_plots(tmp_path):
    scen = str(SCENARIOS / "jei_lee_general_rotor.toml")
    for cmd in ("campbell", "stability", "response"):
        png = tmp_path / f"{cmd}.png"
        proc = run_cli(cmd, scen, "--speeds", "0:20000:11", "--plot", str(png))
        assert proc.returncode == 0, proc.stderr
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_schema_reference_is_in_sync():
    """docs/scenario-format.md carries the tables generated from rotorsim.scenario.SCHEMA."""
    from rotorsim.scenario import schema_markdown

    assert schema_markdown() in (Path(__file__).parents[1] / "docs" / "scenario-format.md").read_text()
