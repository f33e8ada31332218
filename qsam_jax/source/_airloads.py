"""Quasi-steady blade-element BVI airloads on a lifting line (section 2.2.1).

The blade is rigid and lies in the tip-path plane; its lifting line is the quarter chord,
sampled at the centres of `span_stations` equal strips over the outer 40 % of the span. At each
station the tip vortices (`_wake.prescribed_wake`) induce, by Biot–Savart with a Scully core
(eq 2.15, `segment_induced_velocity`), a velocity whose component w normal to the TPP (up)
changes the angle of attack by w / U_T, with U_T = (r + mu sin psi) Omega R the rotor's
tangential velocity. Linear, quasi-steady aerodynamics gives the lift of a strip of width dr,

    dL = 1/2 rho U_T^2 c a (w / U_T) dr = 1/2 rho U_T c a w dr,

along the blade normal (+z), with the thin-aerofoil lift-curve slope a = 2 pi per rad by
default (`BVISourceModel.lift_curve_slope`): only the additional lift due to the interactions,
as the seed takes it (the steady trim loads are not part of the BVI source). The force on the
fluid is -dL.

Sources of each form: the seed's section 2.2.1 (blade-element theory, quasi-steady linear
aerodynamics, "only the additional lift due to the BVI", the outer 40 % of the span, the
quarter-chord lifting line) and 5.1.2 (2-D strip theory); U_T is the blade-element tangential
velocity of Leishman, *Principles of Helicopter Aerodynamics*, 2nd ed., ch. 3 (forward flight,
U_T = Omega r + V cos(alpha) sin(psi), here divided by Omega R: mu = V cos(alpha_TPP) / (Omega R),
eq 2.22); the small-angle dL = 1/2 rho U_T^2 c a phi with phi = w / U_T (ch. 3, blade element
theory; U_P is here the vortex-induced w alone). No unsteady (indicial) or compressibility
correction: the seed notes that for parallel interactions quasi-steady aerodynamics
"substantially over-predicts the unsteady loading" (its refs. [87, 88]), so absolute levels are
relative, as it says of its own.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jax import lax
from jaxtyping import Array, ArrayLike, Float

from ._biot_savart import _checked, segment_induced_velocity
from ._fast_biot_savart import summed_velocity_jvp
from ._model import BVISourceModel, OperatingState
from ._wake import TipVortexWake, prescribed_wake

# Azimuths evaluated together (vmapped) per `lax.map` step: a few stations per azimuth are too
# few to vectorise the Biot–Savart sums on their own; batches of 30 to 1200 timed alike here.
_AZIMUTH_BATCH = 120


class BladeAirloads(eqx.Module):
    """BVI lift of one blade over one revolution, per span station and azimuth.

    In steady flight every blade sees the same loads at the same azimuth, so blade i's loads
    at reference azimuth psi are these at psi + 2 pi i / N_b.
    """

    azimuth: Float[Array, " n_psi"]
    radius_ratio: Float[Array, " n_span"]
    normal_velocity_ft_s: Float[Array, "n_psi n_span"]
    lift_lb: Float[Array, "n_psi n_span"]
    lift_rate_lb_s: Float[Array, "n_psi n_span"]


def span_stations(
    n_stations: int, inboard_radius_ratio: float = 0.6, dtype=float
) -> tuple[Float[Array, " n"], float]:
    """Centres r / R of `n_stations` equal strips over [inboard_radius_ratio, 1], and the strip width / R."""
    width = (1.0 - inboard_radius_ratio) / n_stations
    return inboard_radius_ratio + width * (jnp.arange(n_stations, dtype=dtype) + 0.5), width


def lifting_line_points(
    azimuth: Float[ArrayLike, "*batch"], radius_ratio: Float[Array, " n_span"], radius_ft: Float[ArrayLike, ""]
) -> Float[Array, "*batch n_span 3"]:
    """Quarter-chord points of a blade at `azimuth`, ft, in hub-fixed TPP axes (eq 2.1).

    `azimuth` broadcasts against `radius_ratio` (give it a trailing axis of 1 for a batch).
    """
    x, y = radius_ft * radius_ratio * jnp.cos(azimuth), radius_ft * radius_ratio * jnp.sin(azimuth)
    return jnp.stack([x, y, jnp.zeros_like(x)], axis=-1)


def tangential_velocity(
    radius_ratio: Float[ArrayLike, "*batch"],
    azimuth: Float[ArrayLike, "*batch"],
    mu: Float[ArrayLike, ""],
    tip_speed_ft_s: Float[ArrayLike, ""],
) -> Float[Array, "*batch"]:
    """U_T = (r + mu sin psi) Omega R: the air speed past a blade element, normal to the blade in the TPP."""
    return (radius_ratio + mu * jnp.sin(azimuth)) * tip_speed_ft_s


def blade_element_lift(
    normal_velocity_ft_s: Float[ArrayLike, "*batch"],
    tangential_velocity_ft_s: Float[ArrayLike, "*batch"],
    chord_ft: Float[ArrayLike, ""],
    strip_width_ft: Float[ArrayLike, ""],
    density_slug_ft3: Float[ArrayLike, ""],
    lift_curve_slope: float = 2.0 * math.pi,
) -> Float[Array, "*batch"]:
    """Quasi-steady linear lift of a strip, lb: dL = 1/2 rho U_T^2 c a (w / U_T) dr (module docstring)."""
    angle_of_attack = normal_velocity_ft_s / tangential_velocity_ft_s
    dynamic_pressure = 0.5 * density_slug_ft3 * tangential_velocity_ft_s**2
    return dynamic_pressure * chord_ft * lift_curve_slope * angle_of_attack * strip_width_ft


def induced_normal_velocity(wake: TipVortexWake, points: Float[Array, "n 3"]) -> Float[Array, " n"]:
    """Velocity w (ft/s, up) the wake induces normal to the TPP at `points` (eq 2.15)."""
    return segment_induced_velocity(points, *wake.segments())[:, 2]


def _without_own_near_wake(wake: TipVortexWake, cut: float) -> TipVortexWake:
    """The wake seen by blade 0: its own vortex younger than `cut` (rad) left out (`BVISourceModel`)."""
    own = jnp.where(wake.wake_age >= cut, wake.circulation[0], 0.0)
    return eqx.tree_at(lambda w: w.circulation, wake, wake.circulation.at[0].set(own))


def blade_airloads(state: OperatingState, model: BVISourceModel = BVISourceModel()) -> BladeAirloads:
    """The BVI airloads of the reference blade at `model.azimuth_steps` azimuths over a revolution.

    The lift's rate of change dL/dtau = Omega dL/dpsi, which the loading noise needs, is the
    exact derivative of the discretised model (forward-mode `jax.jvp` in psi: the wake, the
    stations and U_T all move with psi), not a finite difference of the sampled lift: a BVI
    impulse spans only a few 0.3 deg steps. Where Beddoes' wake puts a kink in the lift
    (`_wake`), it is a one-sided derivative.

    On the CPU the Biot–Savart sum and its psi-derivative (the bulk of the work) run in a compiled
    kernel (`_fast_biot_savart`: the XLA path's numbers to rounding, its gradients exactly, the XLA
    path where no compiler is found or ``QSAM_JAX_NO_NATIVE=1``). Hence the jvp is taken in
    three links (geometry, sum, lift); the loads differentiate in either mode (the kernel's
    derivatives are the XLA path's, `qsam_jax._native.xla_gradient`).
    """
    dtype = state.radius_ft.dtype
    radius_ratio, width = span_stations(model.span_stations, model.inboard_radius_ratio, dtype)
    azimuth = 2.0 * jnp.pi / model.azimuth_steps * jnp.arange(model.azimuth_steps, dtype=dtype)
    cut = math.radians(model.near_wake_cut_deg)

    def geometry(psi):
        wake = _without_own_near_wake(prescribed_wake(state, psi, model), cut)
        points = lifting_line_points(psi, radius_ratio, state.radius_ft)
        return _checked(points, *wake.segments())  # segment_induced_velocity's checks

    def lift(psi, w):
        u_t = tangential_velocity(radius_ratio, psi, state.mu, state.tip_speed_ft_s)
        return blade_element_lift(
            w, u_t, state.chord_ft, width * state.radius_ft, state.density_slug_ft3, model.lift_curve_slope
        )

    def at_azimuth(psi):
        # The chain rule in three links: the geometry's psi-derivative (jvp), the Biot–Savart sum
        # with its derivative (a compiled kernel on CPU, `_fast_biot_savart`), then the lift's.
        one = jnp.ones_like(psi)
        primals, tangents = jax.jvp(geometry, (psi,), (one,))
        velocity, velocity_per_rad = summed_velocity_jvp(primals, tangents)
        w, w_per_rad = velocity[:, 2], velocity_per_rad[:, 2]
        lift_lb, lift_per_rad = jax.jvp(lift, (psi, w), (one, w_per_rad))
        return w, lift_lb, state.rotor_speed_rad_s * lift_per_rad

    w, lift, lift_rate = lax.map(at_azimuth, azimuth, batch_size=_AZIMUTH_BATCH)
    return BladeAirloads(
        azimuth=azimuth, radius_ratio=radius_ratio, normal_velocity_ft_s=w, lift_lb=lift, lift_rate_lb_s=lift_rate
    )
