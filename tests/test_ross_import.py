"""ROSS rotors in: ``rotorsim import-ross`` against ROSS's own results for the same files.

Reference: ROSS 3.1.0 (ross-rotordynamics), run by benchmarks/ross_fixtures.py in its own
venv on the rotors it saved in tests/data/ross/ (tests/data/ross/README.md):
``Rotor.run_modal(speed, sparse=False)`` (dense eigenvalues: the damped whirl speeds ``wd``
and log decrements of the lateral modes) and ``Rotor.run_critical_speed(rtol=1e-10)`` (the
speeds where the i-th damped whirl speed equals the spin speed).  The test suite does not
run ROSS: it reads references.json.

Tolerance 1e-6 relative, as issue #16 asks: both codes assemble the same Timoshenko
elements and the same bearing coefficients (PCHIP tables interpolated alike), so what is
left is the eigenvalue round-off (about 1e-12 here) and ROSS's secant tolerance (1e-10).
Log decrements are compared to 1e-6 absolute (the undamped rotors' are 0 up to round-off).
One case sits well above round-off, on both sides: Friswell 5.9.4 at 0 rpm, whose mode pairs
are defective double eigenvalues (bearing K = [[k, kxy], [0, k]] is a Jordan block), moved by
about sqrt(eps): 4e-8 in the whirl speeds, 2e-7 in the log decrements
(tests/data/ross/README.md has the figures of every rotor).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speed_table
from rotorsim.analysis.method import whirl_modes
from rotorsim.assembly import assemble
from rotorsim.ross import RossImportError, scenario_text
from rotorsim.scenario import load, loads

from .conftest import cli_inprocess

DATA = Path(__file__).parent / "data" / "ross"
REFS = json.loads((DATA / "references.json").read_text())["rotors"]
RTOL = 1e-6


def _system(name: str):
    text = scenario_text(DATA / REFS[name]["file"])
    return assemble(loads(text, file=f"{name} (converted)").rotor)


_SYSTEMS: dict = {}


def system_of(name: str):
    if name not in _SYSTEMS:
        _SYSTEMS[name] = _system(name)
    return _SYSTEMS[name]


MODAL_CASES = [(name, i) for name, ref in REFS.items() for i in range(len(ref["modal"]))]


@pytest.mark.parametrize(
    ("name", "case"), MODAL_CASES, ids=[f"{n}-{REFS[n]['modal'][i]['speed_rad_s']:.0f}rad_s" for n, i in MODAL_CASES]
)
def test_whirl_speeds_equal_ross(name, case):
    """Damped whirl speeds (stationary frame) and log decrements of the lateral modes."""
    ref = REFS[name]["modal"][case]
    wd = np.array(ref["wd_rad_s"])
    modes = whirl_modes(system_of(name), ref["speed_rad_s"])
    ours = np.abs(modes.stationary_rad_s[: len(wd)])
    np.testing.assert_allclose(ours, wd, rtol=RTOL)
    np.testing.assert_allclose(modes.log_decrements("stationary")[: len(wd)], ref["log_dec"], rtol=RTOL, atol=1e-6)


#: The compressor's damped crossings took 13 min on the shared machine (10 branches of a 220-DOF model, a
#: stationary-frame eigenproblem per secant step): slow.
CRITICAL_CASES = [pytest.param(n, marks=pytest.mark.slow) if n == "compressor_example" else n for n in REFS]


@pytest.mark.parametrize("name", CRITICAL_CASES)
def test_critical_speeds_equal_ross(name):
    """ROSS's run_critical_speed definition: the damped 1x crossings of the sorted branches."""
    ref = REFS[name]["critical"]
    lateral = np.array([s for s, keep in zip(ref["wd_rad_s"], ref["is_lateral"]) if keep])
    table = critical_speed_table(system_of(name), definition="damped", count=len(lateral))
    ours = np.array([c.speed for c in table.speeds for _ in range(c.multiplicity)])
    assert len(ours) >= len(lateral)
    np.testing.assert_allclose(ours[: len(lateral)], lateral, rtol=RTOL)


def test_cross_coupling_sign_is_ross():
    """Friswell 5.9.4 (kxy only, kyx = 0) converts to kyz, not kzy: the wrong sign or slot would
    change the whirl speeds at 4000 rpm by far more than the tolerance (checked above)."""
    text = scenario_text(DATA / "friswell_5_9_4.toml")
    bearing = loads(text).rotor.bearings[0]
    assert (bearing.kyz, bearing.kzy) == (5e5, 0.0)


def test_point_mass_is_a_disk_without_inertia():
    rotor = loads(scenario_text(DATA / "point_mass_table.toml")).rotor
    masses = [d for d in rotor.disks if d.node == 4]
    assert [(d.mass, d.Ix, d.Iy, d.Iz) for d in masses] == [(4.0, 0.0, 0.0, 0.0)]


