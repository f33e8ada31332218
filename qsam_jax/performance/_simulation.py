"""Running the lower-order flight models: inverse simulation, time integration, quasi-static limits.

The entry points take a model (`order=1, 2, 3, 4` or any `AbstractLongitudinalModel`) and return
labelled results (`xarray.Dataset` over time, angles in rad, `units` attributes), each beside
the steady flight at the same airspeed and flight path angle ("trim_*" variables, the seed's
dashed lines in Fig. 4.25-4.31) and the tip-path-plane pitch-rate estimate of eq 3.23. The
differentiable work is the models' own (`_flight_models`); this module checks the request,
compiles once per shape, refuses failed solves and labels the result.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import Array, ArrayLike, Float

from .._validation import check_choice, check_range
from ..aircraft import Rotorcraft
from . import _trim
from ._flight_models import (
    CONTROL_KINDS,
    LONGITUDINAL_MODELS,
    AbstractControls,
    AbstractLongitudinalModel,
    ForwardProblem,
    LongitudinalSolution,
    ManeuverKinematics,
    SecondOrderModel,
)
from ._quasi_static import QUASI_STATIC_ACCEL_LIMIT_G, QUASI_STATIC_JERK_LIMIT_G_S, quasi_static
from ._trim import TrimState
from ._trim_parameters import TrimParameters, load_trim_parameters

# Fig. 4.25: the slow deceleration, which the seed calls quasi-static, stays below this in its transients.
QUASI_STATIC_PITCH_RATE_LIMIT = 4e-4  # |q / Omega|
# "Nearly identical" second- and fourth-order results (section 3.3): alpha_TPP and theta within these.
ORDERS_AGREE_ALPHA_DEG = 0.1
ORDERS_AGREE_PITCH_DEG = 0.5
STEPS_PER_REVOLUTION = 2  # the seed's half-revolution time step (eq 3.38)


def _model(order) -> AbstractLongitudinalModel:
    if isinstance(order, AbstractLongitudinalModel):
        return order
    if order not in LONGITUDINAL_MODELS:
        orders = sorted(LONGITUDINAL_MODELS)
        raise ValueError(f"order = {order!r} is not one of {orders} (or an AbstractLongitudinalModel)")
    return LONGITUDINAL_MODELS[order]()


def _arrays(ac: Rotorcraft, params: TrimParameters | None):
    """`ac` and its trim parameters with every leaf a (non-weak) float array, as `trim` takes them."""
    params = load_trim_parameters(ac.name) if params is None else params
    dtype = jnp.result_type(float)
    return jax.tree.map(lambda leaf: jnp.asarray(leaf, dtype=dtype), (ac, params))


def _beyond_quasi_static(man) -> str | None:
    """Why `man` is past the seed's bounds on |dV/dt| and |d2V/dt2| (section 5.1.1), or None."""
    bounds = man.quasi_static_bounds()
    if bounds["within"]:
        return None
    return (
        f"maneuver {man.name!r} is beyond the quasi-static bounds of section 5.1.1 (peak |dV/dt| = "
        f"{bounds['peak_accel_g']:.4g} g, limit {QUASI_STATIC_ACCEL_LIMIT_G:g} g; peak |d2V/dt2| = "
        f"{bounds['peak_jerk_g_s']:.4g} g/s, limit {QUASI_STATIC_JERK_LIMIT_G_S:g} g/s); "
        "pass allow_beyond_quasi_static=True to compute it anyway"
    )


def _times(ac: Rotorcraft, man, dt, n) -> Float[Array, " n"]:
    """The output grid: `man.times(dt, n)`, half a rotor revolution apart when neither is given."""
    if dt is None and n is None:
        dt = float(ac.revolution_period_s) / STEPS_PER_REVOLUTION
    times = man.times(dt=dt, n=n)
    if times.size < 2:
        raise ValueError(f"the time grid has {times.size} point(s); a simulation needs at least 2")
    return times


