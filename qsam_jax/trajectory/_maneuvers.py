"""Longitudinal maneuvers as functions of time (section 3.5, 4.3) and their quasi-static histories.

A `Maneuver` combines the double-sigmoidal airspeed of eq 3.46 / 3.47 with a sigmoidal flight
path angle (eq 3.45), or holds the effective flight path angle gamma_EFF = gamma + (dV/dt)/g
(eq 3.21) on the sigmoid instead, as in the constant-gamma_EFF maneuver of Fig. 4.30.
`maneuver(name)` builds the seed's sample maneuvers; `maneuver_trajectory` flies one: control
points one rotor revolution apart, positions integrated along the path, and the quasi-static
rotor state (eq 5.1) at each.
"""

from __future__ import annotations

import inspect
from typing import Literal

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_choice, check_range, is_concrete
from ..aircraft import Rotorcraft
from ..performance import (
    QUASI_STATIC_ACCEL_LIMIT_G,
    QUASI_STATIC_JERK_LIMIT_G_S,
    QuasiStaticState,
    quasi_static,
)
from ._sigmoids import (
    double_sigmoid_delta_v,
    double_sigmoid_half_width,
    double_sigmoid_speed,
    sigmoid_flight_path,
)

PATH_ANGLES = ("gamma", "gamma_eff")
# A sigmoid has settled to within sigma(-6) = 0.25 % of its change 6/c from its centre: the
# default window ends there, which gives Table 3.1's maneuver times (52, 20.4, 11.2 s vs 50, 20, 10).
_SETTLED = 6.0
_BOUNDS_SAMPLES = 4097  # odd, so a symmetric window samples t = 0, where dV/dt peaks


class ManeuverProfile(eqx.Module):
    """Airspeed, acceleration, jerk and flight path angle of a maneuver at times `time_s`.

    Speeds in ft/s, angles in rad; `gamma_rate` in rad/s.
    """

    time_s: Float[Array, "*t"]
    airspeed_ft_s: Float[Array, "*t"]
    accel_ft_s2: Float[Array, "*t"]
    jerk_ft_s3: Float[Array, "*t"]
    gamma: Float[Array, "*t"]
    gamma_rate: Float[Array, "*t"]


def _settled_half_width(accel_max, c, t0, delta_gamma, c_gamma) -> float:
    """Half-width of the window over which the active transitions settle (speed: t0 + 6/c, path: 6/c_gamma)."""
    speed_half, path_half = float(t0 + _SETTLED / c), float(_SETTLED / c_gamma)
    active = [h for h, change in ((speed_half, accel_max), (path_half, delta_gamma)) if float(change) != 0.0]
    return max(active, default=speed_half)


