"""Lower-order longitudinal flight models of slow maneuvers (section 3.3, eq 3.12-3.39).

Four interchangeable models share one interface, `AbstractLongitudinalModel`:

| model | states y | controls u of time integration | equations |
| --- | --- | --- | --- |
| `FirstOrderModel` | V | alpha_TPP (gamma held), or alpha_TPP and gamma | eq 3.12-3.16; eq 3.30-3.31 |
| `SecondOrderModel` | V, gamma | alpha_TPP, T | eq 3.27-3.29 with the Appendix-A forces |
| `ThirdOrderModel` | V, q, theta | alpha_TPP, gamma | eq 3.34 (forces uncoupled from the pitch) |
| `FourthOrderModel` | V, gamma, q, theta | alpha_TPP, T, or theta_0.75, theta_1s | eq 3.32-3.38 |

and each is used the two ways of section 3.3: *inverse simulation* (`inverse`: V(t) and gamma(t)
given, the rotor state, controls and attitude along them) and *time integration*
(`vector_field` for diffrax: the controls given, the trajectory). The controls are samples over
time, linearly interpolated: `EffectiveControls` (alpha_TPP, T/W: eq 3.16, 3.29, 3.33),
`PathControls` (alpha_TPP, gamma, dgamma/dt: eq 3.31, 3.34) and `PitchControls` (collective
and longitudinal cyclic, the pilot's: eq 3.36).

**First order.** T = W, small angles and the flat-plate drag of eq 3.13 only (no H-force):

    dV/dt = -g (D/W + gamma) - g alpha_TPP,   D/W = rho V^2 f / (2 W)

(eq 3.12 prints -g{D/W - gamma}: the force balance, eq 3.9, has +gamma). Its inverse is
`quasi_static` in the small-angle form (eq 3.20; with gamma(t), eq 3.27/3.30:
T/W = 1 + V gamma'/g), so the first order adds no new algebra.

**Second and fourth order** use the Appendix-A trim model (`_trim`: blade-element rotor with
first-harmonic flapping, Beddoes inflow, fuselage, stabilizer) with the inertial terms added
to its balances, in the exact (not small-angle) forms that the trim solves:

    X (eq 3.9):   (T/W) sin alpha_TPP + D/W + sin gamma + (dV/dt) / g = 0
    Z (eq 3.10):  (T/W) cos alpha_TPP + L/W - cos gamma - V (dgamma/dt) / g = 0
    M (eq 3.32):  (M_MR + M_HS + M_F) / I_y = dq/dt        (= 0 in the second order)

with the trim's thrust and inflow equations and the compatibility relation
theta = alpha_TPP + gamma + beta_1c - theta_S (eq 3.37). The second order holds the pitching
moment balanced at every instant (q and its moments neglected, eq 3.25); the fourth order
integrates the pitch attitude from the moment, coupled back into the forces through the
fuselage and stabilizer angle of attack (eq 3.35).

**Third order** (eq 3.34): thrust eliminated by T/W = 1 + V gamma'/g (eq 3.27) and gamma a
control; the force balance in the seed's small-angle form with the effective drag of eq 3.14,
the flat-plate drag at zero fuselage angle of attack plus the rotor's H-force:

    dV/dt = -g D_EFF(V, alpha_TPP, T) / W - g alpha_TPP (1 + V gamma'/g) - g gamma,
    D_EFF = rho V^2 f / 2 + H_TPP,      dq/dt = M(V, alpha_TPP, T, theta, q, gamma) / I_y,   dtheta/dt = q

The blade-element rotor's thrust, inflow and H-force do not depend on the attitude, so "the
force balance equations are uncoupled from the pitching moment equation": V follows from the
controls alone and the pitch dynamics from V, alpha_TPP, T. The moment is the Appendix-A one.

**Pitch rate.** q enters the forces and moments through the stabilizer's angle of attack,
alpha_HS + q x_HS / V (the tail moves down as the nose pitches up): the pitch damping of the
airframe. Its quasi-steady effect on the rotor (section 3.3, eq 3.36: theta_0 and theta_1s
functions of q) is the longitudinal cyclic and collective that keep the tip-path plane pitching
with the shaft at the same thrust (`pitch_rate_control_increments`): the flapping is
quasi-static (its harmonic balance holds beta_1c constant over each revolution, dbeta_1c/dt
neglected in the flap equation), so the rotor sees the body's q. It changes the controls
only, the small change in the H-force it causes is neglected. Inflow is frozen (quasi-steady
Beddoes at each instant). The tip-path plane's own rate q_TPP = q - dbeta_1c/dt (eq 3.39) is
reported beside q.

**Fourth-order stepping (eq 3.38).** Steps of the output grid (half a rotor revolution by
default), trapezoidal in q and theta, each solved to convergence with the forces:

    q^i = q^(i-1) + dt/2 (qdot^i + qdot^(i-1)),   theta^i = theta^(i-1) + dt/2 (q^i + q^(i-1))

With theta^i = alpha_TPP^i + gamma^i + beta_1c^i - theta_S, the five unknowns of step i
(alpha_TPP, T/W, theta_0.75, lambda, beta_1c) solve the X, Z, thrust and inflow equations and
the trapezoid of q by Newton's method (optimistix), from the previous step's solution. The
third order steps the same trapezoid for beta_1c alone, its forces solved beforehand.

**Pitch controls** (fourth order, time integration): with theta_0.75 and theta_1s given, the
unknowns of each instant are alpha_TPP, T/W and lambda (beta_1c follows from theta by eq 3.37),
solved from the thrust and inflow equations and the flap equation's cyclic,
theta_1s = theta_1s,TPP(mu, lambda, theta_0.75) - beta_1c (eq 3.36) with the pitch-rate
increments added. The model is then the open-loop helicopter, whose pitch and speed modes
need not be stable: small errors in the controls grow along a long maneuver.

Sign conventions and units are those of `_trim` (radians, ft, s; lambda positive up, beta_1c
positive for the tip-path plane tilted forward).
"""

