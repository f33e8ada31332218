"""The fourth-order model (section 3.3, eq 3.32-3.38): V, gamma, q and theta the states.

The Appendix-A forces and moment with the inertial terms (`_equations`); the pitch attitude is
integrated from the moment and coupled back into the forces through the fuselage and
stabilizer angle of attack (eq 3.35):

    dV/dt = -g X,   dgamma/dt = (g / V) Z,   dq/dt = M / I_y,   dtheta/dt = q

Inverse simulation steps eq 3.38 (`_trapezoid`). Time integration takes the effective controls
alpha_TPP and T/W, beta_1c following from theta by compatibility (eq 3.37), or the pilot's:

**Pitch controls.** With theta_0.75 and theta_1s given, the unknowns of each instant are
alpha_TPP, T/W and lambda (beta_1c follows from theta by eq 3.37), solved from the thrust and
inflow equations and the flap equation's cyclic,
theta_1s = theta_1s,TPP(mu, lambda, theta_0.75) - beta_1c (eq 3.36) with the pitch-rate
increments added (`_pitch_rate`). The model is then the open-loop helicopter, whose pitch and
speed modes need not be stable: small errors in the controls grow along a long maneuver.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ... import units
from .. import _trim
from .._trim import TrimState
from ._base import LongitudinalSolution
from ._blade_element import AbstractBladeElementModel, FlightRates, solution_from_trim
from ._controls import ManeuverKinematics, PitchControls
from ._equations import (
    ALL_EQUATIONS,
    ALL_UNKNOWNS,
    FlightPoint,
    flight_point,
    guess_with,
    initial_guess,
    maneuver_equations,
    replace_unknowns,
    solve,
    with_convergence,
)
from ._pitch_rate import control_increments_at
from ._trapezoid import march

Scalar = Float[Array, ""]
_G = units.GRAVITY_FT_S2


@eqx.filter_jit
def _fourth_order_inverse(ac, params, k: ManeuverKinematics) -> LongitudinalSolution:
    dt = k.time_s[1] - k.time_s[0]

    def point_at(airspeed, gamma, accel, gamma_rate):
        return flight_point(ac, params, airspeed, gamma, accel, airspeed * gamma_rate)

    # Start from the quasi-static state at the first time: q = qdot = 0, the moment balanced.
    kinematics = (k.airspeed_ft_s, k.gamma, k.accel_ft_s2, k.gamma_rate)
    first = point_at(*(a[0] for a in kinematics))
    x0, _, state0, norm0, ok0 = solve(first, initial_guess(first), ALL_UNKNOWNS, ALL_EQUATIONS)
    state, pitch_rate = march(
        dt, x0, with_convergence(state0, norm0, ok0), point_at, tuple(a[1:] for a in kinematics), None,
        ALL_UNKNOWNS, ALL_EQUATIONS,
    )
    return solution_from_trim(k.time_s, k.accel_ft_s2, k.gamma_rate, state, ac, params, pitch_rate)


class _ControlledPoint(eqx.Module):
    """One instant of the fourth order under the pilot's controls: the flight, attitude, controls."""

    point: FlightPoint
    pitch: Scalar
    collective: Scalar
    cyclic: Scalar


class _ControlledResiduals(eqx.Module):
    x_force: Scalar
    z_force: Scalar
    thrust: Scalar
    inflow: Scalar
    cyclic: Scalar
    pitching_moment: Scalar


