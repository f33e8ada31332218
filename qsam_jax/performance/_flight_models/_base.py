"""The interface of the lower-order longitudinal flight models (section 3.3, eq 3.12-3.39).

Four interchangeable models share it, `AbstractLongitudinalModel`:

| model | states y | controls u of time integration | equations | module |
| --- | --- | --- | --- | --- |
| `FirstOrderModel` | V | alpha_TPP (gamma held), or alpha_TPP and gamma | eq 3.12-3.16; eq 3.30-3.31 | `_first_order` |
| `SecondOrderModel` | V, gamma | alpha_TPP, T | eq 3.27-3.29 with the Appendix-A forces | `_second_order` |
| `ThirdOrderModel` | V, q, theta | alpha_TPP, gamma | eq 3.34 (forces uncoupled from the pitch) | `_third_order` |
| `FourthOrderModel` | V, gamma, q, theta | alpha_TPP, T, or theta_0.75, theta_1s | eq 3.32-3.38 | `_fourth_order` |

and each is used the two ways of section 3.3: *inverse simulation* (`inverse`: V(t) and gamma(t)
given, the rotor state, controls and attitude along them) and *time integration*
(`vector_field` for diffrax: the controls of `_controls` given, the trajectory). Both give a
`LongitudinalSolution`. The second to fourth order share the Appendix-A trim model with the
inertial terms added (`_equations`) and an intermediate base, `AbstractBladeElementModel`
(`_blade_element`); the third and fourth step the pitch dynamics by the trapezoid of eq 3.38
(`_trapezoid`), with the rotor's response to the pitch rate (`_pitch_rate`).

Sign conventions and units are those of `_trim` (radians, ft, s; lambda positive up, beta_1c
positive for the tip-path plane tilted forward).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from ...aircraft import Rotorcraft
from .._trim import TrimState
from .._trim_parameters import TrimParameters
from ._controls import ForwardProblem, ManeuverKinematics

Scalar = Float[Array, ""]


def rate_on_grid(values: Float[Array, " n"], time_s: Float[Array, " n"]) -> Float[Array, " n"]:
    """d(values)/dt on the output grid: central differences (second order), one-sided at the ends.

    The same for every model, so that their pitch rates compare like for like.
    """
    return jnp.gradient(values, time_s)


class LongitudinalSolution(eqx.Module):
    """A model's states, controls and rotor state along a maneuver; arrays over `time_s`.

    Radians, ft, s. `cyclic` is the longitudinal cyclic theta_1s relative to the shaft,
    `pitch` the attitude theta, `pitch_rate` q, `tpp_pitch_rate` q_TPP = d(alpha_TPP + gamma)/dt
    = q - dbeta_1c/dt (eq 3.39), `inflow_ratio` lambda / (Omega R) (positive up),
    `effective_inflow_angle` chi'' (eq 2.11 with the aircraft's k). Rates other than the
    third and fourth order's q (a state) are central differences on the time grid. Fields the
    model does not describe are None: the first order has no attitude, controls or flapping.
    `converged` is False where a solve failed, `residual_norm` its largest scaled residual.
    """

    time_s: Float[Array, " n"]
    airspeed_ft_s: Float[Array, " n"]
    accel_ft_s2: Float[Array, " n"]
    gamma: Float[Array, " n"]
    gamma_rate: Float[Array, " n"]
    alpha_tpp: Float[Array, " n"]
    thrust_over_weight: Float[Array, " n"]
    thrust_coefficient: Float[Array, " n"]
    mu: Float[Array, " n"]
    inflow_ratio: Float[Array, " n"]
    induced_velocity_ft_s: Float[Array, " n"]
    effective_inflow_angle: Float[Array, " n"]
    tpp_pitch_rate: Float[Array, " n"]
    converged: Bool[Array, " n"]
    residual_norm: Float[Array, " n"]
    collective: Float[Array, " n"] | None = None
    cyclic: Float[Array, " n"] | None = None
    pitch: Float[Array, " n"] | None = None
    pitch_rate: Float[Array, " n"] | None = None
    beta_1c: Float[Array, " n"] | None = None

    @classmethod
    def from_state(
        cls, time_s, state, *, accel_ft_s2, gamma_rate, effective_inflow_angle, converged, residual_norm, **fields
    ) -> LongitudinalSolution:
        """From a batch of rotor states over `time_s`: a `QuasiStaticState` (first order) or a
        `TrimState` (the Appendix-A models), which share the names of the common fields.

        `fields` are the optional ones (collective, cyclic, pitch, pitch_rate, beta_1c);
        `tpp_pitch_rate` is the rate of alpha_TPP + gamma (eq 3.39).
        """
        return cls(
            time_s=time_s,
            airspeed_ft_s=state.airspeed_ft_s,
            accel_ft_s2=accel_ft_s2,
            gamma=state.gamma,
            gamma_rate=gamma_rate,
            alpha_tpp=state.alpha_tpp,
            thrust_over_weight=state.thrust_over_weight,
            thrust_coefficient=state.thrust_coefficient,
            mu=state.mu,
            inflow_ratio=state.inflow_ratio,
            induced_velocity_ft_s=state.induced_velocity_ft_s,
            effective_inflow_angle=effective_inflow_angle,
            tpp_pitch_rate=rate_on_grid(state.alpha_tpp + state.gamma, time_s),
            converged=converged,
            residual_norm=residual_norm,
            **fields,
        )


class AbstractLongitudinalModel(eqx.Module):
    """A lower-order longitudinal flight model (section 3.3), usable two ways.

    - `inverse(ac, params, kinematics)`: inverse simulation, V(t) and gamma(t) given
      (`ManeuverKinematics`, on a uniform grid for the models with pitch dynamics) ->
      `LongitudinalSolution`.
    - `vector_field(t, y, args)`: dy/dt for time integration under the controls of `args` (a
      `ForwardProblem`), in diffrax's signature; `initial_state(trim, args, t0)` starts it from
      a trim state and `solution(ts, ys, args)` turns the integrated states into a
      `LongitudinalSolution`.

    `order` is the number of states, `states` their names (the rows of y), `control_kinds`
    the kinds of `AbstractControls` that `vector_field` takes (the first is the default).
    """

    order: eqx.AbstractClassVar[int]
    states: eqx.AbstractClassVar[tuple[str, ...]]
    control_kinds: eqx.AbstractClassVar[tuple[str, ...]]

    @abc.abstractmethod
    def inverse(self, ac: Rotorcraft, params: TrimParameters, kinematics: ManeuverKinematics) -> LongitudinalSolution:
        """The states and controls along a prescribed V(t), gamma(t)."""

    @abc.abstractmethod
    def initial_state(self, trim: TrimState, args: ForwardProblem, t0: Scalar) -> Float[Array, " state"]:
        """y at time `t0` in steady flight: the trim state's V, gamma, theta and q = 0."""

    @abc.abstractmethod
    def vector_field(self, t: Scalar, y: Float[Array, " state"], args: ForwardProblem) -> Float[Array, " state"]:
        """dy/dt under the controls of `args` at time `t`."""

    @abc.abstractmethod
    def solution(
        self, ts: Float[Array, " n"], ys: Float[Array, "n state"], args: ForwardProblem
    ) -> LongitudinalSolution:
        """The `LongitudinalSolution` of integrated states `ys` at times `ts`."""
