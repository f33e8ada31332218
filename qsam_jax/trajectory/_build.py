"""Backward-chained control points of a segmented trajectory (Appendix C, eq C.1-C.3; sections 5.1.4, 5.2.2, 5.3)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_choice, check_range, is_concrete, refuse_if
from ..aircraft import Rotorcraft
from ..performance import FORMS, QUASI_STATIC_ACCEL_LIMIT_G, quasi_static
from ._segments import Kinematics, Segment
from ._trajectory import SegmentInterfaces, Trajectory
from ._wind import STRATEGIES, Strategy, ground_from_air

GAMMA_LIMIT_DEG = 30.0  # |gamma_g| < 30 deg: beyond the seed's approaches (Table 5.1: -2 to -9 deg)
END_X_FT = -500.0  # "noise calculations are terminated when the helicopter is 500 ft past the y-axis" (5.1.4)
# Rounding slack: a segment may overrun its elements by this fraction of a revolution, and
# speeds this close (relative) meet without a jump.
_REVOLUTION_RTOL = 1e-9
_SPEED_RTOL = 1e-9
_MIN_ELEMENTS = 1024  # the Fig 5.8 approach at 73 kt has ~600
# Segment fields that may be None: (lower bound, check_range keywords).
_OPTIONAL_BOUNDS = {
    "length_ft": (0.0, {"units": "ft"}),
    "end_airspeed_kt": (0.0, {"lower_inclusive": False, "units": "kt"}),
    "flat_plate_area_ft2": (0.0, {"units": "ft^2"}),
    "start_airspeed_kt": (0.0, {"lower_inclusive": False, "units": "kt"}),
}


def _show(value, unit: str) -> str:
    return f"{float(value):g} {unit}" if is_concrete(value) else "a traced value"


def _checked_float(name: str, value, lower=None, **kwargs) -> Float[Array, ""]:
    """`value` as a checked float array (>= `lower`; finite), so strict dtype promotion never meets an int."""
    return jnp.asarray(check_range(name, value, lower, None, **kwargs), dtype=float)


def _check_segment(segment: Segment, index: int, allow_beyond_quasi_static: bool) -> Segment:
    """`segment` with every input checked (names like `segments[2].decel_g`)."""
    name = f"segments[{index}]"
    if not isinstance(segment, Segment):
        raise TypeError(f"{name} = {segment!r} is not a qsam_jax.trajectory.Segment")
    if segment.length_ft is not None and segment.start_airspeed_kt is not None:
        raise ValueError(f"{name} has both length_ft and start_airspeed_kt: give one, they each end the segment")
    if allow_beyond_quasi_static:
        decel = check_range(f"{name}.decel_g", segment.decel_g, units="g")
    else:
        limit = QUASI_STATIC_ACCEL_LIMIT_G
        decel = check_range(
            f"{name}.decel_g (quasi-static bound |dV/dt| <= 0.1 g; pass allow_beyond_quasi_static=True to override)",
            segment.decel_g, -limit, limit, units="g",
        )
    if segment.start_airspeed_kt is not None:
        decel = refuse_if(
            decel, decel == 0, f"{name}.start_airspeed_kt is given but decel_g = 0: a constant speed never changes"
        )
    gamma_deg = check_range(
        f"{name}.gamma_deg", segment.gamma_deg, -GAMMA_LIMIT_DEG, GAMMA_LIMIT_DEG,
        lower_inclusive=False, upper_inclusive=False, units="deg",
    )
    optional = {
        field: None if getattr(segment, field) is None
        else check_range(f"{name}.{field}", getattr(segment, field), lower, None, **kwargs)
        for field, (lower, kwargs) in _OPTIONAL_BOUNDS.items()
    }
    x_force = check_range(f"{name}.x_force_area_ft2", segment.x_force_area_ft2, 0.0, None, units="ft^2")
    return dataclasses.replace(segment, gamma_deg=gamma_deg, decel_g=decel, x_force_area_ft2=x_force, **optional)


def _check_held_speed(name: str, speed, gamma, wind, strategy: Strategy):
    """Refuse a held speed that is not positive or not below the seed's speed of sound, a headwind
    that stops the helicopter over the ground (strategy 1), or a tailwind that leaves it no
    forward airspeed (strategy 2)."""
    speed = check_range(
        name, speed, 0.0, units.SPEED_OF_SOUND_FT_S, lower_inclusive=False, upper_inclusive=False, units="ft/s"
    )
    if strategy == "airspeed":
        groundspeed, _ = ground_from_air(speed, gamma, wind)
        message = (
            f"{name}: the ground speed (eq 5.9) is not positive, a headwind (wind_kt) at least the airspeed; "
            "|wind_kt| must stay below the held airspeed"
        )
        speed = refuse_if(speed, ~(groundspeed > 0), message)
    else:
        # eq 5.7: the air-relative velocity's horizontal part; at or below zero the flight path
        # angle through the air is past -90 deg and no quasi-static state exists.
        forward = wind + speed * jnp.cos(gamma)
        message = (
            f"{name}: the airspeed (eq 5.7) has no forward part, a tailwind (wind_kt < 0) at least the ground "
            "speed; under strategy 'groundspeed' |wind_kt| must stay below the held ground speed"
        )
        speed = refuse_if(speed, ~(forward > 0), message)
    return speed


def _open_length(gamma, end_x_ft, end_z_ft, entry_altitude_ft, start_x_ft) -> Float[Array, ""]:
    """Horizontal length of a segment without `length_ft`: a non-level one runs back to
    `entry_altitude_ft`, a level one to `start_x_ft`."""
    level = gamma == 0
    rise = jnp.where(level, 1.0, jnp.tan(-gamma))  # height gained per foot flown back; 1 keeps the unused branch finite
    return jnp.where(level, start_x_ft - end_x_ft, (entry_altitude_ft - end_z_ft) / rise)


class _Leg(eqx.Module):
    """One segment chained backward: its kinematics, extent, end state (t from the trajectory's
    end) and drag. Stacked, the same class holds every segment (arrays of shape (n_segments,))."""

    kinematics: Kinematics
    duration_s: Float[Array, "*s"]
    distance_ft: Float[Array, "*s"]
    start_speed_ft_s: Float[Array, "*s"]
    end_x_ft: Float[Array, "*s"]
    end_z_ft: Float[Array, "*s"]
    end_t_s: Float[Array, "*s"]
    flat_plate_area_ft2: Float[Array, "*s"]
    x_force_area_ft2: Float[Array, "*s"]

    def position(self, distance_ft):
        """(x, z) `distance_ft` back along the ground path from the segment's end (eq C.3)."""
        gamma = self.kinematics.gamma
        return self.end_x_ft + distance_ft * jnp.cos(gamma), self.end_z_ft - distance_ft * jnp.sin(gamma)


