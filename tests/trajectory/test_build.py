"""Facts about backward-chained trajectories (Appendix C eq C.1-C.3; sections 5.1.4, 5.2.1, 5.2.2)."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import xarray as xr

import qsam_jax as qs
from qsam_jax import units
from qsam_jax.trajectory import Segment, approach, build
from tests.helpers import central_difference

KT = units.kt_to_ft_s
G = units.GRAVITY_FT_S2
RHO = units.AIR_DENSITY_SLUG_FT3
TAN6 = np.tan(np.deg2rad(6.0))


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def period(ah1):
    return float(ah1.revolution_period_s)


@pytest.fixture(scope="module")
def decelerating(ah1):
    """Section 5.2.2: -6 deg at 93 kt, 0.05 g down to 53 kt at x = 0, then 53 kt to x = -500 ft."""
    return approach(ah1, -6.0, 93.0, decel_g=0.05, final_airspeed_kt=53.0)


def level_alpha(ah1, v):
    """alpha_TPP in level flight, -D/W = -rho V^2 f / 2W (eq 3.13, 5.1)."""
    return -0.5 * RHO * v**2 * float(ah1.flat_plate_area_ft2) / float(ah1.weight_lb)


def in_segment(traj, i):
    return np.asarray(traj.segment_index) == i


# --- constant-speed segments (section 5.2.1) ------------------------------------------------------


@pytest.mark.parametrize("gamma_deg, seed_alpha_deg", [(-2.0, 0.63), (-4.0, 2.63)])
def test_steady_segments_at_73_kt_reproduce_the_seeds_tip_path_plane_angles(ah1, period, gamma_deg, seed_alpha_deg):
    traj = build(ah1, [Segment(0.0, 3000.0), Segment(gamma_deg, 4000.0)], end_airspeed_kt=73.0)
    v, gamma = KT(73.0), np.deg2rad(gamma_deg)
    level, descent = in_segment(traj, 0), in_segment(traj, 1)
    alpha = np.asarray(traj.alpha_tpp)
    # every control point of a constant-speed segment has the closed-form state -rho V^2 f/2W - gamma
    np.testing.assert_allclose(alpha[level], level_alpha(ah1, v), rtol=1e-12)
    np.testing.assert_allclose(alpha[descent], level_alpha(ah1, v) - gamma, rtol=1e-12)
    assert np.rad2deg(alpha[level][0]) == pytest.approx(-1.37, abs=0.006)  # "gamma = 0, alpha_TPP = -1.37 deg"
    assert np.rad2deg(alpha[descent][0]) == pytest.approx(seed_alpha_deg, abs=0.006)
    np.testing.assert_allclose(traj.mu, 0.165, atol=0.0005)  # "73 knots (mu = 0.165)"

    # control points one revolution apart: 2 pi mu R along the path (the earliest element is shortened)
    x, z = np.asarray(traj.x_ft)[descent], np.asarray(traj.z_ft)[descent]
    spacing = np.hypot(np.diff(x), np.diff(z))[1:]
    mu = np.asarray(traj.mu)[descent]
    np.testing.assert_allclose(spacing, 2 * np.pi * mu[2:] * float(ah1.radius_ft), rtol=1e-10)
    np.testing.assert_allclose(spacing, v * period, rtol=1e-10)
    # on the glide path through the landing point (x = -1000 ft, z = 0)
    np.testing.assert_allclose(z, (x + 1000.0) * np.tan(-gamma), rtol=1e-12)
    level_z = (traj.interfaces.x_ft[1] + 1000.0) * np.tan(-gamma)  # the height where the descent begins
    np.testing.assert_allclose(np.asarray(traj.z_ft)[level], level_z, rtol=1e-12)
    # the element durations add up to each segment's length over V
    durations = np.asarray(traj.duration_s)
    assert np.sum(durations[level]) == pytest.approx(3000.0 / v, rel=1e-12)
    assert np.sum(durations[descent]) == pytest.approx(4000.0 / np.cos(gamma) / v, rel=1e-12)
    np.testing.assert_allclose(durations[descent][1:], period, rtol=1e-12)
    assert 0 < durations[descent][0] <= period


def test_baseline_approach_is_the_geometry_of_fig_5_8(ah1):
    traj = approach(ah1, -6.0, 73.0)
    level, descent = in_segment(traj, 0), in_segment(traj, 1)
    x, z, t = (np.asarray(a) for a in (traj.x_ft, traj.z_ft, traj.t_s))
    np.testing.assert_allclose(z[level], 1000.0, rtol=1e-14)
    np.testing.assert_allclose(traj.interfaces.x_ft, [13000.0, -1000.0 + 1000.0 / TAN6, -500.0], rtol=1e-12)
    np.testing.assert_allclose(traj.interfaces.z_ft, [1000.0, 1000.0, 500.0 * TAN6], rtol=1e-12)
    # t = 0 over x = 0 (section 5.1.4): at constant speed x = -V cos(gamma) t along the descent
    np.testing.assert_allclose(x[descent], -KT(73.0) * np.cos(np.deg2rad(6.0)) * t[descent], rtol=1e-10, atol=1e-9)
    assert np.all(np.diff(t) > 0) and np.all(np.diff(x) < 0)  # chronological, flying towards -x
    np.testing.assert_allclose(traj.y_ft, 0.0)


def test_t_is_zero_at_the_end_when_the_path_never_crosses_x_0(ah1):
    traj = build(ah1, [Segment(0.0, 1000.0), Segment(-6.0, 2000.0)], end_x_ft=3000.0, end_airspeed_kt=73.0)
    assert float(traj.interfaces.t_s[-1]) == 0.0 and float(traj.t_s[-1]) < 0.0


# --- the decelerating approach (section 5.2.2) ----------------------------------------------------


def test_decelerating_approach_reproduces_the_seeds_geometry(decelerating):
    x, z = np.asarray(decelerating.interfaces.x_ft), np.asarray(decelerating.interfaces.z_ft)
    speeds_kt = units.ft_s_to_kt(np.asarray(decelerating.interfaces.airspeed_ft_s))
    np.testing.assert_allclose(speeds_kt, [93.0, 93.0, 93.0, 53.0, 53.0], rtol=1e-12)
    # "begins its descent from level flight at a 1000 ft altitude ... at x ~ 8500 ft"
    assert x[1] == pytest.approx(8500.0, abs=50.0) and z[1] == pytest.approx(1000.0, rel=1e-14)
    # "At x ~ 5200 ft, z = 650 ft, the aircraft begins a deceleration of 0.05 g": 5138 ft, 645 ft
    assert x[2] == pytest.approx(5200.0, abs=100.0) and z[2] == pytest.approx(650.0, abs=10.0)
    # "reaching a flight speed of 53 knots at x = 0, z = 105 ft"
    assert x[3] == pytest.approx(0.0, abs=1e-9) and z[3] == pytest.approx(105.0, abs=0.5)
    assert float(decelerating.interfaces.t_s[3]) == pytest.approx(0.0, abs=1e-12)
    # the closed forms behind those numbers
    v_s, v_e, a = KT(93.0), KT(53.0), 0.05 * G
    decel_length = (v_s**2 - v_e**2) / (2 * a) * np.cos(np.deg2rad(6.0))
    np.testing.assert_allclose(x[1:4], [-1000.0 + 1000.0 / TAN6, decel_length, 0.0], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(z[2:], [(decel_length + 1000.0) * TAN6, 1000.0 * TAN6, 500.0 * TAN6], rtol=1e-12)
    assert units.ft_s_to_kt(a) == pytest.approx(0.95, abs=0.01)  # "0.05 g (or about 0.95 knots per second)"


def test_deceleration_of_0_05_g_adds_0_05_rad_to_the_tip_path_plane_angle(ah1, decelerating):
    decel = in_segment(decelerating, 2)
    v = np.asarray(decelerating.airspeed_ft_s)[decel]
    alpha = np.asarray(decelerating.alpha_tpp)[decel]
    np.testing.assert_allclose(decelerating.accel_ft_s2[decel], -0.05 * G, rtol=1e-14)
    np.testing.assert_allclose(alpha - (level_alpha(ah1, v) + np.deg2rad(6.0)), 0.05, rtol=1e-10)
    assert np.rad2deg(0.05) == pytest.approx(2.9, abs=0.05)  # "an effective increase of about 2.9 deg"


def test_decelerating_segment_conserves_v_squared_and_lasts_dv_over_a(decelerating):
    decel = in_segment(decelerating, 2)
    v_s, v_e, a = KT(93.0), KT(53.0), 0.05 * G
    s = (np.asarray(decelerating.x_ft)[decel] - 0.0) / np.cos(np.deg2rad(6.0))  # path flown back from x = 0
    v = np.asarray(decelerating.airspeed_ft_s)[decel]
    np.testing.assert_allclose(v**2, v_e**2 + 2 * a * s, rtol=1e-12)
    assert np.sum(np.asarray(decelerating.duration_s)[decel]) == pytest.approx((v_s - v_e) / a, rel=1e-12)
    # V is linear in time at the control points, dV/dt = -a
    np.testing.assert_allclose(np.diff(v) / np.diff(np.asarray(decelerating.t_s)[decel]), -a, rtol=1e-9)


def test_total_time_and_distance_are_the_closed_forms(decelerating):
    cos6 = np.cos(np.deg2rad(6.0))
    v_s, v_e, a = KT(93.0), KT(53.0), 0.05 * G
    x_descent, x_decel = -1000.0 + 1000.0 / TAN6, (v_s**2 - v_e**2) / (2 * a) * cos6
    durations = [
        (13000.0 - x_descent) / v_s,
        (x_descent - x_decel) / cos6 / v_s,
        (v_s - v_e) / a,
        500.0 / cos6 / v_e,
    ]
    t = np.asarray(decelerating.interfaces.t_s)
    np.testing.assert_allclose(np.diff(t), durations, rtol=1e-12)
    assert np.sum(np.asarray(decelerating.duration_s)) == pytest.approx(sum(durations), rel=1e-12)
    assert t[-1] - t[0] == pytest.approx(sum(durations), rel=1e-12)
    x = np.asarray(decelerating.interfaces.x_ft)
    assert x[0] - x[-1] == pytest.approx(13500.0, rel=1e-14)


def test_backward_chaining_matches_a_forward_integration_of_eq_c2(decelerating):
    """Integrate dx/dt = -V cos(gamma), dz/dt = V sin(gamma), dV/dt = -a forward with diffrax."""
    interfaces = decelerating.interfaces
    switch_t = jnp.asarray(interfaces.t_s)
    gammas = jnp.deg2rad(jnp.array([0.0, -6.0, -6.0, -6.0]))
    decels = jnp.array([0.0, 0.0, 0.05 * G, 0.0])

    def rhs(t, y, args):
        i = jnp.clip(jnp.searchsorted(switch_t, t, side="right") - 1, 0, 3)
        x, z, v = y
        return jnp.stack([-v * jnp.cos(gammas[i]), v * jnp.sin(gammas[i]), -decels[i]])

    y0 = jnp.stack([interfaces.x_ft[0], interfaces.z_ft[0], interfaces.airspeed_ft_s[0]])
    ts = jnp.concatenate([decelerating.t_s, switch_t[-1:]])
    # jump_ts: the solver steps onto each segment interface, where gamma and dV/dt jump
    controller = diffrax.ClipStepSizeController(diffrax.PIDController(rtol=1e-13, atol=1e-10), jump_ts=switch_t)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rhs), diffrax.Tsit5(), switch_t[0], switch_t[-1], 0.5, y0,
        saveat=diffrax.SaveAt(ts=ts), stepsize_controller=controller, max_steps=100_000,
    )
    x, z, v = np.asarray(sol.ys).T
    np.testing.assert_allclose(x[:-1], decelerating.x_ft, rtol=0, atol=1e-6)
    np.testing.assert_allclose(z[:-1], decelerating.z_ft, rtol=0, atol=1e-6)
    np.testing.assert_allclose(v[:-1], decelerating.airspeed_ft_s, rtol=0, atol=1e-8)
    # and the forward integration lands on the specified end state
    np.testing.assert_allclose([x[-1], z[-1], v[-1]], [-500.0, 500.0 * TAN6, KT(53.0)], atol=1e-6)


def test_padded_element_counts_leave_the_valid_elements_unchanged(ah1, decelerating, period):
    extra = (0, 3, 2, 1)
    counts = tuple(n + e for n, e in zip(decelerating.element_counts, extra))
    padded = approach(ah1, -6.0, 93.0, decel_g=0.05, final_airspeed_kt=53.0, element_counts=counts)
    valid = np.asarray(padded.valid)
    assert padded.element_counts == counts and valid.sum() == decelerating.n_control_points
    for name in qs.trajectory.CONTROL_POINT_FIELDS:
        np.testing.assert_allclose(getattr(padded, name)[valid], getattr(decelerating, name), rtol=1e-13, atol=1e-10)
    surplus = ~valid
    np.testing.assert_array_equal(np.asarray(padded.duration_s)[surplus], 0.0)
    np.testing.assert_array_equal(np.asarray(padded.segment_index)[surplus], np.repeat([1, 2, 3], [3, 2, 1]))
    # surplus elements carry their segment's start state
    starts = np.asarray(decelerating.interfaces.x_ft)[np.asarray(padded.segment_index)[surplus]]
    np.testing.assert_allclose(np.asarray(padded.x_ft)[surplus], starts, rtol=1e-12, atol=1e-9)
    assert all(np.all(np.isfinite(np.asarray(getattr(padded, name)))) for name in qs.trajectory.CONTROL_POINT_FIELDS)


# --- jit, recompilation and gradients ---------------------------------------------------------------

PARAMS = ("gamma_deg", "decel_g", "length_ft", "end_airspeed_kt", "x_force_area_ft2")
P0 = jnp.array([-6.0, 0.05, 3000.0, 55.0, 14.0])


def _segments(p):
    gamma, decel, length, _, x_force = p
    return [
        Segment(gamma, length, decel, x_force_area_ft2=x_force),
        Segment(gamma, 800.0),  # from x = 300 ft to -500 ft: t = 0 falls inside this segment
    ]


def _trajectory(ah1, p, counts=None):
    return build(ah1, _segments(p), end_airspeed_kt=p[3], element_counts=counts)


def _observed(traj):
    """x, z, t, mu, alpha_TPP at the middle control point of the decelerating segment."""
    i = traj.element_counts[0] // 2
    return jnp.stack([traj.x_ft[i], traj.z_ft[i], traj.t_s[i], traj.mu[i], traj.alpha_tpp[i]])


@pytest.fixture(scope="module")
def counts(ah1):
    return tuple(n + 2 for n in _trajectory(ah1, P0).element_counts)  # room for the perturbed parameters


@pytest.fixture(scope="module")
def jitted(ah1, counts):
    """(trajectory, d observed / d params) under one jit, counting its traces."""
    traces = []

    def observed_and_trajectory(p):
        traj = _trajectory(ah1, p, counts)
        return _observed(traj), traj

    def value_and_jacobian(p):
        traces.append(None)
        jacobian, traj = jax.jacfwd(observed_and_trajectory, has_aux=True)(p)
        return traj, jacobian

    return eqx.filter_jit(value_and_jacobian), traces


def test_jitted_chain_equals_the_eager_one(ah1, counts, jitted):
    fn, _ = jitted
    traj, _ = fn(P0)
    eager = _trajectory(ah1, P0, counts)
    for name in qs.trajectory.CONTROL_POINT_FIELDS:
        np.testing.assert_allclose(getattr(traj, name), getattr(eager, name), rtol=1e-12, atol=1e-9)
    # the X-force device adds its area to the aircraft's f on its segment only (section 5.2.3)
    np.testing.assert_allclose(traj.flat_plate_area_ft2, np.where(np.asarray(traj.segment_index) == 0, 28.0, 14.0))


@pytest.mark.parametrize("j", range(len(PARAMS)), ids=PARAMS)
def test_gradients_of_a_control_point_match_central_differences(ah1, counts, jitted, j):
    fn, _ = jitted
    _, jacobian = fn(P0)
    fd = central_difference(lambda v: np.asarray(_observed(_trajectory(ah1, P0.at[j].set(v), counts))), P0[j])
    np.testing.assert_allclose(jacobian[:, j], fd, rtol=2e-6, atol=1e-9)
    assert np.all(np.isfinite(jacobian))


def test_jitted_chain_does_not_recompile_for_new_values_and_refuses_too_few_elements(jitted):
    fn, traces = jitted
    fn(P0)
    before = len(traces)
    new, _ = fn(P0.at[0].set(-5.5).at[1].set(0.06))
    assert len(traces) == before == 1
    assert not np.allclose(new.z_ft, fn(P0)[0].z_ft)
    with pytest.raises(eqx.EquinoxRuntimeError, match=r"element_counts\[0\] = \d+ is too few"):
        fn(P0.at[2].set(6000.0))  # twice the decelerating segment's length


# --- bad input, files --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "segments, kwargs, match",
    [
        ([], {}, "segments"),
        ([Segment(-35.0, 1000.0)], {}, r"segments\[0\]\.gamma_deg"),
        ([Segment(-6.0, 1000.0, 0.2)], {}, r"segments\[0\]\.decel_g"),
        ([Segment(-6.0, -100.0)], {}, r"segments\[0\]\.length_ft"),
        ([Segment(0.0), Segment(-6.0, 0.0)], {}, r"segments\[1\]\.length_ft = 0 with end_z_ft = None"),
        ([Segment(-6.0)], {"end_z_ft": 1200.0}, r"segments\[0\] horizontal length.*entry_altitude_ft"),
        ([Segment(-6.0, start_airspeed_kt=90.0)], {}, r"segments\[0\]\.start_airspeed_kt"),
        ([Segment(-6.0, decel_g=0.05, start_airspeed_kt=50.0)], {}, r"segments\[0\].*start_airspeed_kt"),
        ([Segment(-6.0, 1000.0, start_airspeed_kt=90.0)], {}, r"segments\[0\].*length_ft and start_airspeed_kt"),
        ([Segment(-6.0, 900.0, end_airspeed_kt=80.0), Segment(-6.0, 900.0)], {}, r"segments\[0\]\.end_airspeed_kt"),
        ([Segment(-6.0, 1000.0)], {"strategy": "both"}, "strategy"),
        ([Segment(-6.0, 1000.0)], {"end_airspeed_kt": None}, "end_airspeed_kt"),
        ([Segment(-6.0, 1000.0)], {"end_airspeed_kt": -10.0}, "end_airspeed_kt"),
        ([Segment(-6.0, 1000.0)], {"wind_kt": 80.0}, "headwind"),
        ([Segment(-6.0, 1000.0)], {"element_counts": (3,)}, r"element_counts\[0\] = 3 is too few"),
        ([Segment(-6.0, 1000.0)], {"element_counts": (60, 1)}, "element_counts"),
    ],
)
def test_bad_inputs_raise_naming_the_parameter(ah1, segments, kwargs, match):
    kwargs = {"end_airspeed_kt": 73.0} | kwargs
    with pytest.raises(ValueError, match=match):
        build(ah1, segments, **kwargs)


def test_traced_inputs_need_element_counts(ah1):
    with pytest.raises(ValueError, match="element_counts"):
        jax.eval_shape(lambda g: build(ah1, [Segment(g, 1000.0)], end_airspeed_kt=73.0), -6.0)


@pytest.mark.parametrize("suffix", [".csv", ".nc"])
def test_control_points_are_written_with_units_and_no_temporary_files(decelerating, tmp_path, suffix):
    path = qs.trajectory.write_control_points(decelerating, tmp_path / f"traj{suffix}")
    assert [p.name for p in tmp_path.iterdir()] == [path.name]
    if suffix == ".csv":
        lines = path.read_text().splitlines()
        assert lines[0].startswith("#") and "element_counts=155 117 227 31" in lines[0]
        assert lines[1].split(",")[:3] == ["t_s [s]", "x_ft [ft]", "y_ft [ft]"]
        table = np.loadtxt(path, delimiter=",", skiprows=2)
        np.testing.assert_allclose(table[:, 1], decelerating.x_ft, rtol=1e-15)
    else:
        with xr.open_dataset(path) as ds:
            assert ds.sizes["control_point"] == decelerating.n_control_points
            assert ds["alpha_tpp"].attrs["units"] == "rad" and ds["x_ft"].attrs["units"] == "ft"
            np.testing.assert_allclose(ds["x_ft"], decelerating.x_ft, rtol=1e-15)
            np.testing.assert_array_equal(ds["valid"], True)
            assert ds.attrs["strategy"] == "airspeed"


def test_unknown_file_suffix_is_refused(decelerating, tmp_path):
    with pytest.raises(ValueError, match="suffix"):
        qs.trajectory.write_control_points(decelerating, tmp_path / "traj.txt")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("gamma_deg", [0.0, 3.0])
def test_an_approach_that_does_not_descend_is_refused_not_flown_along_the_ground(ah1, gamma_deg):
    # The descent is aimed at the landing point (z = 0 at x = -1000 ft): level or climbing, it never arrives.
    with pytest.raises(ValueError, match=r"gamma_deg .*= [0-9.]+ deg is outside the valid range \(-90, 0\) deg"):
        approach(ah1, gamma_deg, 73.0)


def test_a_tailwind_as_fast_as_the_held_ground_speed_is_refused_naming_the_wind(ah1):
    # Strategy 2 holds the ground speed: a 73 kt tailwind at 73 kt over the ground leaves no airspeed forward.
    with pytest.raises(ValueError, match=r"end_airspeed_kt: the airspeed \(eq 5\.7\) has no forward part.*wind_kt"):
        approach(ah1, -6.0, 73.0, wind_kt=-73.0, strategy="groundspeed")


def test_a_trajectory_of_too_many_control_points_is_refused_before_it_is_computed(ah1):
    # 10^7 ft at 73 kt (123 ft/s) is 81,000 s of flight: over 400,000 revolutions of the AH-1's rotor.
    with pytest.raises(ValueError, match=r"needs [0-9,]+ control points .* max_control_points = 20,000"):
        build(ah1, [Segment(0.0, 1e7)], end_airspeed_kt=73.0)
    few = build(ah1, [Segment(0.0, 2000.0)], end_airspeed_kt=73.0, max_control_points=90)
    assert sum(few.element_counts) <= 90
    with pytest.raises(ValueError, match="max_control_points = 80"):
        build(ah1, [Segment(0.0, 2000.0)], end_airspeed_kt=73.0, max_control_points=80)


def test_a_deceleration_that_ends_at_the_end_point_needs_no_final_leg(ah1):
    ended = approach(ah1, -6.0, 93.0, decel_g=0.05, decel_end_x_ft=-500.0, final_airspeed_kt=53.0)
    assert len(ended.element_counts) == 3  # level entry, descent at 93 kt, the deceleration to the end
    assert float(units.ft_s_to_kt(ended.airspeed_ft_s[-1])) == pytest.approx(53.0, abs=0.5)
