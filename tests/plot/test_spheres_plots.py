"""Sphere, P_av and intersection-loci figures (Fig. 2.1, 2.7-2.9, 5.4-5.6): they build, are labelled,
and draw the library's numbers.

Cheap: synthetic `from_arrays` databases (a Gaussian hotspot of known place and level) and the
closed-form relations behind the axes; no sphere is computed.
"""

import numpy as np
import pytest
from matplotlib.contour import ContourSet

import qsam_jax as qs
from qsam_jax import units
from qsam_jax.source import RadiationSphere, blade_vortex_intersections

AH1 = qs.aircraft.load("AH-1")
PSI = np.deg2rad(np.arange(0.0, 360.0, 15.0))
THETA = np.deg2rad(np.arange(-90.0, 31.0, 15.0))
BANDS = np.array([500.0, 1000.0])
MU = np.array([0.12, 0.165, 0.21])
ALPHA = np.deg2rad([-1.0, 1.0, 3.0, 5.0, 7.0])


def hotspot(psi0_deg=135.0, theta0_deg=-45.0, top_db=110.0):
    """Two equal bands peaking at (psi0, theta0): overall level top_db there, 3 dB per 10 deg off."""
    dpsi = (np.rad2deg(PSI)[:, None] - psi0_deg + 180.0) % 360.0 - 180.0
    dtheta = np.rad2deg(THETA)[None, :] - theta0_deg
    overall = top_db - 3.0 * np.hypot(dpsi, dtheta) / 10.0
    return np.repeat((overall - 10 * np.log10(2.0))[..., None], BANDS.size, axis=-1)


def database():
    """Spheres whose P_av peaks at alpha_TPP = +3 deg at every mu, louder at higher mu."""
    peak = np.exp(-(((np.rad2deg(ALPHA) - 3.0) / 2.0) ** 2))
    level = 90.0 + 10.0 * MU[:, None] / 0.21 + 15.0 * peak[None, :]
    spl = level[:, :, None, None, None] - 110.0 + hotspot()[None, None]
    return qs.spheres.SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, spl_db=spl, radius_ft=550.0, aircraft=AH1
    )


def filled_contours(ax):
    return [c for c in ax.collections if isinstance(c, ContourSet) and c.filled]


# --- the projection -----------------------------------------------------------------------------


@pytest.mark.parametrize("projection", ["hammer", "sinusoidal"])
def test_projection_preserves_area(projection):
    # Equal-area: |d(x, y) / d(psi, theta)| = c cos(theta) everywhere, with c = 1 for both maps
    # (Hammer's Jacobian is exactly cos(theta)); central differences in float64.
    rng = np.random.default_rng(0)
    psi, theta = rng.uniform(0.2, 2 * np.pi - 0.2, 200), rng.uniform(-1.5, 0.5, 200)
    h = 1e-6

    def project(p, t):
        return np.array(qs.plot.equal_area_projection(p, t, projection))

    d_psi = (project(psi + h, theta) - project(psi - h, theta)) / (2 * h)
    d_theta = (project(psi, theta + h) - project(psi, theta - h)) / (2 * h)
    jacobian = np.abs(d_psi[0] * d_theta[1] - d_theta[0] * d_psi[1])
    np.testing.assert_allclose(jacobian, np.cos(theta), rtol=1e-6)


def test_projection_is_centred_ahead_with_the_advancing_side_right():
    x, y = qs.plot.equal_area_projection(np.deg2rad([180.0, 90.0, 270.0]), 0.0)
    np.testing.assert_allclose([x[0], y[0]], 0.0, atol=1e-15)  # psi = 180 deg, directly ahead
    assert x[1] > 0 > x[2]  # advancing side (psi = 90) right, retreating left
    right, _ = qs.plot.equal_area_projection(0.0, 0.0)
    left, _ = qs.plot.equal_area_projection(2 * np.pi, 0.0)
    np.testing.assert_allclose([right, left], [2 * np.sqrt(2), -2 * np.sqrt(2)])  # aft on both edges


# --- sphere maps --------------------------------------------------------------------------------