def _controlled_equations(x: _trim._Unknowns, c: _ControlledPoint) -> tuple[_ControlledResiduals, TrimState]:
    """The Appendix-A equations under given collective and cyclic (eq 3.36) at attitude theta.

    x's alpha_TPP, T/W and lambda are the unknowns; the rotor's collective is the pilot's less
    the pitch-rate increment, and beta_1c = theta - alpha_TPP - gamma + theta_S (eq 3.37). The
    `cyclic` residual is the flap equation's theta_1s (with its pitch-rate increment) less the
    pilot's, in radians.
    """
    point = c.point
    ac, params, gamma = point.flight.ac, point.flight.params, point.flight.gamma
    mu = point.flight.airspeed_ft_s * jnp.cos(x.alpha_tpp) / ac.tip_speed_ft_s
    d_collective, d_cyclic = control_increments_at(ac, params, mu, point.pitch_rate)
    beta_1c = c.pitch - x.alpha_tpp - gamma + params.shaft_tilt
    x = replace_unknowns(x, ("collective", "beta_1c"), (c.collective - d_collective, beta_1c))
    r, state = maneuver_equations(x, point)
    cyclic = state.cyclic_1s + d_cyclic - c.cyclic
    return _ControlledResiduals(r.x_force, r.z_force, r.thrust, r.inflow, cyclic, r.pitching_moment), state


class FourthOrderModel(AbstractBladeElementModel):
    """Eq 3.32-3.35: V, gamma, q and theta the states; alpha_TPP and T the effective controls,
    or the collective and longitudinal cyclic (eq 3.36).

    The pitching moment M(V, alpha_TPP, T, theta, q, gamma) of the Appendix-A model over I_y
    drives q; theta couples back into the forces through the airframe's angle of attack, q
    through the stabilizer's (eq 3.35). Inverse simulation steps eq 3.38 on the output grid
    (uniform; half a rotor revolution by default) with a Newton solve per step (`lax.scan`);
    the controls include the rotor's quasi-steady response to q (`pitch_rate_control_increments`).
    Time integration under `EffectiveControls` solves the thrust and inflow equations for
    (theta_0.75, lambda) inside the vector field, beta_1c following from theta by compatibility
    (eq 3.37); under `PitchControls` it solves the thrust, inflow and cyclic equations for
    (alpha_TPP, T/W, lambda): the open-loop helicopter flown by its pilot's inputs.
    """

    order: ClassVar[int] = 4
    states: ClassVar[tuple[str, ...]] = ("airspeed_ft_s", "gamma", "pitch_rate", "pitch")
    control_kinds: ClassVar[tuple[str, ...]] = ("effective", "pitch")

    def inverse(self, ac, params, kinematics) -> LongitudinalSolution:
        return _fourth_order_inverse(ac, params, kinematics)

    def initial_state(self, trim, args, t0) -> Float[Array, " 4"]:
        return jnp.stack([trim.airspeed_ft_s, trim.gamma, jnp.zeros_like(trim.gamma), trim.pitch_attitude])

    def rates_and_state(self, t, y, args) -> tuple[FlightRates, TrimState]:
        airspeed, gamma, pitch_rate, pitch = y
        point = flight_point(args.ac, args.params, airspeed, gamma, pitch_rate=pitch_rate)
        if isinstance(args.controls, PitchControls):
            collective, cyclic = args.controls(t)
            _, residuals, state, norm, ok = solve(
                _ControlledPoint(point, pitch, collective, cyclic),
                initial_guess(point),
                ("alpha_tpp", "thrust_over_weight", "inflow_ratio"),
                ("thrust", "inflow", "cyclic"),
                equations_of=_controlled_equations,
            )
        else:
            alpha, thrust_over_weight = args.controls(t)
            beta_1c = pitch - alpha - gamma + args.params.shaft_tilt  # eq 3.37
            _, residuals, state, norm, ok = solve(
                point,
                guess_with(point, alpha, thrust_over_weight, beta_1c),
                ("collective", "inflow_ratio"),
                ("thrust", "inflow"),
            )
        rates = FlightRates(-_G * residuals.x_force, _G * residuals.z_force / airspeed, residuals.pitching_moment)
        return rates, with_convergence(state, norm, ok)

    def vector_field(self, t, y, args) -> Float[Array, " 4"]:
        """Eq 3.35: dV/dt = -g X, dgamma/dt = (g / V) Z, dq/dt = M / I_y, dtheta/dt = q."""
        rates, _ = self.rates_and_state(t, y, args)
        return jnp.stack([rates.accel_ft_s2, rates.gamma_rate, rates.pitch_accel, y[2]])
