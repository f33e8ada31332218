"""Radiation spheres (section 2.2, 5.1.2): acoustics chain, geometry, symmetry, trends, precision.

The spheres here are coarse (30 deg grid, 1 deg azimuth steps, 16 span stations, bands to
2.5 kHz) so that the file runs in about a minute; benchmarks/bench_sphere.py computes the
default full-resolution sphere. Seed statements checked (section 5.1.2, AH-1 at mu = 0.165):
"the most intense BVI noise occurs when the rotor tip-path-plane angle is between +1.63 deg
to +5.63 deg"; the level-flight state (-1.37 deg) and steeper states radiate less.
"""

import dataclasses
import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.source import (
    BVISourceModel,
    acoustic_pressure,
    band_mean_square,
    hub_position,
    observer_windows,
    operating_state,
    radiation_sphere,
    rotor_dipoles,
    sound_pressure_level_db,
    sphere_grid,
    sphere_observers,
)
from qsam_jax.source._acoustics import CompactDipoles, audible_dipoles
from qsam_jax.source._airloads import BladeAirloads, span_stations

AH1 = qs.aircraft.load("AH-1")
MU = 0.165  # 73 kt, Fig. 5.5a
COARSE = BVISourceModel(
    resolution_deg=30.0, azimuth_step_deg=1.0, span_stations=16, samples_per_revolution=2048, band_max_hz=2500.0
)


@functools.cache
def coarse_sphere(alpha_deg: float, dtype=jnp.float64):
    ac = jax.tree.map(lambda x: jnp.asarray(x, dtype), AH1)
    return radiation_sphere(ac, jnp.asarray(MU, dtype), jnp.asarray(np.deg2rad(alpha_deg), dtype), model=COARSE)


def near_maximum(*levels, within_db=30.0):
    """Where any of `levels` is within `within_db` of their common maximum."""
    top = max(float(np.max(x)) for x in levels)
    return np.maximum.reduce([np.asarray(x) for x in levels]) > top - within_db


# --- geometry ------------------------------------------------------------------------------------


def test_sphere_grid_and_axes():
    psi, theta = sphere_grid(5.0)
    assert psi.shape == (72,) and theta.shape == (25,)
    np.testing.assert_allclose(np.diff(psi), np.deg2rad(5.0))
    np.testing.assert_allclose([psi[0], theta[0], theta[-1]], [0.0, -np.pi / 2, np.pi / 6], atol=1e-15)
    unit = np.asarray(sphere_observers(psi, theta, 1.0))
    np.testing.assert_allclose(np.linalg.norm(unit, axis=-1), 1.0)
    np.testing.assert_allclose(unit[0, 18], [1.0, 0.0, 0.0], atol=1e-15)  # psi = 0, theta = 0: aft
    np.testing.assert_allclose(unit[18, 18], [0.0, 1.0, 0.0], atol=1e-15)  # psi = 90 deg: advancing side
    np.testing.assert_allclose(unit[:, 0], np.broadcast_to([0.0, 0.0, -1.0], (72, 3)), atol=1e-15)  # below


def test_the_hub_flies_forward_and_the_sphere_is_centred_mid_revolution():
    alpha = np.deg2rad(4.0)
    state = operating_state(AH1, MU, alpha)
    velocity = np.asarray(state.hub_velocity_ft_s)
    # Forward (-x, psi = 180 deg) at elevation -alpha_TPP to the median plane (section 2.2.2).
    np.testing.assert_allclose(velocity / np.linalg.norm(velocity), [-np.cos(alpha), 0.0, -np.sin(alpha)], atol=1e-15)
    np.testing.assert_allclose(velocity[0], -MU * float(state.tip_speed_ft_s))  # mu = V cos(alpha) / (Omega R)
    period = float(state.period_s)
    np.testing.assert_allclose(hub_position(state, period / 2), 0.0, atol=1e-12)
    # One revolution covers 2 pi mu R along the flight path (in the plane).
    travel = np.diff(hub_position(state, jnp.array([0.0, period])), axis=0)[0]
    np.testing.assert_allclose(travel[0], -2 * np.pi * MU * 22.0)