def _refuse_unconverged(solution: LongitudinalSolution, what: str) -> None:
    failed = ~np.asarray(solution.converged)
    if np.any(failed):
        times = np.asarray(solution.time_s)[failed]
        residual = np.asarray(solution.residual_norm)[failed]
        cases = "; ".join(f"t = {t:.4g} s (residual {r:.2e})" for t, r in list(zip(times, residual))[:5])
        raise ValueError(
            f"{what}: the flight-model equations have no converged solution at {failed.sum()} of "
            f"{failed.size} times: {cases}"
        )


def _check_envelope(ac: Rotorcraft, airspeed, gamma) -> None:
    """Refuse, in the caller's terms, the flight conditions `trim` would (mu > 0.4, |gamma| > 30 deg)."""
    top_speed = _trim.MAX_ADVANCE_RATIO * float(ac.tip_speed_ft_s)
    check_range("airspeed_ft_s", airspeed, 0.0, top_speed, lower_inclusive=False, units="ft/s")
    check_range("gamma", gamma, -_trim.MAX_FLIGHT_PATH_ANGLE, _trim.MAX_FLIGHT_PATH_ANGLE, units="rad")


def _solve_inverse(ac, man, model, params, dt, n, allow_beyond_quasi_static):
    """Checked inverse simulation: (ac, params as arrays, kinematics, solution)."""
    if not allow_beyond_quasi_static and (reason := _beyond_quasi_static(man)):
        raise ValueError(reason)
    ac, params = _arrays(ac, params)
    kinematics = ManeuverKinematics.from_maneuver(man, _times(ac, man, dt, n))
    _check_envelope(ac, np.asarray(kinematics.airspeed_ft_s), np.asarray(kinematics.gamma))
    solution = model.inverse(ac, params, kinematics)
    _refuse_unconverged(solution, f"inverse simulation of {man.name!r} ({type(model).__name__})")
    return ac, params, kinematics, solution


# --- labelled results ---------------------------------------------------------------------------

_VARIABLES = {
    "airspeed_ft_s": ("ft/s", "airspeed V"),
    "accel_ft_s2": ("ft/s^2", "acceleration along the path dV/dt"),
    "jerk_ft_s3": ("ft/s^3", "jerk d2V/dt2"),
    "gamma": ("rad", "flight path angle"),
    "gamma_rate": ("rad/s", "flight path angle rate"),
    "x_ft": ("ft", "horizontal distance flown"),
    "z_ft": ("ft", "height change"),
    "alpha_tpp": ("rad", "tip-path-plane angle of attack"),
    "thrust_over_weight": ("1", "thrust over weight T/W"),
    "thrust_coefficient": ("1", "thrust coefficient C_T"),
    "mu": ("1", "advance ratio V cos(alpha_TPP) / (Omega R)"),
    "inflow_ratio": ("1", "inflow ratio lambda / (Omega R), positive up"),
    "induced_velocity_ft_s": ("ft/s", "mean induced velocity v_I"),
    "effective_inflow_angle": ("rad", "effective inflow angle chi''"),
    "collective": ("rad", "collective pitch theta_0.75"),
    "cyclic": ("rad", "longitudinal cyclic pitch theta_1s"),
    "pitch": ("rad", "pitch attitude theta"),
    "pitch_rate": ("rad/s", "pitch rate q"),
    "tpp_pitch_rate": ("rad/s", "tip-path-plane pitch rate q_TPP = q - dbeta_1c/dt (eq 3.39)"),
    "beta_1c": ("rad", "longitudinal flapping beta_1c relative to the shaft, positive forward"),
    "pitch_rate_estimate": ("rad/s", "tip-path-plane pitch rate estimate of eq 3.23 (flat-plate drag, eq 3.13)"),
    "residual_norm": ("1", "largest scaled residual of the flight-model equations"),
}
_TRIM_VARIABLES = (
    "alpha_tpp",
    "thrust_over_weight",
    "thrust_coefficient",
    "mu",
    "inflow_ratio",
    "effective_inflow_angle",
    "collective",
    "cyclic",
    "pitch",
    "beta_1c",
)


