"""Observer planes and lists (Fig 5.8, section 5.1.4, 5.2.1)."""

import jax.numpy as jnp
import numpy as np
import pytest

from qsam_jax import ground


def test_default_plane_is_the_seeds_fig_5_8_grid():
    plane = ground.ObserverPlane()
    assert plane.shape == (146, 73)  # 8000 ft / 55 ft + 1 along x, 4000 ft / 55 ft + 1 across
    points = np.asarray(plane.points)
    assert points.shape == (146 * 73, 3)
    np.testing.assert_allclose(plane.x_ft[[0, -1]], [0.0, 7975.0])
    np.testing.assert_allclose(plane.y_ft[[0, -1]], [-1980.0, 1980.0])  # symmetric about the flight path
    assert np.all(points[:, 2] == 0.0)
    # the flight path and the seed's observers A, B, C are grid points
    for x, y, z in ground.SEED_OBSERVERS.values():
        assert np.any(np.all(np.isclose(points, [x, y, z], atol=1e-9), axis=1))
    # observer i_x * n_y + i_y is at (x_ft[i_x], y_ft[i_y])
    np.testing.assert_allclose(points[5 * 73 + 36], [5 * 55.0, 0.0, 0.0], atol=1e-9)


def test_area_weights_sum_to_the_plane_area():
    plane = ground.ObserverPlane()
    weights = np.asarray(plane.area_weights)
    assert weights.sum() == pytest.approx(8000.0 * 4000.0, rel=1e-12)
    assert plane.area_ft2 == 8000.0 * 4000.0
    grid = np.asarray(plane.grid(weights))
    assert grid[10, 10] == pytest.approx(55.0**2)  # interior cell
    assert grid[0, 10] == pytest.approx(27.5 * 55.0)  # x = 0 lies on the edge: half a cell
    assert grid[-1, 10] == pytest.approx((27.5 + 25.0) * 55.0)  # x = 7975: to the edge at 8000


def test_a_plane_whose_edges_are_grid_lines_gets_trapezoid_weights():
    plane = ground.ObserverPlane(-100.0, 100.0, 0.0, 300.0, 50.0, z_ft=10.0)
    assert plane.shape == (5, 7)
    w = np.asarray(plane.grid(plane.area_weights))
    assert w[2, 3] == 2500.0
    assert w[0, 3] == w[2, 0] == 1250.0  # half cells on the edges
    assert w[0, 0] == w[-1, -1] == 625.0  # quarter cells at the corners
    assert w.sum() == pytest.approx(200.0 * 300.0)
    assert np.all(np.asarray(plane.points)[:, 2] == 10.0)


def test_grid_reshapes_leading_observer_axis():
    plane = ground.ObserverPlane(0.0, 100.0, -50.0, 50.0, 50.0)
    values = jnp.arange(plane.shape[0] * plane.shape[1] * 4.0).reshape(-1, 4)
    assert plane.grid(values).shape == (*plane.shape, 4)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(x_min_ft=0.0, x_max_ft=0.0), "zero area"),
        (dict(y_min_ft=10.0, y_max_ft=-10.0), "zero area"),
        (dict(spacing_ft=0.0), "spacing_ft"),
        (dict(x_min_ft=10.0, x_max_ft=20.0), "no multiple of spacing_ft"),
        (dict(z_ft=float("nan")), "z_ft"),
    ],
)
def test_bad_planes_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ground.ObserverPlane(**kwargs)


def test_observer_lists_weigh_equally_and_keep_names():
    obs = ground.observers(ground.SEED_OBSERVERS)
    assert obs.names == ("A", "B", "C")
    assert obs.shape == (3,)
    np.testing.assert_array_equal(obs.points[:, 1], [-1100.0, 0.0, 1100.0])
    np.testing.assert_array_equal(obs.area_weights, [1.0, 1.0, 1.0])
    weighted = ground.observers([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], area_weights=[2.0, 3.0])
    np.testing.assert_array_equal(weighted.area_weights, [2.0, 3.0])


@pytest.mark.parametrize(
    "xyz, kwargs, message",
    [
        (np.zeros((3, 2)), {}, "expected \\(n_obs, 3\\)"),
        (np.zeros((0, 3)), {}, "expected \\(n_obs, 3\\)"),
        (np.zeros((2, 3)), dict(area_weights=[1.0]), "area_weights has shape"),
        (np.zeros((2, 3)), dict(area_weights=[1.0, -1.0]), "area_weights"),
        (np.zeros((2, 3)), dict(names=("A",)), "names has 1 entries"),
    ],
)
def test_bad_observer_lists_are_refused(xyz, kwargs, message):
    with pytest.raises(ValueError, match=message):
        ground.observers(xyz, **kwargs)


def test_a_plane_too_large_to_map_is_refused_at_once_naming_its_size_and_the_knob():
    # The probe: 0.5 ft spacing over the seed's plane is 16,001 x 8,001 = 128,024,001 observers.
    with pytest.raises(ValueError, match=r"128,024,001 observers \(16,001 x 8,001.*max_observers = 1,000,000.*min.*GB"):
        ground.ObserverPlane(spacing_ft=0.5)
    assert ground.ObserverPlane(spacing_ft=0.5, x_max_ft=100.0, y_min_ft=-10.0, y_max_ft=10.0).points.shape == (201 * 41, 3)
    assert ground.ObserverPlane(spacing_ft=4.0, max_observers=3_000_000).shape == (2001, 1001)


def test_a_spacing_wider_than_the_plane_leaves_one_observer_line_standing_for_the_whole_width():
    # Decided: accepted. The one line's cells run to both edges, so the weights still sum to the area
    # and SEL_av (eq 5.6) is that line's energy average.
    plane = ground.ObserverPlane(x_min_ft=0.0, x_max_ft=1000.0, y_min_ft=-100.0, y_max_ft=100.0, spacing_ft=500.0)
    assert plane.shape == (3, 1)
    np.testing.assert_allclose(plane.area_weights, [250.0 * 200.0, 500.0 * 200.0, 250.0 * 200.0])