def _chain(segments, end_x, end_z, end_speed, wind, strategy, entry_altitude, start_x, default_area) -> list[_Leg]:
    """Chain the segments back from the end state, one whole segment at a time (closed forms of
    eq C.3 or their quadrature); returns the legs in flight order."""
    # eq C.3's closed forms hold when the ground speed is linear in time.
    linear = strategy == "groundspeed" or (is_concrete(wind) and float(wind) == 0.0)
    legs = []
    x, z, t = end_x, end_z, jnp.zeros_like(end_speed)
    speed = _check_held_speed("end_airspeed_kt", end_speed, segments[-1].gamma, wind, strategy)
    for i in reversed(range(len(segments))):
        segment, name = segments[i], f"segments[{i}]"
        if segment.end_airspeed_kt is not None:
            later = "the end state" if i == len(segments) - 1 else f"segments[{i + 1}]"
            given = units.kt_to_ft_s(segment.end_airspeed_kt)
            speed = refuse_if(
                speed,
                jnp.abs(given - speed) > _SPEED_RTOL * speed,
                f"{name}.end_airspeed_kt = {_show(segment.end_airspeed_kt, 'kt')} differs from the speed carried back "
                f"from {later}, {_show(units.ft_s_to_kt(speed), 'kt')}: held speeds cannot jump between segments",
            )
        kinematics = Kinematics(speed, units.g_to_ft_s2(segment.decel_g), segment.gamma, wind, strategy, linear)
        if segment.start_airspeed_kt is not None:
            duration = check_range(
                f"time for {name} to go from start_airspeed_kt to its end speed (decel_g has the wrong sign)",
                (units.kt_to_ft_s(segment.start_airspeed_kt) - speed) / kinematics.decel_ft_s2,
                0.0, None, units="s",
            )
            distance = kinematics.ground_distance(duration)
        else:
            if segment.length_ft is None:
                horizontal = check_range(
                    f"{name} horizontal length (length_ft=None: back to entry_altitude_ft, level: to start_x_ft)",
                    _open_length(segment.gamma, x, z, entry_altitude, start_x), 0.0, None, units="ft",
                )
            else:
                horizontal = segment.length_ft
            distance = horizontal / jnp.cos(segment.gamma)
            duration = kinematics.duration(distance)
        speed = _check_held_speed(
            f"held speed at the start of {name}", kinematics.held_speed(duration), segment.gamma, wind, strategy
        )
        area = default_area if segment.flat_plate_area_ft2 is None else segment.flat_plate_area_ft2
        leg = _Leg(kinematics, duration, distance, speed, x, z, t, area, segment.x_force_area_ft2)
        legs.append(leg)
        (x, z), t = leg.position(distance), t - duration
    return legs[::-1]


