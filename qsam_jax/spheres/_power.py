"""Energy sums in decibels: the interpolation of spheres in energy (`_select`)."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import units


@functools.partial(jax.jit, static_argnames="axis")
def energy_sum_db(
    levels_db: Float[Array, "..."], weights: Float[ArrayLike, "..."], axis: int | tuple[int, ...]
) -> Float[Array, "..."]:
    """10 log10 sum_i w_i 10^(L_i / 10) over `axis`: weighted sums of mean-square pressure, in dB.

    Floating point keeps the same relative precision at any magnitude, so the mean-square
    pressures need no rescaling; they overflow only above 385 dB in float32. Unlike
    `jax.nn.logsumexp(b=w)`, a zero weight keeps its derivative (d/dw_i = 10^(L_i/10) / E), which
    the one-sided derivatives of interpolation at grid nodes need; a level of -inf adds nothing.
    """
    return units.energy_to_db(jnp.sum(weights * units.db_to_energy(levels_db), axis=axis))