from __future__ import annotations

import abc
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, ArrayLike, Bool, Float

from .. import units
from ..aircraft import Rotorcraft
from . import _inflow, _tip_path_plane, _trim
from ._quasi_static import quasi_static
from ._rotor_blade_element import BladeElementRotor, span_integral
from ._trim import TrimState
from ._trim_parameters import TrimParameters

Scalar = Float[Array, ""]
_G = units.GRAVITY_FT_S2


# --- data ---------------------------------------------------------------------------------------


class ManeuverKinematics(eqx.Module):
    """V(t), gamma(t) and their derivatives at increasing times `time_s` (ft, s, rad).

    Arrays rather than a `Maneuver`, so that one compilation serves every maneuver with the
    same number of times.
    """

    time_s: Float[Array, " n"]
    airspeed_ft_s: Float[Array, " n"]
    accel_ft_s2: Float[Array, " n"]
    jerk_ft_s3: Float[Array, " n"]
    gamma: Float[Array, " n"]
    gamma_rate: Float[Array, " n"]

    @classmethod
    def from_maneuver(cls, man, times: Float[Array, " n"]) -> ManeuverKinematics:
        """Sample a `qsam_jax.trajectory.Maneuver` at `times` (differentiable in its fields)."""
        p = man(times)
        return cls(times, p.airspeed_ft_s, p.accel_ft_s2, p.jerk_ft_s3, p.gamma, p.gamma_rate)


class AbstractControls(eqx.Module):
    """Control histories of time integration: samples at increasing `time_s`, linearly
    interpolated between them (`__call__`). `variables` names the sampled fields, in the order
    `__call__` returns them (they are also the `inverse_simulation` Dataset's variable names);
    `kind` is the name `time_integration` knows them by."""

    time_s: eqx.AbstractVar[Float[Array, " n"]]
    variables: eqx.AbstractClassVar[tuple[str, ...]]
    kind: eqx.AbstractClassVar[str]

    def __call__(self, t: ArrayLike) -> tuple[Float[Array, "*t"], ...]:
        """The controls at time(s) `t`, in the order of `variables`."""
        return tuple(jnp.interp(t, self.time_s, getattr(self, name)) for name in self.variables)


class EffectiveControls(AbstractControls):
    """The effective controls alpha_TPP(t) and T(t)/W (eq 3.16, 3.29, 3.33); the first-order
    model reads `alpha_tpp` only (T = W, gamma held)."""

    time_s: Float[Array, " n"]
    alpha_tpp: Float[Array, " n"]
    thrust_over_weight: Float[Array, " n"]
    variables: ClassVar[tuple[str, ...]] = ("alpha_tpp", "thrust_over_weight")
    kind: ClassVar[str] = "effective"