def _flight_path(time_s, airspeed_ft_s, gamma) -> tuple[np.ndarray, np.ndarray]:
    """(x, z) flown from the first time: dx/dt = V cos(gamma), dz/dt = V sin(gamma), trapezoidal rule."""
    time_s, airspeed_ft_s, gamma = map(np.asarray, (time_s, airspeed_ft_s, gamma))

    def integral(rate):
        return np.concatenate([[0.0], np.cumsum(0.5 * np.diff(time_s) * (rate[1:] + rate[:-1]))])

    return integral(airspeed_ft_s * np.cos(gamma)), integral(airspeed_ft_s * np.sin(gamma))


def _steady(ac, params, solution: LongitudinalSolution) -> LongitudinalSolution:
    """Trim (Appendix A) at each of the solution's (V, gamma), for the "trim_*" variables.

    Solved as the second order with its inertial terms zero, which are the trim's equations,
    solver and starting point (`_trim._evaluate`, `_trim._initial_guess`): the same numbers
    as `trim`, from the second order's compiled program for this number of times.
    """
    zero = jnp.zeros_like(solution.time_s)
    steady = ManeuverKinematics(solution.time_s, solution.airspeed_ft_s, zero, zero, solution.gamma, zero)
    result = SecondOrderModel().inverse(ac, params, steady)
    _refuse_unconverged(result, "trim at the simulated airspeeds and flight path angles")
    return result


def _dataset(ac, params, solution: LongitudinalSolution, model, attrs: dict, jerk=None) -> xr.Dataset:
    """The solution as a Dataset over `time`, with the trim values and the eq 3.23 estimate."""
    fields = {name: getattr(solution, name) for name in _VARIABLES if getattr(solution, name, None) is not None}
    fields["x_ft"], fields["z_ft"] = _flight_path(solution.time_s, solution.airspeed_ft_s, solution.gamma)
    if jerk is not None:
        fields["jerk_ft_s3"] = jerk
        fields["pitch_rate_estimate"] = quasi_static(
            ac, solution.airspeed_ft_s, solution.gamma, solution.accel_ft_s2, jerk_ft_s3=jerk,
            allow_beyond_quasi_static=True,
        ).tpp_pitch_rate
    variables = {
        name: ("time", np.asarray(fields[name]), {"units": unit, "long_name": long_name})
        for name, (unit, long_name) in _VARIABLES.items()
        if name in fields
    }
    steady = _steady(ac, params, solution)
    for name in _TRIM_VARIABLES:
        unit, long_name = _VARIABLES[name]
        variables[f"trim_{name}"] = (
            "time", np.asarray(getattr(steady, name)), {"units": unit, "long_name": f"{long_name} in trim"}
        )
    time = ("time", np.asarray(solution.time_s), {"units": "s", "long_name": "time from the maneuver centre"})
    attrs = {
        **attrs,
        "aircraft": ac.name,
        "model": type(model).__name__,
        "order": model.order,
        "trim_variables": "steady flight (Appendix-A trim) at the same airspeed and flight path angle",
    }
    return xr.Dataset(variables, coords={"time": time}, attrs=attrs)


# --- entry points ---------------------------------------------------------------------------------