def _element_counts(legs: list[_Leg], period, element_counts) -> tuple[int, ...]:
    """Elements per segment: given, or ceil(duration / T_rev) from concrete durations."""
    if element_counts is None:
        durations = [leg.duration_s for leg in legs]
        if not is_concrete((durations, period)):
            raise ValueError(
                "element_counts = None, but build runs under jit/grad: the number of control points is a static "
                "shape; pass element_counts, e.g. the .element_counts of a concrete build"
            )
        return tuple(max(0, math.ceil(float(d / period) - _REVOLUTION_RTOL)) for d in durations)
    counts = tuple(element_counts)
    if len(counts) != len(legs) or not all(isinstance(n, (int, np.integer)) and n >= 0 for n in counts):
        raise ValueError(f"element_counts = {element_counts!r} must hold an integer >= 0 for each of the segments")
    return tuple(int(n) for n in counts)


MAX_CONTROL_POINTS = 20_000


def _check_size(counts: tuple[int, ...], period, max_control_points: int) -> None:
    """Refuse more than `max_control_points` control points before they are computed."""
    if not (isinstance(max_control_points, int) and max_control_points >= 1):
        raise ValueError(f"max_control_points = {max_control_points!r} must be a positive integer")
    n = sum(counts)
    if n > max_control_points:
        raise ValueError(
            f"the trajectory needs {n:,} control points (one per rotor revolution, {n * float(period) / 60.0:,.0f} "
            f"min of flight), more than max_control_points = {max_control_points:,}; its ground mapping would "
            "take that many times the ~1.5 ms per control point of the default observer plane: shorten the "
            "segments or raise max_control_points"
        )


def _check_counts(legs: list[_Leg], counts: tuple[int, ...], period) -> list[_Leg]:
    """The legs, refused where a segment lasts longer than its elements' revolutions."""
    return [
        eqx.tree_at(
            lambda leg: leg.duration_s,
            leg,
            refuse_if(
                leg.duration_s,
                leg.duration_s > (n + _REVOLUTION_RTOL) * period,
                f"element_counts[{i}] = {n} is too few for segments[{i}], which lasts {_show(leg.duration_s, 's')}"
                f" (one element per rotor revolution, T_rev = {_show(period, 's')})",
            ),
        )
        for i, (leg, n) in enumerate(zip(legs, counts))
    ]