class PathControls(AbstractControls):
    """alpha_TPP(t) and the flight path gamma(t), dgamma/dt(t) as controls (eq 3.31, 3.34): thrust
    eliminated by T/W = 1 + V gamma'/g (eq 3.27). `gamma_rate` is sampled, not differentiated
    from the interpolated `gamma`."""

    time_s: Float[Array, " n"]
    alpha_tpp: Float[Array, " n"]
    gamma: Float[Array, " n"]
    gamma_rate: Float[Array, " n"]
    variables: ClassVar[tuple[str, ...]] = ("alpha_tpp", "gamma", "gamma_rate")
    kind: ClassVar[str] = "path"


class PitchControls(AbstractControls):
    """The pilot's main-rotor controls (eq 3.36): collective theta_0.75(t) and longitudinal
    cyclic theta_1s(t) relative to the shaft, rad (the `collective` and `cyclic` of an inverse
    simulation)."""

    time_s: Float[Array, " n"]
    collective: Float[Array, " n"]
    cyclic: Float[Array, " n"]
    variables: ClassVar[tuple[str, ...]] = ("collective", "cyclic")
    kind: ClassVar[str] = "pitch"


CONTROL_KINDS: dict[str, type[AbstractControls]] = {
    cls.kind: cls for cls in (EffectiveControls, PathControls, PitchControls)
}


class ForwardProblem(eqx.Module):
    """The `args` of a model's `vector_field`: aircraft, trim parameters, controls, and the
    flight path angle that the first-order model holds under `EffectiveControls`."""

    ac: Rotorcraft
    params: TrimParameters
    controls: AbstractControls
    gamma: Scalar


def _rate(values: Float[Array, " n"], time_s: Float[Array, " n"]) -> Float[Array, " n"]:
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
            tpp_pitch_rate=_rate(state.alpha_tpp + state.gamma, time_s),
            converged=converged,
            residual_norm=residual_norm,
            **fields,
        )


# --- the maneuvering-flight equations: the trim model plus the inertial terms ---------------------


class _Point(eqx.Module):
    """One instant of maneuvering flight: the trim problem's data plus dV/dt, V dgamma/dt and q."""

    flight: _trim._Flight
    accel_ft_s2: Scalar
    normal_accel_ft_s2: Scalar
    pitch_rate: Scalar


def _point(ac, params, airspeed, gamma, accel=0.0, normal_accel=0.0, pitch_rate=0.0) -> _Point:
    zero = jnp.zeros_like(airspeed)
    return _Point(_trim._Flight(ac, params, airspeed, gamma), zero + accel, zero + normal_accel, zero + pitch_rate)


def _residuals(x: _trim._Unknowns, point: _Point) -> tuple[_trim._Residuals, TrimState]:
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


def _initial_guess(point: _Point) -> _trim._Unknowns:
    """The trim's starting point at the effective flight path angle gamma + (dV/dt)/g (eq 3.21)."""
    flight = point.flight
    gamma_eff = _tip_path_plane.effective_flight_path_angle(flight.gamma, point.accel_ft_s2)
    return _trim._initial_guess(eqx.tree_at(lambda f: f.gamma, flight, gamma_eff))


def _replace(x: _trim._Unknowns, names: tuple[str, ...], values) -> _trim._Unknowns:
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


def _with_convergence(state: TrimState, norm, ok) -> TrimState:
    return eqx.tree_at(lambda s: (s.residual_norm, s.converged), state, (norm, ok))


def _partial(equations_of):
    """The residual function of a partial solve: `equations_of(x, point)` -> (named residuals,
    state), evaluated with the unknowns `free` at `free_values` and the rest at `known`."""

    def residuals(free_values, args):
        point, known, free, equations = args
        named, _ = equations_of(_replace(known, free, free_values), point)
        return tuple(getattr(named, e) for e in equations)

    return residuals


