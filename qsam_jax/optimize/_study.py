"""The studies of Fig. D.4 and D.5: two-segment constant-speed approaches, many starts, the local minima and the 5-deg maxima.

The seed's findings (Appendix D, range 50,000 ft, 70 kt, 1000 ft at x = range to 50 ft at
x = 0, z within 50-1500 ft, |gamma| <= 9 deg): the straight line is a local minimum (~86 dB),
a two-segment start near it converges to a similar ~-1 deg path; a steep descent then a very
shallow approach is another (~84 dB); the global minimum climbs to 1500 ft and then descends
steeply (~78 dB); without climbs, level flight then a steep descent; the loudest, a 5 deg
descent before or after level flight (~92 dB). At 20,000 ft (Fig. D.5) every level is lower.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from .. import units
from ..aircraft import Rotorcraft
from ._minimize import CONSTRAINT_TOL, Bounds, OptimizationResult, minimize_noise
from ._models import AbstractGroundNoiseModel
from ._objective import DEFAULT_QUADRATURE, SemiEmpiricalObjective
from ._waypoints import Waypoints, straight_waypoints

# The seed's SEL_av of the Fig. D.4 trajectories (Appendix D's text), dB.
SEED_FIG_D4_DB = {
    "straight line": 86.0,
    "steep then shallow": 84.0,
    "climb then steep descent": 78.0,
    "5 deg descent with level flight": 92.0,
}
MAXIMA_GAMMA_DEG = 5.0


def classify(waypoints: Waypoints, straight_gamma: float, tol_deg: float = 0.3) -> str:
    """A name for a trajectory's shape (one trajectory): by the flight path angles of its segments."""
    gamma = np.degrees(np.asarray(waypoints.gamma))
    if np.all(np.abs(gamma - np.degrees(straight_gamma)) < tol_deg):
        return "straight line"
    if gamma[0] > tol_deg:
        return "climb then steep descent"
    if abs(gamma[0]) <= tol_deg and gamma[-1] < -tol_deg:
        return "level then steep descent"
    if gamma[0] < gamma[-1]:
        return "steep then shallow"
    return "shallow then steep"


def _starts(range_ft, z0, z1, v, n_segments, z_bounds, tan_max, allow_climb, n_starts, seed) -> Waypoints:
    """The straight line and `n_starts - 1` random feasible starts (x, z uniform, |gamma| <= 0.95 gamma_max)."""
    rng = np.random.default_rng(seed)
    starts = [straight_waypoints((range_ft, 0.0), (z0, z1), (v, v), n_segments)]
    tries = 0
    while len(starts) < n_starts:
        tries += 1
        if tries > 100_000:
            raise ValueError(f"starts = {n_starts}: found only {len(starts)} feasible starts; ask for fewer")
        x = np.concatenate([[range_ft], np.sort(rng.uniform(0.0, range_ft, n_segments - 1))[::-1], [0.0]])
        z = np.concatenate([[z0], rng.uniform(*z_bounds, n_segments - 1), [z1]])
        if np.any(np.diff(x) >= -1.0):
            continue
        slope = np.diff(z) / -np.diff(x)
        if np.any(np.abs(slope) > 0.95 * tan_max) or (not allow_climb and np.any(slope > 0)):
            continue
        starts.append(Waypoints(x, z, np.full(n_segments + 1, v)))
    return jax.tree.map(lambda *a: jnp.stack(a), *starts)


def _five_degree_maxima(range_ft, z0, z1, v) -> dict[str, Waypoints]:
    """A 5 deg descent followed by level flight at the final height, and one preceded by level flight."""
    run = (z0 - z1) / math.tan(math.radians(MAXIMA_GAMMA_DEG))
    speeds = np.full(3, v)
    return {
        "5 deg then level": Waypoints([range_ft, range_ft - run, 0.0], [z0, z1, z1], speeds),
        "level then 5 deg": Waypoints([range_ft, run, 0.0], [z0, z0, z1], speeds),
    }


class AppendixDStudy:
    """What `appendix_d_study` found: `result` (every start, an `OptimizationResult` batch), `starts`,
    `labels` (each optimum's shape), `minima` (the distinct local minima, an `xarray.Dataset`
    sorted by F), `references` (F of the straight line and of the two 5 deg maxima) and
    `comparison()`: ours beside the seed's numbers."""

    def __init__(self, result, starts, labels, minima, references, settings):
        self.result, self.starts, self.labels = result, starts, labels
        self.minima, self.references, self.settings = minima, references, settings

    def value_of(self, label: str) -> float:
        """The lowest F of the converged optima of shape `label` (NaN when none has it)."""
        sel = self.minima.where(self.minima.label == label, drop=True)
        return float(sel.value_db.min()) if sel.sizes["minimum"] else float("nan")

    def comparison(self) -> xr.Dataset:
        """Ours and the seed's F, and each relative to the straight line, for the Fig. D.4 trajectories.
        (The seed's numbers are for its 50,000 ft range; our absolute levels differ from its: our
        source model runs higher.)"""
        ours = {
            "straight line": self.references["straight line"],
            "steep then shallow": self.value_of("steep then shallow"),
            "climb then steep descent": self.value_of("climb then steep descent"),
            "5 deg descent with level flight": max(self.references["5 deg then level"],
                                                   self.references["level then 5 deg"]),
        }
        names = list(SEED_FIG_D4_DB)
        seed = np.array([SEED_FIG_D4_DB[k] for k in names])
        mine = np.array([ours[k] for k in names])
        return xr.Dataset(
            {
                "seed_db": ("trajectory", seed, {"units": "dB", "long_name": "the seed's SEL_av (Appendix D)"}),
                "ours_db": ("trajectory", mine, {"units": "dB", "long_name": "our F (eq D.8)"}),
                "seed_minus_straight_db": ("trajectory", seed - seed[0]),
                "ours_minus_straight_db": ("trajectory", mine - mine[0]),
            },
            coords={"trajectory": names},
            attrs=dict(self.settings),
        )

    def summary(self) -> str:
        c = self.comparison()
        lines = [f"Appendix D study: {self.settings}", f"{'trajectory':34s} {'seed dB':>8s} {'ours dB':>8s} "
                 f"{'seed - line':>12s} {'ours - line':>12s}"]
        for k in range(c.sizes["trajectory"]):
            lines.append(f"{str(c.trajectory.values[k]):34s} {float(c.seed_db[k]):8.1f} {float(c.ours_db[k]):8.1f} "
                         f"{float(c.seed_minus_straight_db[k]):12.1f} {float(c.ours_minus_straight_db[k]):12.1f}")
        lines.append("distinct minima: " + ", ".join(
            f"{lab} {val:.1f} dB" for lab, val in zip(self.minima.label.values, self.minima.value_db.values)))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.summary()


