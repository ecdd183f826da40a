"""Hand-written scenario files gone wrong: every input gives a valid model or one clear error.

Property (hypothesis, mutations of the shipped scenarios, tests/hardening/mutations.py):
``rotorsim.scenario.loads(text, "fuzz.toml")`` either returns a Scenario whose assembled
matrices are finite, or raises :class:`ScenarioError` whose message is one line starting
with ``fuzz.toml: `` and whose key names a place in the mutated document (or, for a missing
key, a place whose parent exists). Any other exception, or a numpy overflow warning on the
way, is a bug. The same holds for ``run_settings`` on mutated ``[simulation]`` tables, and
``rotorsim critical`` answers such files with exit status 2 and one line on stderr.

The catalogue below pins the messages of the cases this hardening added; the older ones are
in tests/test_scenario_errors.py. Example counts: tests/hardening/counts.py, reported in
docs/reliability.md (checked by the last test here).
"""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys
import tempfile
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from rotorsim.assembly import assemble
from rotorsim.scenario import ScenarioError, loads, run_settings
from rotorsim.system import MATRIX_NAMES

from .hardening import counts
from .hardening.mutations import BASE_DOCS, BASE_FILES, identifiers, mutated_scenarios, resolve, values
from .hardening.toml_emit import dumps

ROOT = Path(__file__).resolve().parents[1]
FILE = "fuzz.toml"
MATRICES = ("M", "C", "G", "K", "D", "N", "H", "U", "V", "L_Y", "L_Z")
SIMULATED = ("gravity_half_critical.toml", "runup_general_rotor.toml")
SLOW_CHECKS = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much]


def fuzz_settings(name: str, slow: bool = False):
    """Derandomized in the default run (the same inputs each time), fresh draws with -m slow."""
    return settings(
        max_examples=counts.examples(name, slow),
        # Fresh draws only when asked (ROTORSIM_FRESH_FUZZ=1): CI must give the same verdict
        # on the same code, so the slow run is derandomized too (with its own, larger sample).
        derandomize=not (slow and os.environ.get("ROTORSIM_FRESH_FUZZ") == "1"),
        deadline=None,
        database=None,
        suppress_health_check=SLOW_CHECKS,
    )


def check_outcome(doc: dict, text: str, simulate: bool = False) -> str:
    """The property; returns "valid" or "error" (and fails the test on anything else)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            scenario = loads(text, FILE)
            system = assemble(scenario.rotor)
            for name in MATRICES:
                # The stored entries of the sparse matrices (the implicit zeros are finite): the same
                # check as on the dense arrays, without making them (most of this test's time).
                values = getattr(system.sparse, name).data if name in MATRIX_NAMES else getattr(system, name)
                assert np.all(np.isfinite(values)), f"{name} is not finite for\n{text}"
            if simulate and scenario.simulation:
                run_settings(scenario)
            outcome = "valid"
        except ScenarioError as err:
            message = str(err)
            assert message.startswith(f"{FILE}: "), message
            assert "\n" not in message, message
            assert err.key, f"no key in {message!r}"
            exists, parent_exists = resolve(doc, err.key)
            assert exists or (parent_exists and "missing" in err.problem), f"{err.key!r} is not in the document: {message}"
            outcome = "error"
    overflow = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    assert not overflow, f"numpy warned on the way: {overflow[0].message} for\n{text}"
    return outcome


# -- the emitter -------------------------------------------------------------------------------


def same(a, b) -> bool:
    """Equality with nan equal to nan."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("path", BASE_FILES, ids=lambda p: p.name)
def test_emitter_round_trips_the_shipped_scenarios(path):
    doc = tomllib.loads(path.read_text())
    assert same(tomllib.loads(dumps(doc)), doc)


@settings(max_examples=60, derandomize=True, deadline=None, database=None)
@given(st.dictionaries(identifiers | st.text(max_size=5), values, max_size=5))
def test_emitter_round_trips_any_document(doc):
    assert same(tomllib.loads(dumps(doc)), doc)


