"""A radiation sphere's grid, checked; its cells' areas; and its average power P_av (eq 2.21, 5.2)."""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_axis, is_concrete, refuse_if

THETA_MIN = -math.pi / 2  # every sphere spans -90 deg to +30 deg in elevation (section 2.2.2, Fig. 2.5)
THETA_MAX = math.pi / 6
# End values converted from degrees, or rounded to float32, can pass -90/+30 deg by an ulp or so.
ANGLE_TOLERANCE = 1e-6  # rad
# psi spacing may differ from 2 pi / n_psi by this fraction (a float32 grid's rounding, not a layout).
PSI_SPACING_RTOL = 1e-4


def check_sphere_grid(
    psi: Float[ArrayLike, " n_psi"], theta: Float[ArrayLike, " n_theta"]
) -> tuple[Float[Array, " n_psi"], Float[Array, " n_theta"]]:
    """A radiation sphere's (psi, theta), rad, as JAX arrays, checked to be a sphere's grid.

    psi must be uniform with spacing 2 pi / n_psi on [0, 2 pi) (periodic; psi = 0 aft, Fig. 2.5);
    theta, at least two elevations, strictly ascending within [-pi/2, pi/6] (negative below the
    tip-path plane), to `ANGLE_TOLERANCE`.

    **Raises:** `ValueError` naming psi or theta when they are concrete (an `equinox.error_if`
    run-time error inside `jit`).
    """
    psi = check_axis("psi", psi, lower=0.0, upper=2 * math.pi, upper_inclusive=False, units="rad")
    spacing = 2 * math.pi / psi.shape[0]
    xp = np if is_concrete(psi) else jnp
    uneven = xp.any(xp.abs(xp.diff(psi) - spacing) > PSI_SPACING_RTOL * spacing)
    psi = refuse_if(psi, uneven, f"psi must be uniform with spacing 2 pi / n_psi = {spacing:g} rad")
    theta = check_axis("theta", theta, lower=THETA_MIN - ANGLE_TOLERANCE, upper=THETA_MAX + ANGLE_TOLERANCE, units="rad")
    if theta.shape[0] < 2:
        raise ValueError("theta needs at least two elevations (the cells' areas need an extent)")
    return psi, theta


def cell_area_weights(
    psi: Float[ArrayLike, " n_psi"], theta: Float[ArrayLike, " n_theta"]
) -> Float[Array, "n_psi n_theta"]:
    """Dimensionless areas dA_j / A_s of each grid point's cell on the partial sphere (eq 2.21, 5.2).

    Cells span 2 pi / n_psi in azimuth (psi is uniform) and, in elevation, run between the
    mid-points of neighbouring elevations, the first and last clipped to theta's end values; so
    the partial sphere is theta in [theta_0, theta_last], of area A_s = 2 pi R^2 (sin theta_last -
    sin theta_0) (3 pi R^2 for -90 to +30 deg), and a cell's area is the exact zone area
    R^2 dpsi (sin theta_hi - sin theta_lo). The weights sum to 1.
    """
    psi, theta = check_sphere_grid(psi, theta)
    return _cell_area_weights(theta, psi.shape[0])


@functools.partial(jax.jit, static_argnums=1)  # one compilation, not one per eager op, for each grid
def _cell_area_weights(theta: Float[Array, " n_theta"], n_psi: int) -> Float[Array, "n_psi n_theta"]:
    edges = jnp.concatenate([theta[:1], (theta[1:] + theta[:-1]) / 2, theta[-1:]])
    zone = jnp.diff(jnp.sin(edges)) / (jnp.sin(theta[-1]) - jnp.sin(theta[0]))
    return jnp.broadcast_to(zone / n_psi, (n_psi, theta.shape[0]))


def average_power_db(
    spl_db: Float[Array, "*batch n_psi n_theta n_band"],
    psi: Float[ArrayLike, " n_psi"],
    theta: Float[ArrayLike, " n_theta"],
) -> Float[Array, "*batch"]:
    """The average radiated sound pressure level over the sphere, P_av (eq 2.21, 5.2), in dB.

    P_av = 10 log10 sum_j 10^(OASPL_j / 10) dA_j / A_s, with the exact cell areas of
    `cell_area_weights`. SPL_j of the equation is taken as the overall level of grid point j,
    its one-third-octave bands summed in energy (OASPL_j = 10 log10 sum_b 10^(L_jb / 10)): the
    seed's spheres hold "the acoustic energy radiated", summed over the spectrum (section 2.2.1).
    Batched over any leading dimensions of `spl_db`; NaN where a level is.
    """
    spl_db = jnp.asarray(spl_db)
    weights = cell_area_weights(psi, theta).astype(spl_db.dtype)
    if spl_db.ndim < 3 or spl_db.shape[-3:-1] != weights.shape:
        raise ValueError(
            f"spl_db must have shape (..., n_psi, n_theta, n_band) = (..., {weights.shape[0]}, {weights.shape[1]}, "
            f"n_band), got {spl_db.shape}"
        )
    return _energy_average_db(spl_db, weights[:, :, None])


@jax.jit
def _energy_average_db(spl_db, weights):
    return units.energy_to_db(jnp.sum(weights * units.db_to_energy(spl_db), axis=(-3, -2, -1)))
