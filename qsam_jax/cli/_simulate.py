"""`qsam simulate`: the lower-order flight models (section 3.3) and the Appendix-A trim, as files.

- `qsam simulate trim AIRCRAFT --airspeed-kt A:B:N --gamma-deg A:B:N --out DIR` writes
  `trim.nc` (every `TrimState` field over airspeed x flight path angle) and `trim.png` (Fig. A.1).
- `qsam simulate maneuver NAME|FILE.toml [--order 1|2|3|4] [--inverse|--forward [--controls KIND]] --out DIR`
  writes `inverse.nc` and `inverse.png` (the seed's panels, trim dashed); with `--forward` also
  `forward.nc` and `forward.png`, the time integration under the controls the inverse
  simulation found (a round trip; `--controls` picks which: effective alpha_TPP and T, path
  alpha_TPP and gamma, or the pilot's pitch controls, collective and cyclic, for order 4); then
  `summary.json`, last, with the quasi-static verdict (`performance.quasi_static_report`). Its
  presence marks a complete run.
"""

from __future__ import annotations

import argparse
import dataclasses
import pathlib
import textwrap
import tomllib

import numpy as np
import xarray as xr

from .. import aircraft, performance, plot, trajectory, units
from . import _args, _files

DEFAULT_AIRCRAFT = "Bell206B"  # the aircraft with built-in trim parameters (Appendix A)
OUT_HELP = "output directory (created if missing)"

# TOML key -> (Maneuver argument, conversion from the user's units, kind of value).
MANEUVER_KEYS = {
    "v0_kt": ("v0", units.kt_to_ft_s, float),
    "accel_max_g": ("accel_max", units.g_to_ft_s2, float),
    "c_per_s": ("c", float, float),
    "t0_s": ("t0", float, float),
    "gamma0_deg": ("gamma0", units.deg_to_rad, float),
    "delta_gamma_deg": ("delta_gamma", units.deg_to_rad, float),
    "c_gamma_per_s": ("c_gamma", float, float),
    "simplified": ("simplified", bool, bool),
    "path_angle": ("path_angle", str, str),
    "t_start_s": ("t_start", float, float),
    "t_end_s": ("t_end", float, float),
}
EXAMPLE = """\
preset = "slow-deceleration"   # optional: start from a preset (qsam_jax.trajectory.PRESETS)
name = "steeper-deceleration"  # optional: default the file's name
gamma0_deg = -7.0              # then any of the keys below, in knots, g, degrees, seconds
accel_max_g = -0.06            # signed: negative decelerates
"""