def _solve(point, known: _trim._Unknowns, free: tuple[str, ...], equations: tuple[str, ...], equations_of=None):
    """Solve `equations` (names of `equations_of`'s residuals, default `_residuals`) for the
    unknowns `free`, the others held at `known`; `point` is `equations_of`'s second argument.

    Returns (unknowns, residuals, state, residual norm, converged).
    """
    equations_of = _residuals if equations_of is None else equations_of
    args = (point, known, free, equations)
    solution = _root_find(_partial(equations_of), tuple(getattr(known, n) for n in free), args)
    x = _replace(known, free, solution.value)
    residuals, state = equations_of(x, point)
    solved = tuple(getattr(residuals, e) for e in equations)
    return (x, residuals, state, *_convergence(solution, solved))


_ALL = ("alpha_tpp", "thrust_over_weight", "collective", "inflow_ratio", "beta_1c")
_ALL_EQUATIONS = ("x_force", "z_force", "thrust", "inflow", "pitching_moment")


def _quasi_static_trim(point: _Point) -> TrimState:
    """The second-order (quasi-static) state: all five equations, the pitching moment balanced."""
    _, _, state, norm, ok = _solve(point, _initial_guess(point), _ALL, _ALL_EQUATIONS)
    return _with_convergence(state, norm, ok)


def pitch_rate_control_increments(
    rotor: BladeElementRotor, mu: ArrayLike, pitch_rate_ratio: ArrayLike
) -> tuple[Float[Array, "..."], Float[Array, "..."]]:
    """(d theta_0.75, d theta_1s): the collective and longitudinal cyclic that hold the thrust
    and keep the tip-path plane pitching with the shaft at q (nose-up positive),
    `pitch_rate_ratio` = q / Omega (eq 3.36's dependence of the controls on q).

    A blade on a central hinge (or a teetering rotor) whose hub pitches at q feels the
    gyroscopic flap moment -2 (q / Omega) sin psi (psi = 0 aft): from the Coriolis acceleration
    2 q Omega r sin psi of its elements, I_b (beta'' + Omega^2 beta + 2 Omega q sin psi) = M_aero.
    With quasi-static flapping (beta_1c constant over the revolution) the tip-path plane turns
    with the shaft, and the first harmonic of the flap moment in TPP axes must balance
    <int r f_z sin psi dr> = 2 qbar / gamma (gamma the Lock number) instead of 0
    (`tpp_longitudinal_cyclic`). With the inflow and mu unchanged (thrust and alpha_TPP are set
    by the force balance), both equations are linear:

        D d theta_1s + mu I_2 d theta_a = 2 qbar / gamma,     D = I_3 / 2 + 3 mu^2 I_1 / 8
        (I_2 + mu^2 I_0 / 2) d theta_a + mu I_1 d theta_1s = 0      (thrust held)

    (I_n over [r0, B]). The cyclic grows by about 16 qbar / gamma: the classic lag of the
    tip-path plane behind a pitching shaft (W. Johnson, Helicopter Theory).
    """
    i0, i1, i2, i3 = (span_integral(n, rotor.root_cutout, rotor.tip_loss) for n in range(4))
    thrust_per_cyclic = mu * i1 / (i2 + 0.5 * mu**2 * i0)  # -d theta_a / d theta_1s at constant C_T
    flap_stiffness = 0.5 * i3 + 0.375 * mu**2 * i1 - mu * i2 * thrust_per_cyclic
    d_cyclic = 2.0 * pitch_rate_ratio / (rotor.lock_number * flap_stiffness)
    return -thrust_per_cyclic * d_cyclic, d_cyclic


def _pitch_rate_increments(ac, params, mu, pitch_rate):
    return pitch_rate_control_increments(_trim._blade_element_rotor(ac, params), mu, pitch_rate / ac.rotor_speed_rad_s)


def _pilot_controls(ac, params, state: TrimState, pitch_rate) -> dict:
    """The pilot's `collective` and `cyclic`: the rotor model's with the response to q added (eq 3.36)."""
    d_collective, d_cyclic = _pitch_rate_increments(ac, params, state.mu, pitch_rate)
    return {"collective": state.collective + d_collective, "cyclic": state.cyclic_1s + d_cyclic}


# --- eq 3.38: one trapezoidal step of the pitch dynamics ---------------------------------------------


class _PitchHistory(eqx.Module):
    """Pitch attitude, rate and acceleration at the end of a step (eq 3.38's carried values)."""

    pitch: Scalar
    pitch_rate: Scalar
    pitch_accel: Scalar