def inverse_simulation(
    ac: Rotorcraft,
    man,
    order: int | AbstractLongitudinalModel = 2,
    *,
    params: TrimParameters | None = None,
    dt: float | None = None,
    n: int | None = None,
    allow_beyond_quasi_static: bool = False,
) -> xr.Dataset:
    """The controls and rotor state along a prescribed maneuver V(t), gamma(t) (section 3.3).

    **Arguments:**

    - `ac`: the `Rotorcraft` (with built-in trim parameters, or give `params`).
    - `man`: a `qsam_jax.trajectory.Maneuver`.
    - `order`: 1, 2, 3 or 4 (`FirstOrderModel`, `SecondOrderModel`, `ThirdOrderModel`,
      `FourthOrderModel`), or a model.
    - `params`: the `TrimParameters`; `None` loads those of `ac.name`.
    - `dt`, `n`: the time grid, `man.times(dt, n)`; neither given, half a rotor revolution
      (the fourth order's step of eq 3.38) across the maneuver's window.
    - `allow_beyond_quasi_static`: simulate maneuvers past |dV/dt| <= 0.1 g or |d2V/dt2| <= 0.01 g/s
      (section 5.1.1, e.g. the 0.5 g quick stop of Fig. 4.27); otherwise they are refused.

    **Returns:** an `xarray.Dataset` over `time` (s) with the kinematics (airspeed_ft_s,
    accel_ft_s2, jerk_ft_s3, gamma, gamma_rate, x_ft, z_ft), the model's alpha_tpp,
    thrust_over_weight, thrust_coefficient, mu, inflow_ratio, induced_velocity_ft_s,
    effective_inflow_angle and tpp_pitch_rate, from the second order on also collective,
    cyclic, pitch, pitch_rate and beta_1c; pitch_rate_estimate (eq 3.23 with the flat-plate
    drag of eq 3.13, `quasi_static`'s), and "trim_*" for steady flight at the same V and gamma.
    Angles in rad; every variable has `units` and `long_name`.

    **Raises:** `ValueError` for an unknown order, a grid of fewer than two points, a maneuver
    past the quasi-static bounds (unless allowed), V / (Omega R) > 0.4 or |gamma| > 30 deg
    anywhere on the grid, and times where the model's equations do not converge.
    For gradients use the model's `inverse` with `ManeuverKinematics.from_maneuver`.
    """
    model = _model(order)
    ac, params, kinematics, solution = _solve_inverse(ac, man, model, params, dt, n, allow_beyond_quasi_static)
    dt_s = float(kinematics.time_s[1] - kinematics.time_s[0])
    attrs = {"maneuver": man.name, "kind": "inverse simulation", "dt_s": dt_s}
    return _dataset(ac, params, solution, model, attrs, jerk=kinematics.jerk_ft_s3)


def _as_controls(controls, model: AbstractLongitudinalModel, control_kind: str | None) -> AbstractControls:
    """The controls as given, or read from a Dataset over `time` (such as `inverse_simulation`'s):
    those of `control_kind`, by default the model's first; refused where the model takes none such."""
    kinds = model.control_kinds
    if isinstance(controls, AbstractControls):
        kind = controls.kind
    elif isinstance(controls, xr.Dataset):
        kind = kinds[0] if control_kind is None else control_kind
        check_choice("control_kind", kind, tuple(CONTROL_KINDS))
    else:
        raise ValueError(f"controls must be an AbstractControls or an xarray.Dataset, not {type(controls).__name__}")
    if control_kind is not None and kind != control_kind:
        given = f"{kind!r} ({type(controls).__name__})"
        raise ValueError(f"control_kind = {control_kind!r} but the controls given are {given}")
    if kind not in kinds:
        raise ValueError(
            f"{type(model).__name__} (order {model.order}) is not driven by {kind!r} controls; it takes {list(kinds)}"
        )
    if isinstance(controls, AbstractControls):
        return controls
    cls = CONTROL_KINDS[kind]
    missing = [name for name in ("time", *cls.variables) if name not in controls.variables]
    if missing:
        raise ValueError(f"controls Dataset lacks {missing!r} (the {kind} controls over 'time')")
    dtype = jnp.result_type(float)
    return cls(*(jnp.asarray(controls[name].values, dtype=dtype) for name in ("time", *cls.variables)))


@eqx.filter_jit
def _integrate(model, problem: ForwardProblem, y0, ts, rtol, atol, max_steps):
    """diffrax Tsit5 with PID step control from ts[0], saved at `ts`; (ys, result)."""
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model.vector_field),
        diffrax.Tsit5(),
        ts[0],
        ts[-1],
        None,
        y0,
        args=problem,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=max_steps,
        throw=False,
    )
    return sol.ys, sol.result


