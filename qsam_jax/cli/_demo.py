"""`qsam demo`: the Q-SAM chain end to end on the built-in AH-1.

Writes into the output directory:

- `states.nc`: the quasi-static states of the seed's checks (sections 5.2.1 and 5.2.2);
- `approach_constant_speed.nc`, `approach_decelerating.nc`: control points of the -6 deg
  approaches at 73 kt and decelerating from 93 to 53 kt at 0.05 g;
- `maneuver_slow_deceleration.nc`: the Fig. 4.25 maneuver flown quasi-statically;
- the figures as PNG (Fig. 5.7, 5.24, 5.30, the approaches, the maneuver);
- for each approach, mapped with the cached small AH-1 sphere database (built on first use,
  a few minutes on two cores) on the seed's observer plane (Fig. 5.8), A-weighted with
  absorption at 15 C and 40 %: `<approach>_sel_map.nc` / `.png` (SEL over the plane, SEL_av,
  contours with the ground track) and `<approach>_histories.nc` / `.png` (SLA time histories
  at the seed's observers A, B, C);
- `summary.json`, last: the stages run, the seed checks, the trajectories' sizes and
  durations, SEL_av and the observers' SEL of each approach. Its presence marks a complete run.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from .. import __version__, aircraft, ground, performance, plot, spheres, trajectory, units
from . import _args, _files, _map, _state, _trajectory

DEMO_AIRCRAFT = "AH-1"

# The seed's checks: (label, airspeed kt, gamma deg, deceleration g, what the seed says).
SEED_STATES = (
    ("73 kt level", 73.0, 0.0, 0.0, "alpha_TPP = -1.37 deg (section 5.2.1)"),
    ("73 kt, -2 deg", 73.0, -2.0, 0.0, "alpha_TPP = +0.63 deg (section 5.2.1)"),
    ("73 kt, -4 deg", 73.0, -4.0, 0.0, "alpha_TPP = +2.63 deg (section 5.2.1)"),
    ("73 kt, -6 deg", 73.0, -6.0, 0.0, "effective inflow angle positive, wake above the rotor (section 5.2.1)"),
    (
        "73 kt, -6 deg, 0.05 g deceleration",
        73.0,
        -6.0,
        0.05,
        "alpha_TPP about 2.9 deg above the steady -6 deg state, gamma_EFF about -9 deg (section 5.2.2)",
    ),
)

# name: (description, `trajectory.approach` arguments)
APPROACHES = {
    "constant_speed": ("-6 deg approach at a constant 73 kt (section 5.2.1)", {"gamma_deg": -6.0, "airspeed_kt": 73.0}),
    "decelerating": (
        "-6 deg approach decelerating at 0.05 g from 93 to 53 kt (section 5.2.2)",
        {"gamma_deg": -6.0, "airspeed_kt": 93.0, "decel_g": 0.05, "final_airspeed_kt": 53.0},
    ),
}
MANEUVER = "slow-deceleration"  # Fig. 4.25
MANEUVER_FILES = f"maneuver_{MANEUVER.replace('-', '_')}"  # .nc and .png

# The mapping of section 5.2: the seed's plane and observers, A-weighting, absorption at the
# seed's nominal 40 % humidity and the standard 15 C.
MAP_OPTIONS = {
    "weighting": "A",
    "exposure": "arrival-spread",
    "absorption": True,
    "temperature_c": 15.0,
    "relative_humidity": 40.0,
    "pressure_kpa": units.STANDARD_PRESSURE_KPA,
}
N_TIME = 512


def add_parser(subparsers) -> None:
    """Register `qsam demo`."""
    parser = subparsers.add_parser(
        "demo",
        help="run the Q-SAM chain end to end on the built-in AH-1 (states, approaches, ground noise)",
        description=__doc__.split("\n\n")[0] + " Files are written atomically; summary.json comes last.",
    )
    parser.add_argument(
        "--out", type=_args.output_folder, required=True, metavar="DIR", help="output directory (created if missing)"
    )
    parser.set_defaults(run=run)


def _states(ac: aircraft.Rotorcraft, out: pathlib.Path) -> list[dict]:
    """The seed's check states, written to `states.nc`; returns them as summary records."""
    labels, airspeed_kt, gamma_deg, decel_g, seed = zip(*SEED_STATES, strict=True)
    state = performance.quasi_static(
        ac,
        units.kt_to_ft_s(np.array(airspeed_kt)),
        units.deg_to_rad(np.array(gamma_deg)),
        accel_ft_s2=-units.g_to_ft_s2(np.array(decel_g)),
    )
    dataset = _state.state_dataset(state, ac).assign_coords(condition=list(labels))
    _files.write_dataset(out / "states.nc", dataset)
    return [
        {"label": label, **record, "seed": says}
        for label, record, says in zip(labels, _state.records(dataset), seed, strict=True)
    ]


