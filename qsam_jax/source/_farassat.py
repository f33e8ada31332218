"""Loading noise of compact dipoles in motion: Farassat's formulation 1A (eq 2.18-2.20).

A point force F(tau) exerted *on the fluid* at y(tau), moving with Mach vector M = v / c,
is heard by an observer x fixed in the medium at the reception time (eq 2.20)

    t = tau + r / c,        r = |x - y(tau)|,  r_hat = (x - y) / r,  M_r = M . r_hat,

with the acoustic pressure (eq 2.19; F_r = F . r_hat, Fdot = dF/dtau, Mdot_r = r_hat . dM/dtau)

    p'(x, t) = 1 / (4 pi) * [ (Fdot_r + F_r Mdot_r / (1 - M_r)) / (c r (1 - M_r)^2)
                              + (F_r (1 - M^2) / (1 - M_r) - F . M) / (r^2 (1 - M_r)^2) ]_tau.

The first term is the far field (1/r), the second the near field (1/r^2); the powers of the
retarded-time Doppler factor 1 / (1 - M_r) come from dt/dtau = 1 - M_r. Rearranged, this is
Farassat's formulation 1A for a compact source,
4 pi p' = [Fdot_r / (c r (1-M_r)^2) + F_r (r Mdot_r + c (M_r - M^2)) / (c r^2 (1-M_r)^3)
+ (F_r - F . M) / (r^2 (1-M_r)^2)].

Notes on the seed's eq 2.19: it is written for F the aerodynamic force on the blade, hence its
leading minus sign (the force on the fluid is -F); and its dM_r/dtau must be read as
r_hat . dM/dtau (r_hat held fixed), since the total derivative of M_r would add
c (M_r^2 - M^2) / r and no longer be formulation 1A.

**Resampling** (forward in time, section 2.2.1). Each source's history (t_k, p_k) is
interpolated onto the observer's uniform time grid t_j = t_0 + j dt by the C^1 cubic Hermite
spline with three-point slopes. Everything is done in units of the observer step, relative to
the observer: the knot k sits at the fractional grid position

    q_k = (tau_k + (r_k - r_ref) / c - (t_0 - r_ref / c)) / dt,    r_ref = |x - y_ref|,

with r_k - r_ref = (y_ref - y_k) . (2 x - y_k - y_ref) / (r_k + r_ref) free of cancellation and
tau_k = tau_0 + k dtau split so that k dtau / dt is exact (`_knot_grid`). A distant observer's
t ~ r / c is large against the step (0.49 s at 25 R against 30 us), so absolute times in float32
carry rounding noise of ~1e-3 of a step: it costs the weak bands tens of dB. Relative positions
keep ~1e-5 of a step. Each knot is stored as an integer grid index c_k = ceil(q_k) and the
offset delta_k = c_k - q_k in [0, 1).

Each target's interval is found by counting (a histogram of the c_k and its cumulative sum), the
interval's grid index, offset and cubic read there (as one packed table row where observer
samples outnumber knots, `_resample`) and evaluated.

This module is the XLA path, `xla_pressure_at_observers`. Above it, `_fast_farassat` compiles
the same arithmetic from C++ (a sequential merge instead of the counting; float64 equal to this
path to ~1e-13) and falls back to this path (no compiler, `QSAM_JAX_NO_NATIVE=1`, another
backend), which is also its reverse mode; above both, `_loading_noise` holds the checked
functions that call it, `loading_noise` and `windowed_loading_noise`.
"""

from __future__ import annotations

import functools as ft

import jax
import jax.numpy as jnp
from jax import lax
from jaxtyping import Array

from .. import units
from .._arrays import split_evenly
from ._arrays import dot

PA_PER_PSF = 1.0 / (units.LB_PER_N * units.M_PER_FT**2)
"""Pascals per lb/ft^2 (47.880258...)."""

