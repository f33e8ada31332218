"""SPL_av^Ground(z, mu, alpha_TPP): the ground-plane average of one trajectory element, by the project's mapping (eq D.2).

One element is one rotor revolution of steady flight at (mu, alpha_TPP), flown toward -x at
height z over the centre of an observer plane that moves with the helicopter. Its level is

    SPL_av^Ground = 10 log10 sum_n 10^(SPL_n/10) (Delta A_n / A_o) (Delta t_n / T)

with Delta t_n the spread of the arrival times of the element's endpoints at observer n and T
the revolution period; `qsam_jax.ground.map_noise` of that one-element trajectory gives
SEL_av = 10 log10 sum_n 10^(SPL_n/10) Delta t_n / 1 s (Delta A_n / A_o), hence
SPL_av^Ground = SEL_av - 10 log10(T / 1 s).
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import ArrayLike

from .. import ground, performance, units
from ..aircraft import Rotorcraft
from ..trajectory import SegmentInterfaces, Trajectory

# The Fig. 5.8 plane's size (8000 ft along the approach axis, 2000 ft to either side) and the
# seed's 55 ft spacing, centred under the element.
DEFAULT_PLANE = ground.ObserverPlane(x_min_ft=-4000.0, x_max_ft=4000.0, y_min_ft=-2000.0, y_max_ft=2000.0,
                                     spacing_ft=55.0)


def steady_flight_path_angle(ac: Rotorcraft, mu, alpha_tpp):
    """gamma of steady flight (dV/dt = 0) at (mu, alpha_TPP): the small-angle force balance of eq 5.1
    solved for gamma, gamma = -D/W - alpha_TPP (`performance.quasi_static` inverts it back)."""
    airspeed = mu * ac.tip_speed_ft_s
    dw = performance.drag_over_weight(airspeed, ac.flat_plate_area_ft2, ac.weight_lb, units.AIR_DENSITY_SLUG_FT3)
    return -dw - alpha_tpp


def element_trajectory(ac: Rotorcraft, z_ft, mu, alpha_tpp) -> Trajectory:
    """The one-element `Trajectory`: one revolution of steady flight at (mu, alpha_TPP), centred at
    x = y = 0, height `z_ft`, t = 0, flown toward -x without wind (scalars, traced-safe). Its (mu,
    alpha_TPP) are the given ones (quasi_static of its airspeed and gamma returns them up to rounding)."""
    dtype = jnp.result_type(float)
    z, mu, alpha = (jnp.asarray(a, dtype=dtype) for a in (z_ft, mu, alpha_tpp))
    airspeed = mu * ac.tip_speed_ft_s
    gamma = steady_flight_path_angle(ac, mu, alpha)
    state = performance.quasi_static(ac, airspeed, gamma)
    period = jnp.asarray(ac.revolution_period_s, dtype=dtype)
    one = lambda a: jnp.reshape(jnp.asarray(a, dtype=dtype), (1,))  # noqa: E731
    zero = jnp.zeros(1, dtype=dtype)
    half = 0.5 * period * airspeed
    interfaces = SegmentInterfaces(
        t_s=jnp.stack([-0.5 * period, 0.5 * period]),
        x_ft=jnp.stack([half * jnp.cos(gamma), -half * jnp.cos(gamma)]),
        z_ft=jnp.stack([z - half * jnp.sin(gamma), z + half * jnp.sin(gamma)]),
        airspeed_ft_s=jnp.stack([airspeed, airspeed]),
        groundspeed_ft_s=jnp.stack([airspeed, airspeed]),
    )
    return Trajectory(
        t_s=zero, x_ft=zero, y_ft=zero, z_ft=one(z), airspeed_ft_s=one(airspeed), groundspeed_ft_s=one(airspeed),
        gamma=one(gamma), gamma_air=one(gamma), accel_ft_s2=zero, flat_plate_area_ft2=one(ac.flat_plate_area_ft2),
        mu=one(mu), alpha_tpp=one(alpha), hover_tip_mach=one(state.hover_tip_mach),
        thrust_coefficient=one(state.thrust_coefficient), effective_inflow_angle=one(state.effective_inflow_angle),
        duration_s=one(period), valid=jnp.ones(1, dtype=bool), segment_index=jnp.zeros(1, dtype=jnp.int32),
        interfaces=interfaces, wind_ft_s=jnp.zeros((), dtype=dtype), element_counts=(1,), strategy="airspeed",
    )


@eqx.filter_jit
def _levels(db, ac, plane, cases, map_kwargs: tuple, batch_size: int):
    kwargs = dict(map_kwargs)

    def one(case):
        z, mu, alpha = case
        noise = ground.map_noise(db, element_trajectory(ac, z, mu, alpha), plane, n_time=None, **kwargs)
        return noise.sel_av_db - units.DB_PER_NEPER_ENERGY * jnp.log(ac.revolution_period_s)

    return jax.lax.map(one, cases, batch_size=batch_size)


def _grid(name: str, value, default, lower, upper, unit: str, show=lambda v: v) -> np.ndarray:
    arr = np.asarray(default if value is None else value, dtype=float).reshape(-1)
    if arr.size == 0 or np.any(np.diff(arr) <= 0) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {arr.tolist()!r} must be a non-empty, strictly increasing array of finite values")
    outside = (arr < lower) | (arr > upper)
    if outside.any():
        raise ValueError(
            f"{name} = {[show(v) for v in arr[outside]]!r}{unit} lies outside the sphere database's grid "
            f"[{show(lower):g}, {show(upper):g}]{unit}"
        )
    return arr


def ground_average_table(
    db,
    ac: Rotorcraft,
    heights_ft: ArrayLike,
    *,
    plane: ground.AbstractObservers | None = None,
    weighting: str = "A",
    absorption: bool = True,
    mu: ArrayLike | None = None,
    alpha_tpp: ArrayLike | None = None,
    batch_size: int = 8,
    **map_kwargs,
) -> xr.DataArray:
    """SPL_av^Ground(z, mu, alpha_TPP) of eq D.2 on a grid, by `qsam_jax.ground.map_noise`.

    **Arguments:**

    - `db`, `ac`: the sphere database and its aircraft (another aircraft is refused).
    - `heights_ft`: the heights z above the plane's centre (> 0, increasing).
    - `plane`: the observers, in coordinates centred under the element (default the Fig. 5.8
      plane's size, 8000 ft along the flight path by 4000 ft across, at the seed's 55 ft spacing,
      centred under the element: `DEFAULT_PLANE`).
    - `weighting`, `absorption` and other keywords (`exposure`, `temperature_c`, ...) go to
      `map_noise`; `exposure="arrival-spread"` (its default) is eq D.2's Delta t_n.
    - `mu`, `alpha_tpp` (rad): the flight conditions, default the database's grid.
    - `batch_size`: elements mapped together (vectorised) in each step; memory grows with it.

    **Returns:** an `xarray.DataArray` over (`height_ft`, `mu`, `alpha_tpp`) in dB (dBA for
    A-weighting), with the aircraft's name and the options in its attributes.

    **Semantics:** each element is steady flight (dV/dt = 0) at airspeed mu Omega R and
    gamma = -D/W - alpha_TPP (eq 5.1), one revolution long, its midpoint above the plane's
    centre (x = y = 0), flown toward -x, without wind.
    """
    if not isinstance(ac, Rotorcraft):
        raise TypeError(f"ac = {ac!r} is not a qsam_jax.aircraft.Rotorcraft")
    if db.aircraft_name and db.aircraft_name != ac.name:
        raise ValueError(
            f"ac.name = {ac.name!r}, but the sphere database was computed for the {db.aircraft_name!r}: pass that "
            f"aircraft (qsam_jax.aircraft.load({db.aircraft_name!r})) or a database of the {ac.name!r}"
        )
    db.check_mu_alpha_only("ground_average_table")
    plane = DEFAULT_PLANE if plane is None else plane
    if not isinstance(plane, ground.AbstractObservers):
        raise TypeError(f"plane = {plane!r} is not an ObserverPlane or observers(...)")
    if "n_time" in map_kwargs:
        raise ValueError("n_time: the table needs ground averages only, no time histories")
    if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
        raise ValueError(f"batch_size = {batch_size!r} must be an integer >= 1")
    highest = float(np.max(np.asarray(plane.points)[:, 2]))
    heights = _grid("heights_ft", heights_ft, None, math.nextafter(highest, math.inf), math.inf, " ft")
    db_mu, db_alpha = np.asarray(db.mu, dtype=float), np.asarray(db.alpha_tpp, dtype=float)
    mu = _grid("mu", mu, db_mu, db_mu[0], db_mu[-1], "")
    alpha = _grid("alpha_tpp", alpha_tpp, db_alpha, db_alpha[0], db_alpha[-1], " deg", show=np.rad2deg)
    gamma = np.asarray(steady_flight_path_angle(ac, mu[:, None], alpha[None, :]))
    if np.any(np.abs(gamma) >= np.deg2rad(30.0)):
        raise ValueError(
            f"alpha_tpp up to {np.rad2deg(alpha).max():.1f} deg needs steady flight path angles of "
            f"{np.rad2deg(gamma).min():.1f} to {np.rad2deg(gamma).max():.1f} deg; keep |gamma| < 30 deg"
        )
    grid = np.meshgrid(heights, mu, alpha, indexing="ij")
    cases = tuple(jnp.asarray(g.ravel()) for g in grid)
    kwargs = dict(weighting=weighting, absorption=absorption, **map_kwargs)
    # One element mapped outside the compiled batch: map_noise's concrete checks (absorption bands,
    # keywords, the states' grid) refuse bad input here, before the batch.
    ground.map_noise(db, element_trajectory(ac, heights[0], mu[0], alpha[0]), plane, n_time=None, **kwargs)
    levels = _levels(db, ac, plane, cases, tuple(sorted(kwargs.items())), int(batch_size))
    values = np.asarray(levels).reshape(grid[0].shape)
    unit = "dBA" if weighting == "A" else "dB"
    return xr.DataArray(
        values,
        dims=("height_ft", "mu", "alpha_tpp"),
        coords={"height_ft": ("height_ft", heights, {"units": "ft"}), "mu": ("mu", mu, {"units": "1"}),
                "alpha_tpp": ("alpha_tpp", alpha, {"units": "rad"})},
        name="spl_av_ground_db",
        attrs={"units": unit, "long_name": "ground-plane average SPL of one element (eq D.2)",
               "aircraft_name": ac.name, "weighting": weighting, "absorption": int(bool(absorption)),
               "plane_points": int(np.asarray(plane.points).shape[0]),
               "revolution_period_s": float(ac.revolution_period_s)},
    )
