"""Sweeps on a real Dask cluster (a ``dask scheduler`` and two ``dask worker`` processes, the
session's: tests/conftest.py dask_scheduler) against direct runs of their cases.

References: a direct run of each case's scenario, written to a file and run as a user
would (``rotorsim.scenario.load``, ``run_scenario``, the analysis functions; and the
``rotorsim simulate`` / ``critical`` commands for one case), compared to the last bit:
the sweep must run the same code path on the same input, so any difference, even of one
ulp, is a bug (a different input, a different path, or state leaking between cases).  And
the same sweep on 2 workers, on 1 worker (through the command line) and in a plain loop:
the same table, whatever the number of workers and the order cases finish in.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.forced import response_sweep
from rotorsim.analysis.modal import whirl
from rotorsim.analysis.stability import stability_map
from rotorsim.assembly import assemble
from rotorsim.cli import main
from rotorsim.runs import run_scenario
from rotorsim.scenario import load
from rotorsim.sweep import load_sweep
from rotorsim.sweep.runner import run_sweep
from rotorsim.sweep.store import read_results

from .conftest import RPM
from .sweep_helpers import MIXED, write_sweep


@pytest.fixture(scope="module")
def client2(dask_scheduler):
    """A client of the session's 2-worker cluster (tests/conftest.py dask_scheduler)."""
    from distributed import Client

    with Client(dask_scheduler.address, timeout=60) as client:
        yield client


@pytest.fixture(scope="module")
def mixed(tmp_path_factory, client2):
    """The mixed grid x draws sweep, run once on the 2-worker cluster."""
    folder = tmp_path_factory.mktemp("mixed")
    path = write_sweep(folder, MIXED)
    sweep = load_sweep(path)
    run = run_sweep(sweep, folder / "out", client=client2)
    return folder, path, sweep, run, read_results(run.table)


