"""The lower-order longitudinal flight models (section 3.3) on the seed's maneuvers (section 4.3).

Seed numbers (reference/qsam-dissertation.txt) are quoted beside what the models give for the
Bell 206B of Appendix A (trim parameters of qsam_jax/data/trim/Bell206B.toml, several assumed).
Every maneuver is sampled at the same N times, so that each model compiles once for the file.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.performance import _rotor_blade_element as be
from qsam_jax.performance import _trim
from tests.helpers import central_difference

P = qs.performance
N = 400  # times per maneuver: dt = 0.147 s (about a revolution) on the 59 s slow deceleration
DEG = np.rad2deg
G = qs.units.GRAVITY_FT_S2


@pytest.fixture(scope="module")
def ac():
    return qs.aircraft.load("Bell206B")


@pytest.fixture(scope="module")
def omega(ac):
    return float(ac.rotor_speed_rad_s)


@pytest.fixture(scope="module")
def slow(ac):
    """Fig. 4.25: -5 deg, 90 -> 40 kt, 0.075 g peak; second, third and fourth order."""
    man = qs.trajectory.maneuver("slow-deceleration")
    return {order: P.inverse_simulation(ac, man, order, n=N) for order in (2, 3, 4)}


@pytest.fixture(scope="module")
def quick(ac):
    """Fig. 4.27: the idealised 0.5 g quick stop, far past the quasi-static bounds."""
    man = qs.trajectory.maneuver("extreme-quick-stop")
    return {order: P.inverse_simulation(ac, man, order, n=N, allow_beyond_quasi_static=True) for order in (2, 3, 4)}


# --- Fig. 4.25-4.26: the slow deceleration ---------------------------------------------------------


def test_slow_deceleration_second_and_fourth_order_agree(slow):
    second, fourth = slow[2], slow[4]
    # "Quasi-static performance calculations, both with and without pitch dynamics, give nearly
    # identical results": alpha_TPP within 3e-4 deg here, the pitch attitude within 0.015 deg.
    assert DEG(float(np.abs(fourth.alpha_tpp - second.alpha_tpp).max())) < 1e-3
    assert DEG(float(np.abs(fourth.pitch - second.pitch).max())) < 0.05
    for name in ("collective", "cyclic", "thrust_coefficient", "inflow_ratio"):
        np.testing.assert_allclose(fourth[name], second[name], atol=2e-3, err_msg=name)


def test_slow_deceleration_pitch_rates_are_small(slow, omega):
    fourth = slow[4]
    q, q_tpp = np.abs(fourth.pitch_rate.values) / omega, np.abs(fourth.tpp_pitch_rate.values) / omega
    # Transients: seed |q/Omega| < 4e-4; here 1.8e-4 (q) and 2.5e-4 (q_TPP).
    assert q.max() < 4e-4 and q_tpp.max() < 4e-4
    # Constant deceleration (|dV/dt| within 0.1 % of its peak, |t| < 4 s): seed < 5e-5; here
    # 3.8e-5 for the tip-path plane and 5.2e-5 for the fuselage, whose flapping relative to the
    # shaft keeps changing with speed (q = q_TPP + dbeta_1c/dt, eq 3.39).
    accel = np.abs(fourth.accel_ft_s2.values)
    plateau = accel >= 0.999 * accel.max()
    assert q_tpp[plateau].max() < 5e-5 and q[plateau].max() < 5.5e-5
    # Eq 3.23's estimate (flat-plate drag) against the fourth order's q_TPP there: 3.1e-5 vs 3.4e-5.
    np.testing.assert_allclose(fourth.pitch_rate_estimate[plateau], fourth.tpp_pitch_rate[plateau], atol=5e-5 * omega)


def test_slow_deceleration_effective_inflow_angle_rises_and_falls_through_zero(slow):
    chi = DEG(slow[2].effective_inflow_angle.values)
    # Fig. 4.26: about 0 deg at 90 kt and -5 deg (here 0.08), rising to "about 4 deg" (here 4.9),
    # crossing 0 as speed and deceleration fall and negative at 40 kt (here -2.5).
    assert abs(chi[0]) < 0.5
    assert 3.0 < chi.max() < 6.0
    peak = int(np.argmax(chi))
    assert np.any(np.diff(np.sign(chi[peak:])) < 0) and chi[-1] < -1.0


def test_slow_deceleration_against_trim(slow):
    second = slow[2]
    middle = int(np.argmin(np.abs(second.time.values)))
    # Steady at both ends: the maneuver starts and ends in trim (the sigmoid's 0.25 % tails: 0.011 deg).
    for end in (0, -1):
        assert DEG(abs(float(second.alpha_tpp[end] - second.trim_alpha_tpp[end]))) < 0.02
    # At the peak 0.075 g, alpha_TPP is 4.33 deg above trim (eq 3.20: -dV/dt / g = 4.30 deg); the
    # pitch attitude 3.06 deg more nose-up (eq 3.24's -dV/dt / g, less the change in flapping).
    decel = DEG(-float(second.accel_ft_s2[middle]) / G)
    assert DEG(float(second.alpha_tpp[middle] - second.trim_alpha_tpp[middle])) == pytest.approx(decel, abs=0.1)
    assert 2.0 < DEG(float(second.pitch[middle] - second.trim_pitch[middle])) < decel
    # "The pilot starts by reducing collective" (Fig. 4.25c).
    assert float(second.collective[60]) < float(second.collective[0]) - np.deg2rad(0.2)


def test_slow_deceleration_is_quasi_static_and_the_quick_stop_is_not(ac):
    slow = P.quasi_static_report(ac, qs.trajectory.maneuver("slow-deceleration"), n=N)
    assert slow["within"] and slow["max_alpha_difference_deg"] < 1e-3
    quick = P.quasi_static_report(ac, qs.trajectory.maneuver("extreme-quick-stop"), n=N)
    assert not (quick["within"] or quick["accel_within"] or quick["jerk_within"] or quick["pitch_rate_within"])
    # alpha_TPP comes from the force balances in both orders (0.054 deg apart even here); the
    # attitude, which the fourth order integrates, is 1.3 deg apart.
    assert quick["max_pitch_difference_deg"] > P.ORDERS_AGREE_PITCH_DEG and not quick["orders_agree"]


# --- Fig. 4.27: the quick stop ---------------------------------------------------------------------


def test_quick_stop_tilts_the_disk_over_25_deg_at_tens_of_degrees_per_second(quick):
    fourth = quick[4]
    spread = lambda name: DEG(float(fourth[name].max() - fourth[name].min()))  # noqa: E731
    # Seed (section 4.3.1): "a change in tip-path plane angle and helicopter pitch attitude of
    # more than 25 deg". alpha_TPP: 29.3 deg here. The attitude: 22.0 deg (seed > 25), the rest
    # taken up by the flapping that holds the stabilizer's moment at large fuselage angle of
    # attack (assumed stabilizer and hub height, data/trim/Bell206B.toml): a difference we keep.
    assert spread("alpha_tpp") > 25.0 and spread("pitch") > 20.0
    # Seed: pitch rates "of the order of 40 deg per sec"; here 14.0 (q) and 14.8 (q_TPP) deg/s.
    # The preset's c = 2/s matches the seed's "50 knots in a little over 10 seconds" (an 11.2 s
    # window, as Table 3.1 case 3's "10 s"); eq 3.23's jerk term (c / 4) 0.5 g / g then gives
    # 14.5 deg/s, and 40 deg/s would need c = 5.6/s, a 7.4 s maneuver: the seed's two numbers
    # do not fit one sigmoid of eq 3.46, and we keep its duration.
    q_peak, q_tpp_peak = (DEG(float(np.abs(fourth[name]).max())) for name in ("pitch_rate", "tpp_pitch_rate"))
    assert 10.0 < q_peak < 60.0 and 10.0 < q_tpp_peak < 60.0
    assert q_tpp_peak == pytest.approx(DEG(float(np.abs(fourth.pitch_rate_estimate).max())), rel=0.1)
    # The third order (eq 3.34, forces uncoupled from the pitch) gives the same picture.
    third = quick[3]
    assert DEG(float(third.alpha_tpp.max() - third.alpha_tpp.min())) > 25.0
    assert 10.0 < DEG(float(np.abs(third.pitch_rate).max())) < 60.0


# --- Fig. 4.28-4.29: the flight-path-angle transition ------------------------------------------------


def test_path_transition_peak_bvi_between_minus_4_and_minus_5_deg(ac, omega):
    out = P.inverse_simulation(ac, qs.trajectory.maneuver("path-transition"), 2, n=N)
    chi, gamma = out.effective_inflow_angle.values, DEG(out.gamma.values)
    crossing = np.flatnonzero(np.diff(np.sign(chi)))
    # Fig. 4.29: zero effective inflow angle "between -4 and -5 deg"; here once, at -4.21 deg.
    assert crossing.size == 1 and -5.0 < gamma[crossing[0]] < -4.0
    # T/W follows the normal acceleration (Fig. 4.28e), trim's plus V gamma' / g (eq 3.27: down
    # to -0.05 at t = 0), and the pitch rate stays small: seed |q/Omega| < 1e-4, here 9.95e-5.
    normal = out.airspeed_ft_s * out.gamma_rate / G
    np.testing.assert_allclose(out.thrust_over_weight - out.trim_thrust_over_weight, normal, atol=2e-3)
    assert float(np.abs(out.pitch_rate).max()) / omega < 1e-4
    # The cyclic follows its trim values (seed: "nearly identical"), within 0.21 deg; it changes
    # by 3.2 deg over the 8 deg (seed: about 0.5 deg), as the trim model's does at 70 kt.
    assert DEG(float(np.abs(out.cyclic - out.trim_cyclic).max())) < 0.25


# --- Fig. 4.30-4.32: the constant gamma-effective maneuver --------------------------------------------


def test_gamma_effective_maneuver_is_flown_on_the_cyclic_at_near_zero_effective_inflow(ac):
    out = P.inverse_simulation(ac, qs.trajectory.maneuver("gamma-effective"), 2, n=N)
    airspeed_kt, chi = qs.units.ft_s_to_kt(out.airspeed_ft_s.values), DEG(out.effective_inflow_angle.values)
    # Seed: "collective input changes very little", "the cyclic pitch input is the primary
    # control": 0.63 deg of collective here (trim along the way: 1.15), 2.18 deg of cyclic.
    collective, cyclic = (DEG(float(np.ptp(out[name].values))) for name in ("collective", "cyclic"))
    assert collective < 1.0 and cyclic > 2.0 * collective
    # "very low load factors": T/W within 4 % of 1 while the path flattens from -4.3 deg to level.
    assert float(np.abs(out.thrust_over_weight - 1.0).max()) < 0.05
    assert DEG(float(out.gamma.max())) > -0.01 and DEG(float(out.gamma.min())) == pytest.approx(-4.29, abs=0.01)
    # "about 20 seconds" at 0.075 g: dV/dt within 5 % of its peak for 23 s.
    accel = np.abs(out.accel_ft_s2.values)
    assert 18.0 < float(np.ptp(out.time.values[accel >= 0.95 * accel.max()])) < 25.0
    # The effective inflow angle "remains close to zero during the first half" (-0.66 to -0.15
    # deg above 60 kt) and "becomes progressively more negative" below 60 kt (-3.2 deg at 40 kt).
    fast = airspeed_kt > 60.0
    assert np.all(np.abs(chi[fast]) < 1.0)
    assert np.all(np.diff(chi[~fast]) < 0.05) and chi[-1] < -2.5


# --- time integration and the round trip --------------------------------------------------------------

ROUND_TRIPS = [(1, "effective"), (1, "path"), (2, "effective"), (3, "path"), (4, "effective"), (4, "pitch")]


@pytest.mark.parametrize("order, kind", ROUND_TRIPS)
def test_inverse_then_time_integration_returns_the_prescribed_trajectory(ac, slow, order, kind):
    man = qs.trajectory.maneuver("slow-deceleration")
    inverse = slow[order] if order in slow else P.inverse_simulation(ac, man, order, n=N)
    start = P.trim(ac, float(inverse.airspeed_ft_s[0]), float(inverse.gamma[0]))
    forward = P.time_integration(ac, inverse, order, initial_trim=start, control_kind=kind)
    assert forward.attrs["control_kind"] == kind
    # Linear interpolation of the controls between the 0.147 s samples is the error left, with
    # the start from trim rather than the inverse's slightly accelerating first state (the
    # sigmoid's 0.25 % tails): |dV| 1e-3 ft/s, |dgamma| 5e-6 rad under alpha_TPP and T. Under
    # the pilot's collective and cyclic the open-loop helicopter amplifies them: 3e-3 ft/s,
    # 3e-5 rad, and alpha_TPP, now an output, within 0.007 deg.
    pitch_driven = kind == "pitch"
    np.testing.assert_allclose(forward.airspeed_ft_s, inverse.airspeed_ft_s, atol=5e-3 if pitch_driven else 2e-3)
    np.testing.assert_allclose(forward.gamma, inverse.gamma, atol=5e-5 if pitch_driven else 2e-5)
    np.testing.assert_allclose(DEG(forward.alpha_tpp), DEG(inverse.alpha_tpp), atol=0.01 if pitch_driven else 1e-7)
    if order >= 3:
        # The attitude, integrated from the moment, within 0.01 deg (0.006 at the start from trim).
        np.testing.assert_allclose(DEG(forward.pitch), DEG(inverse.pitch), atol=0.01)
    if order == 3:
        # The third order starts at its own moment balance, so q follows too. The fourth order's
        # 0.006 deg start from trim excites its lightly damped pitch oscillation: q there agrees
        # only within 4.7e-4 rad/s (alpha_TPP, T given) and 2.5e-4 rad/s (collective, cyclic).
        np.testing.assert_allclose(forward.pitch_rate, inverse.pitch_rate, atol=1e-4)
    if pitch_driven:
        # The controls flown are those given (the inner solve's tolerance).
        for name in ("collective", "cyclic"):
            np.testing.assert_allclose(forward[name], inverse[name], atol=1e-9, err_msg=name)


def test_pilot_controls_of_trim_hold_trim_and_more_collective_climbs(ac):
    # Under the pilot's controls the fourth order's trim is an equilibrium: the vector field
    # vanishes at the trim state with the trim's collective and cyclic held.
    params = P.load_trim_parameters("Bell206B")
    steady = P.trim(ac, qs.units.kt_to_ft_s(70.0), np.deg2rad(-4.0))
    model, times = P.FourthOrderModel(), jnp.array([0.0, 10.0])
    y = jnp.stack([steady.airspeed_ft_s, steady.gamma, 0.0, steady.pitch_attitude])
    field = eqx.filter_jit(model.vector_field)

    def rates(collective_change):
        collective = steady.collective + collective_change + 0 * times
        controls = P.PitchControls(times, collective, steady.cyclic_1s + 0 * times)
        return field(1.0, y, P.ForwardProblem(ac, params, controls, steady.gamma))

    np.testing.assert_allclose(rates(0.0), 0.0, atol=1e-9)
    # Half a degree more collective: more thrust, so the path curves upward at once, and the
    # tip-path plane, tilted further by the cyclic held, decelerates the aircraft.
    more = rates(np.deg2rad(0.5))
    assert float(more[1]) > 1e-3 and float(more[0]) < 0.0


def test_vector_fields_differentiate_through_their_inner_solves_like_finite_differences(ac):
    # The inner Newton solves carry implicit derivatives: d(dy/dt)/dy of the fourth order under
    # the pilot's controls and of the third order under alpha_TPP, gamma match central differences.
    params = P.load_trim_parameters("Bell206B")
    steady = P.trim(ac, qs.units.kt_to_ft_s(70.0), np.deg2rad(-4.0))
    times, flat = jnp.array([0.0, 10.0]), jnp.zeros(2)

    def fourth(y):
        controls = P.PitchControls(times, steady.collective + flat, steady.cyclic_1s + flat)
        return P.FourthOrderModel().vector_field(1.0, y, P.ForwardProblem(ac, params, controls, steady.gamma))

    def third(y):
        controls = P.PathControls(times, steady.alpha_tpp + flat, steady.gamma + flat, flat)
        return P.ThirdOrderModel().vector_field(1.0, y, P.ForwardProblem(ac, params, controls, steady.gamma))

    points = {
        fourth: jnp.stack([steady.airspeed_ft_s, steady.gamma, 0.02, steady.pitch_attitude + 0.01]),
        third: jnp.stack([steady.airspeed_ft_s, 0.02, steady.pitch_attitude + 0.01]),
    }
    for field, y in points.items():
        jacobian, compiled = jax.jit(jax.jacfwd(field))(y), jax.jit(field)
        for j in range(y.size):
            column = central_difference(lambda yj: compiled(y.at[j].set(yj)), y[j], step=1e-6)
            np.testing.assert_allclose(jacobian[:, j], column, rtol=1e-5, atol=1e-8, err_msg=f"{field.__name__} y[{j}]")


# --- the third order (eq 3.34) ----------------------------------------------------------------------


def test_third_order_is_nearly_the_fourth_on_the_slow_deceleration(slow, omega):
    third, fourth = slow[3], slow[4]
    # Its drag is the flat plate's at zero fuselage angle of attack plus the H-force (eq 3.14),
    # its angles small: alpha_TPP within 0.08 deg of the fourth order's, the attitude 0.04 deg.
    assert DEG(float(np.abs(third.alpha_tpp - fourth.alpha_tpp).max())) < 0.15
    assert DEG(float(np.abs(third.pitch - fourth.pitch).max())) < 0.15
    np.testing.assert_allclose(third.thrust_over_weight, 1.0, atol=1e-12)  # eq 3.27, gamma' = 0
    q = np.abs(third.pitch_rate.values) / omega
    assert q.max() < 4e-4
    np.testing.assert_allclose(third.pitch_rate, fourth.pitch_rate, atol=0.2 * float(np.abs(fourth.pitch_rate).max()))


def test_third_order_forces_are_uncoupled_from_the_pitch(ac, slow):
    # Eq 3.34: "the force balance equations are uncoupled from the pitching moment equation":
    # another stabilizer incidence moves the attitude, not alpha_TPP, the collective or the inflow.
    man = qs.trajectory.maneuver("slow-deceleration")
    params = P.load_trim_parameters("Bell206B")
    tilted = eqx.tree_at(lambda p: p.stabilizer_incidence, params, params.stabilizer_incidence + np.deg2rad(2.0))
    other = P.inverse_simulation(ac, man, 3, n=N, params=tilted)
    base = slow[3]
    np.testing.assert_allclose(other.alpha_tpp, base.alpha_tpp, atol=1e-12)
    np.testing.assert_allclose(other.inflow_ratio, base.inflow_ratio, atol=1e-12)
    assert DEG(float(np.abs(other.pitch - base.pitch).min())) > 0.1
    # The fourth order's forces do feel it, a little, through the fuselage angle of attack.
    fourth = P.inverse_simulation(ac, man, 4, n=N, params=tilted)
    assert float(np.abs(fourth.alpha_tpp - slow[4].alpha_tpp).max()) > 1e-6


def test_third_order_steady_alpha_is_eq_3_18_with_the_h_force_and_near_trim(slow):
    # At the steady ends of the maneuver (90 and 40 kt at -5 deg), alpha_TPP = -D_EFF/W - gamma
    # (eq 3.18, 3.14) lies within 0.1 deg of the Appendix-A trim's, which has the fuselage drag
    # at its angle of attack, the stabilizer and exact trigonometry (seed, section 3.3: "the
    # effects of these inclusions ... are usually negligible").
    third = slow[3]
    for end in (0, -1):
        assert DEG(abs(float(third.alpha_tpp[end] - third.trim_alpha_tpp[end]))) < 0.1
        assert DEG(abs(float(third.pitch[end] - third.trim_pitch[end]))) < 0.1


# --- the first order: closed forms ---------------------------------------------------------------------


def _first_order_problem(ac, alpha, gamma):
    controls = P.EffectiveControls(jnp.array([0.0, 1.0]), jnp.array([alpha, alpha]), jnp.ones(2))
    params = P.load_trim_parameters("Bell206B")
    return P.ForwardProblem(ac, params, controls, jnp.asarray(gamma))


def test_first_order_steady_state_is_eq_3_18_and_its_root_is_minus_dd_dv_over_m(ac):
    model, airspeed, gamma = P.FirstOrderModel(), 130.0, np.deg2rad(-4.0)
    rho, f, w = 0.002378, float(ac.flat_plate_area_ft2), float(ac.weight_lb)
    steady_alpha = -0.5 * rho * airspeed**2 * f / w - gamma  # eq 3.18
    problem = _first_order_problem(ac, steady_alpha, gamma)
    y = jnp.array([airspeed])
    assert abs(float(model.vector_field(0.5, y, problem)[0])) < 1e-12
    # Eq 3.16: linearised, one well-damped root -(dD/dV) / m = -rho V f g / W.
    jacobian = jax.jacfwd(model.vector_field, argnums=1)(0.5, y, problem)
    np.testing.assert_allclose(jacobian, [[-rho * airspeed * f * G / w]], rtol=1e-12)
    # The inverse at steady flight gives eq 3.18 too.
    zero = jnp.zeros(2)
    kinematics = P.ManeuverKinematics(jnp.array([0.0, 1.0]), zero + airspeed, zero, zero, zero + gamma, zero)
    np.testing.assert_allclose(model.inverse(ac, None, kinematics).alpha_tpp, steady_alpha, rtol=1e-12)


# --- the rotor's response to pitch rate -------------------------------------------------------------------


def test_pitch_rate_increments_hold_thrust_and_balance_the_gyroscopic_flap_moment(ac):
    params = P.load_trim_parameters("Bell206B")
    rotor = _trim._blade_element_rotor(ac, params)
    mu, inflow, collective, qbar = 0.15, 0.012, 0.12, 3e-3
    d_collective, d_cyclic = P.pitch_rate_control_increments(rotor, mu, qbar)
    cyclic = be.tpp_longitudinal_cyclic(rotor, mu, inflow, collective)
    before = be.thrust_coefficient(rotor, mu, inflow, collective, cyclic)
    after = be.thrust_coefficient(rotor, mu, inflow, collective + d_collective, cyclic + d_cyclic)
    np.testing.assert_allclose(after, before, rtol=1e-13)
    # <int r f_z sin psi dr> = D (theta_1s - theta_1s,TPP(theta_0)) must equal 2 qbar / gamma.
    i1, i3 = (be.span_integral(k, rotor.root_cutout, rotor.tip_loss) for k in (1, 3))
    flap_moment = (0.5 * i3 + 0.375 * mu**2 * i1) * (
        cyclic + d_cyclic - be.tpp_longitudinal_cyclic(rotor, mu, inflow, collective + d_collective)
    )
    np.testing.assert_allclose(flap_moment, 2 * qbar / rotor.lock_number, rtol=1e-12)
    # Johnson's 16 qbar / gamma, near enough (root cut-out, tip loss and mu change it).
    assert 14.0 < float(d_cyclic) * float(rotor.lock_number) / qbar < 22.0


# --- gradients --------------------------------------------------------------------------------------------


def test_inverse_simulation_gradient_with_respect_to_peak_deceleration_matches_finite_differences(ac):
    base = qs.trajectory.maneuver("slow-deceleration")
    times = base.times(n=N)
    params = P.load_trim_parameters("Bell206B")

    def collective_at_peak(accel_max):
        man = qs.trajectory.maneuver(
            "slow-deceleration", accel_max=accel_max, t_start=base.t_start, t_end=base.t_end
        )
        kinematics = P.ManeuverKinematics.from_maneuver(man, times)
        return P.SecondOrderModel().inverse(ac, params, kinematics).collective[N // 2]

    accel = base.accel_max
    np.testing.assert_allclose(
        jax.grad(collective_at_peak)(accel), central_difference(collective_at_peak, float(accel), 1e-5), rtol=1e-7
    )


# --- refusals -----------------------------------------------------------------------------------------------


def test_bad_requests_are_refused_with_a_message(ac, slow):
    man = qs.trajectory.maneuver("slow-deceleration")
    with pytest.raises(ValueError, match=r"order = 5 is not one of \[1, 2, 3, 4\]"):
        P.inverse_simulation(ac, man, 5)
    with pytest.raises(ValueError, match="beyond the quasi-static bounds.*allow_beyond_quasi_static"):
        P.inverse_simulation(ac, qs.trajectory.maneuver("extreme-quick-stop"), 2)
    with pytest.raises(ValueError, match="airspeed_ft_s = .* outside the valid range"):
        P.inverse_simulation(ac, qs.trajectory.maneuver("slow-deceleration", v0=320.0), 2)
    with pytest.raises(ValueError, match="at least 2"):
        P.inverse_simulation(ac, man, 2, n=1)
    start = P.trim(ac, float(slow[2].airspeed_ft_s[0]), float(slow[2].gamma[0]))
    with pytest.raises(ValueError, match="lacks \\['thrust_over_weight'\\]"):
        P.time_integration(ac, slow[2].drop_vars("thrust_over_weight"), 2, initial_trim=start)
    with pytest.raises(ValueError, match="lacks \\['cyclic'\\]"):
        P.time_integration(ac, slow[4].drop_vars("cyclic"), 4, initial_trim=start, control_kind="pitch")
    with pytest.raises(ValueError, match=r"SecondOrderModel \(order 2\) is not driven by 'pitch' controls"):
        P.time_integration(ac, slow[4], 2, initial_trim=start, control_kind="pitch")
    with pytest.raises(ValueError, match=r"ThirdOrderModel \(order 3\) is not driven by 'effective'"):
        P.time_integration(ac, P.EffectiveControls(*(jnp.asarray(slow[2][v].values) for v in
                                                     ("time", "alpha_tpp", "thrust_over_weight"))), 3,
                           initial_trim=start)
    with pytest.raises(ValueError, match="control_kind = 'wind' is not one of"):
        P.time_integration(ac, slow[4], 4, initial_trim=start, control_kind="wind")
    with pytest.raises(ValueError, match="t \\(within the controls' times\\) = .* outside the valid range"):
        P.time_integration(ac, slow[2], 2, initial_trim=start, t=[0.0, 100.0])
    with pytest.raises(ValueError, match="no trim parameters for 'AH-1'"):
        P.inverse_simulation(qs.aircraft.load("AH-1"), man, 2)


def test_results_are_labelled(slow):
    out = slow[4]
    assert out.attrs["model"] == "FourthOrderModel" and out.attrs["maneuver"] == "slow-deceleration"
    for name in ("alpha_tpp", "collective", "cyclic", "pitch", "pitch_rate", "tpp_pitch_rate", "beta_1c",
                 "inflow_ratio", "effective_inflow_angle", "mu", "pitch_rate_estimate", "trim_pitch", "x_ft"):
        assert out[name].attrs["units"] and out[name].dims == ("time",), name
    np.testing.assert_allclose(out.time.diff("time"), float(out.attrs["dt_s"]), rtol=1e-12)
    # "trim_*" is steady flight at the same (V, gamma), as `trim` gives it.
    steady = P.trim(qs.aircraft.load("Bell206B"), float(out.airspeed_ft_s[0]), float(out.gamma[0]))
    np.testing.assert_allclose(out.trim_pitch[0], steady.pitch_attitude, rtol=1e-10)
    np.testing.assert_allclose(out.trim_collective[0], steady.collective, rtol=1e-10)
