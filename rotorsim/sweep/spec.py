"""Sweep files (TOML) → cases: overrides of the base scenario's keys, their text and hash.

A case is the base scenario with some of its keys set to other values.  The keys are the
scenario's own, written as the loader's error messages write them (``bearings[1].k``,
``simulation.stop_rpm``, ``disks[2].eccentricity[1]``, indices 1-based); a case is the
base's TOML data with those values set, written back as TOML and loaded by
:func:`rotorsim.scenario.loads`, so every check of the loader applies to every case and a
key the loader learns needs nothing here.  The format is documented in
``docs/sweep-format.md``.

Random draws are reproducible case by case: the value of parameter ``key`` in draw ``d``
is a function of (seed, d, key) only, made from one uniform number of its own PCG64
stream (seed sequence ``(seed, spawn key (d, crc32(key)))``) by the inverse distribution
function; it does not depend on the order of the cases, the other parameters or the
workers.  NumPy guarantees the bit stream of PCG64 and SeedSequence across versions (not
that of its Generator's distributions, which is why they are not used).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import statistics
import tomllib
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..scenario import Scenario, ScenarioError, loads

#: Version of the case hash and of the table's layout; a change re-runs resumed cases.
FORMAT = 1

_TOP = ("title", "description", "base", "grid", "draws", "random", "analyses", "keep", "run", "report")
ANALYSES = ("runup", "stability", "critical", "whirl", "response")


class SweepError(ScenarioError):
    """A sweep file that cannot be used: ``file: key: problem`` (exit status 2 on the CLI)."""


# -- keys: paths into the scenario's TOML data ------------------------------------------------

_SEGMENT = re.compile(r'(?:(?P<name>[A-Za-z0-9_-]+)|"(?P<quoted>[^"]*)")(?P<idx>(?:\[\d+\])*)')


def parse_key(key: str) -> tuple:
    """``'bearings[1].k'`` → ``('bearings', 1, 'k')``: names (str) and 1-based indices (int).

    Raises ValueError with what is wrong.
    """
    if not isinstance(key, str) or not key:
        raise ValueError(f"must be a scenario key such as 'bearings[1].k', got {key!r}")
    parts: list = []
    pos = 0
    while True:
        m = _SEGMENT.match(key, pos)
        if not m:
            raise ValueError(f"{key!r} is not a scenario key (names joined by '.', 1-based [index] after a name)")
        parts.append(m.group("name") if m.group("name") is not None else m.group("quoted"))
        parts.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group("idx")))
        pos = m.end()
        if pos == len(key):
            return tuple(parts)
        if key[pos] != ".":
            raise ValueError(f"{key!r} is not a scenario key: unexpected {key[pos]!r} at position {pos + 1}")
        pos += 1


def _where(parts: tuple, upto: int) -> str:
    out = ""
    for p in parts[:upto]:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def check_key(data: dict, parts: tuple) -> None:
    """Raise ValueError unless ``parts`` can be set in the scenario ``data``.

    Tables along the way may be missing (they are created, e.g. ``[loads]``); arrays must
    have the indexed entry, since a case cannot invent an element or a bearing.
    """
    node: Any = data
    for i, p in enumerate(parts):
        if isinstance(p, int):
            if not isinstance(node, list):
                raise ValueError(f"{_where(parts, i)} is not an array, so [{p}] does not apply")
            if not 1 <= p <= len(node):
                hint = " (indices are 1-based, as in the scenario's error messages)" if p == 0 else ""
                raise ValueError(f"{_where(parts, i)} has {len(node)} entries, so [{p}] does not exist{hint}")
            node = node[p - 1]
        else:
            if node is None:  # a table created on the way
                continue
            if not isinstance(node, dict):
                raise ValueError(f"{_where(parts, i)} is a value, not a table, so .{p} does not apply")
            node = node.get(p)
            if node is None and i + 1 < len(parts) and isinstance(parts[i + 1], int):
                raise ValueError(f"{_where(parts, i + 1)} is not in the base scenario, so it cannot be indexed")


def set_key(data: dict, parts: tuple, value: Any) -> None:
    """Set ``parts`` (checked by :func:`check_key`) to ``value`` in ``data``, in place."""
    node: Any = data
    for p in parts[:-1]:
        if isinstance(p, int):
            node = node[p - 1]
        else:
            node = node.setdefault(p, {})
    last = parts[-1]
    if isinstance(last, int):
        node[last - 1] = value
    else:
        node[last] = value


# -- the sweep file -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Parameter:
    """One varied key: grid values, or a distribution to draw from."""

    key: str
    parts: tuple
    values: tuple = ()  # grid
    axis: str = ""  # grid: entries with the same axis vary together (zipped)
    distribution: str = ""  # random: "uniform", "normal", "lognormal"
    params: tuple = ()  # random: (low, high), (mean, std), (median, sigma)

    def draw(self, seed: int, draw: int) -> float:
        """The value of this random parameter in draw ``draw`` (see the module docstring)."""
        import numpy as np

        ss = np.random.SeedSequence(seed, spawn_key=(draw, zlib.crc32(self.key.encode())))
        raw = int(np.random.PCG64(ss).random_raw())
        u = ((raw >> 11) + 0.5) / 2.0**53  # in (0, 1), never 0 or 1
        a, b = self.params
        if self.distribution == "uniform":
            return a + (b - a) * u
        z = statistics.NormalDist().inv_cdf(u)
        if self.distribution == "normal":
            return a + b * z
        return a * math.exp(b * z)  # lognormal: median · exp(σ z)


@dataclass(frozen=True)
class Case:
    """One case of a sweep.

    Attributes
    ----------
    index : int
        0-based case number: grid points in order (last axis fastest), each with draws
        ``0 .. samples-1``.
    values : dict
        Scenario key → value of this case.
    draw : int or None
        The draw number (None without random parameters).
    text : str
        The case's scenario as TOML.
    hash : str
        SHA-256 of the case's scenario text, analyses and what is kept: ``--resume`` skips
        a case whose hash is in the table.
    """

    index: int
    values: dict
    draw: int | None
    text: str
    hash: str


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep file."""

    path: str
    title: str
    base_path: str
    base_text: str
    base_data: dict
    parameters: tuple[Parameter, ...]
    samples: int  # random draws per grid point (0: none)
    seed: int
    analyses: dict  # name -> validated options
    keep_mcap: bool
    time_limit_s: float | None
    worst: str | None
    worst_is: str
    text: str = ""
    _grid: tuple = field(default=(), repr=False)  # axes: tuples of (parameter, values) zipped

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(p.key for p in self.parameters)

    @property
    def grid_points(self) -> int:
        return math.prod(len(ax[0].values) for ax in self._grid) if self._grid else 1

    def __len__(self) -> int:
        return self.grid_points * (self.samples or 1)

    def case_values(self, index: int) -> tuple[dict, int | None]:
        """The key → value overrides of case ``index`` and its draw number."""
        if not 0 <= index < len(self):
            raise IndexError(f"case {index} does not exist; this sweep has cases 0 .. {len(self) - 1}")
        per = self.samples or 1
        point, draw = divmod(index, per)
        values: dict = {}
        for axis in reversed(self._grid):  # last axis fastest, as itertools.product
            point, i = divmod(point, len(axis[0].values))
            for p in axis:
                values[p.key] = p.values[i]
        values = {p.key: values[p.key] for p in self.parameters if p.key in values}
        if self.samples:
            for p in self.parameters:
                if p.distribution:
                    values[p.key] = p.draw(self.seed, draw)
            return values, draw
        return values, None

    def case(self, index: int) -> Case:
        """Case ``index``: its overrides, its scenario text and its content hash."""
        values, draw = self.case_values(index)
        data = copy.deepcopy(self.base_data)
        for p in self.parameters:
            set_key(data, p.parts, values[p.key])
        text = _toml_dumps(data)
        return Case(index, values, draw, text, self.case_hash(text))

    def cases(self):
        """Every case, in order."""
        return (self.case(i) for i in range(len(self)))

    def case_hash(self, text: str) -> str:
        payload = {"format": FORMAT, "scenario": text, "analyses": self.analyses, "mcap": self.keep_mcap}
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()

    def case_file(self, index: int) -> str:
        """The name under which case ``index``'s scenario reports errors."""
        return f"{self.base_path} [case {index}]"

    def load_case(self, case: Case) -> Scenario:
        """Case ``case`` as a scenario, through the loader (raises ScenarioError)."""
        return loads(case.text, self.case_file(case.index))


