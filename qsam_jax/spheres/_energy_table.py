"""A database's spheres in energy, and their bilinear selection with its derivative in the state.

What the ground mapping reads of a `SphereDatabase` (Appendix C, "The Sphere Selection module",
Fig. C.7): every stored sphere once as mean-square pressures 10^(SPL/10), so that selecting the
sphere of each trajectory element is a weighted sum of four stored spheres with no round trip
through dB, and the sum's derivatives with respect to (mu, alpha_TPP) are the weights'
derivatives applied to the same four spheres.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float

from .._validation import is_concrete
from ._select import bilinear, energy_table, select_energy


class EnergyTable(eqx.Module):
    """Every stored sphere of a database over (mu, alpha_TPP), in energy.

    - `energy` (n_mu, n_alpha, n_psi, n_theta, n_band): 10^(SPL/10) of each stored sphere,
      0 where a sphere is missing (its NaN levels never reach an exponential, so no NaN
      reaches a derivative).
    - `mu` (n_mu,), `alpha_tpp` (n_alpha,): the grid.
    - `present` (n_mu, n_alpha): 1 where the sphere is in the database, 0 where it is missing
      (a float, so that the table passes through a `jax.custom_vjp` like its other leaves).
    - `drag_coefficient`: k_d of eq 5.1.

    Make one with `EnergyTable.from_database(db, dtype)`. Differentiable with respect to
    `energy` (the levels); the grid is a coordinate.
    """

    energy: Float[Array, "n_mu n_alpha n_psi n_theta n_band"]
    mu: Float[Array, " n_mu"]
    alpha_tpp: Float[Array, " n_alpha"]
    present: Float[Array, "n_mu n_alpha"]
    drag_coefficient: Float[Array, ""]

    @classmethod
    def from_database(cls, db, dtype=None) -> EnergyTable:
        """The energy table of the `SphereDatabase` `db` (over (mu, alpha_TPP) alone), its arrays
        in `dtype` (default: the levels' dtype).

        **Raises:** `ValueError` for a database with a C_T or M_H axis (take its slice with
        `db.at(...)` first).
        """
        db.check_mu_alpha_only("EnergyTable")
        dtype = db.spl_db.dtype if dtype is None else dtype
        return cls(
            energy=energy_table(db.spl_db.astype(dtype), db.complete),
            mu=db.mu.astype(dtype),
            alpha_tpp=db.alpha_tpp.astype(dtype),
            present=db.complete.astype(dtype),
            drag_coefficient=jnp.asarray(db.drag_coefficient, dtype),
        )

    def select(
        self, mu: Float[ArrayLike, " n"], alpha_tpp: Float[ArrayLike, " n"]
    ) -> tuple[Float[Array, "n n_psi n_theta n_band"], Float[Array, "n 2 n_psi n_theta n_band"]]:
        """(the spheres at the states (mu, alpha_TPP), their derivatives with respect to the state).

        Bilinear in energy on the grid (Fig. C.7): each sphere is sum_k w_k E_k over the four
        stored spheres E_k at the corners of the cell holding its state, and its derivative
        d/d(mu, alpha_TPP) is sum_k (dw_k/d(mu, alpha_TPP)) E_k, one-sided at grid nodes (from
        above, from below at the grid's upper end). The spheres are differentiable with
        respect to `energy`; the derivatives are taken as constant in it.

        The states must lie in the grid: concrete ones outside it are refused; traced ones are
        not checked (the ground mapping checks or clamps them first) and would extrapolate.
        Missing spheres count as no energy: ask `missing` whether a state needs one.

        **Raises:** `ValueError` for a concrete state outside the grid, naming it and the range.
        """
        mu, alpha_tpp = jnp.asarray(mu), jnp.asarray(alpha_tpp)
        for name, x, grid in (("mu", mu, self.mu), ("alpha_tpp", alpha_tpp, self.alpha_tpp)):
            if is_concrete((x, grid)):
                _check_in_grid(name, x, grid)
        energy, d_state, _, _ = select_energy(
            self.mu, self.alpha_tpp, self.energy, self.present > 0, self.drag_coefficient, mu, alpha_tpp,
            method="bilinear", clamp=True,
        )
        return energy, d_state

    def missing(
        self, mu: Float[ArrayLike, " n"], alpha_tpp: Float[ArrayLike, " n"], where: Bool[ArrayLike, " n"] = True
    ) -> Bool[Array, ""]:
        """Whether the selection at any state (mu, alpha_TPP) with `where` true needs a missing
        sphere: one of positive weight in its cell (a missing corner of zero weight, beside a
        state on a grid line, is not needed)."""
        stencil = bilinear(self.mu, self.alpha_tpp, jnp.asarray(mu), jnp.asarray(alpha_tpp))
        needed = (stencil.weight > 0) & jnp.asarray(where)[..., None]
        return jnp.any(~(self.present[stencil.mu_index, stencil.alpha_index] > 0) & needed)


def _check_in_grid(name: str, x, grid) -> None:
    values, nodes = np.asarray(x, dtype=float), np.asarray(grid, dtype=float)
    outside = ~np.isfinite(values) | (values < nodes[0]) | (values > nodes[-1])
    if outside.any():
        raise ValueError(
            f"{name} = {values[outside].tolist()[:5]} is NaN or outside the energy table's grid "
            f"[{nodes[0]:.6g}, {nodes[-1]:.6g}]"
        )
