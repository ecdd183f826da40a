"""Hypothesis strategies that damage a parsed scenario the way hand-written files go wrong.

A scenario document (the dict of ``tomllib.load``) is mutated 1 to 4 times; each mutation
picks a node of the document (any table, array or value) and one of:

- ``wrong type``: the node becomes a value of another TOML type (string, integer, float,
  boolean, date, array, inline table);
- ``missing key``: the node is deleted (a key of a table, an item of an array);
- ``optional key``: a table gets a key of the schema (right for the table or not) with an odd
  value, which reaches the optional keys no shipped scenario uses (Iyz, inner_radius, k_yz ...);
- ``unknown key``: a table gets a key that the schema does not have (typos of real keys, or
  any identifier);
- ``out of range``: a number becomes 0, negative, huge (1e308, 10**400, 2**63), tiny
  (1e-300, 5e-324), or off by many orders of magnitude (also legal extremes);
- ``non-finite``: nan, inf, -inf;
- ``node out of range``: a ``node`` or an output node becomes -3 .. 40, 0, 2**63 - 1;
- ``duplicated item``: an item of an array (an element, a disk, a bearing ...) is repeated;
- ``huge mesh``: an element's ``count`` or ``subdivisions`` becomes 10 .. 2**63 - 1 (a mesh of
  a few thousand elements is legal but takes minutes through ``rotorsim critical``, so the values
  stay either small or above the mesh limit of 20000 elements);
- ``bad choice``: a string becomes another string (an unknown material, a profile ...).

:func:`resolve` tells whether an error key such as ``elements[3].eccentricity[2]`` names a
place in the mutated document (indices are 1-based, as in rotorsim's messages).
"""

from __future__ import annotations

import copy
import datetime
import re
import tomllib
from pathlib import Path

from hypothesis import strategies as st

from rotorsim.scenario import SCHEMA

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
BASE_FILES = sorted(SCENARIOS.glob("*.toml"))
BASE_DOCS = {p.name: tomllib.loads(p.read_text()) for p in BASE_FILES}
KINDS = (
    "optional key",
    "wrong type",
    "missing key",
    "unknown key",
    "out of range",
    "non-finite",
    "node out of range",
    "duplicated item",
    "huge mesh",
    "bad choice",
)
SCHEMA_KEYS = sorted({k for spec in SCHEMA.values() for k in spec})

identifiers = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,11}", fullmatch=True)
texts = st.text(max_size=12)
huge_ints = st.sampled_from([2**31, 2**63 - 1, 2**63, 2**64 + 1, 10**30, -(2**63), 10**400])
odd_floats = st.sampled_from([0.0, -0.0, -1.0, 1e308, -1e308, 1.7e308, 1e-300, 5e-324, -5e-324, 1e-12, 1e12, 1e30, 1e-30])
non_finite = st.sampled_from([float("nan"), float("inf"), float("-inf")])
scalars = st.one_of(
    texts,
    st.integers(min_value=-1000, max_value=1000),
    huge_ints,
    st.floats(allow_nan=True, allow_infinity=True),
    odd_floats,
    st.booleans(),
    st.dates(min_value=datetime.date(1, 1, 1)),
    st.datetimes(timezones=st.none()),
)
values = st.recursive(
    scalars, lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(identifiers, inner, max_size=3)), max_leaves=6
)


_BY_TYPE = {
    str: texts,
    int: st.one_of(st.integers(min_value=-1000, max_value=1000), huge_ints),
    float: st.one_of(st.floats(allow_nan=True, allow_infinity=True), odd_floats),
    bool: st.booleans(),
    datetime.date: st.dates(min_value=datetime.date(1, 1, 1)),
    datetime.datetime: st.datetimes(timezones=st.none()),
    list: st.lists(values, max_size=4),
    dict: st.dictionaries(identifiers, values, max_size=3),
}


def values_unlike(old):
    """A value of another TOML type than ``old`` (an int for a float counts as another type)."""
    return st.one_of(*(strategy for kind, strategy in _BY_TYPE.items() if type(old) is not kind))


