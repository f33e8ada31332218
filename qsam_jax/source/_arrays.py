"""Array plumbing shared by the source kernels (float casting and chunking live in `qsam_jax._arrays`)."""

from __future__ import annotations

import jax.numpy as jnp


def dot(u, v):
    """u . v for vectors given as (x, y, z) component tuples (or arrays of leading length 3)."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
