"""Reading aircraft TOML files (built-in or the user's) into `Rotorcraft` parameter sets.

Everything in a file is checked before anything is built: its layout against `_schema`, the
type, unit and range of each value, then the rotor as a whole (a chord smaller than the
radius, a subsonic hover tip Mach number M_H = Omega R / a0, eq 2.22). Any problem raises an
`AircraftDataError` naming the file and the entry, e.g. ``rotor.radius``.
"""

from __future__ import annotations

import importlib.resources
import os
import pathlib
import re
import tomllib
from collections.abc import Iterable, Mapping
from importlib.resources.abc import Traversable
from typing import Any, NamedTuple

import jax.numpy as jnp

from .. import units
from .._validation import check_range
from . import _schema
from ._rotorcraft import Rotorcraft


class AircraftDataError(ValueError):
    """An aircraft name or data file that cannot be used; the message says which and why."""


class SourcedValue(NamedTuple):
    """A value in the seed's units, and where it comes from.

    `source` reads ``"<value> <unit>: <source>[; <note>]"``, with the value and unit as the
    file gives them.
    """

    value: float
    unit: str
    source: str


class _Document(NamedTuple):
    """A fully checked file."""

    name: str
    values: dict[str, SourcedValue]  # keyed by Rotorcraft field
    reported: dict[str, SourcedValue]  # keyed as in the file's [reported] section


# --- public entry points --------------------------------------------------------------------


def available() -> tuple[str, ...]:
    """Names of the built-in aircraft (the files in ``qsam_jax/data/aircraft``), sorted."""
    return tuple(sorted(_built_in_files()))


def load(aircraft: str | os.PathLike[str]) -> Rotorcraft:
    """A `Rotorcraft` from a built-in name or the path of a TOML file.

    **Arguments:**

    - `aircraft`: ``"AH-1"`` (Table 5.1), ``"Bell206B"`` (Table A.1) or ``"UH-60"``
      (Table 4.1) -- case, spaces and hyphens do not matter, so ``"bell 206b"`` and
      ``"UH60"`` work too -- or the path of a TOML file with the same layout (described in
      `qsam_jax.aircraft`).

    **Returns:** the parameter set in the seed's units (ft, s, lb, rad/s), its numbers as
    JAX scalars of the default float dtype, with `Rotorcraft.sources` recording where each
    value comes from.

    **Raises:** `AircraftDataError` (a `ValueError`) for an unknown name, or a file that is
    not TOML, lacks an entry, has an unknown key or unit, a value of the wrong type or out of
    range; `FileNotFoundError` for a path that does not exist.
    """
    document = _read(aircraft)
    values = document.values
    numbers = {
        field: jnp.asarray(entry.value, dtype=float)
        for field, entry in values.items()
        if field != "n_blades"
    }
    return Rotorcraft(
        name=document.name,
        n_blades=int(values["n_blades"].value),
        sources=tuple((field, entry.source) for field, entry in values.items()),
        **numbers,
    )


def reported(aircraft: str | os.PathLike[str]) -> dict[str, SourcedValue]:
    """The derived values a file's ``[reported]`` section states, in the seed's units.

    These are the source's own figures (e.g. M_HT = 0.664 and C_T = 0.0054 in Table 5.1),
    kept so that the data can be checked against them; `load` does not use them. Same
    arguments and errors as `load`.
    """
    return _read(aircraft).reported


# --- finding and reading a file -------------------------------------------------------------


def _normalise(name: str) -> str:
    """Case, spaces and punctuation dropped: "Bell 206B", "bell-206b" -> "bell206b"."""
    return re.sub(r"[^0-9a-z]", "", name.lower())


def _built_in_files() -> dict[str, Traversable]:
    """The packaged files, ``qsam_jax/data/aircraft/<name>.toml``, by name."""
    folder = importlib.resources.files("qsam_jax") / "data" / "aircraft"
    return {
        resource.name.removesuffix(".toml"): resource
        for resource in folder.iterdir()
        if resource.name.endswith(".toml")
    }