# -- mutated documents -------------------------------------------------------------------------


@fuzz_settings("test_mutated_scenarios_load_or_fail_clearly")
@given(mutated_scenarios())
# Found by the slow run (derandomized): a Young's modulus of 1e-300 made the accuracy bound of the
# IllConditionedWarning cast NaN (a numpy RuntimeWarning on the way); the bound now stays quiet.
@example(
    case=(
        "general_rotor_real_bearings.toml",
        {
            "title": "Jei & Lee general rotor on anisotropic, cross-coupled, speed-dependent bearings",
            "model": {"rotary_inertia": True, "shear": True},
            "materials": {"steel": {"young_modulus": 1e-300, "density": 7806.0, "poisson_ratio": 0.3}},
            "elements": [
                {"length": 0.26, "radius": 0.05, "material": "steel"},
                {"length": 0.2, "radius": 0.05, "material": "steel"},
                {
                    "count": 2,
                    "length": 0.44,
                    "material": "steel",
                    "area": 0.0314159,
                    "Iy": 6.545e-05,
                    "Iz": 9.163e-05,
                    "shear_factor": 0.849673202614379,
                },
                {"length": 0.2, "radius": 0.075, "material": "steel"},
                {"length": 0.16, "radius": 0.05, "material": "steel"},
                {"length": 0.3, "radius": 0.05, "material": "steel"},
            ],
            "disks": [
                {"node": 1, "mass": 196.2, "eccentricity": [1e-05, 5e-06], "Ix": 3.9237, "Iy": 2.6158, "Iz": 2.6158},
                {"node": 8, "mass": 55.18, "Ix": 0.6207, "Iy": 0.3564, "Iz": 0.3564},
            ],
            "bearings": [
                {
                    "node": 2,
                    "speeds_rpm": [0, 10000, 20000, 30000],
                    "kyy": [30000000.0, 33000000.0, 36000000.0, 40000000.0],
                    "kzz": [45000000.0, 50000000.0, 55000000.0, 60000000.0],
                    "kyz": [0.0, 200000.0, 400000.0, 600000.0],
                    "kzy": [0.0, -200000.0, -400000.0, -600000.0],
                    "cyy": 1800.0,
                    "czz": 2500.0,
                },
                {
                    "node": 7,
                    "speeds_rpm": [0, 30000],
                    "kyy": [25000000.0, 30000000.0],
                    "kzz": [40000000.0, 45000000.0],
                    "cyy": 1800.0,
                    "czz": 1200.0,
                },
            ],
        },
        [("out of range", ("materials", "steel", "young_modulus"))],
    ),
).via("discovered failure")
def test_mutated_scenarios_load_or_fail_clearly(case):
    _, doc, _ = case
    check_outcome(doc, dumps(doc))


@pytest.mark.slow
@fuzz_settings("test_mutated_scenarios_slow", slow=True)
@given(mutated_scenarios())
def test_mutated_scenarios_slow(case):
    _, doc, _ = case
    check_outcome(doc, dumps(doc))


@fuzz_settings("test_mutated_simulation_tables")
@given(mutated_scenarios(names=SIMULATED, under=("simulation",)))
def test_mutated_simulation_tables(case):
    _, doc, _ = case
    check_outcome(doc, dumps(doc), simulate=True)


@pytest.mark.slow
@fuzz_settings("test_mutated_simulation_tables_slow", slow=True)
@given(mutated_scenarios(names=SIMULATED, under=("simulation",)))
def test_mutated_simulation_tables_slow(case):
    _, doc, _ = case
    check_outcome(doc, dumps(doc), simulate=True)


