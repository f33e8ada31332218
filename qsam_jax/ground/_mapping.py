"""Mapping a trajectory's radiation spheres to ground observers: the Ground Noise module of Appendix C.

For each control point (trajectory element) n and ground observer i (Fig C.9, C.10, C.13):

1. select the element's sphere at its state (mu, alpha_TPP) from the database;
2. centre it at the control point, rotate it by theta_TPP = gamma_a + alpha_TPP about its y
   axis (eq C.4), and, with wind, let it drift with the air mass (the acoustic bubble of
   section 5.3.1) until it meets the observer;
3. read the band levels where the ray leaves the sphere (eq C.5), interpolating in energy;
4. spread them from the sphere radius (eq C.6), absorb them over the ray (eq C.7) at the
   medium frequency, Doppler-shift the band centres for the medium's motion, A-weight at the
   shifted frequency, and sum the bands: SLA_n at observer i;
5. note the arrival time (eq C.8) and the spread Delta t_n of the element's arrival times
   (eq D.2), and accumulate the exposure 10^(SLA_n/10) Delta t_n into SEL (eq 5.5);
6. average SEL over the plane on an energy basis: SEL_av (eq 5.6, C.9).
"""

from __future__ import annotations


import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jax.custom_derivatives import SymbolicZero
from jaxtyping import Array, Float

from .. import units
from .._validation import check_choice, check_finite, check_range, is_concrete, refuse_if
from ..atmosphere import absorption_db_per_ft
from ..spheres import _select
from ..trajectory import Trajectory
from ._geometry import (
    air_mass_ray,
    arrival_time,
    bubble_radius,
    doppler_factor,
    reception_duration,
    sphere_angles,
    sphere_axes,
    tip_path_plane_tilt,
)
from ._histories import resample_cubic
from ._metrics import area_average_db, sound_exposure_level
from ._observers import AbstractObservers
from . import _fast_ray
from ._adjoint import ray_cotangents, ray_geometry
from ._ray import _DB, Weighting, band_weighting, pairs, received_band_sum

WEIGHTINGS = ("A", "Z")
EXPOSURES = ("arrival-spread", "revolution")
# Band centres the absorption model takes: ISO 9613-1's 50 Hz to 10 kHz nominal bands, to their
# outer band edges (1/6 octave beyond the nominal centres).
ABSORPTION_BANDS_HZ = (50.0 * 2.0 ** (-1 / 6), 10000.0 * 2.0 ** (1 / 6))


class GroundNoise(eqx.Module):
    """The ground noise of a trajectory at a set of observers.

    - `sel_db` (n_obs,): SEL at each observer (eq 5.5), dB (dBA for A-weighting) re 1 s.
    - `sel_av_db` (): the area-averaged SEL_av (eq 5.6, C.9).
    - `level_db` (n_obs, n_t): SLA time histories on `time_s` (n_t,), the common uniform
      grid spanning every arrival (Appendix C); -inf where nothing has arrived yet or any
      more. `None` when `map_noise` ran with `n_time=None`.
    - `arrival_time_s`, `element_level_db` (n_obs, n_cp): each element's arrival time t_obs
      (eq C.8) and level SLA_n at each observer, the raw series the histories interpolate
      (invalid elements included, to be masked with `traj.valid`); `None` with `n_time=None`.
    - `observers`: the observers mapped to; `observers.grid(sel_db)` lays a plane out as
      (n_x, n_y).
    - `weighting`: `"A"` or `"Z"`.
    """

    sel_db: Float[Array, " n_obs"]
    sel_av_db: Float[Array, ""]
    level_db: Float[Array, "n_obs n_t"] | None
    time_s: Float[Array, " n_t"] | None
    arrival_time_s: Float[Array, "n_obs n_cp"] | None
    element_level_db: Float[Array, "n_obs n_cp"] | None
    observers: AbstractObservers
    weighting: str = eqx.field(static=True)

    def to_dataset(self) -> xr.Dataset:
        """The results as an `xarray.Dataset` over `"observer"` (and `"time"`, `"control_point"`).

        Observer positions are the `x_ft`, `y_ft`, `z_ft` coordinates; every variable carries
        `units` and `long_name`.
        """
        unit = "dBA" if self.weighting == "A" else "dB"
        points = np.asarray(self.observers.points)
        coords = {f"{axis}_ft": ("observer", points[:, k], {"units": "ft"}) for k, axis in enumerate("xyz")}
        data = {
            "sel_db": (
                "observer", np.asarray(self.sel_db), {"units": unit, "long_name": "sound exposure level (eq 5.5)"}
            ),
            "sel_av_db": ((), np.asarray(self.sel_av_db), {"units": unit, "long_name": "area-averaged SEL (eq 5.6)"}),
        }
        if self.level_db is not None:
            coords["time_s"] = ("time", np.asarray(self.time_s), {"units": "s"})
            data["level_db"] = (
                ("observer", "time"), np.asarray(self.level_db), {"units": unit, "long_name": "SLA time history"}
            )
            data["arrival_time_s"] = (
                ("observer", "control_point"), np.asarray(self.arrival_time_s),
                {"units": "s", "long_name": "arrival time of each element (eq C.8)"},
            )
            data["element_level_db"] = (
                ("observer", "control_point"), np.asarray(self.element_level_db),
                {"units": unit, "long_name": "level SLA_n of each element"},
            )
        attrs = {"title": "qsam_jax ground noise (Appendix C)", "weighting": self.weighting}
        return xr.Dataset(data, coords=coords, attrs=attrs)


