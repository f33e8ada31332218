"""The full-chain objective: waypoints flown by the trajectory builder, mapped, averaged (eq 5.6)."""

import equinox as eqx
import jax
import jax.flatten_util
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
import qsam_jax.optimize as opt
from qsam_jax import ground, units
from tests.helpers import central_difference

# A smooth synthetic database (levels rise with mu and alpha_TPP, a BVI-like peak near 3 deg):
# the chain's facts do not depend on the source model, and it maps in milliseconds.
MU = np.linspace(0.05, 0.30, 6)
ALPHA = np.deg2rad(np.linspace(-6.0, 16.0, 12))
PSI = np.arange(36) * (2 * np.pi / 36)
THETA = np.deg2rad(np.linspace(-90.0, 30.0, 13))
BANDS = np.array([250.0, 1000.0, 4000.0])
PLANE = ground.ObserverPlane(0.0, 3000.0, -1000.0, 1000.0, 500.0)
KT = units.kt_to_ft_s


def synthetic_database(ac):
    mu, alpha, psi, theta, band = np.meshgrid(MU, ALPHA, PSI, THETA, np.arange(BANDS.size), indexing="ij")
    spl = (95.0 + 40.0 * mu + 20.0 * alpha + 4.0 * np.sin(psi + 0.5) - 6.0 * np.sin(theta) - 3.0 * band
           + 8.0 * np.exp(-(((alpha - 0.05) / 0.05) ** 2)))
    return qs.spheres.SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, spl_db=spl, radius_ft=30.0, aircraft=ac
    )


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def db(ah1):
    return synthetic_database(ah1)


def three_segments(**kwargs):
    """Descent, deceleration, final constant-speed leg; an X-force area on the first segment."""
    return opt.Waypoints(
        jnp.array([3000.0, 1500.0, 0.0, -500.0]), jnp.array([400.0, 250.0, 100.0, 50.0]),
        KT(jnp.array([80.0, 75.0, 60.0, 60.0])), **kwargs,
    )


@pytest.mark.parametrize("wind_kt", [0.0, 20.0, -20.0])
@pytest.mark.parametrize("strategy", ["airspeed", "groundspeed"])
def test_the_builder_flies_through_every_waypoint(ah1, wind_kt, strategy):
    """Segment interfaces land on the waypoints' x, z and held speed, in calm air and in a 20 kt
    headwind or tailwind (eq 5.9's V_g(V_a) enters the deceleration through its mean), and each
    segment lasts what `segment_durations` says."""
    wp = three_segments()
    traj = opt.full_chain_trajectory(ah1, wp, wind_kt=wind_kt, strategy=strategy)
    held = traj.interfaces.airspeed_ft_s if strategy == "airspeed" else traj.interfaces.groundspeed_ft_s
    np.testing.assert_allclose(traj.interfaces.x_ft, wp.x_ft, atol=1e-9)
    np.testing.assert_allclose(traj.interfaces.z_ft, wp.z_ft, atol=1e-9)
    np.testing.assert_allclose(held, wp.airspeed_ft_s, rtol=1e-12)
    per_segment = np.bincount(np.asarray(traj.segment_index), weights=np.asarray(traj.duration_s))
    np.testing.assert_allclose(per_segment, opt.segment_durations(wp, wind_kt=wind_kt, strategy=strategy), rtol=1e-10)


def test_calm_air_deceleration_is_appendix_d_kinetic_energy_gradient(ah1):
    """In calm air dV/dt = (V_i^2 - V_{i+1}^2) / (2 S_i) (eq D.8 with the path length S_i)."""
    wp = three_segments()
    segments = opt.waypoint_segments(wp)
    path = wp.horizontal_length_ft / jnp.cos(wp.gamma)
    expected = (wp.airspeed_ft_s[:-1] ** 2 - wp.airspeed_ft_s[1:] ** 2) / (2.0 * path)
    np.testing.assert_allclose([units.g_to_ft_s2(s.decel_g) for s in segments], expected, rtol=1e-12)
    np.testing.assert_allclose([s.gamma for s in segments], wp.gamma, rtol=1e-14)