class Maneuver(eqx.Module):
    """A longitudinal maneuver: airspeed V(t) and flight path angle gamma(t) (section 3.5).

    **Fields** (ft/s, ft/s^2, rad, s; the numeric ones are JAX scalars, so gradients can be
    taken with respect to them):

    - `v0`, `accel_max`, `c`, `t0`: the double sigmoid of eq 3.46 (eq 3.47 if `simplified`).
      `v0` is V(-inf); `accel_max` is signed, negative when decelerating; its peak is at t = 0.
      `accel_max = 0` holds the airspeed at `v0`.
    - `gamma0`, `delta_gamma`, `c_gamma`: the sigmoid of eq 3.45, centred at t = 0. With
      `path_angle="gamma"` it is the flight path angle gamma (relative to the air mass); with
      `path_angle="gamma_eff"` it is the effective flight path angle gamma + (dV/dt)/g of
      eq 3.21, and gamma(t) = gamma_eff(t) - (dV/dt)/g (the maneuver of Fig. 4.30 holds it
      constant: `delta_gamma = 0`).
    - `t_start`, `t_end` (static floats): the window that `sample` and `maneuver_trajectory`
      cover. Left out, it is symmetric about t = 0 and ends where the active transitions have
      settled to 0.25 % of their change: t0 + 6/c for the speed, 6/c_gamma for the path.
    - `name` (static): a label.
    """

    v0: Float[Array, ""]
    accel_max: Float[Array, ""]
    c: Float[Array, ""]
    t0: Float[Array, ""]
    gamma0: Float[Array, ""]
    delta_gamma: Float[Array, ""]
    c_gamma: Float[Array, ""]
    simplified: bool = eqx.field(static=True)
    path_angle: Literal["gamma", "gamma_eff"] = eqx.field(static=True)
    t_start: float = eqx.field(static=True)
    t_end: float = eqx.field(static=True)
    name: str = eqx.field(static=True)

    def __init__(
        self,
        v0: ArrayLike,
        accel_max: ArrayLike = 0.0,
        c: ArrayLike = 1.0,
        t0: ArrayLike = 1.0,
        *,
        simplified: bool = False,
        gamma0: ArrayLike = 0.0,
        delta_gamma: ArrayLike = 0.0,
        c_gamma: ArrayLike = 1.0,
        path_angle: Literal["gamma", "gamma_eff"] = "gamma",
        t_start: float | None = None,
        t_end: float | None = None,
        name: str = "maneuver",
    ):
        check_choice("path_angle", path_angle, PATH_ANGLES)
        positive = dict(lower=0.0, lower_inclusive=False)
        self.v0 = jnp.asarray(check_range("v0", v0, **positive, units="ft/s"))
        self.accel_max = jnp.asarray(check_range("accel_max", accel_max, units="ft/s^2"))
        self.c = jnp.asarray(check_range("c", c, **positive, units="1/s"))
        self.t0 = jnp.asarray(check_range("t0", t0, **positive, units="s"))
        self.gamma0 = jnp.asarray(check_range("gamma0", gamma0, -jnp.pi / 2, jnp.pi / 2, units="rad"))
        self.delta_gamma = jnp.asarray(check_range("delta_gamma", delta_gamma, -jnp.pi, jnp.pi, units="rad"))
        self.c_gamma = jnp.asarray(check_range("c_gamma", c_gamma, **positive, units="1/s"))
        self.simplified = bool(simplified)
        self.path_angle = path_angle
        self.name = name
        if is_concrete((self.v0, self.accel_max, self.c, self.t0)):
            check_range("final airspeed v0 + delta_v", self.v0 + self.delta_v, **positive, units="ft/s")
        if t_start is None or t_end is None:
            if not is_concrete((self.accel_max, self.c, self.t0, self.delta_gamma, self.c_gamma)):
                raise ValueError("give t_start and t_end when building a Maneuver from traced values")
            half = _settled_half_width(self.accel_max, self.c, self.t0, self.delta_gamma, self.c_gamma)
            t_start = -half if t_start is None else t_start
            t_end = half if t_end is None else t_end
        if not t_end > t_start:
            raise ValueError(f"t_end = {t_end!r} s must exceed t_start = {t_start!r} s")
        self.t_start, self.t_end = float(t_start), float(t_end)

    @property
    def delta_v(self) -> Float[Array, ""]:
        """V(+inf) - V(-inf) (eq 3.46 / 3.47)."""
        return double_sigmoid_delta_v(self.accel_max, self.c, self.t0, simplified=self.simplified)

    def __call__(self, t: ArrayLike) -> ManeuverProfile:
        """Every profile at time(s) `t` (s), computed once."""
        t = jnp.asarray(t)
        speed, accel, jerk = double_sigmoid_speed(
            t, self.v0, self.accel_max, self.c, self.t0, simplified=self.simplified
        )
        gamma, gamma_rate = sigmoid_flight_path(t, self.gamma0, self.delta_gamma, self.c_gamma)
        if self.path_angle == "gamma_eff":
            # The sigmoid prescribes gamma_EFF = gamma + (dV/dt)/g (eq 3.21): the path angle gives
            # way to the deceleration.
            gamma = gamma - accel / units.GRAVITY_FT_S2
            gamma_rate = gamma_rate - jerk / units.GRAVITY_FT_S2
        return ManeuverProfile(t, speed, accel, jerk, gamma, gamma_rate)

    def airspeed(self, t: ArrayLike) -> Float[Array, "*t"]:
        """V(t), ft/s."""
        return self(t).airspeed_ft_s

    def accel(self, t: ArrayLike) -> Float[Array, "*t"]:
        """dV/dt, ft/s^2 (negative when decelerating)."""
        return self(t).accel_ft_s2

    def jerk(self, t: ArrayLike) -> Float[Array, "*t"]:
        """d2V/dt2, ft/s^3."""
        return self(t).jerk_ft_s3

    def gamma(self, t: ArrayLike) -> Float[Array, "*t"]:
        """Flight path angle gamma(t), rad (negative in descent)."""
        return self(t).gamma

    def gamma_rate(self, t: ArrayLike) -> Float[Array, "*t"]:
        """dgamma/dt, rad/s."""
        return self(t).gamma_rate

    def times(self, dt: float | None = None, n: int | None = None) -> Float[Array, " n"]:
        """Centres of equal intervals across [t_start, t_end]: `n` of them, or every whole `dt`.

        With dt one rotor revolution these are Q-SAM's control points, each in the middle of its
        revolution (Appendix C). Neither given: n = 200. Needs concrete `dt`.
        """
        if dt is not None and n is not None:
            raise ValueError("give dt or n, not both")
        span = self.t_end - self.t_start
        if dt is None:
            n = 200 if n is None else int(check_range("n", n, 1.0, None))
            dt = span / n
        else:
            dt = float(check_range("dt", dt, 0.0, None, lower_inclusive=False, units="s"))
            n = int(span // dt)
            if n < 1:
                raise ValueError(f"dt = {dt!r} s is longer than the maneuver window ({span!r} s)")
        return jnp.asarray(self.t_start + (np.arange(n) + 0.5) * dt)

    def sample(self, dt: float | None = None, n: int | None = None) -> ManeuverProfile:
        """The profiles at `times(dt, n)`."""
        return self(self.times(dt, n))

    def quasi_static_bounds(self) -> dict[str, float | bool]:
        """Peaks over [t_start, t_end] against the seed's quasi-static bounds (section 5.1.1).

        Returns `peak_accel_g` (|dV/dt|), `peak_jerk_g_s` (|d2V/dt2|), `peak_normal_accel_g`
        (|V dgamma/dt| / g, the seed's "1 +- 0.05 g" of section 4 is reported, not tested), the
        limits `accel_limit_g` = 0.1 and `jerk_limit_g_s` = 0.01, and `accel_within`,
        `jerk_within`, `within` (both). Peaks are taken over 4097 evenly spaced samples; needs a
        concrete maneuver.
        """
        p = self(jnp.linspace(self.t_start, self.t_end, _BOUNDS_SAMPLES))
        g = units.GRAVITY_FT_S2
        peak_accel = float(jnp.max(jnp.abs(p.accel_ft_s2))) / g
        peak_jerk = float(jnp.max(jnp.abs(p.jerk_ft_s3))) / g
        peak_normal = float(jnp.max(jnp.abs(p.airspeed_ft_s * p.gamma_rate))) / g
        accel_within = peak_accel <= QUASI_STATIC_ACCEL_LIMIT_G
        jerk_within = peak_jerk <= QUASI_STATIC_JERK_LIMIT_G_S
        return dict(
            peak_accel_g=peak_accel,
            peak_jerk_g_s=peak_jerk,
            peak_normal_accel_g=peak_normal,
            accel_limit_g=QUASI_STATIC_ACCEL_LIMIT_G,
            jerk_limit_g_s=QUASI_STATIC_JERK_LIMIT_G_S,
            accel_within=accel_within,
            jerk_within=jerk_within,
            within=accel_within and jerk_within,
        )


# --- the seed's sample maneuvers -----------------------------------------------------------------

_KT, _DEG, _G = units.FT_S_PER_KT, units.RAD_PER_DEG, units.GRAVITY_FT_S2


def _table_3_1(accel_g: float, c: float, t0: float):
    """Table 3.1: 80 -> 40 kt in level flight by eq 3.47 (the table's Delta V = 2 t0 Vdot_max and
    jerks c |Vdot_max| / 4 are eq 3.47's closed forms; eq 3.46 would add coth(c t0 / 2))."""
    return dict(v0=80.0 * _KT, accel_max=-accel_g * _G, c=c, t0=t0, simplified=True)


def _ninety_to_forty(accel_g: float, c: float):
    """90 -> 40 kt by eq 3.46 with peak deceleration `accel_g` exactly; t0 solves Delta V = -50 kt."""
    accel = -accel_g * _G
    t0 = float(double_sigmoid_half_width(-50.0 * _KT, accel, c))
    return dict(v0=90.0 * _KT, accel_max=accel, c=c, t0=t0)


def _path_transition():
    """Fig. 4.28: 70 kt, gamma 0 -> -8 deg (assumed) through -4 deg at t = 0 (Fig. 4.29), with
    the peak normal acceleration V dgamma/dt_max / g = 0.05 g: c_gamma = 4 (0.05 g / V) / |Delta gamma|."""
    v, delta_gamma = 70.0 * _KT, -8.0 * _DEG
    return dict(v0=v, gamma0=0.0, delta_gamma=delta_gamma, c_gamma=4.0 * 0.05 * _G / (v * abs(delta_gamma)))


_PRESETS = {
    # Table 3.1 case 1: 0.075 g, c = 0.5/s, t0 = 14 s ("slow deceleration", 50 s).
    "slow-stop": lambda: _table_3_1(0.075, 0.5, 14.0),
    # Table 3.1 case 2: 0.25 g, c = 1/s, t0 = 4.2 s ("quick stop", < 20 s).
    "quick-stop": lambda: _table_3_1(0.25, 1.0, 4.2),
    # Table 3.1 case 3: 0.4 g, c = 2/s, t0 = 2.6 s ("extreme", 10 s).
    "extreme-stop": lambda: _table_3_1(0.4, 2.0, 2.6),
    # Fig. 4.25: -5 deg, 90 -> 40 kt, 0.075 g; c = 0.5/s assumed (Table 3.1 case 1): t0 = 17.47 s.
    "slow-deceleration": lambda: {**_ninety_to_forty(0.075, 0.5), "gamma0": -5.0 * _DEG},
    # Fig. 4.27 (section 4.3.1): "an idealized 0.5g extreme quick stop", "a velocity reduction of
    # 50 knots ... in a little over 10 seconds"; 90 -> 40 kt and level assumed. The seed gives no c:
    # c = 2/s is Table 3.1 case 3's, whose settled window (2 t0 + 12/c = 11.2 s here) the table
    # calls "10 s", so it matches the text's duration (c = 5.6/s, which eq 3.23 needs for the
    # text's "of the order of 40 deg per sec", would take 7.4 s). t0 = 2.59 s from Delta V.
    "extreme-quick-stop": lambda: _ninety_to_forty(0.5, 2.0),
    "path-transition": _path_transition,
    # Fig. 4.30-4.31: gamma_EFF = -4.3 deg held, from a -4.3 deg descent at 90 kt through level
    # flight at the peak 0.075 g (0.075 rad = 4.297 deg); 90 -> 40 kt and c = 0.5/s assumed, as
    # "slow-deceleration": t0 = 17.47 s; dV/dt is within 5 % of its peak for 23 s ("about 20 seconds").
    "gamma-effective": lambda: {**_ninety_to_forty(0.075, 0.5), "gamma0": -4.3 * _DEG, "path_angle": "gamma_eff"},
}
PRESETS = tuple(_PRESETS)
_PARAMETERS = tuple(inspect.signature(Maneuver.__init__).parameters)[1:]


def maneuver(name: str, **overrides) -> Maneuver:
    """One of the seed's sample maneuvers, with any of its `Maneuver` arguments replaced.

    | preset | seed | parameters (assumptions in brackets) |
    | --- | --- | --- |
    | `"slow-stop"` | Table 3.1 case 1 | 80 -> 40 kt, level, 0.075 g, c = 0.5/s, t0 = 14 s, eq 3.47 |
    | `"quick-stop"` | Table 3.1 case 2 | 80 -> 40 kt, level, 0.25 g, c = 1/s, t0 = 4.2 s, eq 3.47 |
    | `"extreme-stop"` | Table 3.1 case 3 | 80 -> 40 kt, level, 0.4 g, c = 2/s, t0 = 2.6 s, eq 3.47 |
    | `"slow-deceleration"` | Fig. 4.25 | -5 deg, 90 -> 40 kt, 0.075 g peak, eq 3.46 [c = 0.5/s as case 1; t0 = 17.47 s] |
    | `"extreme-quick-stop"` | Fig. 4.27 | 0.5 g, 50 kt in a little over 10 s [90 -> 40 kt, level, c = 2/s as case 3: an 11.2 s window; t0 = 2.59 s from Delta V] |
    | `"path-transition"` | Fig. 4.28-4.29 | 70 kt, gamma -4 deg at t = 0, 0.05 g normal [0 -> -8 deg; c_gamma = 0.390/s] |
    | `"gamma-effective"` | Fig. 4.30-4.32 | gamma_EFF = -4.3 deg, 0.075 g [90 -> 40 kt, c = 0.5/s, t0 = 17.47 s] |

    Table 3.1's cases use eq 3.47 because the table's Delta V (40 kt) and jerks are its closed
    forms; the chapter-4 maneuvers use eq 3.46, whose peak deceleration is exact, with t0 from
    `double_sigmoid_half_width`. Overrides replace the preset's arguments before the Maneuver is
    built (so a window left out follows an overridden c or t0), but derived values are not
    re-derived: overriding `accel_max` keeps t0 and so changes Delta V.
    """
    check_choice("maneuver name", name, PRESETS)
    unknown = sorted(set(overrides) - set(_PARAMETERS))
    if unknown:
        raise ValueError(f"unknown maneuver parameter(s) {unknown!r}; valid: {list(_PARAMETERS)!r}")
    return Maneuver(**{"name": name, **_PRESETS[name](), **overrides})


# --- flying a maneuver ---------------------------------------------------------------------------


class ManeuverHistory(eqx.Module):
    """A maneuver flown at its control points: kinematics, position and quasi-static rotor state.

    Arrays over time (s): position `x_ft` (forward) and `z_ft` (up) from the start of the window,
    the profiles of `ManeuverProfile`, and `state`, the `QuasiStaticState` of eq 5.1 at each
    control point (mu, alpha_tpp, thrust_coefficient, effective_inflow_angle, ...).
    """

    time_s: Float[Array, " n"]
    x_ft: Float[Array, " n"]
    z_ft: Float[Array, " n"]
    airspeed_ft_s: Float[Array, " n"]
    accel_ft_s2: Float[Array, " n"]
    jerk_ft_s3: Float[Array, " n"]
    gamma: Float[Array, " n"]
    gamma_rate: Float[Array, " n"]
    state: QuasiStaticState
    name: str = eqx.field(static=True)

    def to_dataset(self) -> xr.Dataset:
        """An `xarray.Dataset` over `time` (s), each variable with `units` and `long_name` attributes."""
        variables = {}
        for key, (unit, long_name) in _DATASET_VARIABLES.items():
            value = getattr(self, key) if hasattr(self, key) else getattr(self.state, key)
            variables[key] = ("time", np.asarray(value), {"units": unit, "long_name": long_name})
        time = ("time", np.asarray(self.time_s), {"units": "s", "long_name": "time from the maneuver centre"})
        return xr.Dataset(variables, coords={"time": time}, attrs={"maneuver": self.name})


_DATASET_VARIABLES = {
    "x_ft": ("ft", "horizontal position"),
    "z_ft": ("ft", "height"),
    "airspeed_ft_s": ("ft/s", "airspeed V"),
    "accel_ft_s2": ("ft/s^2", "acceleration along the path dV/dt"),
    "jerk_ft_s3": ("ft/s^3", "jerk d2V/dt2"),
    "gamma": ("rad", "flight path angle"),
    "gamma_rate": ("rad/s", "flight path angle rate"),
    "mu": ("1", "advance ratio"),
    "alpha_tpp": ("rad", "tip-path-plane angle of attack"),
    "thrust_coefficient": ("1", "thrust coefficient C_T"),
    "thrust_over_weight": ("1", "thrust over weight"),
    "inflow_ratio": ("1", "inflow ratio lambda, positive up"),
    "effective_inflow_angle": ("rad", "effective inflow angle"),
    "effective_flight_path_angle": ("rad", "effective flight path angle gamma + (dV/dt)/g"),
    "tpp_pitch_attitude": ("rad", "tip-path-plane pitch attitude theta_TPP"),
    "tpp_pitch_rate": ("rad/s", "tip-path-plane pitch rate q_TPP"),
    "rate_of_sink_ft_min": ("ft/min", "rate of sink"),
}


def _beyond_message(man: Maneuver, bounds) -> str:
    broken = []
    if not bounds["accel_within"]:
        broken.append(f"peak |dV/dt| = {bounds['peak_accel_g']:.4g} g > {bounds['accel_limit_g']:g} g")
    if not bounds["jerk_within"]:
        broken.append(f"peak |d2V/dt2| = {bounds['peak_jerk_g_s']:.4g} g/s > {bounds['jerk_limit_g_s']:g} g/s")
    return (
        f"maneuver {man.name!r} is beyond the quasi-static bounds of section 5.1.1: {'; '.join(broken)}; "
        "pass allow_beyond_quasi_static=True to compute it anyway"
    )


def _path_velocity(t, y, man: Maneuver):
    """(dx/dt, dz/dt) = V (cos gamma, sin gamma)."""
    p = man(t)
    return jnp.stack([p.airspeed_ft_s * jnp.cos(p.gamma), p.airspeed_ft_s * jnp.sin(p.gamma)])


def _positions(man: Maneuver, times, x0_ft, z0_ft) -> tuple[Float[Array, " n"], Float[Array, " n"]]:
    """x, z at `times` by integrating `_path_velocity` from t_start."""
    y0 = jnp.stack([jnp.asarray(x0_ft, times.dtype), jnp.asarray(z0_ft, times.dtype)])
    # Tight enough that positions are exact to well below a foot, loose enough for float32.
    tol = max(1e-10, 64 * float(jnp.finfo(times.dtype).eps))
    sol = diffrax.diffeqsolve(
        # A module-level vector field with the maneuver as `args` (not a closure), so one
        # compilation serves every maneuver of the same kind and length.
        diffrax.ODETerm(_path_velocity),
        diffrax.Tsit5(),
        man.t_start,
        man.t_end,
        None,
        y0,
        args=man,
        saveat=diffrax.SaveAt(ts=times),
        stepsize_controller=diffrax.PIDController(rtol=tol, atol=tol),
    )
    return sol.ys[:, 0], sol.ys[:, 1]


def maneuver_trajectory(
    ac: Rotorcraft,
    man: Maneuver,
    *,
    dt: float | None = None,
    form: Literal["small-angle", "exact"] = "small-angle",
    allow_beyond_quasi_static: bool = False,
    x0_ft: float = 0.0,
    z0_ft: float = 0.0,
) -> ManeuverHistory:
    """Fly `man` with `ac`: control points, positions and the quasi-static state at each.

    **Arguments:**

    - `ac`: the `Rotorcraft`.
    - `man`: the `Maneuver` (see `maneuver` for the seed's).
    - `dt`: control-point spacing (s); `None` takes one rotor revolution, `ac.revolution_period_s`,
      with each point mid-revolution (Appendix C). Must be concrete.
    - `form`: `quasi_static`'s `"small-angle"` (eq 5.1, 3.27) or `"exact"` (eq 3.9, 3.10) balance.
    - `allow_beyond_quasi_static`: compute maneuvers past |dV/dt| <= 0.1 g or |d2V/dt2| <= 0.01 g/s
      (section 5.1.1); otherwise such a maneuver raises a `ValueError` naming the bound.
    - `x0_ft`, `z0_ft`: position at `man.t_start`.

    **Returns:** a `ManeuverHistory`. Positions integrate dx/dt = V cos(gamma), dz/dt = V sin(gamma)
    (Tsit5, PID step control, dense output at the control points); the state is
    `quasi_static(ac, V, gamma, dV/dt, gamma_rate=dgamma/dt, jerk_ft_s3=d2V/dt2, form=form)`.
    Differentiable with respect to the maneuver's and the aircraft's numeric fields.
    """
    if not allow_beyond_quasi_static and is_concrete(man):
        bounds = man.quasi_static_bounds()
        if not bounds["within"]:
            raise ValueError(_beyond_message(man, bounds))
    times = man.times(dt=ac.revolution_period_s if dt is None else dt)
    return _fly(ac, man, times, x0_ft, z0_ft, form, allow_beyond_quasi_static)


# One compiled program per maneuver kind and length: run op by op, the quasi-static state would
# compile each of its many small operations anew for every new number of control points.
@eqx.filter_jit
def _fly(ac, man, times, x0_ft, z0_ft, form, allow_beyond_quasi_static) -> ManeuverHistory:
    p = man(times)
    x, z = _positions(man, times, x0_ft, z0_ft)
    state = quasi_static(
        ac,
        p.airspeed_ft_s,
        p.gamma,
        p.accel_ft_s2,
        gamma_rate=p.gamma_rate,
        jerk_ft_s3=p.jerk_ft_s3,
        form=form,
        allow_beyond_quasi_static=allow_beyond_quasi_static,
    )
    return ManeuverHistory(
        time_s=p.time_s,
        x_ft=x,
        z_ft=z,
        airspeed_ft_s=p.airspeed_ft_s,
        accel_ft_s2=p.accel_ft_s2,
        jerk_ft_s3=p.jerk_ft_s3,
        gamma=p.gamma,
        gamma_rate=p.gamma_rate,
        state=state,
        name=man.name,
    )