class _StepPoint(eqx.Module):
    """The data of one step: the instant it ends at, the previous step's pitch and the step."""

    point: _Point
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
    residuals, state = _residuals(x, eqx.tree_at(lambda p: p.pitch_rate, point, pitch_rate))
    pitch_accel = residuals.pitching_moment  # (M_MR + M_HS + M_F) / I_y
    trapezoid = 0.5 * dt * (pitch_rate - previous.pitch_rate - 0.5 * dt * (pitch_accel + previous.pitch_accel))
    residuals = eqx.tree_at(lambda r: r.pitching_moment, residuals, trapezoid)
    return residuals, (state, _PitchHistory(pitch, pitch_rate, pitch_accel))


def _march(dt, x0, state0: TrimState, point_at, inputs, bases, free, equations):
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
        known = x_previous if base is None else _replace(base, free, start)
        x, _, (state, history), norm, ok = _solve(
            _StepPoint(point_at(*kinematics), previous, dt), known, free, equations, equations_of=_step
        )
        return (x, history), (_with_convergence(state, norm, ok), history.pitch_rate)

    _, (states, rates) = jax.lax.scan(step, (x0, history0), (inputs, bases))
    state = jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), state0, states)
    return state, jnp.concatenate([history0.pitch_rate[None], rates])


# --- the models -----------------------------------------------------------------------------------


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


def _from_quasi_static(time, gamma_rate, state) -> LongitudinalSolution:
    """A `LongitudinalSolution` from a batch of `QuasiStaticState`s (the first order)."""
    return LongitudinalSolution.from_state(
        time,
        state,
        accel_ft_s2=state.accel_ft_s2,
        gamma_rate=gamma_rate,
        effective_inflow_angle=state.effective_inflow_angle,
        converged=jnp.ones_like(state.mu, dtype=bool),  # closed forms and a bracketed bisection
        residual_norm=jnp.zeros_like(state.mu),
    )


class FirstOrderModel(AbstractLongitudinalModel):
    """Eq 3.12-3.16: V the state, alpha_TPP the control, T = W, flat-plate drag (eq 3.13), small angles.

    Inverse simulation is eq 3.20 (`quasi_static`, small-angle form); a varying gamma(t) is
    taken as the second control of eq 3.30-3.31 (T/W = 1 + V gamma'/g). Time integration under
    `EffectiveControls` holds gamma at the initial trim's (eq 3.12, T/W not read); under
    `PathControls` it is eq 3.30. Linearised, dV/dt has the single root -rho V f g / W =
    -(dD/dV) / m (eq 3.16). `params` is not used: the first order has no rotor or airframe model.
    """

    order: ClassVar[int] = 1
    states: ClassVar[tuple[str, ...]] = ("airspeed_ft_s",)
    control_kinds: ClassVar[tuple[str, ...]] = ("effective", "path")

    def inverse(self, ac, params, kinematics) -> LongitudinalSolution:
        k = kinematics
        state = quasi_static(
            ac, k.airspeed_ft_s, k.gamma, k.accel_ft_s2, gamma_rate=k.gamma_rate, allow_beyond_quasi_static=True
        )
        return _from_quasi_static(k.time_s, k.gamma_rate, state)

    def initial_state(self, trim, args, t0) -> Float[Array, " 1"]:
        return jnp.stack([trim.airspeed_ft_s])

    def _path(self, t, args):
        """(alpha_TPP, gamma, dgamma/dt) at `t`."""
        if isinstance(args.controls, PathControls):
            return args.controls(t)
        alpha, _ = args.controls(t)
        return alpha, jnp.broadcast_to(args.gamma, jnp.shape(alpha)), jnp.zeros_like(alpha)

    def vector_field(self, t, y, args) -> Float[Array, " 1"]:
        """Eq 3.30: dV/dt = -g (D/W + gamma) - g (1 + V gamma'/g) alpha_TPP (eq 3.12 for gamma' = 0)."""
        ac, (alpha, gamma, gamma_rate) = args.ac, self._path(t, args)
        drag = _tip_path_plane.drag_over_weight(y[0], ac.flat_plate_area_ft2, ac.weight_lb, units.AIR_DENSITY_SLUG_FT3)
        return jnp.stack([-_G * (drag + gamma) - _G * (1.0 + y[0] * gamma_rate / _G) * alpha])

    def solution(self, ts, ys, args) -> LongitudinalSolution:
        accel = jax.vmap(self.vector_field, in_axes=(0, 0, None))(ts, ys, args)[:, 0]
        _, gamma, gamma_rate = self._path(ts, args)
        state = quasi_static(args.ac, ys[:, 0], gamma, accel, gamma_rate=gamma_rate, allow_beyond_quasi_static=True)
        return _from_quasi_static(ts, gamma_rate, state)


