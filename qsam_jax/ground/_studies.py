"""Parametric ground-noise studies: SEL and SEL_av of many constant-speed approaches at once (Fig. 5.16, 5.28, 5.32).

`sel_av_map` flies the Chapter-5 approach (level at the entry altitude, then a constant-gamma
descent aimed at the landing point, section 5.1.4) at every case of a grid of advance ratios,
flight path angles (or rates of sink) and winds, and maps each to the observers: one compiled
function over the cases (`jax.lax.map`), not one compilation per approach.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from tqdm.auto import tqdm
from jaxtyping import Array, ArrayLike, Float

from .. import performance, units
from .._validation import check_choice, check_range, is_concrete
from ..aircraft import Rotorcraft
from ..trajectory import END_X_FT, STRATEGIES, Segment, build, wind_state
from ._checks import _check_absorption_bands
from ._mapping import GroundNoise, map_noise
from ._observers import AbstractObservers, ObserverPlane

# Observers of a sweep when none are given: the seed's plane (Fig. 5.8) at 4 x its spacing
# (220 ft = 10 R), the trade of speed against detail of a parametric map.
SWEEP_SPACING_FT = 220.0


class SelAvMap(eqx.Module):
    """SEL and SEL_av of a grid of constant-speed approaches (`sel_av_map`).

    Every field but `sel_db` has the cases' shape (the broadcast of the inputs):

    - `mu`: advance ratio of the held speed, V_held / (Omega R) (the airspeed under strategy
      `"airspeed"`, the ground speed under `"groundspeed"`).
    - `gamma_deg`: the inertial flight path angle of the descent.
    - `rate_of_sink_ft_min`: the held rate of sink, 60 V_held sin(-gamma) (the no-wind value).
    - `wind_kt`: the steady wind (> 0 a headwind).
    - `alpha_tpp_deg`: the descent's tip-path-plane angle (quasi-static, in the air mass).
    - `sel_av_db`: SEL_av (eq 5.6) over the observers; `peak_sel_db`: the loudest SEL.
    - `sel_db` (*cases, n_obs): SEL at each observer (`observers.grid` lays out a plane).
    """

    mu: Float[Array, "*cases"]
    gamma_deg: Float[Array, "*cases"]
    rate_of_sink_ft_min: Float[Array, "*cases"]
    wind_kt: Float[Array, "*cases"]
    alpha_tpp_deg: Float[Array, "*cases"]
    sel_av_db: Float[Array, "*cases"]
    peak_sel_db: Float[Array, "*cases"]
    sel_db: Float[Array, "*cases n_obs"]
    observers: AbstractObservers
    strategy: str = eqx.field(static=True)
    weighting: str = eqx.field(static=True)

    def case(self, *index: int) -> GroundNoise:
        """The `GroundNoise` (SEL and SEL_av, no time histories) of the case at `index`, e.g. to
        draw its map with `qsam_jax.plot.sel_contour_map`."""
        if len(index) != self.sel_av_db.ndim:
            raise ValueError(f"index {index} must have one entry per case axis, {self.sel_av_db.ndim}")
        return GroundNoise(
            sel_db=self.sel_db[index], sel_av_db=self.sel_av_db[index], level_db=None, time_s=None,
            arrival_time_s=None, element_level_db=None, observers=self.observers, weighting=self.weighting,
        )


def _check_in_grid(db, mu, alpha_tpp, what: str) -> None:
    """Refuse, naming the first offending case, states outside the database's grid."""
    for name, states, grid in (("mu", mu, np.asarray(db.mu)), ("alpha_tpp", alpha_tpp, np.asarray(db.alpha_tpp))):
        outside = (states < grid[0]) | (states > grid[-1])
        if np.any(outside):
            i = np.unravel_index(np.argmax(outside), outside.shape)
            if name == "alpha_tpp":
                shown = (f"{math.degrees(states[i]):.2f} deg",
                         f"[{math.degrees(grid[0]):.2f}, {math.degrees(grid[-1]):.2f}] deg")
            else:
                shown = (f"{states[i]:.4f}", f"[{grid[0]:.4f}, {grid[-1]:.4f}]")
            raise ValueError(
                f"case {tuple(int(k) for k in i)} of the sweep: the {what} has {name} = {shown[0]}, outside the sphere "
                f"database's grid {shown[1]}; narrow the sweep or use a database that covers it"
            )


class _SweepOptions(NamedTuple):
    """The static (hashable) options of a sweep: equal options reuse one compilation."""

    end_x_ft: float
    landing_x_ft: float
    counts: tuple[int, ...]
    strategy: str
    wind_kt: float | None  # shared by every case, else None (traced per case)
    batch_size: int
    progress: bool
    map_kwargs: tuple


# The progress bars of the sweeps running now, by id: the compiled sweep carries its bar's id as
# a traced argument (no recompilation per call), so sweeps from several threads keep their own.
_BARS: dict[int, tqdm] = {}
_BAR_IDS = itertools.count()


