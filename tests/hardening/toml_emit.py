"""A small TOML writer for the subset that scenario files use, so that the fuzz tests can
mutate a parsed scenario (a dict from ``tomllib``) and write it back.

Values: str, bool, int, float (also nan and ±inf), date/time/datetime, lists and dicts of
these, in any nesting and mix (TOML 1.0 arrays may be heterogeneous). A table's plain values
come first, then its sub-tables as ``[a.b]`` and its arrays of tables as ``[[a.b]]``, as
people write scenarios; anything else is written inline. ``tomllib.loads(dumps(d)) == d``
for every such ``d`` (with nan compared as nan); ``tests/test_hardening_scenarios.py``
checks it.
"""

from __future__ import annotations

import datetime
import math
import re

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def key(name: str) -> str:
    """A bare key if allowed, else a quoted one."""
    return name if _BARE.fullmatch(name) else string(name)


def string(text: str) -> str:
    """A TOML basic string: backslash, quote and control characters escaped."""
    out = ['"']
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def value(v) -> str:
    """Inline TOML for one value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # always has '.', 'e' or both: a TOML float
    if isinstance(v, str):
        return string(v)
    if isinstance(v, (datetime.datetime, datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"no TOML form for {type(v).__name__}")


def _is_table_array(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _table(d: dict, path: list[str], lines: list[str]) -> None:
    for k, v in d.items():
        if not isinstance(v, dict) and not _is_table_array(v):
            lines.append(f"{key(k)} = {value(v)}")
    for k, v in d.items():
        here = [*path, key(k)]
        if isinstance(v, dict):
            lines.append(f"\n[{'.'.join(here)}]")
            _table(v, here, lines)
        elif _is_table_array(v):
            for item in v:
                lines.append(f"\n[[{'.'.join(here)}]]")
                _table(item, here, lines)


def dumps(doc: dict) -> str:
    """The TOML text of ``doc``."""
    lines: list[str] = []
    _table(doc, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"