class _Rates(eqx.Module):
    """dV/dt, dgamma/dt and dq/dt at one instant of time integration."""

    accel_ft_s2: Scalar
    gamma_rate: Scalar
    pitch_accel: Scalar


def _from_trim_model(time, accel, gamma_rate, state: TrimState, ac, params, pitch_rate=None) -> LongitudinalSolution:
    """A `LongitudinalSolution` from a batch of Appendix-A states (the second to fourth order).

    `pitch_rate` is q where it is a state, and the pilot's controls then carry the rotor's
    response to it (eq 3.36); None (the second order, which neglects pitch rates) reports the
    rate of the attitude and the rotor model's controls.
    """
    if pitch_rate is None:
        pitch_rate = _rate(state.pitch_attitude, time)
        controls = {"collective": state.collective, "cyclic": state.cyclic_1s}
    else:
        controls = _pilot_controls(ac, params, state, pitch_rate)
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


def _known(point: _Point, alpha, thrust_over_weight, beta_1c=None) -> _trim._Unknowns:
    """The start of a solve with alpha_TPP and T/W (and beta_1c) given: those, and the trim guess."""
    guess = _replace(_initial_guess(point), ("alpha_tpp", "thrust_over_weight"), (alpha, thrust_over_weight))
    return guess if beta_1c is None else _replace(guess, ("beta_1c",), (beta_1c,))


def _integrated(model, ts, ys, args) -> tuple[TrimState, _Rates]:
    """The rotor state and rates at integrated states `ys` (second to fourth order)."""
    rates, state = jax.vmap(lambda t, y: model._state(t, y, args))(ts, ys)
    return state, rates