def test_windows_are_one_revolution_doppler_shifted_by_the_hub_motion():
    state = operating_state(AH1, MU, np.deg2rad(3.0))
    direction = np.asarray(state.hub_velocity_ft_s) / float(state.airspeed_ft_s)
    observers = jnp.asarray(np.stack([550.0 * direction, -550.0 * direction, [0.0, 0.0, -550.0]]))
    start, duration = observer_windows(state, observers)
    period, mach = float(state.period_s), float(state.airspeed_ft_s / state.sound_speed_ft_s)
    # On the flight line the hub's distance changes by V T over the revolution: T (1 -+ M).
    np.testing.assert_allclose(duration[:2], [period * (1 - mach), period * (1 + mach)], rtol=1e-12)
    # Each window starts when the hub's signal from tau = 0 arrives.
    np.testing.assert_allclose(start[2], np.linalg.norm(observers[2] - hub_position(state, 0.0)) / 1125.0, rtol=1e-14)


# --- spectra -------------------------------------------------------------------------------------


def test_a_tone_at_a_band_centre_puts_all_its_energy_in_that_band():
    bands = qs.atmosphere.third_octave_bands(50, 10000)
    duration, n = 1.0, 32768  # bins every 1 Hz; the 1 kHz band's exact centre is a bin
    t = duration * np.arange(n) / n
    amplitude = 3.0
    tone = amplitude * np.sin(2 * np.pi * 1000.0 * t + 0.4)
    mean_square = band_mean_square(tone, duration, bands.lower_edge_hz, bands.upper_edge_hz)
    k = int(np.argmin(np.abs(np.asarray(bands.center_hz) - 1000.0)))
    np.testing.assert_allclose(mean_square[k], amplitude**2 / 2, rtol=1e-12)
    np.testing.assert_allclose(np.delete(np.asarray(mean_square), k), 0.0, atol=1e-20)
    np.testing.assert_allclose(sound_pressure_level_db(mean_square[k]), 10 * np.log10(4.5 / 4e-10), rtol=1e-14)


def test_band_energies_sum_to_the_mean_square_parseval():
    bands = qs.atmosphere.third_octave_bands(50, 10000)
    duration, n = 0.2, 8192  # bins every 5 Hz, Nyquist 20.5 kHz
    t = duration * np.arange(n) / n
    rng = np.random.default_rng(3)
    bins = rng.choice(np.arange(11, 2000), size=40, replace=False)  # 55 Hz to 10 kHz
    amplitude, phase = rng.normal(size=40), rng.uniform(0, 6, 40)
    signal = sum(a * np.cos(2 * np.pi * b / duration * t + p) for a, b, p in zip(amplitude, bins, phase))
    mean_square = band_mean_square(signal, duration, bands.lower_edge_hz, bands.upper_edge_hz)
    np.testing.assert_allclose(np.sum(mean_square), np.mean(signal**2), rtol=1e-12)


def test_average_power_of_a_uniform_sphere_is_its_level():
    psi, theta = sphere_grid(5.0)
    levels = np.array([80.0, 90.0, 85.0])
    uniform = jnp.broadcast_to(levels, (psi.size, theta.size, 3))
    expected = 10 * np.log10(np.sum(10 ** (levels / 10)))  # the bands summed in energy
    np.testing.assert_allclose(qs.spheres.average_power_db(uniform, psi, theta), expected, rtol=1e-13)


# --- the source model on the sphere --------------------------------------------------------------


def test_hover_with_an_axisymmetric_wake_radiates_the_same_at_every_azimuth():
    model = dataclasses.replace(COARSE, wake_inflow="uniform")
    sphere = radiation_sphere(AH1, 0.0, 0.0, model=model)
    spl = np.asarray(sphere.spl_db)
    keep = near_maximum(spl)
    spread = np.ptp(spl, axis=0)  # over psi, at each theta and band
    assert np.max(spread[keep.all(axis=0)]) < 0.01


