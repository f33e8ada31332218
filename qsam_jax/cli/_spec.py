"""Trajectory specifications in TOML for `qsam trajectory --toml` (the layout is `EXAMPLE`, the keys `KEYS`).

The optional top-level keys are `TOP_LEVEL` (passed to `trajectory.build`); a segment takes the
arguments of `trajectory.Segment`, read from its signature so that the two cannot drift apart.
Every problem is reported as a `SpecError` naming the file and the key (`segment[1].gamma_deg`,
0-based as `build`'s own messages count segments).
"""

from __future__ import annotations

import inspect
import pathlib
import textwrap
import tomllib
from typing import Any

from .. import aircraft, trajectory

# Optional top-level keys and the kind of value each takes; all are `trajectory.build` arguments.
TOP_LEVEL = {
    "end_x_ft": float,
    "end_z_ft": float,
    "end_airspeed_kt": float,
    "wind_kt": float,
    "strategy": str,
    "landing_x_ft": float,
    "entry_altitude_ft": float,
    "start_x_ft": float,
}
_SEGMENT_PARAMETERS = inspect.signature(trajectory.Segment).parameters
SEGMENT_REQUIRED = tuple(name for name, p in _SEGMENT_PARAMETERS.items() if p.default is inspect.Parameter.empty)
SEGMENT_KEYS = tuple(_SEGMENT_PARAMETERS)


EXAMPLE = """\
aircraft = "AH-1"            # a built-in name, or an aircraft TOML file next to the spec
end_airspeed_kt = 73.0
wind_kt = 0.0                # > 0: headwind
strategy = "airspeed"        # or "groundspeed"

[[segment]]                  # one table per segment, in flight order
gamma_deg = 0.0

[[segment]]
gamma_deg = -6.0
"""
KEYS = "\n".join(
    textwrap.wrap(f"Optional top-level keys: {', '.join(TOP_LEVEL)}.", 79)
    + textwrap.wrap(f"Segment keys: {', '.join(SEGMENT_KEYS)} ({', '.join(SEGMENT_REQUIRED)} required).", 79)
)


class SpecError(ValueError):
    """A trajectory specification that cannot be used; the message names the file and the key."""


def _value(value: Any, kind: type, where: str):
    """`value` if it is of `kind` (a number for float: TOML integers count, booleans do not)."""
    if kind is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if kind is str and isinstance(value, str):
        return value
    expected = "a number" if kind is float else "a string"
    raise SpecError(f"{where} must be {expected}, got {value!r}")


def _check_keys(table: dict, allowed, where: str) -> None:
    unknown = [key for key in table if key not in allowed]
    if unknown:
        raise SpecError(f"{where} has unknown key(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(allowed)}")


def _segment(table: Any, index: int) -> trajectory.Segment:
    where = f"segment[{index}]"
    if not isinstance(table, dict):
        raise SpecError(f"{where} must be a [[segment]] table, got {table!r}")
    _check_keys(table, SEGMENT_KEYS, where)
    missing = [key for key in SEGMENT_REQUIRED if key not in table]
    if missing:
        raise SpecError(f"{where} is missing {', '.join(map(repr, missing))}")
    return trajectory.Segment(**{key: _value(value, float, f"{where}.{key}") for key, value in table.items()})


def _aircraft(value: Any, spec_dir: pathlib.Path) -> aircraft.Rotorcraft:
    """A built-in name, or an aircraft file looked up next to the spec first."""
    name = _value(value, str, "aircraft")
    beside_spec = spec_dir / name
    return aircraft.load(beside_spec if beside_spec.is_file() else name)


def _parse(
    document: dict, spec_dir: pathlib.Path, other_tables: tuple[str, ...] = ()
) -> tuple[aircraft.Rotorcraft, list, dict]:
    """(aircraft, segments, build options) of a trajectory spec; `other_tables` are the tables a
    command reads itself (taken out of `document` before), named among the allowed keys."""
    _check_keys(document, ("aircraft", "segment", *TOP_LEVEL, *other_tables), "the file")
    if "aircraft" not in document:
        raise SpecError("the file is missing 'aircraft' (a built-in name such as \"AH-1\", or an aircraft TOML file)")
    tables = document.get("segment")
    if not isinstance(tables, list) or not tables:
        raise SpecError("the file needs at least one [[segment]] table")
    segments = [_segment(table, i) for i, table in enumerate(tables)]
    options = {key: _value(document[key], kind, key) for key, kind in TOP_LEVEL.items() if key in document}
    return _aircraft(document["aircraft"], spec_dir), segments, options


def build_from_spec(path: pathlib.Path) -> trajectory.Trajectory:
    """Read, check and build the trajectory that the TOML file at `path` describes."""
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise SpecError(f"{path}: not a valid TOML file: {error}") from error
    try:
        ac, segments, options = _parse(document, path.parent)
        return trajectory.build(ac, segments, **options)
    except ValueError as error:  # ours or the library's: either way, say which file
        raise SpecError(f"{path}: {error}") from error