# Most observers handled together (one batch) in the loop over observers: bounds the (observers x
# source samples) intermediates of one source to a few MB, however many observers there are.
_OBSERVER_BATCH = 32


def _dipole_pressure(observer, reference, position, mach, mach_rate, force, force_rate, sound_speed):
    """Eq 2.19 and 2.20 for sources seen by one observer, at every source sample.

    Vectors are (x, y, z) component tuples of (..., n_tau) arrays (`observer`, `reference`:
    broadcastable); `mach` is v / c and `mach_rate` dM/dtau = a / c. Returns the pressure
    (lb/ft^2), r - r_ref (ft, r_ref = |observer - reference|) and 1 - M_r.
    """
    # One rsqrt and one division per sample: they, not the multiplications, bound this kernel.
    separation = tuple(x - y for x, y in zip(observer, position))
    distance_squared = dot(separation, separation)
    inverse_distance = lax.rsqrt(distance_squared)
    radiation = tuple(s * inverse_distance for s in separation)
    doppler = 1.0 - dot(mach, radiation)
    amplification = 1.0 / doppler
    force_r = dot(force, radiation)
    far = (dot(force_rate, radiation) + force_r * dot(mach_rate, radiation) * amplification) / sound_speed
    near = (force_r * (1.0 - dot(mach, mach)) * amplification - dot(force, mach)) * inverse_distance
    pressure = (far + near) * inverse_distance * amplification**2 / (4.0 * jnp.pi)
    # r - r_ref without cancellation: |x - y|^2 - |x - y_ref|^2 = (y_ref - y) . (2x - y - y_ref).
    to_reference = tuple(x - y for x, y in zip(observer, reference))
    reference_distance = jnp.sqrt(dot(to_reference, to_reference))
    offset = tuple(r - y for r, y in zip(reference, position))
    delay = dot(offset, tuple(s + t for s, t in zip(separation, to_reference))) / (
        distance_squared * inverse_distance + reference_distance
    )
    return pressure, delay, doppler


def exact_product_split(ratio: Array, n_tau: int) -> tuple[Array, Array]:
    """ratio = hi + lo with k * hi exact in floating point for every integer 0 <= k < n_tau.

    hi keeps the leading (mantissa bits - bits of n_tau) bits of `ratio`; lo is the rest.
    """
    bits = jnp.finfo(ratio.dtype).nmant + 1 - max(1, (n_tau - 1).bit_length()) - 1
    scale = jnp.exp2(bits - jnp.ceil(jnp.log2(ratio)))
    hi = jnp.round(ratio * scale) / scale
    return hi, ratio - hi


def _knot_grid(delay, start_index, step_ratio, residual_steps, sound_speed_steps, n_tau):
    """Grid index c_k = ceil(q_k) (int32) and offset delta_k = c_k - q_k in [0, 1), per knot.

    q_k = start_index + k step_ratio + residual_steps_k + delay_k / (c dt) (module docstring),
    summed so that float32 keeps ~1e-5 of a step: k hi is exact (`exact_product_split`), and
    the large constant `start_index` enters through its integer part.
    """
    dtype = delay.dtype
    k = jnp.arange(n_tau, dtype=dtype)
    hi, lo = exact_product_split(step_ratio, n_tau)
    whole = k * hi
    whole_floor = jnp.floor(whole)
    start_floor = jnp.floor(start_index)
    fraction = (whole - whole_floor) + (start_index - start_floor) + k * lo + residual_steps
    fraction = fraction + delay / sound_speed_steps
    up = jnp.ceil(fraction)
    index = (whole_floor + start_floor + up).astype(jnp.int32)
    return index, up - fraction