class _Sources(eqx.Module):
    """What the mapping needs of each trajectory element (leading axis: element)."""

    centre: Float[Array, "*n 3"]
    axes: Float[Array, "*n 3 3"]
    source_time_s: Float[Array, "*n"]
    duration_s: Float[Array, "*n"]
    half_flight: Float[Array, "*n 3"]
    mu: Float[Array, "*n"]
    alpha_tpp: Float[Array, "*n"]
    weight: Float[Array, "*n"]  # 1 for a valid element, 0 for one that adds nothing (padding)


def _sources(traj: Trajectory, dtype) -> _Sources:
    """The elements of `traj` in `dtype`: sphere centres and axes (eq C.4), half flights (eq C.1)."""
    cast = lambda a: jnp.asarray(a, dtype=dtype)  # noqa: E731
    gamma, duration = cast(traj.gamma), cast(traj.duration_s)
    # Ground velocity direction of a helicopter flying toward -x (eq C.1 with psi_v = 180 deg).
    heading = jnp.stack([-jnp.cos(gamma), jnp.zeros_like(gamma), jnp.sin(gamma)], axis=-1)
    return _Sources(
        centre=jnp.stack([cast(traj.x_ft), cast(traj.y_ft), cast(traj.z_ft)], axis=-1),
        axes=jax.vmap(sphere_axes)(tip_path_plane_tilt(cast(traj.gamma_air), cast(traj.alpha_tpp))),
        source_time_s=cast(traj.t_s),
        duration_s=duration,
        half_flight=(0.5 * duration * cast(traj.groundspeed_ft_s))[:, None] * heading,
        mu=cast(traj.mu),
        alpha_tpp=cast(traj.alpha_tpp),
        weight=traj.valid.astype(dtype),
    )


class _Propagation(eqx.Module):
    """The medium and the sphere grid shared by every ray."""

    wind_mach: Float[Array, "3"]
    sound_speed_ft_s: Float[Array, ""]
    radius_ft: Float[Array, ""]
    psi0: Float[Array, ""]
    theta: Float[Array, " n_theta"]
    absorption_db_per_ft: Float[Array, " n_band"]
    weighting: Weighting
    exposure: str = eqx.field(static=True)