class SecondOrderModel(AbstractLongitudinalModel):
    """Eq 3.27-3.29: V and gamma the states, alpha_TPP and T the controls; pitch rates and
    moments neglected (the pitching moment balanced at each instant, eq 3.25).

    Forces, moments and the rotor are the Appendix-A trim model's (see the module docstring).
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

    def _state(self, t, y, args) -> tuple[_Rates, TrimState]:
        alpha, thrust_over_weight = args.controls(t)
        point = _point(args.ac, args.params, y[0], y[1])
        _, residuals, state, norm, ok = _solve(
            point,
            _known(point, alpha, thrust_over_weight),
            ("collective", "inflow_ratio", "beta_1c"),
            ("thrust", "inflow", "pitching_moment"),
        )
        rates = _Rates(-_G * residuals.x_force, _G * residuals.z_force / y[0], jnp.zeros_like(y[0]))
        return rates, _with_convergence(state, norm, ok)

    def vector_field(self, t, y, args) -> Float[Array, " 2"]:
        """dV/dt = -g X, dgamma/dt = (g / V) Z, X and Z the force balances at zero acceleration."""
        rates, _ = self._state(t, y, args)
        return jnp.stack([rates.accel_ft_s2, rates.gamma_rate])

    def solution(self, ts, ys, args) -> LongitudinalSolution:
        state, rates = _integrated(self, ts, ys, args)
        return _from_trim_model(ts, rates.accel_ft_s2, rates.gamma_rate, state, args.ac, args.params)


@eqx.filter_jit
def _second_order_inverse(ac, params, k: ManeuverKinematics) -> LongitudinalSolution:
    def state_at(airspeed, gamma, accel, normal_accel):
        return _quasi_static_trim(_point(ac, params, airspeed, gamma, accel, normal_accel))

    state = jax.vmap(state_at)(k.airspeed_ft_s, k.gamma, k.accel_ft_s2, k.airspeed_ft_s * k.gamma_rate)
    return _from_trim_model(k.time_s, k.accel_ft_s2, k.gamma_rate, state, ac, params)


# --- the third order (eq 3.34) ----------------------------------------------------------------------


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


def _third_order_equations(x: _trim._Unknowns, point: _Point) -> tuple[_trim._Residuals, TrimState]:
    """The Appendix-A equations with eq 3.34's X-force, (dV/dt - its dV/dt) / g, in place of eq 3.9's."""
    residuals, state = _residuals(x, point)
    x_force = (point.accel_ft_s2 - _third_order_accel(point.flight.ac, state, point.flight.gamma)) / _G
    return eqx.tree_at(lambda r: r.x_force, residuals, x_force), state


_THIRD_ORDER_FORCES = (("alpha_tpp", "collective", "inflow_ratio"), ("x_force", "thrust", "inflow"))


@eqx.filter_jit
def _third_order_inverse(ac, params, k: ManeuverKinematics) -> LongitudinalSolution:
    dt = k.time_s[1] - k.time_s[0]
    thrust = _third_order_thrust(k.airspeed_ft_s, k.gamma_rate)

    def point_at(airspeed, gamma, accel):
        return _point(ac, params, airspeed, gamma, accel)

    # The forces first, at every time: they do not depend on the attitude (the rotor's loads are
    # in tip-path-plane axes, the drag is the flat plate's at zero fuselage angle of attack).
    def forces_at(airspeed, gamma, accel, thrust_over_weight):
        point = point_at(airspeed, gamma, accel)
        known = _replace(_initial_guess(point), ("thrust_over_weight",), (thrust_over_weight,))
        x, _, _, norm, ok = _solve(point, known, *_THIRD_ORDER_FORCES, equations_of=_third_order_equations)
        return x, norm, ok

    kinematics = (k.airspeed_ft_s, k.gamma, k.accel_ft_s2)
    forces, force_norm, force_ok = jax.vmap(forces_at)(*kinematics, thrust)
    # Then the pitch dynamics: the moment balanced at the first time (q = 0), eq 3.38 after.
    first = point_at(*(a[0] for a in kinematics))
    x0 = jax.tree.map(lambda a: a[0], forces)
    x0, _, state0, norm0, ok0 = _solve(first, x0, ("beta_1c",), ("pitching_moment",))
    rest = jax.tree.map(lambda a: a[1:], forces)
    state, pitch_rate = _march(
        dt, x0, _with_convergence(state0, norm0, ok0), point_at, tuple(a[1:] for a in kinematics), rest,
        ("beta_1c",), ("pitching_moment",),
    )
    state = _with_convergence(
        state, jnp.maximum(state.residual_norm, force_norm), state.converged & force_ok
    )
    return _from_trim_model(k.time_s, k.accel_ft_s2, k.gamma_rate, state, ac, params, pitch_rate)


class ThirdOrderModel(AbstractLongitudinalModel):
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
        point = _point(args.ac, args.params, trim.airspeed_ft_s, gamma)
        known = _known(point, alpha, _third_order_thrust(trim.airspeed_ft_s, gamma_rate))
        _, _, state, _, _ = _solve(
            point, known, ("collective", "inflow_ratio", "beta_1c"), ("thrust", "inflow", "pitching_moment")
        )
        return jnp.stack([trim.airspeed_ft_s, jnp.zeros_like(alpha), state.pitch_attitude])

    def _state(self, t, y, args) -> tuple[_Rates, TrimState]:
        airspeed, pitch_rate, pitch = y
        alpha, gamma, gamma_rate = args.controls(t)
        point = _point(args.ac, args.params, airspeed, gamma, pitch_rate=pitch_rate)
        beta_1c = pitch - alpha - gamma + args.params.shaft_tilt  # eq 3.37
        known = _known(point, alpha, _third_order_thrust(airspeed, gamma_rate), beta_1c)
        _, residuals, state, norm, ok = _solve(point, known, ("collective", "inflow_ratio"), ("thrust", "inflow"))
        rates = _Rates(_third_order_accel(args.ac, state, gamma), gamma_rate, residuals.pitching_moment)
        return rates, _with_convergence(state, norm, ok)

    def vector_field(self, t, y, args) -> Float[Array, " 3"]:
        """Eq 3.34: dV/dt as above, dq/dt = M / I_y, dtheta/dt = q."""
        rates, _ = self._state(t, y, args)
        return jnp.stack([rates.accel_ft_s2, rates.pitch_accel, y[1]])

    def solution(self, ts, ys, args) -> LongitudinalSolution:
        state, rates = _integrated(self, ts, ys, args)
        return _from_trim_model(ts, rates.accel_ft_s2, rates.gamma_rate, state, args.ac, args.params, ys[:, 1])


# --- the fourth order (eq 3.32-3.38) ----------------------------------------------------------------


@eqx.filter_jit
def _fourth_order_inverse(ac, params, k: ManeuverKinematics) -> LongitudinalSolution:
    dt = k.time_s[1] - k.time_s[0]

    def point_at(airspeed, gamma, accel, gamma_rate):
        return _point(ac, params, airspeed, gamma, accel, airspeed * gamma_rate)

    # Start from the quasi-static state at the first time: q = qdot = 0, the moment balanced.
    kinematics = (k.airspeed_ft_s, k.gamma, k.accel_ft_s2, k.gamma_rate)
    first = point_at(*(a[0] for a in kinematics))
    x0, _, state0, norm0, ok0 = _solve(first, _initial_guess(first), _ALL, _ALL_EQUATIONS)
    state, pitch_rate = _march(
        dt, x0, _with_convergence(state0, norm0, ok0), point_at, tuple(a[1:] for a in kinematics), None,
        _ALL, _ALL_EQUATIONS,
    )
    return _from_trim_model(k.time_s, k.accel_ft_s2, k.gamma_rate, state, ac, params, pitch_rate)


class _ControlledPoint(eqx.Module):
    """One instant of the fourth order under the pilot's controls: the flight, attitude, controls."""

    point: _Point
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
    d_collective, d_cyclic = _pitch_rate_increments(ac, params, mu, point.pitch_rate)
    beta_1c = c.pitch - x.alpha_tpp - gamma + params.shaft_tilt
    x = _replace(x, ("collective", "beta_1c"), (c.collective - d_collective, beta_1c))
    r, state = _residuals(x, point)
    cyclic = state.cyclic_1s + d_cyclic - c.cyclic
    return _ControlledResiduals(r.x_force, r.z_force, r.thrust, r.inflow, cyclic, r.pitching_moment), state