def test_sphere_map_draws_the_overall_level_with_its_maximum_marked():
    spl = hotspot(135.0, -45.0, 110.0)
    sphere = RadiationSphere(
        spl_db=spl, psi=PSI, theta=THETA, band_hz=BANDS, radius_ft=np.asarray(66.0),
        average_power_db=qs.spheres.average_power_db(spl, PSI, THETA), mu=np.asarray(0.172),
        alpha_tpp=np.asarray(np.deg2rad(2.5)),
    )
    fig = qs.plot.sphere_map(sphere)
    ax = fig.axes[0]
    (filled,) = filled_contours(ax)
    assert filled.levels.max() == pytest.approx(110.0)  # the bands summed in energy: the overall level
    assert filled.levels.min() == pytest.approx(110.0 - 30.0)  # the default 30 dB range
    full = qs.plot.sphere_map(sphere, range_db=None)
    lowest = float(np.min(10 * np.log10(np.sum(10 ** (spl / 10), axis=-1))))
    assert filled_contours(full.axes[0])[0].levels.min() <= lowest
    star = [line for line in ax.get_lines() if line.get_marker() == "*"][0]
    expected = qs.plot.equal_area_projection(np.deg2rad(135.0), np.deg2rad(-45.0))
    np.testing.assert_allclose([star.get_xdata()[0], star.get_ydata()[0]], expected)
    assert "azimuth" in ax.get_xlabel() and "elevation" in ax.get_ylabel()
    assert "0.172" in ax.get_title() and "+2.50" in ax.get_title()
    assert "OASPL" in fig.axes[-1].get_ylabel()  # the colour bar


def test_sphere_maps_share_one_scale_and_take_a_band():
    db = database()
    states = [(0.165, np.deg2rad(-1.0)), (0.165, np.deg2rad(3.0))]
    fig = qs.plot.sphere_maps(db, states, band_hz=1000.0, titles=["level flight", "peak"])
    first, second = (filled_contours(ax)[0] for ax in fig.axes[:2])
    np.testing.assert_array_equal(first.levels, second.levels)
    assert first.levels.max() == pytest.approx(float(np.max(db.select(0.165, np.deg2rad(3.0))[..., 1])))
    assert [ax.get_title() for ax in fig.axes[:2]] == ["level flight", "peak"]
    assert "1000 Hz band" in fig.axes[-1].get_ylabel()


def test_sphere_maps_refuse_what_they_cannot_draw():
    with pytest.raises(ValueError, match="projection"):
        qs.plot.sphere_maps(database(), [(0.165, 0.0)], projection="mercator")
    with pytest.raises(ValueError, match="needs states"):
        qs.plot.sphere_maps(database())
    with pytest.raises(ValueError, match="mu and alpha_tpp"):
        qs.plot.sphere_map(database())


# --- P_av maps ----------------------------------------------------------------------------------


def test_average_power_map_over_alpha_draws_the_database_values_and_the_ridge():
    db = database()
    fig = qs.plot.average_power_map(db)
    ax = fig.axes[0]
    p_av = np.asarray(db.average_power_db())
    (filled,) = filled_contours(ax)
    assert filled.levels.min() <= p_av.min() and filled.levels.max() >= p_av.max()
    assert filled.levels.max() - p_av.max() < 1.0
    ridge = [line for line in ax.get_lines() if line.get_marker() == "o"][0]
    np.testing.assert_allclose(ridge.get_ydata(), 3.0)  # the synthetic peak, at every mu
    np.testing.assert_allclose(ridge.get_xdata(), MU)
    assert "advance ratio" in ax.get_xlabel() and "alpha" in ax.get_ylabel()


def test_rate_of_sink_and_flight_path_angle_follow_the_steady_quasi_static_relation():
    # Eq 5.1 with dV/dt = 0 and T = W: gamma = -alpha_TPP - D/W, D/W = rho V^2 f / (2 W),
    # V = mu Omega R; R/S = -V sin(gamma) * 60 ft/min.
    db = database()
    gamma = qs.plot.average_power_ordinate(db, "gamma")
    rate = qs.plot.average_power_ordinate(db, "rate_of_sink")
    mu, alpha = np.meshgrid(MU, ALPHA, indexing="ij")
    speed = mu * float(AH1.tip_speed_ft_s)
    drag = units.AIR_DENSITY_SLUG_FT3 * speed**2 * 14.0 / (2 * 10600.0)
    np.testing.assert_allclose(gamma, np.rad2deg(-alpha - drag), rtol=1e-9)
    np.testing.assert_allclose(rate, -60.0 * speed * np.sin(-alpha - drag), rtol=1e-9)
    # AH-1 level flight at 73 kt (mu = 0.165) is alpha_TPP = -1.37 deg (section 5.1.2):
    np.testing.assert_allclose(qs.performance.flight_path_angle(np.deg2rad(-1.37), 0.165, float(db.drag_coefficient)), 0.0,
                               atol=np.deg2rad(0.01))
    # The exact balances differ from the small-angle form only at second order.
    exact = qs.performance.flight_path_angle(alpha, mu, float(db.drag_coefficient), "exact")
    np.testing.assert_allclose(exact, np.deg2rad(gamma), atol=np.deg2rad(0.05))
    fig = qs.plot.average_power_map(db, "rate_of_sink")
    assert "R/S" in fig.axes[0].get_ylabel()
    assert "gamma" in qs.plot.average_power_map(db, "gamma").axes[0].get_ylabel()


