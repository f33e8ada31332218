"""The maneuvering-flight equations of the second to fourth order, and their Newton solve.

They are the Appendix-A trim model's (`_trim`: blade-element rotor with first-harmonic
flapping, Beddoes inflow, fuselage, stabilizer) with the inertial terms added to its balances,
in the exact (not small-angle) forms that the trim solves:

    X (eq 3.9):   (T/W) sin alpha_TPP + D/W + sin gamma + (dV/dt) / g = 0
    Z (eq 3.10):  (T/W) cos alpha_TPP + L/W - cos gamma - V (dgamma/dt) / g = 0
    M (eq 3.32):  (M_MR + M_HS + M_F) / I_y = dq/dt        (= 0 in the second order)

with the trim's thrust and inflow equations and the compatibility relation
theta = alpha_TPP + gamma + beta_1c - theta_S (eq 3.37). The unknowns are the trim's five,
alpha_TPP, T/W, theta_0.75, lambda and beta_1c; a model solves some of the equations for some
of them (`solve`), the others given, by Newton's method (optimistix) with the trim's
tolerances, its convergence test and implicit gradients.

The pitch rate q enters through the stabilizer's angle of attack, alpha_HS + q x_HS / V (the
tail moves down as the nose pitches up): the pitch damping of the airframe. Inflow is frozen
(quasi-steady Beddoes at each instant).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, Bool, Float

from ... import units
from .. import _tip_path_plane, _trim
from .._trim import TrimState

Scalar = Float[Array, ""]
_G = units.GRAVITY_FT_S2


class FlightPoint(eqx.Module):
    """One instant of maneuvering flight: the trim problem's data plus dV/dt, V dgamma/dt and q."""

    flight: _trim._Flight
    accel_ft_s2: Scalar
    normal_accel_ft_s2: Scalar
    pitch_rate: Scalar


def flight_point(ac, params, airspeed, gamma, accel=0.0, normal_accel=0.0, pitch_rate=0.0) -> FlightPoint:
    """The instant at V, gamma (ft/s, rad) with dV/dt, V dgamma/dt and q, each of V's shape."""
    zero = jnp.zeros_like(airspeed)
    return FlightPoint(_trim._Flight(ac, params, airspeed, gamma), zero + accel, zero + normal_accel, zero + pitch_rate)


def maneuver_equations(x: _trim._Unknowns, point: FlightPoint) -> tuple[_trim._Residuals, TrimState]:
    """The trim equations (`_trim._evaluate`) with the inertial terms of eq 3.9, 3.10.

    The pitch rate adds q x_HS / V to the stabilizer's angle of attack, written as an
    incidence change so that the trim model's stabilizer loads and moment carry it.
    """
    flight = point.flight
    params = flight.params
    incidence = params.stabilizer_incidence + point.pitch_rate * params.stabilizer_arm_ft / flight.airspeed_ft_s
    flight = eqx.tree_at(lambda f: f.params.stabilizer_incidence, flight, incidence)
    residuals, state = _trim._evaluate(x, flight)
    residuals = eqx.tree_at(
        lambda r: (r.x_force, r.z_force),
        residuals,
        (residuals.x_force + point.accel_ft_s2 / _G, residuals.z_force - point.normal_accel_ft_s2 / _G),
    )
    return residuals, state


def initial_guess(point: FlightPoint) -> _trim._Unknowns:
    """The trim's starting point at the effective flight path angle gamma + (dV/dt)/g (eq 3.21)."""
    flight = point.flight
    gamma_eff = _tip_path_plane.effective_flight_path_angle(flight.gamma, point.accel_ft_s2)
    return _trim._initial_guess(eqx.tree_at(lambda f: f.gamma, flight, gamma_eff))


def replace_unknowns(x: _trim._Unknowns, names: tuple[str, ...], values) -> _trim._Unknowns:
    """`x` with the unknowns `names` set to `values`."""
    return eqx.tree_at(lambda u: tuple(getattr(u, n) for n in names), x, tuple(values))


def _root_find(fn, y0, args):
    """Newton's method as the trim solves it (same tolerances and step limit, implicit gradients)."""
    solver = _trim._default_solver(jnp.dtype(jnp.result_type(float)).name)
    return optx.root_find(
        fn, solver, y0, args, max_steps=_trim._MAX_STEPS, adjoint=optx.ImplicitAdjoint(), throw=False
    )


def _convergence(solution, residuals) -> tuple[Scalar, Bool[Array, ""]]:
    """(largest residual, converged) by the trim's test: solver success and residual below sqrt(eps).

    `residuals` are those of the equations solved (a pytree of scalars).
    """
    norm = jnp.max(jnp.abs(jnp.stack(jax.tree.leaves(residuals))))
    small = jnp.isfinite(norm) & (norm < jnp.sqrt(jnp.finfo(norm.dtype).eps))
    ok = (solution.result == optx.RESULTS.successful) & small
    return norm, ok


def with_convergence(state: TrimState, norm, ok) -> TrimState:
    """`state` carrying a solve's residual norm and convergence flag."""
    return eqx.tree_at(lambda s: (s.residual_norm, s.converged), state, (norm, ok))


def _partial(equations_of):
    """The residual function of a partial solve: `equations_of(x, point)` -> (named residuals,
    state), evaluated with the unknowns `free` at `free_values` and the rest at `known`."""

    def residuals(free_values, args):
        point, known, free, equations = args
        named, _ = equations_of(replace_unknowns(known, free, free_values), point)
        return tuple(getattr(named, e) for e in equations)

    return residuals


def solve(point, known: _trim._Unknowns, free: tuple[str, ...], equations: tuple[str, ...], equations_of=None):
    """Solve `equations` (names of `equations_of`'s residuals, default `maneuver_equations`) for the
    unknowns `free`, the others held at `known`; `point` is `equations_of`'s second argument.

    Returns (unknowns, residuals, state, residual norm, converged).
    """
    equations_of = maneuver_equations if equations_of is None else equations_of
    args = (point, known, free, equations)
    solution = _root_find(_partial(equations_of), tuple(getattr(known, n) for n in free), args)
    x = replace_unknowns(known, free, solution.value)
    residuals, state = equations_of(x, point)
    solved = tuple(getattr(residuals, e) for e in equations)
    return (x, residuals, state, *_convergence(solution, solved))


ALL_UNKNOWNS = ("alpha_tpp", "thrust_over_weight", "collective", "inflow_ratio", "beta_1c")  # every field of _trim._Unknowns
ALL_EQUATIONS = ("x_force", "z_force", "thrust", "inflow", "pitching_moment")  # every field of _trim._Residuals


def guess_with(point: FlightPoint, alpha, thrust_over_weight, beta_1c=None) -> _trim._Unknowns:
    """The start of a solve with alpha_TPP and T/W (and beta_1c) given: those, and the trim guess."""
    guess = replace_unknowns(initial_guess(point), ("alpha_tpp", "thrust_over_weight"), (alpha, thrust_over_weight))
    return guess if beta_1c is None else replace_unknowns(guess, ("beta_1c",), (beta_1c,))