class FourthOrderModel(AbstractLongitudinalModel):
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

    def _state(self, t, y, args) -> tuple[_Rates, TrimState]:
        airspeed, gamma, pitch_rate, pitch = y
        point = _point(args.ac, args.params, airspeed, gamma, pitch_rate=pitch_rate)
        if isinstance(args.controls, PitchControls):
            collective, cyclic = args.controls(t)
            _, residuals, state, norm, ok = _solve(
                _ControlledPoint(point, pitch, collective, cyclic),
                _initial_guess(point),
                ("alpha_tpp", "thrust_over_weight", "inflow_ratio"),
                ("thrust", "inflow", "cyclic"),
                equations_of=_controlled_equations,
            )
        else:
            alpha, thrust_over_weight = args.controls(t)
            beta_1c = pitch - alpha - gamma + args.params.shaft_tilt  # eq 3.37
            _, residuals, state, norm, ok = _solve(
                point,
                _known(point, alpha, thrust_over_weight, beta_1c),
                ("collective", "inflow_ratio"),
                ("thrust", "inflow"),
            )
        rates = _Rates(-_G * residuals.x_force, _G * residuals.z_force / airspeed, residuals.pitching_moment)
        return rates, _with_convergence(state, norm, ok)

    def vector_field(self, t, y, args) -> Float[Array, " 4"]:
        """Eq 3.35: dV/dt = -g X, dgamma/dt = (g / V) Z, dq/dt = M / I_y, dtheta/dt = q."""
        rates, _ = self._state(t, y, args)
        return jnp.stack([rates.accel_ft_s2, rates.gamma_rate, rates.pitch_accel, y[2]])

    def solution(self, ts, ys, args) -> LongitudinalSolution:
        state, rates = _integrated(self, ts, ys, args)
        return _from_trim_model(ts, rates.accel_ft_s2, rates.gamma_rate, state, args.ac, args.params, ys[:, 2])


LONGITUDINAL_MODELS: dict[int, type[AbstractLongitudinalModel]] = {
    model.order: model for model in (FirstOrderModel, SecondOrderModel, ThirdOrderModel, FourthOrderModel)
}
