"""From BVI airloads to one-third-octave band levels at observers fixed in the medium (section 2.2.1).

1. Each span station of each blade is a compact chordwise lift dipole moving with the rotor,
   whose hub moves through the medium at the flight velocity (`rotor_dipoles`).
2. Farassat's formulation 1A, forward in time over `source_revolutions` (2) revolutions of
   source time, each station's history resampled by cubic splines onto the observer's uniform
   time grid and summed (`qsam_jax.source.loading_noise`; here its blocked form with times
   relative to each observer, `_loading_noise.windowed_loading_noise`).
3. Each observer hears one revolution: the window from the arrival of the hub's signal emitted
   at the revolution's start (tau = 0, reference blade at psi = 0) to that of the signal emitted
   at its end, tau = T (`observer_windows`), the seed's definition.
4. The window's FFT gives the mean-square pressure in each FFT bin; a band's mean square is the
   sum of its bins' (`band_mean_square`), its level 10 log10(p^2 / (20 uPa)^2).

Source time: the revolution heard is tau in [0, T]; the sources run from tau = -T/2 to
tau = (source_revolutions - 1/2) T (`rotor_dipoles`), so that what reaches any observer during
its window was emitted inside the computed span. The hub is at the origin at tau = T/2: the
mid-interval hub position on which the radiation sphere is centred (section 2.2.2).

Only part of that span can be heard (`audible_dipoles`): a point at most R from the hub h(tau)
is received at t(tau) = tau + |x - y(tau)| / c within R / c of the hub's own signal
g(tau) = tau + |x - h(tau)| / c, and g rises at least at the rate 1 - V / c. The window runs
from g(0) to g(T), so by the triangle inequality nothing emitted before tau = -R / (c - V) or
after T + R / (c - V) arrives in it. That margin, a = R / ((c - V) dtau) source steps, is
M_H / (2 pi (1 - V / c)) of a revolution: 0.13 for the AH-1 at mu = 0.165, at most 1 / (2 pi)
in level flight with a subsonic advancing tip, and below a quarter revolution for every state
with a subsonic advancing tip and |alpha_TPP| up to about 65 deg. The acoustics therefore run
on a static quarter-revolution margin (`AUDIBLE_MARGIN_REVOLUTIONS`) each side of the heard
revolution, plus one sample each side so that every interval an observer's samples fall in
keeps its three-point spline slopes (`_farassat._interval_cubics`: one-sided at the ends),
and a state needing more is refused (`refuse_inaudible`). The levels are those of all
`source_revolutions` to rounding: 1.5 revolutions of sources instead of 2 at the defaults.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jax import lax
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import is_concrete, refuse_if
from ._airloads import BladeAirloads, lifting_line_points
from ._loading_noise import windowed_loading_noise
from ._model import BVISourceModel, OperatingState

AUDIBLE_MARGIN_REVOLUTIONS = 0.25
"""Source time kept each side of the heard revolution (`audible_dipoles`), in revolutions."""


class CompactDipoles(eqx.Module):
    """Point forces on the fluid and their kinematics, in the medium frame, at `source_time`.

    The frame is fixed to the medium with tip-path-plane axes (x aft, y to psi = 90 deg, z up),
    its origin at the hub's position at tau = T/2. Source index = blade * n_span + station.
    """

    source_time: Float[Array, " n_tau"]
    position: Float[Array, "n_sources n_tau 3"]
    velocity: Float[Array, "n_sources n_tau 3"]
    acceleration: Float[Array, "n_sources n_tau 3"]
    force: Float[Array, "n_sources n_tau 3"]
    force_rate: Float[Array, "n_sources n_tau 3"]


def hub_position(state: OperatingState, source_time: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch 3"]:
    """The hub's position in the medium frame, ft: V (tau - T/2), at the origin at tau = T/2."""
    return (jnp.asarray(source_time) - 0.5 * state.period_s)[..., None] * state.hub_velocity_ft_s