def _propagation(
    db, traj: Trajectory, absorption, sound_speed, weighting: str, doppler: bool, exposure: str
) -> _Propagation:
    """The medium and sphere grid in the trajectory's dtype: a headwind (> 0) moves the air
    toward +x (section 5.3.1)."""
    dtype = traj.x_ft.dtype
    wind_mach = traj.wind_ft_s / sound_speed
    zero = jnp.zeros_like(wind_mach)
    band_hz = jnp.asarray(db.band_hz)
    return _Propagation(
        wind_mach=jnp.stack([wind_mach, zero, zero]).astype(dtype),
        sound_speed_ft_s=jnp.asarray(sound_speed, dtype=dtype),
        radius_ft=jnp.asarray(db.radius_ft, dtype=dtype),
        psi0=jnp.asarray(db.psi[0], dtype=dtype),
        theta=jnp.asarray(db.theta, dtype=dtype),
        absorption_db_per_ft=jnp.asarray(absorption, dtype=dtype),
        weighting=band_weighting(weighting, band_hz, doppler, dtype),
        exposure=exposure,
    )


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


def _received(
    observer: Float[Array, "3"], source: _Sources, energy: Float[Array, "n_psi n_theta n_band"], path: _Propagation
) -> tuple[Float[Array, ""], Float[Array, ""], Float[Array, ""]]:
    """(10^(SLA_n/10), t_obs, Delta t_n) of one element at one observer (steps 2-5 above);
    `_adjoint.ray_vjp` is its derivative."""
    ray = observer - source.centre
    rho = bubble_radius(ray, path.wind_mach)
    ray_air = air_mass_ray(ray, path.wind_mach, rho)
    psi, theta = sphere_angles(source.axes @ ray_air)
    # Spreading (eq C.6) on the sum, as an energy factor (R_s / rho)^2; absorption and weighting per band.
    doppler = doppler_factor(path.wind_mach, ray_air, rho)
    received = (path.radius_ft / rho) ** 2 * received_band_sum(
        energy, path.psi0, path.theta, psi, theta, rho, doppler, path.absorption_db_per_ft, path.weighting
    )
    if path.exposure == "revolution":
        spread = source.duration_s
    else:
        spread = reception_duration(ray, source.half_flight, source.duration_s, path.wind_mach, path.sound_speed_ft_s)
    return received, arrival_time(source.source_time_s, rho, path.sound_speed_ft_s), spread


class _Database(eqx.Module):
    """The sphere database as the mapping reads it: every stored sphere in energy, the grid."""

    table: Float[Array, "n_mu n_alpha n_psi n_theta n_band"]
    mu: Float[Array, " n_mu"]
    alpha_tpp: Float[Array, " n_alpha"]
    present: Float[Array, "n_mu n_alpha"]  # 1 where complete (a float, to pass through custom_vjp)
    drag_coefficient: Float[Array, ""]

    def select(self, chunk: _Sources):
        """(energies, d energies / d (mu, alpha_TPP)) of the spheres of `chunk`'s elements."""
        energy, d_state, _, _ = _select.select_energy(
            self.mu, self.alpha_tpp, self.table, self.present > 0, self.drag_coefficient, chunk.mu, chunk.alpha_tpp,
            method="bilinear", clamp=True,
        )
        return energy, d_state


def _exposure_primal(histories: bool, points, chunks: _Sources, db: _Database, path: _Propagation):
    """The exposure sum_n 10^(SLA_n/10) Delta t_n (n_batches, observer_chunk) at the observer
    batches `points` (n_batches, observer_chunk, 3) of the element chunks `chunks` (leading axis:
    chunk), and with `histories` each ray's 10^(SLA_n/10) and t_obs (n_steps, n_batches,
    observer_chunk, element_chunk)."""
    at = pairs(_received, "oees")

    def step(total, chunk: _Sources):
        energy, _ = db.select(chunk)

        def batch(observers):
            received, arrival, spread = at(observers, chunk, energy, path)
            return (jnp.sum(chunk.weight * received * spread, axis=1), received, arrival)

        dose, received, arrival = jax.lax.map(batch, points)
        return total + dose, (received, arrival) if histories else None

    dose, series = jax.lax.scan(step, jnp.zeros(points.shape[:2], points.dtype), chunks)
    return (dose, *series) if histories else (dose,)


# Reverse mode by hand (`_exposure_bwd`): autodiff of the ray linearised per band and kept (or
# recomputed under nested checkpoints, as before) cost 5-7x the forward pass.
_exposure = jax.custom_vjp(_exposure_primal, nondiff_argnums=(0,))


