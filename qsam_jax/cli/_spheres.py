"""`qsam spheres build | info`: make a radiation-sphere database, and say what one holds."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np

from .. import aircraft, spheres, units
from ..spheres import PrecisionMismatchError
from .._validation import check_range
from . import _args


def add_parser(subparsers) -> None:
    """Register `qsam spheres build` and `qsam spheres info`."""
    parser = subparsers.add_parser(
        "spheres",
        help="build and inspect radiation-sphere databases (qsam spheres build / info)",
        description="Build a radiation-sphere database over a (mu, alpha_TPP[, C_T][, M_H]) grid, or describe one.",
    )
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")

    build = actions.add_parser(
        "build",
        help="compute the spheres of a (mu, alpha_TPP) grid with the BVI source model (resumable)",
        description=(
            "Compute one radiation sphere per (mu, alpha_TPP) grid point and write the database (netCDF). "
            "Spheres are saved in DB.parts as they complete; running the same command again after an "
            "interruption resumes; a second build of the same DB is refused while one runs. Values are a "
            "number, a comma list or a range A:B:N; write negative lists with '=', e.g. --alpha-deg=-2:6:9. "
            "--thrust-coefficient and --hover-tip-mach with two or more values are axes of the database. "
            "The spheres are computed in float32 unless --float64 is given; the database's arrays are float64."
        ),
    )
    build.add_argument(
        "aircraft", metavar="AIRCRAFT", help="AH-1, Bell206B, UH-60, or the path of an aircraft TOML file"
    )
    build.add_argument("--mu", type=_args.number_list, required=True, help="advance ratios, ascending")
    build.add_argument(
        "--alpha-deg", type=_args.number_list, required=True, help="tip-path-plane angles in degrees, ascending"
    )
    build.add_argument(
        "--thrust-coefficient",
        type=_args.number_list,
        metavar="C_T",
        help="thrust coefficient(s) C_T, ascending (default the aircraft's W / (rho A (Omega R)^2))",
    )
    build.add_argument(
        "--hover-tip-mach",
        type=_args.number_list,
        metavar="M_H",
        help="hover tip Mach number(s) M_H, ascending; sets the rotor speed (default the aircraft's Omega R / a0)",
    )
    build.add_argument(
        "--out", type=_args.output_file(".nc"), required=True, metavar="DB", help="database file to write (.nc)"
    )
    build.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    build.add_argument(
        "--scheduler", metavar="ADDRESS", help="address of a Dask distributed scheduler to build on instead"
    )
    build.add_argument(
        "--radius-r", type=float, default=25.0, help="sphere radius in rotor radii (default 25, as in chapter 5)"
    )
    build.add_argument("--chunk", type=int, help="grid points per task sent to a worker (default 1)")
    build.add_argument(
        "--float64",
        action="store_true",
        help="compute the spheres in float64 (default float32: within 0.0005 dB of float64 within 30 dB of "
        "the maximum, in about half the time); a build resumes only in the precision it started in",
    )
    build.add_argument("--no-progress", action="store_true", help="no progress bar")
    build.set_defaults(run=run_build)

    info = actions.add_parser(
        "info",
        help="what a database (or an unfinished build) holds",
        description="Describe a sphere database: aircraft, grid, sphere layout, model, schema version, "
        "checksum and completeness; for an unfinished build (DB or DB.parts), its progress.",
    )
    info.add_argument("db", type=pathlib.Path, metavar="DB", help="a database file, or an unfinished build")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(run=run_info)


def _ascending(option: str, values) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if np.any(np.diff(values) <= 0):
        raise ValueError(f"{option} must be strictly ascending, got {', '.join(f'{v:g}' for v in values)}")
    return values


def run_build(args: argparse.Namespace) -> int:
    """Check the options, then build (or resume) the database."""
    mu = check_range("--mu", _ascending("--mu", args.mu), 0.0, None)
    alpha_deg = check_range(
        "--alpha-deg",
        _ascending("--alpha-deg", args.alpha_deg),
        -90.0,
        90.0,
        lower_inclusive=False,
        upper_inclusive=False,
        units="deg",
    )
    workers = check_range("--workers", args.workers, 1, None)
    radius_r = check_range("--radius-r", args.radius_r, 0.0, None, lower_inclusive=False)
    if args.chunk is not None:
        check_range("--chunk", args.chunk, 1, None)
    rotor = {}
    if args.thrust_coefficient is not None:
        values = _ascending("--thrust-coefficient", args.thrust_coefficient)
        rotor["thrust_coefficient"] = check_range("--thrust-coefficient", values, 0.0, None, lower_inclusive=False)
    if args.hover_tip_mach is not None:
        values = _ascending("--hover-tip-mach", args.hover_tip_mach)
        rotor["hover_tip_mach"] = check_range(
            "--hover-tip-mach", values, 0.0, 1.0, lower_inclusive=False, upper_inclusive=False
        )
    ac = aircraft.load(args.aircraft)
    sphere_fn = spheres.default_sphere_fn()
    try:
        db = spheres.build(
            ac,
            mu=mu,
            alpha_tpp=units.deg_to_rad(alpha_deg),
            path=args.out,
            sphere_fn=sphere_fn,
            workers=workers,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            chunk=args.chunk,
            float64=args.float64,
            model={"radius_r": radius_r},
            **rotor,
        )
    except PrecisionMismatchError as error:  # name the option, not the library's keyword
        hint = "add --float64" if error.float64 else "leave out --float64"
        raise PrecisionMismatchError(error.what, error.float64, hint=f"{hint} to use it") from None
    except KeyboardInterrupt:  # Ctrl-C: say where the work is, not a traceback
        print(
            f"qsam spheres build: interrupted; the spheres saved so far are in {args.out}.parts, "
            "and the same command resumes from them",
            file=sys.stderr,
        )
        return 130  # the shell's status for SIGINT
    print(f"wrote {int(np.sum(db.complete))} spheres of {ac.name} to {args.out} (checksum {db.checksum[:16]}...)")
    return 0


def _number(value) -> float | None:
    """A float for JSON, None where unknown (NaN)."""
    value = float(value)
    return None if np.isnan(value) else value


def _values(values, convert=lambda x: x) -> list[float]:
    return convert(np.asarray(values, dtype=float)).tolist()


def _rotor(values) -> float | list[float] | None:
    """C_T or M_H for JSON: its grid axis as a list, else one number (None where unknown)."""
    return _values(values) if np.ndim(values) == 1 else _number(values)


def describe_database(db: spheres.SphereDatabase) -> dict:
    """What a database holds, as JSON-ready values (angles in degrees)."""
    radius_r = float(db.radius_ft) / json.loads(db.aircraft_json)["radius_ft"] if db.aircraft_name else None
    return {
        "kind": "sphere database",
        "aircraft": db.aircraft_name or None,
        "spheres_complete": int(np.sum(db.complete)),
        "spheres_total": int(np.size(db.complete)),
        "mu": _values(db.mu),
        "alpha_tpp_deg": _values(db.alpha_tpp, units.rad_to_deg),
        "psi_deg": _values(db.psi, units.rad_to_deg),
        "theta_deg": _values(db.theta, units.rad_to_deg),
        "band_hz": _values(db.band_hz),
        "radius_ft": float(db.radius_ft),
        "radius_r": radius_r,
        "axes": list(db.axes),
        "thrust_coefficient": _rotor(db.thrust_coefficient),
        "hover_tip_mach": _rotor(db.hover_tip_mach),
        "drag_coefficient": _number(db.drag_coefficient),
        "model": json.loads(db.model_json),
        "schema_version": db.schema_version,
        "checksum": db.checksum,
    }


def describe_build(status: spheres.BuildStatus) -> dict:
    """What an unfinished build makes and how far it is, as JSON-ready values (angles in degrees)."""
    return {
        "kind": f"unfinished build in {status.folder} (run the same 'qsam spheres build' command to resume)",
        "aircraft": status.aircraft_name or None,
        "spheres_complete": int(status.complete.sum()),
        "spheres_total": int(status.complete.size),
        "mu": _values(status.mu),
        "alpha_tpp_deg": _values(status.alpha_tpp, units.rad_to_deg),
        **{
            name: _values(values)
            for name in ("thrust_coefficient", "hover_tip_mach")
            if (values := getattr(status, name)) is not None
        },
        "model": json.loads(status.model_json),
        "schema_version": status.schema_version,
    }


def _text(value) -> str:
    """A value for the text report: a list as its span and count, a number to 6 digits."""
    if isinstance(value, list) and all(isinstance(item, str) for item in value):
        return ", ".join(value)
    if isinstance(value, list):
        return f"{value[0]:g} to {value[-1]:g} ({len(value)} values)"
    if isinstance(value, float):
        return f"{value:.6g}"
    return json.dumps(value, sort_keys=True) if isinstance(value, dict) else str(value)


def run_info(args: argparse.Namespace) -> int:
    """Describe the database file, or else the unfinished build, at `args.db`."""
    if args.db.is_file():
        description = describe_database(spheres.load(args.db))
    else:
        try:
            description = describe_build(spheres.build_status(args.db))
        except ValueError:
            raise FileNotFoundError(
                f"{str(args.db)!r} is neither a sphere database file nor an unfinished build"
            ) from None
    if args.json:
        print(json.dumps(description, indent=2))
    else:
        width = max(map(len, description))
        for key, value in description.items():
            print(f"{key:<{width}}  {_text(value)}")
    return 0