def _approaches(ac: aircraft.Rotorcraft, out: pathlib.Path) -> tuple[dict, dict]:
    """Both approaches, written as netCDF; returns (trajectories, summary entries) by name."""
    trajectories, summaries = {}, {}
    for name, (description, arguments) in APPROACHES.items():
        traj = trajectory.approach(ac, **arguments)
        path = out / f"approach_{name}.nc"
        trajectory.write_control_points(traj, path)
        trajectories[description] = traj
        summaries[name] = {"description": description, "file": path.name, **_trajectory.describe(traj)}
    return trajectories, summaries


def _maneuver(ac: aircraft.Rotorcraft, out: pathlib.Path):
    """The Fig. 4.25 maneuver flown quasi-statically, written as netCDF; returns its history."""
    history = trajectory.maneuver_trajectory(ac, trajectory.maneuver(MANEUVER))
    _files.write_dataset(out / f"{MANEUVER_FILES}.nc", history.to_dataset())
    return history


def _figures(ac: aircraft.Rotorcraft, approaches: dict, history, out: pathlib.Path) -> list[str]:
    """Every figure of `qsam_jax.plot` for this run, as PNG; returns the file names."""
    figures = {
        "fig5_7_effective_inflow_angle.png": lambda: plot.effective_inflow_angle_map(ac),
        "fig5_24_wind_strategy1.png": lambda: plot.wind_strategy1_parameters(ac),
        "fig5_30_wind_strategy2.png": lambda: plot.wind_strategy2_parameters(ac),
        "approach_profiles.png": lambda: plot.trajectory_profile(approaches),
        f"{MANEUVER_FILES}.png": lambda: plot.maneuver_history(history, ac),
    }
    for name, make in figures.items():
        _files.write_figure(out / name, make())
    return list(figures)


@_files.with_output_folder
def run(args: argparse.Namespace) -> int:
    """Run the available stages, report each, and write `summary.json` last."""
    out = args.out

    ac = aircraft.load(DEMO_AIRCRAFT)
    print(f"ran      aircraft: built-in {ac!r}")
    states = _states(ac, out)
    print(f"ran      quasi-static states: {len(states)} seed checks -> states.nc")
    for record in states:
        print(
            f"           {record['label']:<36} alpha_TPP = {record['alpha_tpp_deg']:+6.2f} deg   seed: {record['seed']}"
        )
    approaches, approach_summaries = _approaches(ac, out)
    for name, entry in approach_summaries.items():
        points, seconds = entry["n_control_points"], entry["duration_s"]
        print(f"ran      trajectory {name}: {points} control points, {seconds:.1f} s -> {entry['file']}")
    history = _maneuver(ac, out)
    print(f"ran      maneuver {MANEUVER!r} (Fig. 4.25): {history.time_s.shape[0]} control points")
    figures = _figures(ac, approaches, history, out)
    print(f"ran      figures: {', '.join(figures)}")
    ground_noise = _ground_noise(approaches, out)

    summary = {
        "qsam_jax_version": __version__,
        "aircraft": ac.name,
        "stages": {
            "run": [
                "aircraft", "quasi-static-states", "approach-trajectories", "maneuver", "figures",
                "sphere-database", "ground-noise-mapping",
            ],
        },
        "states": states,
        "trajectories": approach_summaries,
        "maneuver": {"name": MANEUVER, "n_control_points": int(history.time_s.shape[0])},
        "figures": figures,
        **ground_noise,
    }
    _files.write_json(out / _files.SUMMARY, summary)
    print(f"wrote    {out / 'summary.json'}")
    return 0


def _ground_noise(approaches: dict, out: pathlib.Path) -> dict:
    """Both approaches mapped with the small AH-1 database: files, and their summary entries."""
    db = _map.small_database()
    plane, listed = ground.ObserverPlane(), ground.observers(ground.SEED_OBSERVERS)
    by_name = dict(zip(APPROACHES, approaches.items(), strict=True))
    entries = {
        name: _map.write_ground_noise(
            out, f"{name}_", db, traj, plane, listed, MAP_OPTIONS, n_time=N_TIME, title=description
        )
        for name, (description, traj) in by_name.items()
    }
    return {
        "sphere_database": {"file": str(spheres.small_database_path()), "checksum": db.checksum, "n_spheres": int(db.complete.sum())},
        "ground_noise": {
            "options": MAP_OPTIONS,
            "plane": {name: getattr(plane, name) for name in _map.PLANE},
            "approaches": entries,
        },
    }
