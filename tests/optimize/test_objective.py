"""The Appendix-D objective F (eq D.8): closed forms, quadrature convergence, the quasi-static state, gradients."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs

opt = qs.optimize
LN10 = math.log(10.0)


def _flat_model(level_db=100.0, z_o=500.0):
    """SPL_av = level - 20 log10(z / z_o): no dependence on mu or alpha_TPP."""
    mu = np.linspace(0.06, 0.26, 5)
    return opt.SemiEmpiricalModel(mu, np.full(5, level_db), np.zeros(5), np.zeros(5), np.zeros(5), [-20.0 / LN10],
                                  reference_height_ft=z_o, aircraft_name="AH-1")


def test_a_straight_constant_speed_descent_has_the_closed_form_exposure(ac):
    # int 10^(SPL/10) dt = 10^(L/10) z_o^2 / V int ds / z^2 = 10^(L/10) z_o^2 s / (V z_a z_b) along a straight line.
    v, s_total = 118.0, math.hypot(20000.0, 950.0)
    wp = opt.straight_waypoints((20000.0, 0.0), (1000.0, 50.0), (v, v), 3)
    f = opt.semi_empirical_objective(_flat_model(), ac, wp, n_quadrature=64)
    expected = 100.0 + 10.0 * math.log10(500.0**2 * s_total / (v * 1000.0 * 50.0))
    np.testing.assert_allclose(f, expected, atol=1e-9)


def test_level_flight_adds_ten_log_of_its_duration(ac):
    wp = opt.Waypoints([30000.0, 0.0], [500.0, 500.0], [100.0, 100.0])
    np.testing.assert_allclose(opt.semi_empirical_objective(_flat_model(), ac, wp), 100.0 + 10.0 * math.log10(300.0),
                               atol=1e-10)


def test_the_quadrature_converges(ac, known_model):
    # A steep decelerating descent to 50 ft: the integrand grows ~1/z^2 toward its end.
    wp = opt.Waypoints([50000.0, 20000.0, 9000.0, 0.0], [1000.0, 1500.0, 600.0, 50.0], [150.0, 130.0, 120.0, 100.0])
    ref = opt.semi_empirical_objective(known_model, ac, wp, n_quadrature=512)
    errors = [abs(float(opt.semi_empirical_objective(known_model, ac, wp, n_quadrature=n) - ref)) for n in (4, 8, 16, 32)]
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-4  # dB, at the default 32 nodes


def test_each_node_flies_the_quasi_static_state_of_its_segment(ac, known_model):
    # One node per segment: F is the model at the segment's middle (z, V) and the state quasi_static gives
    # for the segment's gamma, dV/dt and flat plate area, times the segment's path length over that speed.
    wp = opt.Waypoints([12000.0, 0.0], [1000.0, 300.0], [160.0, 110.0], flat_plate_area_ft2=[30.0])
    v_mid = math.sqrt(0.5 * (160.0**2 + 110.0**2))
    state = qs.performance.quasi_static(ac, v_mid, wp.gamma[0], wp.accel_ft_s2[0], 30.0)
    expected = known_model(650.0, state.mu, state.alpha_tpp) + 10.0 * math.log10(float(wp.path_length_ft[0]) / v_mid)
    np.testing.assert_allclose(opt.semi_empirical_objective(known_model, ac, wp, n_quadrature=1), expected, atol=1e-10)


def test_segment_contributions_sum_in_energy_to_f(ac, known_model):
    wp = opt.Waypoints([50000.0, 20000.0, 0.0], [1000.0, 1500.0, 50.0], [118.0, 118.0, 118.0])
    objective = opt.SemiEmpiricalObjective(known_model, ac)
    parts = objective.contributions(wp)
    np.testing.assert_allclose(10.0 * np.log10(np.sum(10.0 ** (np.asarray(parts) / 10.0))), objective(wp), atol=1e-10)


def test_gradient_matches_central_differences(ac, known_model):
    wp = opt.Waypoints([30000.0, 14000.0, 6000.0, 0.0], [1000.0, 1300.0, 500.0, 80.0], [150.0, 135.0, 120.0, 100.0],
                       flat_plate_area_ft2=[20.0, 25.0, 30.0])
    objective = opt.SemiEmpiricalObjective(known_model, ac)
    grad = jax.grad(objective)(wp)
    f = eqx.filter_jit(objective)
    for field, step in (("x_ft", 1.0), ("z_ft", 0.1), ("airspeed_ft_s", 1e-3), ("flat_plate_area_ft2", 1e-3)):
        values = np.asarray(getattr(wp, field))
        for i in range(values.size):
            def moved(delta):
                shifted = values.copy()
                shifted[i] += delta
                return eqx.tree_at(lambda w: getattr(w, field), wp, jnp.asarray(shifted))
            fd = (f(moved(step)) - f(moved(-step))) / (2.0 * step)
            np.testing.assert_allclose(getattr(grad, field)[i], fd, rtol=1e-5, atol=1e-9, err_msg=f"{field}[{i}]")


def test_a_batch_of_trajectories_equals_each_alone_and_jit_changes_nothing(ac, known_model):
    a = opt.Waypoints([50000.0, 20000.0, 0.0], [1000.0, 1500.0, 50.0], [118.0, 118.0, 118.0])
    b = opt.Waypoints([50000.0, 30000.0, 0.0], [1000.0, 300.0, 50.0], [150.0, 118.0, 100.0])
    both = jax.tree.map(lambda p, q: jnp.stack([p, q]), a, b)
    objective = opt.SemiEmpiricalObjective(known_model, ac)
    f_both = objective(both)
    np.testing.assert_allclose(f_both, [objective(a), objective(b)], rtol=1e-14)
    np.testing.assert_allclose(eqx.filter_jit(objective)(a), objective(a), rtol=1e-13)


def test_an_aircraft_other_than_the_models_is_refused(known_model):
    wp = opt.straight_waypoints((1000.0, 0.0), (100.0, 50.0), (100.0, 100.0), 1)
    with pytest.raises(ValueError, match="ac.name = 'UH-60'"):
        opt.semi_empirical_objective(known_model, qs.aircraft.load("UH-60"), wp)
    with pytest.raises(ValueError, match="n_quadrature = 0"):
        opt.semi_empirical_objective(known_model, qs.aircraft.load("AH-1"), wp, n_quadrature=0)
