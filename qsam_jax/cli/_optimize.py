"""`qsam optimize`: low-noise approach design with gradients (Appendix D, and the full Q-SAM chain).

The spec (`EXAMPLE`) names the objective (`semi-empirical`: the curve fit of eq D.3-D.4;
`table`: the ground-average table of eq D.2 interpolated; `full-chain`: SEL_av of eq 5.6 from
the mapping itself), the fixed initial and final approach fixes, the number of segments, the
starts (interior waypoints; default the straight line), bounds, constraints, the wind (full
chain), the observer plane and the solver's step counts. Every value is checked, and the output
folder too, before anything is computed (exit 2 with a one-line reason).

Writes into the output directory, each file atomically, `summary.json` last:

- `optimum.toml`: the best converged start as a `qsam map`-ready spec (segments with gamma,
  horizontal length, deceleration and flat plate area; the wind, the plane, the noise options);
- `optimum.nc`: every start's optimum (waypoints, per-segment gamma and dV/dt, F, converged);
- `history.nc`: the optimiser's history per start (`OptimizationResult.history`);
- `optimum.png` (z(x), V(x) and F per start, Fig. D.4) and `convergence.png`;
- `summary.json`: inputs, per start F before and after, converged, messages, files.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time
import tomllib
from typing import Any

import numpy as np
import xarray as xr

from .. import __version__, ground, trajectory, units
from . import _args, _files, _map, _spec

OBJECTIVES = ("semi-empirical", "table", "full-chain")
EXAMPLE = """\
aircraft = "AH-1"              # a built-in name, or an aircraft TOML file next to the spec
objective = "full-chain"       # "semi-empirical" (eq D.3-D.4), "table" (eq D.2) or "full-chain" (eq 5.6)
segments = 4                   # number of segments (straight-line starts use it)
wind_kt = 0.0                  # full-chain only: > 0 headwind
strategy = "airspeed"          # full-chain only: or "groundspeed"

[initial]                      # the initial approach fix (held fixed)
x_ft = 13000.0
z_ft = 1000.0
airspeed_kt = 93.0

[final]                        # the final approach fix (held fixed)
x_ft = -500.0
z_ft = 52.55
airspeed_kt = 53.0

[[start]]                      # optional, repeatable: a start's interior waypoints (segments - 1 each);
x_ft = [8514.0, 5138.0, 0.0]   # without any, the straight line between the fixes
z_ft = [1000.0, 645.2, 105.1]
airspeed_kt = [93.0, 93.0, 53.0]
# flat_plate_area_ft2 = [14.0, 14.0, 14.0, 14.0]   # per segment: the X-force area is then designed too

[bounds]                       # optional (Appendix D's)
z_ft = [50.0, 2000.0]
airspeed_kt = [40.0, 100.0]
# flat_plate_area_ft2 = [14.0, 28.0]

[constraints]                  # optional (Appendix D's)
max_gamma_deg = 9.0
max_accel_g = 0.05             # at most 0.1 g, the quasi-static bound
fixed_speed = false
allow_climb = true

[solver]                       # optional
max_steps = 10                 # inner BFGS steps per augmented-Lagrangian update
max_outer_steps = 5
initial_penalty = 10.0         # the augmented Lagrangian's first penalty (dB per scaled violation^2)

[plane]                        # optional: the observer plane (full chain; the seed's Fig. 5.8 plane)
x_min_ft = 0.0
x_max_ft = 8000.0
y_min_ft = -2000.0
y_max_ft = 2000.0
spacing_ft = 55.0

# [table]                      # objective "semi-empirical" or "table" only: the ground-average table
# heights_ft = [100.0, 250.0, 500.0, 1000.0, 1500.0, 2000.0]
# mu = [0.12, 0.14, 0.165, 0.19, 0.21]    # default: the database's grid
# alpha_tpp_deg = [-2.0, 0.0, 2.0, 4.0]   # default: the database's grid
# spacing_ft = 200.0                      # its plane's spacing (default 55 ft; 8000 x 4000 ft, centred)