def test_zero_effective_inflow_line_solves_eq_2_11():
    db = database()
    alpha = np.asarray(qs.performance.zero_effective_inflow_alpha(MU, float(AH1.thrust_coefficient()), 0.6))
    state = qs.source.operating_state(AH1, MU, alpha)
    residual = -0.6 * state.induced_velocity_ft_s + state.airspeed_ft_s * np.sin(alpha)  # lambda' (eq 2.11)
    np.testing.assert_allclose(residual, 0.0, atol=1e-9)
    # It is the chi'' = 0 line of the effective-inflow-angle ordinate.
    fig = qs.plot.average_power_map(db, "effective_inflow_angle", k=0.6)
    line = [ln for ln in fig.axes[0].get_lines() if "lambda" in ln.get_label()][0]
    np.testing.assert_allclose(line.get_ydata(), 0.0, atol=1e-6)
    chi_eff = qs.plot.average_power_ordinate(db, "effective_inflow_angle", k=0.6)
    assert np.all(np.diff(chi_eff, axis=1) > 0)  # chi'' rises with alpha_TPP


def test_ordinates_need_what_the_database_lacks():
    bare = qs.spheres.SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS,
        spl_db=np.zeros((MU.size, ALPHA.size, PSI.size, THETA.size, BANDS.size)), radius_ft=550.0,
    )
    with pytest.raises(ValueError, match="drag_coefficient"):
        qs.plot.average_power_map(bare, "gamma")
    with pytest.raises(ValueError, match="thrust_coefficient"):
        qs.plot.average_power_map(bare, "inflow_angle")
    with pytest.raises(ValueError, match="ordinate"):
        qs.plot.average_power_map(database(), "airspeed")


def test_average_power_map_of_a_database_with_a_thrust_axis_asks_for_a_slice():
    one = database()
    spl = np.stack([one.spl_db, one.spl_db + 1.0], axis=2)  # (mu, alpha, C_T, psi, theta, band)
    with_axis = qs.spheres.SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, spl_db=spl, radius_ft=550.0, aircraft=AH1,
        thrust_coefficient=[0.005, 0.006],
    )
    with pytest.raises(ValueError, match=r"db.at\(thrust_coefficient=...\)"):
        qs.plot.average_power_map(with_axis)
    qs.plot.average_power_map(with_axis.at(thrust_coefficient=0.0055))


# --- intersection loci --------------------------------------------------------------------------


def test_intersection_loci_draw_eq_2_4_seen_from_above_nose_up():
    fig = qs.plot.intersection_loci((0.1, 0.2), azimuth_step_deg=10.0)
    assert len([ax for ax in fig.axes if ax.get_title()]) == 2
    ax = fig.axes[0]
    points = [line for line in ax.get_lines() if line.get_marker() == "."][0]
    loci = blade_vortex_intersections(0.1, 2, np.deg2rad(np.arange(0.0, 360.0, 10.0)))
    valid = np.asarray(loci.valid)
    np.testing.assert_allclose(points.get_xdata(), np.asarray(loci.y)[valid])
    np.testing.assert_allclose(points.get_ydata(), -np.asarray(loci.x)[valid])
    assert "advancing" in ax.get_xlabel() and "forward" in ax.get_ylabel()
    assert np.all(np.hypot(points.get_xdata(), points.get_ydata()) <= 1.0 + 1e-12)


def test_intersection_loci_colour_by_trace_mach_number():
    fig = qs.plot.intersection_loci((0.165,), hover_tip_mach=0.664, azimuth_step_deg=10.0)
    (scatter,) = fig.axes[0].collections
    values = np.asarray(scatter.get_array())
    assert values.min() >= 0 and values.max() == pytest.approx(3.0)  # clipped: parallel BVIs
    assert "trace Mach" in fig.axes[-1].get_ylabel()