def _interval_cubics(index, offset, pressure):
    """Per knot interval: its length h (steps) and the cubic p + m x + C x^2 + D x^3 in x = steps past the knot.

    A C^1 cubic Hermite spline with three-point slopes m (the parabola through each knot and its
    neighbours, one-sided at the ends): second-order slopes, third-order interpolation on
    non-uniform knots.
    """
    position = index.astype(pressure.dtype) - offset  # q_k; only its differences are used
    h = jnp.diff(position, axis=-1)
    d = jnp.diff(pressure, axis=-1) / h
    h0, h1, d0, d1 = h[..., :-1], h[..., 1:], d[..., :-1], d[..., 1:]
    interior = (h1 * d0 + h0 * d1) / (h0 + h1)
    first = ((2.0 * h[..., :1] + h[..., 1:2]) * d[..., :1] - h[..., :1] * d[..., 1:2]) / (h[..., :1] + h[..., 1:2])
    last = ((2.0 * h[..., -1:] + h[..., -2:-1]) * d[..., -1:] - h[..., -1:] * d[..., -2:-1]) / (
        h[..., -1:] + h[..., -2:-1]
    )
    slope = jnp.concatenate([first, interior, last], axis=-1)
    m0, m1 = slope[..., :-1], slope[..., 1:]
    quadratic = (3.0 * d - 2.0 * m0 - m1) / h
    cubic = (m0 + m1 - 2.0 * d) / h**2
    return h, (pressure[..., :-1], m0, quadratic, cubic)


def _horner(coefficients, x):
    p, m, quadratic, cubic = coefficients
    return p + x * (m + x * (quadratic + x * cubic))


def _interval_index(index, n_t):
    """For each grid point j < n_t, the knot interval k holding it: #{k : c_k <= j} - 1 (clipped).

    `index` is (n_batch, n_tau), one source history per row. The c_k are sorted, so a histogram
    of them and its cumulative sum count the knots at or before each point: O(n_tau + n_t),
    measured here 2-4x faster than a binary search. The histograms of all rows are one flat
    scatter (a scatter with a row index per element costs a materialised (n, 2) index array).
    """
    n_batch, n_tau = index.shape
    row = jnp.arange(n_batch, dtype=jnp.int32)[:, None]
    flat = (jnp.clip(index, 0, n_t) + row * (n_t + 1)).ravel()
    counts = jnp.zeros(n_batch * (n_t + 1), jnp.int32).at[flat].add(1, mode="promise_in_bounds")
    counts = counts.reshape(n_batch, n_t + 1)[:, :-1]
    return jnp.clip(jnp.cumsum(counts, axis=-1) - 1, 0, n_tau - 2)


_TABLE_WIDTH = 8  # c_k, delta_k and the 4 coefficients of interval k, padded: one 32-byte row


def _resample(index, offset, pressure, n_t):
    """Each row's history (n_batch, n_tau) at the grid points 0 <= j < n_t: its cubic spline, zero outside its span.

    A grid point reads its interval's grid index c_k, offset delta_k and cubic from the
    flattened arrays of every batch row. Where there are more grid points than knots (the
    radiation sphere: 6144 against 1803) they are first packed as one 8-wide table row per
    interval, read by a single gather (six separate gathers, each with a row index under
    `vmap`, took 3-4x as long in a profile); with fewer grid points, packing costs more than
    it saves (20-30 % on `bench_source_kernels.py`'s 512 times) and six flat gathers are used.
    Either way the same numbers.
    """
    n_batch, n_tau = pressure.shape
    _, cubics = _interval_cubics(index, offset, pressure)
    columns = [index[:, :-1].astype(pressure.dtype), offset[:, :-1], *cubics]
    row = jnp.arange(n_batch, dtype=jnp.int32)[:, None]
    knot = _interval_index(index, n_t) + row * (n_tau - 1)

    def take(table):  # knot is in range by construction
        return table.at[knot].get(mode="promise_in_bounds", indices_are_sorted=True)

    if n_t >= 2 * n_tau:
        columns += [jnp.zeros_like(offset[:, :-1])] * (_TABLE_WIDTH - len(columns))
        interval = take(jnp.stack(columns, axis=-1).reshape(-1, _TABLE_WIDTH))  # (n_batch, n_t, width)
        knot_index, knot_offset, *coefficients = (interval[..., i] for i in range(6))
    else:
        knot_index, knot_offset, *coefficients = (take(c.reshape(-1)) for c in columns)
    target = jnp.arange(n_t, dtype=jnp.int32)
    # j - c_k of integers below 2^24 is exact in float32, as the int32 difference was
    x = (target.astype(pressure.dtype) - knot_index) + knot_offset
    value = _horner(tuple(coefficients), x)
    received = (target >= index[:, :1]) & (target < index[:, -1:])
    return jnp.where(received, value, 0.0)


