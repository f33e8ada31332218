"""Sphere selection (Appendix C, "The Sphere Selection module", Fig. C.7, C.8).

Every interpolated sphere is an energy-weighted sum of stored spheres: four in the (mu, alpha_TPP)
plane -- the corners of the grid cell holding the query (2-D linear interpolation on the
rectangular grid), or two points on each of the two mu grid lines around it (1-D linear
interpolation along the constant-gamma_eff curve through the query) -- times two along each C_T
or M_H axis the database has (linear in that coordinate). A `Stencil` holds which spheres and
their weights; `select` sums them, in energy, band by band at every (psi, theta).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from .._validation import check_finite, check_range, is_concrete, refuse_if
from .. import units
from ..performance import flight_path_angle
from ._power import energy_sum_db

METHODS = ("bilinear", "gamma-effective")


Axis = tuple[Float[Array, " n"], Float[Array, "*batch"]]  # a C_T or M_H axis' grid, and the queries on it


class Stencil(NamedTuple):
    """The stored spheres an interpolated one is made of (trailing axis: 4, times 2 per C_T / M_H
    axis), and their weights; `extra_index` holds the indices along the C_T / M_H axes."""

    mu_index: Int[Array, "*batch k"]
    alpha_index: Int[Array, "*batch k"]
    weight: Float[Array, "*batch k"]
    extra_index: tuple[Int[Array, "*batch k"], ...] = ()

    @property
    def index(self) -> tuple[Int[Array, "*batch k"], ...]:
        """The index of each stored sphere into the grid's leading dimensions."""
        return (self.mu_index, self.alpha_index, *self.extra_index)


def off_grid(x: Float[Array, "*batch"], grid: Float[Array, " n"]) -> Bool[Array, "*batch"]:
    """Where `x` is NaN or outside [grid[0], grid[-1]]."""
    return ~jnp.isfinite(x) | (x < grid[0]) | (x > grid[-1])


def in_grid(name: str, x: Float[Array, "*batch"], grid: Float[Array, " n"], *, clamp: bool, units: str = ""):
    """`x` refused outside [grid[0], grid[-1]] (naming `name` and the range), or clipped into it if `clamp`.

    NaN is refused either way.
    """
    if clamp:
        return jnp.clip(check_finite(name, x), grid[0], grid[-1])
    label = f"{name} (the sphere database's grid; clamp=True clamps)"
    if is_concrete((x, grid)):
        return check_range(label, x, float(grid[0]), float(grid[-1]), units=units)
    return refuse_if(x, jnp.any(off_grid(x, grid)), f"{label} is NaN or outside the grid's range")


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
    gamma_eff = flight_path_angle(alpha_tpp, mu, drag_coefficient)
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


def along(stencil: Stencil, grid: Float[Array, " n"], x: Float[Array, "*batch"]) -> Stencil:
    """`stencil` made linear in one more grid axis too: each of its spheres at the two nodes of
    `grid` around `x`, with weights (1 - t) and t."""
    lower, upper, t = _bracket(grid, x)
    both = lambda a, b: jnp.concatenate([a, b], axis=-1)  # noqa: E731
    spread = lambda i: jnp.broadcast_to(i[..., None], stencil.weight.shape)  # noqa: E731
    return Stencil(
        mu_index=both(stencil.mu_index, stencil.mu_index),
        alpha_index=both(stencil.alpha_index, stencil.alpha_index),
        weight=both(stencil.weight * (1 - t)[..., None], stencil.weight * t[..., None]),
        extra_index=(*(both(i, i) for i in stencil.extra_index), both(spread(lower), spread(upper))),
    )


def _stencil(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, axes: Sequence[Axis] = (), *, method: str,
             clamp: bool):
    """The grid spheres and weights of `method` at each query, linear along each further axis, and
    whether a crossing of the constant-gamma_eff curve fell outside the alpha_TPP grid (never, for
    bilinear)."""
    if method == "bilinear":
        stencil, outside = bilinear(mu_grid, alpha_grid, mu, alpha_tpp), jnp.asarray(False)
    else:
        stencil, outside = gamma_effective(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, clamp=clamp)
    for grid, x in axes:
        stencil = along(stencil, grid, x)
    return stencil, outside