[noise]                        # optional (these are the defaults)
weighting = "A"
exposure = "arrival-spread"
absorption = true
"""
TOP = {"aircraft": str, "objective": str, "segments": int, "wind_kt": float, "strategy": str}
FIX = {"x_ft": (float, None), "z_ft": (float, None), "airspeed_kt": (float, None)}
START_KEYS = ("x_ft", "z_ft", "airspeed_kt", "flat_plate_area_ft2")
BOUNDS_KEYS = ("z_ft", "airspeed_kt", "flat_plate_area_ft2")
CONSTRAINTS = {"max_gamma_deg": (float, 9.0), "max_accel_g": (float, 0.05), "fixed_speed": (bool, False),
               "allow_climb": (bool, True)}
SOLVER = {"max_steps": (int, 10), "max_outer_steps": (int, 5), "initial_penalty": (float, 10.0)}
PLANE = {name: spec for name, spec in _map.PLANE.items() if name != "z_ft"}
TABLE_KEYS = ("heights_ft", "mu", "alpha_tpp_deg", "spacing_ft")
NOISE = {"weighting": (str, "A"), "exposure": (str, "arrival-spread"), "absorption": (bool, True)}
TABLES = ("initial", "final", "start", "bounds", "constraints", "solver", "plane", "table", "noise")


def add_parser(subparsers) -> None:
    """Register `qsam optimize`."""
    parser = subparsers.add_parser(
        "optimize",
        help="Appendix-D low-noise approach design (semi-empirical, table or full-chain objective)",
        description=(
            "Find the waypoints {x, z, V} (and per-segment flat plate areas) between two fixed approach fixes\n"
            "that minimise an SEL_av objective under Appendix D's constraints (|gamma| <= 9 deg, |dV/dt| <=\n"
            "0.05 g, bounds on z and V), with exact JAX gradients, from one or more starts. Writes the optimum\n"
            "as a qsam map-ready spec, netCDF, the history, figures; summary.json last."
        ),
        epilog=f"A spec looks like this (the Chapter-5 decelerating approach as the start):\n\n{EXAMPLE}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("spec", type=_args.existing_file, metavar="SPEC.toml", help="the optimisation problem")
    parser.add_argument("--db", type=_args.existing_file, metavar="DB.nc",
                        help="sphere database; default: the cached small AH-1 database, built on first use")
    parser.add_argument("--out", type=_args.output_folder, required=True, metavar="DIR",
                        help="output directory (created if missing)")
    parser.add_argument("--no-plots", action="store_true", help="write the spec, netCDF files and summary only")
    parser.set_defaults(run=run)


# --- the spec ----------------------------------------------------------------------------------


def _numbers(value: Any, where: str, *, length: int | None = None) -> list[float]:
    if not isinstance(value, list) or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise _spec.SpecError(f"{where} must be a list of numbers, got {value!r}")
    if length is not None and len(value) != length:
        raise _spec.SpecError(f"{where} = {value!r} has {len(value)} values; {length} are needed")
    if not all(math.isfinite(v) for v in value):
        raise _spec.SpecError(f"{where} = {value!r} must be finite")
    return [float(v) for v in value]


def _pair(value: Any, where: str) -> tuple[float, float]:
    lo, hi = _numbers(value, where, length=2)
    if not lo < hi:
        raise _spec.SpecError(f"{where} = {value!r} is inverted or empty: the lower bound must be below the upper")
    return lo, hi


class OptimizeSpec:
    """A parsed and checked `qsam optimize` spec."""

    def __init__(self, path: pathlib.Path, document: dict):
        self.path = path
        _spec._check_keys(document, (*TOP, *TABLES), "the file")
        for key in ("aircraft", "objective", "initial", "final"):
            if key not in document:
                raise _spec.SpecError(f"the file is missing {key!r} (see 'qsam optimize --help' for an example)")
        self.aircraft = _spec._aircraft(document["aircraft"], path.parent)
        self.objective = _spec._value(document["objective"], str, "objective")
        if self.objective not in OBJECTIVES:
            raise _spec.SpecError(f"objective = {self.objective!r} must be one of {', '.join(map(repr, OBJECTIVES))}")
        self.strategy = _spec._value(document.get("strategy", "airspeed"), str, "strategy")
        if self.strategy not in trajectory.STRATEGIES:
            raise _spec.SpecError(f"strategy = {self.strategy!r} must be one of {', '.join(trajectory.STRATEGIES)}")
        self.wind_kt = _spec._value(document.get("wind_kt", 0.0), float, "wind_kt")
        if self.objective != "full-chain" and (self.wind_kt != 0.0 or "strategy" in document):
            raise _spec.SpecError(f"wind_kt and strategy apply to objective = 'full-chain' only (Appendix D's "
                                  f"objectives have no wind); objective = {self.objective!r}")
        self.initial = _map._table_values(document["initial"], FIX, "initial", required=tuple(FIX))
        self.final = _map._table_values(document["final"], FIX, "final", required=tuple(FIX))
        if not self.final["x_ft"] < self.initial["x_ft"]:
            raise _spec.SpecError(f"final.x_ft = {self.final['x_ft']!r} must be below initial.x_ft = "
                                  f"{self.initial['x_ft']!r}: the helicopter flies toward decreasing x")
        self.constraints = _map._table_values(document.get("constraints", {}), CONSTRAINTS, "constraints")
        accel = self.constraints["max_accel_g"]
        if not 0.0 < accel <= 0.1:
            raise _spec.SpecError(f"constraints.max_accel_g = {accel!r} must be in (0, 0.1] g (the quasi-static bound)")
        gamma = self.constraints["max_gamma_deg"]
        if not 0.0 < gamma < 30.0:
            raise _spec.SpecError(f"constraints.max_gamma_deg = {gamma!r} must be in (0, 30) deg")
        self.solver = _map._table_values(document.get("solver", {}), SOLVER, "solver")
        for key in ("max_steps", "max_outer_steps"):
            if self.solver[key] < 1:
                raise _spec.SpecError(f"solver.{key} = {self.solver[key]!r} must be an integer >= 1")
        if not self.solver["initial_penalty"] > 0:
            raise _spec.SpecError(f"solver.initial_penalty = {self.solver['initial_penalty']!r} must be > 0")
        self.noise = _map._table_values(document.get("noise", {}), NOISE, "noise")
        for key, choices in (("weighting", ground.WEIGHTINGS), ("exposure", ground.EXPOSURES)):
            if self.noise[key] not in choices:
                raise _spec.SpecError(f"noise.{key} = {self.noise[key]!r} must be one of {', '.join(choices)}")
        self.plane_table = _map._table_values(document["plane"], PLANE, "plane") if "plane" in document else {}
        try:
            self.plane = ground.ObserverPlane(**self.plane_table)
        except ValueError as error:
            raise _spec.SpecError(f"plane: {error}") from error
        self._bounds(document.get("bounds", {}))
        self._table(document.get("table", {}))
        self._starts(document)

    def _bounds(self, table: Any) -> None:
        if not isinstance(table, dict):
            raise _spec.SpecError(f"bounds must be a table, got {table!r}")
        _spec._check_keys(table, BOUNDS_KEYS, "bounds")
        self.bounds = {
            "z_ft": _pair(table.get("z_ft", [50.0, 2000.0]), "bounds.z_ft"),
            "airspeed_kt": _pair(table.get("airspeed_kt", [40.0, 100.0]), "bounds.airspeed_kt"),
            "flat_plate_area_ft2": _pair(table["flat_plate_area_ft2"], "bounds.flat_plate_area_ft2")
            if "flat_plate_area_ft2" in table else None,
        }
        if not self.bounds["airspeed_kt"][0] > 0:
            raise _spec.SpecError(f"bounds.airspeed_kt = {list(self.bounds['airspeed_kt'])!r}: the lower bound must be > 0")
        if not self.bounds["z_ft"][0] > 0:
            raise _spec.SpecError(f"bounds.z_ft = {list(self.bounds['z_ft'])!r}: the lower bound must be > 0 ft")

    def _table(self, table: Any) -> None:
        if not isinstance(table, dict):
            raise _spec.SpecError(f"table must be a table, got {table!r}")
        _spec._check_keys(table, TABLE_KEYS, "table")
        if table and self.objective == "full-chain":
            raise _spec.SpecError("[table] applies to objective = 'semi-empirical' or 'table', not 'full-chain'")
        self.heights_ft = _numbers(table.get("heights_ft", [100.0, 250.0, 500.0, 1000.0, 1500.0, 2000.0]),
                                   "table.heights_ft")
        self.table_mu = _numbers(table["mu"], "table.mu") if "mu" in table else None
        self.table_alpha_deg = _numbers(table["alpha_tpp_deg"], "table.alpha_tpp_deg") if "alpha_tpp_deg" in table \
            else None
        spacing = _spec._value(table.get("spacing_ft", ground.ObserverPlane.spacing_ft), float, "table.spacing_ft")
        if not spacing > 0:
            raise _spec.SpecError(f"table.spacing_ft = {spacing!r} must be > 0 ft")
        self.table_spacing_ft = spacing

    def _starts(self, document: dict) -> None:
        segments = document.get("segments")
        tables = document.get("start", [])
        if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
            raise _spec.SpecError("start must be one or more [[start]] tables")
        if segments is None:
            if not tables:
                raise _spec.SpecError("the file needs 'segments' (an integer >= 1) or at least one [[start]] table")
            segments = len(_numbers(tables[0].get("x_ft", []), "start[0].x_ft")) + 1
        if type(segments) is not int or segments < 1:
            raise _spec.SpecError(f"segments = {segments!r} must be an integer >= 1")
        self.segments = segments
        ends = [(self.initial[k], self.final[k]) for k in ("x_ft", "z_ft", "airspeed_kt")]
        if not tables:
            fractions = np.linspace(0.0, 1.0, segments + 1)
            straight = {k: (a + (b - a) * fractions).tolist() for k, (a, b) in zip(("x_ft", "z_ft", "airspeed_kt"), ends)}
            self.starts = [dict(straight, flat_plate_area_ft2=None)]
            return
        self.starts = []
        for i, table in enumerate(tables):
            where = f"start[{i}]"
            _spec._check_keys(table, START_KEYS, where)
            missing = [k for k in ("x_ft", "z_ft", "airspeed_kt") if k not in table]
            if missing:
                raise _spec.SpecError(f"{where} is missing {', '.join(map(repr, missing))}")
            interior = {k: _numbers(table[k], f"{where}.{k}", length=segments - 1) for k in ("x_ft", "z_ft", "airspeed_kt")}
            start = {k: [a, *interior[k], b] for k, (a, b) in zip(("x_ft", "z_ft", "airspeed_kt"), ends)}
            area = table.get("flat_plate_area_ft2")
            start["flat_plate_area_ft2"] = None if area is None else _numbers(area, f"{where}.flat_plate_area_ft2",
                                                                            length=segments)
            self.starts.append(start)
        for i, start in enumerate(self.starts):
            for key, (lo, hi) in (("z_ft", self.bounds["z_ft"]), ("airspeed_kt", self.bounds["airspeed_kt"])):
                outside = [k for k, v in enumerate(start[key]) if not lo <= v <= hi]
                if outside:
                    k = outside[0]
                    where = "initial" if k == 0 else "final" if k == len(start[key]) - 1 else f"start[{i}]"
                    raise _spec.SpecError(f"{where}.{key} = {start[key][k]!r} is outside bounds.{key} = [{lo!r}, "
                                          f"{hi!r}]")
        with_area = {s["flat_plate_area_ft2"] is None for s in self.starts}
        if len(with_area) > 1:
            raise _spec.SpecError("either every [[start]] gives flat_plate_area_ft2 or none does")

    def waypoints(self, index: int):
        """Start `index` as `Waypoints` (a `ValueError` names a bad value)."""
        from ..optimize import Waypoints

        start = self.starts[index]
        area = start["flat_plate_area_ft2"]
        try:
            return Waypoints(start["x_ft"], start["z_ft"], units.kt_to_ft_s(np.asarray(start["airspeed_kt"])),
                             flat_plate_area_ft2=None if area is None else np.asarray(area))
        except ValueError as error:
            raise _spec.SpecError(f"start[{index}]: {error}") from error

    def minimize_options(self) -> dict:
        from ..optimize import Bounds

        v_lo, v_hi = self.bounds["airspeed_kt"]
        try:
            bounds = Bounds(z_ft=self.bounds["z_ft"], airspeed_ft_s=(float(units.kt_to_ft_s(v_lo)),
                                                                      float(units.kt_to_ft_s(v_hi))),
                            flat_plate_area_ft2=self.bounds["flat_plate_area_ft2"])
        except ValueError as error:
            raise _spec.SpecError(f"bounds: {error}") from error
        return dict(bounds=bounds, **self.constraints, **self.solver)


def read_spec(path: pathlib.Path) -> OptimizeSpec:
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise _spec.SpecError(f"{path}: not a valid TOML file: {error}") from error
    try:
        return OptimizeSpec(path, document)
    except ValueError as error:
        raise _spec.SpecError(f"{path}: {error}") from error


# --- the objectives ----------------------------------------------------------------------------


def _semi_empirical(spec: OptimizeSpec, db):
    """The objective of eq D.8 from a ground-average table computed now (progress printed)."""
    from .. import optimize

    plane = ground.ObserverPlane(-4000.0, 4000.0, -2000.0, 2000.0, spec.table_spacing_ft)
    start = time.perf_counter()
    print(f"...      ground-average table (eq D.2): {len(spec.heights_ft)} heights on a {plane.shape[0]} x "
          f"{plane.shape[1]} plane", flush=True)
    table = optimize.ground_average_table(
        db, spec.aircraft, spec.heights_ft, plane=plane, weighting=spec.noise["weighting"],
        absorption=spec.noise["absorption"], exposure=spec.noise["exposure"],
        mu=spec.table_mu, alpha_tpp=None if spec.table_alpha_deg is None else np.deg2rad(spec.table_alpha_deg),
    )
    kind = optimize.SemiEmpiricalModel if spec.objective == "semi-empirical" else optimize.TableModel
    model = kind.fit(table)
    print(f"ran      ground-average table {dict(table.sizes)} and the {spec.objective} model "
          f"({time.perf_counter() - start:.1f} s)")
    return optimize.SemiEmpiricalObjective(model, spec.aircraft)


def _solve(spec: OptimizeSpec, db) -> list:
    """Every start's `OptimizationResult`, one at a time, with a progress line each."""
    from tqdm.auto import tqdm

    from .. import optimize

    starts = [spec.waypoints(i) for i in range(len(spec.starts))]
    options = spec.minimize_options()
    map_options = {k: spec.noise[k] for k in ("weighting", "exposure", "absorption")}
    objective = None if spec.objective == "full-chain" else _semi_empirical(spec, db)
    results = []
    bar = tqdm(total=len(starts), desc="optimize", unit="start", file=sys.stderr, disable=None)
    for i, start in enumerate(starts):
        began = time.perf_counter()
        if objective is None:
            before = float(optimize.full_chain_objective(
                db, spec.aircraft, start, observers=spec.plane, wind_kt=spec.wind_kt, strategy=spec.strategy,
                **map_options))
            result = optimize.minimize_full_chain(
                db, spec.aircraft, start, observers=spec.plane, wind_kt=spec.wind_kt, strategy=spec.strategy,
                map_options=map_options, **options)
        else:
            before = float(objective(start))
            result = optimize.minimize_noise(objective, start, **options)
        results.append((before, result))
        bar.update(1)
        print(f"ran      start {i + 1}/{len(starts)}: F = {before:.2f} -> {float(result.value_db):.2f} dB, "
              f"{result.message} ({time.perf_counter() - began:.1f} s)", flush=True)
    bar.close()
    return results