@pytest.mark.xla_path
def test_ah1_average_power_peaks_at_moderate_tip_path_plane_angles():
    # Seed (section 5.1.2, Fig. 5.5a, mu = 0.165): most intense BVI for alpha_TPP between
    # +1.63 and +5.63 deg; level flight (-1.37 deg) radiates little, as do steeper states.
    # Found here (this coarse sphere): -1.37 deg 87.4, +2 deg 102.1, +3 deg 103.8,
    # +4 deg 106.5, +6.63 deg 92.9 dB; the full-resolution values are in benchmarks/bench_sphere.py.
    p_av = {a: float(coarse_sphere(a).average_power_db) for a in (-1.37, 2.0, 3.0, 4.0, 6.63)}
    peak = max(p_av[a] for a in (2.0, 3.0, 4.0))
    assert peak > p_av[-1.37] + 10.0
    assert peak > p_av[6.63] + 5.0
    assert p_av[2.0] < p_av[3.0] < p_av[4.0]


def test_float32_band_levels_match_float64_to_a_tenth_of_a_decibel():
    single, double = coarse_sphere(3.0, jnp.float32), coarse_sphere(3.0)
    assert single.spl_db.dtype == jnp.float32
    np.testing.assert_allclose(np.asarray(single.spl_db, np.float64), double.spl_db, atol=0.1)


def test_float32_keeps_the_kilohertz_bands_at_25_radii():
    # At 25 R the reception times are ~0.49 s against a 2.9e-5 s sampling step; in absolute
    # float32 they round to ~1e-3 of a step, which cost the old kernel the bands 40-80 dB below the
    # peak (up to 1.7 % of the peak pressure). Times relative to each observer keep ~1e-5 of a
    # step: here float32 and float64 agree to 0.0005 dB within 30 dB of the maximum and to 0.004
    # dB within 80 dB. The issue asks 0.1 dB within 30 dB; 0.05 dB within 60 dB is asked here.
    model = dataclasses.replace(COARSE, samples_per_revolution=6144, band_max_hz=10000.0)

    def sphere(dtype):
        ac = jax.tree.map(lambda x: jnp.asarray(x, dtype), AH1)
        alpha = jnp.asarray(np.deg2rad(3.0), dtype)
        return np.asarray(radiation_sphere(ac, jnp.asarray(MU, dtype), alpha, model=model).spl_db, np.float64)

    single, double = sphere(jnp.float32), sphere(jnp.float64)
    difference = np.abs(single - double)
    assert np.max(difference[near_maximum(single, double)]) < 0.1
    assert np.max(difference[near_maximum(single, double, within_db=60.0)]) < 0.05


def test_jit_gives_the_same_sphere():
    jitted = jax.jit(lambda mu, alpha: radiation_sphere(AH1, mu, alpha, model=COARSE).spl_db)
    np.testing.assert_allclose(jitted(MU, np.deg2rad(3.0)), coarse_sphere(3.0).spl_db, rtol=1e-10)


def test_a_transonic_advancing_tip_is_refused_before_the_heavy_work():
    # mu = 0.45 at M_H = 0.9: the advancing tip moves at Mach 1.3, and sources reach M_r >= 1.
    with pytest.raises(ValueError, match="advancing blade tip moves through the air at Mach 1.305"):
        radiation_sphere(AH1, 0.45, 0.0, model=COARSE, hover_tip_mach=0.9)


