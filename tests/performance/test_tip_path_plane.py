"""Facts about the longitudinal force balances of section 3.2 (eq 3.9-3.10, 3.13, 3.20-3.23, 3.27)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax import performance as perf
from qsam_jax import units
from tests.helpers import assert_grad_matches_fd

G = units.GRAVITY_FT_S2


def test_drag_over_weight_is_the_flat_plate_closed_form():
    # eq 3.13 for the AH-1 at 73 kt: 0.5 * 0.002378 * (73 * 1.68781)^2 * 14 / 10600 = 0.02384
    v = units.kt_to_ft_s(73.0)
    np.testing.assert_allclose(perf.drag_over_weight(v, 14.0, 10600.0, 0.002378), 0.5 * 0.002378 * v**2 * 14 / 10600)
    assert float(perf.drag_over_weight(v, 14.0, 10600.0, 0.002378)) == pytest.approx(0.02384, abs=1e-5)


@pytest.mark.parametrize("gamma_deg, accel_g, gamma_rate", [(0.0, 0.0, 0.0), (-6.0, -0.05, 0.0), (-9.0, 0.08, 0.01), (5.0, -0.1, -0.02)])
def test_exact_form_satisfies_both_force_balances(gamma_deg, accel_g, gamma_rate):
    dw, v = 0.03, 130.0
    gamma, accel = np.deg2rad(gamma_deg), accel_g * G
    alpha, tw = perf.tip_path_plane_exact(dw, gamma, accel, v, gamma_rate)
    # eq 3.9 and 3.10 (phi_TPP = 0, L_EFF = 0)
    np.testing.assert_allclose(np.sin(alpha), (-dw - np.sin(gamma) - accel / G) / tw, atol=1e-15)
    np.testing.assert_allclose(tw, (np.cos(gamma) + v * gamma_rate / G) / np.cos(alpha), rtol=1e-14)


def test_small_angle_form_agrees_with_exact_to_second_order():
    dw, v = 0.024, 123.0
    for gamma_deg in (-9.0, -6.0, -3.0, 0.0, 3.0):
        for accel_g in (-0.1, -0.05, 0.0, 0.05):
            gamma, accel = np.deg2rad(gamma_deg), accel_g * G
            a_exact, tw_exact = perf.tip_path_plane_exact(dw, gamma, accel, v)
            a_small, tw_small = perf.tip_path_plane_small_angle(dw, gamma, accel, v)
            size = abs(gamma) + abs(float(a_small))
            assert abs(float(a_exact - a_small)) < size**2
            assert abs(float(tw_exact - tw_small)) < size**2


def test_alpha_falls_one_for_one_with_flight_path_angle():
    # eq 4.1 / 3.19: d alpha_TPP / d gamma = -1 (small-angle form, drag independent of gamma)
    a1, _ = perf.tip_path_plane_small_angle(0.02, -0.10, 0.0, 120.0)
    a2, _ = perf.tip_path_plane_small_angle(0.02, +0.11, 0.0, 120.0)
    np.testing.assert_allclose((a2 - a1) / 0.21, -1.0, rtol=1e-12)


def test_deceleration_in_g_is_descent_in_radians():
    # eq 3.20 / 3.21: (gamma, dV/dt) and (gamma + dV/dt / g, 0) give the same alpha_TPP
    gamma, accel = np.deg2rad(-6.0), -0.05 * G
    a_decel, _ = perf.tip_path_plane_small_angle(0.02, gamma, accel, 120.0)
    a_equiv, _ = perf.tip_path_plane_small_angle(0.02, perf.effective_flight_path_angle(gamma, accel), 0.0, 120.0)
    np.testing.assert_allclose(a_decel, a_equiv, rtol=1e-14)


def test_normal_acceleration_scales_thrust_as_eq_3_27():
    v, gamma_rate = 118.0, 0.0136  # about 0.05 g normal acceleration
    _, tw = perf.tip_path_plane_small_angle(0.02, 0.0, 0.0, v, gamma_rate)
    np.testing.assert_allclose(tw, 1 + v * gamma_rate / G)


def test_tip_path_plane_attitude_is_independent_of_glide_slope():
    # eq 3.22: theta_TPP = alpha_TPP + gamma = -D/W - (dV/dt)/g, whatever gamma is
    dw, accel = 0.02, -0.05 * G
    theta = [
        perf.tip_path_plane_pitch_attitude(perf.tip_path_plane_small_angle(dw, g, accel, 120.0)[0], g)
        for g in np.deg2rad([-9.0, -6.0, 0.0])
    ]
    np.testing.assert_allclose(theta, -dw - accel / G, rtol=1e-13)


def test_tip_path_plane_pitch_rate_is_the_time_derivative_of_its_attitude():
    # eq 3.23 against d/dt of eq 3.22 along V(t) = V0 + a t + j t^2 / 2 at constant gamma
    f, w, rho, v0, a, j = 14.0, 10600.0, 0.002378, 130.0, -1.0, 0.2

    def theta(t):
        v = v0 + a * t + 0.5 * j * t**2
        accel = a + j * t
        return -perf.drag_over_weight(v, f, w, rho) - accel / G

    h = 1e-4
    numeric = (theta(h) - theta(-h)) / (2 * h)
    dalpha_level_dv = -rho * v0 * f / w
    np.testing.assert_allclose(perf.tip_path_plane_pitch_rate(dalpha_level_dv, a, j), numeric, rtol=1e-7)


def test_rate_of_sink_is_positive_in_descent():
    # 700 ft/min (the seed's P_av ridge) at 73 kt is a -5.4 deg path: 60 V sin(5.4 deg)
    v = units.kt_to_ft_s(73.0)
    gamma = -np.arcsin(700.0 / 60.0 / v)
    np.testing.assert_allclose(perf.rate_of_sink_ft_min(v, gamma), 700.0, rtol=1e-13)
    assert float(jnp.rad2deg(gamma)) == pytest.approx(-5.43, abs=0.01)


# --- eq 5.1 inverted: the flight path angle of the steady state at (mu, alpha_TPP) -----------------

TIP_SPEED, FLAT_PLATE, WEIGHT, RHO = 747.0, 14.0, 10600.0, units.AIR_DENSITY_SLUG_FT3  # AH-1, Table 5.1
K_D = RHO * TIP_SPEED**2 * FLAT_PLATE / (2 * WEIGHT)  # eq 5.1's k_d = rho (Omega R)^2 f / (2 W)


@pytest.mark.parametrize("v", [60.0, 123.0, 200.0])
@pytest.mark.parametrize("gamma_deg", [-9.0, -6.0, 0.0, 3.0])
def test_flight_path_angle_inverts_the_force_balances_in_both_forms(v, gamma_deg):
    gamma = np.deg2rad(gamma_deg)
    dw = perf.drag_over_weight(v, FLAT_PLATE, WEIGHT, RHO)  # k_d (V / Omega R)^2
    # Small angles: eq 5.1 / 3.20 at T = W, mu = V / (Omega R).
    alpha, _ = perf.tip_path_plane_small_angle(dw, gamma, 0.0, v)
    np.testing.assert_allclose(perf.flight_path_angle(alpha, v / TIP_SPEED, K_D), gamma, rtol=1e-12, atol=1e-15)
    # Exact: eq 3.9-3.10 solved for alpha_TPP, mu = V cos(alpha_TPP) / (Omega R) (eq 2.22).
    alpha, _ = perf.tip_path_plane_exact(dw, gamma, 0.0, v)
    mu = v * np.cos(alpha) / TIP_SPEED
    np.testing.assert_allclose(perf.flight_path_angle(alpha, mu, K_D, "exact"), gamma, rtol=1e-12, atol=1e-15)


def test_ah1_level_flight_at_73_kt_is_alpha_minus_1_37_deg():
    # Section 5.1.2: the AH-1 flies level at 73 kt (mu = 0.165) at alpha_TPP = -1.37 deg.
    ac = qs.aircraft.load("AH-1")
    k_d = float(RHO * ac.tip_speed_ft_s**2 * ac.flat_plate_area_ft2 / (2 * ac.weight_lb))
    gamma = perf.flight_path_angle(np.deg2rad(-1.37), 0.165, k_d)
    np.testing.assert_allclose(gamma, 0.0, atol=np.deg2rad(0.01))


@pytest.mark.parametrize("form", ["small-angle", "exact"])
@pytest.mark.parametrize("argnum", [0, 1, 2])
def test_flight_path_angle_gradients_match_finite_differences(form, argnum):
    x0 = [np.deg2rad(3.0), 0.2, K_D]

    def fn(x):
        args = list(x0)
        args[argnum] = x
        return perf.flight_path_angle(*args, form)

    assert_grad_matches_fd(fn, jnp.asarray(x0[argnum]), rtol=1e-7)


def test_flight_path_angle_is_jit_and_vmap_invariant_and_refuses_bad_input():
    alpha, mu = jnp.deg2rad(jnp.linspace(-4.0, 8.0, 7)), jnp.linspace(0.05, 0.3, 7)
    ref = perf.flight_path_angle(alpha, mu, K_D, "exact")
    np.testing.assert_allclose(jax.jit(perf.flight_path_angle, static_argnums=3)(alpha, mu, K_D, "exact"), ref, rtol=1e-15)
    np.testing.assert_allclose(jax.vmap(lambda a, m: perf.flight_path_angle(a, m, K_D, "exact"))(alpha, mu), ref, rtol=1e-15)
    with pytest.raises(ValueError, match="form"):
        perf.flight_path_angle(0.0, 0.1, K_D, "small")
    # More drag than weight has no steady flight: refused, now and at run time under jit.
    with pytest.raises(ValueError, match="D/W"):
        perf.flight_path_angle(0.0, 3.0, K_D, "exact")
    with pytest.raises(Exception, match="D/W"):
        jax.block_until_ready(jax.jit(lambda m: perf.flight_path_angle(0.0, m, K_D, "exact"))(jnp.asarray(3.0)))