def _check_axes(complete: Bool[Array, "n_mu n_alpha *axes"], axes: Sequence[Axis], caller: str) -> None:
    """Refuse a database whose grid has more (or fewer) axes than (mu, alpha_TPP) and `axes`;
    `caller` says who needs them (`select`: queries for each axis; the ground mapping: none)."""
    if complete.ndim == 2 + len(axes):
        return
    found = (
        f"the sphere database has {complete.ndim - 2} C_T / M_H grid axis(es) besides (mu, alpha_tpp) (complete "
        f"has shape {complete.shape}), and queries were given for {len(axes)}"
    )
    if caller == "select":
        raise ValueError(f"{found}: select needs one query for each C_T / M_H axis, in the grid's order")
    raise ValueError(
        f"{found}: {caller} needs a database over (mu, alpha_tpp) alone; take its slice at one C_T and M_H "
        "with db.at(thrust_coefficient=..., hover_tip_mach=...)"
    )


def select(
    mu_grid: Float[Array, " n_mu"],
    alpha_grid: Float[Array, " n_alpha"],
    spl_db: Float[Array, "n_mu n_alpha *axes n_psi n_theta n_band"],
    complete: Bool[Array, "n_mu n_alpha *axes"],
    drag_coefficient: Float[Array, ""],
    mu: Float[Array, "*batch"],
    alpha_tpp: Float[Array, "*batch"],
    axes: Sequence[Axis] = (),
    *,
    method: str,
    clamp: bool,
) -> tuple[Float[Array, "*batch n_psi n_theta n_band"], Bool[Array, ""], Bool[Array, ""]]:
    """The sphere interpolated at queries inside the grid by `method` (and linearly along each C_T /
    M_H axis: `axes` holds, in the grid's order, each one's grid and queries), and two flags for
    the caller to refuse on: a crossing of the constant-gamma_eff curve fell outside the alpha_TPP
    grid; the stencil needed a missing sphere.

    Compiled as one function, so that eager calls do not compile op by op; the caller checks the
    flags after it, which gives a `ValueError` when they are concrete.

    **Raises:** `ValueError` if `axes` does not give a value for each axis of the grid past alpha_TPP.
    """
    _check_axes(complete, axes, "select")
    return _select(mu_grid, alpha_grid, spl_db, complete, drag_coefficient, mu, alpha_tpp, tuple(map(tuple, axes)),
                   method=method, clamp=clamp)


@functools.partial(jax.jit, static_argnames=("method", "clamp"))
def _select(mu_grid, alpha_grid, spl_db, complete, drag_coefficient, mu, alpha_tpp, axes, *, method, clamp):
    mu, alpha_tpp, *queries = jnp.broadcast_arrays(mu, alpha_tpp, *(x for _, x in axes))
    axes = tuple((grid, x) for (grid, _), x in zip(axes, queries))
    stencil, outside = _stencil(mu_grid, alpha_grid, mu, alpha_tpp, drag_coefficient, axes, method=method, clamp=clamp)
    present = complete[stencil.index]
    missing = jnp.any(~present & (stencil.weight > 0))
    # A missing sphere (NaN) at a corner of zero weight, e.g. beside a query on a grid line, is
    # masked to no energy at all, so that neither it nor its derivative leaks NaN into the result.
    levels = jnp.where(present[..., None, None, None], spl_db[stencil.index], -jnp.inf)
    return energy_sum_db(levels, stencil.weight[..., None, None, None], axis=-4), outside, missing


def energy_table(
    spl_db: Float[Array, "n_mu n_alpha *axes n_psi n_theta n_band"], complete: Bool[Array, "n_mu n_alpha *axes"]
):
    """Mean-square pressures 10^(SPL/10) of every stored sphere, 0 where a sphere is missing
    (its NaN levels never reach an exponential, so no NaN reaches a derivative)."""
    present = complete[..., None, None, None]
    return jnp.where(present, units.db_to_energy(jnp.where(present, spl_db, 0.0)), 0.0)