@eqx.filter_jit
def _initial_state(model, trim: TrimState, problem: ForwardProblem, t0):
    trim = jax.tree.map(lambda leaf: jnp.asarray(leaf, dtype=t0.dtype), trim)
    return model.initial_state(trim, problem, t0)


@eqx.filter_jit
def _solution(model, ts, ys, problem: ForwardProblem) -> LongitudinalSolution:
    """The model's rotor state and controls at the integrated states, compiled once per shape."""
    return model.solution(ts, ys, problem)


def time_integration(
    ac: Rotorcraft,
    controls: AbstractControls | xr.Dataset,
    order: int | AbstractLongitudinalModel = 2,
    *,
    initial_trim: TrimState,
    control_kind: str | None = None,
    t: ArrayLike | None = None,
    params: TrimParameters | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    max_steps: int = 16384,
) -> xr.Dataset:
    """The trajectory flown under given control histories (section 3.3, time integration).

    **Arguments:**

    - `ac`: the `Rotorcraft`.
    - `controls`: `EffectiveControls` (alpha_TPP, T/W), `PathControls` (alpha_TPP, gamma,
      dgamma/dt) or `PitchControls` (collective theta_0.75, longitudinal cyclic theta_1s), or a
      Dataset over `time` holding their variables (such as `inverse_simulation`'s);
      interpolated linearly between its times.
    - `order`: 1, 2, 3 or 4, or a model. Each takes some kinds of controls (`control_kinds`):
      order 1 "effective" (alpha_TPP only, gamma held at the initial trim's, eq 3.12) or "path"
      (eq 3.30); order 2 "effective" (eq 3.28); order 3 "path" (eq 3.34); order 4 "effective"
      (eq 3.35) or "pitch" (the collective and cyclic, eq 3.36: the open-loop helicopter).
    - `initial_trim`: the steady state at the first time (a scalar `TrimState` from `trim`):
      V, gamma, theta, with q = 0 (the third order starts at the attitude that balances its
      moment under the controls at t[0]).
    - `control_kind`: which controls to read from a Dataset: "effective", "path" or "pitch";
      `None` takes the model's first (order 3: "path", the others "effective").
    - `t`: increasing output times within the controls' span; integration starts at t[0]
      (default: the controls' times).
    - `params`: the `TrimParameters`; `None` loads those of `ac.name`.
    - `rtol`, `atol`, `max_steps`: diffrax's PID step-size control of the Tsit5 solver.

    **Returns:** a Dataset over `time` like `inverse_simulation`'s (without jerk and the eq 3.23
    estimate): the integrated states, the controls and the rotor state they give, the trim
    values; `attrs["control_kind"]` says which controls drove it.

    **Raises:** `ValueError` for bad times, an unknown order, controls the model does not take
    or a Dataset lacking them, a failed integration or inner solve.
    """
    model = _model(order)
    controls = _as_controls(controls, model, control_kind)
    ac, params = _arrays(ac, params)
    span = np.asarray(controls.time_s)
    ts = jnp.asarray(span if t is None else t, dtype=jnp.result_type(float))
    times = np.asarray(ts)
    if times.ndim != 1 or times.size < 2 or np.any(np.diff(times) <= 0) or np.any(np.diff(span) <= 0):
        raise ValueError("t and the controls' time_s must each be increasing 1-d arrays of at least 2 times")
    check_range("t (within the controls' times)", times, float(span[0]), float(span[-1]), units="s")
    if np.shape(initial_trim.airspeed_ft_s) != ():
        raise ValueError("initial_trim must be one trim state (a scalar TrimState)")
    problem = ForwardProblem(ac, params, controls, jnp.asarray(initial_trim.gamma, dtype=ts.dtype))
    y0 = _initial_state(model, initial_trim, problem, ts[0])
    ys, result = _integrate(model, problem, y0, ts, rtol, atol, max_steps)
    if result != diffrax.RESULTS.successful:
        raise ValueError(f"time integration ({type(model).__name__}) failed: {diffrax.RESULTS[result]}")
    solution = _solution(model, ts, ys, problem)
    _refuse_unconverged(solution, f"time integration ({type(model).__name__})")
    return _dataset(ac, params, solution, model, {"kind": "time integration", "control_kind": controls.kind})


