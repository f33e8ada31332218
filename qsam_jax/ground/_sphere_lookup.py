"""Reading a radiation sphere at a direction (Appendix C, after eq C.5)."""

from __future__ import annotations

import math

import jax.numpy as jnp
from jaxtyping import Array, Float


def _cell(n_psi: int, psi0, theta_grid, psi, theta):
    """Corner indices (i0, i1, j0) and weights (w_psi, w_theta) of the bilinear cell holding
    (psi, theta), and d w_theta / d theta (0 where w_theta is clamped)."""
    u = (psi - psi0) * (n_psi / (2.0 * math.pi))
    cell = jnp.floor(u)
    w_psi = u - cell
    i0 = jnp.mod(cell.astype(jnp.int32), n_psi)
    i1 = jnp.mod(i0 + 1, n_psi)
    j0 = jnp.clip(jnp.searchsorted(theta_grid, theta, side="right", method="compare_all") - 1, 0, theta_grid.size - 2)
    lower, upper = theta_grid[j0], theta_grid[j0 + 1]
    raw = (theta - lower) / (upper - lower)
    w_theta = jnp.clip(raw, 0.0, 1.0)
    dw_theta = jnp.where((raw > 0.0) & (raw < 1.0), 1.0 / (upper - lower), 0.0)
    return i0, i1, j0, w_psi, w_theta, dw_theta


def _bilinear(table, i0, i1, j0, w_psi, w_theta):
    """The four corners of `table` (n_psi, n_theta, ...) and their bilinear blend."""
    c00, c01 = table[i0, j0], table[i0, j0 + 1]
    c10, c11 = table[i1, j0], table[i1, j0 + 1]
    blend = (1.0 - w_psi) * ((1.0 - w_theta) * c00 + w_theta * c01) + w_psi * ((1.0 - w_theta) * c10 + w_theta * c11)
    return blend, (c00, c01, c10, c11)


def sphere_energy(
    energy: Float[Array, "n_psi n_theta n_band"],
    psi0: Float[Array, ""],
    theta_grid: Float[Array, " n_theta"],
    psi: Float[Array, ""],
    theta: Float[Array, ""],
) -> Float[Array, " n_band"]:
    """Band energies 10^(SPL/10) at (psi, theta): bilinear, periodic in psi, clamped in theta.

    The seed's "2-D linear interpolation along the psi and theta directions" (Appendix C),
    done on energies (mean-square pressures, the quantity that adds) as the sphere selection
    does; interpolating dB would take a geometric mean, biased low beside a loud point. psi is
    uniform on [psi0, psi0 + 2 pi) and wraps; theta (ascending, any spacing) is linear between
    grid rows and constant beyond the first and last: an observer above the sphere's +30 deg
    limit (or below its lowest row) gets the edge row's value.
    """
    i0, i1, j0, w_psi, w_theta, _ = _cell(energy.shape[0], psi0, theta_grid, psi, theta)
    return _bilinear(energy, i0, i1, j0, w_psi, w_theta)[0]
