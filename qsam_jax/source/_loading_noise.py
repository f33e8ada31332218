"""The loading noise of compact dipoles at observers: the checked entry points (eq 2.18-2.20).

`loading_noise` (one time grid for all observers, absolute times) and `windowed_loading_noise`
(a window per observer, times relative to each observer, as the radiation sphere needs) check
and lay out their inputs and refuse sources reaching M_r >= 1; the pressure itself is
`_fast_farassat.pressure_at_observers`: the compiled kernel on the CPU, else `_farassat`'s XLA
path (whose module docstring gives the formulation and the resampling).
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._arrays import as_float_arrays
from .._validation import check_finite, check_range, is_concrete
from ._fast_farassat import pressure_at_observers


_SOURCE_NAMES = ("position", "velocity", "acceleration", "force", "force_rate")


def _check_shapes(observers, n_tau, sources):
    if observers.ndim != 2 or observers.shape[1] != 3 or observers.shape[0] == 0:
        raise ValueError(f"observers must have shape (n_obs, 3) with n_obs >= 1, got {observers.shape}")
    expected = (sources[0].shape[0], n_tau, 3)
    for name, value in zip(_SOURCE_NAMES, sources):
        if value.shape != expected:
            raise ValueError(f"{name} must have shape (n_sources, n_tau, 3) = {expected}, got {value.shape}")


def _check_times(name: str, x: Array, *, uniform: bool) -> Array:
    """Refuse a time grid that is not strictly increasing (and, if asked, uniform to 1/10 step)."""
    if x.ndim != 1 or x.size < 3:
        raise ValueError(f"{name} must be a 1-D array of at least 3 times, got shape {x.shape}")
    x = check_finite(name, x)
    concrete = is_concrete(x)
    xp, values = (np, np.asarray(x)) if concrete else (jnp, x)
    step = (values[-1] - values[0]) / (values.size - 1)
    grid = values[0] + step * xp.arange(values.size, dtype=values.dtype)
    # A tenth of a step; the pressure is computed on the exactly uniform grid through the ends.
    off_grid = uniform & (xp.max(xp.abs(values - grid)) > 0.1 * step)
    bad = xp.any(xp.diff(values) <= 0) | off_grid
    message = f"{name} must be strictly increasing" + (" and uniformly spaced" if uniform else "")
    if concrete:
        if bad:
            raise ValueError(message)
        return x
    return eqx.error_if(x, bad, message)


def _refuse_transonic(pressure: Array, min_doppler: Array) -> Array:
    """Refuse a source whose radiation-direction Mach number M_r = 1 - min_doppler reaches 1."""
    messages = [
        f"source {i} reaches a radiation-direction Mach number M_r >= 1 (or sits on an observer): "
        "its reception time t = tau + r/c (eq 2.20) is no longer monotonic"
        for i in range(min_doppler.size)
    ]
    if is_concrete(min_doppler):
        bad = ~(np.asarray(min_doppler) > 0)  # NaN counts as bad
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ValueError(f"{messages[i]}; max M_r = {1.0 - float(min_doppler[i])!r}")
        return pressure
    bad = ~(min_doppler > 0)
    return eqx.branched_error_if(pressure, jnp.any(bad), jnp.argmax(bad), messages)


def loading_noise(
    observer_time: Float[ArrayLike, " n_t"],
    observers: Float[ArrayLike, "n_obs 3"],
    source_time: Float[ArrayLike, " n_tau"],
    position: Float[ArrayLike, "n_sources n_tau 3"],
    velocity: Float[ArrayLike, "n_sources n_tau 3"],
    acceleration: Float[ArrayLike, "n_sources n_tau 3"],
    force: Float[ArrayLike, "n_sources n_tau 3"],
    force_rate: Float[ArrayLike, "n_sources n_tau 3"],
    sound_speed_ft_s: float | Float[ArrayLike, ""] = units.SPEED_OF_SOUND_FT_S,
) -> Float[Array, "n_obs n_t"]:
    """Acoustic pressure of moving compact (point) force dipoles at observers fixed in the medium.

    Farassat's formulation 1A, far- and near-field terms (eq 2.19, with its Doppler factors
    1 / (1 - M_r); formula and sign convention in the module docstring), evaluated by the
    seed's source-time-dominant ("forward-in-time") algorithm:

    1. at each source sample tau_k, the pressure p_k reaching each observer and its reception
       time t_k = tau_k + r_k / c (eq 2.20);
    2. each source's history (t_k, p_k), monotonic in t while M_r < 1, is resampled onto the
       uniform `observer_time` grid by a C^1 cubic Hermite spline with three-point slopes
       (third-order accurate; the seed uses cubic splines);
    3. the sources are summed.

    Observer times outside a source's received span [t_0, t_last) get no contribution from it
    (zero), so choose `observer_time` inside the span of every source that matters. Reception
    times are handled relative to each observer's distance from the origin (module docstring),
    so float32 keeps them to ~1e-5 of an observer step; but `observer_time` itself, given in
    absolute time, carries the float32 rounding of its values (~1e-7 t); `windowed_loading_noise`
    (the radiation sphere's) takes times relative to each observer instead.

    **Arguments:**

    - `observer_time`: uniformly spaced, increasing observer (reception) times, s (the pressure
      is computed on the exactly uniform grid through its first and last values).
    - `observers`: observer positions, ft, fixed in the medium.
    - `source_time`: increasing source times tau at which the source arrays are sampled, s.
    - `position`, `velocity`, `acceleration`: source kinematics, ft, ft/s, ft/s^2.
    - `force`: the force each source exerts on the fluid, lb (minus the blade's airload).
    - `force_rate`: dF/dtau, lb/s.
    - `sound_speed_ft_s`: c, ft/s.

    **Returns:** the acoustic pressure, Pa, at each observer and observer time.

    **Raises:** `ValueError` for bad input (inside `jit`: a `RuntimeError` from
    `equinox.error_if`), in particular naming the first source whose radiation-direction Mach
    number M_r reaches 1 at some observer, where the retarded-time equation has several roots
    and the formulation is singular.
    """
    observer_time, observers, source_time, *sources, sound_speed = as_float_arrays(
        observer_time,
        observers,
        source_time,
        position,
        velocity,
        acceleration,
        force,
        force_rate,
        sound_speed_ft_s,
    )
    observer_time = _check_times("observer_time", observer_time, uniform=True)
    source_time = _check_times("source_time", source_time, uniform=False)
    _check_shapes(observers, source_time.size, sources)
    observers = check_finite("observers", observers)
    sources = tuple(check_finite(name, value) for name, value in zip(_SOURCE_NAMES, sources))
    sound_speed = check_range("sound_speed_ft_s", sound_speed, 0.0, lower_inclusive=False, units="ft/s")
    n_t, n_tau = observer_time.size, source_time.size
    window_step = jnp.broadcast_to((observer_time[-1] - observer_time[0]) / (n_t - 1), observers.shape[:1])
    window_start = observer_time[0] - jnp.linalg.norm(observers, axis=-1) / sound_speed
    source_step = (source_time[-1] - source_time[0]) / (n_tau - 1)
    residual = source_time - (source_time[0] + source_step * jnp.arange(n_tau, dtype=source_time.dtype))
    pressure, min_doppler = pressure_at_observers(
        observers, jnp.zeros_like(observers), window_start, window_step, source_time[0], source_step, residual,
        tuple(sources), sound_speed, n_t=n_t,
    )
    return _refuse_transonic(pressure, min_doppler)


def windowed_loading_noise(
    window_start: Float[Array, " n_obs"],
    window_step: Float[Array, " n_obs"],
    n_t: int,
    observers: Float[Array, "n_obs 3"],
    reference: Float[Array, "n_obs 3"],
    source_time_start: Float[ArrayLike, ""],
    source_time_step: Float[ArrayLike, ""],
    position: Float[Array, "n_sources n_tau 3"],
    velocity: Float[Array, "n_sources n_tau 3"],
    acceleration: Float[Array, "n_sources n_tau 3"],
    force: Float[Array, "n_sources n_tau 3"],
    force_rate: Float[Array, "n_sources n_tau 3"],
    sound_speed_ft_s: Float[ArrayLike, ""],
) -> Float[Array, "n_obs n_t"]:
    """`loading_noise` on per-observer windows, with times relative to each observer.

    Observer o hears t = window_start[o] + |observers[o] - reference[o]| / c + j window_step[o],
    j < n_t; the sources are sampled at the uniform times source_time_start + k
    source_time_step. The same formulation and cubic spline as `loading_noise`. Inputs are not
    checked (the caller builds them); inside `jit` a source reaching M_r >= 1 raises a
    `RuntimeError` as in `loading_noise`.
    """
    dtype = window_step.dtype
    sound_speed = jnp.asarray(sound_speed_ft_s, dtype)
    n_tau = position.shape[1]
    pressure, min_doppler = pressure_at_observers(
        observers, reference, window_start, window_step, jnp.asarray(source_time_start, dtype),
        jnp.asarray(source_time_step, dtype), jnp.zeros(n_tau, dtype),
        (position, velocity, acceleration, force, force_rate), sound_speed, n_t=n_t,
    )
    return _refuse_transonic(pressure, min_doppler)
