"""The Appendix-D objective: F = SEL_av estimated from the ground-average model along waypoints (eq D.2, D.5-D.8)."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .. import performance, units
from ..aircraft import Rotorcraft
from ._models import AbstractGroundNoiseModel
from ._waypoints import Waypoints

REFERENCE_DURATION_S = 1.0  # T_o of eq D.1, D.2, D.5
DEFAULT_QUADRATURE = 32


def _check_aircraft(model: AbstractGroundNoiseModel, ac: Rotorcraft) -> None:
    if not isinstance(model, AbstractGroundNoiseModel):
        raise TypeError(f"model = {model!r} is not a qsam_jax.optimize ground noise model (SemiEmpiricalModel, TableModel)")
    if not isinstance(ac, Rotorcraft):
        raise TypeError(f"ac = {ac!r} is not a qsam_jax.aircraft.Rotorcraft")
    if model.aircraft_name and model.aircraft_name != ac.name:
        raise ValueError(
            f"ac.name = {ac.name!r}: the model was fitted to ground averages of the {model.aircraft_name!r}'s "
            f"sphere database; pass that aircraft, ac = qsam_jax.aircraft.load({model.aircraft_name!r})"
        )


def _check_quadrature(n_quadrature) -> int:
    if not isinstance(n_quadrature, (int, np.integer)) or n_quadrature < 1:
        raise ValueError(f"n_quadrature = {n_quadrature!r} must be an integer >= 1 (Gauss-Legendre nodes per segment)")
    return int(n_quadrature)


@eqx.filter_jit
def _log_segment_exposures(model, ac, wp: Waypoints, n_quadrature: int) -> Float[Array, " s"]:
    """ln of each segment's integral of 10^(SPL_av/10) dt / T_o (one trajectory, no batch axis)."""
    # A non-finite or non-physical iterate (an optimiser's trial point) gives F = NaN, which
    # `minimize_noise` reports, rather than a run-time refusal inside quasi_static that would end
    # the whole (batched) solve: the state is computed at a safe stand-in and masked.
    leaves = [wp.x_ft, wp.z_ft, wp.airspeed_ft_s] + ([] if wp.flat_plate_area_ft2 is None else [wp.flat_plate_area_ft2])
    bad = ~jnp.all(jnp.stack([jnp.all(jnp.isfinite(a)) for a in leaves]))
    bad = bad | jnp.any(wp.horizontal_length_ft <= 0) | jnp.any(wp.airspeed_ft_s <= 0) | jnp.any(wp.z_ft <= 0)
    if wp.flat_plate_area_ft2 is not None:
        bad = bad | jnp.any(wp.flat_plate_area_ft2 < 0)
    n = wp.x_ft.shape[-1]
    stand_in = Waypoints(jnp.linspace(float(n), 0.0, n), jnp.ones(n), jnp.ones(n),
                         None if wp.flat_plate_area_ft2 is None else jnp.zeros(n - 1))
    wp = jax.tree.map(lambda a, b: jnp.where(bad, b, a), wp, stand_in)
    nodes, weights = np.polynomial.legendre.leggauss(n_quadrature)
    tau = jnp.asarray(0.5 * (nodes + 1.0))  # fraction of the segment flown, (q,)
    half = jnp.asarray(0.5 * weights)
    x, z, v = wp.x_ft, wp.z_ft, wp.airspeed_ft_s
    z_q = z[:-1, None] + (z[1:] - z[:-1])[:, None] * tau  # (s, q): z linear in x
    v2_q = v[:-1, None] ** 2 + (v[1:] ** 2 - v[:-1] ** 2)[:, None] * tau  # V^2 linear in x
    v_q = jnp.sqrt(v2_q)
    gamma, accel = wp.gamma[:, None], wp.accel_ft_s2[:, None]
    area = None if wp.flat_plate_area_ft2 is None else wp.flat_plate_area_ft2[:, None]
    # The optimiser's constraints, not quasi_static's 0.1 g refusal, bound the accelerations here.
    state = performance.quasi_static(ac, v_q, gamma, accel, area, allow_beyond_quasi_static=True)
    spl = model(z_q, state.mu, state.alpha_tpp)
    # dt = ds / V: each node's share of the segment's path length over its speed.
    log_dt = jnp.log(half * wp.path_length_ft[:, None] / v_q / REFERENCE_DURATION_S)
    return jnp.where(bad, jnp.nan, jax.nn.logsumexp(spl / units.DB_PER_NEPER_ENERGY + log_dt, axis=-1))


class SemiEmpiricalObjective(eqx.Module):
    """F(waypoints) of eq D.8 for a ground-noise model and an aircraft: a callable `Waypoints -> dB`,
    what `minimize_noise` takes; `contributions(wp)` is each segment's share, in dB."""

    model: AbstractGroundNoiseModel
    ac: Rotorcraft
    n_quadrature: int = eqx.field(static=True, default=DEFAULT_QUADRATURE)

    def __check_init__(self):
        _check_aircraft(self.model, self.ac)
        _check_quadrature(self.n_quadrature)

    def contributions(self, waypoints: Waypoints) -> Float[Array, "*b s"]:
        """10 log10 of each segment's integral in eq D.8 (their energy sum is 10^(F/10))."""
        one = lambda wp: _log_segment_exposures(self.model, self.ac, wp, self.n_quadrature)  # noqa: E731
        for _ in waypoints.batch_shape:
            one = jax.vmap(one)
        return units.DB_PER_NEPER_ENERGY * one(waypoints)

    def __call__(self, waypoints: Waypoints) -> Float[Array, "*b"]:
        log_e = self.contributions(waypoints) / units.DB_PER_NEPER_ENERGY
        return units.DB_PER_NEPER_ENERGY * jax.nn.logsumexp(log_e, axis=-1)


def semi_empirical_objective(
    model: AbstractGroundNoiseModel, ac: Rotorcraft, waypoints: Waypoints, *, n_quadrature: int = DEFAULT_QUADRATURE
) -> Float[Array, "*b"]:
    """F = 10 log10 sum_i int_{x_{i-1}}^{x_i} 10^(SPL_av^Ground(z, mu, alpha_TPP)/10) dt / T_o (eq D.8), dB.

    **Arguments:**

    - `model`: the ground-average model SPL_av^Ground(z, mu, alpha_TPP) (`SemiEmpiricalModel`
      of eq D.3-D.4, or the interpolated table, `TableModel`).
    - `ac`: the aircraft (the model's: a `ValueError` otherwise).
    - `waypoints`: the trajectory (or a batch of them; then F has the batch's shape).
    - `n_quadrature`: Gauss-Legendre nodes per segment.

    **Semantics:** on each straight segment z and V^2 are linear in x (eq D.8); at each node the
    quasi-static state (mu, alpha_TPP) comes from `qsam_jax.performance.quasi_static` at the
    node's airspeed, the segment's gamma and dV/dt and its flat plate area (eq D.5: alpha_TPP =
    -D/W - gamma - (dV/dt)/g), and dt = ds / V with ds the path length (the seed's dx / V in
    the small-angle limit). Differentiable in `waypoints` (`jax.grad`).
    """
    return SemiEmpiricalObjective(model, ac, _check_quadrature(n_quadrature))(waypoints)
