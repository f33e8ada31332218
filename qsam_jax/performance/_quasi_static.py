"""The quasi-static performance state of a rotor at one (or any batch of) flight condition(s).

Q-SAM's premise (section 5.1): a slowly manoeuvring rotor radiates as it would in the steady
flight that has the same non-dimensional state (mu, alpha_TPP, C_T, M_H). This module maps a
flight condition (airspeed, flight path angle, acceleration along the path, drag) to that state
and to the inflow quantities that explain the BVI trends.
"""

from __future__ import annotations

from typing import Literal

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_choice, check_range
from ..aircraft import Rotorcraft
from . import _inflow, _tip_path_plane
from ._tip_path_plane import FORMS

QUASI_STATIC_ACCEL_LIMIT_G = 0.1  # |dV/dt| bound of section 5.1.1
QUASI_STATIC_JERK_LIMIT_G_S = 0.01  # |d2V/dt2| bound of section 5.1.1


class QuasiStaticState(eqx.Module):
    """The quasi-static state of eq 5.1 and the inflow quantities behind it (all arrays, one shape).

    Angles in radians, speeds in ft/s. `inflow_ratio` and `effective_inflow_ratio` are lambda
    and lambda' divided by the tip speed (positive up through the disk).
    """

    airspeed_ft_s: Float[Array, "*batch"]
    gamma: Float[Array, "*batch"]
    accel_ft_s2: Float[Array, "*batch"]
    mu: Float[Array, "*batch"]
    alpha_tpp: Float[Array, "*batch"]
    thrust_over_weight: Float[Array, "*batch"]
    thrust_coefficient: Float[Array, "*batch"]
    hover_tip_mach: Float[Array, "*batch"]
    drag_over_weight: Float[Array, "*batch"]
    inflow_ratio: Float[Array, "*batch"]
    induced_velocity_ft_s: Float[Array, "*batch"]
    wake_skew_angle: Float[Array, "*batch"]
    inflow_angle: Float[Array, "*batch"]
    effective_inflow_ratio: Float[Array, "*batch"]
    effective_inflow_angle: Float[Array, "*batch"]
    effective_flight_path_angle: Float[Array, "*batch"]
    tpp_pitch_attitude: Float[Array, "*batch"]
    tpp_pitch_rate: Float[Array, "*batch"]
    rate_of_sink_ft_min: Float[Array, "*batch"]


def _air(atmosphere):
    """(density, sound speed) of the atmosphere, or the seed's constants when it is None."""
    if atmosphere is None:
        return units.AIR_DENSITY_SLUG_FT3, units.SPEED_OF_SOUND_FT_S
    return atmosphere.density_slug_ft3, atmosphere.sound_speed_ft_s


def check_flight_condition(
    airspeed_ft_s, gamma, accel_ft_s2=0.0, jerk_ft_s3=0.0, *, allow_beyond_quasi_static: bool = False
):
    """Refuse airspeed <= 0 or at and above the seed's speed of sound (no rotor model here holds
    there, and a huge value would pass through as a finite nonsense state), |gamma| >= 90 deg,
    NaN, and accelerations past the quasi-static bound.

    The bound is the seed's (section 5.1.1): |dV/dt| <= 0.1 g and |d2V/dt2| <= 0.01 g/s, unless
    `allow_beyond_quasi_static` (then only finiteness is checked). Returns the checked arrays.
    """
    g = units.GRAVITY_FT_S2
    airspeed_ft_s = check_range(
        "airspeed_ft_s", airspeed_ft_s, 0.0, units.SPEED_OF_SOUND_FT_S, lower_inclusive=False, upper_inclusive=False,
        units="ft/s",
    )
    gamma = check_range("gamma", gamma, -jnp.pi / 2, jnp.pi / 2, lower_inclusive=False, upper_inclusive=False, units="rad")
    a_max = None if allow_beyond_quasi_static else QUASI_STATIC_ACCEL_LIMIT_G * g
    j_max = None if allow_beyond_quasi_static else QUASI_STATIC_JERK_LIMIT_G_S * g
    accel_ft_s2 = check_range(
        "accel_ft_s2 (quasi-static bound |dV/dt| <= 0.1 g; pass allow_beyond_quasi_static=True to override)",
        accel_ft_s2, None if a_max is None else -a_max, a_max, units="ft/s^2",
    )
    jerk_ft_s3 = check_range(
        "jerk_ft_s3 (quasi-static bound |d2V/dt2| <= 0.01 g/s; pass allow_beyond_quasi_static=True to override)",
        jerk_ft_s3, None if j_max is None else -j_max, j_max, units="ft/s^3",
    )
    return airspeed_ft_s, gamma, accel_ft_s2, jerk_ft_s3