def same(a, b) -> bool:
    """Equal to the last bit, NaN equal to NaN."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b)


def rows_equal(t1, t2, drop=("wall_s", "cpu_s")) -> None:
    r1, r2 = t1.to_pylist(), t2.to_pylist()
    assert len(r1) == len(r2)
    for a, b in zip(r1, r2):
        assert set(a) == set(b)
        bad = {k: (a[k], b[k]) for k in a if k not in drop and not same(a[k], b[k])}
        assert not bad, f"case {a['case']}: {bad}"


def direct_order_peaks(result) -> dict:
    """The order-tracked peaks of a direct run, by column name (the reference for runup_summary):
    what ``rotorsim simulate --json`` gives under ``orders.peaks``."""
    from rotorsim.orders import order_peaks

    out = {}
    for rec in order_peaks(result, (1, 2)):
        pre = f"runup_node{rec['node']}_{rec['order']}x_peak"
        for suffix, key in (("_m", "amplitude_m"), ("_speed_rpm", "speed_rpm"), ("_phase_rad", "phase_rad")):
            out[pre + suffix] = math.nan if rec[key] is None else float(rec[key])
    return out


def test_every_case_equals_a_direct_run(mixed, tmp_path, capsys):
    folder, path, sweep, run, table = mixed
    rows = table.to_pylist()
    assert [r["case"] for r in rows] == list(range(len(sweep))) == list(range(6))
    assert run.ran == 6 and run.workers == 2
    assert all(r["status"] == "ok" and r["error"] == "" for r in rows), [r["error"] for r in rows]
    for r in rows:
        case_file = tmp_path / f"case{r['case']}.toml"
        case_file.write_text(sweep.case(r["case"]).text)
        scenario = load(case_file)  # the direct run: the case as a user's scenario file
        for key in sweep.keys:
            assert r[key] == sweep.case(r["case"]).values[key]
        system = assemble(scenario.rotor)
        result = run_scenario(scenario)
        assert r["runup_status"] == result.status == "ok"
        for p in result.peaks():
            assert r[f"runup_node{p['node']}_peak_m"] == p["amplitude_m"]
            assert r[f"runup_node{p['node']}_peak_speed_rpm"] == p["speed_rpm"]
        for column, value in direct_order_peaks(result).items():
            assert same(r[column], value), column
        crit = critical_speeds(system) * RPM
        assert [r[f"critical_{j}_rpm"] for j in range(1, 5)] == list(crit[:4])
        modes = whirl(system, 3000.0 / RPM)
        assert [r[f"whirl_3000rpm_mode{j}_rpm"] for j in range(1, 4)] == list(modes.whirl_speeds[:3] * RPM)
        assert [r[f"whirl_3000rpm_mode{j}_log_decrement"] for j in range(1, 4)] == list(modes.log_decrements[:3])
        stab = stability_map(system, np.linspace(0.0, 8000.0, 5) / RPM, refine=False)
        assert r["stability_max_growth_rate_per_s"] == stab["growth_rate_per_s"].max()
        assert r["stability_bands"] == len(stab["regions_rad_s"])
        bands = stab["regions_rad_s"]
        assert same(r["stability_first_band_start_rpm"], bands[0][0] * RPM if bands else math.nan)
        assert r["stability_unstable_width_rpm"] == float(sum(b * RPM - a * RPM for a, b in bands))
        resp = response_sweep(system, np.linspace(0.0, 4000.0, 21) / RPM, nodes=(1, 8), gravity=scenario.gravity)
        for j, node in enumerate((1, 8)):
            assert r[f"response_node{node}_1x_peak_m"] == resp.unbalance[:, j].max()
            assert r[f"response_node{node}_2x_peak_m"] == resp.gravity_2x[:, j].max()
        # The varied values did reach the model.
        assert scenario.rotor.bearings[0].kyy == r["bearings[1].k"]
        assert scenario.unbalance_scale == r["loads.unbalance_scale"]

    # One case through the command line, as a user reproduces it: rotorsim sweep --case, then simulate / critical.
    assert main(["sweep", str(path), "--case", "5"]) == 0
    (tmp_path / "cli5.toml").write_text(capsys.readouterr().out)
    assert main(["simulate", str(tmp_path / "cli5.toml"), "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert main(["critical", str(tmp_path / "cli5.toml"), "--json"]) == 0
    crit = json.loads(capsys.readouterr().out)
    r5 = rows[5]
    assert [r5[f"runup_node{p['node']}_peak_m"] for p in sim["peaks"]] == [p["amplitude_m"] for p in sim["peaks"]]
    assert [r5[f"critical_{j}_rpm"] for j in range(1, 5)] == crit["critical_speeds_rpm"][:4]


def test_same_table_whatever_the_number_of_workers(mixed):
    """2 workers (fixture) and 1 worker (the default local cluster, sized by hand): one table.

    (The plain loop is the direct run of the previous test, case by case.)"""
    folder, path, sweep, run, table2 = mixed
    one = run_sweep(sweep, folder / "one", workers=1)
    assert one.ran == 6 and one.workers == 1
    rows_equal(read_results(one.table), table2)


def test_summary_on_stdout(mixed, capsys):
    folder, path, sweep, run, table = mixed
    assert main(["sweep", str(path), "--out", str(folder / "out"), "--resume", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["cases"] == info["skipped"] == 6 and info["ran"] == 0 and info["counts"] == {"ok": 6}
    # The printed worst case is the table's.
    col = info["worst"]["column"]
    values = table.column(col).to_pylist()
    assert col == "runup_node1_1x_peak_m" and info["worst"]["value"] == max(values)
    assert info["worst"]["case"] == values.index(max(values))
    bands = table.column("stability_bands").to_pylist()
    assert info["unstable_cases"] == sum(b > 0 for b in bands) and info["stability_cases"] == 6
    assert main(["sweep", str(path), "--out", str(folder / "out"), "--resume"]) == 0
    text = capsys.readouterr().out
    assert "6 cases, 0 run now" in text and "6 already done" in text and "status: ok 6" in text
    assert f"worst (max {col}): {max(values):.6g} in case {values.index(max(values))}" in text


def test_resume_of_a_finished_sweep_runs_nothing_and_keeps_the_table(mixed, client2):
    folder, path, sweep, run, table = mixed
    again = run_sweep(sweep, folder / "out", client=client2, resume=True)
    assert again.ran == 0 and again.skipped == 6
    rows_equal(read_results(again.table), table, drop=())


def test_a_folder_with_results_is_not_overwritten(mixed, capsys):
    folder, path, sweep, run, table = mixed
    assert main(["sweep", str(path), "--out", str(folder / "out")]) == 2
    err = capsys.readouterr().err
    assert "holds the results of a sweep already; use --resume" in err and err.count("\n") == 1
    rows_equal(read_results(folder / "out"), table, drop=())


def test_sweep_plot(mixed, tmp_path, capsys):
    folder, path, sweep, run, table = mixed
    out = tmp_path / "plot.png"
    args = ["sweep-plot", str(folder / "out"), "--x", "bearings[1].k", "--x", "loads.unbalance_scale"]
    assert main([*args, "--y", "runup_node8_1x_peak_m", "--y", "critical_1_rpm", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["sweep-plot", str(folder / "out"), "--y", "nope_m"]) == 2
    assert "no column 'nope_m'" in capsys.readouterr().err