def _toml_dumps(data: dict) -> str:
    import tomli_w

    return tomli_w.dumps(data)


class _Reader:
    """Typed reads of the sweep file's values with errors naming the sweep file and key."""

    def __init__(self, file: str):
        self.file = file

    def error(self, key: str, problem: str) -> SweepError:
        return SweepError(self.file, key, problem)

    def table(self, raw, key: str, allowed: tuple) -> dict:
        if not isinstance(raw, dict):
            raise self.error(key, f"must be a table, got {type(raw).__name__}")
        for k in raw:
            if k not in allowed:
                raise self.error(f"{key}.{k}" if key else k, f"unknown key; allowed keys: {', '.join(allowed)}")
        return raw

    def number(self, raw, key: str, limit: str = "any") -> float:
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not math.isfinite(raw):
            raise self.error(key, f"must be a finite number, got {raw!r}")
        if limit == ">0" and not raw > 0:
            raise self.error(key, f"must be > 0, got {raw!r}")
        if limit == ">=0" and not raw >= 0:
            raise self.error(key, f"must be >= 0, got {raw!r}")
        return float(raw)

    def integer(self, raw, key: str, minimum: int) -> int:
        if isinstance(raw, bool) or not isinstance(raw, int) or raw < minimum:
            raise self.error(key, f"must be an integer >= {minimum}, got {raw!r}")
        return raw

    def int_list(self, raw, key: str) -> tuple[int, ...]:
        if not isinstance(raw, list) or not raw:
            raise self.error(key, f"must be a non-empty list of positive integers, got {raw!r}")
        return tuple(self.integer(v, f"{key}[{i}]", 1) for i, v in enumerate(raw, start=1))

    def speed_range(self, raw, key: str) -> tuple[float, float, int]:
        if not isinstance(raw, list) or len(raw) != 3:
            raise self.error(key, f"must be [start, stop, count] in rpm, got {raw!r}")
        start, stop = self.number(raw[0], f"{key}[1]", ">=0"), self.number(raw[1], f"{key}[2]", ">=0")
        count = self.integer(raw[2], f"{key}[3]", 1)
        if stop < start:
            raise self.error(key, f"stop must not be below start, got {raw!r}")
        return (start, stop, count)


