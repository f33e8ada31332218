"""The third-order model (section 3.3, eq 3.34): V, q and theta the states, alpha_TPP and gamma the controls.

Thrust is eliminated by T/W = 1 + V gamma'/g (eq 3.27) and gamma is a control; the force
balance is the seed's small-angle one with the effective drag of eq 3.14, the flat-plate drag at
zero fuselage angle of attack plus the rotor's H-force:

    dV/dt = -g D_EFF(V, alpha_TPP, T) / W - g alpha_TPP (1 + V gamma'/g) - g gamma,
    D_EFF = rho V^2 f / 2 + H_TPP,      dq/dt = M(V, alpha_TPP, T, theta, q, gamma) / I_y,   dtheta/dt = q

The blade-element rotor's thrust, inflow and H-force do not depend on the attitude, so "the
force balance equations are uncoupled from the pitching moment equation": V follows from the
controls alone and the pitch dynamics from V, alpha_TPP, T. The moment is the Appendix-A one
(`_equations`), stepped by eq 3.38 in inverse simulation (`_trapezoid`).
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ... import units
from .. import _tip_path_plane, _trim
from .._trim import TrimState
from ._base import LongitudinalSolution
from ._blade_element import AbstractBladeElementModel, FlightRates, solution_from_trim
from ._controls import ManeuverKinematics
from ._equations import (
    FlightPoint,
    flight_point,
    guess_with,
    initial_guess,
    maneuver_equations,
    replace_unknowns,
    solve,
    with_convergence,
)
from ._trapezoid import march

Scalar = Float[Array, ""]
_G = units.GRAVITY_FT_S2


def _third_order_thrust(airspeed, gamma_rate):
    """T/W = 1 + V gamma'/g (eq 3.27): thrust eliminated by the small-angle Z balance."""
    return 1.0 + airspeed * gamma_rate / _G


def _third_order_accel(ac, state: TrimState, gamma) -> Scalar:
    """Eq 3.34: dV/dt = -g D_EFF/W - g alpha_TPP T/W - g gamma, D_EFF = D_F,0 + H_TPP (eq 3.13, 3.14)."""
    flat_plate = _tip_path_plane.drag_over_weight(
        state.airspeed_ft_s, ac.flat_plate_area_ft2, ac.weight_lb, units.AIR_DENSITY_SLUG_FT3
    )
    drag = flat_plate + state.h_force_lb / ac.weight_lb
    return -_G * (drag + state.alpha_tpp * state.thrust_over_weight + gamma)


def _third_order_equations(x: _trim._Unknowns, point: FlightPoint) -> tuple[_trim._Residuals, TrimState]:
    """The Appendix-A equations with eq 3.34's X-force, (dV/dt - its dV/dt) / g, in place of eq 3.9's."""
    residuals, state = maneuver_equations(x, point)
    x_force = (point.accel_ft_s2 - _third_order_accel(point.flight.ac, state, point.flight.gamma)) / _G
    return eqx.tree_at(lambda r: r.x_force, residuals, x_force), state


_THIRD_ORDER_FORCES = (("alpha_tpp", "collective", "inflow_ratio"), ("x_force", "thrust", "inflow"))


@eqx.filter_jit
def _third_order_inverse(ac, params, k: ManeuverKinematics) -> LongitudinalSolution:
    dt = k.time_s[1] - k.time_s[0]
    thrust = _third_order_thrust(k.airspeed_ft_s, k.gamma_rate)

    def point_at(airspeed, gamma, accel):
        return flight_point(ac, params, airspeed, gamma, accel)

    # The forces first, at every time: they do not depend on the attitude (the rotor's loads are
    # in tip-path-plane axes, the drag is the flat plate's at zero fuselage angle of attack).
    def forces_at(airspeed, gamma, accel, thrust_over_weight):
        point = point_at(airspeed, gamma, accel)
        known = replace_unknowns(initial_guess(point), ("thrust_over_weight",), (thrust_over_weight,))
        x, _, _, norm, ok = solve(point, known, *_THIRD_ORDER_FORCES, equations_of=_third_order_equations)
        return x, norm, ok

    kinematics = (k.airspeed_ft_s, k.gamma, k.accel_ft_s2)
    forces, force_norm, force_ok = jax.vmap(forces_at)(*kinematics, thrust)
    # Then the pitch dynamics: the moment balanced at the first time (q = 0), eq 3.38 after.
    first = point_at(*(a[0] for a in kinematics))
    x0 = jax.tree.map(lambda a: a[0], forces)
    x0, _, state0, norm0, ok0 = solve(first, x0, ("beta_1c",), ("pitching_moment",))
    rest = jax.tree.map(lambda a: a[1:], forces)
    state, pitch_rate = march(
        dt, x0, with_convergence(state0, norm0, ok0), point_at, tuple(a[1:] for a in kinematics), rest,
        ("beta_1c",), ("pitching_moment",),
    )
    state = with_convergence(
        state, jnp.maximum(state.residual_norm, force_norm), state.converged & force_ok
    )
    return solution_from_trim(k.time_s, k.accel_ft_s2, k.gamma_rate, state, ac, params, pitch_rate)


