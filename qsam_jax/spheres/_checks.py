"""Checks of the grid axes of a sphere database and of its spheres' bands (their (psi, theta):
`qsam_jax.source.check_sphere_grid`).

Each refusal is a `ValueError` naming the argument when the values are concrete, and an
`equinox.error_if` run-time error inside `jit` (see `qsam_jax._validation`).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .._validation import check_axis


def advance_ratio(mu: ArrayLike) -> Float[Array, " n_mu"]:
    """A database's advance ratios: strictly ascending, >= 0."""
    # From 0, hover, which the source model takes (its wake is then axisymmetric; tests/source),
    # to below 1: at mu >= 1 the whole retreating side is in reversed flow, where no model here holds.
    return check_axis("mu", mu, lower=0.0, upper=1.0, upper_inclusive=False)


def tip_path_plane_angle(alpha_tpp: ArrayLike) -> Float[Array, " n_alpha"]:
    """A database's tip-path-plane angles: strictly ascending within (-pi/2, pi/2)."""
    half_pi = math.pi / 2
    return check_axis(
        "alpha_tpp", alpha_tpp, lower=-half_pi, upper=half_pi, lower_inclusive=False, upper_inclusive=False, units="rad"
    )


def band_centres(band_hz: ArrayLike) -> Float[Array, " n_band"]:
    """A sphere's band centre frequencies: strictly ascending, > 0."""
    return check_axis("band_hz", band_hz, lower=0.0, lower_inclusive=False, units="Hz")


def rotor_axis(name: str, values: ArrayLike) -> Float[Array, "*n"]:
    """A database's C_T or M_H (`name` "thrust_coefficient" or "hover_tip_mach"): a scalar (any value;
    NaN when unknown), or a grid axis, strictly ascending, C_T > 0 and 0 < M_H < 1."""
    values = jnp.asarray(values)
    if values.ndim == 0:
        return values
    if values.ndim != 1:
        raise ValueError(f"{name} must be a scalar or a 1-D grid axis, got shape {values.shape}")
    upper = 1.0 if name == "hover_tip_mach" else None
    return check_axis(name, values, lower=0.0, upper=upper, lower_inclusive=False, upper_inclusive=False)
