"""Tip-path-plane angle and thrust from the longitudinal X and Z force balances (section 3.2).

Wind axes, longitudinal flight (phi_TPP = 0), the seed's signs: alpha_TPP positive nose-up
relative to the flight velocity, gamma negative in descent, dV/dt negative when decelerating.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import units
from .._validation import check_choice, refuse_if

FORMS = ("small-angle", "exact")  # of the force balances: eq 3.20 / 5.1, or eq 3.9-3.10 as they stand


def drag_over_weight(airspeed_ft_s, flat_plate_area_ft2, weight_lb, density_slug_ft3) -> Float[Array, "..."]:
    """D_EFF / W ~ D_F,0 / W = rho V^2 f / (2 W)  (eq 3.13).

    An X-force device enters as added flat plate area (section 5.1.1), i.e. `f` is the total.
    """
    return 0.5 * density_slug_ft3 * airspeed_ft_s**2 * flat_plate_area_ft2 / weight_lb


def tip_path_plane_exact(
    drag_over_weight_, gamma, accel_ft_s2, airspeed_ft_s, gamma_rate=0.0, lift_over_weight=0.0
) -> tuple[Float[Array, "..."], Float[Array, "..."]]:
    """(alpha_TPP, T/W) from the exact X and Z force balances (eq 3.9, 3.10), phi_TPP = 0.

        (T/W) sin(alpha_TPP) = -D_EFF/W - sin(gamma) - (dV/dt)/g
        (T/W) cos(alpha_TPP) =  cos(gamma) + V (dgamma/dt)/g - L_EFF/W

    solved together in closed form: alpha = atan2(X, Z), T/W = hypot(X, Z).
    """
    g = units.GRAVITY_FT_S2
    x = -drag_over_weight_ - jnp.sin(gamma) - accel_ft_s2 / g
    z = jnp.cos(gamma) + airspeed_ft_s * gamma_rate / g - lift_over_weight
    return jnp.arctan2(x, z), jnp.hypot(x, z)


def tip_path_plane_small_angle(
    drag_over_weight_, gamma, accel_ft_s2, airspeed_ft_s, gamma_rate=0.0
) -> tuple[Float[Array, "..."], Float[Array, "..."]]:
    """(alpha_TPP, T/W) in the small-angle forms (eq 3.20, 3.27; eq 5.1 when dgamma/dt = 0).

        T/W = 1 + V (dgamma/dt)/g,   alpha_TPP = (-D_EFF/W - gamma - (dV/dt)/g) / (T/W)
    """
    g = units.GRAVITY_FT_S2
    thrust_over_weight = 1.0 + airspeed_ft_s * gamma_rate / g
    alpha = (-drag_over_weight_ - gamma - accel_ft_s2 / g) / thrust_over_weight
    return alpha, thrust_over_weight


def effective_flight_path_angle(gamma, accel_ft_s2) -> Float[Array, "..."]:
    """gamma_EFF = gamma + (dV/dt)/g (eq 3.21): deceleration in g's acts as descent in radians."""
    return gamma + accel_ft_s2 / units.GRAVITY_FT_S2


def tip_path_plane_pitch_attitude(alpha_tpp, gamma) -> Float[Array, "..."]:
    """theta_TPP = alpha_TPP + gamma, the disk's attitude to the horizon (eq 3.22)."""
    return alpha_tpp + gamma


def tip_path_plane_pitch_rate(dalpha_level_dv, accel_ft_s2, jerk_ft_s3) -> Float[Array, "..."]:
    """q_TPP = d(theta_TPP)/dt at constant gamma (eq 3.23).

    With theta_TPP ~ -D_EFF/W - (dV/dt)/g (eq 3.22) and alpha_level = -D_EFF/W the level trim
    angle (eq 3.17):  q_TPP ~ (d alpha_level / dV) dV/dt - (d^2V/dt^2) / g.
    The seed's first form, -d(D_EFF/W)/dV dV/dt, is this; its second form carries a sign slip
    (-d alpha_level/dV), which we do not follow.
    """
    return dalpha_level_dv * accel_ft_s2 - jerk_ft_s3 / units.GRAVITY_FT_S2


def rate_of_sink_ft_min(airspeed_ft_s, gamma) -> Float[Array, "..."]:
    """R/S = -V sin(gamma) in ft/min, positive in descent (the seed's 700 ft/min ridge, Fig. 5.6b)."""
    return units.ft_s_to_ft_min(airspeed_ft_s * jnp.sin(-gamma)) + 0.0  # + 0.0: level flight reads 0, not -0


def flight_path_angle(alpha_tpp, mu, drag_coefficient, form: str = "small-angle") -> Float[Array, "..."]:
    """gamma (rad) of the steady flight (dV/dt = 0, dgamma/dt = 0, L_EFF = 0) at (mu, alpha_TPP): eq 5.1 inverted.

    - ``"small-angle"``: eq 5.1, alpha_TPP = -k_d mu^2 - gamma (mu = V / (Omega R), T = W),
      the seed's Q-SAM relation, so gamma = -alpha_TPP - k_d mu^2. With dV/dt != 0 the same
      relation gives the effective flight path angle gamma + (dV/dt) / g (eq 3.21) instead.
    - ``"exact"``: the force balances eq 3.9-3.10, (T/W) sin(alpha) = -D/W - sin(gamma),
      (T/W) cos(alpha) = cos(gamma), give sin(gamma + alpha) = -(D/W) cos(alpha), with
      D/W = k_d (V / (Omega R))^2 and V = mu Omega R / cos(alpha) (eq 2.22).

    `drag_coefficient` is k_d = rho (Omega R)^2 f / (2 W) (eq 5.1; `SphereDatabase.drag_coefficient`).
    Arguments broadcast. **Raises:** `ValueError` for an unknown `form`, and in the exact form
    where (D/W) cos(alpha) > 1: no steady flight has that much drag (at run time under `jit`).
    """
    check_choice("form", form, FORMS)
    alpha_tpp, mu = jnp.asarray(alpha_tpp), jnp.asarray(mu)
    if form == "small-angle":
        return -alpha_tpp - drag_coefficient * mu**2
    sine = drag_coefficient * (mu / jnp.cos(alpha_tpp)) ** 2 * jnp.cos(alpha_tpp)  # -sin(gamma + alpha)
    sine = refuse_if(
        sine, jnp.any(sine > 1.0), "flight_path_angle: drag over weight D/W cos(alpha_TPP) > 1, no steady flight"
    )
    return -alpha_tpp - jnp.arcsin(sine)
