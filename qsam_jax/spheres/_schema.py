"""The layout of a sphere database and of its file: its arrays, grid axes, metadata and schema versions."""

from __future__ import annotations

# The newest file layout this version writes and reads. 1: spheres over a (mu, alpha_TPP) grid,
# C_T and M_H scalars (every file before the optional axes); 2: also a C_T and/or M_H axis. A
# database is written with the oldest version that describes it, so a (mu, alpha_TPP) one is the
# same file, checksum included, as before, and older readers refuse files with those axes.
SCHEMA_VERSION = 2

# The axes of the grid of spheres, in the order of spl_db's leading dimensions; the last two only
# when the database varies over them (each is then a 1-D coordinate of two or more values).
GRID_AXES = ("mu", "alpha_tpp", "thrust_coefficient", "hover_tip_mach")
OPTIONAL_AXES = GRID_AXES[2:]
SYMBOLS = {"mu": "mu", "alpha_tpp": "alpha_TPP", "thrust_coefficient": "C_T", "hover_tip_mach": "M_H"}

# Every array of a database, as it is named in the Module and in its file: (dimensions, units,
# long name), the dimensions of a database without C_T or M_H axes (`field_dims` adds them).
# Scalars with no dimensions are scalar coordinates of the file (CF), except k_d.
FIELDS: dict[str, tuple[tuple[str, ...], str, str]] = {
    "mu": (("mu",), "1", "advance ratio mu = V / (Omega R)"),
    "alpha_tpp": (("alpha_tpp",), "rad", "tip-path-plane angle alpha_TPP, positive nose up (eq 5.1)"),
    "psi": (("psi",), "rad", "sphere azimuth: 0 aft, positive in the rotor's direction of rotation"),
    "theta": (("theta",), "rad", "sphere elevation above the tip-path plane (negative below)"),
    "band_hz": (("band_hz",), "Hz", "one-third-octave band centre frequency"),
    "spl_db": (
        ("mu", "alpha_tpp", "psi", "theta", "band_hz"),
        "dB",
        "one-third-octave band sound pressure level re 20 uPa on the radiation sphere",
    ),
    "complete": (("mu", "alpha_tpp"), "1", "the sphere at this (mu, alpha_tpp) is in the database"),
    "radius_ft": ((), "ft", "radius of the radiation sphere"),
    "drag_coefficient": ((), "1", "k_d = rho (Omega R)^2 f / (2 W): D / W = k_d mu^2 (eq 5.1)"),
    "thrust_coefficient": ((), "1", "thrust coefficient C_T = W / (rho A (Omega R)^2), held constant"),
    "hover_tip_mach": ((), "1", "hover tip Mach number M_H = Omega R / a0, held constant"),
}
DATA_VARIABLES = ("spl_db", "complete", "drag_coefficient")  # the others are (scalar) coordinates
METADATA = ("aircraft_name", "aircraft_json", "model_json", "schema_version")  # global attributes
AXIS_LONG_NAMES = {
    "thrust_coefficient": "thrust coefficient C_T = T / (rho A (Omega R)^2) of the spheres (a grid axis)",
    "hover_tip_mach": "hover tip Mach number M_H = Omega R / a0 of the spheres (a grid axis)",
}


def field_dims(name: str, optional_axes: tuple[str, ...]) -> tuple[str, ...]:
    """The dimensions of the array `name` of a database whose grid has the `optional_axes` too."""
    if name in OPTIONAL_AXES:
        return (name,) if name in optional_axes else ()
    dims = FIELDS[name][0]
    if name in ("spl_db", "complete"):
        return (*dims[:2], *optional_axes, *dims[2:])
    return dims


def schema_version_of(optional_axes: tuple[str, ...]) -> int:
    """The oldest file layout that describes a database with the `optional_axes` (see SCHEMA_VERSION)."""
    return 2 if optional_axes else 1