def test_the_audible_source_span_gives_the_levels_of_the_whole_two_revolutions():
    # Nothing emitted more than R / (c - V) (0.12 revolution here) before or after the heard
    # revolution reaches an observer's window (triangle inequality, _acoustics docstring), so the
    # acoustics keep a quarter revolution (90 steps of 1 deg) and one sample each side: 543 of
    # the 721 samples. Float64: the same pressure to rounding (measured 8e-14 of its peak), the
    # same levels within 80 dB of the top to 1e-10 dB.
    # Loads: a steady lift and a BVI-like pulse 3 deg wide at psi = 130 deg (no wake to compile).
    state = operating_state(AH1, MU, np.deg2rad(3.0))
    n_psi = COARSE.azimuth_steps
    azimuth = 2.0 * np.pi * np.arange(n_psi) / n_psi
    radius_ratio, _ = span_stations(COARSE.span_stations)
    phase = np.sin(azimuth - np.deg2rad(130.0))[:, None] / 0.05
    pulse = 40.0 * np.exp(-(phase**2)) * np.asarray(radius_ratio)
    lift = pulse + 10.0 * np.asarray(radius_ratio)
    rate = pulse * -2.0 * phase * np.cos(azimuth - np.deg2rad(130.0))[:, None] / 0.05 * float(state.rotor_speed_rad_s)
    loads = BladeAirloads(jnp.asarray(azimuth), radius_ratio, jnp.zeros_like(lift), jnp.asarray(lift), jnp.asarray(rate))
    whole = eqx.filter_jit(rotor_dipoles)(state, loads, COARSE)
    psi, theta = sphere_grid(COARSE.resolution_deg)
    observers = sphere_observers(psi, theta, COARSE.radius_r * state.radius_ft).reshape(-1, 3)
    start, duration = observer_windows(state, observers)
    bands = qs.atmosphere.third_octave_bands(COARSE.band_min_hz, COARSE.band_max_hz)

    @jax.jit
    def heard(dipoles):
        pressure = acoustic_pressure(
            dipoles, observers, start, duration, COARSE.samples_per_revolution, state.sound_speed_ft_s
        )
        mean_square = band_mean_square(pressure, duration, bands.lower_edge_hz, bands.upper_edge_hz)
        return pressure, sound_pressure_level_db(mean_square)

    audible = audible_dipoles(state, whole, COARSE)
    assert whole.source_time.size == 721 and audible.source_time.size == 543
    np.testing.assert_array_equal(audible.source_time, whole.source_time[89:632])
    (p_whole, spl_whole), (p_audible, spl_audible) = (tuple(map(np.asarray, heard(d))) for d in (whole, audible))
    assert np.max(np.abs(p_audible - p_whole)) < 1e-12 * np.max(np.abs(p_whole))
    # (weaker bands carry the float64 rounding of the peak pressure, amplified in dB)
    assert np.max(np.abs(spl_audible - spl_whole)[near_maximum(spl_whole, within_db=80.0)]) < 1e-9
    # The bound is nearly tight: R / (c - V) is 43 steps here, and as many samples starting 30 steps
    # before the heard revolution (60 later) change the pressure by 8e-4 of its peak.
    late = CompactDipoles(*(x[..., 149:692, :] if x.ndim == 3 else x[149:692] for x in jax.tree.leaves(whole)))
    assert np.max(np.abs(np.asarray(heard(late)[0]) - p_whole)) > 1e-4 * np.max(np.abs(p_whole))


def test_a_state_heard_from_beyond_the_source_span_is_refused():
    # alpha_TPP = 85 deg at M_H = 0.6, mu = 0.1: the advancing tip is subsonic (Mach 0.95) but the
    # hub flies at Mach 0.69, and sound crosses the rotor in 0.31 revolution (> 0.25 kept).
    with pytest.raises(ValueError, match="reaches the heard revolution from more than 0.25 revolution"):
        radiation_sphere(AH1, 0.1, np.deg2rad(85.0), model=COARSE, hover_tip_mach=0.6)


def test_too_few_samples_for_the_top_band_are_refused():
    with pytest.raises(ValueError, match="samples_per_revolution = 1024"):
        model = dataclasses.replace(COARSE, samples_per_revolution=1024, band_max_hz=10000.0)
        radiation_sphere(AH1, MU, 0.0, model=model)


def test_average_power_and_levels_have_the_finite_difference_gradients():
    # The whole chain (wake, airloads, Farassat 1A, resampling, FFT, bands, P_av) is differentiable
    # in (mu, alpha_TPP): reverse mode on a very coarse sphere against central differences, float64.
    model = BVISourceModel(
        resolution_deg=60.0, azimuth_step_deg=2.0, span_stations=8, samples_per_revolution=2048, band_max_hz=2000.0
    )

    @jax.jit
    def outputs(state):  # P_av, and the 1 kHz band on the advancing side 30 deg below the plane
        sphere = radiation_sphere(AH1, state[0], state[1], model=model)
        return jnp.stack([sphere.average_power_db, sphere.spl_db[2, 1, 13]])

    state = jnp.array([MU, np.deg2rad(3.0)])
    jacobian = jax.jacrev(outputs)(state)
    for i, step in enumerate((1e-5, 1e-5)):
        shift = jnp.zeros(2).at[i].set(step)
        difference = (outputs(state + shift) - outputs(state - shift)) / (2.0 * step)
        np.testing.assert_allclose(jacobian[:, i], difference, rtol=1e-4, atol=1e-6)
