"""Results as tables: named columns for CSV files and pandas DataFrames.

A table is a dict of column name -> 1-D array, all of one length, in SI units with the
unit in the name (``speed_rad_s``, ``node3_unbalance_amplitude_m``).  The ``--csv`` option
of the analysis commands writes these tables (with speed columns converted to the unit
the user picked); ``to_dataframe`` turns one into a pandas DataFrame when pandas is
installed (pandas is optional: ``pip install pandas``).  The tables of a run and of its
order tracks are made next to them (:func:`rotorsim.results.simulation_table`,
:func:`rotorsim.orders.order_table`), which import this module, not the other way round.
"""

from __future__ import annotations

import csv
import os

import numpy as np

Table = dict[str, np.ndarray]


def check_table(table: Table) -> Table:
    """``table`` itself, after checking that its columns have one length (ValueError if not)."""
    lengths = {len(v) for v in table.values()}
    if len(lengths) > 1:
        raise ValueError(f"table columns differ in length: {sorted(lengths)}")
    return table


_check = check_table


def whirl_table(modes, frame: str = "rotating") -> Table:
    """Whirl speeds (rad/s), log decrements and directions of :class:`~rotorsim.analysis.modal.Modes`.

    ``frame`` "rotating": ω_r relative to R and the direction relative to R (Eq. 28);
    "stationary": the dominant of Ω ± ω_r (Eq. 29) and its direction in S.
    """
    if frame == "rotating":
        w, ld, fwd = modes.whirl_speeds, modes.log_decrements, modes.forward_relative >= 0.5
    elif frame == "stationary":
        st = modes.stationary()
        w, ld, fwd = st.whirl_speeds, st.log_decrements, st.forward
    else:
        raise ValueError(f"frame must be 'rotating' or 'stationary', got {frame!r}")
    return _check(
        {
            "mode": np.arange(1, len(w) + 1),
            "whirl_speed_rad_s": np.asarray(w, dtype=float),
            "log_decrement": np.asarray(ld, dtype=float),
            "direction": np.where(np.asarray(fwd), "forward", "backward"),
        }
    )


def critical_table(critical_speeds) -> Table:
    """Critical speeds (rad/s), numbered from 1.

    ``critical_speeds`` is an array of speeds (Eq. 41, :func:`~rotorsim.analysis.critical.critical_speeds`)
    or a :class:`~rotorsim.analysis.critical.CriticalSpeedTable`, whose speeds come once each
    with their multiplicity, whirl, plane, order and log decrement (empty where not defined).
    """
    items = getattr(critical_speeds, "speeds", None)
    if items is None:
        c = np.asarray(critical_speeds, dtype=float)
        return {"number": np.arange(1, len(c) + 1), "critical_speed_rad_s": c}

    def column(name, missing):
        return np.array([missing if getattr(c, name) is None else getattr(c, name) for c in items])

    return _check(
        {
            "number": np.arange(1, len(items) + 1),
            "critical_speed_rad_s": np.array([c.speed for c in items], dtype=float),
            "multiplicity": np.array([c.multiplicity for c in items], dtype=int),
            "whirl": column("whirl", ""),
            "plane": column("plane", ""),
            "order": column("order", ""),
            "log_decrement": np.array([np.nan if c.log_decrement is None else c.log_decrement for c in items], dtype=float),
        }
    )


def campbell_table(data: dict) -> Table:
    """:func:`~rotorsim.analysis.modal.campbell` output: one row per spin speed, three columns per mode.

    ``modeK_whirl_speed_rad_s`` is the stationary-frame whirl speed (signed: negative =
    backward), ``modeK_rotating_whirl_speed_rad_s`` ω_r, ``modeK_log_decrement`` (R).
    """
    out = {"speed_rad_s": np.asarray(data["speed_rad_s"], dtype=float)}
    for k in range(data["stationary_rad_s"].shape[1]):
        out[f"mode{k + 1}_whirl_speed_rad_s"] = data["stationary_rad_s"][:, k]
        out[f"mode{k + 1}_rotating_whirl_speed_rad_s"] = data["rotating_rad_s"][:, k]
        out[f"mode{k + 1}_log_decrement"] = data["log_decrements"][:, k]
    return _check(out)


def stability_table(data: dict) -> Table:
    """:func:`~rotorsim.analysis.stability.stability_map` output, one row per spin speed."""
    growth = np.asarray(data["growth_rate_per_s"], dtype=float)
    return _check(
        {
            "speed_rad_s": np.asarray(data["speed_rad_s"], dtype=float),
            "growth_rate_per_s": growth,
            "min_log_decrement": np.asarray(data["min_log_decrement"], dtype=float),
            "unstable": growth > 0,
        }
    )


def response_table(resp) -> Table:
    """:class:`~rotorsim.analysis.forced.NodeResponse` (Eqs. 36-40), one row per spin speed."""
    out = {"speed_rad_s": np.asarray(resp.speed, dtype=float)}
    fields = (
        ("unbalance_amplitude_m", resp.unbalance),
        ("unbalance_phase_rad", resp.unbalance_phase),
        ("gravity_2x_amplitude_m", resp.gravity_2x),
        ("gravity_2x_phase_rad", resp.gravity_2x_phase),
        ("gravity_static_y_m", resp.gravity_static_y),
        ("gravity_static_z_m", resp.gravity_static_z),
        ("gravity_rotating_y_amplitude_m", resp.gravity_rotating_y),
        ("gravity_rotating_z_amplitude_m", resp.gravity_rotating_z),
    )
    for j, node in enumerate(resp.nodes):
        for name, values in fields:
            out[f"node{node}_{name}"] = values[:, j]
    return _check(out)


def to_dataframe(table: Table):
    """A pandas DataFrame of ``table`` (raises ImportError naming the package if pandas is missing)."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("DataFrames need pandas: pip install pandas (or rotorsim[test])") from None
    return pd.DataFrame({k: np.asarray(v) for k, v in table.items()})


def write_csv(table: Table, path: str | os.PathLike) -> None:
    """Write ``table`` as CSV with a header line; floats with 17 significant digits (read back exactly)."""
    _check(table)
    names = list(table)
    cols = [np.asarray(table[k]) for k in names]
    rows = len(cols[0]) if cols else 0

    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return "true" if v else "false"
        if isinstance(v, (float, np.floating)):
            return "" if np.isnan(v) else format(float(v), ".17g")
        return str(v)

    with open(path, "w", encoding="utf-8", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(names)
        for i in range(rows):
            w.writerow([cell(c[i]) for c in cols])
