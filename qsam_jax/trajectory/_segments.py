"""Trajectory segments and their kinematics in backward time (Appendix C, Fig C.4-C.6, eq C.1-C.3).

A segment is a run of control points with constant [gamma, f_x, dV/dt] (Fig C.4). Along it the
pilot holds one speed, the *held speed*: the airspeed under strategy 1 (`"airspeed"`, eq 5.8) or
the ground speed under strategy 2 (`"groundspeed"`, eq 5.13); without wind the two coincide.
The held speed changes at a constant rate, so going back in time by tau from the segment's end

    V(tau) = V_e + a tau,      a = decel_g g  (a > 0 decelerating: earlier means faster),

and the path length flown in the ground frame over that time is S(tau) = int_0^tau V_g dtau'.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_number
from ._wind import Strategy, air_from_ground, ground_from_air

# Gauss-Legendre rule on [0, 1]. V_g(V_a) is analytic with its branch point at
# V_a = |V_w sin(gamma)|, far below any airspeed flown, so 16 nodes integrate a whole segment
# to rounding error.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)
_NODES, _WEIGHTS = (_NODES + 1.0) / 2.0, _WEIGHTS / 2.0


def _as_float(name: str, value: ArrayLike | None) -> Float[Array, ""] | None:
    return None if value is None else jnp.asarray(check_number(f"Segment.{name}", value), dtype=float)


class Segment(eqx.Module):
    """One trajectory segment: a constant inertial flight path angle, drag and acceleration.

    **Arguments:**

    - `gamma_deg`: the inertial (ground-frame) flight path angle, negative in descent.
    - `length_ft`: the segment's *horizontal* length, >= 0 (a zero-length segment flies no
      element; as the last one with `build(end_z_ft=None)` it is refused, since it would set
      the glide path of a descent never flown). `None` lets `build` find it: a
      non-level segment runs back until its height reaches `entry_altitude_ft`, a level one
      back to `x = start_x_ft`.
    - `decel_g`: constant deceleration along the path in g (negative: acceleration), in the
      frame of the held speed (airspeed under strategy `"airspeed"`, ground speed under
      `"groundspeed"`).
    - `end_airspeed_kt`: the held speed at the segment's end; optional except on the last
      segment (when `build` is not given one). It must equal the speed carried back from the
      later segment: speed jumps between segments are refused.
    - `flat_plate_area_ft2`: total equivalent flat plate area f; `None` takes the aircraft's.
    - `start_airspeed_kt`: for an accelerating or decelerating segment, the held speed at its
      start; the segment then ends (going back in time) where that speed is reached. Give
      this or `length_ft`, not both.
    - `x_force_area_ft2`: an X-force device's added flat plate area f_x (section 5.2.3,
      Table 5.1), on top of f.

    Under strategy `"groundspeed"` the `*_airspeed_kt` speeds are ground speeds (the held speed
    V_NW of eq 5.13). Numeric fields are JAX arrays, so gradients flow to them; a `None` holds no
    leaf and so is part of the pytree's static structure.
    """

    gamma_deg: Float[Array, ""]
    length_ft: Float[Array, ""] | None
    decel_g: Float[Array, ""]
    end_airspeed_kt: Float[Array, ""] | None
    flat_plate_area_ft2: Float[Array, ""] | None
    start_airspeed_kt: Float[Array, ""] | None
    x_force_area_ft2: Float[Array, ""]

    def __init__(
        self,
        gamma_deg: ArrayLike,
        length_ft: ArrayLike | None = None,
        decel_g: ArrayLike = 0.0,
        end_airspeed_kt: ArrayLike | None = None,
        flat_plate_area_ft2: ArrayLike | None = None,
        *,
        start_airspeed_kt: ArrayLike | None = None,
        x_force_area_ft2: ArrayLike = 0.0,
    ):
        self.gamma_deg = _as_float("gamma_deg", gamma_deg)
        self.length_ft = _as_float("length_ft", length_ft)
        self.decel_g = _as_float("decel_g", decel_g)
        self.end_airspeed_kt = _as_float("end_airspeed_kt", end_airspeed_kt)
        self.flat_plate_area_ft2 = _as_float("flat_plate_area_ft2", flat_plate_area_ft2)
        self.start_airspeed_kt = _as_float("start_airspeed_kt", start_airspeed_kt)
        self.x_force_area_ft2 = _as_float("x_force_area_ft2", x_force_area_ft2)

    @property
    def gamma(self) -> Float[Array, ""]:
        """The inertial flight path angle in radians."""
        return units.deg_to_rad(self.gamma_deg)


def _distance_residual(tau, args):
    kinematics, distance, time_scale_speed = args
    # In seconds, so that Newton's absolute tolerance means the same on every segment.
    return (kinematics.ground_distance(tau) - distance) / time_scale_speed


class Kinematics(eqx.Module):
    """The held speed of one segment as a function of backward time tau from its end (eq C.3).

    Fields are scalars, or arrays of one shape for a batch of segments (one per element).

    `linear` (static) says the ground speed is linear in time, i.e. no wind or strategy
    `"groundspeed"`: then distances and durations are eq C.3's closed forms. Otherwise (wind
    under strategy `"airspeed"`) V_g = V_g(V_a) of eq 5.9 and distances are Gauss-Legendre
    quadratures, durations Newton solves of them.
    """

    end_speed_ft_s: Float[Array, "*s"]
    decel_ft_s2: Float[Array, "*s"]
    gamma: Float[Array, "*s"]
    wind_ft_s: Float[Array, "*s"]
    strategy: Strategy = eqx.field(static=True)
    linear: bool = eqx.field(static=True)

    def held_speed(self, tau: Float[Array, "*n"]) -> Float[Array, "*n"]:
        """V(tau) = V_e + a tau: the held speed tau seconds before the segment's end."""
        return self.end_speed_ft_s + self.decel_ft_s2 * tau

    def frames(self, speed: Float[Array, "*n"]) -> tuple[Float[Array, "*n"], Float[Array, "*n"], Float[Array, "*n"]]:
        """(V_a, gamma_a, V_g) at the held speed `speed`: eq 5.8-5.9 or eq 5.13-5.14, in exact form (eq 5.7).

        The frame relations are always the exact ones, so that the ground path is exactly the
        specified one whatever form the performance model uses.
        """
        if self.strategy == "airspeed":
            groundspeed, gamma_air = ground_from_air(speed, self.gamma, self.wind_ft_s)
            return speed, gamma_air, groundspeed
        airspeed, gamma_air = air_from_ground(speed, self.gamma, self.wind_ft_s)
        return airspeed, gamma_air, speed

    def ground_distance(self, tau: Float[Array, "*n"]) -> Float[Array, "*n"]:
        """S(tau): path length flown in the ground frame over the last tau seconds of the segment.

        Closed form when `linear`: S = V_e tau + a tau^2 / 2 (eq C.3 with Delta t = -tau).
        """
        if self.linear:
            return tau * (self.end_speed_ft_s + 0.5 * self.decel_ft_s2 * tau)
        nodes = jnp.asarray(_NODES, dtype=tau.dtype)
        weights = jnp.asarray(_WEIGHTS, dtype=tau.dtype)
        at_nodes = jax.tree.map(lambda a: a[..., None], self)  # a batch of segments meets the node axis
        _, _, groundspeed = at_nodes.frames(at_nodes.held_speed(tau[..., None] * nodes))
        return tau * jnp.sum(weights * groundspeed, axis=-1)

    def duration(self, distance: Float[Array, ""]) -> Float[Array, ""]:
        """The tau at which S(tau) = `distance`.

        Closed form when `linear`: tau = 2 S / (V_e + sqrt(V_e^2 + 2 a S)), the root of eq C.3
        that stays finite when a = 0. Otherwise that formula at the end ground speed starts a
        Newton solve (optimistix; differentiated implicitly).
        """
        _, _, end_groundspeed = self.frames(self.end_speed_ft_s)
        tau = 2.0 * distance / (end_groundspeed + jnp.sqrt(end_groundspeed**2 + 2.0 * self.decel_ft_s2 * distance))
        if self.linear:
            return tau
        # sqrt(eps): Newton converges quadratically, so the step that meets it lands at rounding error.
        tol = float(np.sqrt(np.finfo(tau.dtype).eps))
        solution = optx.root_find(
            _distance_residual, optx.Newton(rtol=tol, atol=tol), tau, args=(self, distance, end_groundspeed)
        )
        return solution.value

    def state(self, tau: Float[Array, "*n"]) -> tuple[Float[Array, "*n"], ...]:
        """(V_a, gamma_a, V_g, dV_a/dt, dgamma_a/dt) tau seconds before the segment's end.

        The rates are forward-time derivatives, the tangent of `frames` along dV/dt = -a.
        """
        held = self.held_speed(tau)
        rate = jnp.broadcast_to(-self.decel_ft_s2, held.shape)
        (airspeed, gamma_air, groundspeed), (accel, gamma_rate, _) = jax.jvp(self.frames, (held,), (rate,))
        return airspeed, gamma_air, groundspeed, accel, gamma_rate
