"""Cell areas on the partial sphere and the average radiated level P_av (eq 2.21, 5.2), from closed forms."""

import math

import hypothesis
import hypothesis.strategies as st
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.source import average_power_db, cell_area_weights

PSI = np.deg2rad(np.arange(0.0, 360.0, 30.0))  # 12 azimuths
THETA = np.deg2rad(np.arange(-90.0, 31.0, 5.0))  # the seed's 5 deg sphere, -90 to +30 deg


def test_weights_are_the_exact_zone_areas_of_a_three_point_sphere():
    # theta = -90, -30, +30 deg: cells end at the mid-points -60 and 0 deg, and at the end values.
    theta = np.deg2rad([-90.0, -30.0, 30.0])
    weights = np.asarray(cell_area_weights(PSI, theta))
    # A_s = 2 pi R^2 (sin 30 - sin(-90)) = 3 pi R^2; a zone's area is 2 pi R^2 (sin hi - sin lo).
    zone = np.array([math.sin(math.radians(-60)) + 1.0, -math.sin(math.radians(-60)), 0.5]) * 2 * math.pi
    np.testing.assert_allclose(weights, np.broadcast_to(zone / (3 * math.pi) / PSI.size, (PSI.size, 3)), rtol=1e-14)


def test_weights_of_the_5_degree_sphere_sum_to_one_with_area_3_pi_r2():
    radius_ft = 550.0
    weights = np.asarray(cell_area_weights(PSI, THETA))
    assert weights.shape == (PSI.size, THETA.size) and np.all(weights > 0)
    np.testing.assert_allclose(weights.sum(), 1.0, rtol=1e-14)
    edges = np.concatenate([THETA[:1], (THETA[1:] + THETA[:-1]) / 2, THETA[-1:]])
    cell_area = radius_ft**2 * (2 * np.pi / PSI.size) * np.diff(np.sin(edges))
    np.testing.assert_allclose(PSI.size * cell_area.sum(), 3 * np.pi * radius_ft**2, rtol=1e-14)
    np.testing.assert_allclose(weights[0], cell_area / (3 * np.pi * radius_ft**2), rtol=1e-13)


@hypothesis.settings(deadline=None, max_examples=20)
@hypothesis.given(  # few distinct sizes: each compiles once
    st.lists(st.floats(-90.0, 30.0), min_size=2, max_size=5, unique=True), st.sampled_from([1, 8, 72])
)
def test_weights_sum_to_one_for_any_grid(theta_deg, n_psi):
    theta_deg = np.sort(theta_deg)
    hypothesis.assume(np.all(np.diff(theta_deg) > 1e-3))
    weights = cell_area_weights(np.arange(n_psi) * (2 * np.pi / n_psi), np.deg2rad(theta_deg))
    assert np.all(np.asarray(weights) >= 0)
    np.testing.assert_allclose(float(jnp.sum(weights)), 1.0, rtol=1e-12)


def test_a_uniform_sphere_averages_to_its_level_and_bands_add_in_energy():
    level = 87.5
    one_band = np.full((PSI.size, THETA.size, 1), level)
    np.testing.assert_allclose(average_power_db(one_band, PSI, THETA), level, rtol=1e-14)
    four_bands = np.full((PSI.size, THETA.size, 4), level)
    np.testing.assert_allclose(average_power_db(four_bands, PSI, THETA), level + 10 * np.log10(4), rtol=1e-14)


def test_a_sphere_loud_in_one_cell_averages_to_its_area_fraction():
    level, cell = 100.0, (3, 7)
    spl = np.full((PSI.size, THETA.size, 1), -400.0)  # 10^-40: nothing, next to 10^10
    spl[cell] = level
    weight = float(cell_area_weights(PSI, THETA)[cell])
    np.testing.assert_allclose(average_power_db(spl, PSI, THETA), level + 10 * np.log10(weight), rtol=1e-12)


def test_average_power_is_batched_over_leading_dimensions():
    rng = np.random.default_rng(3)
    spl = 70.0 + 10.0 * rng.random((2, 3, PSI.size, THETA.size, 5))
    batched = np.asarray(average_power_db(spl, PSI, THETA))
    assert batched.shape == (2, 3)
    np.testing.assert_allclose(batched[1, 2], average_power_db(spl[1, 2], PSI, THETA), rtol=1e-14)


@pytest.mark.parametrize(
    "psi, theta, match",
    [
        (PSI, np.deg2rad([-90.0, 45.0]), "theta"),  # above +30 deg
        (PSI, np.deg2rad([10.0]), "theta"),  # no extent
        (PSI, THETA[::-1], "theta"),  # descending
        (np.deg2rad([0.0, 10.0, 30.0]), THETA, "psi"),  # not uniform
        (PSI + 2 * np.pi, THETA, "psi"),  # outside [0, 2 pi)
    ],
)
def test_bad_sphere_coordinates_are_refused_by_name(psi, theta, match):
    with pytest.raises(ValueError, match=match):
        cell_area_weights(psi, theta)


def test_levels_that_do_not_fit_the_coordinates_are_refused():
    with pytest.raises(ValueError, match="spl_db"):
        average_power_db(np.zeros((PSI.size, THETA.size + 1, 2)), PSI, THETA)


def test_every_sphere_grid_passes_the_grid_check_unchanged():
    for resolution_deg in (5.0, 10.0, 15.0):
        psi, theta = qs.source.sphere_grid(resolution_deg)
        checked = qs.source.check_sphere_grid(psi, theta)
        np.testing.assert_array_equal(checked[0], psi)
        np.testing.assert_array_equal(checked[1], theta)
    with pytest.raises(ValueError, match="psi must be uniform"):
        qs.source.check_sphere_grid(np.deg2rad([0.0, 10.0, 30.0]), THETA)