def _advance(bar_id, _) -> None:
    bar = _BARS.get(int(bar_id))
    if bar is not None:
        bar.update(1)


@eqx.filter_jit
def _sweep(static: _SweepOptions, cases, db, ac, obs, bar_id):
    """SEL (n_cases, n_obs) and SEL_av (n_cases,) of every case, one compiled map over the cases.

    Module level, so that calls with the same options and shapes reuse the compilation: the
    database (levels and grid), aircraft and observers are traced arguments, and it is
    differentiable with respect to them as `map_noise` is (e.g. the levels `db.spl_db`).
    """
    kwargs = dict(static.map_kwargs)

    def one(case):
        gamma_c, speed_c, wind_c, level_c, descent_c = case
        traj = build(
            ac,
            [Segment(0.0, level_c), Segment(gamma_c, descent_c)],
            static.end_x_ft,
            None,
            speed_c,
            wind_c if static.wind_kt is None else static.wind_kt,
            static.strategy,
            landing_x_ft=static.landing_x_ft,
            element_counts=static.counts,
        )
        noise = map_noise(db, traj, obs, n_time=None, **kwargs)
        if static.progress:
            jax.debug.callback(_advance, bar_id, noise.sel_av_db)
        return noise.sel_db, noise.sel_av_db

    return jax.lax.map(one, cases, batch_size=static.batch_size)