def _looks_like_path(text: str) -> bool:
    separators = {"/", os.sep, os.altsep} - {None}
    return text.lower().endswith(".toml") or any(s in text for s in separators)


def _locate(aircraft: str | os.PathLike[str]) -> tuple[Traversable, str]:
    """The file to read (a path or a packaged resource) and how messages name it."""
    if isinstance(aircraft, os.PathLike) or (
        isinstance(aircraft, str) and _looks_like_path(aircraft)
    ):
        path = pathlib.Path(aircraft)
        if not path.is_file():
            raise FileNotFoundError(f"aircraft file {str(path)!r} does not exist or is not a file")
        return path, str(path)
    if not isinstance(aircraft, str):
        raise TypeError(
            f"aircraft must be a name or a path, got {type(aircraft).__name__} {aircraft!r}"
        )
    for name, resource in _built_in_files().items():
        if _normalise(name) == _normalise(aircraft):
            return resource, f"built-in aircraft {name!r} ({resource.name})"
    if pathlib.Path(aircraft).is_file():  # a file name without the .toml suffix
        return pathlib.Path(aircraft), aircraft
    raise AircraftDataError(
        f"unknown aircraft {aircraft!r}; the built-in aircraft are "
        f"{', '.join(map(repr, available()))}, or give the path of a TOML file"
    )


def _read(aircraft: str | os.PathLike[str]) -> _Document:
    file, label = _locate(aircraft)
    try:
        document = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise AircraftDataError(f"{label}: not a valid TOML file: {error}") from error
    try:
        return _check_document(document)
    except ValueError as error:  # ours, or check_range's: either way, say which file
        raise AircraftDataError(f"{label}: {error}") from error


# --- checking a parsed file -----------------------------------------------------------------


def _check_keys(
    table: Mapping[str, Any], required: Iterable[str], allowed: Iterable[str], where: str
) -> None:
    """Refuse missing and unknown keys (so that a misspelt key is caught, not ignored)."""
    allowed = {*required, *allowed}
    missing = [key for key in required if key not in table]
    if missing:
        raise AircraftDataError(f"{where} is missing {', '.join(map(repr, missing))}")
    unknown = [key for key in table if key not in allowed]
    if unknown:
        raise AircraftDataError(
            f"{where} has unknown key(s) {', '.join(map(repr, unknown))}; "
            f"the allowed keys are {', '.join(map(repr, sorted(allowed)))}"
        )


def _table(value: Any, where: str, expected: str = "a table") -> Mapping[str, Any]:
    if not isinstance(value, dict):
        raise AircraftDataError(f"{where} must be {expected}, got {value!r}")
    return value


