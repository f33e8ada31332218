"""The second-order model (section 3.3, eq 3.25-3.29): V and gamma the states, alpha_TPP and T the controls.

The Appendix-A forces with dV/dt and V dgamma/dt (`_equations`), the pitching moment balanced
at every instant: q and its moments are neglected (eq 3.25), so the attitude is the
quasi-static one and its rate a difference on the time grid.

    dV/dt = -g X,   dgamma/dt = (g / V) Z,    X, Z the force balances (eq 3.9, 3.10) at zero acceleration
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ... import units
from .._trim import TrimState
from ._base import LongitudinalSolution
from ._blade_element import AbstractBladeElementModel, FlightRates, solution_from_trim
from ._controls import ManeuverKinematics
from ._equations import (
    ALL_EQUATIONS,
    ALL_UNKNOWNS,
    FlightPoint,
    flight_point,
    guess_with,
    initial_guess,
    solve,
    with_convergence,
)

_G = units.GRAVITY_FT_S2


def quasi_static_trim(point: FlightPoint) -> TrimState:
    """The second-order (quasi-static) state: all five equations, the pitching moment balanced."""
    _, _, state, norm, ok = solve(point, initial_guess(point), ALL_UNKNOWNS, ALL_EQUATIONS)
    return with_convergence(state, norm, ok)


class SecondOrderModel(AbstractBladeElementModel):
    """Eq 3.27-3.29: V and gamma the states, alpha_TPP and T the controls; pitch rates and
    moments neglected (the pitching moment balanced at each instant, eq 3.25).

    Forces, moments and the rotor are the Appendix-A trim model's (`_equations`).
    Inverse simulation solves the five trim equations with dV/dt and V dgamma/dt at each time
    (independently, `jax.vmap`); `pitch_rate` is the rate of the quasi-static attitude. Time
    integration solves the thrust, inflow and moment equations for (theta_0.75, lambda,
    beta_1c) inside the vector field.
    """

    order: ClassVar[int] = 2
    states: ClassVar[tuple[str, ...]] = ("airspeed_ft_s", "gamma")
    control_kinds: ClassVar[tuple[str, ...]] = ("effective",)

    def inverse(self, ac, params, kinematics) -> LongitudinalSolution:
        return _second_order_inverse(ac, params, kinematics)

    def initial_state(self, trim, args, t0) -> Float[Array, " 2"]:
        return jnp.stack([trim.airspeed_ft_s, trim.gamma])

    def rates_and_state(self, t, y, args) -> tuple[FlightRates, TrimState]:
        alpha, thrust_over_weight = args.controls(t)
        point = flight_point(args.ac, args.params, y[0], y[1])
        _, residuals, state, norm, ok = solve(
            point,
            guess_with(point, alpha, thrust_over_weight),
            ("collective", "inflow_ratio", "beta_1c"),
            ("thrust", "inflow", "pitching_moment"),
        )
        rates = FlightRates(-_G * residuals.x_force, _G * residuals.z_force / y[0], jnp.zeros_like(y[0]))
        return rates, with_convergence(state, norm, ok)

    def vector_field(self, t, y, args) -> Float[Array, " 2"]:
        """dV/dt = -g X, dgamma/dt = (g / V) Z, X and Z the force balances at zero acceleration."""
        rates, _ = self.rates_and_state(t, y, args)
        return jnp.stack([rates.accel_ft_s2, rates.gamma_rate])



@eqx.filter_jit
def _second_order_inverse(ac, params, k: ManeuverKinematics) -> LongitudinalSolution:
    def state_at(airspeed, gamma, accel, normal_accel):
        return quasi_static_trim(flight_point(ac, params, airspeed, gamma, accel, normal_accel))

    state = jax.vmap(state_at)(k.airspeed_ft_s, k.gamma, k.accel_ft_s2, k.airspeed_ft_s * k.gamma_rate)
    return solution_from_trim(k.time_s, k.accel_ft_s2, k.gamma_rate, state, ac, params)