def test_the_chapter5_approach_rebuilt_from_its_waypoints_is_the_same_trajectory(ah1):
    """`waypoints_of` the decelerating -6 deg approach (93 -> 53 kt, section 5.2.2) flown again gives
    its control points to rounding error."""
    approach = qs.trajectory.approach(ah1, gamma_deg=-6.0, airspeed_kt=93.0, decel_g=0.05, final_airspeed_kt=53.0)
    wp = opt.waypoints_of(approach)
    np.testing.assert_allclose(units.ft_s_to_kt(wp.airspeed_ft_s), [93.0, 93.0, 93.0, 53.0, 53.0], rtol=1e-12)
    again = opt.full_chain_trajectory(ah1, wp)
    assert again.element_counts == approach.element_counts
    for name in ("t_s", "x_ft", "z_ft", "airspeed_ft_s", "accel_ft_s2", "mu", "alpha_tpp", "duration_s"):
        np.testing.assert_allclose(getattr(again, name), getattr(approach, name), rtol=1e-9, atol=1e-9, err_msg=name)


@pytest.fixture(scope="module")
def chain(ah1):
    """(counts, flat design, rebuild, value_and_grad(flat, wind_kt, db)): one compilation of the
    objective and its gradient for every test below (element counts with the default margin)."""
    wp = three_segments()
    counts = opt.full_chain_element_counts(ah1, wp, wind_kt=20.0)
    leaves, rebuild = jax.flatten_util.ravel_pytree(wp)

    @eqx.filter_jit
    def value_and_grad(flat, wind_kt, database):
        def objective(flat):
            return opt.full_chain_objective(
                database, ah1, rebuild(flat), observers=PLANE, wind_kt=wind_kt, element_counts=counts
            )

        return jax.value_and_grad(objective)(flat)

    return counts, leaves, rebuild, value_and_grad


def test_objective_is_map_noise_of_the_flown_trajectory_and_padding_adds_nothing(ah1, db, chain):
    """SEL_av equals `map_noise` of the built trajectory; surplus elements of generous
    `element_counts` (zero duration, zero weight) change nothing; per-segment flat plate areas reach
    the performance model (a doubled area, section 5.2.3, changes alpha_TPP and SEL_av)."""
    counts, leaves, rebuild, value_and_grad = chain
    wp = three_segments()
    exact = opt.full_chain_trajectory(ah1, wp)
    assert all(n > m for n, m in zip(counts, exact.element_counts))
    direct = ground.map_noise(db, exact, PLANE, n_time=None).sel_av_db
    value = opt.full_chain_objective(db, ah1, wp, observers=PLANE)
    padded, _ = value_and_grad(leaves, jnp.asarray(0.0), db)
    np.testing.assert_allclose(value, direct, rtol=1e-12)
    np.testing.assert_allclose(padded, direct, rtol=1e-9)  # traced calm air: Newton-solved durations
    drag = three_segments(flat_plate_area_ft2=jnp.array([2.0, 1.0, 1.0]) * ah1.flat_plate_area_ft2)
    traj = opt.full_chain_trajectory(ah1, drag)
    first = np.asarray(traj.segment_index) == 0
    np.testing.assert_allclose(np.asarray(traj.flat_plate_area_ft2)[first], 2.0 * float(ah1.flat_plate_area_ft2))
    assert np.any(np.abs(np.asarray(traj.alpha_tpp - exact.alpha_tpp))[first] > 1e-3)


def test_gradient_matches_central_differences_in_a_headwind(db, chain):
    """d SEL_av / d (x, z, V of the waypoints) through trajectory construction (the Newton-solved
    durations of eq 5.9's wind kinematics included) and the mapping's adjoint, float64."""
    _, leaves, _, value_and_grad = chain
    wind = jnp.asarray(20.0)
    value, grad = value_and_grad(leaves, wind, db)
    assert np.isfinite(float(value)) and np.all(np.isfinite(grad))
    n = leaves.size // 3
    for i in (1, 2, n + 1, n + 2, 2 * n + 1, 2 * n + 2):  # interior x, z, V
        fd = central_difference(lambda t: value_and_grad(leaves.at[i].set(t), wind, db)[0], float(leaves[i]))
        np.testing.assert_allclose(grad[i], fd, rtol=1e-5, atol=1e-9)


