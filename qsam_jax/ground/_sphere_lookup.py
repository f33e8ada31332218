"""Reading a radiation sphere at a direction (Appendix C, after eq C.5)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero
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


def _is_zero(tangent) -> bool:
    return isinstance(tangent, SymbolicZero)


@jax.custom_jvp
def selected_sphere_band_sum(
    energy: Float[Array, "n_psi n_theta n_band"],
    d_energy_d_state: Float[Array, "2 n_psi n_theta n_band"],
    state: Float[Array, "2"],
    psi0: Float[Array, ""],
    theta_grid: Float[Array, " n_theta"],
    psi: Float[Array, ""],
    theta: Float[Array, ""],
    gains: Float[Array, " n_band"],
) -> Float[Array, ""]:
    """sum_b gains_b E_b(psi, theta): the band energies of a sphere selected at the state
    (mu, alpha_TPP) = `state`, read by `sphere_energy`, each times its propagation gain, summed;
    with a derivative that needs no scatter.

    `energy` is the selected sphere taken as constant in `state` (its tangent may only come
    from the database's levels), `d_energy_d_state` its derivatives with respect to mu and
    alpha_TPP (leading axis: a trailing one made the gradient copy every gathered pair). The
    derivative with respect to `state` is the same bilinear reading of `d_energy_d_state`, with
    respect to (psi, theta) the slopes of the bilinear cell, and each is one sum over the bands
    formed with the value. So reverse mode multiplies scalars, instead of transposing the gathers
    into scatter-adds into every element's sphere (which dominated the mapping's gradient) or
    keeping every band's slopes for the transpose to reduce one input at a time.
    Differentiating with respect to the sphere data (the `energy` tangent) still transposes to a
    scatter-add. First order only: the rule takes `d_energy_d_state` as exact, so second
    derivatives with respect to the state (Hessians) are not supported.
    """
    return jnp.sum(sphere_energy(energy, psi0, theta_grid, psi, theta) * gains)


def _selected_sphere_band_sum_jvp(primals, tangents):
    energy, d_state, _, psi0, theta_grid, psi, theta, gains = primals
    e_dot, _, state_dot, psi0_dot, grid_dot, psi_dot, theta_dot, gains_dot = tangents
    if not (_is_zero(psi0_dot) and _is_zero(grid_dot)):
        raise NotImplementedError("differentiating with respect to the sphere's (psi, theta) grid is not supported")
    i0, i1, j0, w_psi, w_theta, dw_theta = _cell(energy.shape[0], psi0, theta_grid, psi, theta)
    bands, (c00, c01, c10, c11) = _bilinear(energy, i0, i1, j0, w_psi, w_theta)
    value = jnp.sum(bands * gains)
    tangent = jnp.zeros_like(value)
    if not _is_zero(psi_dot):
        slope = (energy.shape[0] / (2.0 * math.pi)) * ((1.0 - w_theta) * (c10 - c00) + w_theta * (c11 - c01))
        tangent = tangent + jnp.sum(slope * gains) * psi_dot
    if not _is_zero(theta_dot):
        slope = (1.0 - w_psi) * (c01 - c00) + w_psi * (c11 - c10)
        tangent = tangent + dw_theta * jnp.sum(slope * gains) * theta_dot
    if not _is_zero(state_dot):
        for k in range(2):
            tangent = tangent + jnp.sum(_bilinear(d_state[k], i0, i1, j0, w_psi, w_theta)[0] * gains) * state_dot[k]
    if not _is_zero(e_dot):
        tangent = tangent + jnp.sum(_bilinear(e_dot, i0, i1, j0, w_psi, w_theta)[0] * gains)
    if not _is_zero(gains_dot):
        tangent = tangent + jnp.sum(bands * gains_dot)
    return value, tangent


selected_sphere_band_sum.defjvp(_selected_sphere_band_sum_jvp, symbolic_zeros=True)