def _observer_pressure(observer, reference, start_index, step_ratio, sound_speed_steps, residual_steps, sources, sound_speed, n_t):
    """Pressure histories (lb/ft^2, n_batch x n_t) at a batch of observers, summed over sources; least 1 - M_r per source.

    `observer`, `reference`: (x, y, z) tuples of (n_batch, 1) columns; `start_index`,
    `step_ratio`, `sound_speed_steps`: (n_batch, 1); `residual_steps`: (n_batch, n_tau). The
    batch is explicit (no `vmap`), so that the histogram and the table look-up stay flat.
    """
    n_tau = residual_steps.shape[-1]

    @jax.checkpoint  # reverse mode recomputes one source at a time instead of storing all of them
    def one_source(source):
        pressure, delay, doppler = _dipole_pressure(observer, reference, *source, sound_speed)
        index, offset = _knot_grid(delay, start_index, step_ratio, residual_steps, sound_speed_steps, n_tau)
        return _resample(index, offset, pressure, n_t), jnp.min(doppler, axis=-1)

    def add_source(total, source):
        pressure, min_doppler = one_source(source)
        return total + pressure, min_doppler

    total, min_doppler = lax.scan(add_source, jnp.zeros((observer[0].shape[0], n_t), observer[0].dtype), sources)
    return total, min_doppler.T  # (n_batch, n_sources)


@ft.partial(jax.jit, static_argnames=("n_t",))
def xla_pressure_at_observers(
    observers, reference, window_start, window_step, source_time_start, source_time_step, source_time_residual,
    sources, sound_speed, *, n_t,
):
    """Pressure (Pa, n_obs x n_t) at t_j = window_start + j window_step + |x - reference| / c.

    Also the least 1 - M_r of each source over all observers. `window_start` is relative to
    each observer's reference delay |x - reference| / c.
    """
    position, velocity, acceleration, force, force_rate = (jnp.moveaxis(x, -1, 1) for x in sources)
    # (n_sources, 3, n_tau): a component tuple per source for the scan over sources
    sources = (position, velocity / sound_speed, acceleration / sound_speed, force, force_rate)
    n_obs = observers.shape[0]
    start_index = (source_time_start - window_start) / window_step  # knot 0's grid position, steps
    step_ratio = source_time_step / window_step  # steps per source sample
    sound_speed_steps = sound_speed * window_step  # ft per step
    residual_steps = source_time_residual[None, :] / window_step[:, None]

    def at_batch(x, ref, start, ratio, speed, residual):
        def column(a):
            return a[:, None]

        return _observer_pressure(
            tuple(x.T[:, :, None]), tuple(ref.T[:, :, None]), column(start), column(ratio), column(speed), residual,
            sources, sound_speed, n_t,
        )

    batches = tuple(
        split_evenly(a, _OBSERVER_BATCH)
        for a in (observers, reference, start_index, step_ratio, sound_speed_steps, residual_steps)
    )
    pressure, min_doppler = lax.map(lambda b: at_batch(*b), batches)
    pressure = pressure.reshape(-1, n_t)[:n_obs]
    return PA_PER_PSF * pressure, jnp.min(min_doppler.reshape(-1, min_doppler.shape[-1])[:n_obs], axis=0)