def _crossing_time(legs: list[_Leg]) -> Float[Array, ""]:
    """Time (from the trajectory's end) at which the helicopter passes x = 0; 0 if it never does."""
    time, found = jnp.zeros_like(legs[-1].end_t_s), jnp.asarray(False)
    for leg in reversed(legs):
        cos_gamma = jnp.cos(leg.kinematics.gamma)
        crosses = (leg.end_x_ft <= 0) & (leg.end_x_ft + leg.distance_ft * cos_gamma >= 0)
        # Clipped so that the legs that do not cross stay finite (and so do their gradients).
        back = jnp.clip(-leg.end_x_ft / cos_gamma, 0.0, leg.distance_ft)
        time = jnp.where(found | ~crosses, time, leg.end_t_s - leg.kinematics.duration(back))
        found = found | crosses
    return time


def _layout(counts: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(segment, revolution, earliest) of every element in chronological order.

    `revolution` k counts back from the segment's end. The arrays are padded with dummy
    elements to a power of two, at least `_MIN_ELEMENTS`, so that one compilation of
    `_elements` serves every trajectory of that size class (op-by-op dispatch would compile
    each primitive anew for each new length).
    """
    segment = np.repeat(np.arange(len(counts)), counts)
    revolution = np.concatenate([np.arange(n)[::-1] for n in counts])
    earliest = revolution == np.repeat(np.asarray(counts) - 1, counts)
    padding = (0, max(_MIN_ELEMENTS, 1 << (segment.size - 1).bit_length()) - segment.size)
    return tuple(np.pad(a, padding) for a in (segment, revolution, earliest))


@eqx.filter_jit
def _elements(ac: Rotorcraft, legs: _Leg, layout, t_zero, form, atmosphere, allow_beyond_quasi_static):
    """Control points of the stacked `legs` laid out by `_layout`, and the segment interfaces.

    Element k of a segment spans [k T_rev, (k + 1) T_rev] back from the segment's end (eq C.3),
    except the earliest, which ends on the segment's start (shortened, or empty for surplus
    elements); its control point is its mid-time (Fig C.4).
    """
    segment, revolution, earliest = layout
    period = ac.revolution_period_s
    leg = jax.tree.map(lambda a: a[segment], legs)
    k = revolution.astype(period.dtype)
    back_start = jnp.minimum(k * period, leg.duration_s)
    back_end = jnp.where(earliest, leg.duration_s, jnp.minimum((k + 1.0) * period, leg.duration_s))
    tau = 0.5 * (back_start + back_end)
    x, z = leg.position(leg.kinematics.ground_distance(tau))
    airspeed, gamma_air, groundspeed, accel, gamma_rate = leg.kinematics.state(tau)
    state = quasi_static(
        ac,
        airspeed,
        gamma_air,
        accel,
        leg.flat_plate_area_ft2,
        x_force_area_ft2=leg.x_force_area_ft2,
        gamma_rate=gamma_rate,
        form=form,
        atmosphere=atmosphere,
        allow_beyond_quasi_static=allow_beyond_quasi_static,
    )
    duration = back_end - back_start
    points = dict(
        t_s=leg.end_t_s - tau - t_zero,
        x_ft=x,
        y_ft=jnp.zeros_like(x),
        z_ft=z,
        airspeed_ft_s=airspeed,
        groundspeed_ft_s=groundspeed,
        gamma=leg.kinematics.gamma,
        gamma_air=gamma_air,
        accel_ft_s2=accel,
        flat_plate_area_ft2=leg.flat_plate_area_ft2 + leg.x_force_area_ft2,
        mu=state.mu,
        alpha_tpp=state.alpha_tpp,
        hover_tip_mach=state.hover_tip_mach,
        thrust_coefficient=state.thrust_coefficient,
        effective_inflow_angle=state.effective_inflow_angle,
        duration_s=duration,
        valid=duration > 0,
        segment_index=segment,
    )
    return points, _interfaces(legs, t_zero)


def _interfaces(legs: _Leg, t_zero) -> SegmentInterfaces:
    """Each segment's start, then the end of the last, from the stacked `legs`."""
    def with_end(starts, end):
        return jnp.concatenate([starts, end[-1:]])

    kinematics = jax.tree.map(lambda a: with_end(a, a), legs.kinematics)
    start_x, start_z = legs.position(legs.distance_ft)
    airspeed, _, groundspeed = kinematics.frames(with_end(legs.start_speed_ft_s, legs.kinematics.end_speed_ft_s))
    return SegmentInterfaces(
        t_s=with_end(legs.end_t_s - legs.duration_s, legs.end_t_s) - t_zero,
        x_ft=with_end(start_x, legs.end_x_ft),
        z_ft=with_end(start_z, legs.end_z_ft),
        airspeed_ft_s=airspeed,
        groundspeed_ft_s=groundspeed,
    )


