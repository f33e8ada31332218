"""Waypoint trajectories (eq D.7, D.8): straight segments with z and V^2/2 linear in x."""

import math

import numpy as np
import pytest

import qsam_jax as qs

opt = qs.optimize


def test_a_segment_has_the_geometry_of_its_end_points():
    wp = opt.Waypoints([10000.0, 4000.0, 0.0], [1000.0, 1000.0 - 6000.0 * math.tan(math.radians(6.0)), 50.0],
                       [150.0, 120.0, 120.0])
    assert wp.n_segments == 2
    np.testing.assert_allclose(wp.gamma[0], -math.radians(6.0), rtol=1e-14)
    np.testing.assert_allclose(wp.path_length_ft[0], 6000.0 / math.cos(math.radians(6.0)), rtol=1e-14)


def test_v_squared_linear_in_x_is_a_constant_acceleration_along_the_path():
    # V^2 = V0^2 + 2 a s: from 150 to 120 ft/s over a 6000 ft horizontal leg at -6 deg.
    wp = opt.Waypoints([10000.0, 4000.0], [1000.0, 1000.0 - 6000.0 * math.tan(math.radians(6.0))], [150.0, 120.0])
    s = 6000.0 / math.cos(math.radians(6.0))
    a = (120.0**2 - 150.0**2) / (2.0 * s)
    np.testing.assert_allclose(wp.accel_ft_s2[0], a, rtol=1e-13)
    # Time at constant acceleration: (V1 - V0) / a.
    np.testing.assert_allclose(wp.duration_s[0], (120.0 - 150.0) / a, rtol=1e-13)
    np.testing.assert_allclose(wp.energy_gradient[0], math.sin(-math.radians(6.0)) + a / qs.units.GRAVITY_FT_S2,
                               rtol=1e-13)


def test_constant_speed_segment_lasts_its_length_over_the_speed():
    wp = opt.straight_waypoints((50000.0, 0.0), (1000.0, 50.0), (118.0, 118.0), 2)
    np.testing.assert_allclose(np.sum(wp.duration_s), math.hypot(50000.0, 950.0) / 118.0, rtol=1e-13)
    np.testing.assert_allclose(wp.accel_ft_s2, 0.0, atol=1e-15)


def test_inserting_a_waypoint_keeps_the_trajectory(ac, known_model):
    wp = opt.Waypoints([20000.0, 8000.0, 0.0], [1000.0, 1400.0, 50.0], [150.0, 120.0, 100.0])
    more = opt.insert_waypoint(wp, 1)
    assert more.n_segments == 3
    np.testing.assert_allclose(more.x_ft, [20000.0, 8000.0, 4000.0, 0.0])
    np.testing.assert_allclose(more.airspeed_ft_s[2] ** 2, 0.5 * (120.0**2 + 100.0**2), rtol=1e-14)
    np.testing.assert_allclose(more.gamma[1:], wp.gamma[1], rtol=1e-13)
    np.testing.assert_allclose(more.accel_ft_s2[1:], wp.accel_ft_s2[1], rtol=1e-12)
    f = opt.SemiEmpiricalObjective(known_model, ac, n_quadrature=64)
    np.testing.assert_allclose(f(more), f(wp), atol=1e-6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(x_ft=[0.0], z_ft=[50.0], airspeed_ft_s=[100.0]), "at least two points"),
        (dict(x_ft=[0.0, 1000.0], z_ft=[50.0, 100.0], airspeed_ft_s=[100.0, 100.0]), "strictly decreasing"),
        (dict(x_ft=[1000.0, 1000.0], z_ft=[50.0, 100.0], airspeed_ft_s=[100.0, 100.0]), "strictly decreasing"),
        (dict(x_ft=[1000.0, 0.0], z_ft=[50.0], airspeed_ft_s=[100.0, 100.0]), "z_ft has shape"),
        (dict(x_ft=[1000.0, 0.0], z_ft=[50.0, 60.0], airspeed_ft_s=[100.0, 0.0]), "airspeed_ft_s"),
        (dict(x_ft=[1000.0, 0.0], z_ft=[50.0, np.nan], airspeed_ft_s=[100.0, 90.0]), "NaN"),
        (dict(x_ft=[1000.0, 0.0], z_ft=[50.0, 60.0], airspeed_ft_s=[100.0, 90.0], flat_plate_area_ft2=[1.0, 2.0]),
         "one per segment"),
        (dict(x_ft=[1000.0, 0.0], z_ft=[50.0, 60.0], airspeed_ft_s=[100.0, 90.0], flat_plate_area_ft2=[-1.0]), ">= 0"),
    ],
)
def test_bad_waypoints_are_refused_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        opt.Waypoints(**kwargs)


def test_insert_waypoint_refuses_a_segment_that_is_not_there():
    wp = opt.straight_waypoints((1000.0, 0.0), (100.0, 50.0), (100.0, 100.0), 2)
    with pytest.raises(ValueError, match="segment = 2"):
        opt.insert_waypoint(wp, 2)
    with pytest.raises(ValueError, match="n_segments = 0"):
        opt.straight_waypoints((1000.0, 0.0), (100.0, 50.0), (100.0, 100.0), 0)
