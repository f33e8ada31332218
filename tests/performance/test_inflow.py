"""Facts about the rotor inflow models of section 2.1 (eq 2.6, 2.7, 2.9-2.13)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

from qsam_jax import performance as perf
from qsam_jax import units
from tests.helpers import assert_grad_matches_fd

RHO = units.AIR_DENSITY_SLUG_FT3
AREA = np.pi * 22.0**2  # AH-1 disk (Table 5.1)
THRUST = 10600.0
VH2 = THRUST / (2 * RHO * AREA)  # hover v_h^2, ~1466 (ft/s)^2
VH = np.sqrt(VH2)


def residual(lam, v, alpha):
    """eq 2.7 written as f(lambda) = 0."""
    return lam - v * np.sin(alpha) + VH2 / np.sqrt((v * np.cos(alpha)) ** 2 + lam**2)


def test_momentum_inflow_solves_eq_2_7_across_climb_level_and_descent():
    v = jnp.linspace(20.0, 250.0, 24)[:, None]
    alpha = jnp.deg2rad(jnp.linspace(-12.0, 15.0, 28))[None, :]
    lam = perf.momentum_inflow(v, alpha, THRUST, AREA, RHO)
    assert lam.shape == (24, 28)
    res = residual(np.asarray(lam), np.asarray(v), np.asarray(alpha))
    np.testing.assert_allclose(res, 0.0, atol=1e-10)


def test_momentum_root_is_unique_above_the_stated_edgewise_speed():
    # The docstring's claim: f is increasing for V cos(alpha) > sqrt(2 / 3 sqrt 3) v_h = 0.6204 v_h, so the root is unique.
    lam = np.linspace(-5 * VH, 5 * VH, 200001)
    for v, alpha_deg in [(0.621 * VH / np.cos(np.deg2rad(20)), 20.0), (0.7 * VH, 0.0), (3 * VH, 10.0)]:
        f = residual(lam, v, np.deg2rad(alpha_deg))
        assert np.all(np.diff(f) > 0)
    # ... and just below that speed it is not (two up-flow roots can exist in steep slow descent)
    f = residual(lam, 0.6 * VH, 0.0)
    assert np.any(np.diff(f) < 0)


def test_inflow_tends_to_the_hover_value_at_low_speed():
    lam = perf.momentum_inflow(1e-3, 0.0, THRUST, AREA, RHO)
    np.testing.assert_allclose(lam, -VH, rtol=1e-9)


def test_induced_velocity_tends_to_glauert_at_high_speed():
    # v_I -> T / (2 rho A V) with relative error O((v_h / V)^4) at alpha = 0.
    v = 400.0
    lam = perf.momentum_inflow(v, 0.0, THRUST, AREA, RHO)
    v_i = perf.induced_velocity(lam, v, 0.0)
    np.testing.assert_allclose(v_i, VH2 / v, rtol=2 * (VH / v) ** 4)


def test_level_induced_velocity_is_the_momentum_solution_at_zero_alpha():
    v = jnp.linspace(30.0, 200.0, 12)
    exact = perf.induced_velocity(perf.momentum_inflow(v, 0.0, THRUST, AREA, RHO), v, 0.0)
    # eq 2.12 with (T/A)/rho under the root: sqrt((sqrt(V^4 + 4 v_h^4) - V^2) / 2); the seed
    # prints (T/A)/(2 rho), which would give about half (6.10 instead of 12.15 ft/s at 120 ft/s).
    closed = np.sqrt((np.sqrt(np.asarray(v) ** 4 + 4 * VH2**2) - np.asarray(v) ** 2) / 2)
    np.testing.assert_allclose(perf.level_induced_velocity(v, VH2), closed, rtol=1e-9)
    np.testing.assert_allclose(exact, closed, rtol=1e-9)


@pytest.mark.parametrize("v", [60.0, 120.0, 160.0])
def test_inflow_factor_is_the_alpha_derivative_of_the_momentum_solution(v):
    k = 0.6

    def v_i(alpha):
        return perf.induced_velocity(perf.momentum_inflow(v, alpha, THRUST, AREA, RHO), v, alpha)

    h = 1e-6
    dv_dalpha = (v_i(h) - v_i(-h)) / (2 * h)
    np.testing.assert_allclose(perf.inflow_factor(v, VH2, k), 1 - k / v * dv_dalpha, rtol=1e-7)


@pytest.mark.parametrize("v", [90.0, 120.0, 160.0])
def test_linearised_zero_effective_inflow_alpha_matches_the_exact_root(v):
    k = 0.6

    def lam_eff(alpha):
        lam = float(perf.momentum_inflow(v, alpha, THRUST, AREA, RHO))
        return float(perf.effective_inflow(perf.induced_velocity(lam, v, alpha), v, alpha, k))

    exact = brentq(lam_eff, -0.2, 0.3, xtol=1e-14)
    lin = float(perf.zero_effective_inflow_alpha_linearised(v, VH2, k))
    # The linearisation error is O(alpha^2) (eq 2.12): a few hundredths of a degree here.
    assert abs(lin - exact) < 0.5 * exact**2 + 1e-6


MU = np.array([0.04, 0.08, 0.12, 0.165, 0.25, 0.35])
C_T = 0.0054  # AH-1, Table 5.1


@pytest.mark.parametrize("k", [0.6, 0.7, 1.0, 1.3])
def test_zero_effective_inflow_alpha_zeroes_eq_2_11_with_the_momentum_inflow(k):
    # The closed form against eq 2.7 solved numerically (bisection) at the angle it gives:
    # lambda' = -k v_I + V sin(alpha_TPP) = 0, with V = mu Omega R / cos(alpha_TPP) (eq 2.22).
    tip_speed = 747.0
    alpha = np.asarray(perf.zero_effective_inflow_alpha(MU, C_T, k))
    v = MU * tip_speed / np.cos(alpha)
    thrust = C_T * RHO * AREA * tip_speed**2
    v_i = perf.induced_velocity(perf.momentum_inflow(v, alpha, thrust, AREA, RHO), v, alpha)
    np.testing.assert_allclose(perf.effective_inflow(v_i, v, alpha, k) / tip_speed, 0.0, atol=1e-14)
    assert np.all((alpha > 0) & (alpha < np.pi / 2)) and np.all(np.diff(alpha) < 0)  # lower as mu rises


def test_zero_effective_inflow_alpha_with_uniform_inflow_is_glauert():
    # k = 1: lambda' = lambda = 0, so v_I = v_h^2 / (V cos alpha) = (C_T / 2 mu) Omega R and
    # tan(alpha_TPP) = C_T / (2 mu^2).
    np.testing.assert_allclose(perf.zero_effective_inflow_alpha(MU, C_T, 1.0), np.arctan(C_T / (2 * MU**2)), rtol=1e-14)


def test_zero_effective_inflow_alpha_tends_to_the_linearised_root_at_high_speed():
    # Eq 2.12-2.13 linearise about alpha = 0 (mu = V): the two differ by O(alpha^2).
    k, tip_speed = 0.6, 747.0
    vh2 = C_T * tip_speed**2 / 2
    exact = np.asarray(perf.zero_effective_inflow_alpha(MU, C_T, k))
    lin = np.asarray(perf.zero_effective_inflow_alpha_linearised(MU * tip_speed, vh2, k))
    fast = MU >= 0.12
    assert np.all(np.abs(lin - exact)[fast] < 0.5 * exact[fast] ** 2)


@pytest.mark.parametrize("argnum", [0, 1, 2])
def test_zero_effective_inflow_alpha_gradients_match_finite_differences(argnum):
    x0 = [0.12, C_T, 0.6]

    def fn(x):
        args = list(x0)
        args[argnum] = x
        return perf.zero_effective_inflow_alpha(*args)

    assert_grad_matches_fd(fn, jnp.asarray(x0[argnum]), rtol=1e-7)


def test_zero_effective_inflow_alpha_refuses_what_has_no_forward_flight():
    for args, name in [((0.0, C_T, 0.6), "mu"), ((0.1, -C_T, 0.6), "thrust_coefficient"), ((0.1, C_T, 0.0), "k")]:
        with pytest.raises(ValueError, match=name):
            perf.zero_effective_inflow_alpha(*args)
    with pytest.raises(Exception, match="mu"):
        jax.block_until_ready(jax.jit(perf.zero_effective_inflow_alpha)(jnp.asarray(np.nan), C_T, 0.6))


def test_wake_skew_is_zero_in_hover_right_angle_for_zero_inflow_and_obtuse_in_upflow():
    assert float(perf.wake_skew_angle(-VH, 0.0, 0.0)) == pytest.approx(0.0)
    assert float(perf.wake_skew_angle(0.0, 100.0, 0.0)) == pytest.approx(np.pi / 2)
    assert float(perf.wake_skew_angle(+2.0, 100.0, 0.05)) > np.pi / 2
    # eq 2.9: chi' = chi - pi/2 = atan(lambda / V cos(alpha))
    lam, v, a = -3.0, 120.0, 0.02
    np.testing.assert_allclose(
        perf.inflow_angle(lam, v, a), perf.wake_skew_angle(lam, v, a) - np.pi / 2, atol=1e-14
    )


def test_beddoes_inflow_is_largest_aft_smallest_at_the_sides_and_averages_in_closed_form():
    v_i, chi = 10.0, np.deg2rad(80.0)
    e = abs(chi) / 2  # the modified (Leishman) wake factor
    np.testing.assert_allclose(perf.beddoes_induced_velocity(v_i, chi, 0.0), v_i * (1 + e))
    np.testing.assert_allclose(perf.beddoes_induced_velocity(v_i, chi, np.pi), v_i * (1 - e))
    np.testing.assert_allclose(perf.beddoes_induced_velocity(v_i, chi, np.pi / 2), v_i * (1 - e))
    psi = jnp.linspace(0.0, 2 * np.pi, 4097)[:-1]
    mean = jnp.mean(perf.beddoes_induced_velocity(v_i, chi, psi))
    # <cos psi> = 0, <|sin psi|^3> = 4 / (3 pi)
    np.testing.assert_allclose(mean, v_i * (1 - e * 4 / (3 * np.pi)), rtol=1e-10)


def test_effective_inflow_with_k_one_is_the_momentum_inflow():
    v, alpha = 120.0, 0.03
    lam = perf.momentum_inflow(v, alpha, THRUST, AREA, RHO)
    v_i = perf.induced_velocity(lam, v, alpha)
    np.testing.assert_allclose(perf.effective_inflow(v_i, v, alpha, 1.0), lam, rtol=1e-12)


@pytest.mark.parametrize("argnum", [0, 1, 2])
def test_momentum_inflow_gradients_match_finite_differences(argnum):
    x0 = [123.0, 0.04, THRUST]

    def fn(x):
        args = list(x0)
        args[argnum] = x
        return perf.momentum_inflow(args[0], args[1], args[2], AREA, RHO)

    assert_grad_matches_fd(fn, jnp.asarray(x0[argnum]), rtol=1e-6, step=1e-7)


def test_momentum_inflow_is_jit_and_vmap_invariant_and_float32_close():
    v = jnp.linspace(40.0, 200.0, 9)
    ref = perf.momentum_inflow(v, 0.05, THRUST, AREA, RHO)
    jitted = jax.jit(perf.momentum_inflow)(v, 0.05, THRUST, AREA, RHO)
    mapped = jax.vmap(lambda x: perf.momentum_inflow(x, 0.05, THRUST, AREA, RHO))(v)
    np.testing.assert_allclose(jitted, ref, rtol=1e-14)
    np.testing.assert_allclose(mapped, ref, rtol=1e-14)
    f32 = perf.momentum_inflow(v.astype(jnp.float32), jnp.float32(0.05), jnp.float32(THRUST), jnp.float32(AREA), jnp.float32(RHO))
    assert f32.dtype == jnp.float32
    np.testing.assert_allclose(f32, ref, rtol=2e-5)