def test_compressor_parallel_elements_become_layers():
    """The compressor's mass-only sleeves (E = 1 psi) share their node numbers with the shaft:
    they are layers of the rotorsim element (assembled in parallel), not a longer chain."""
    rotor = loads(scenario_text(DATA / "compressor_example.toml")).rotor
    assert rotor.n_nodes == 56  # 91 ROSS elements, 36 of them sleeves: 55 in the chain
    assert sum(len(e.layers) for e in rotor.elements) == 36


def test_json_save_converts_alike(tmp_path):
    """ROSS writes the same tables as JSON for a .json name."""
    import tomllib

    data = tomllib.loads((DATA / "point_mass_table.toml").read_text())
    path = tmp_path / "point_mass_table.json"
    path.write_text(json.dumps(data))
    assert loads(scenario_text(path)).rotor == loads(scenario_text(DATA / "point_mass_table.toml")).rotor


# --- bad input -------------------------------------------------------------------------------


def _edited(tmp_path, name, old, new):
    text = (DATA / f"{name}.toml").read_text()
    assert old in text
    path = tmp_path / f"{name}-edited.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_not_a_toml_file(tmp_path):
    path = tmp_path / "rotor.toml"
    path.write_bytes(b"\x00\x01 not toml [[[")
    with pytest.raises(RossImportError, match=r"rotor\.toml: not a TOML file"):
        scenario_text(path)


def test_a_rotorsim_scenario_is_not_a_ross_file(tmp_path):
    path = Path(__file__).parents[1] / "scenarios"
    scenario = next(path.glob("*.toml"))
    with pytest.raises(RossImportError, match="not a ROSS rotor file"):
        scenario_text(scenario)


def test_global_proportional_damping_refused():
    with pytest.raises(RossImportError, match=r"rotor_example_with_damping\.toml: parameters\.alpha: global proportional"):
        scenario_text(DATA / "rotor_example_with_damping.toml")


def test_magnetic_bearing_refused(tmp_path):
    path = _edited(tmp_path, "rotor_example", '["BearingElement_', '["MagneticBearingElement_')
    with pytest.raises(RossImportError, match=r"edited\.toml: element 'MagneticBearingElement_.*active magnetic bearing"):
        scenario_text(path)


def test_unknown_element_refused(tmp_path):
    path = _edited(tmp_path, "rotor_example", '["DiskElement_', '["FancyElement_')
    with pytest.raises(RossImportError, match=r"element 'FancyElement_.*not an element rotorsim models"):
        scenario_text(path)


def test_bearing_on_a_support_refused(tmp_path):
    path = _edited(tmp_path, "rotor_example", "kxx = [ 1000000.0,]\n", "kxx = [ 1000000.0,]\nn_link = 7\n")
    with pytest.raises(RossImportError, match="n_link = 7: a bearing on a support"):
        scenario_text(path)


def test_tapered_element_refused(tmp_path):
    path = _edited(tmp_path, "rotor_example", "odr = 0.05", "odr = 0.06")
    with pytest.raises(RossImportError, match="tapered element"):
        scenario_text(path)


def test_bearing_mass_coefficients_refused(tmp_path):
    path = _edited(tmp_path, "friswell_5_9_1", "mxx = [ 0.0,]", "mxx = [ 2.0,]")
    with pytest.raises(RossImportError, match="mxx .*bearing mass coefficients"):
        scenario_text(path)


# --- command line --------------------------------------------------------------------------------


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "rotorsim", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_writes_a_scenario_that_loads(tmp_path, capsys):
    """Through rotorsim.cli.main in this process (what the command writes and prints; the
    process-level one-line refusal below stays a subprocess)."""
    out = tmp_path / "scenario.toml"
    r = cli_inprocess(capsys, "import-ross", str(DATA / "rotor_example.toml"), "-o", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert str(out) in r.stdout
    assert load(out).rotor.n_nodes == 7
    again = cli_inprocess(capsys, "import-ross", str(DATA / "friswell_5_9_1.toml"), "-o", str(out), cwd=tmp_path)
    assert again.returncode != 0 and "--force" in again.stderr
    assert load(out).title == "rotor_example"  # not overwritten
    forced = cli_inprocess(capsys, "import-ross", str(DATA / "friswell_5_9_1.toml"), "-o", str(out), "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert load(out).title == "friswell_5_9_1"


def test_cli_refusal_is_one_line_naming_the_file(tmp_path):
    r = _cli("import-ross", str(DATA / "rotor_example_with_damping.toml"), "-o", str(tmp_path / "x.toml"), cwd=tmp_path)
    assert r.returncode != 0
    assert "rotor_example_with_damping.toml: parameters.alpha" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.toml").exists()
