"""Sweep files → cases (rotorsim.sweep.spec): keys, grids, seeded draws, errors.

References: the definition of the case order (the Cartesian product of the axes, last
axis fastest, as ``itertools.product``; zipped keys step together), the distributions
themselves (moments of 4000 draws, within 4 standard errors: a false alarm once in
~16,000 runs, and the draws are fixed by the seed so the verdict is the same every run),
and reproducibility case by case (a draw depends on the seed, the draw number and the key
only).  Every case's scenario goes through the real loader, so its errors are the loader's.
"""

from __future__ import annotations

import itertools
import math
import statistics
import tomllib

import pytest

from rotorsim.scenario import ScenarioError, loads
from rotorsim.sweep.spec import SweepError, check_key, load_sweep, loads_sweep, parse_key, set_key

from .conftest import SCENARIOS
from .sweep_helpers import CROSSED, write_base, write_sweep


def get_key(data, parts):
    for p in parts:
        data = data[p - 1] if isinstance(p, int) else data[p]
    return data


def test_parse_key():
    assert parse_key("bearings[1].k") == ("bearings", 1, "k")
    assert parse_key("simulation.profile") == ("simulation", "profile")
    assert parse_key("disks[2].eccentricity[1]") == ("disks", 2, "eccentricity", 1)
    assert parse_key('materials."my steel".density') == ("materials", "my steel", "density")
    for bad in ("", "bearings[1]k", "bearings..k", "bearings[x].k", ".k"):
        with pytest.raises(ValueError):
            parse_key(bad)


def test_check_and_set_keys():
    data = {"bearings": [{"k": 1.0}, {"k": 2.0}], "simulation": {"duration": 1.0}}
    set_key(data, parse_key("bearings[2].c"), 5.0)
    set_key(data, parse_key("loads.unbalance_scale"), 2.0)  # the [loads] table is created
    assert data["bearings"][1] == {"k": 2.0, "c": 5.0} and data["loads"] == {"unbalance_scale": 2.0}
    with pytest.raises(ValueError, match="1-based"):
        check_key(data, parse_key("bearings[0].k"))
    with pytest.raises(ValueError, match=r"has 2 entries, so \[3\] does not exist"):
        check_key(data, parse_key("bearings[3].k"))
    with pytest.raises(ValueError, match="not an array"):
        check_key(data, parse_key("simulation[1].duration"))
    with pytest.raises(ValueError, match="a value, not a table"):
        check_key(data, parse_key("simulation.duration.x"))
    with pytest.raises(ValueError, match="cannot be indexed"):
        check_key(data, parse_key("disks[1].mass"))


def test_grid_order_crossed_and_zipped(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, CROSSED))
    assert len(sweep) == 2 * 2 * 3
    assert sweep.keys == (
        "bearings[1].k",
        "bearings[2].k",
        "simulation.stop_rpm",
        "disks[1].eccentricity[1]",
        "loads.unbalance_scale",
    )
    # Reference order: product of the axes (zipped bearings, then stop_rpm), then the draws.
    expected = list(itertools.product([(2.0e7, 2.5e7), (4.0e7, 5.0e7)], [5000.0, 6000.0], range(3)))
    for i, ((k1, k2), stop, draw) in enumerate(expected):
        values, d = sweep.case_values(i)
        assert (values["bearings[1].k"], values["bearings[2].k"], values["simulation.stop_rpm"], d) == (k1, k2, stop, draw)
    # Common random numbers: draw d is the same at every grid point.
    assert sweep.case_values(0)[0]["loads.unbalance_scale"] == sweep.case_values(9)[0]["loads.unbalance_scale"]
    assert sweep.case_values(0)[0]["loads.unbalance_scale"] != sweep.case_values(1)[0]["loads.unbalance_scale"]


def test_case_text_is_the_base_with_the_values_set(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, CROSSED))
    base = tomllib.loads((tmp_path / "base.toml").read_text())
    for i in range(len(sweep)):
        case = sweep.case(i)
        data = tomllib.loads(case.text)
        for key, value in case.values.items():
            assert get_key(data, parse_key(key)) == value
        # Everything not varied is the base's, exactly (floats round-trip through TOML).
        for key in ("elements", "disks", "bearings"):
            for a, b in zip(data[key], base[key]):
                assert {k: v for k, v in a.items() if k not in ("k", "eccentricity")} == {
                    k: v for k, v in b.items() if k not in ("k", "eccentricity")
                }
        assert data["disks"][0]["eccentricity"][1] == base["disks"][0]["eccentricity"][1]
        scenario = sweep.load_case(case)
        assert scenario.unbalance_scale == case.values["loads.unbalance_scale"]
        assert scenario.rotor.bearings[0].kyy == case.values["bearings[1].k"]
    hashes = {sweep.case(i).hash for i in range(len(sweep))}
    assert len(hashes) == len(sweep)