# --- files ---------------------------------------------------------------------------------------


def optimum_spec(spec: OptimizeSpec, wp) -> str:
    """The TOML of a `qsam map` spec that flies `wp` (the same plane and noise options)."""
    from .. import optimize

    segments = optimize.waypoint_segments(wp, wind_kt=spec.wind_kt, strategy=spec.strategy)
    lines = [
        f"# qsam optimize {spec.path.name}: the optimum ({spec.objective} objective); map it with qsam map",
        f"aircraft = {_toml_string(spec.aircraft.name)}",
        f"end_x_ft = {float(wp.x_ft[-1])!r}",
        f"end_z_ft = {float(wp.z_ft[-1])!r}",
        f"end_airspeed_kt = {float(units.ft_s_to_kt(wp.airspeed_ft_s[-1]))!r}",
        f"wind_kt = {float(spec.wind_kt)!r}",
        f"strategy = {_toml_string(spec.strategy)}",
    ]
    for segment in segments:
        lines += ["", "[[segment]]", f"gamma_deg = {float(segment.gamma_deg)!r}",
                  f"length_ft = {float(segment.length_ft)!r}", f"decel_g = {float(segment.decel_g)!r}"]
        if segment.flat_plate_area_ft2 is not None:
            lines.append(f"flat_plate_area_ft2 = {float(segment.flat_plate_area_ft2)!r}")
    plane = {name: getattr(spec.plane, name) for name in PLANE}
    lines += ["", "[plane]", *(f"{k} = {float(v)!r}" for k, v in plane.items())]
    lines += ["", "[noise]", f"weighting = {_toml_string(spec.noise['weighting'])}",
              f"exposure = {_toml_string(spec.noise['exposure'])}",
              "", "[atmosphere]", f"absorption = {'true' if spec.noise['absorption'] else 'false'}"]
    return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def optimum_dataset(spec: OptimizeSpec, results: list) -> xr.Dataset:
    """Every start's optimum over (start, point) and (start, segment)."""
    def stack(get):
        return np.stack([np.asarray(get(r)) for _, r in results])

    wps = [r.waypoints for _, r in results]
    data = {
        "x_ft": (("start", "point"), stack(lambda r: r.waypoints.x_ft), {"units": "ft"}),
        "z_ft": (("start", "point"), stack(lambda r: r.waypoints.z_ft), {"units": "ft"}),
        "airspeed_kt": (("start", "point"), stack(lambda r: units.ft_s_to_kt(r.waypoints.airspeed_ft_s)),
                        {"units": "kt", "long_name": "held speed at the waypoint"}),
        "gamma_deg": (("start", "segment"), np.stack([np.rad2deg(np.asarray(w.gamma)) for w in wps]), {"units": "deg"}),
        "value_db": ("start", np.array([float(r.value_db) for _, r in results]),
                     {"units": "dBA" if spec.noise["weighting"] == "A" else "dB", "long_name": "objective at the optimum"}),
        "start_value_db": ("start", np.array([before for before, _ in results]), {"long_name": "objective at the start"}),
        "converged": ("start", np.array([bool(r.converged) for _, r in results])),
        "constraint_violation": ("start", np.array([float(r.constraint_violation) for _, r in results])),
    }
    if wps[0].flat_plate_area_ft2 is not None:
        data["flat_plate_area_ft2"] = (("start", "segment"), stack(lambda r: r.waypoints.flat_plate_area_ft2),
                                       {"units": "ft^2"})
    return xr.Dataset(data, attrs={"title": "qsam optimize optima", "objective": spec.objective,
                                   "source": f"qsam_jax {__version__}", "wind_kt": spec.wind_kt,
                                   "strategy": spec.strategy})