def add_parser(subparsers) -> None:
    """Register `qsam simulate` with its `trim` and `maneuver` commands."""
    parser = subparsers.add_parser(
        "simulate",
        help="flight-model maneuvers: trim sweep, inverse simulation, time integration",
        description=__doc__.split("\n\n")[0],
    )
    commands = parser.add_subparsers(dest="simulation", required=True, metavar="SIMULATION")

    sweep = commands.add_parser(
        "trim",
        help="Appendix-A trim over a grid of airspeeds and flight path angles (Fig. A.1)",
        description="Trim the aircraft at every (airspeed, flight path angle) of the grid; write trim.nc, trim.png.",
    )
    sweep.add_argument("aircraft", metavar="AIRCRAFT", help="an aircraft with trim parameters (built in: Bell206B)")
    grid = "A:B:N, a comma list or one value (default {})"
    sweep.add_argument("--airspeed-kt", type=_args.number_list, default="40:100:13", help=grid.format("40:100:13"))
    sweep.add_argument("--gamma-deg", type=_args.number_list, default="0,-6,-12", help=grid.format("0,-6,-12"))
    sweep.add_argument("--out", type=_args.output_folder, required=True, metavar="DIR", help=OUT_HELP)
    sweep.set_defaults(run=run_trim)

    man = commands.add_parser(
        "maneuver",
        help="a named or TOML-described maneuver through a flight model (section 3.3, 4.3)",
        description=(
            "Inverse simulation of a maneuver V(t), gamma(t) with the first- to fourth-order model;\n"
            "--forward also integrates the model under the controls it found (--controls).\n"
            f"Named maneuvers: {', '.join(trajectory.PRESETS)}."
        ),
        epilog=(
            f"A maneuver TOML file looks like this:\n\n{EXAMPLE}\n"
            + "\n".join(textwrap.wrap(f"Keys: preset, name, {', '.join(MANEUVER_KEYS)}.", 79))
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    man.add_argument("maneuver", metavar="NAME|FILE.toml", help="a named maneuver or a maneuver TOML file")
    man.add_argument(
        "--aircraft", default=DEFAULT_AIRCRAFT, help=f"an aircraft with trim parameters (default {DEFAULT_AIRCRAFT})"
    )
    orders = sorted(performance.LONGITUDINAL_MODELS)
    man.add_argument("--order", type=int, choices=orders, default=2, help="model order (default 2)")
    mode = man.add_mutually_exclusive_group()
    mode.add_argument("--inverse", dest="forward", action="store_false", help="inverse simulation only (default)")
    mode.add_argument("--forward", dest="forward", action="store_true", help="then integrate under the controls found")
    man.set_defaults(forward=False)
    man.add_argument(
        "--controls",
        choices=tuple(performance.CONTROL_KINDS),
        help=(
            "the controls --forward integrates under: effective (alpha_TPP, T), path (alpha_TPP, gamma) "
            "or pitch (collective, cyclic; order 4); default the model's own (order 3: path, else effective)"
        ),
    )
    man.add_argument("--dt", type=float, help="time step in seconds (default half a rotor revolution)")
    man.add_argument("--points", type=int, help="number of times across the maneuver instead of --dt")
    man.add_argument(
        "--allow-beyond-quasi-static", action="store_true", help="simulate past |dV/dt| <= 0.1 g, |d2V/dt2| <= 0.01 g/s"
    )
    man.add_argument("--out", type=_args.output_folder, required=True, metavar="DIR", help=OUT_HELP)
    man.set_defaults(run=run_maneuver)


# --- trim sweep -----------------------------------------------------------------------------------

# TrimState field -> (units, long name) in trim.nc; the grid's own V and gamma are the coordinates.
TRIM_FIELDS = {
    "mu": ("1", "advance ratio"),
    "alpha_tpp": ("rad", "tip-path-plane angle of attack"),
    "thrust_over_weight": ("1", "thrust over weight"),
    "thrust_coefficient": ("1", "thrust coefficient C_T"),
    "collective": ("rad", "collective pitch theta_0.75"),
    "cyclic_1s": ("rad", "longitudinal cyclic theta_1s"),
    "cyclic_1c": ("rad", "lateral cyclic theta_1c"),
    "pitch_attitude": ("rad", "pitch attitude theta"),
    "beta_1c": ("rad", "longitudinal flapping beta_1c, positive forward"),
    "beta_0": ("rad", "coning beta_0"),
    "inflow_ratio": ("1", "inflow ratio lambda / (Omega R), positive up"),
    "induced_velocity_ft_s": ("ft/s", "mean induced velocity v_I"),
    "h_force_lb": ("lb", "H-force in the tip-path plane"),
    "drag_lb": ("lb", "effective drag D_EFF"),
    "alpha_fuselage": ("rad", "fuselage angle of attack"),
    "residual_norm": ("1", "largest scaled residual"),
}


def trim_dataset(state: performance.TrimState, airspeed_kt, gamma_deg, ac: aircraft.Rotorcraft) -> xr.Dataset:
    """A trim sweep as a Dataset over (airspeed_kt, gamma_deg)."""
    dims = ("airspeed_kt", "gamma_deg")
    variables = {
        name: (dims, np.asarray(getattr(state, name)), {"units": unit, "long_name": long_name})
        for name, (unit, long_name) in TRIM_FIELDS.items()
    }
    coords = {
        "airspeed_kt": ("airspeed_kt", np.asarray(airspeed_kt), {"units": "kt"}),
        "gamma_deg": ("gamma_deg", np.asarray(gamma_deg), {"units": "deg"}),
    }
    return xr.Dataset(variables, coords=coords, attrs={"aircraft": ac.name, "model": "Appendix-A longitudinal trim"})


@_files.with_output_folder
def run_trim(args: argparse.Namespace) -> int:
    """Trim over the grid; write trim.nc and trim.png."""
    airspeed_kt = _args.check_airspeed_kt("--airspeed-kt", args.airspeed_kt)
    gamma_deg = _args.check_gamma_deg("--gamma-deg", args.gamma_deg)
    ac = aircraft.load(args.aircraft)
    state = performance.trim(ac, units.kt_to_ft_s(airspeed_kt)[:, None], units.deg_to_rad(gamma_deg)[None, :])
    _files.write_dataset(args.out / "trim.nc", trim_dataset(state, airspeed_kt, gamma_deg, ac))
    _files.write_figure(args.out / "trim.png", plot.trim_sweep(state))
    grid = f"{airspeed_kt.size} airspeeds x {gamma_deg.size} flight path angles"
    print(f"wrote {state.alpha_tpp.size} trim states ({grid}) to {args.out}")
    return 0


# --- maneuvers ------------------------------------------------------------------------------------


def maneuver_from_toml(path: pathlib.Path) -> trajectory.Maneuver:
    """The maneuver a TOML file describes (layout: `EXAMPLE`, keys: `MANEUVER_KEYS`)."""
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not a valid TOML file: {error}") from error
    unknown = sorted(set(document) - {"preset", "name", *MANEUVER_KEYS})
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {unknown!r}; allowed: preset, name, {', '.join(MANEUVER_KEYS)}")
    arguments = {}
    for key, (argument, convert, kind) in MANEUVER_KEYS.items():
        if key in document:
            value = document[key]
            numeric = kind is float and isinstance(value, int | float) and not isinstance(value, bool)
            if not (numeric or isinstance(value, kind)):
                raise ValueError(f"{path}: {key} must be a {kind.__name__}, got {value!r}")
            arguments[argument] = convert(value)
    try:
        if "preset" in document:
            man = trajectory.maneuver(document["preset"], **arguments)
        elif "v0" in arguments:
            man = trajectory.Maneuver(**arguments)
        else:
            raise ValueError("give v0_kt, or a preset to start from")
        # The name is only a label; the preset's window, already derived, is kept.
        return dataclasses.replace(man, name=str(document.get("name", path.stem)))
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from error


def _maneuver(text: str) -> trajectory.Maneuver:
    """A named maneuver, or the one a TOML file describes."""
    if not text.endswith(".toml"):
        return trajectory.maneuver(text)
    path = pathlib.Path(text)
    if not path.is_file():
        raise ValueError(f"maneuver file {text!r} does not exist")
    return maneuver_from_toml(path)


def _describe(ds: xr.Dataset, omega: float) -> dict:
    """Peaks a reader looks for first, in the seed's units."""
    deg = units.rad_to_deg
    summary = {
        "n_times": int(ds.sizes["time"]),
        "airspeed_kt_range": [
            float(units.ft_s_to_kt(ds.airspeed_ft_s.min())), float(units.ft_s_to_kt(ds.airspeed_ft_s.max()))
        ],
        "alpha_tpp_deg_range": [float(deg(ds.alpha_tpp.min())), float(deg(ds.alpha_tpp.max()))],
        "effective_inflow_angle_deg_range": [
            float(deg(ds.effective_inflow_angle.min())), float(deg(ds.effective_inflow_angle.max()))
        ],
        "peak_tpp_pitch_rate_ratio": float(np.abs(ds.tpp_pitch_rate).max()) / omega,
    }
    if "pitch_rate" in ds:
        summary["peak_pitch_rate_ratio"] = float(np.abs(ds.pitch_rate).max()) / omega
    return summary


@_files.with_output_folder
def run_maneuver(args: argparse.Namespace) -> int:
    """Inverse simulation (and with --forward the round trip); files, then summary.json."""
    if args.dt is not None and args.points is not None:
        raise ValueError("give --dt or --points, not both")
    if args.controls is not None:
        kinds = performance.LONGITUDINAL_MODELS[args.order].control_kinds
        if not args.forward:
            raise ValueError("--controls is for --forward")
        if args.controls not in kinds:
            raise ValueError(
                f"--controls {args.controls} is not one the order-{args.order} model takes: {', '.join(kinds)}"
            )
    man = _maneuver(args.maneuver)
    ac = aircraft.load(args.aircraft)
    grid = {"dt": args.dt, "n": args.points}
    inverse = performance.inverse_simulation(
        ac, man, args.order, allow_beyond_quasi_static=args.allow_beyond_quasi_static, **grid
    )
    omega = float(ac.rotor_speed_rad_s)
    summary = {"maneuver": man.name, "aircraft": ac.name, "order": args.order, "inverse": _describe(inverse, omega)}
    forward = None
    if args.forward:
        start = performance.trim(ac, float(inverse.airspeed_ft_s[0]), float(inverse.gamma[0]))
        forward = performance.time_integration(
            ac, inverse, args.order, initial_trim=start, control_kind=args.controls
        )
        summary["forward"] = {
            **_describe(forward, omega),
            "control_kind": forward.attrs["control_kind"],
            "max_airspeed_error_ft_s": float(np.abs(forward.airspeed_ft_s - inverse.airspeed_ft_s).max()),
            "max_gamma_error_deg": float(units.rad_to_deg(np.abs(forward.gamma - inverse.gamma).max())),
        }
    summary["quasi_static"] = performance.quasi_static_report(ac, man, **grid)

    _files.write_dataset(args.out / "inverse.nc", inverse)
    _files.write_figure(args.out / "inverse.png", plot.maneuver_simulation(inverse))
    if forward is not None:
        _files.write_dataset(args.out / "forward.nc", forward)
        pair = {"inverse simulation (prescribed V, gamma)": inverse, "time integration": forward}
        _files.write_figure(args.out / "forward.png", plot.maneuver_simulation(pair))
    _files.write_json(args.out / _files.SUMMARY, summary)
    verdict = "within" if summary["quasi_static"]["within"] else "beyond"
    run = f"{man.name!r} (order {args.order}, {inverse.sizes['time']} times)"
    print(f"wrote {run} to {args.out}; {verdict} the quasi-static limits")
    return 0