@st.composite
def damaged_texts(draw):
    """A shipped file with its text cut, a line dropped or repeated, or characters spliced in."""
    text = draw(st.sampled_from(BASE_FILES)).read_text()
    for _ in range(draw(st.integers(1, 3))):
        lines = text.split("\n")
        how = draw(st.sampled_from(["cut", "drop line", "repeat line", "splice", "replace"]))
        pos = draw(st.integers(0, max(len(text) - 1, 0)))
        i = draw(st.integers(0, len(lines) - 1))
        if how == "cut":
            text = text[:pos]
        elif how == "drop line":
            text = "\n".join(lines[:i] + lines[i + 1 :])
        elif how == "repeat line":
            text = "\n".join(lines[: i + 1] + lines[i:])
        else:
            junk = draw(
                st.one_of(
                    st.sampled_from(list("[]{}=\"',.#\\\n\t0e-+") + ["[[", "]]", "nan", "inf", "\x00"]), st.text(max_size=4)
                )
            )
            text = text[:pos] + junk + text[pos + (how == "replace") :]
    return text


def check_text(text: str) -> None:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        with pytest.raises(ScenarioError) as info:
            loads(text, FILE)
        err = info.value
        assert err.key == "" and err.problem.startswith("is not valid TOML: ") and "\n" not in str(err), str(err)
        return
    check_outcome(doc, text)


@fuzz_settings("test_damaged_toml_text")
@given(damaged_texts())
def test_damaged_toml_text(text):
    check_text(text)


@pytest.mark.slow
@fuzz_settings("test_damaged_toml_text_slow", slow=True)
@given(damaged_texts())
def test_damaged_toml_text_slow(text):
    check_text(text)


# -- through the command line ------------------------------------------------------------------


def check_cli(doc: dict) -> None:
    text = dumps(doc)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "mutated.toml")
        Path(path).write_text(text)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                loads(text, path)
            expected = None
        except ScenarioError as err:
            expected = f"rotorsim: error: {err}"
        proc = subprocess.run(
            [sys.executable, "-m", "rotorsim.cli", "critical", path], capture_output=True, text=True, timeout=300, cwd=ROOT
        )
    assert "Traceback" not in proc.stderr, proc.stderr
    if expected is not None:
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.splitlines() == [expected]
    else:  # a valid model: results, or one line for an analysis that does not apply (anisotropic bearings)
        assert proc.returncode in (0, 2), proc.stderr
        if proc.returncode == 2:
            assert [line for line in proc.stderr.splitlines() if line.startswith("rotorsim: error: ")], proc.stderr


@fuzz_settings("test_cli_on_mutated_scenarios")
@given(mutated_scenarios(max_mutations=2))
def test_cli_on_mutated_scenarios(case):
    check_cli(case[1])


@pytest.mark.slow
@fuzz_settings("test_cli_on_mutated_scenarios_slow", slow=True)
@given(mutated_scenarios(max_mutations=2))
def test_cli_on_mutated_scenarios_slow(case):
    check_cli(case[1])


# -- the catalogue of the messages this hardening added ------------------------------------------


def edit(base: str, change):
    doc = copy.deepcopy(BASE_DOCS[base])
    change(doc)
    return doc


def element(i, **kw):
    return lambda d: d["elements"][i - 1].update(kw)


def disk(i, **kw):
    return lambda d: d["disks"][i - 1].update(kw)


def sim(**kw):
    return lambda d: d["simulation"].update(kw)


def general_bearing_without_kyy(doc):
    bearing = doc["bearings"][0]
    del bearing["k"], bearing["c"]
    bearing["kzz"] = 1e8