def build(
    ac: Rotorcraft,
    segments: Sequence[Segment],
    end_x_ft: ArrayLike = END_X_FT,
    end_z_ft: ArrayLike | None = None,
    end_airspeed_kt: ArrayLike | None = None,
    wind_kt: ArrayLike = 0.0,
    strategy: Strategy = "airspeed",
    *,
    landing_x_ft: ArrayLike = -1000.0,
    entry_altitude_ft: ArrayLike = 1000.0,
    start_x_ft: ArrayLike = 13000.0,
    form: str = "small-angle",
    atmosphere=None,
    element_counts: Sequence[int] | None = None,
    allow_beyond_quasi_static: bool = False,
    max_control_points: int = MAX_CONTROL_POINTS,
) -> Trajectory:
    """Control points of a segmented approach, chained backward from its end (Appendix C).

    **Arguments:**

    - `ac`: the `Rotorcraft`.
    - `segments`: `Segment`s in flight order (the first is flown first).
    - `end_x_ft`, `end_z_ft`: the end state's position. `end_z_ft=None` puts it on the last
      segment's glide path through the landing point (`landing_x_ft`, z = 0):
      z = (end_x - landing_x) tan(-gamma).
    - `end_airspeed_kt`: the held speed at the end; `None` takes the last segment's
      `end_airspeed_kt`.
    - `wind_kt`: steady longitudinal wind, > 0 a headwind (section 5.3).
    - `strategy`: the held speed: `"airspeed"` (piloting strategy 1, eq 5.8) or
      `"groundspeed"` (strategy 2, eq 5.13). Both hold the inertial flight path angle.
    - `landing_x_ft`, `entry_altitude_ft`, `start_x_ft`: the geometry of Fig 5.8 that segments
      without `length_ft` run back to (see below).
    - `form`: `quasi_static`'s form, `"small-angle"` (eq 5.1) or `"exact"`. The wind frame
      relations are always exact (eq 5.7), so the ground path is exactly the specified one.
    - `atmosphere`: passed to `quasi_static` (`None`: the seed's rho and a0).
    - `element_counts`: elements per segment, needed when the inputs are traced (under `jit`
      or `grad`), e.g. `build(...).element_counts` of a concrete build. Larger counts than
      needed are allowed: the surplus elements get zero duration and `valid=False` and carry
      the segment's start state. Too few raise.
    - `allow_beyond_quasi_static`: accept |decel_g| > 0.1 (section 5.1.1).
    - `max_control_points`: the most control points (rotor revolutions) a trajectory may have
      before it is refused (default 20,000: about an hour of the AH-1's flight, 30 times the
      Chapter-5 approaches); raise it for a longer one.

    **Returns:** a `Trajectory` of control points in chronological order.

    **Semantics** (our reading where the seed is silent):

    - The trajectory is chained backward from the end state in steps of one rotor revolution
      (eq C.3, exact for constant acceleration: Delta s = -(V Delta t + (dV/dt) Delta t^2 / 2),
      Delta t = -T_rev). Each segment's earliest element is shortened so that segment
      interfaces are hit exactly; every control point is at its element's mid-time (the
      mid-revolution point of Fig C.4).
    - Going back, a segment ends at its `length_ft`; or, with `start_airspeed_kt`, where the
      held speed reaches it; or, with neither, a non-level segment runs back until z reaches
      `entry_altitude_ft` and a level one back to `x = start_x_ft`.
    - A segment's `end_airspeed_kt`, where given, must equal the speed carried back from the
      later segment: speeds are continuous, only gamma, f and dV/dt jump (Fig C.6).
    - The helicopter flies towards -x (Fig 5.8): x = x_end + S cos(gamma), z = z_end - S sin(gamma)
      at path length S flown back. t = 0 when it passes x = 0 (section 5.1.4), or at the end
      if it never does.
    - With wind under strategy `"airspeed"` the ground speed is V_g(V_a) of eq 5.9, distances
      are Gauss-Legendre quadratures and durations Newton solves; under `"groundspeed"` the
      kinematics are eq C.3 in the ground frame and V_a, gamma_a come from eq 5.14. Each
      control point's state is `quasi_static` at V_a, gamma_a with the aerodynamic
      acceleration dV_a/dt and gamma rate dgamma_a/dt.

    Inputs are checked first; a bad one raises a ValueError that names it (under `jit`, an
    `equinox` runtime error).
    """
    check_choice("strategy", strategy, STRATEGIES)
    check_choice("form", form, FORMS)
    if len(segments) == 0:
        raise ValueError("segments = [] is empty: a trajectory needs at least one Segment")
    segments = [_check_segment(s, i, allow_beyond_quasi_static) for i, s in enumerate(segments)]
    end_x = _checked_float("end_x_ft", end_x_ft, units="ft")
    if end_airspeed_kt is None:
        end_airspeed_kt = segments[-1].end_airspeed_kt
        if end_airspeed_kt is None:
            raise ValueError("end_airspeed_kt = None and the last segment has no end_airspeed_kt: give the end speed")
    end_airspeed_kt = _checked_float("end_airspeed_kt", end_airspeed_kt, 0.0, lower_inclusive=False, units="kt")
    end_speed = units.kt_to_ft_s(end_airspeed_kt)
    if end_z_ft is None:
        # A last segment of zero length flies nothing, yet it would set the glide path the end is
        # put on (the whole approach then flew at 52.6 ft, its descent never flown): refused.
        last = segments[-1].length_ft
        if last is not None and is_concrete(last) and float(last) == 0.0:
            raise ValueError(
                f"segments[{len(segments) - 1}].length_ft = 0 with end_z_ft = None: the end would sit on the glide "
                "path of a descent that is never flown; give end_z_ft, or leave the segment out"
            )
        end_z = check_range(
            "end_z_ft (None: on the last segment's glide path through landing_x_ft)",
            (end_x - _checked_float("landing_x_ft", landing_x_ft, units="ft")) * jnp.tan(-segments[-1].gamma),
            0.0, None, units="ft",
        )
    else:
        end_z = _checked_float("end_z_ft", end_z_ft, 0.0, units="ft")
    wind = units.kt_to_ft_s(_checked_float("wind_kt", wind_kt, units="kt"))
    legs = _chain(
        segments, end_x, end_z, end_speed, wind, strategy,
        _checked_float("entry_altitude_ft", entry_altitude_ft, units="ft"),
        _checked_float("start_x_ft", start_x_ft, units="ft"),
        ac.flat_plate_area_ft2,
    )
    counts = _element_counts(legs, ac.revolution_period_s, element_counts)
    _check_size(counts, ac.revolution_period_s, max_control_points)
    legs = _check_counts(legs, counts, ac.revolution_period_s)
    t_zero = _crossing_time(legs)
    stacked = jax.tree.map(lambda *leaves: jnp.stack(leaves), *legs)
    points, interfaces = _elements(ac, stacked, _layout(counts), t_zero, form, atmosphere, allow_beyond_quasi_static)
    n = sum(counts)
    return Trajectory(
        **{name: value[:n] for name, value in points.items()},
        interfaces=interfaces,
        wind_ft_s=wind,
        element_counts=counts,
        strategy=strategy,
    )


