"""The intermediate base of the models built on the Appendix-A trim model (second to fourth order).

Their forces, moments and rotor are those of `_equations`. In time integration each solves,
at every instant, some of the trim's equations for the rotor's unknowns under the controls
(`rates_and_state`, the one method a concrete model adds to `AbstractLongitudinalModel`'s),
which gives the rates of its states; `solution` evaluates it at every integrated state. Where
q is a state (third and fourth order), the pilot's controls carry the rotor's response to it
(eq 3.36, `_pitch_rate`).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
from jaxtyping import Array, Float

from .. import _inflow
from .._trim import TrimState
from ._base import AbstractLongitudinalModel, LongitudinalSolution, rate_on_grid
from ._controls import ForwardProblem
from ._pitch_rate import pilot_controls

Scalar = Float[Array, ""]


class FlightRates(eqx.Module):
    """dV/dt, dgamma/dt and dq/dt at one instant of time integration (ft/s^2, rad/s, rad/s^2)."""

    accel_ft_s2: Scalar
    gamma_rate: Scalar
    pitch_accel: Scalar


def solution_from_trim(time, accel, gamma_rate, state: TrimState, ac, params, pitch_rate=None) -> LongitudinalSolution:
    """A `LongitudinalSolution` from a batch of Appendix-A states (the second to fourth order).

    `pitch_rate` is q where it is a state, and the pilot's controls then carry the rotor's
    response to it (eq 3.36); None (the second order, which neglects pitch rates) reports the
    rate of the attitude and the rotor model's controls.
    """
    if pitch_rate is None:
        pitch_rate = rate_on_grid(state.pitch_attitude, time)
        controls = {"collective": state.collective, "cyclic": state.cyclic_1s}
    else:
        controls = pilot_controls(ac, params, state, pitch_rate)
    return LongitudinalSolution.from_state(
        time,
        state,
        accel_ft_s2=accel,
        gamma_rate=gamma_rate,
        effective_inflow_angle=_inflow.effective_inflow_angle(
            state.induced_velocity_ft_s, state.airspeed_ft_s, state.alpha_tpp, ac.effective_inflow_k
        ),
        converged=state.converged,
        residual_norm=state.residual_norm,
        pitch=state.pitch_attitude,
        pitch_rate=pitch_rate,
        beta_1c=state.beta_1c,
        **controls,
    )


class AbstractBladeElementModel(AbstractLongitudinalModel):
    """A flight model built on the Appendix-A trim model: the second, third and fourth order.

    Concrete models add `rates_and_state` (and the methods of `AbstractLongitudinalModel`
    but `solution`, which is this class's).
    """

    @abc.abstractmethod
    def rates_and_state(self, t: Scalar, y: Float[Array, " state"], args: ForwardProblem) -> tuple[FlightRates, TrimState]:
        """The rates and the rotor state at state `y` and time `t` under the controls of `args`.

        The state carries the inner solve's `residual_norm` and `converged`.
        """

    def solution(
        self, ts: Float[Array, " n"], ys: Float[Array, "n state"], args: ForwardProblem
    ) -> LongitudinalSolution:
        """The rotor state and controls at the integrated states: `rates_and_state` at each."""
        rates, state = jax.vmap(lambda t, y: self.rates_and_state(t, y, args))(ts, ys)
        pitch_rate = ys[:, self.states.index("pitch_rate")] if "pitch_rate" in self.states else None
        return solution_from_trim(ts, rates.accel_ft_s2, rates.gamma_rate, state, args.ac, args.params, pitch_rate)
