"""Building the rotor FMU: the [fmu] table, the modelDescription (units, InitialUnknowns), `fmpy validate`.

References: the FMI 2.0 standard (modelDescription schema and rules, checked by FMPy's
validator) and the issue's interface list.  The build runs in a subprocess.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from rotorsim.fmubuild import default_sensor_nodes, fmu_settings
from rotorsim.scenario import ScenarioError, load, loads
from tests.fmu_hosts.common import ROOT, SCENARIO, build, env

GENERAL = ROOT / "scenarios" / "jei_lee_general_rotor.toml"


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    return build(d), build(d, name="Drive.fmu", drive=True)


def _with_fmu(table: str):
    return loads(SCENARIO.read_text().split("\n[fmu]\n")[0] + "\n[fmu]\n" + table, "s.toml")


def test_settings_from_the_fmu_table():
    s = fmu_settings(load(SCENARIO))
    assert (s.sensor_nodes, s.force_nodes, s.bearing_nodes) == ((1, 4, 8), (4,), (2, 7))
    assert (s.drive, s.modes, s.step, s.stop_time, s.load_viscous, s.drive_torque) == ("torque", 6, 1e-3, 2.5, 1.0, 1200.0)


def test_defaults_without_fmu_or_simulation_tables():
    """No [fmu]: every disk node and mid-span as sensors (documented), no forces, kinematic, full model."""
    sc = load(GENERAL)
    s = fmu_settings(sc)
    assert s.sensor_nodes == default_sensor_nodes(sc) == (1, 4, 8)
    assert (s.force_nodes, s.drive, s.modes, s.step, s.stop_time) == ((), "kinematic", 0, 1e-3, 1.0)


@pytest.mark.parametrize(
    "table, key, text",
    [
        ("sensor_nodz = [1]\n", "fmu.sensor_nodz", "unknown key"),
        ("sensor_nodes = [1, 99]\n", "fmu.sensor_nodes[2]", "does not exist"),
        ("force_nodes = [4, 4]\n", "fmu.force_nodes[2]", "listed twice"),
        ('drive = "electric"\n', "fmu.drive", "must be one of"),
        ("modes = 99\n", "fmu.modes", "0 (full model) .. 16"),
        ("step = -1.0\n", "fmu.step", "must be > 0"),
        ("step = 5.0\nstop_time = 1.0\n", "fmu.step", "longer than stop_time"),
        ('sensor_nodes = "all"\n', "fmu.sensor_nodes", "list of 1-based node numbers"),
    ],
)
def test_fmu_table_errors(table, key, text):
    with pytest.raises(ScenarioError) as err:
        fmu_settings(_with_fmu(table))
    assert err.value.key == key and text in str(err.value)


def test_cli_reports_errors_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENARIO.read_text().replace("modes = 6\nstep", "modes = 99\nstep"))
    run = subprocess.run(
        [sys.executable, "-m", "rotorsim.fmubuild", str(bad), "-o", str(tmp_path / "x.fmu")],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert run.returncode == 2 and "fmu.modes" in run.stderr and not (tmp_path / "x.fmu").exists()


def test_fmpy_validate_passes(fmus):
    for fmu in fmus:
        run = subprocess.run(
            [
                sys.executable,
                "-c",
                'import sys; from fmpy.cli import main; sys.argv = ["fmpy", "validate", sys.argv[1]]; main()',
                str(fmu),
            ],
            capture_output=True,
            text=True,
            env=env(),
        )
        assert run.returncode == 0 and "No problems found" in run.stdout, run.stdout + run.stderr


def test_model_description(fmus):
    rotor, _ = fmus
    with zipfile.ZipFile(rotor) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
        names = set(z.namelist())
    assert "resources/scenario.toml" in names and "resources/rotorsim_fmu.json" in names
    tags = [e.tag for e in root]
    assert tags.index("UnitDefinitions") == tags.index("CoSimulation") + 1  # FMI 2 schema order
    assert root.find("CoSimulation").get("modelIdentifier") == "RotorsimRotor"
    assert root.find("CoSimulation").get("canSerializeFMUstate") == "true"
    exp = root.find("DefaultExperiment")
    assert (float(exp.get("stopTime")), float(exp.get("stepSize"))) == (2.5, 1e-3)
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    rpm = root.find("UnitDefinitions/Unit[@name='rad/s']/DisplayUnit")
    assert rpm.get("name") == "rpm" and abs(float(rpm.get("factor")) - 30 / 3.141592653589793) < 1e-12
    variables = {v.get("name"): v for v in root.find("ModelVariables")}
    for name, v in variables.items():
        assert v.get("description"), name
        real = v.find("Real")
        if real is not None:
            assert real.get("unit") in units, name
    causality = {n: v.get("causality") for n, v in variables.items()}
    assert {n for n, c in causality.items() if c == "input"} == {
        "speed",
        "acceleration",
        "drive_torque",
        "node4.force_y",
        "node4.force_z",
    }
    assert {n for n, c in causality.items() if c == "parameter"} >= {"scenario", "modes", "gravity", "unbalance_scale", "drive"}
    outputs = {n for n, c in causality.items() if c == "output"}
    assert outputs == {f"node{k}.{a}" for k in (1, 4, 8) for a in "yz"} | {
        f"node{k}.bearing_f{a}" for k in (2, 7) for a in "yz"
    } | {
        "spin_speed",
        "spin_angle",
        "spin_acceleration",
    }
    assert variables["node1.y"].find("Real").get("unit") == "m" and variables["speed"].find("Real").get("displayUnit") == "rpm"
    index = [v.get("name") for v in root.find("ModelVariables")]
    initial = {index[int(u.get("index")) - 1] for u in root.find("ModelStructure/InitialUnknowns")}
    assert initial == outputs


def test_one_module_name_per_build(tmp_path):
    """pythonfmu issue #228: FMUs of different scenarios must not share a slave module name."""
    other = tmp_path / "other.toml"
    other.write_text(SCENARIO.read_text().replace("sensor_nodes = [1, 4, 8]", "sensor_nodes = [1, 8]"))
    names = []
    for sc in (SCENARIO, other):
        with zipfile.ZipFile(build(tmp_path, sc, name=f"{Path(sc).stem}.fmu")) as z:
            names.append(z.read("resources/slavemodule.txt").decode())
    assert names[0] != names[1] and all(n.startswith("rotorsim_rotor_") for n in names)
