"""Array plumbing shared by every stage."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ._validation import check_number


def as_float_arrays(*values, names: tuple[str, ...] = ()):
    """Cast `values` to JAX arrays of the one floating dtype JAX's standard promotion gives them.

    `names`, one per value where given, name them in the `TypeError` a non-number gets
    (`check_number`); without them a non-number fails inside JAX's own conversion.

    Python scalars are weakly typed, so a default like `sound_speed_ft_s=1125.0` keeps a float32
    problem in float32; integers become the default float. Promoting here, once and on purpose,
    lets the kernels run under `jax_numpy_dtype_promotion="strict"`.
    """
    for name, value in zip(names, values):
        check_number(name, value)
    with jax.numpy_dtype_promotion("standard"):
        dtype = jnp.result_type(*values)
    if not jnp.issubdtype(dtype, jnp.floating):
        dtype = jnp.result_type(float)
    return tuple(jnp.asarray(v, dtype) for v in values)


def split_evenly(x, max_size: int):
    """Split `x` (n, ...) into (n_chunks, size, ...): even chunks of at most `max_size` rows.

    Padding repeats the last row (at most n_chunks - 1 copies; one zero row if `x` is empty), so a
    loop over the chunks compiles one body and wastes almost nothing, where `lax.map`'s
    `batch_size` would compile a second body for the remainder.
    """
    n = x.shape[0]
    n_chunks = max(1, -(-n // max_size))
    size = max(1, -(-n // n_chunks))
    last = x[-1:] if n else jnp.zeros((1, *x.shape[1:]), x.dtype)
    padded = jnp.concatenate([x, jnp.repeat(last, n_chunks * size - n, axis=0)])
    return padded.reshape(n_chunks, size, *x.shape[1:])