class ThirdOrderModel(AbstractBladeElementModel):
    """Eq 3.34: V, q and theta the states, alpha_TPP and gamma (with dgamma/dt) the controls.

    Thrust is eliminated by T/W = 1 + V gamma'/g (eq 3.27), and the X-force balance is the
    seed's small-angle one with D_EFF = D_F,0 + H_TPP (eq 3.13-3.14): the blade-element rotor's
    H-force, which like its thrust and inflow does not depend on the attitude. So the force
    balance is uncoupled from the pitching moment (section 3.3): V(t) follows from
    alpha_TPP(t), gamma(t) alone and the pitch dynamics, dq/dt = M / I_y with the Appendix-A
    moment, from V, alpha_TPP, T and gamma. A constant-gamma maneuver is the special case
    gamma' = 0. Compared with the fourth order it drops the airframe's lift, the fuselage and
    stabilizer forces' dependence on the attitude (eq 3.35) and the exact trigonometry: on the
    slow deceleration alpha_TPP is within 0.08 deg of the fourth order's, the attitude 0.04 deg.

    Inverse simulation solves eq 3.34 for alpha_TPP (with the thrust and inflow equations for
    theta_0.75 and lambda) at every time, then steps eq 3.38 on the output grid (uniform) for
    theta alone, from the moment balance at the first time. Time integration solves the thrust
    and inflow equations inside the vector field; `initial_state` starts from the trim's V with
    the attitude that balances the moment under the controls at t0.
    """

    order: ClassVar[int] = 3
    states: ClassVar[tuple[str, ...]] = ("airspeed_ft_s", "pitch_rate", "pitch")
    control_kinds: ClassVar[tuple[str, ...]] = ("path",)

    def inverse(self, ac, params, kinematics) -> LongitudinalSolution:
        return _third_order_inverse(ac, params, kinematics)

    def initial_state(self, trim, args, t0) -> Float[Array, " 3"]:
        alpha, gamma, gamma_rate = args.controls(t0)
        point = flight_point(args.ac, args.params, trim.airspeed_ft_s, gamma)
        known = guess_with(point, alpha, _third_order_thrust(trim.airspeed_ft_s, gamma_rate))
        _, _, state, _, _ = solve(
            point, known, ("collective", "inflow_ratio", "beta_1c"), ("thrust", "inflow", "pitching_moment")
        )
        return jnp.stack([trim.airspeed_ft_s, jnp.zeros_like(alpha), state.pitch_attitude])

    def rates_and_state(self, t, y, args) -> tuple[FlightRates, TrimState]:
        airspeed, pitch_rate, pitch = y
        alpha, gamma, gamma_rate = args.controls(t)
        point = flight_point(args.ac, args.params, airspeed, gamma, pitch_rate=pitch_rate)
        beta_1c = pitch - alpha - gamma + args.params.shaft_tilt  # eq 3.37
        known = guess_with(point, alpha, _third_order_thrust(airspeed, gamma_rate), beta_1c)
        _, residuals, state, norm, ok = solve(point, known, ("collective", "inflow_ratio"), ("thrust", "inflow"))
        rates = FlightRates(_third_order_accel(args.ac, state, gamma), gamma_rate, residuals.pitching_moment)
        return rates, with_convergence(state, norm, ok)

    def vector_field(self, t, y, args) -> Float[Array, " 3"]:
        """Eq 3.34: dV/dt as above, dq/dt = M / I_y, dtheta/dt = q."""
        rates, _ = self.rates_and_state(t, y, args)
        return jnp.stack([rates.accel_ft_s2, rates.pitch_accel, y[1]])
