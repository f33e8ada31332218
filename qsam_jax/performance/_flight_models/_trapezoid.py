"""The pitch dynamics stepped by the trapezoidal rule of eq 3.38 (third and fourth order).

Steps of the output grid (half a rotor revolution by default), trapezoidal in q and theta, each
solved to convergence with the forces:

    q^i = q^(i-1) + dt/2 (qdot^i + qdot^(i-1)),   theta^i = theta^(i-1) + dt/2 (q^i + q^(i-1))

With theta^i = alpha_TPP^i + gamma^i + beta_1c^i - theta_S (eq 3.37), the fourth order solves
its five unknowns of step i (alpha_TPP, T/W, theta_0.75, lambda, beta_1c) from the X, Z, thrust
and inflow equations and the trapezoid of q by Newton's method, from the previous step's
solution. The third order steps the same trapezoid for beta_1c alone, its forces solved
beforehand (`march`'s `bases`).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import _trim
from .._trim import TrimState
from ._equations import FlightPoint, maneuver_equations, replace_unknowns, solve, with_convergence

Scalar = Float[Array, ""]


class _PitchHistory(eqx.Module):
    """Pitch attitude, rate and acceleration at the end of a step (eq 3.38's carried values)."""

    pitch: Scalar
    pitch_rate: Scalar
    pitch_accel: Scalar


class _StepPoint(eqx.Module):
    """The data of one step: the instant it ends at, the previous step's pitch and the step."""

    point: FlightPoint
    previous: _PitchHistory
    dt: Scalar


def _step(x: _trim._Unknowns, step: _StepPoint) -> tuple[_trim._Residuals, tuple[TrimState, _PitchHistory]]:
    """The equations of one trapezoidal step of eq 3.38 ending at unknowns `x`.

    theta^i = alpha_TPP + gamma + beta_1c - theta_S (eq 3.37), and the trapezoid for theta
    gives q^i from it; the one for q replaces the pitching-moment equation, multiplied by
    dt / 2 to read in radians of attitude like the force balances (as a pitch acceleration,
    4 / dt^2 larger, Newton's steps would stall at rounding above the solver's tolerance for
    short steps): (dt / 2) [q^i - q^(i-1) - (dt / 2) (qdot^i + qdot^(i-1))].
    """
    point, previous, dt = step.point, step.previous, step.dt
    pitch = x.alpha_tpp + point.flight.gamma + x.beta_1c - point.flight.params.shaft_tilt
    pitch_rate = 2.0 * (pitch - previous.pitch) / dt - previous.pitch_rate
    residuals, state = maneuver_equations(x, eqx.tree_at(lambda p: p.pitch_rate, point, pitch_rate))
    pitch_accel = residuals.pitching_moment  # (M_MR + M_HS + M_F) / I_y
    trapezoid = 0.5 * dt * (pitch_rate - previous.pitch_rate - 0.5 * dt * (pitch_accel + previous.pitch_accel))
    residuals = eqx.tree_at(lambda r: r.pitching_moment, residuals, trapezoid)
    return residuals, (state, _PitchHistory(pitch, pitch_rate, pitch_accel))


def march(dt, x0, state0: TrimState, point_at, inputs, bases, free, equations):
    """March eq 3.38 from the moment-balanced start (x0, state0), q = qdot = 0.

    Step i ends at `point_at(*inputs[i])` and solves `equations` for the unknowns `free`, started
    from the previous step's values of them; the other unknowns are those of `bases[i]` (a batch
    of `_Unknowns`), or the previous step's where `bases` is None. Returns the states and pitch
    rates at every time, the start's included, with the step solves' convergence set.
    """
    history0 = _PitchHistory(state0.pitch_attitude, jnp.zeros_like(dt), jnp.zeros_like(dt))

    def step(carry, xs):
        x_previous, previous = carry
        kinematics, base = xs
        start = tuple(getattr(x_previous, n) for n in free)
        known = x_previous if base is None else replace_unknowns(base, free, start)
        x, _, (state, history), norm, ok = solve(
            _StepPoint(point_at(*kinematics), previous, dt), known, free, equations, equations_of=_step
        )
        return (x, history), (with_convergence(state, norm, ok), history.pitch_rate)

    _, (states, rates) = jax.lax.scan(step, (x0, history0), (inputs, bases))
    state = jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), state0, states)
    return state, jnp.concatenate([history0.pitch_rate[None], rates])