def paths(node, here=()):
    """Every path (a tuple of dict keys and 0-based list indices) below ``node``, ``node`` excluded."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, child in items:
        yield (*here, k)
        yield from paths(child, (*here, k))


def get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


def _typo(name: str, draw) -> str:
    if len(name) < 2:
        return name + "x"
    i = draw(st.integers(0, len(name) - 2))
    how = draw(st.sampled_from(["swap", "drop", "double", "case"]))
    if how == "swap":
        return name[:i] + name[i + 1] + name[i] + name[i + 2 :]
    if how == "drop":
        return name[:i] + name[i + 1 :]
    if how == "double":
        return name[:i] + name[i] + name[i:]
    return name.swapcase()


def _scaled(old, exponent: int):
    try:
        return float(old) * 10.0**exponent
    except OverflowError:  # an integer beyond the float range, from an earlier mutation
        return old


@st.composite
def mutation(draw, doc, under=()):
    """Apply one mutation to ``doc`` in place, at or below the path ``under``; returns (kind, path)."""
    all_paths = [p for p in paths(doc) if p[: len(under)] == under and len(p) > len(under)]
    kind = draw(st.sampled_from(KINDS))
    if kind == "optional key":
        tables = [under] + [p for p in all_paths if isinstance(get(doc, p), dict)]
        where = draw(st.sampled_from(tables))
        name = draw(st.sampled_from(SCHEMA_KEYS))
        get(doc, where)[name] = draw(st.one_of(odd_floats, huge_ints, non_finite, st.integers(-3, 30), values))
        return kind, (*where, name)
    if kind == "unknown key":
        tables = [under] + [p for p in all_paths if isinstance(get(doc, p), dict)]
        where = draw(st.sampled_from(tables))
        table = get(doc, where)
        name = draw(identifiers) if draw(st.booleans()) else _typo(draw(st.sampled_from(SCHEMA_KEYS)), draw)
        table[name] = draw(values)
        return kind, (*where, name)
    if not all_paths:
        return kind, ()
    if kind == "huge mesh":
        element_tables = [p for p in all_paths if len(p) == 2 and p[0] == "elements" and isinstance(get(doc, p), dict)]
        if element_tables:
            where = draw(st.sampled_from(element_tables))
            name = draw(st.sampled_from(["count", "subdivisions"]))
            get(doc, where)[name] = draw(st.sampled_from([10, 20, 20001, 50000, 10**6, 10**12, 2**63 - 1]))
            return kind, (*where, name)
        kind = "wrong type"
    if kind == "node out of range":
        node_paths = [p for p in all_paths if p[-1] == "node" or (len(p) == 3 and p[:2] == ("simulation", "outputs"))]
        if node_paths:
            where = draw(st.sampled_from(node_paths))
            get(doc, where[:-1])[where[-1]] = draw(st.one_of(st.integers(-3, 40), st.sampled_from([0, 2**63 - 1])))
            return kind, where
        kind = "wrong type"
    if kind == "duplicated item":
        arrays = [p for p in all_paths if isinstance(get(doc, p), list) and get(doc, p)]
        if arrays:
            where = draw(st.sampled_from(arrays))
            array = get(doc, where)
            item = copy.deepcopy(array[draw(st.integers(0, len(array) - 1))])
            array.insert(draw(st.integers(0, len(array))), item)
            return kind, where
        kind = "wrong type"
    if kind in ("out of range", "non-finite"):
        numbers = [p for p in all_paths if isinstance(get(doc, p), (int, float)) and not isinstance(get(doc, p), bool)]
        if numbers:
            where = draw(st.sampled_from(numbers))
            old = get(doc, where)
            if kind == "non-finite":
                new = draw(non_finite)
            else:
                new = draw(
                    st.one_of(
                        odd_floats,
                        huge_ints,
                        st.just(-old),
                        st.integers(-15, 15).map(lambda e: _scaled(old, e)),  # legal extremes too
                        st.just(0),
                    )
                )
            get(doc, where[:-1])[where[-1]] = new
            return kind, where
        kind = "wrong type"
    if kind == "bad choice":
        strings = [p for p in all_paths if isinstance(get(doc, p), str)]
        if strings:
            where = draw(st.sampled_from(strings))
            get(doc, where[:-1])[where[-1]] = draw(st.one_of(texts, st.sampled_from(["", "steel ", "Steel", "paper", "ramp"])))
            return kind, where
        kind = "wrong type"
    where = draw(st.sampled_from(all_paths))
    parent = get(doc, where[:-1])
    if kind == "missing key":
        del parent[where[-1]]
        return kind, where
    # wrong type: a value of another type than the one there
    old = parent[where[-1]]
    new = draw(values_unlike(old))
    parent[where[-1]] = new
    return "wrong type", where


@st.composite
def mutated_scenarios(draw, names=None, max_mutations=4, under=()):
    """(base file name, mutated document, [(kind, path), ...]); mutations at or below ``under``."""
    name = draw(st.sampled_from(sorted(names or BASE_DOCS)))
    doc = copy.deepcopy(BASE_DOCS[name])
    done = [draw(mutation(doc, under)) for _ in range(draw(st.integers(1, max_mutations)))]
    return name, doc, done


_TOKEN = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def resolve(doc, key: str) -> tuple[bool, bool]:
    """(the key names a node of doc, its parent exists) for an error key like ``a.b[3].c``."""
    tokens = []
    for part in key.split("."):
        for index, name in _TOKEN.findall(part):
            tokens.append(int(index) - 1 if index else name)
    node, parent_ok = doc, True
    for i, t in enumerate(tokens):
        last = i == len(tokens) - 1
        if isinstance(t, int) and isinstance(node, list) and 0 <= t < len(node):
            node = node[t]
        elif isinstance(t, str) and isinstance(node, dict) and t in node:
            node = node[t]
        else:
            return False, last and parent_ok
    return True, True