def _string(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise AircraftDataError(f"{where} must be a non-empty string, got {value!r}")
    return value


def _number(value: Any, quantity: _schema.Quantity, where: str) -> float:
    # bool is a subclass of int in Python, but `true` is never meant as a number here
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise AircraftDataError(f"{where} must be a number, got {type(value).__name__} {value!r}")
    if quantity.integer and not isinstance(value, int):
        raise AircraftDataError(f"{where} must be an integer, got {value!r}")
    return float(value)


def _to_base_unit(value: float, unit: Any, dimension: _schema.Dimension, where: str) -> float:
    if not isinstance(unit, str) or unit not in dimension.factors:
        raise AircraftDataError(
            f"{where} = {unit!r} is not an accepted unit; accepted: "
            f"{', '.join(map(repr, dimension.factors))}"
        )
    return value * dimension.factors[unit]


def _check_entry(raw: Any, quantity: _schema.Quantity, where: str) -> SourcedValue:
    """One ``{value, unit, source[, note]}`` entry, converted to the base unit and checked."""
    entry = _table(raw, where, "a table with 'value', 'unit' and 'source' keys")
    _check_keys(entry, _schema.ENTRY_REQUIRED, _schema.ENTRY_OPTIONAL, where)
    number = _number(entry["value"], quantity, f"{where}.value")
    value = _to_base_unit(number, entry["unit"], quantity.dimension, f"{where}.unit")
    base_unit = "" if quantity.dimension.base == "-" else quantity.dimension.base
    check_range(
        where,
        value,
        quantity.lower,
        quantity.upper,
        lower_inclusive=quantity.lower_inclusive,
        upper_inclusive=quantity.upper_inclusive,
        units=base_unit,
    )
    as_given = f"{entry['value']} {entry['unit']}".removesuffix(" -")
    source = f"{as_given}: {_string(entry['source'], f'{where}.source')}"
    if "note" in entry:
        source += f"; {_string(entry['note'], f'{where}.note')}"
    return SourcedValue(value, quantity.dimension.base, source)


def _check_section(
    raw: Any, quantities: Mapping[str, _schema.Quantity], section: str, *, required: bool
) -> dict[str, SourcedValue]:
    """The entries of ``[section]``, keyed as in the file; all of them if `required`."""
    table = _table(raw, f"[{section}]")
    _check_keys(table, quantities if required else (), quantities, f"[{section}]")
    return {
        key: _check_entry(value, quantities[key], f"{section}.{key}")
        for key, value in table.items()
    }


def _check_rotor(values: Mapping[str, SourcedValue]) -> None:
    """What no single entry shows: a blade narrower than it is long, and a subsonic tip."""
    radius, chord = values["radius_ft"].value, values["chord_ft"].value
    if chord >= radius:
        raise AircraftDataError(
            f"rotor.chord = {chord:g} ft is not smaller than rotor.radius = {radius:g} ft"
        )
    tip_mach = values["rotor_speed_rad_s"].value * radius / units.SPEED_OF_SOUND_FT_S
    check_range(
        f"hover tip Mach number rotor.speed * rotor.radius / {units.SPEED_OF_SOUND_FT_S:g} ft/s",
        tip_mach,
        0.0,
        1.0,
        lower_inclusive=False,
        upper_inclusive=False,
    )


def check_document(
    document: Mapping[str, Any],
    sections: Mapping[str, Mapping[str, _schema.Quantity]],
    *,
    required: Iterable[str] = (),
    optional: Iterable[str] = (),
) -> tuple[str, dict[str, SourcedValue]]:
    """A parsed TOML file of the aircraft files' layout: its `name` and checked quantities.

    The file holds a non-empty string `name`, the top-level keys `required` and may hold those
    of `optional` (not checked here), and one table per entry of `sections`, each holding every
    one of its `Quantity`s as a ``{value, unit, source[, note]}`` table; nothing else. Each value
    is converted to its base unit and range-checked. The trim-parameter files of
    `qsam_jax.performance` share this layout.

    **Returns:** (name, the values keyed by `Quantity.field`).

    **Raises:** `AircraftDataError` naming the key or entry (e.g. ``rotor.radius``) for a
    missing or unknown key, a wrong type or unit, or a value out of range.
    """
    _check_keys(document, ("name", *required, *sections), optional, "the file")
    name = _string(document["name"], "name")
    values = {}
    for section, quantities in sections.items():
        try:
            entries = _check_section(document[section], quantities, section, required=True)
        except AircraftDataError:
            raise
        except ValueError as error:  # check_range's, naming the entry
            raise AircraftDataError(str(error)) from error
        values |= {quantities[key].field: entry for key, entry in entries.items()}
    return name, values


def _check_document(document: Mapping[str, Any]) -> _Document:
    name, values = check_document(document, _schema.SECTIONS, optional=_schema.TOP_LEVEL_OPTIONAL)
    if "description" in document:
        _string(document["description"], "description")
    _check_rotor(values)
    stated = _check_section(
        document.get("reported", {}), _schema.REPORTED, "reported", required=False
    )
    return _Document(name, values, stated)