def sel_av_map(
    db,
    ac: Rotorcraft,
    mu: ArrayLike,
    gamma_deg: ArrayLike | None = None,
    *,
    rate_of_sink_ft_min: ArrayLike | None = None,
    wind_kt: ArrayLike = 0.0,
    strategy: str = "airspeed",
    obs: AbstractObservers | None = None,
    start_x_ft: float = 13000.0,
    entry_altitude_ft: float = 1000.0,
    landing_x_ft: float = -1000.0,
    end_x_ft: float = END_X_FT,
    batch_size: int = 1,
    progress: bool = False,
    **map_kwargs,
) -> SelAvMap:
    """SEL and SEL_av of constant-speed approaches over a grid of cases (Fig. 5.16, 5.28, 5.32, 5.34).

    **Arguments:**

    - `db`, `ac`: the sphere database and the aircraft that flies.
    - `mu`: advance ratio of the held speed (V_held = mu Omega R: the airspeed under strategy
      `"airspeed"`, the ground speed under `"groundspeed"`).
    - `gamma_deg`: the inertial flight path angle of the descent (< 0), or instead
    - `rate_of_sink_ft_min`: the held rate of sink (> 0), gamma = -asin(R/S / V_held).
    - `wind_kt`: steady longitudinal wind (> 0 a headwind), flown by `strategy` (section 5.3).
    - `obs`: the observers (default the seed's plane at `SWEEP_SPACING_FT`).
    - `start_x_ft`, `entry_altitude_ft`, `landing_x_ft`, `end_x_ft`: the approach of Fig. 5.8,
      as in `trajectory.approach`.
    - `batch_size`: cases computed together (vectorised) in each step of the map over cases;
      memory grows with it.
    - `progress`: show a progress bar (tqdm) of the cases mapped.
    - other keywords go to `map_noise` (weighting, absorption, exposure, chunk sizes...).

    `mu`, `gamma_deg` (or `rate_of_sink_ft_min`) and `wind_kt` broadcast against each other; pass
    `mu[:, None]` and `rate_of_sink_ft_min=rs[None, :]` for a map over (mu, R/S).

    **Returns:** a `SelAvMap` with the cases' shape.

    **Semantics** (our reading where the seed is silent): each case is the approach of
    `trajectory.approach` (level at `entry_altitude_ft` from `start_x_ft`, then the descent aimed
    at (`landing_x_ft`, 0), ending at `end_x_ft`), except that a descent which would begin beyond
    `start_x_ft` (shallow angles) begins there, below the entry altitude: its elements further
    out are over 5000 ft beyond the plane's far edge. Every approach is padded to the most
    elements of any case (padding carries no exposure), so that one compiled function maps them
    all.

    States outside the database's grid are refused, naming the case, before any mapping.
    """
    check_choice("strategy", strategy, STRATEGIES)
    if (gamma_deg is None) == (rate_of_sink_ft_min is None):
        raise ValueError("give exactly one of gamma_deg and rate_of_sink_ft_min")
    if "n_time" in map_kwargs:
        raise ValueError(
            "n_time: sel_av_map maps SEL and SEL_av only, without time histories; map a case with map_noise"
        )
    if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
        raise ValueError(f"batch_size = {batch_size!r} must be an integer >= 1")
    obs = ObserverPlane(spacing_ft=SWEEP_SPACING_FT) if obs is None else obs
    if not isinstance(obs, AbstractObservers):
        raise TypeError(f"obs = {obs!r} is not an ObserverPlane or observers(...)")
    mu = np.asarray(check_range("mu", mu, 0.0, None, lower_inclusive=False), dtype=float)
    wind = np.asarray(check_range("wind_kt", wind_kt, units="kt"), dtype=float)
    tip_speed = float(ac.tip_speed_ft_s)
    if gamma_deg is None:
        sink = np.asarray(check_range("rate_of_sink_ft_min", rate_of_sink_ft_min, 0.0, None, lower_inclusive=False,
                                      units="ft/min"), dtype=float)
        mu, sink, wind = np.broadcast_arrays(mu, sink, wind)
        ratio = sink / 60.0 / (mu * tip_speed)
        check_range("rate_of_sink_ft_min / (60 mu Omega R) (the descent's sin(-gamma))", ratio, 0.0, 0.5,
                    upper_inclusive=False)
        gamma = -np.degrees(np.arcsin(ratio))
    else:
        gamma = np.asarray(check_range("gamma_deg", gamma_deg, -30.0, 0.0, lower_inclusive=False, upper_inclusive=False,
                                       units="deg"), dtype=float)
        mu, gamma, wind = np.broadcast_arrays(mu, gamma, wind)
        sink = 60.0 * mu * tip_speed * np.sin(np.radians(-gamma))
    shape = mu.shape
    speed_kt = units.ft_s_to_kt(mu * tip_speed)
    # Geometry of each case: where the descent begins, the two segments' horizontal lengths.
    descent_x = landing_x_ft + entry_altitude_ft / np.tan(np.radians(-gamma))
    check_range("the descent's start x (landing_x_ft + entry_altitude_ft / tan(-gamma))", descent_x, end_x_ft, None,
                lower_inclusive=False, units="ft")
    start = np.minimum(descent_x, start_x_ft)
    level_ft, descent_ft = np.maximum(start_x_ft - descent_x, 0.0), start - end_x_ft

    # The states each case flies (level entry, then descent), checked against the grid, and the
    # elements each segment needs (constant speeds: duration = path length / ground speed).
    held = mu * tip_speed
    states, counts = [], []
    for gamma_seg, length in ((np.zeros_like(gamma), level_ft), (gamma, descent_ft)):
        ws = wind_state(held, np.radians(gamma_seg), units.kt_to_ft_s(wind), strategy)
        state = performance.quasi_static(ac, ws.airspeed_ft_s, ws.gamma_air)
        states.append(state)
        duration = length / np.cos(np.radians(gamma_seg)) / np.asarray(ws.groundspeed_ft_s)
        counts.append(int(np.ceil(np.max(duration) / float(ac.revolution_period_s))) + 1)
    for state, what in zip(states, ("level entry", "descent")):
        _check_in_grid(db, np.asarray(state.mu), np.asarray(state.alpha_tpp), what)
    if map_kwargs.get("absorption", True):  # map_noise sees a traced db in the sweep: check its bands here
        _check_absorption_bands(db.band_hz)

    # A wind shared by every case stays a Python float, so that calm air keeps build's closed
    # forms and map_noise's unshifted A-weighting; otherwise it is one more traced input.
    uniform_wind = bool(np.all(wind == wind.flat[0]))
    cases = tuple(jnp.asarray(a.ravel(), dtype=float) for a in (gamma, speed_kt, wind, level_ft, descent_ft))

    # The wind is a Python float in the static options when every case shares it, else traced.
    static = _SweepOptions(
        end_x_ft=float(end_x_ft), landing_x_ft=float(landing_x_ft), counts=tuple(counts), strategy=strategy,
        wind_kt=float(wind.flat[0]) if uniform_wind else None, batch_size=int(batch_size), progress=bool(progress),
        map_kwargs=tuple(sorted(map_kwargs.items())),
    )
    bar_id = next(_BAR_IDS)
    if progress:
        _BARS[bar_id] = tqdm(total=mu.size, desc="sel_av_map", unit="approach")
    try:
        sel, sel_av = _sweep(static, cases, db, ac, obs, jnp.asarray(bar_id, jnp.int32))
        if is_concrete(sel_av):  # not under a transformation (jax.grad of the sweep)
            jax.block_until_ready(sel_av)
    finally:
        bar = _BARS.pop(bar_id, None)
        if bar is not None:
            bar.close()
    weighting = map_kwargs.get("weighting", "A")
    return SelAvMap(
        mu=jnp.asarray(mu),
        gamma_deg=jnp.asarray(gamma),
        rate_of_sink_ft_min=jnp.asarray(sink),
        wind_kt=jnp.asarray(wind),
        alpha_tpp_deg=jnp.asarray(np.degrees(np.asarray(states[1].alpha_tpp))).reshape(shape),
        sel_av_db=sel_av.reshape(shape),
        peak_sel_db=jnp.max(sel, axis=-1).reshape(shape),
        sel_db=sel.reshape(*shape, -1),
        observers=obs,
        strategy=strategy,
        weighting=weighting,
    )