def test_ranges(tmp_path):
    body = """
[[grid]]
key = "bearings[1].k"
log_range = [1.0e7, 1.0e9, 3]
[[grid]]
key = "bearings[1].c"
range = [0.0, 100.0, 5]
[analyses.critical]
"""
    sweep = load_sweep(write_sweep(tmp_path, body))
    ks = sorted({sweep.case_values(i)[0]["bearings[1].k"] for i in range(len(sweep))})
    cs = sorted({sweep.case_values(i)[0]["bearings[1].c"] for i in range(len(sweep))})
    assert ks == [1.0e7, 1.0e8, 1.0e9] and cs == [0.0, 25.0, 50.0, 75.0, 100.0]


def _draws(tmp_path, distribution: str, n: int = 4000, seed: int = 5):
    params = {"uniform": "low = 2.0\nhigh = 5.0", "normal": "mean = 3.0\nstd = 0.5", "lognormal": "median = 2.0\nsigma = 0.3"}
    body = f"""
[draws]
samples = {n}
seed = {seed}
[[random]]
key = "loads.unbalance_scale"
distribution = "{distribution}"
{params[distribution]}
[analyses.critical]
"""
    sweep = load_sweep(write_sweep(tmp_path, body))
    return [sweep.case_values(i)[0]["loads.unbalance_scale"] for i in range(n)]


@pytest.mark.parametrize(
    "distribution, mean, std",
    [
        ("uniform", 3.5, 3.0 / math.sqrt(12)),
        ("normal", 3.0, 0.5),
        ("lognormal", 2.0 * math.exp(0.3**2 / 2), 2.0 * math.exp(0.3**2 / 2) * math.sqrt(math.exp(0.3**2) - 1)),
    ],
)
def test_draws_follow_their_distribution(tmp_path, distribution, mean, std):
    x = _draws(tmp_path, distribution)
    n = len(x)
    assert abs(statistics.fmean(x) - mean) < 4 * std / math.sqrt(n)
    assert abs(statistics.stdev(x) / std - 1) < 4 * math.sqrt(0.5 / n) * (3 if distribution == "lognormal" else 1.5)
    if distribution == "uniform":
        assert 2.0 < min(x) and max(x) < 5.0


def test_draws_reproducible_case_by_case(tmp_path):
    """A draw depends on (seed, draw, key) only: not on the other parameters, their order, or the grid."""
    one = """
[draws]
samples = 5
seed = 99
[[random]]
key = "loads.unbalance_scale"
distribution = "normal"
mean = 1.0
std = 0.1
[analyses.critical]
"""
    two = """
[[grid]]
key = "bearings[1].k"
values = [1.0e7, 2.0e7, 3.0e7]
[draws]
samples = 5
seed = 99
[[random]]
key = "bearings[2].k"
distribution = "uniform"
low = 1.0e7
high = 2.0e7
[[random]]
key = "loads.unbalance_scale"
distribution = "normal"
mean = 1.0
std = 0.1
[analyses.critical]
"""
    a = load_sweep(write_sweep(tmp_path, one, name="a.toml"))
    b = load_sweep(write_sweep(tmp_path, two, name="b.toml"))
    ua = [a.case_values(d)[0]["loads.unbalance_scale"] for d in range(5)]
    for point in range(3):
        ub = [b.case_values(point * 5 + d)[0]["loads.unbalance_scale"] for d in range(5)]
        assert ub == ua
    # Asking for the cases in any order gives the same values (no generator state between cases).
    assert [b.case_values(i)[0] for i in reversed(range(15))] == [b.case_values(i)[0] for i in range(15)][::-1]
    # Another seed, other draws.
    c = load_sweep(write_sweep(tmp_path, one.replace("seed = 99", "seed = 100"), name="c.toml"))
    assert [c.case_values(d)[0]["loads.unbalance_scale"] for d in range(5)] != ua