G, R = "jei_lee_general_rotor.toml", "runup_general_rotor.toml"
CATALOGUE = [
    # (base scenario, change, key, fragment of the problem)
    (G, element(1, length=10**400), "elements[1].length", "must be finite, got an integer of 401 digits (m)"),
    (G, element(1, radius=1e80), "elements[1].radius", "too large: radius**4 overflows"),
    (G, element(1, radius=1e-90), "elements[1].radius", "too small: the section area or inertia underflows"),
    (
        G,
        element(3, count=10**12),
        "elements[3].count",
        "the mesh reaches 1000000000002 finite elements at elements[3]; at most 20000",
    ),
    (G, element(1, subdivisions=20001), "elements[1].subdivisions", "at most 20000 in all"),
    (G, element(1, length=1e-300), "elements[1]", "the element matrices overflow (length 1e-300 m"),
    (G, element(3, area=1e300), "elements[3]", "the element matrices overflow"),
    (G, element(3, inner_radius=0.01), "elements[3].inner_radius", "applies to a round section only"),
    (G, element(1, principal_angle=0.0, principal_angle_deg=30.0), "elements[1]", "not both"),
    (G, disk(1, Iyz=100.0), "disks[1].Iyz", "|Iyz| must not exceed sqrt(Iy Iz) = 2.6158 kg m2"),
    (G, disk(1, eccentricity=[1.0, True]), "disks[1].eccentricity[2]", "must be a number, got True"),
    (
        G,
        lambda d: (d["disks"][0].update(eccentricity=[1e308, 0.0]), d.update(loads={"unbalance_scale": 1e10})),
        "disks[1].eccentricity",
        "times [loads].unbalance_scale = 10000000000.0 overflows",
    ),
    (G, lambda d: d["bearings"][0].update(k=1.7e308), "bearings[1]", "the assembled matrices overflow"),
    (G, general_bearing_without_kyy, "bearings[1].kyy", "missing; the general form needs at least kyy and kzz"),
    (G, lambda d: d["materials"]["steel"].update(density=1e-300), "elements", "the mass matrix is singular"),
    (G, lambda d: d.update(description=5), "description", "must be a string, got 5"),
    (G, lambda d: d.update(elements=d["elements"][0]), "elements", "must be an array of [[elements]] tables"),
    (R, sim(outputs=[1, 4, 1]), "simulation.outputs[3]", "node 1 is listed twice"),
    (R, sim(sample_rate=1e12), "simulation.sample_rate", "samples; at most 1e+07 (they are held in memory)"),
    (R, sim(duration=1e308), "simulation.sample_rate", "samples; at most 1e+07"),
    (R, sim(segment=1e-9), "simulation.segment", "segments; at most 1e+06"),
    (R, sim(table=[[0.0, 1.0], [1.0, "x"]], profile="table"), "simulation.table[2][2]", "must be a number"),
    # Subnormal numbers: E = 5e-324 made K singular ("Singular matrix" from simulate, no file or key).
    (
        G,
        lambda d: d["materials"]["steel"].update(young_modulus=5e-324),
        "materials.steel.young_modulus",
        "must be at least 2.23e-308",
    ),
    (G, element(1, principal_angle=-1e-310), "elements[1].principal_angle", "must be 0 or at least 2.23e-308 in magnitude"),
    (R, sim(duration=5e-324), "simulation.duration", "a subnormal number has lost its precision"),
    # A run shorter than one sample period ("speed table times must increase strictly", no file or key).
    (R, sim(duration=1e-9), "simulation.duration", "is shorter than one sample period (1/sample_rate = 0.0005 s)"),
    (R, sim(stop_rpm=1e-20, acceleration_rpm_per_s=1e308), "simulation.acceleration_rpm_per_s", "takes no representable time"),
    (
        G,
        lambda d: d["disks"][0].update(eccentricity=[[[[[[[[[[[[[[[[[[1.0]]]]]]]]]]]]]]]]], 0.0]),
        "disks[1].eccentricity" + "[1]" * 13,
        "nested more than 16 levels deep",
    ),  # fmt: skip
]


@pytest.mark.parametrize("base, change, key, fragment", CATALOGUE, ids=[c[2] + ":" + c[3][:20] for c in CATALOGUE])
def test_error_catalogue(base, change, key, fragment):
    doc = edit(base, change)
    with pytest.raises(ScenarioError) as info:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            scenario = loads(dumps(doc), FILE)
            run_settings(scenario)
    err = info.value
    assert (err.file, err.key) == (FILE, key), str(err)
    assert fragment in err.problem, str(err)
    exists, parent_exists = resolve(doc, key)  # the key is where the problem is
    assert exists or (parent_exists and "missing" in err.problem), key


