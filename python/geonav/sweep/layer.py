"""A config layer as TOML text from dotted keys (``{"td3.tau": 0.01}``): what ``best.toml``
is, and what ``geonav train --config`` reads.

Written by hand because the standard library reads TOML (``tomllib``) but does not write it,
and a layer of scalar and list values needs no more than tables of ``key = value`` lines.
"""

from __future__ import annotations

import json
import math


def flatten(table, prefix=""):
    """``{"td3": {"tau": 0.01}}`` (or already dotted keys) as ``{"td3.tau": 0.01}``."""
    out = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def toml_value(v):
    """A TOML literal of a bool, number, string or list of them."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{v} has no TOML literal here")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise ValueError(f"{v!r} ({type(v).__name__}) is not a config value")


def layer_toml(values, header=""):
    """TOML text of dotted ``values``, one table per section (``td3.tau`` under ``[td3]``)."""
    sections = {}
    for key, v in sorted(flatten(values).items()):
        section, _, name = key.rpartition(".")
        sections.setdefault(section, []).append(f"{name} = {toml_value(v)}")
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    for section, rows in sections.items():
        if lines:
            lines.append("")
        if section:
            lines.append(f"[{section}]")
        lines.extend(rows)
    return "\n".join(lines) + "\n"


def parse_set(items):
    """``KEY=VALUE`` strings, as ``--set`` takes them (VALUE a TOML literal, else a bare
    string), as a dict of dotted keys."""
    from geonav.sweep.space import SpaceError, tomllib

    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise SpaceError(f"--set {item!r}: expected KEY=VALUE, e.g. td3.tau=0.01")
        try:
            out[key.strip()] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = value
    return out