def test_a_design_too_slow_for_its_elements_is_squeezed_into_them_and_flagged(ah1, db, chain):
    """Past the static `element_counts` the objective stays finite: speeds are scaled up (at most
    1.5x), then the track is shrunk about its end (every gamma kept) until the longest segment
    fits; the capacity constraint is positive there, negative inside."""
    counts, leaves, rebuild, value_and_grad = chain
    wp = three_segments()
    slow = eqx.tree_at(lambda w: w.airspeed_ft_s, wp, 0.3 * wp.airspeed_ft_s)  # mu >= 0.055
    assert np.all(opt.capacity_constraints(ah1, wp, counts) < 0)
    assert np.any(opt.capacity_constraints(ah1, slow, counts) > 0)
    value, grad = value_and_grad(jax.flatten_util.ravel_pytree(slow)[0], jnp.asarray(0.0), db)
    assert np.isfinite(float(value)) and np.all(np.isfinite(grad))
    traj = opt.full_chain_trajectory(ah1, slow, element_counts=counts)
    np.testing.assert_allclose(traj.interfaces.airspeed_ft_s, 1.5 * slow.airspeed_ft_s, rtol=1e-9)
    first = [int(np.flatnonzero(np.asarray(traj.segment_index) == i)[0]) for i in range(3)]
    np.testing.assert_allclose(np.asarray(traj.gamma)[first], slow.gamma, rtol=1e-9)
    per_segment = np.bincount(np.asarray(traj.segment_index), weights=np.asarray(traj.duration_s))
    assert np.all(per_segment <= np.asarray(counts) * float(ah1.revolution_period_s))
    assert float(traj.interfaces.x_ft[0]) < float(slow.x_ft[0])  # shrunk toward the end point


def test_grid_constraints_are_negative_inside_and_name_the_segment_outside(ah1, db, chain):
    """g <= 0 while every control point's (mu, alpha_TPP) is in the database's grid. On a database
    whose grid starts at mu = 0.15 the 60 kt legs (mu ~ 0.137) get g > 0, the 80 -> 75 kt leg
    (mu >= 0.17) does not; a concrete objective refuses the design before mapping (naming the
    segment, the states and the grid), a traced one stays finite (states clamped)."""
    counts, leaves, _, value_and_grad = chain
    wp = three_segments()
    assert np.all(opt.grid_constraints(db, ah1, wp) < 0)
    narrow = eqx.tree_at(lambda d: d.mu, db, jnp.asarray(np.linspace(0.15, 0.40, MU.size)))
    g = np.asarray(opt.grid_constraints(narrow, ah1, wp)).reshape(3, 4)
    mu_60kt = float(KT(60.0) / ah1.tip_speed_ft_s)
    assert g[0, 0] < 0 and g[1, 0] > 0
    np.testing.assert_allclose(g[2, 0], (0.15 - mu_60kt) / 0.25, rtol=1e-9)
    with pytest.raises(ValueError, match=r"segment 1 leaves the sphere database's grid.*mu in \[0.1500"):
        opt.full_chain_objective(narrow, ah1, wp, observers=PLANE)
    value, grad = value_and_grad(leaves, jnp.asarray(0.0), narrow)
    assert np.isfinite(float(value)) and np.all(np.isfinite(grad))
    constraints = opt.full_chain_constraints(narrow, ah1, counts)(wp)
    assert constraints.shape == (3 * 4 + 3,) and float(jnp.max(constraints)) > 0


def test_bad_input_is_refused_before_mapping(ah1, db):
    wp = three_segments()
    bell = qs.aircraft.load("Bell206B")
    with pytest.raises(ValueError, match=r"ac = 'Bell206B'.*spheres of the 'AH-1'"):
        opt.full_chain_objective(db, bell, wp, observers=PLANE)
    with pytest.raises(ValueError, match=r"element_counts = \(10, 10\) has 2 entries; the design has 3 segments"):
        opt.full_chain_objective(db, ah1, wp, observers=PLANE, element_counts=(10, 10))
    with pytest.raises(ValueError, match="strategy"):
        opt.full_chain_objective(db, ah1, wp, observers=PLANE, strategy="heading")
    with pytest.raises(ValueError, match="margin"):
        opt.full_chain_element_counts(ah1, wp, margin=-0.1)