def _exposure_fwd(histories, points, chunks, db, path):
    primal = lambda tree: jax.tree.map(lambda p: p.value, tree, is_leaf=_is_primal)  # noqa: E731
    # Which inputs are differentiated: a static mark (None or ()) in the residuals' structure.
    marks = jax.tree.map(lambda p: () if p.perturbed else None, (points, chunks, db, path), is_leaf=_is_primal)
    args = tuple(map(primal, (points, chunks, db, path)))
    return _exposure_primal(histories, *args), (args, marks)


def _is_primal(x) -> bool:
    return isinstance(x, jax.custom_derivatives.CustomVJPPrimal)


def _perturbed(marks) -> bool:
    return any(m is not None for m in jax.tree.leaves(marks, is_leaf=lambda m: m is None or m == ()))


def _exposure_bwd(histories, residuals, cotangents):
    """Every input's cotangent in one pass over the rays: per element chunk, the spheres are
    selected again (with their derivatives in the state), every observer batch's rays are
    recomputed once (`ray_geometry`), the band sum's partials of all of them are summed over the
    bands with the value in one call (`_fast_ray.band_sum_partials`: the compiled kernel where
    it runs), and each batch's cotangents follow (`ray_cotangents`; together `ray_vjp`). Memory:
    ~24 numbers a ray of one element chunk (every observer x `element_chunk`), nothing of size
    observers x all elements."""
    (points, chunks, db, path), marks = residuals
    zero = lambda c, like: jnp.zeros_like(like) if isinstance(c, SymbolicZero) else c  # noqa: E731
    dose_ct = zero(cotangents[0], jnp.zeros(points.shape[:2], points.dtype))
    n_steps, element_chunk = chunks.weight.shape
    series_shape = (n_steps, *points.shape[:2], element_chunk)
    if histories:
        received_ct, arrival_ct = (zero(c, jnp.zeros(series_shape, points.dtype)) for c in cotangents[1:])
    else:
        received_ct = arrival_ct = jnp.zeros(series_shape[:1] + (0,), points.dtype)
    table_marks, path_marks = marks[2].table, marks[3]
    sphere_data = table_marks is not None
    band_constants = _perturbed((path_marks.absorption_db_per_ft, path_marks.weighting))
    for name, mark in (("the sphere grid's psi", path_marks.psi0), ("the sphere grid's theta", path_marks.theta),
                       ("db.mu", marks[2].mu), ("db.alpha_tpp", marks[2].alpha_tpp),
                       ("the drag coefficient", marks[2].drag_coefficient)):
        if mark is not None:
            raise NotImplementedError(f"differentiating the ground mapping with respect to {name} is not supported")
    geometry_at = pairs(ray_geometry, "oees")
    cotangents_at = pairs(ray_cotangents, "ppeeesppp")

    def shared_zeros(**more):
        """Zero sums of the cotangents shared by every ray (the medium's; the band constants' and
        the sphere data's, named by `more`, where they are differentiated)."""
        zeros = {"wind_mach": path.wind_mach, "sound_speed_ft_s": path.sound_speed_ft_s, "radius_ft": path.radius_ft}
        if sphere_data or band_constants:
            zeros.update(absorption_db_per_ft=path.absorption_db_per_ft, weighting=path.weighting, **more)
        return jax.tree.map(jnp.zeros_like, zeros)

    read = pairs(
        lambda energy, psi, theta, rho, doppler, coefficient, weighting: received_band_sum(
            energy, path.psi0, path.theta, psi, theta, rho, doppler, coefficient, weighting
        ),
        "epppp" + "ss",
    )

    def step(totals, xs):
        chunk, received_bar, arrival_bar = xs
        energy, d_state = db.select(chunk)
        # Every observer batch's rays, then their band sums' partials at once (one kernel call).
        geometry = jax.lax.map(lambda observers: geometry_at(observers, chunk.centre, chunk.axes, path), points)
        bands = _fast_ray.band_sum_partials(
            energy, d_state, path.psi0, path.theta, geometry.psi, geometry.theta, geometry.rho, geometry.doppler,
            path.absorption_db_per_ft, path.weighting,
        )

        def batch(sums, ys):
            dose_bar, received_b, arrival_b, geometry, band = ys
            exposure_bar = dose_bar[:, None] * chunk.weight[None, :]
            if not histories:
                received_b = arrival_b = jnp.zeros_like(exposure_bar)
            bars = cotangents_at(geometry, band, chunk.axes, chunk.duration_s, chunk.half_flight, path, exposure_bar,
                                 received_b, arrival_b)
            element = {k: jnp.sum(bars[k], axis=0) for k in ("ray", "axes", "duration_s", "half_flight", "state",
                                                               "source_time_s")}
            shared = {k: jnp.sum(bars[k], axis=(0, 1)) for k in ("wind_mach", "sound_speed_ft_s", "radius_ft")}
            if sphere_data or band_constants:
                inputs = (bars["psi"], bars["theta"], bars["rho"], bars["doppler"])
                _, pull = jax.vjp(lambda e, c, w: read(e, *inputs, c, w), energy, path.absorption_db_per_ft,
                                  path.weighting)
                shared["energy"], shared["absorption_db_per_ft"], shared["weighting"] = pull(bars["band_sum"])
            sums = jax.tree.map(jnp.add, sums, (element, shared))
            return sums, jnp.sum(bars["ray"], axis=1)

        zeros = (
            {"ray": jnp.zeros_like(chunk.centre), "axes": jnp.zeros_like(chunk.axes),
             "duration_s": jnp.zeros_like(chunk.duration_s), "half_flight": jnp.zeros_like(chunk.half_flight),
             "state": jnp.zeros((element_chunk, 2), points.dtype), "source_time_s": jnp.zeros_like(chunk.duration_s)},
            shared_zeros(energy=energy),
        )
        ys = (dose_ct, received_bar, arrival_bar) if histories else (dose_ct, dose_ct, dose_ct)
        ys = (*ys, geometry, bands)
        (element, shared), observer_bar = jax.lax.scan(batch, zeros, ys)
        if sphere_data:
            _, pull = jax.vjp(lambda t: eqx.tree_at(lambda d: d.table, db, t).select(chunk)[0], db.table)
            shared["table"] = pull(shared.pop("energy"))[0]
        else:
            shared.pop("energy", None)
        totals = jax.tree.map(jnp.add, totals, (observer_bar, shared))
        return totals, element

    xs = (chunks, received_ct, arrival_ct)
    totals = shared_zeros(table=db.table) if sphere_data else shared_zeros()
    (observer_bar, shared), element = jax.lax.scan(step, (jnp.zeros_like(points), totals), xs)
    chunks_bar = _Sources(
        centre=-element["ray"], axes=element["axes"], source_time_s=element["source_time_s"],
        duration_s=element["duration_s"], half_flight=element["half_flight"], mu=element["state"][..., 0],
        alpha_tpp=element["state"][..., 1], weight=jnp.zeros_like(chunks.weight),
    )
    db_bar = jax.tree.map(jnp.zeros_like, db)
    if sphere_data:
        db_bar = eqx.tree_at(lambda d: d.table, db_bar, shared["table"])
    path_bar = jax.tree.map(jnp.zeros_like, path)
    path_bar = eqx.tree_at(
        lambda p: (p.wind_mach, p.sound_speed_ft_s, p.radius_ft), path_bar,
        (shared["wind_mach"], shared["sound_speed_ft_s"], shared["radius_ft"]),
    )
    if band_constants:
        path_bar = eqx.tree_at(lambda p: (p.absorption_db_per_ft, p.weighting), path_bar,
                               (shared["absorption_db_per_ft"], shared["weighting"]))
    return observer_bar, chunks_bar, db_bar, path_bar