def _best(results: list) -> int:
    ok = [i for i, (_, r) in enumerate(results) if bool(r.converged)]
    pool = ok or list(range(len(results)))
    return min(pool, key=lambda i: (float(results[i][1].constraint_violation) if not ok else 0.0,
                                    float(results[i][1].value_db)))


@_files.with_output_folder
def run(args: argparse.Namespace) -> int:
    """Check the folder and the spec, solve from every start, write the files, summary.json last."""
    spec = read_spec(args.spec)
    for i in range(len(spec.starts)):
        spec.waypoints(i)  # a bad start is refused before the database loads
    spec.minimize_options()
    out = args.out
    db = _map.database(args.db, spec.aircraft.name)
    results = _solve(spec, db)
    best = _best(results)
    before, result = results[best]
    files = ["optimum.toml", "optimum.nc", "history.nc"]
    _files.write_text(out / "optimum.toml", optimum_spec(spec, result.waypoints))
    _files.write_dataset(out / "optimum.nc", optimum_dataset(spec, results))
    history = xr.concat([r.history for _, r in results], dim="start")
    _files.write_dataset(out / "history.nc", history)
    if not args.no_plots:
        from ..plot import optimization_convergence, waypoint_profiles

        unit = "dBA" if spec.noise["weighting"] == "A" else "dB"
        labels = [f"start {i}" for i in range(len(results))]
        profiles = waypoint_profiles({label: r.waypoints for label, (_, r) in zip(labels, results)},
                                     {label: float(r.value_db) for label, (_, r) in zip(labels, results)},
                                     title=f"{args.spec.stem}: {spec.objective} optima", unit=unit)
        _files.write_figure(out / "optimum.png", profiles)
        convergence = optimization_convergence({label: r.history for label, (_, r) in zip(labels, results)},
                                               title=f"{args.spec.stem}: convergence")
        _files.write_figure(out / "convergence.png", convergence)
        files += ["optimum.png", "convergence.png"]
    summary = {
        "qsam_jax_version": __version__,
        "spec": str(args.spec),
        "database": str(args.db) if args.db else "the cached small AH-1 database",
        "database_checksum": db.checksum,
        "aircraft": spec.aircraft.name,
        "objective": spec.objective,
        "wind_kt": spec.wind_kt,
        "strategy": spec.strategy,
        "segments": spec.segments,
        "best_start": best,
        "value_db": float(result.value_db),
        "start_value_db": before,
        "reduction_db": before - float(result.value_db),
        "converged": bool(result.converged),
        "starts": [
            {"start_value_db": b, "value_db": float(r.value_db), "converged": bool(r.converged),
             "constraint_violation": float(r.constraint_violation), "message": r.message,
             "x_ft": np.asarray(r.waypoints.x_ft).tolist(), "z_ft": np.asarray(r.waypoints.z_ft).tolist(),
             "airspeed_kt": np.asarray(units.ft_s_to_kt(r.waypoints.airspeed_ft_s)).tolist()}
            for b, r in results
        ],
        "files": files,
    }
    _files.write_json(out / _files.SUMMARY, summary)
    print(f"wrote    {out / 'summary.json'} (best: start {best}, F = {float(result.value_db):.2f} dB, "
          f"{'converged' if bool(result.converged) else 'NOT converged'})")
    return 0

