"""Sphere selection (Appendix C, "The Sphere Selection module", Fig. C.7, C.8).

Every interpolated sphere is an energy-weighted sum of four stored spheres: the corners of the
grid cell holding the query (2-D linear interpolation on the rectangular (mu, alpha_TPP) grid),
or two points on each of the two mu grid lines around it (1-D linear interpolation along the
constant-gamma_eff curve through the query). A `Stencil` holds which four and their weights;
`select` sums them, in energy, band by band at every (psi, theta).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from .._validation import check_finite, check_range, is_concrete, refuse_if
from ._power import energy_sum_db

METHODS = ("bilinear", "gamma-effective")


class Stencil(NamedTuple):
    """The four stored spheres an interpolated one is made of (trailing axis), and their weights."""

    mu_index: Int[Array, "*batch 4"]
    alpha_index: Int[Array, "*batch 4"]
    weight: Float[Array, "*batch 4"]


def in_grid(name: str, x: Float[Array, "*batch"], grid: Float[Array, " n"], *, clamp: bool, units: str = ""):
    """`x` refused outside [grid[0], grid[-1]] (naming `name` and the range), or clipped into it if `clamp`.

    NaN is refused either way.
    """
    if clamp:
        return jnp.clip(check_finite(name, x), grid[0], grid[-1])
    label = f"{name} (the sphere database's grid; clamp=True clamps)"
    if is_concrete((x, grid)):
        return check_range(label, x, float(grid[0]), float(grid[-1]), units=units)
    outside = ~jnp.isfinite(x) | (x < grid[0]) | (x > grid[-1])
    return refuse_if(x, jnp.any(outside), f"{label} is NaN or outside the grid's range")


def _bracket(grid: Float[Array, " n"], x: Float[Array, "*batch"]):
    """(lower node, upper node, fraction t in [0, 1]) of the grid interval holding `x`.

    An interior node belongs to the interval above it and the last node to the last interval, so
    derivatives at nodes are one-sided: from above, except at the upper end of the grid. A grid
    of one node gives that node with t = 0.
    """
    if grid.shape[0] == 1:
        zero = jnp.zeros(x.shape, dtype=int)
        return zero, zero, jnp.zeros_like(x)
    lower = jnp.clip(jnp.searchsorted(grid, x, side="right") - 1, 0, grid.shape[0] - 2)
    t = (x - grid[lower]) / (grid[lower + 1] - grid[lower])
    return lower, lower + 1, t


def bilinear(
    mu_grid: Float[Array, " n_mu"],
    alpha_grid: Float[Array, " n_alpha"],
    mu: Float[Array, "*batch"],
    alpha_tpp: Float[Array, "*batch"],
) -> Stencil:
    """2-D linear interpolation on the rectangular (mu, alpha_TPP) grid (Fig. C.7, C.8)."""
    i0, i1, s = _bracket(mu_grid, mu)
    j0, j1, t = _bracket(alpha_grid, alpha_tpp)
    return Stencil(
        mu_index=jnp.stack([i0, i1, i0, i1], axis=-1),
        alpha_index=jnp.stack([j0, j0, j1, j1], axis=-1),
        weight=jnp.stack([(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t], axis=-1),
    )


def gamma_effective(
    mu_grid: Float[Array, " n_mu"],
    alpha_grid: Float[Array, " n_alpha"],
    mu: Float[Array, "*batch"],
    alpha_tpp: Float[Array, "*batch"],
    drag_coefficient: Float[Array, ""],
    *,
    clamp: bool,
) -> tuple[Stencil, Bool[Array, ""]]:
    """1-D linear interpolation along the constant-gamma_eff curve through the query (Fig. C.8).

    The quasi-static equation (eq 5.1, T = W) puts every state of one gamma_eff = gamma +
    (dV/dt) / g on the parabola alpha_TPP = -k_d mu^2 - gamma_eff, k_d = rho (Omega R)^2 f / (2 W).
    The sphere at the query is the linear interpolation in mu, along that curve, between the
    curve's crossings with the two neighbouring mu grid lines; each crossing's sphere is linear in
    alpha_TPP on its grid line. Also returns whether a crossing falls outside the alpha_TPP
    grid: clipped onto it if `clamp`, else for the caller to refuse.
    """
    i0, i1, s = _bracket(mu_grid, mu)
    gamma_eff = -alpha_tpp - drag_coefficient * mu**2
    crossing = -drag_coefficient * mu_grid[jnp.stack([i0, i1], axis=-1)] ** 2 - gamma_eff[..., None]
    outside = jnp.any((crossing < alpha_grid[0]) | (crossing > alpha_grid[-1]))
    if clamp:
        crossing = jnp.clip(crossing, alpha_grid[0], alpha_grid[-1])
    j0, j1, t = _bracket(alpha_grid, crossing)
    stencil = Stencil(
        mu_index=jnp.stack([i0, i0, i1, i1], axis=-1),
        alpha_index=jnp.stack([j0[..., 0], j1[..., 0], j0[..., 1], j1[..., 1]], axis=-1),
        weight=jnp.stack([(1 - s) * (1 - t[..., 0]), (1 - s) * t[..., 0], s * (1 - t[..., 1]), s * t[..., 1]], axis=-1),
    )
    return stencil, outside


def _stencil(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, *, method: str, clamp: bool):
    """The four grid spheres and weights of `method` at each query, and whether a crossing of the
    constant-gamma_eff curve fell outside the alpha_TPP grid (never, for bilinear)."""
    if method == "bilinear":
        return bilinear(mu_grid, alpha_grid, mu, alpha_tpp), jnp.asarray(False)
    return gamma_effective(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, clamp=clamp)


@functools.partial(jax.jit, static_argnames=("method", "clamp"))
def select(
    mu_grid: Float[Array, " n_mu"],
    alpha_grid: Float[Array, " n_alpha"],
    spl_db: Float[Array, "n_mu n_alpha n_psi n_theta n_band"],
    complete: Bool[Array, "n_mu n_alpha"],
    drag_coefficient: Float[Array, ""],
    mu: Float[Array, "*batch"],
    alpha_tpp: Float[Array, "*batch"],
    *,
    method: str,
    clamp: bool,
) -> tuple[Float[Array, "*batch n_psi n_theta n_band"], Bool[Array, ""], Bool[Array, ""]]:
    """The sphere interpolated at queries inside the grid by `method`, and two flags for the caller
    to refuse on: a crossing of the constant-gamma_eff curve fell outside the alpha_TPP grid; the
    stencil needed a missing sphere.

    Compiled as one function, so that eager calls do not compile op by op; the caller checks the
    flags after it, which gives a `ValueError` when they are concrete.
    """
    mu, alpha_tpp = jnp.broadcast_arrays(mu, alpha_tpp)
    stencil, outside = _stencil(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, method=method, clamp=clamp)
    present = complete[stencil.mu_index, stencil.alpha_index]
    missing = jnp.any(~present & (stencil.weight > 0))
    # A missing sphere (NaN) at a corner of zero weight, e.g. beside a query on a grid line, is
    # masked to no energy at all, so that neither it nor its derivative leaks NaN into the result.
    levels = jnp.where(present[..., None, None, None], spl_db[stencil.mu_index, stencil.alpha_index], -jnp.inf)
    return energy_sum_db(levels, stencil.weight[..., None, None, None], axis=-4), outside, missing


def energy_table(spl_db: Float[Array, "n_mu n_alpha n_psi n_theta n_band"], complete: Bool[Array, "n_mu n_alpha"]):
    """Mean-square pressures 10^(SPL/10) of every stored sphere, 0 where a sphere is missing
    (its NaN levels never reach an exponential, so no NaN reaches a derivative)."""
    present = complete[:, :, None, None, None]
    return jnp.where(present, jnp.exp(jnp.where(present, spl_db, 0.0) * (math.log(10.0) / 10.0)), 0.0)


def select_energy(
    mu_grid: Float[Array, " n_mu"],
    alpha_grid: Float[Array, " n_alpha"],
    energy: Float[Array, "n_mu n_alpha n_psi n_theta n_band"],
    complete: Bool[Array, "n_mu n_alpha"],
    drag_coefficient: Float[Array, ""],
    mu: Float[Array, " n"],
    alpha_tpp: Float[Array, " n"],
    *,
    method: str,
    clamp: bool,
) -> tuple[Float[Array, "n n_psi n_theta n_band"], Float[Array, "n 2 n_psi n_theta n_band"], Bool[Array, ""],
           Bool[Array, ""]]:
    """`select` in energy, for the ground mapping: (the energies of the interpolated spheres,
    taken as constant in (mu, alpha_tpp); their derivatives with respect to (mu, alpha_tpp); the
    two flags of `select`).

    `energy` is `energy_table(spl_db, complete)`, computed once per database. The energies are
    the stencil's weighted sum without the round trip through dB, and their tangent comes from
    `energy` alone; the derivatives with respect to the state are the weights' derivatives
    applied to the same stored spheres (`qsam_jax.ground`'s sphere reading uses them, so that
    its gradient needs no scatter). Queries must be inside the grid (or clamped) already.
    """

    def weights(mu, alpha_tpp):
        stencil, outside = _stencil(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, method=method, clamp=clamp)
        return stencil.weight, (stencil, outside)

    mu, alpha_tpp = jax.lax.stop_gradient((mu, alpha_tpp))
    one, zero = jnp.ones_like(mu), jnp.zeros_like(mu)
    weight, d_weight_d_mu, (stencil, outside) = jax.jvp(weights, (mu, alpha_tpp), (one, zero), has_aux=True)
    _, d_weight_d_alpha = jax.jvp(lambda a: weights(mu, a)[0], (alpha_tpp,), (one,))
    present = complete[stencil.mu_index, stencil.alpha_index]
    missing = jnp.any(~present & (weight > 0))
    stored = energy[stencil.mu_index, stencil.alpha_index]  # (n, 4, n_psi, n_theta, n_band)
    spread = lambda w: jnp.einsum("nk,nk...->n...", w, stored)  # noqa: E731
    constant = jax.lax.stop_gradient(stored)
    d_state = jnp.stack(
        [jnp.einsum("nk,nk...->n...", w, constant) for w in (d_weight_d_mu, d_weight_d_alpha)], axis=1
    )
    return spread(weight), d_state, outside, missing
