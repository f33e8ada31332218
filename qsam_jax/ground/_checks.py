"""The mapping's refusals: bad input named before the heavy work (`ValueError`), or, for traced
input, at run time (`equinox.error_if`) -- grid, wind, speed, height, bands, chunk sizes."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .. import units
from .._validation import check_finite, refuse_if
from ..spheres import EnergyTable
from ..trajectory import Trajectory

# Band centres the absorption model takes: ISO 9613-1's 50 Hz to 10 kHz nominal bands, to their
# outer band edges (1/6 octave beyond the nominal centres).
ABSORPTION_BANDS_HZ = (50.0 * 2.0 ** (-1 / 6), 10000.0 * 2.0 ** (1 / 6))


def _state_in_grid(name: str, x, grid, valid, *, clamp: bool, units: str = ""):
    """Element states `x` refused outside the database's `grid` (compared in the grid's precision,
    as `SphereDatabase.select` does), or clipped onto it with `clamp`; invalid elements, which
    add nothing, are moved onto the grid."""
    x = jnp.where(valid, x, grid[0].astype(x.dtype))
    if clamp:
        return jnp.clip(check_finite(name, x), grid[0].astype(x.dtype), grid[-1].astype(x.dtype))
    query = x.astype(grid.dtype)
    outside = ~jnp.isfinite(query) | (query < grid[0]) | (query > grid[-1])
    unit = f" {units}" if units else ""
    return refuse_if(x, jnp.any(outside), f"{name} is NaN or outside the sphere database's grid{unit} (clamp=True clamps)")


@eqx.filter_jit
def _refusals(traj: Trajectory, points, area_weights, sound_speed, needed: int):
    """(a supersonic wind, a wind at or above an element's airspeed, too few valid elements, a supersonic element, an element not above
    every observer, weightless observers), computed in one compiled call."""
    valid = traj.valid
    fastest = jnp.max(jnp.where(valid, jnp.maximum(traj.airspeed_ft_s, traj.groundspeed_ft_s), 0.0))
    lowest = jnp.min(jnp.where(valid, traj.z_ft, jnp.inf))
    return (
        jnp.abs(traj.wind_ft_s) >= sound_speed,
        jnp.any(valid & (jnp.abs(traj.wind_ft_s) >= traj.airspeed_ft_s)),
        jnp.sum(valid) < needed,
        fastest >= sound_speed,
        lowest <= jnp.max(points[:, 2]),
        ~(jnp.sum(area_weights) > 0),
    )


def _refuse_unmappable(traj: Trajectory, points, area_weights, sound_speed, needed: int):
    """(`points`, `area_weights`), refused where `_refusals` finds the trajectory or the observers
    unmappable, with a message naming the fault (under `jit`, at run time)."""
    gale, overtaken, few, fast, low, weightless = _refusals(traj, points, area_weights, sound_speed, needed)
    for bad, message in (
        (gale, "traj.wind_ft_s: the wind must be subsonic (the bubble must outrun it)"),
        (overtaken, "traj.wind_ft_s: the wind must be slower than the airspeed at every control point"),
        (few, f"traj has fewer than {needed} valid elements (the time histories need two; n_time=None skips them)"),
        (fast, "traj: an element flies at or above the speed of sound (eq C.8, D.2 need M < 1)"),
        (low, "traj: a control point is at or below an observer's height; the rays need the helicopter above them"),
    ):
        points = refuse_if(points, bad, message)
    return points, refuse_if(area_weights, weightless, "obs.area_weights sum to zero")


def _refuse_missing_spheres(mu, alpha_tpp, valid, table: EnergyTable):
    """`mu`, refused where a valid element's selection needs a sphere the database does not have."""
    missing = table.missing(mu, alpha_tpp, valid)
    return refuse_if(mu, missing, "traj needs spheres that the sphere database does not have (complete is False "
                     "there: an unfinished build)")