@pytest.mark.parametrize("depth", [100, 500, 5000])
def test_deeply_nested_toml_is_one_line(depth):
    """A 1 KB file of arrays ~500 deep gave a RecursionError traceback from the TOML parser."""
    text = next(p for p in BASE_FILES if p.name == G).read_text() + "\nx = " + "[" * depth + "]" * depth + "\n"
    with pytest.raises(ScenarioError) as info:
        loads(text, FILE)
    message = str(info.value)
    assert message.startswith(f"{FILE}: ") and "\n" not in message and "nested" in message and "16 levels" in message


def test_unbalance_scale_applies_to_the_shaft_eccentricity_too():
    """docs/scenario-format.md: [loads].unbalance_scale multiplies all eccentricities (it skipped the shaft's)."""
    ecc = [1e-5, 0.0, 2e-5, 0.0]
    once = loads(dumps(edit(G, element(2, eccentricity=ecc))), FILE)
    scaled = loads(dumps(edit(G, lambda d: (element(2, eccentricity=ecc)(d), d.update(loads={"unbalance_scale": 3.0})))), FILE)
    assert scaled.rotor.elements[1].eccentricity == tuple(3.0 * e for e in ecc)
    np.testing.assert_allclose(assemble(scaled.rotor).U, 3.0 * assemble(once.rotor).U, rtol=1e-15)


def test_reliability_doc_is_in_sync():
    """docs/reliability.md and the README carry the tables of tests/hardening/counts.py and the catalogue size."""
    from . import test_hardening_faults, test_hardening_interrupts, test_hardening_numerics

    doc = (ROOT / "docs" / "reliability.md").read_text()
    for table in (counts.BAD_INPUTS, counts.ROTORS, counts.FAULTS):
        assert counts.markdown(table) in doc
    assert f"{len(CATALOGUE)} catalogued messages" in doc
    assert f"{test_hardening_faults.DETERMINISTIC_FAULTS} deterministic faults" in doc
    assert f"{test_hardening_faults.RECOVERED_FILES} recovered files" in doc
    assert f"{test_hardening_numerics.EXTREME_CASES} extreme rotors" in doc

    def total(table, column):
        return sum(row[column] for row in table.values())

    faults, files = test_hardening_faults.DETERMINISTIC_FAULTS, test_hardening_faults.RECOVERED_FILES
    expected = (
        f"{total(counts.BAD_INPUTS, 1)} bad inputs in the default run ({total(counts.BAD_INPUTS, 2)} more with `-m slow`)",
        f"{total(counts.ROTORS, 1)} random rotors ({total(counts.ROTORS, 2)})",
        f"{faults + total(counts.FAULTS, 1)} faults injected ({total(counts.FAULTS, 2)})",
        f"{files + total(counts.FAULTS, 1)} files read back after a fault ({total(counts.FAULTS, 2)})",
    )
    interrupts = counts.examples("test_random_interrupts"), counts.examples("test_random_interrupts_slow", slow=True)
    expected += (
        f"{interrupts[0]} random interrupts of real processes ({interrupts[1]} with `-m slow`)",
        f"{test_hardening_interrupts.DETERMINISTIC_CASES} deterministic output cases",
    )
    prose = " ".join(doc.split())
    for sentence in expected:
        assert sentence in prose, sentence
    readme = " ".join((ROOT / "README.md").read_text().split("## Reliability", 1)[1].split("\n## ", 1)[0].split())
    slow_total = sum(total(t, 2) for t in (counts.BAD_INPUTS, counts.ROTORS, counts.FAULTS))
    for sentence in (
        f"{total(counts.BAD_INPUTS, 1)} bad inputs, {total(counts.ROTORS, 1)} random rotors and "
        f"{faults + total(counts.FAULTS, 1)} injected faults, {interrupts[0]} of them SIGINT, SIGTERM or SIGKILL",
        f"({interrupts[1]} with `-m slow`), and reads back {files + total(counts.FAULTS, 1)} files after faults",
        f"`-m slow` adds about {round(slow_total, -3):,} more",
    ):
        assert sentence in readme, sentence