@functools.partial(jax.jit, static_argnums=2)  # one compilation, not one per eager op
def along_axis(
    spl_db: Float[Array, "*grid n_psi n_theta n_band"],
    complete: Bool[Array, "*grid"],
    axis: int,
    grid: Float[Array, " n"],
    x: Float[Array, ""],
) -> tuple[Float[Array, "*rest n_psi n_theta n_band"], Bool[Array, "*rest"]]:
    """The spheres at `x` on the grid axis `axis` (of nodes `grid`): the two stored spheres around
    it interpolated in energy, linearly in that coordinate; missing where one of positive weight is.
    `x` must be inside the grid (or clamped) already."""
    lower, upper, t = _bracket(grid, x)
    weight = jnp.stack([1 - t, t])
    present = jnp.stack([jnp.take(complete, lower, axis), jnp.take(complete, upper, axis)])
    energy = energy_table(jnp.stack([jnp.take(spl_db, lower, axis), jnp.take(spl_db, upper, axis)]), present)
    complete = jnp.all(present | (weight == 0).reshape(2, *(1,) * (present.ndim - 1)), axis=0)
    total = jnp.einsum("k,k...->...", weight, energy)
    # Where a needed sphere is missing the sum is not taken to dB (no log 0, no NaN derivative).
    whole = complete[..., None, None, None]
    spl_db = jnp.where(whole, units.energy_to_db(jnp.where(whole, total, 1.0)), jnp.nan)
    return spl_db, complete


def select_energy(
    mu_grid: Float[Array, " n_mu"],
    alpha_grid: Float[Array, " n_alpha"],
    energy: Float[Array, "n_mu n_alpha *axes n_psi n_theta n_band"],
    complete: Bool[Array, "n_mu n_alpha *axes"],
    drag_coefficient: Float[Array, ""],
    mu: Float[Array, " n"],
    alpha_tpp: Float[Array, " n"],
    *,
    method: str,
    clamp: bool,
    axes: Sequence[Axis] = (),
) -> tuple[Float[Array, "n n_psi n_theta n_band"], Float[Array, "n n_state n_psi n_theta n_band"], Bool[Array, ""],
           Bool[Array, ""]]:
    """`select` in energy, for the ground mapping: (the energies of the interpolated spheres,
    taken as constant in the state; their derivatives with respect to the state (mu, alpha_tpp,
    then the queries of `axes`, each C_T / M_H axis' (grid, queries) as in `select`); the two
    flags of `select`).

    `energy` is `energy_table(spl_db, complete)`, computed once per database. The energies are
    the stencil's weighted sum without the round trip through dB, and their tangent comes from
    `energy` alone; the derivatives with respect to the state are the weights' derivatives
    applied to the same stored spheres (`qsam_jax.ground`'s sphere reading uses them, so that
    its gradient needs no scatter). Queries must be inside the grid (or clamped) already.

    **Raises:** `ValueError` if `axes` does not give queries for each axis of the grid past
    alpha_TPP (so a database with C_T or M_H axes given without them, as to the ground mapping,
    is refused with how to take its slice at one C_T and M_H).
    """
    _check_axes(complete, axes, "the ground mapping")
    grids = tuple(grid for grid, _ in axes)

    def weights(*state):
        stencil, outside = _stencil(mu_grid, alpha_grid, state[0], state[1], drag_coefficient,
                                    tuple(zip(grids, state[2:])), method=method, clamp=clamp)
        return stencil.weight, (stencil, outside)

    state = jax.lax.stop_gradient((mu, alpha_tpp, *(x for _, x in axes)))
    one, zero = jnp.ones_like(mu), jnp.zeros_like(mu)
    weight, d_weight_d_mu, (stencil, outside) = jax.jvp(
        weights, state, (one, *(zero,) * (len(state) - 1)), has_aux=True
    )

    def d_weight(k):  # the tangent of state k alone (the others closed over, so no zero tangents)
        return jax.jvp(lambda x: weights(*state[:k], x, *state[k + 1 :])[0], (state[k],), (one,))[1]

    present = complete[stencil.index]
    missing = jnp.any(~present & (weight > 0))
    stored = energy[stencil.index]  # (n, k, n_psi, n_theta, n_band)
    spread = lambda w: jnp.einsum("nk,nk...->n...", w, stored)  # noqa: E731
    constant = jax.lax.stop_gradient(stored)
    d_weights = [d_weight_d_mu, *(d_weight(k) for k in range(1, len(state)))]
    d_state = jnp.stack([jnp.einsum("nk,nk...->n...", w, constant) for w in d_weights], axis=1)
    return spread(weight), d_state, outside, missing