def _check_absorption_bands(band_hz) -> None:
    """Refuse band centres outside ISO 9613-1's frequency range, where the absorption (eq C.7) is not defined."""
    band_hz = np.asarray(band_hz, dtype=float)
    lower, upper = ABSORPTION_BANDS_HZ
    outside = (band_hz < lower) | (band_hz > upper)
    if outside.any():
        raise ValueError(
            f"db.band_hz = {band_hz[outside].tolist()} Hz: the absorption model (ISO 9613-1 / ANSI S1.26, eq C.7) "
            f"needs one-third-octave bands within its 50 Hz - 10 kHz range, band centres in [{lower:.1f}, {upper:.0f}] Hz; "
            "map with absorption=False, or use a database of those bands"
        )


def _check_wind_below_airspeed(traj: Trajectory) -> None:
    """Refuse a wind at or above the airspeed of a valid element: the rotor would be in (or
    behind) its own wake's rest frame, outside the quasi-static states the spheres hold."""
    wind = abs(float(traj.wind_ft_s))
    airspeed = np.asarray(traj.airspeed_ft_s, dtype=float)
    slow = np.flatnonzero(np.asarray(traj.valid, dtype=bool) & (wind >= airspeed))
    if slow.size:
        n = int(slow[0])
        kt = units.ft_s_to_kt
        raise ValueError(
            f"traj.wind_ft_s = {float(traj.wind_ft_s):.1f} ft/s ({float(kt(traj.wind_ft_s)):.1f} kt) is at or above "
            f"the airspeed {airspeed[n]:.1f} ft/s ({float(kt(airspeed[n])):.1f} kt) at control point {n} "
            f"(t = {float(traj.t_s[n]):.1f} s) and {slow.size - 1} more: the wind's speed must be below the airspeed, "
            f"|wind| < {airspeed[np.asarray(traj.valid, dtype=bool)].min():.1f} ft/s for this trajectory"
        )


def _check_states_in_grid(db, traj: Trajectory) -> None:
    """Refuse a trajectory whose valid control points leave the database's (mu, alpha_TPP) grid,
    naming the first such point, the state it needs and the grid's range."""
    dtype = np.asarray(db.mu).dtype  # compared as `db.select` will, in the database's precision
    mu, alpha = np.asarray(traj.mu, dtype), np.asarray(traj.alpha_tpp, dtype)
    mu_grid, alpha_grid = np.asarray(db.mu), np.asarray(db.alpha_tpp)
    valid = np.asarray(traj.valid, dtype=bool)
    inside = (mu >= mu_grid[0]) & (mu <= mu_grid[-1]) & (alpha >= alpha_grid[0]) & (alpha <= alpha_grid[-1])
    outside = np.flatnonzero(valid & ~inside)
    if outside.size == 0:
        return
    n = int(outside[0])
    deg = np.rad2deg
    raise ValueError(
        f"traj leaves the sphere database's grid at {outside.size} of {int(valid.sum())} control points, first at "
        f"control point {n} (t = {float(traj.t_s[n]):.1f} s, x = {float(traj.x_ft[n]):.0f} ft, "
        f"airspeed {float(units.ft_s_to_kt(traj.airspeed_ft_s[n])):.1f} kt): it needs mu = {float(mu[n]):.4f}, "
        f"alpha_tpp = {float(deg(alpha[n])):.2f} deg, and the grid holds mu in [{float(mu_grid[0]):.4f}, "
        f"{float(mu_grid[-1]):.4f}], alpha_tpp in [{float(deg(alpha_grid[0])):.2f}, {float(deg(alpha_grid[-1])):.2f}] deg "
        f"(the trajectory spans mu {float(mu[valid].min()):.4f} to {float(mu[valid].max()):.4f}, alpha_tpp "
        f"{float(deg(alpha[valid].min())):.2f} to {float(deg(alpha[valid].max())):.2f} deg); extend the database, "
        "or map with clamp=True to clamp the states onto it"
    )


def _checked_chunk(name: str, value) -> int:
    if not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} = {value!r} must be an integer >= 1")
    return int(value)