def approach(
    ac: Rotorcraft,
    gamma_deg: ArrayLike = -6.0,
    airspeed_kt: ArrayLike = 73.0,
    *,
    decel_g: ArrayLike = 0.0,
    decel_end_x_ft: ArrayLike = 0.0,
    final_airspeed_kt: ArrayLike = 53.0,
    wind_kt: ArrayLike = 0.0,
    strategy: Strategy = "airspeed",
    x_force_area_ft2: ArrayLike = 0.0,
    end_x_ft: ArrayLike = END_X_FT,
    **build_kwargs,
) -> Trajectory:
    """The Chapter-5 approach of Fig 5.8, at constant speed or decelerating (section 5.2.2).

    Level flight at `entry_altitude_ft` (1000 ft) from `start_x_ft`, then a constant-gamma
    descent aimed at the landing point (`landing_x_ft` = -1000 ft, z = 0), ending at
    `end_x_ft` = -500 ft, 500 ft past the y-axis (section 5.1.4). With `decel_g` > 0 (or
    traced), the section 5.2.2 profile: `airspeed_kt` on the glide path, then a constant
    deceleration to `final_airspeed_kt` that ends at `decel_end_x_ft`, then
    `final_airspeed_kt` to the end. The X-force device (`x_force_area_ft2`) is deployed on
    the descent, not in the level entry. Other keywords go to `build`.

    `gamma_deg` must be negative: a level or climbing "approach" never reaches the landing point
    and is refused (a `ValueError`, inside `jit` an `equinox.error_if` error).

    `approach(ac, -6.0, 93.0, decel_g=0.05)` is the seed's decelerating approach: descent
    from 1000 ft at x ~ 8500 ft, deceleration from x ~ 5200 ft, z ~ 650 ft, to 53 kt at
    x = 0, z = 105 ft.
    """
    # Checked under this function's names first (build would name its own parameters).
    airspeed_kt, final_airspeed_kt = (
        check_range(name, value, 0.0, units.ft_s_to_kt(units.SPEED_OF_SOUND_FT_S), lower_inclusive=False,
                    upper_inclusive=False, units="kt")
        for name, value in (("airspeed_kt", airspeed_kt), ("final_airspeed_kt", final_airspeed_kt))
    )
    decel_g = check_range("decel_g", decel_g, 0.0, None, units="g")
    for name, value in (("decel_end_x_ft", decel_end_x_ft), ("wind_kt", wind_kt), ("end_x_ft", end_x_ft)):
        check_range(name, value, units="ft" if name.endswith("_ft") else "kt")
    x_force_area_ft2 = check_range("x_force_area_ft2", x_force_area_ft2, 0.0, None, units="ft^2")
    # The descent is aimed at the landing point: a level or climbing one never gets there, and the
    # backward chaining would fly it along the ground (z = 0 throughout) instead of refusing.
    gamma_deg = check_range(
        "gamma_deg (an approach descends to the landing point; for level flight at an altitude, "
        "build(ac, [Segment(0.0)], end_x_ft, end_z_ft=...))", gamma_deg, -90.0, 0.0,
        lower_inclusive=False, upper_inclusive=False, units="deg",
    )
    segments = [Segment(0.0), Segment(gamma_deg, x_force_area_ft2=x_force_area_ft2)]
    end_airspeed_kt = airspeed_kt
    if not (is_concrete(decel_g) and float(decel_g) == 0.0):
        decel_g = check_range("decel_g", decel_g, 0.0, None, lower_inclusive=False, units="g")
        final_length = check_range(
            "decel_end_x_ft - end_x_ft (the final constant-speed leg)", decel_end_x_ft - end_x_ft, 0.0, None, units="ft"
        )
        segments.append(
            Segment(gamma_deg, decel_g=decel_g, start_airspeed_kt=airspeed_kt, x_force_area_ft2=x_force_area_ft2)
        )
        if not (is_concrete(final_length) and float(final_length) == 0.0):  # no final leg: the deceleration ends it
            segments.append(Segment(gamma_deg, final_length, x_force_area_ft2=x_force_area_ft2))
        end_airspeed_kt = final_airspeed_kt
    return build(
        ac, segments, end_x_ft, end_airspeed_kt=end_airspeed_kt, wind_kt=wind_kt, strategy=strategy, **build_kwargs
    )
