"""Convergence of the sphere's band levels with the azimuth step, the wake segment length and the span spacing.

The issue's criterion: halving the azimuth step, the wake segment length and the span spacing
changes band levels by less than 0.5 dB wherever the level is within 30 dB of the sphere's
maximum. Checked on the AH-1 at mu = 0.165, alpha_TPP = 3 deg (near its loudest state), on a
60 deg sphere grid (18 observers: the levels at each are what converges, the grid only samples
them); the wake and span with 0.5 deg azimuth steps and bands to 2.5 kHz, the azimuth step at
the model's defaults otherwise (bands to 10 kHz, 6144 samples a window).

Measured (this machine, float64), halving from the model's defaults (wake 2.5 deg, 64 strips):
wake 2.5 -> 1.25 deg, 0.20 dB; 64 -> 128 strips, 0.22 dB; P_av by < 0.005 dB; azimuth step
0.3 -> 0.15 deg, 0.41 dB (the 8 kHz band; 0.18 dB with bands to 2.5 kHz), then 0.15 -> 0.075 deg,
0.04 dB; P_av by 0.002 dB. (At the earlier 5 deg wake and 32 strips, 0.3 -> 0.15 deg moved bands
by 1.3 dB: the finer wake and strips smooth the loads the step samples.) The defaults were
set from these checks: from the earlier 5 deg and 32 strips the criterion was NOT met (wake 5 ->
2.5 deg changed bands within 30 dB of the maximum by 1.46 dB, 2.63 dB at 0.25 deg azimuth
steps; 32 -> 64 strips by 6.3 dB at 0.25 deg steps; P_av by only 0.008 and 0.015 dB): the kHz
bands of the oblique interactions, whose loads vary along the span on the scale of the vortex
core (0.05-0.13 chord), need the finer strips and wake segments.
"""

import functools

import numpy as np

import qsam_jax as qs
from qsam_jax.source import radiation_sphere

AH1 = qs.aircraft.load("AH-1")
CONVERGED = {
    "resolution_deg": 60.0,
    "azimuth_step_deg": 0.5,
    "samples_per_revolution": 2048,
    "band_max_hz": 2500.0,
}


@functools.cache
def sphere(**overrides):
    result = radiation_sphere(AH1, 0.165, np.deg2rad(3.0), model={**CONVERGED, **overrides})
    return np.asarray(result.spl_db), float(result.average_power_db)


def largest_change_near_the_maximum(a, b, within_db=30.0):
    near = np.maximum(a, b) > max(a.max(), b.max()) - within_db
    return float(np.max(np.abs(a - b)[near]))


def test_the_defaults_are_the_settings_checked_here():
    defaults = qs.source.BVISourceModel()
    assert (defaults.wake_step_deg, defaults.span_stations) == (2.5, 64)


def test_halving_the_default_azimuth_step_changes_bands_by_under_half_a_decibel():
    at_defaults = {"resolution_deg": 60.0}
    coarse, fine = (
        radiation_sphere(AH1, 0.165, np.deg2rad(3.0), model={**at_defaults, "azimuth_step_deg": step})
        for step in (0.3, 0.15)
    )
    assert qs.source.BVISourceModel().azimuth_step_deg == 0.3
    assert largest_change_near_the_maximum(np.asarray(coarse.spl_db), np.asarray(fine.spl_db)) < 0.5  # 0.41 dB
    assert abs(float(coarse.average_power_db) - float(fine.average_power_db)) < 0.01  # 0.002 dB


def test_halving_the_wake_segment_length_changes_bands_by_under_half_a_decibel():
    (spl, p_av), (finer, p_av_finer) = sphere(), sphere(wake_step_deg=1.25)
    assert largest_change_near_the_maximum(spl, finer) < 0.5  # measured 0.20 dB
    assert abs(p_av - p_av_finer) < 0.01  # measured 0.005 dB


def test_halving_the_span_spacing_changes_bands_by_under_half_a_decibel():
    (spl, p_av), (finer, p_av_finer) = sphere(), sphere(span_stations=128)
    assert largest_change_near_the_maximum(spl, finer) < 0.5  # measured 0.22 dB
    assert abs(p_av - p_av_finer) < 0.01  # measured 0.003 dB