def rotor_dipoles(
    state: OperatingState, airloads: BladeAirloads, model: BVISourceModel = BVISourceModel()
) -> CompactDipoles:
    """The compact lift dipoles of every blade's span stations over `model.source_revolutions`.

    Blade i is at psi = Omega tau + 2 pi i / N_b; its loads are the reference blade's at that
    azimuth (steady flight, `BladeAirloads`), repeated every revolution. Each station moves
    with the hub at V and rotates at Omega, so its velocity is V + Omega r (-sin psi, cos psi, 0)
    and its acceleration -Omega^2 r (cos psi, sin psi, 0). The force on the fluid is minus the
    lift, along -z (the blade normal); its rate is minus the lift's rate.
    """
    n_psi = model.azimuth_steps
    if n_psi % state.n_blades:
        raise ValueError(
            f"azimuth_step_deg = {model.azimuth_step_deg!r} gives {n_psi} steps per revolution, "
            f"not a multiple of the {state.n_blades} blades"
        )
    dtype = state.radius_ft.dtype
    first = (n_psi * (model.source_revolutions - 1)) // 2  # samples before tau = 0
    step = jnp.arange(model.source_revolutions * n_psi + 1) - first
    source_time = step.astype(dtype) * (state.period_s / n_psi)
    # (n_blades, n_tau) indices into the revolution of loads, and the blades' azimuths.
    blade = jnp.arange(state.n_blades)[:, None]
    index = (step + blade * (n_psi // state.n_blades)) % n_psi
    azimuth = state.rotor_speed_rad_s * source_time + (2.0 * jnp.pi / state.n_blades) * blade.astype(dtype)

    def per_source(values):  # (n_blades, n_tau, n_span) -> (n_sources, n_tau)
        return jnp.moveaxis(values, -1, 1).reshape(-1, source_time.size)

    radial = jnp.stack([jnp.cos(azimuth), jnp.sin(azimuth), jnp.zeros_like(azimuth)], axis=-1)
    tangential = jnp.stack([-jnp.sin(azimuth), jnp.cos(azimuth), jnp.zeros_like(azimuth)], axis=-1)
    radius = state.radius_ft * airloads.radius_ratio  # (n_span,)
    in_plane = lifting_line_points(azimuth[..., None], airloads.radius_ratio, state.radius_ft)
    position = hub_position(state, source_time)[:, None] + in_plane  # (n_blades, n_tau, n_span, 3)
    omega = state.rotor_speed_rad_s
    velocity = state.hub_velocity_ft_s + omega * radius[:, None] * tangential[:, :, None]
    acceleration = -(omega**2) * radius[:, None] * radial[:, :, None]
    up = jnp.array([0.0, 0.0, 1.0], dtype)

    def sources(x):  # (n_blades, n_tau, n_span, 3) -> (n_sources, n_tau, 3)
        return jnp.moveaxis(x, 2, 1).reshape(-1, source_time.size, 3)

    return CompactDipoles(
        source_time=source_time,
        position=sources(position),
        velocity=sources(velocity),
        acceleration=sources(acceleration),
        force=-per_source(airloads.lift_lb[index])[..., None] * up,
        force_rate=-per_source(airloads.lift_rate_lb_s[index])[..., None] * up,
    )


def _audible_margin_steps(model: BVISourceModel) -> int:
    """The static margin A, source steps, `audible_dipoles` keeps each side of the heard revolution."""
    n_psi = model.azimuth_steps
    first = (n_psi * (model.source_revolutions - 1)) // 2  # samples before tau = 0
    return min(first - 1, math.ceil(AUDIBLE_MARGIN_REVOLUTIONS * n_psi))


def audible_margin_exceeded(state: OperatingState, model: BVISourceModel = BVISourceModel()) -> Array:
    """Whether sound from the rotor (radius R) can reach the heard window from beyond `audible_dipoles`' margin.

    True where R / ((c - V) dtau) > A, the margin in source steps (module docstring); also
    for V >= c.
    """
    step_s = state.period_s / model.azimuth_steps
    margin_s = _audible_margin_steps(model) * step_s
    return margin_s * (state.sound_speed_ft_s - state.airspeed_ft_s) < state.radius_ft


def refuse_inaudible(value, state: OperatingState, model: BVISourceModel = BVISourceModel()):
    """`value`, refused (`refuse_if`) where `audible_margin_exceeded(state, model)`."""
    one_way = state.hover_tip_mach / (2.0 * math.pi * (1.0 - state.airspeed_ft_s / state.sound_speed_ft_s))
    return refuse_if(
        value,
        audible_margin_exceeded(state, model),
        f"sound from the rotor reaches the heard revolution from more than {AUDIBLE_MARGIN_REVOLUTIONS} "
        f"revolution before or after it (R / (c - V) = M_H / (2 pi (1 - V / c)) = {_value(one_way)} revolution "
        f"at mu = {_value(state.mu)}, alpha_TPP = {_value(jnp.rad2deg(state.alpha_tpp))} deg, "
        f"M_H = {_value(state.hover_tip_mach)}): beyond the source span the acoustics compute "
        "(qsam_jax.source._acoustics; a subsonic advancing tip stays within it up to |alpha_TPP| of about 65 deg)",
    )


def audible_dipoles(
    state: OperatingState, dipoles: CompactDipoles, model: BVISourceModel = BVISourceModel()
) -> CompactDipoles:
    """The samples of `rotor_dipoles`' dipoles whose sound can reach an observer's heard revolution.

    Source steps -(A + 1) to n_psi + A + 1 about tau = 0, A = `_audible_margin_steps` (a static
    quarter revolution): every sample emitted within R / (c - V) of the heard revolution
    [0, T] (the only ones received in a window, module docstring) and one more each side, so
    that each interval holding an observer's sample has the same neighbours, and hence the
    same spline, as in the whole span. The window's samples are then those of the whole span
    to rounding. Refuses a state with `audible_margin_exceeded` (`refuse_inaudible`: a
    `ValueError` when concrete, a run-time error inside `jit`). M_r >= 1 (`loading_noise`) is
    then checked on the kept samples only: those outside are never heard.
    """
    n_psi = model.azimuth_steps
    first = (n_psi * (model.source_revolutions - 1)) // 2
    margin = _audible_margin_steps(model)
    keep = slice(first - margin - 1, first + n_psi + margin + 2)
    source_time = refuse_inaudible(dipoles.source_time[keep], state, model)
    return CompactDipoles(
        source_time=source_time,
        position=dipoles.position[:, keep],
        velocity=dipoles.velocity[:, keep],
        acceleration=dipoles.acceleration[:, keep],
        force=dipoles.force[:, keep],
        force_rate=dipoles.force_rate[:, keep],
    )


def _value(x) -> str:
    """`x` for an error message: its value when known, else a placeholder (inside `jit`)."""
    return f"{float(x):.4g}" if is_concrete(x) else "(traced)"


def observer_windows(
    state: OperatingState, observers: Float[Array, "n_obs 3"]
) -> tuple[Float[Array, " n_obs"], Float[Array, " n_obs"]]:
    """(start, duration), s, of the revolution each observer hears (section 2.2.1).

    It starts when the hub's signal emitted at tau = 0 arrives, t = |x - h(0)| / c, and ends
    when that emitted at tau = T does, T + |x - h(T)| / c.
    """
    ends = hub_position(state, jnp.stack([jnp.zeros_like(state.period_s), state.period_s]))
    arrival = jnp.linalg.norm(observers[:, None, :] - ends, axis=-1) / state.sound_speed_ft_s
    start = arrival[:, 0]
    return start, state.period_s + arrival[:, 1] - start


def acoustic_pressure(
    dipoles: CompactDipoles,
    observers: Float[Array, "n_obs 3"],
    window_start_s: Float[Array, " n_obs"],
    window_duration_s: Float[Array, " n_obs"],
    n_samples: int,
    sound_speed_ft_s: Float[ArrayLike, ""] = units.SPEED_OF_SOUND_FT_S,
) -> Float[Array, "n_obs n_samples"]:
    """Loading-noise pressure, Pa, at each observer on `n_samples` uniform times over its window.

    The dipoles' source times must be uniform (as `rotor_dipoles` makes them). Each observer's
    window has its own start and length; times are taken relative to each observer's distance
    from the frame origin, so that float32 keeps the reception times to ~1e-5 of a sample
    (`_loading_noise.windowed_loading_noise`, with its M_r >= 1 refusal).
    """
    n_tau = dipoles.source_time.size
    reference = jnp.zeros_like(observers)  # the sphere's centre
    relative_start = window_start_s - jnp.linalg.norm(observers, axis=-1) / sound_speed_ft_s
    source_step = (dipoles.source_time[-1] - dipoles.source_time[0]) / (n_tau - 1)
    return windowed_loading_noise(
        relative_start,
        window_duration_s / n_samples,
        n_samples,
        observers,
        reference,
        dipoles.source_time[0],
        source_step,
        dipoles.position,
        dipoles.velocity,
        dipoles.acceleration,
        dipoles.force,
        dipoles.force_rate,
        sound_speed_ft_s,
    )


def band_mean_square(
    pressure: Float[Array, "*batch n_t"],
    duration_s: Float[ArrayLike, "*batch"],
    lower_edge_hz: Float[ArrayLike, " n_band"],
    upper_edge_hz: Float[ArrayLike, " n_band"],
) -> Float[Array, "*batch n_band"]:
    """Mean-square pressure in each band: the FFT bin energies with f in [lower, upper) summed.

    `pressure` holds one period of duration `duration_s`, sampled at n_t uniform times (the
    last sample one step before the period's end), so bin m is at f_m = m / duration and, by
    Parseval, the one-sided bin energies |P_0|^2 / n^2, 2 |P_m|^2 / n^2 (0 < m < n/2) and
    |P_{n/2}|^2 / n^2 (n even) sum to the time-domain mean square. Summing bins, not
    differencing a cumulative sum, keeps weak bands exact next to strong ones in float32.
    """
    pressure = jnp.asarray(pressure)
    n = pressure.shape[-1]
    spectrum = jnp.fft.rfft(pressure, axis=-1)
    m = jnp.arange(spectrum.shape[-1])
    one_sided = jnp.where((m == 0) | (2 * m == n), 1.0, 2.0).astype(pressure.dtype)
    energy = one_sided * (spectrum.real**2 + spectrum.imag**2) / n**2
    frequency = m.astype(pressure.dtype) / jnp.asarray(duration_s)[..., None]
    lower, upper = jnp.asarray(lower_edge_hz), jnp.asarray(upper_edge_hz)
    n_band = lower.shape[0]
    # Against a few dozen band edges, comparing with all of them is ~50x faster than the default
    # binary search (a loop of gathers) over the n_obs x n_bin frequencies, and gives the same indices.
    band = jnp.searchsorted(lower, frequency, side="right", method="compare_all") - 1
    inside = (band >= 0) & (frequency < upper[jnp.clip(band, 0, n_band - 1)])
    band = jnp.where(inside, band, n_band)  # out-of-band bins go to an extra, dropped, segment

    def sum_bins(e, b):
        return jax.ops.segment_sum(e, b, num_segments=n_band + 1)[:n_band]

    flat = jax.vmap(sum_bins)(energy.reshape(-1, m.size), band.reshape(-1, m.size))
    return flat.reshape(*energy.shape[:-1], n_band)


def sound_pressure_level_db(
    mean_square_pa2: Float[ArrayLike, "*batch"], floor_db: float = -100.0
) -> Float[Array, "*batch"]:
    """SPL = 10 log10(p^2 / p_ref^2), p_ref = 20 uPa, and no lower than `floor_db`.

    The floor keeps silence finite: a dipole normal to the rotor plane radiates exactly nothing
    into that plane when the rotor stays in it (alpha_TPP = 0), which would be -inf dB.
    """
    relative = jnp.asarray(mean_square_pa2) / units.REFERENCE_PRESSURE_PA**2
    return units.energy_to_db(jnp.maximum(relative, units.db_to_energy(floor_db)))
