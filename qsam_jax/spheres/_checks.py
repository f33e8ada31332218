"""Checks of the coordinates a radiation sphere and a sphere database are laid out on.

Each refusal is a `ValueError` naming the argument when the values are concrete, and an
`equinox.error_if` run-time error inside `jit` (see `qsam_jax._validation`).
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._validation import check_range, is_concrete, refuse_if

THETA_MIN = -math.pi / 2  # every sphere spans -90 deg to +30 deg in elevation (section 2.2.2, Fig. 2.5)
THETA_MAX = math.pi / 6
# End values converted from degrees, or rounded to float32, can pass -90/+30 deg by an ulp or so.
ANGLE_TOLERANCE = 1e-6  # rad
# psi spacing may differ from 2 pi / n_psi by this fraction (a float32 grid's rounding, not a layout).
PSI_SPACING_RTOL = 1e-4


def _xp(values):
    """NumPy for concrete values (no per-shape compilation of eager JAX ops), jax.numpy when traced."""
    return np if is_concrete(values) else jnp


def axis(
    name: str,
    values: ArrayLike,
    *,
    lower: float | None = None,
    upper: float | None = None,
    lower_inclusive: bool = True,
    upper_inclusive: bool = True,
    units: str = "",
) -> Float[Array, " n"]:
    """A non-empty, strictly ascending 1-D coordinate within [lower, upper]."""
    values = jnp.asarray(values)
    if values.ndim != 1 or values.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {values.shape}")
    values = check_range(
        name, values, lower, upper, lower_inclusive=lower_inclusive, upper_inclusive=upper_inclusive, units=units
    )
    xp = _xp(values)
    return refuse_if(values, xp.any(xp.diff(values) <= 0), f"{name} must be strictly ascending")


def advance_ratio(mu: ArrayLike) -> Float[Array, " n_mu"]:
    """A database's advance ratios: strictly ascending, >= 0."""
    return axis("mu", mu, lower=0.0)


def tip_path_plane_angle(alpha_tpp: ArrayLike) -> Float[Array, " n_alpha"]:
    """A database's tip-path-plane angles: strictly ascending within (-pi/2, pi/2)."""
    half_pi = math.pi / 2
    return axis(
        "alpha_tpp", alpha_tpp, lower=-half_pi, upper=half_pi, lower_inclusive=False, upper_inclusive=False, units="rad"
    )


def band_centres(band_hz: ArrayLike) -> Float[Array, " n_band"]:
    """A sphere's band centre frequencies: strictly ascending, > 0."""
    return axis("band_hz", band_hz, lower=0.0, lower_inclusive=False, units="Hz")


def azimuth(psi: ArrayLike) -> Float[Array, " n_psi"]:
    """Sphere azimuths: uniform with spacing 2 pi / n_psi on [0, 2 pi) (periodic; psi = 0 aft, Fig. 2.5)."""
    psi = axis("psi", psi, lower=0.0, upper=2 * math.pi, upper_inclusive=False, units="rad")
    spacing = 2 * math.pi / psi.shape[0]
    xp = _xp(psi)
    uneven = xp.any(xp.abs(xp.diff(psi) - spacing) > PSI_SPACING_RTOL * spacing)
    return refuse_if(psi, uneven, f"psi must be uniform with spacing 2 pi / n_psi = {spacing:g} rad")


def elevation(theta: ArrayLike) -> Float[Array, " n_theta"]:
    """Sphere elevations: at least two, strictly ascending within [-pi/2, pi/6] (negative below the TPP)."""
    theta = axis("theta", theta, lower=THETA_MIN - ANGLE_TOLERANCE, upper=THETA_MAX + ANGLE_TOLERANCE, units="rad")
    if theta.shape[0] < 2:
        raise ValueError("theta needs at least two elevations (the cells' areas need an extent)")
    return theta


def rotor_axis(name: str, values: ArrayLike) -> Float[Array, "*n"]:
    """A database's C_T or M_H (`name` "thrust_coefficient" or "hover_tip_mach"): a scalar (any value;
    NaN when unknown), or a grid axis, strictly ascending, C_T > 0 and 0 < M_H < 1."""
    values = jnp.asarray(values)
    if values.ndim == 0:
        return values
    if values.ndim != 1:
        raise ValueError(f"{name} must be a scalar or a 1-D grid axis, got shape {values.shape}")
    upper = 1.0 if name == "hover_tip_mach" else None
    return axis(name, values, lower=0.0, upper=upper, lower_inclusive=False, upper_inclusive=False)
