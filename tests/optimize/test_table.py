"""The ground-average table (eq D.2) by the project's own mapping: a uniform sphere's closed form, the element's state."""

import math

import numpy as np
import pytest

import qsam_jax as qs

opt = qs.optimize
PLANE = qs.ground.ObserverPlane(x_min_ft=-4000.0, x_max_ft=4000.0, y_min_ft=-2000.0, y_max_ft=2000.0, spacing_ft=400.0)


@pytest.fixture(scope="module")
def uniform_db(ac):
    """Every sphere radiates 100 dB at 1 kHz in every direction."""
    mu, alpha = np.linspace(0.08, 0.24, 3), np.deg2rad(np.linspace(-4.0, 12.0, 3))
    psi, theta = np.deg2rad(np.arange(0.0, 360.0, 30.0)), np.deg2rad(np.linspace(-90.0, 30.0, 5))
    return qs.spheres.SphereDatabase.from_arrays(mu=mu, alpha_tpp=alpha, psi=psi, theta=theta, band_hz=[1000.0],
                                                 spl_db=np.full((3, 3, psi.size, theta.size, 1), 100.0), radius_ft=20.0,
                                                 aircraft=ac)


def test_a_uniform_sphere_gives_the_spreading_and_reception_time_average_over_the_plane(ac, uniform_db):
    # SPL_av = 100 + 10 log10(sum_n (R_s / rho_n)^2 (Delta t_n / T) Delta A_n / A), with Delta t_n = T + (rho_end -
    # rho_start) / a0 the spread of the arrival times of the element's ends (eq D.2), here in NumPy.
    heights = [100.0, 1000.0]
    table = opt.ground_average_table(uniform_db, ac, heights, plane=PLANE, weighting="Z", absorption=False)
    points, weights = np.asarray(PLANE.points), np.asarray(PLANE.area_weights)
    period = float(ac.revolution_period_s)
    for k, z in enumerate(heights):
        for i, mu in enumerate(table.mu.values):
            for j, alpha in enumerate(table.alpha_tpp.values):
                v = mu * float(ac.tip_speed_ft_s)
                gamma = float(opt.steady_flight_path_angle(ac, mu, alpha))
                half = 0.5 * period * v * np.array([-math.cos(gamma), 0.0, math.sin(gamma)])
                ray = points - np.array([0.0, 0.0, z])
                rho = np.linalg.norm(ray, axis=1)
                spread = 1.0 + (np.linalg.norm(ray - half, axis=1) - np.linalg.norm(ray + half, axis=1)) / 1125.0 / period
                expected = 100.0 + 10.0 * math.log10(np.sum((20.0 / rho) ** 2 * spread * weights) / weights.sum())
                np.testing.assert_allclose(table.values[k, i, j], expected, atol=1e-9)
    assert table.dims == ("height_ft", "mu", "alpha_tpp") and table.attrs["aircraft_name"] == "AH-1"


def test_the_element_flies_the_steady_state_of_its_mu_and_alpha(ac):
    mu, alpha = 0.165, math.radians(4.0)
    traj = opt.element_trajectory(ac, 500.0, mu, alpha)
    state = qs.performance.quasi_static(ac, traj.airspeed_ft_s, traj.gamma)
    np.testing.assert_allclose([state.mu[0], state.alpha_tpp[0]], [mu, alpha], rtol=1e-12)
    np.testing.assert_allclose(traj.duration_s, ac.revolution_period_s, rtol=1e-15)
    assert traj.n_control_points == 1 and float(traj.z_ft[0]) == 500.0


def test_an_aircraft_other_than_the_databases_is_refused(uniform_db):
    with pytest.raises(ValueError, match="ac.name = 'UH-60'"):
        opt.ground_average_table(uniform_db, qs.aircraft.load("UH-60"), [500.0], plane=PLANE)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(heights_ft=[0.0, 100.0]), "heights_ft"),
        (dict(heights_ft=[200.0, 100.0]), "strictly increasing"),
        (dict(heights_ft=[100.0], mu=[0.05]), "mu"),
        (dict(heights_ft=[100.0], alpha_tpp=[0.5]), "alpha_tpp"),
        (dict(heights_ft=[100.0], batch_size=0), "batch_size"),
    ],
)
def test_bad_grids_are_refused_before_mapping(ac, uniform_db, kwargs, match):
    with pytest.raises(ValueError, match=match):
        opt.ground_average_table(uniform_db, ac, plane=PLANE, **kwargs)
