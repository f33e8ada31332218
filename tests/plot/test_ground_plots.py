"""The ground-noise figures draw the mapped numbers (Fig. 5.9, 5.16, 5.28): cheap from_arrays databases."""

import numpy as np
import pytest
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure

import qsam_jax as qs
from qsam_jax import ground

BANDS = np.array([500.0, 1000.0, 2000.0])
PSI = np.arange(24) * (2 * np.pi / 24)
THETA = np.deg2rad(np.linspace(-90.0, 30.0, 9))
# 275 ft = 5 x 55 ft: the seed's observers A, B, C (x = 2200, y = -1100, 0, 1100 ft) are grid points.
PLANE = ground.ObserverPlane(spacing_ft=275.0)


def database():
    """Spheres 10 dB louder on the advancing side (psi = 90 deg) than on the retreating side."""
    psi, theta = np.meshgrid(PSI, THETA, indexing="ij")
    one = 100.0 + 5.0 * np.sin(psi)
    spl = np.broadcast_to(one[None, None, :, :, None], (2, 2, PSI.size, THETA.size, BANDS.size))
    return qs.spheres.SphereDatabase.from_arrays(
        mu=np.array([0.0, 0.5]), alpha_tpp=np.array([-0.5, 0.5]), psi=PSI, theta=THETA, band_hz=BANDS,
        spl_db=spl, radius_ft=100.0,
    )


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def db():
    return database()


@pytest.fixture(scope="module")
def approaches(ah1):
    return {f"{g:g}°": qs.trajectory.approach(ah1, g, 73.0) for g in (-6.0, -8.0)}


@pytest.fixture(scope="module")
def maps(db, approaches):
    return {label: ground.map_noise(db, traj, PLANE, n_time=128) for label, traj in approaches.items()}


def _contour_sets(fig: Figure) -> list[ContourSet]:
    return [c for ax in fig.axes for c in ax.collections if isinstance(c, ContourSet) and c.filled]


def test_sel_map_levels_span_the_loudest_30_db_of_every_panel(maps, approaches):
    fig = qs.plot.sel_contour_map(maps, approaches)
    filled = _contour_sets(fig)
    assert len(filled) == 2
    loudest = max(float(np.max(m.sel_db)) for m in maps.values())
    for c in filled:  # one shared scale
        np.testing.assert_allclose(c.levels, filled[0].levels)
        assert c.levels[-1] >= loudest > c.levels[-1] - qs.plot._ground.SEL_STEP_DB
        assert c.levels[-1] - c.levels[0] == pytest.approx(qs.plot._ground.SEL_RANGE_DB)
    titles = [ax.get_title() for ax in fig.axes[:2]]
    for title, (label, noise) in zip(titles, maps.items()):
        assert title.startswith(label) and f"{float(noise.sel_av_db):.1f} dBA" in title


def test_sel_map_ground_track_spans_the_plane_and_marks_the_descent_start(maps, approaches):
    fig = qs.plot.sel_contour_map(maps["-8°"], approaches["-8°"])
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["ground track"].get_xdata(), [PLANE.x_min_ft, PLANE.x_max_ft])
    np.testing.assert_allclose(lines["ground track"].get_ydata(), [0.0, 0.0])
    # The -8 deg descent from 1000 ft aimed at x = -1000 ft begins at x = -1000 + 1000 / tan(8 deg).
    start = -1000.0 + 1000.0 / np.tan(np.deg2rad(8.0))
    np.testing.assert_allclose(lines["segment interfaces"].get_xdata(), [start], rtol=1e-6)
    assert ax.get_xlim() == (PLANE.x_min_ft, PLANE.x_max_ft) and ax.get_ylim() == (PLANE.y_min_ft, PLANE.y_max_ft)