def _grid_values(rd: _Reader, t: dict, key: str) -> tuple:
    given = [k for k in ("values", "range", "log_range") if k in t]
    if len(given) != 1:
        raise rd.error(key, "give exactly one of values = [...], range = [start, stop, count], log_range = [start, stop, count]")
    how = given[0]
    raw = t[how]
    if how == "values":
        if not isinstance(raw, list) or not raw:
            raise rd.error(f"{key}.values", f"must be a non-empty list, got {raw!r}")
        return tuple(raw)
    if not isinstance(raw, list) or len(raw) != 3:
        raise rd.error(f"{key}.{how}", f"must be [start, stop, count], got {raw!r}")
    start, stop = rd.number(raw[0], f"{key}.{how}[1]"), rd.number(raw[1], f"{key}.{how}[2]")
    count = rd.integer(raw[2], f"{key}.{how}[3]", 1)
    import numpy as np

    if how == "log_range":
        if not (start > 0 and stop > 0):
            raise rd.error(f"{key}.log_range", f"start and stop must be > 0, got {raw!r}")
        return tuple(float(v) for v in np.geomspace(start, stop, count))
    return tuple(float(v) for v in np.linspace(start, stop, count))


_DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("median", "sigma")}


def _analyses(rd: _Reader, raw) -> dict:
    raw = rd.table(raw, "analyses", ANALYSES)
    if not raw:
        raise rd.error("analyses", f"missing; give at least one of [analyses.{'], [analyses.'.join(ANALYSES)}]")
    out: dict = {}
    for name in ANALYSES:
        if name not in raw:
            continue
        key = f"analyses.{name}"
        if name == "runup":
            t = rd.table(raw[name], key, ("orders", "nodes"))
            out[name] = {
                "orders": list(rd.int_list(t.get("orders", [1, 2]), f"{key}.orders")),
                "nodes": list(rd.int_list(t["nodes"], f"{key}.nodes")) if "nodes" in t else None,
            }
        elif name == "stability":
            t = rd.table(raw[name], key, ("speeds_rpm", "refine"))
            if "speeds_rpm" not in t:
                raise rd.error(f"{key}.speeds_rpm", "missing; required as [start, stop, count] in rpm")
            refine = t.get("refine", True)
            if not isinstance(refine, bool):
                raise rd.error(f"{key}.refine", f"must be true or false, got {refine!r}")
            out[name] = {"speeds_rpm": list(rd.speed_range(t["speeds_rpm"], f"{key}.speeds_rpm")), "refine": refine}
        elif name == "critical":
            t = rd.table(raw[name], key, ("count",))
            out[name] = {"count": rd.integer(t.get("count", 4), f"{key}.count", 1)}
        elif name == "whirl":
            t = rd.table(raw[name], key, ("speeds_rpm", "count"))
            sp = t.get("speeds_rpm")
            if not isinstance(sp, list) or not sp:
                raise rd.error(f"{key}.speeds_rpm", f"must be a non-empty list of speeds in rpm, got {sp!r}")
            speeds = [rd.number(v, f"{key}.speeds_rpm[{i}]", ">=0") for i, v in enumerate(sp, start=1)]
            out[name] = {"speeds_rpm": speeds, "count": rd.integer(t.get("count", 4), f"{key}.count", 1)}
        else:  # response
            t = rd.table(raw[name], key, ("speeds_rpm", "nodes"))
            if "speeds_rpm" not in t:
                raise rd.error(f"{key}.speeds_rpm", "missing; required as [start, stop, count] in rpm")
            out[name] = {
                "speeds_rpm": list(rd.speed_range(t["speeds_rpm"], f"{key}.speeds_rpm")),
                "nodes": list(rd.int_list(t["nodes"], f"{key}.nodes")) if "nodes" in t else None,
            }
    return out


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file; raises :class:`SweepError` (or ScenarioError for the base)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SweepError(str(path), "", f"cannot read the file: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise SweepError(str(path), "", "is not UTF-8 text") from None
    return loads_sweep(text, str(path), base_dir=path.parent)


def loads_sweep(text: str, file: str = "<sweep>", base_dir: str | Path = ".") -> Sweep:
    """Validate sweep ``text``; the base scenario's path is relative to ``base_dir``."""
    rd = _Reader(file)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(file, "", f"is not valid TOML: {exc}") from None
    rd.table(data, "", _TOP)
    for k in ("title", "description", "base"):
        if k in data and not isinstance(data[k], str):
            raise rd.error(k, f"must be a string, got {data[k]!r}")
    if "base" not in data:
        raise rd.error("base", "missing; the path of the base scenario, relative to this file")
    base_path = Path(base_dir) / data["base"]
    try:
        base_text = base_path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise rd.error(
            "base", f"cannot read the base scenario {str(base_path)!r}: {getattr(exc, 'strerror', None) or exc}"
        ) from None
    loads(base_text, str(base_path))  # the base must be a valid scenario on its own
    base_data = tomllib.loads(base_text)

    params: list[Parameter] = []
    seen: dict[str, str] = {}

    def key_of(t: dict, where: str) -> tuple[str, tuple]:
        if "key" not in t:
            raise rd.error(f"{where}.key", "missing; the scenario key to vary, e.g. 'bearings[1].k'")
        try:
            parts = parse_key(t["key"])
            check_key(base_data, parts)
        except ValueError as exc:
            raise rd.error(f"{where}.key", str(exc)) from None
        if t["key"] in seen:
            raise rd.error(f"{where}.key", f"{t['key']!r} is varied twice (also by {seen[t['key']]})")
        seen[t["key"]] = where
        return t["key"], parts

    grid = data.get("grid", [])
    if not isinstance(grid, list):
        raise rd.error("grid", "must be an array of [[grid]] tables")
    axes: dict[str, list[Parameter]] = {}
    for i, t in enumerate(grid, start=1):
        where = f"grid[{i}]"
        t = rd.table(t, where, ("key", "values", "range", "log_range", "axis"))
        key, parts = key_of(t, where)
        axis = t.get("axis", key)
        if not isinstance(axis, str):
            raise rd.error(f"{where}.axis", f"must be a string naming the axis, got {axis!r}")
        p = Parameter(key, parts, values=_grid_values(rd, t, where), axis=axis)
        if axis in axes and len(axes[axis][0].values) != len(p.values):
            raise rd.error(
                f"{where}.axis",
                f"zipped with {axes[axis][0].key!r} on axis {axis!r}, so it needs {len(axes[axis][0].values)} values, "
                f"got {len(p.values)}",
            )
        axes.setdefault(axis, []).append(p)
        params.append(p)

    random = data.get("random", [])
    if not isinstance(random, list):
        raise rd.error("random", "must be an array of [[random]] tables")
    draws = rd.table(data.get("draws", {}), "draws", ("samples", "seed"))
    if random and "samples" not in draws:
        raise rd.error("draws.samples", "missing; [[random]] parameters need [draws] samples = N and seed = S")
    if draws and not random:
        raise rd.error("draws", "there are no [[random]] parameters to draw")
    samples = rd.integer(draws["samples"], "draws.samples", 1) if random else 0
    if random and "seed" not in draws:
        raise rd.error("draws.seed", "missing; an integer >= 0, so that the draws can be reproduced")
    seed = rd.integer(draws["seed"], "draws.seed", 0) if random else 0
    for i, t in enumerate(random, start=1):
        where = f"random[{i}]"
        dist = t.get("distribution") if isinstance(t, dict) else None
        if dist not in _DISTRIBUTIONS:
            rd.table(t, where, ("key", "distribution", *{n for v in _DISTRIBUTIONS.values() for n in v}))
            raise rd.error(f"{where}.distribution", f"must be one of {', '.join(map(repr, _DISTRIBUTIONS))}, got {dist!r}")
        names = _DISTRIBUTIONS[dist]
        t = rd.table(t, where, ("key", "distribution", *names))
        key, parts = key_of(t, where)
        for n in names:
            if n not in t:
                raise rd.error(f"{where}.{n}", f"missing; distribution {dist!r} needs {' and '.join(names)}")
        a = rd.number(t[names[0]], f"{where}.{names[0]}", ">0" if dist == "lognormal" else "any")
        b = rd.number(t[names[1]], f"{where}.{names[1]}", "any" if dist == "uniform" else ">0")
        if dist == "uniform" and not b > a:
            raise rd.error(f"{where}.high", f"must be above low = {a!r}, got {b!r}")
        params.append(Parameter(key, parts, distribution=dist, params=(a, b)))
    if not params:
        raise rd.error("grid", "nothing is varied; give [[grid]] or [[random]] parameters")

    analyses = _analyses(rd, data.get("analyses", {}))
    keep = rd.table(data.get("keep", {}), "keep", ("mcap",))
    keep_mcap = keep.get("mcap", False)
    if not isinstance(keep_mcap, bool):
        raise rd.error("keep.mcap", f"must be true or false, got {keep_mcap!r}")
    run = rd.table(data.get("run", {}), "run", ("time_limit_s",))
    time_limit = rd.number(run["time_limit_s"], "run.time_limit_s", ">0") if "time_limit_s" in run else None
    report = rd.table(data.get("report", {}), "report", ("worst", "worst_is"))
    worst = report.get("worst")
    if worst is not None and not isinstance(worst, str):
        raise rd.error("report.worst", f"must be a column name of the results, got {worst!r}")
    worst_is = report.get("worst_is", "max")
    if worst_is not in ("max", "min"):
        raise rd.error("report.worst_is", f"must be 'max' or 'min', got {worst_is!r}")

    sweep = Sweep(
        path=file,
        title=data.get("title", Path(file).stem),
        base_path=str(base_path),
        base_text=base_text,
        base_data=base_data,
        parameters=tuple(params),
        samples=samples,
        seed=seed,
        analyses=analyses,
        keep_mcap=keep_mcap,
        time_limit_s=time_limit,
        worst=worst,
        worst_is=worst_is,
        text=text,
        _grid=tuple(tuple(v) for v in axes.values()),
    )
    _check_first_case(rd, sweep, seen)
    return sweep


def _check_first_case(rd: _Reader, sweep: Sweep, where: dict[str, str]) -> None:
    """A key the loader does not know is a mistake in the sweep file, not a failing case.

    Case 0 is loaded here; an "unknown key" error at a varied key is reported against the
    sweep file (other errors, such as a value out of range, belong to the cases that have
    them and are recorded in their rows).
    """
    case = sweep.case(0)
    try:
        sweep.load_case(case)
    except ScenarioError as exc:
        if exc.problem.startswith("unknown") and exc.key in sweep.keys:
            raise rd.error(f"{where[exc.key]}.key", f"{exc.key!r}: the scenario loader says: {exc.problem}") from None
    if "runup" in sweep.analyses and "simulation" not in sweep.base_data:
        raise rd.error("analyses.runup", f"needs a [simulation] table in the base scenario {sweep.base_path!r}")