def quasi_static(
    ac: Rotorcraft,
    airspeed_ft_s: ArrayLike,
    gamma: ArrayLike,
    accel_ft_s2: ArrayLike = 0.0,
    flat_plate_area_ft2: ArrayLike | None = None,
    *,
    x_force_area_ft2: ArrayLike = 0.0,
    gamma_rate: ArrayLike = 0.0,
    jerk_ft_s3: ArrayLike = 0.0,
    form: Literal["small-angle", "exact"] = "small-angle",
    atmosphere=None,
    induced_power_factor: ArrayLike | None = None,
    allow_beyond_quasi_static: bool = False,
) -> QuasiStaticState:
    """Quasi-static rotor state for a flight condition; every array argument broadcasts.

    **Arguments:**

    - `ac`: the `Rotorcraft` (weight, rotor, flat plate area).
    - `airspeed_ft_s`: V, speed relative to the air mass (> 0).
    - `gamma`: flight path angle relative to the air mass (rad, negative in descent).
    - `accel_ft_s2`: dV/dt along the path (negative when decelerating); |dV/dt| <= 0.1 g.
    - `flat_plate_area_ft2`: total equivalent flat plate area f; `None` takes the aircraft's.
    - `x_force_area_ft2`: an X-force device's added flat plate area f_x (section 5.2.3).
    - `gamma_rate`: dgamma/dt (rad/s), the normal-acceleration term of eq 3.10 / 3.27.
    - `jerk_ft_s3`: d2V/dt2, used only for the tip-path-plane pitch rate (eq 3.23).
    - `form`: `"small-angle"` (eq 5.1 / 3.20 / 3.27, the seed's Q-SAM: mu = V / Omega R) or
      `"exact"` (eq 3.9 / 3.10 with L_EFF = 0: mu = V cos(alpha_TPP) / Omega R, eq 2.22).
    - `atmosphere`: a `qsam_jax.atmosphere.Atmosphere`; `None` uses the seed's a0 and rho.
    - `induced_power_factor`: k of eq 2.11 (`None` takes `ac.effective_inflow_k`).
    - `allow_beyond_quasi_static`: skip the seed's quasi-static bounds on dV/dt and d2V/dt2.

    **Returns:** a `QuasiStaticState`. Drag is the flat-plate estimate of eq 3.13; the inflow is
    the momentum solution of eq 2.7 at the state's thrust and alpha_TPP. Assumptions: lift of
    fuselage and tail is neglected (L_EFF = 0), phi_TPP = 0, weight and rotor speed constant.
    """
    check_choice("form", form, FORMS)
    airspeed, gamma, accel, jerk = check_flight_condition(
        airspeed_ft_s, gamma, accel_ft_s2, jerk_ft_s3, allow_beyond_quasi_static=allow_beyond_quasi_static
    )
    f_total = ac.flat_plate_area_ft2 if flat_plate_area_ft2 is None else flat_plate_area_ft2
    f_total = check_range("flat_plate_area_ft2", f_total, 0.0, None, units="ft^2")
    x_force_area_ft2 = check_range("x_force_area_ft2", x_force_area_ft2, 0.0, None, units="ft^2")
    gamma_rate = check_range("gamma_rate", gamma_rate, units="rad/s")
    f_total = f_total + x_force_area_ft2
    k = ac.effective_inflow_k if induced_power_factor is None else induced_power_factor
    rho, sound_speed = _air(atmosphere)
    # Arrays, not Python floats: filter_jit would treat floats as static and recompile per value.
    arrays = map(jnp.asarray, (airspeed, gamma, accel, jerk, gamma_rate, f_total, k, rho, sound_speed))
    return _quasi_static(ac, *arrays, form)


@eqx.filter_jit
def _quasi_static(ac, airspeed, gamma, accel, jerk, gamma_rate, f_total, k, rho, sound_speed, form):
    """The checked computation of `quasi_static`, compiled once per shape and form."""
    airspeed, gamma, accel, jerk, gamma_rate, f_total = jnp.broadcast_arrays(
        airspeed, gamma, accel, jerk, gamma_rate, f_total
    )
    dw = _tip_path_plane.drag_over_weight(airspeed, f_total, ac.weight_lb, rho)
    if form == "exact":
        alpha, t_over_w = _tip_path_plane.tip_path_plane_exact(dw, gamma, accel, airspeed, gamma_rate)
        mu = airspeed * jnp.cos(alpha) / ac.tip_speed_ft_s
    else:
        alpha, t_over_w = _tip_path_plane.tip_path_plane_small_angle(dw, gamma, accel, airspeed, gamma_rate)
        mu = airspeed / ac.tip_speed_ft_s
    thrust = t_over_w * ac.weight_lb

    inflow = _inflow.momentum_inflow(airspeed, alpha, thrust, ac.disk_area_ft2, rho)
    v_i = _inflow.induced_velocity(inflow, airspeed, alpha)
    lam_eff = _inflow.effective_inflow(v_i, airspeed, alpha, k)
    # d(alpha_level)/dV = -d(D/W)/dV = -rho V f / W for the flat-plate drag of eq 3.13.
    dalpha_level_dv = -rho * airspeed * f_total / ac.weight_lb
    return QuasiStaticState(
        airspeed_ft_s=airspeed,
        gamma=gamma,
        accel_ft_s2=accel,
        mu=mu,
        alpha_tpp=alpha,
        thrust_over_weight=t_over_w,
        thrust_coefficient=ac.thrust_coefficient(thrust, rho),
        hover_tip_mach=jnp.broadcast_to(ac.hover_tip_mach(sound_speed), airspeed.shape),
        drag_over_weight=dw,
        inflow_ratio=inflow / ac.tip_speed_ft_s,
        induced_velocity_ft_s=v_i,
        wake_skew_angle=_inflow.wake_skew_angle(inflow, airspeed, alpha),
        inflow_angle=_inflow.inflow_angle(inflow, airspeed, alpha),
        effective_inflow_ratio=lam_eff / ac.tip_speed_ft_s,
        effective_inflow_angle=_inflow.effective_inflow_angle(v_i, airspeed, alpha, k),
        effective_flight_path_angle=_tip_path_plane.effective_flight_path_angle(gamma, accel),
        tpp_pitch_attitude=_tip_path_plane.tip_path_plane_pitch_attitude(alpha, gamma),
        tpp_pitch_rate=_tip_path_plane.tip_path_plane_pitch_rate(dalpha_level_dv, accel, jerk),
        rate_of_sink_ft_min=_tip_path_plane.rate_of_sink_ft_min(airspeed, gamma),
    )