def appendix_d_study(
    model: AbstractGroundNoiseModel,
    ac: Rotorcraft,
    range_ft: float = 50_000.0,
    airspeed_kt: float = 70.0,
    n_segments: int = 2,
    allow_climb: bool = True,
    starts: int | Waypoints = 16,
    *,
    start_z_ft: float = 1000.0,
    end_z_ft: float = 50.0,
    z_bounds_ft: tuple[float, float] = (50.0, 1500.0),
    max_gamma_deg: float = 9.0,
    n_quadrature: int = DEFAULT_QUADRATURE,
    seed: int = 0,
    **options,
) -> AppendixDStudy:
    """Fig. D.4 (D.5 with `range_ft=20_000`): constant-speed `n_segments` approaches from `start_z_ft` at
    x = `range_ft` to `end_z_ft` at x = 0, z within `z_bounds_ft`, |gamma| <= `max_gamma_deg`,
    minimised from many starts at once (vmapped).

    - `starts`: a number (the straight line and random feasible starts drawn with `seed`) or a
      batch of `Waypoints`.
    - `options` go to `minimize_noise`.

    The distinct minima are the converged optima grouped by shape (`classify`) and F (within
    0.05 dB); the references are the straight line and the two 5 deg descents with level flight.
    """
    objective = SemiEmpiricalObjective(model, ac, n_quadrature)
    v = float(units.kt_to_ft_s(airspeed_kt))
    if not 0.0 < max_gamma_deg < 90.0:
        raise ValueError(f"max_gamma_deg = {max_gamma_deg!r} must be in (0, 90) deg")
    tan_max = math.tan(math.radians(max_gamma_deg))
    if not range_ft > 0 or abs(start_z_ft - end_z_ft) > range_ft * tan_max:
        raise ValueError(
            f"range_ft = {range_ft!r}: descending from {start_z_ft:g} to {end_z_ft:g} ft within max_gamma_deg = "
            f"{max_gamma_deg:g} needs range_ft >= {abs(start_z_ft - end_z_ft) / tan_max:.0f} ft"
        )
    if isinstance(starts, Waypoints):
        batch = starts
    else:
        if not isinstance(starts, (int, np.integer)) or starts < 1:
            raise ValueError(f"starts = {starts!r} must be an integer >= 1 or a batch of Waypoints")
        if not isinstance(n_segments, (int, np.integer)) or n_segments < 1:
            raise ValueError(f"n_segments = {n_segments!r} must be an integer >= 1")
        batch = _starts(range_ft, start_z_ft, end_z_ft, v, n_segments, z_bounds_ft, tan_max, allow_climb, int(starts),
                        seed)
    bounds = Bounds(z_ft=tuple(z_bounds_ft))
    result: OptimizationResult = minimize_noise(objective, batch, bounds=bounds, max_gamma_deg=max_gamma_deg,
                                                fixed_speed=True, allow_climb=allow_climb, **options)
    straight = straight_waypoints((range_ft, 0.0), (start_z_ft, end_z_ft), (v, v), 1)
    straight_gamma = float(straight.gamma[0])
    n = result.n_starts
    labels = tuple(classify(jax.tree.map(lambda a: a[k], result.waypoints), straight_gamma) for k in range(n))
    ok = np.asarray(result.converged) & (np.asarray(result.constraint_violation) <= CONSTRAINT_TOL)
    values = np.asarray(result.value_db)
    picked = []
    for k in np.argsort(values):
        if not ok[k]:
            continue
        if any(labels[j] == labels[k] and abs(values[j] - values[k]) < 0.05 for j in picked):
            continue
        picked.append(int(k))
    wp = result.waypoints
    minima = xr.Dataset(
        {
            "value_db": ("minimum", values[picked], {"units": "dB"}),
            "label": ("minimum", np.array([labels[k] for k in picked], dtype=object)),
            "start": ("minimum", np.array(picked)),
            "x_ft": (("minimum", "point"), np.asarray(wp.x_ft)[picked]),
            "z_ft": (("minimum", "point"), np.asarray(wp.z_ft)[picked]),
            "gamma_deg": (("minimum", "segment"), np.degrees(np.asarray(wp.gamma))[picked]),
        }
    )
    references = {"straight line": float(objective(straight))}
    references.update({name: float(objective(w)) for name, w in _five_degree_maxima(range_ft, start_z_ft, end_z_ft,
                                                                                       v).items()})
    settings = dict(range_ft=float(range_ft), airspeed_kt=float(airspeed_kt), n_segments=int(n_segments),
                    allow_climb=int(bool(allow_climb)), n_starts=int(n))
    return AppendixDStudy(result, batch, labels, minima, references, settings)
