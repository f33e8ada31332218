"""Optimising an approach against the full chain: `minimize_noise` around `full_chain_objective`.

`minimize_full_chain` checks the start (its aircraft against the database's, every control point
inside the database's grid) before any solving, fixes the static element counts from the start
with a margin, and hands `minimize_noise` the full-chain SEL_av with the grid and element-count
constraints (`full_chain_constraints`) added to the caller's. `chapter5_start` is the
decelerating -6 deg approach of section 5.2.2 (93 -> 53 kt, Fig. 5.17) as waypoints.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from .. import ground, trajectory, units
from ..aircraft import Rotorcraft
from ._full_chain import (
    _COUNT_MARGIN,
    _check_aircraft,
    _legs,
    FullChainConstraints,
    FullChainObjective,
    _refuse_outside_grid,
    full_chain_constraints,
    full_chain_element_counts,
    full_chain_trajectory,
    waypoints_of,
)


def chapter5_start(ac: Rotorcraft, *, wind_kt=0.0, strategy: str = "airspeed", with_drag: bool = True):
    """The Chapter-5 decelerating approach (`trajectory.approach(ac, -6 deg, 93 kt, decel_g=0.05,
    final_airspeed_kt=53)`: level at 1000 ft, -6 deg at 93 kt, 0.05 g to 53 kt at x = 0, 53 kt to
    x = -500 ft) flown in `wind_kt` by `strategy`, as `Waypoints` (5 points, 4 segments). With
    `with_drag`, each segment carries the aircraft's flat plate area, so that an optimiser may
    deploy an X-force device (section 5.2.3) per segment."""
    traj = trajectory.approach(
        ac, gamma_deg=-6.0, airspeed_kt=93.0, decel_g=0.05, final_airspeed_kt=53.0, wind_kt=wind_kt, strategy=strategy
    )
    wp = waypoints_of(traj)
    if not with_drag:
        from . import Waypoints

        wp = Waypoints(wp.x_ft, wp.z_ft, wp.airspeed_ft_s)
    return wp


def minimize_full_chain(
    db,
    ac: Rotorcraft,
    start,
    *,
    observers: ground.AbstractObservers,
    wind_kt=0.0,
    strategy: str = "airspeed",
    margin: float = _COUNT_MARGIN,
    map_options: dict | None = None,
    constraints=None,
    **minimize_kwargs,
):
    """Minimise the full-chain SEL_av (eq 5.6, `full_chain_objective`) over `start`'s free waypoint
    coordinates with `minimize_noise` (keyword arguments: its bounds, limits, `fixed`, solver and
    step counts).

    The element counts are the start's plus `margin` (`full_chain_element_counts`); the grid and
    element-count constraints join the caller's `constraints`, and in wind the held speed's own
    |dV/dt| <= `max_accel_g` too (`minimize_noise` bounds Appendix D's calm-air V dV/ds). `map_options` go to
    `ground.map_noise` (weighting, absorption, exposure, ...). Bad input (another aircraft than
    the database's, a start off the database's grid, ...) raises a `ValueError` before any
    solving; a solve that fails returns `converged=False` and says why.

    **Returns:** the `OptimizationResult` (`full_chain_element_counts(ac, start, ...)` gives the
    element counts it ran with, to evaluate other designs with the same compiled shapes).
    """
    from . import minimize_noise

    _check_aircraft(db, ac)
    options = dict(map_options or {})
    if jnp.ndim(start.x_ft) != 1:
        raise ValueError(
            f"start has batch shape {tuple(jnp.shape(start.x_ft)[:-1])}: minimize_full_chain takes one start at a "
            "time (each evaluation maps the whole plane); loop over the starts"
        )
    # Refuses a start that cannot be flown or leaves the grid, naming the segment, before anything compiles.
    _refuse_outside_grid(db, full_chain_trajectory(ac, start, wind_kt=wind_kt, strategy=strategy))
    counts = full_chain_element_counts(ac, start, wind_kt=wind_kt, strategy=strategy, margin=margin)
    chain = full_chain_constraints(db, ac, counts, wind_kt=wind_kt, strategy=strategy)
    objective = FullChainObjective(db, ac, observers, counts, float(wind_kt), strategy, tuple(sorted(options.items())))
    if float(wind_kt) != 0.0:
        # minimize_noise bounds the calm-air dV/dt of Appendix D (V dV/ds); in wind the held speed's
        # rate differs (its durations run on the ground speed), so the limit is imposed on it too.
        limit = float(minimize_kwargs.get("max_accel_g", 0.05)) * units.GRAVITY_FT_S2
        chain = _Joined(_HeldAccel(limit, float(wind_kt), strategy), chain)
    joined = chain if constraints is None else _Joined(constraints, chain)
    return minimize_noise(objective, start, constraints=joined, **minimize_kwargs)


class _Joined(eqx.Module):
    """The caller's constraints, then the chain's."""

    first: object
    second: FullChainConstraints

    def __call__(self, design):
        return jnp.concatenate([jnp.reshape(self.first(design), (-1,)), self.second(design)])


class _HeldAccel(eqx.Module):
    """|dV/dt| / a_max - 1 <= 0 of each segment's held speed, flown in the wind."""

    limit_ft_s2: float = eqx.field(static=True)
    wind_kt: float = eqx.field(static=True)
    strategy: str = eqx.field(static=True)

    def __call__(self, design):
        return jnp.abs(_legs(design, self.wind_kt, self.strategy).decel_ft_s2) / self.limit_ft_s2 - 1.0