def quasi_static_report(
    ac: Rotorcraft,
    man,
    *,
    params: TrimParameters | None = None,
    dt: float | None = None,
    n: int | None = None,
) -> dict[str, float | bool]:
    """Whether `man` is quasi-static by the seed's criteria (sections 3.3, 4.3, 5.1.1), with the numbers.

    Runs the second- and fourth-order inverse simulations on the grid of `inverse_simulation`
    and checks

    - `accel_within`: peak |dV/dt| <= 0.1 g, and `jerk_within`: peak |d2V/dt2| <= 0.01 g/s;
    - `pitch_rate_within`: peak |q / Omega| and |q_TPP / Omega| of the fourth order <= 4e-4,
      the slow deceleration's transient peak in Fig. 4.25;
    - `orders_agree`: the two orders' alpha_TPP within 0.1 deg and pitch attitudes within
      0.5 deg everywhere ("nearly identical", section 3.3).

    **Returns:** a dict of plain floats and bools (and the maneuver's name): those flags,
    `within` (all four), the peaks (`peak_accel_g`, `peak_jerk_g_s`, `peak_pitch_rate_ratio`,
    `peak_tpp_pitch_rate_ratio`, `max_alpha_difference_deg`, `max_pitch_difference_deg`) and
    the limits they were held to. Inner solves of time integration are checked at the output
    times.
    """
    results = {
        order: _solve_inverse(ac, man, LONGITUDINAL_MODELS[order](), params, dt, n, allow_beyond_quasi_static=True)
        for order in (2, 4)
    }
    (ac_arrays, _, _, second), (_, _, _, fourth) = results[2], results[4]
    omega = float(ac_arrays.rotor_speed_rad_s)
    bounds = man.quasi_static_bounds()
    peak_q = float(np.max(np.abs(fourth.pitch_rate))) / omega
    peak_q_tpp = float(np.max(np.abs(fourth.tpp_pitch_rate))) / omega
    alpha_difference = float(np.rad2deg(np.max(np.abs(fourth.alpha_tpp - second.alpha_tpp))))
    pitch_difference = float(np.rad2deg(np.max(np.abs(fourth.pitch - second.pitch))))
    pitch_rate_within = max(peak_q, peak_q_tpp) <= QUASI_STATIC_PITCH_RATE_LIMIT
    orders_agree = alpha_difference <= ORDERS_AGREE_ALPHA_DEG and pitch_difference <= ORDERS_AGREE_PITCH_DEG
    return {
        "maneuver": man.name,
        "peak_accel_g": bounds["peak_accel_g"],
        "peak_jerk_g_s": bounds["peak_jerk_g_s"],
        "peak_pitch_rate_ratio": peak_q,
        "peak_tpp_pitch_rate_ratio": peak_q_tpp,
        "max_alpha_difference_deg": alpha_difference,
        "max_pitch_difference_deg": pitch_difference,
        "accel_limit_g": QUASI_STATIC_ACCEL_LIMIT_G,
        "jerk_limit_g_s": QUASI_STATIC_JERK_LIMIT_G_S,
        "pitch_rate_limit": QUASI_STATIC_PITCH_RATE_LIMIT,
        "alpha_tolerance_deg": ORDERS_AGREE_ALPHA_DEG,
        "pitch_tolerance_deg": ORDERS_AGREE_PITCH_DEG,
        "accel_within": bounds["accel_within"],
        "jerk_within": bounds["jerk_within"],
        "pitch_rate_within": pitch_rate_within,
        "orders_agree": orders_agree,
        "within": bounds["within"] and pitch_rate_within and orders_agree,
    }