def test_sel_map_refuses_observer_lists_and_mismatched_labels(db, maps, approaches):
    listed = ground.map_noise(db, approaches["-6°"], ground.observers(ground.SEED_OBSERVERS), n_time=None)
    with pytest.raises(TypeError, match="not an ObserverPlane"):
        qs.plot.sel_contour_map(listed)
    with pytest.raises(ValueError, match="traj has labels"):
        qs.plot.sel_contour_map(maps, {"-6°": approaches["-6°"]})
    with pytest.raises(ValueError, match="strictly ascending"):
        qs.plot.sel_contour_map(maps, levels_db=[90.0, 80.0])


def test_time_histories_are_the_mapped_levels_at_a_b_c(maps):
    fig = qs.plot.sla_time_histories(maps)
    noise = maps["-6°"]
    points = np.asarray(noise.observers.points)
    lines = fig.axes[0].get_lines()
    assert len(lines) == 3
    for line, (name, (x, y, _)) in zip(lines, ground.SEED_OBSERVERS.items()):
        index = qs.plot.nearest_observers(noise, {name: (x, y)})[name]
        np.testing.assert_allclose(points[index, :2], [x, y])  # on the grid
        np.testing.assert_allclose(line.get_xdata(), noise.time_s)
        np.testing.assert_allclose(line.get_ydata(), noise.level_db[index])
        assert line.get_label().startswith(name)
    # The spheres are louder on the advancing side (psi = 90 deg, +y: C) than the retreating (A).
    a, _, c = (np.nanmax(np.where(np.isfinite(l.get_ydata()), l.get_ydata(), np.nan)) for l in lines)
    assert c > a + 5.0


def test_time_histories_need_histories(db, approaches):
    noise = ground.map_noise(db, approaches["-6°"], PLANE, n_time=None)
    with pytest.raises(ValueError, match="n_time"):
        qs.plot.sla_time_histories(noise)
    with pytest.raises(ValueError, match=r"at\['B'\]"):
        qs.plot.sla_time_histories(ground.map_noise(db, approaches["-6°"], PLANE, n_time=16), {"B": (1.0,)})


def test_sel_av_contours_place_each_case_at_its_rate_of_sink_and_angle(db, ah1):
    mu = np.array([0.14, 0.18])
    sink = np.array([400.0, 800.0])
    study = ground.sel_av_map(db, ah1, mu[:, None], rate_of_sink_ft_min=sink[None, :],
                              obs=ground.ObserverPlane(spacing_ft=1000.0))
    fig = qs.plot.sel_av_contours(study)
    (a, b) = fig.axes[:2]
    dots_a = [l for l in a.get_lines() if l.get_marker() == "."][0]
    dots_b = [l for l in b.get_lines() if l.get_marker() == "."][0]
    np.testing.assert_allclose(dots_a.get_xdata(), np.repeat(mu, 2))
    np.testing.assert_allclose(dots_a.get_ydata(), np.tile(sink, 2))
    np.testing.assert_allclose(dots_b.get_ydata(), np.asarray(study.gamma_deg).ravel())
    with pytest.raises(ValueError, match="2-D grid"):
        qs.plot.sel_av_contours(ground.sel_av_map(db, ah1, mu, gamma_deg=-6.0,
                                                  obs=ground.ObserverPlane(spacing_ft=1000.0)))


def test_sel_av_against_wind_draws_each_curve():
    wind = np.array([-20.0, 0.0, 20.0])
    curves = {"-3°": np.array([80.0, 81.0, 79.0]), "-6°": np.array([78.0, 80.0, 82.0])}
    fig = qs.plot.sel_av_against_wind(wind, curves, title="strategy 1")
    lines = [l for l in fig.axes[0].get_lines() if l.get_label() in curves]
    for line in lines:
        np.testing.assert_allclose(line.get_xdata(), wind)
        np.testing.assert_allclose(line.get_ydata(), curves[line.get_label()])
    with pytest.raises(ValueError, match="shape"):
        qs.plot.sel_av_against_wind(wind, {"bad": np.zeros(2)})