_exposure.defvjp(_exposure_fwd, _exposure_bwd, symbolic_zeros=True)


def _padded(tree, size: int):
    """Leaves padded along their leading axis to `size` with copies of their last entry (which
    keeps padding finite, so it cannot poison a sum or a gradient)."""
    return jax.tree.map(lambda a: jnp.concatenate([a, jnp.repeat(a[-1:], size - a.shape[0], axis=0)]), tree)


def _split(tree, n_chunks: int):
    """Leaves reshaped from (n, ...) to (n_chunks, n / n_chunks, ...)."""
    return jax.tree.map(lambda a: a.reshape(n_chunks, -1, *a.shape[1:]), tree)


@eqx.filter_jit
def _map(
    db,
    traj: Trajectory,
    obs: AbstractObservers,
    points: Float[Array, "n_obs 3"],
    area_weights: Float[Array, " n_obs"],
    absorption: Float[Array, " n_band"],
    sound_speed: Float[Array, ""],
    *,
    weighting: str,
    doppler: bool,
    exposure: str,
    clamp: bool,
    n_time: int | None,
    observer_chunk: int,
    element_chunk: int,
) -> GroundNoise:
    """The checked computation of `map_noise` (`points`, `area_weights`: `obs`'s, checked and
    cast to the trajectory's dtype); the keyword arguments are static."""
    dtype = traj.x_ft.dtype
    path = _propagation(db, traj, absorption, sound_speed, weighting, doppler, exposure)
    sources = _sources(traj, dtype)
    valid = traj.valid
    n_obs, n_cp = points.shape[0], valid.size
    element_chunk, observer_chunk = min(element_chunk, n_cp), min(observer_chunk, n_obs)
    n_steps, n_batches = -(-n_cp // element_chunk), -(-n_obs // observer_chunk)
    mu = _state_in_grid("traj.mu", sources.mu, db.mu, valid, clamp=clamp)
    alpha = _state_in_grid("traj.alpha_tpp", sources.alpha_tpp, db.alpha_tpp, valid, clamp=clamp, units="rad")
    stencil = _select.bilinear(db.mu.astype(dtype), db.alpha_tpp.astype(dtype), mu, alpha)
    missing = jnp.any(~db.complete[stencil.mu_index, stencil.alpha_index] & (stencil.weight > 0) & valid[:, None])
    mu = refuse_if(mu, missing, "traj needs spheres that the sphere database does not have (complete is False "
                   "there: an unfinished build)")
    sources = eqx.tree_at(lambda s: (s.mu, s.alpha_tpp), sources, (mu, alpha))
    # Padding elements (copies of the last) carry no weight, padding observers are dropped.
    chunks = _split(_padded(sources, n_steps * element_chunk), n_steps)
    chunks = eqx.tree_at(lambda s: s.weight, chunks, chunks.weight * (jnp.arange(n_steps * element_chunk) < n_cp
                                                                     ).reshape(n_steps, -1).astype(dtype))
    batches = _split(_padded(points, n_batches * observer_chunk), n_batches)
    histories = n_time is not None
    # Every stored sphere in energy, once; the selection sums four of them per element.
    spheres = _Database(
        table=_select.energy_table(db.spl_db.astype(dtype), db.complete), mu=db.mu.astype(dtype),
        alpha_tpp=db.alpha_tpp.astype(dtype), present=db.complete.astype(dtype),
        drag_coefficient=jnp.asarray(db.drag_coefficient, dtype),
    )
    out = _exposure(histories, batches, chunks, spheres, path)
    sel = sound_exposure_level(out[0].reshape(-1)[:n_obs])
    result = dict(sel_db=sel, sel_av_db=area_average_db(sel, area_weights), observers=obs, weighting=weighting)
    if not histories:
        return GroundNoise(**result, level_db=None, time_s=None, arrival_time_s=None, element_level_db=None)

    def by_observer(a):  # (n_steps, n_batches, observer_chunk, element_chunk) -> (n_obs, n_cp)
        return jnp.transpose(a, (1, 2, 0, 3)).reshape(n_batches * observer_chunk, -1)[:n_obs, :n_cp]

    received, arrival = map(by_observer, out[1:])
    time_s = jnp.linspace(
        jnp.min(jnp.where(valid, arrival, jnp.inf)), jnp.max(jnp.where(valid, arrival, -jnp.inf)), n_time, dtype=dtype
    )
    level = _DB * jnp.log(received)
    resampled = jax.vmap(resample_cubic, in_axes=(0, 0, None, None))(arrival, level, valid, time_s)
    return GroundNoise(**result, level_db=resampled, time_s=time_s, arrival_time_s=arrival, element_level_db=level)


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


def map_noise(
    db,
    traj: Trajectory,
    obs: AbstractObservers,
    *,
    weighting: str = "A",
    absorption: bool = True,
    temperature_c=15.0,
    relative_humidity=40.0,
    pressure_kpa=units.STANDARD_PRESSURE_KPA,
    sound_speed_ft_s=units.SPEED_OF_SOUND_FT_S,
    exposure: str = "arrival-spread",
    n_time: int | None = 512,
    clamp: bool = False,
    observer_chunk: int = 256,
    element_chunk: int = 16,
) -> GroundNoise:
    """The ground noise of a trajectory: SEL at each observer, SEL_av, SLA time histories.

    **Arguments:**

    - `db`: a sphere database (`qsam_jax.spheres.SphereDatabase`): band SPL on spheres of
      radius `db.radius_ft` over (psi, theta), selected at each element's (mu, alpha_TPP).
    - `traj`: the `Trajectory` (one element per rotor revolution).
    - `obs`: the observers, an `ObserverPlane` or `observers(...)`.
    - `weighting`: `"A"` (IEC 61672-1) or `"Z"` (none).
    - `absorption`: apply ISO 9613-1 / ANSI S1.26 absorption (eq C.7) at `temperature_c`,
      `relative_humidity` (%) and `pressure_kpa`.
    - `sound_speed_ft_s`: a0 for the arrival times and the bubble (the seed's 1125 ft/s).
    - `exposure`: Delta t_n of each element at each observer: `"arrival-spread"`, the spread
      of its arrival times (eq D.2, ~ duration (1 - M_r)), or `"revolution"`, the element's
      own duration (one rotor period, eq 5.5's choice; shorter for a segment's shortened
      first element).
    - `n_time`: points of the common time grid of the histories; `None` skips the histories
      (what an objective and its gradient want: no (n_obs, n_cp) array is then built).
    - `clamp`: let `db.select` clamp states outside its grid instead of refusing them.
    - `observer_chunk`, `element_chunk`: tile sizes of the computation (memory and speed
      only; the results do not depend on them beyond rounding).

    **Returns:** a `GroundNoise`, in the trajectory's float dtype (a float32 trajectory maps
    in float32; the sphere data and observers are cast to it).

    **Cost:** observers x elements x bands work, in chunks. Reverse mode (`jax.grad`) uses a
    hand-written derivative (`_adjoint.ray_vjp`): the backward pass selects each chunk's
    spheres again and recomputes each ray once, with every partial derivative summed over the
    bands in the same pass (on the CPU by a compiled kernel, `_band_sum_kernel.cc`, built on
    first use as the sphere kernels are; the XLA path without a compiler or with
    ``QSAM_JAX_NO_NATIVE=1``), so its memory does not grow with the number of elements: it
    keeps ~24 numbers for each ray of one element chunk, 24 x n_obs x `element_chunk` x the
    dtype's size (17 MB in float32 for the default plane; 0.6 GB peak for it and a 150-element
    approach with 24 bands, float64). Forward mode (`jax.jvp`,
    `jax.jacfwd`) is not supported; second derivatives neither.

    **Semantics** (our reading where the seed is silent):

    - The sphere of element n is centred at its control point and rotated by
      gamma_a + alpha_TPP (eq C.4; gamma_a = gamma without wind). Interpolation on the sphere
      is bilinear in energy, periodic in psi and clamped at the sphere's elevation limits.
    - Wind (`traj.wind_ft_s`, > 0 a headwind): the helicopter flies toward -x, so a headwind
      moves the air mass toward +x at V_w. The sphere drifts with it: the ray is from the
      bubble's centre at the time it meets the observer, |r_o - (r_h + V_w t)| = a0 t, and
      spreading and absorption act over its radius a0 t. Band centres reach the observer at
      f (1 + M_w . n) (n the ray in the air mass); absorption uses the medium frequency f,
      the A-weighting the shifted one.
    - SLA_n = 10 log10 sum_b 10^((SPL_b + spreading + absorption_b + weighting_b)/10);
      SEL = 10 log10(sum_n 10^(SLA_n/10) Delta t_n / 1 s) over valid elements (eq 5.5);
      SEL_av weighs each observer by `obs.area_weights` (eq 5.6).
    - Histories: each observer's SLA_n at its arrival times t_obs,n (eq C.8), interpolated by
      a cubic Hermite onto `n_time` uniform times spanning all arrivals.

    Inputs are checked before the mapping starts; a bad one raises a ValueError that names
    it (under `jit`, an `equinox` runtime error).
    """
    check_choice("weighting", weighting, WEIGHTINGS)
    check_choice("exposure", exposure, EXPOSURES)
    if not isinstance(traj, Trajectory):
        raise TypeError(f"traj = {traj!r} is not a qsam_jax.trajectory.Trajectory")
    if not isinstance(obs, AbstractObservers):
        raise TypeError(f"obs = {obs!r} is not an ObserverPlane or observers(...)")
    db.check_mu_alpha_only("map_noise")  # the elements' states have no C_T or M_H
    if n_time is not None and (not isinstance(n_time, (int, np.integer)) or n_time < 2):
        raise ValueError(f"n_time = {n_time!r} must be an integer >= 2, or None to skip the time histories")
    observer_chunk = _checked_chunk("observer_chunk", observer_chunk)
    element_chunk = _checked_chunk("element_chunk", element_chunk)
    dtype = traj.x_ft.dtype
    sound_speed = check_range("sound_speed_ft_s", sound_speed_ft_s, 0.0, None, lower_inclusive=False, units="ft/s")
    band_hz = check_range("db.band_hz", db.band_hz, 0.0, None, lower_inclusive=False, units="Hz")
    if absorption:
        coefficients = absorption_db_per_ft(band_hz, temperature_c, relative_humidity, pressure_kpa)
    else:
        coefficients = np.zeros(np.shape(band_hz))
    if absorption and is_concrete(band_hz):  # band centres are coordinates: concrete but for a db made in jit
        _check_absorption_bands(band_hz)
    if not clamp and is_concrete((db.mu, db.alpha_tpp, traj)):
        _check_states_in_grid(db, traj)  # db.select refuses these too, but only once the mapping runs
    needed = 1 if n_time is None else 2
    points, weights = jnp.asarray(obs.points, dtype=dtype), jnp.asarray(obs.area_weights, dtype=dtype)
    if is_concrete(traj):
        _check_wind_below_airspeed(traj)
    gale, overtaken, few, fast, low, weightless = _refusals(
        traj, points, weights, jnp.asarray(sound_speed, dtype=dtype), needed
    )
    for bad, message in (
        (gale, "traj.wind_ft_s: the wind must be subsonic (the bubble must outrun it)"),
        (overtaken, "traj.wind_ft_s: the wind must be slower than the airspeed at every control point"),
        (few, f"traj has fewer than {needed} valid elements (the time histories need two; n_time=None skips them)"),
        (fast, "traj: an element flies at or above the speed of sound (eq C.8, D.2 need M < 1)"),
        (low, "traj: a control point is at or below an observer's height; the rays need the helicopter above them"),
    ):
        points = refuse_if(points, bad, message)
    weights = refuse_if(weights, weightless, "obs.area_weights sum to zero")
    # Concretely calm air cannot shift a frequency: the weighting is then one value per band.
    doppler = weighting == "A" and not (is_concrete(traj.wind_ft_s) and float(traj.wind_ft_s) == 0.0)
    return _map(
        db, traj, obs, points, weights, coefficients, jnp.asarray(sound_speed, dtype=dtype),
        weighting=weighting, doppler=doppler, exposure=exposure, clamp=clamp, n_time=n_time,
        observer_chunk=observer_chunk, element_chunk=element_chunk,
    )