@pytest.mark.parametrize(
    "body, key, message",
    [
        ("[analyses.critical]\n", "grid", "nothing is varied"),
        ('[[grid]]\nkey = "bearings[0].k"\nvalues = [1.0]\n[analyses.critical]\n', "grid[1].key", "1-based"),
        ('[[grid]]\nkey = "bearings[3].k"\nvalues = [1.0]\n[analyses.critical]\n', "grid[1].key", "has 2 entries"),
        ('[[grid]]\nkey = "bearings[1].kk"\nvalues = [1.0]\n[analyses.critical]\n', "grid[1].key", "unknown key"),
        ('[[grid]]\nkey = "bearings[1].k"\nvalues = []\n[analyses.critical]\n', "grid[1].values", "non-empty"),
        ('[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\nrange = [1, 2, 3]\n[analyses.critical]\n', "grid[1]", "exactly one"),
        ('[[grid]]\nkey = "bearings[1].k"\nlog_range = [0.0, 1.0, 3]\n[analyses.critical]\n', "grid[1].log_range", "> 0"),
        (
            '[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0, 2.0]\naxis = "a"\n[[grid]]\nkey = "bearings[2].k"\n'
            'values = [1.0]\naxis = "a"\n[analyses.critical]\n',
            "grid[2].axis",
            "needs 2 values",
        ),
        (
            '[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[[grid]]\nkey = "bearings[1].k"\nvalues = [2.0]\n'
            "[analyses.critical]\n",
            "grid[2].key",
            "varied twice",
        ),
        (
            '[[random]]\nkey = "bearings[1].k"\ndistribution = "normal"\nmean = 1.0\nstd = 0.1\n[analyses.critical]\n',
            "draws.samples",
            "missing",
        ),
        (
            '[draws]\nsamples = 3\n[[random]]\nkey = "bearings[1].k"\ndistribution = "normal"\nmean = 1.0\nstd = 0.1\n'
            "[analyses.critical]\n",
            "draws.seed",
            "missing",
        ),
        (
            '[draws]\nsamples = 3\nseed = 1\n[[random]]\nkey = "bearings[1].k"\ndistribution = "gauss"\n[analyses.critical]\n',
            "random[1].distribution",
            "must be one of",
        ),
        (
            '[draws]\nsamples = 3\nseed = 1\n[[random]]\nkey = "bearings[1].k"\ndistribution = "uniform"\nlow = 2.0\n'
            "high = 1.0\n[analyses.critical]\n",
            "random[1].high",
            "above low",
        ),
        ('[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n', "analyses", "missing"),
        ('[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[analyses.modal]\n', "analyses.modal", "unknown key"),
        ('[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[analyses.stability]\n', "analyses.stability.speeds_rpm", "missing"),
        (
            '[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[analyses.critical]\n[run]\ntime_limit_s = 0\n',
            "run.time_limit_s",
            "> 0",
        ),
        (
            '[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[analyses.critical]\nextra = 1\n',
            "analyses.critical.extra",
            "unknown key",
        ),
    ],
)
def test_sweep_errors_name_the_sweep_file_and_key(tmp_path, body, key, message):
    path = write_sweep(tmp_path, body)
    with pytest.raises(SweepError) as err:
        load_sweep(path)
    assert err.value.file == str(path) and err.value.key == key and message in err.value.problem, str(err.value)


def test_bad_values_are_errors_of_their_cases_not_of_the_sweep(tmp_path):
    """A value the loader refuses fails its own case, with the loader's message naming the key."""
    path = write_sweep(tmp_path, '[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0e7, -1.0]\n[analyses.critical]\n')
    sweep = load_sweep(path)
    sweep.load_case(sweep.case(0))
    with pytest.raises(ScenarioError) as err:
        sweep.load_case(sweep.case(1))
    assert err.value.key == "bearings[1].k" and "[case 1]" in err.value.file and "must be >= 0" in err.value.problem


def test_base_errors_are_reported(tmp_path):
    write_base(tmp_path)
    with pytest.raises(SweepError, match="cannot read the base scenario"):
        loads_sweep(
            'base = "nope.toml"\n[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[analyses.critical]\n', "s.toml", tmp_path
        )
    (tmp_path / "bad.toml").write_text((tmp_path / "base.toml").read_text().replace("k = 33000000.0", "k = -1.0", 1))
    with pytest.raises(ScenarioError, match=r"bad.toml: bearings\[1\].k"):
        loads_sweep(
            'base = "bad.toml"\n[[grid]]\nkey = "bearings[2].k"\nvalues = [1.0]\n[analyses.critical]\n', "s.toml", tmp_path
        )
    no_sim = loads((tmp_path / "base.toml").read_text())
    assert no_sim.simulation  # the helper's base has one; a runup without it is refused:
    (tmp_path / "nosim.toml").write_text((tmp_path / "base.toml").read_text().split("[simulation]")[0])
    with pytest.raises(SweepError, match="needs a \\[simulation\\] table"):
        loads_sweep(
            'base = "nosim.toml"\n[[grid]]\nkey = "bearings[1].k"\nvalues = [1.0]\n[analyses.runup]\n', "s.toml", tmp_path
        )


@pytest.mark.parametrize("name, cases", [("bearing_stiffness.toml", 10), ("unbalance_montecarlo.toml", 200)])
def test_shipped_sweeps_load(name, cases):
    sweep = load_sweep(SCENARIOS / "sweeps" / name)
    assert len(sweep) == cases
    sweep.load_case(sweep.case(len(sweep) - 1))
