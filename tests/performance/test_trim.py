"""Facts about the Appendix-A longitudinal trim of the Bell 206B (and its closed forms).

Seed numbers (reference/qsam-dissertation.txt): Table A.1 (W = 3200 lb, C_w = 0.0033,
f_o = 6.5 ft^2), the trends of Fig. A.1 described in Appendix A, section 4.1.1 (alpha_TPP
equals -D/T, T = W costs under 0.1 deg; D_F,0 / W within 1 deg), eq 4.1 (alpha_TPP changes by
-Delta gamma within 0.5 deg over 12 deg) and the effect of rotor downwash on the stabilizer
(about 1 deg on pitch attitude, cyclic and flapping, small on alpha_TPP, C_T, collective and
inflow). Closed forms are Johnson's (Helicopter Theory, ch. 2 and 5) and are checked against
quadrature of the blade-element integrands.
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.performance import _rotor_blade_element as be
from tests.helpers import central_difference

KT = qs.units.kt_to_ft_s
DEG = np.deg2rad
RHO = 0.002378
SPEEDS_KT = np.arange(40.0, 101.0, 10.0)
GAMMAS_DEG = np.array([0.0, -6.0, -12.0])


@pytest.fixture(scope="module")
def ac():
    return qs.aircraft.load("Bell206B")


@pytest.fixture(scope="module")
def params():
    return qs.performance.load_trim_parameters("Bell206B")


@pytest.fixture(scope="module")
def sweep(ac):
    """One batch over V x gamma, shape (7, 3): every test below reads it instead of re-solving."""
    return qs.performance.trim(ac, KT(SPEEDS_KT)[:, None], DEG(GAMMAS_DEG)[None, :])


def _level(state):
    return jax.tree.map(lambda leaf: np.asarray(leaf[:, 0]), state)


# --- data ---------------------------------------------------------------------------------------


def test_trim_parameters_carry_their_sources(params):
    assert qs.performance.available_trim_parameters() == ("Bell206B",)
    assert float(params.tip_loss) == 0.97 and "Section 3.4" in params.source_of("tip_loss")
    assert float(params.twist) == pytest.approx(DEG(-10.0))
    assert params.source_of("twist").startswith("-10.0 deg: assumed")
    assert float(params.shaft_tilt) < 0  # forward tilt in the seed's theta_S (positive aft)
    assert params.coning == "precone"
    for field in dataclasses.fields(params):
        if field.name not in ("name", "coning", "sources"):
            assert params.source_of(field.name) != "not recorded", field.name


def test_trim_file_with_a_hinge_offset_or_an_unknown_key_is_refused(tmp_path):
    text = (qs.performance._trim_parameters._built_in_trim_files()["Bell206B"]).read_text()
    offset = tmp_path / "offset.toml"
    offset.write_text(text.replace('[rotor.hinge_offset]\nvalue = 0.0', '[rotor.hinge_offset]\nvalue = 0.05'))
    with pytest.raises(ValueError, match="rotor.hinge_offset"):
        qs.performance.load_trim_parameters(offset)
    typo = tmp_path / "typo.toml"
    typo.write_text(text + '\n[stabilizer.arms]\nvalue = 12.6\nunit = "ft"\nsource = "a typo"\n')
    with pytest.raises(ValueError, match="unknown key.*'arms'"):
        qs.performance.load_trim_parameters(typo)
    with pytest.raises(ValueError, match="no trim parameters for 'AH-1'"):
        qs.performance.trim(qs.aircraft.load("AH-1"), 150.0, 0.0)


# --- the closed-form blade-element integrals -----------------------------------------------------


def _rotor(**changes):
    base = dict(
        solidity=jnp.array(0.05), lift_curve_slope=jnp.array(5.7), profile_drag_coefficient=jnp.array(0.011),
        twist=jnp.array(-0.2), root_cutout=jnp.array(0.12), tip_loss=jnp.array(0.96),
        precone=jnp.array(0.04), lock_number=jnp.array(4.3),
    )
    return be.BladeElementRotor(**(base | changes))


def test_closed_forms_match_quadrature_of_the_blade_element_integrands():
    rotor = _rotor()
    mu, lam, lam_1c, theta, th1s, th1c, beta0 = 0.27, 0.031, 0.018, 0.21, -0.07, 0.02, 0.05
    sa2 = 0.5 * 0.05 * 5.7
    psi = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)  # exact for these trigonometric polynomials

    def mean(integrand, outer):  # <int_r0^outer integrand dr>, Gauss-Legendre (exact for polynomials in r)
        x, w = np.polynomial.legendre.leggauss(12)
        r = 0.12 + (outer - 0.12) * (x + 1.0) / 2.0
        rr, pp = np.meshgrid(r, psi)
        return np.sum(integrand(rr, pp) * w) * (outer - 0.12) / 2.0 / psi.size

    def f_z(r, p):
        u_t, u_p = r + mu * np.sin(p), lam + (lam_1c * r + mu * beta0) * np.cos(p)
        pitch = theta - 0.2 * (r - 0.75) + th1c * np.cos(p) + th1s * np.sin(p)
        return pitch * u_t**2 - u_p * u_t, (pitch * u_t - u_p) * u_p

    h = sa2 * (
        mean(lambda r, p: f_z(r, p)[1] * np.sin(p) - beta0 * f_z(r, p)[0] * np.cos(p), 0.96)
        + mean(lambda r, p: 0.011 / 5.7 * (r + mu * np.sin(p)) ** 2 * np.sin(p), 1.0)
    )
    c_t = sa2 * mean(lambda r, p: f_z(r, p)[0], 0.96)
    coning = 0.5 * 4.3 * mean(lambda r, p: r * f_z(r, p)[0], 0.96)
    np.testing.assert_allclose(be.thrust_coefficient(rotor, mu, lam, theta, th1s), c_t, rtol=1e-13)
    np.testing.assert_allclose(be.h_force_coefficient(rotor, mu, lam, lam_1c, theta, th1s, th1c, beta0), h, rtol=1e-12)
    np.testing.assert_allclose(be.flap_equation_coning(rotor, mu, lam, theta, th1s), coning, rtol=1e-13)
    # The TPP cyclic pitch makes both first harmonics of the flap moment vanish.
    th1s = float(be.tpp_longitudinal_cyclic(rotor, mu, lam, theta))
    th1c = float(be.tpp_lateral_cyclic(rotor, mu, lam_1c, beta0))
    for harmonic in (np.sin, np.cos):
        assert abs(mean(lambda r, p: r * f_z(r, p)[0] * harmonic(p), 0.96)) < 1e-15


def test_closed_forms_reduce_to_johnsons_for_no_tip_loss_root_cutout_or_twist():
    rotor = _rotor(root_cutout=jnp.array(0.0), tip_loss=jnp.array(1.0), twist=jnp.array(0.0))
    mu, lam, theta, beta0, lam_1c = 0.2, 0.02, 0.15, 0.04, 0.01
    johnson_1s = -(8 / 3 * mu * theta - 2 * mu * lam) / (1 + 1.5 * mu**2)
    np.testing.assert_allclose(be.tpp_longitudinal_cyclic(rotor, mu, lam, theta), johnson_1s, rtol=1e-14)
    np.testing.assert_allclose(
        be.tpp_lateral_cyclic(rotor, mu, lam_1c, beta0), (4 / 3 * mu * beta0 + lam_1c) / (1 + 0.5 * mu**2), rtol=1e-14
    )
    # Hover: theta_0.75 = 6 C_T / (sigma a) + 3/2 sqrt(C_T / 2) inverts C_T for uniform momentum inflow,
    # and the flap equation gives beta_0 = gamma (theta / 8 - lambda / 6).
    c_t = 0.0033
    lam_h = np.sqrt(c_t / 2.0)
    theta_h = 6.0 * c_t / (0.05 * 5.7) + 1.5 * lam_h
    np.testing.assert_allclose(be.thrust_coefficient(rotor, 0.0, lam_h, theta_h, 0.0), c_t, rtol=1e-14)
    johnson_coning = 4.3 * (theta_h / 8 - lam_h / 6)
    np.testing.assert_allclose(be.flap_equation_coning(rotor, 0.0, lam_h, theta_h, 0.0), johnson_coning, rtol=1e-14)
    loads = be.tip_path_plane_loads(dataclasses.replace(rotor, coning="flap-equation"), 0.0, lam_h, 0.0, theta_h)
    np.testing.assert_allclose(loads.coning, johnson_coning, rtol=1e-14)


# --- the trim solution ----------------------------------------------------------------------------


def test_every_trim_equation_holds_at_the_solution(ac, sweep):
    assert sweep.alpha_tpp.shape == (SPEEDS_KT.size, GAMMAS_DEG.size)
    assert bool(np.all(sweep.converged)) and float(np.max(sweep.residual_norm)) < 1e-10
    weight, s = float(ac.weight_lb), jax.tree.map(np.asarray, sweep)
    # X-force (eq 3.9) from the reported thrust, drag and angles
    x_force = s.thrust_over_weight * np.sin(s.alpha_tpp) + s.drag_lb / weight + np.sin(s.gamma)
    np.testing.assert_allclose(x_force, 0.0, atol=1e-12)
    # momentum inflow (eq 2.7): lambda = -v_I + V sin(alpha), v_I = (T/A) / (2 rho sqrt((V cos a)^2 + lambda^2))
    lam = s.inflow_ratio * float(ac.tip_speed_ft_s)
    disk_loading = s.thrust_over_weight * weight / float(ac.disk_area_ft2)
    v_i = disk_loading / (2 * RHO * np.hypot(s.airspeed_ft_s * np.cos(s.alpha_tpp), lam))
    np.testing.assert_allclose(lam, -v_i + s.airspeed_ft_s * np.sin(s.alpha_tpp), atol=1e-10)
    # compatibility (eq 3.37) with the seed's theta_S = -5 deg
    np.testing.assert_allclose(s.pitch_attitude, s.alpha_tpp + s.gamma + s.beta_1c - DEG(-5.0), atol=1e-15)


def test_level_flight_alpha_tpp_is_minus_drag_over_thrust(ac, sweep):
    s, weight = _level(sweep), float(ac.weight_lb)
    # Section 4.1.1: alpha_TPP "is equal to the vehicle drag to thrust"; T = W costs < 0.1 deg.
    drag_over_thrust = s.drag_lb / (s.thrust_over_weight * weight)
    np.testing.assert_allclose(np.rad2deg(s.alpha_tpp), np.rad2deg(-drag_over_thrust), atol=0.01)
    np.testing.assert_allclose(np.rad2deg(s.alpha_tpp), np.rad2deg(-s.drag_lb / weight), atol=0.1)
    # The flat-plate estimate D_F,0 / W = rho V^2 f / 2W (eq 3.13): "within 1 deg" (section 4.1.1.1),
    # here within 0.5 deg (0.39 deg at 100 kt); the rest is the H-force, tilting the disk further forward.
    flat_plate = 0.5 * RHO * s.airspeed_ft_s**2 * 6.5 / weight
    np.testing.assert_allclose(np.rad2deg(s.alpha_tpp), np.rad2deg(-flat_plate), atol=0.5)
    assert np.all(s.alpha_tpp < -flat_plate) and np.all(s.h_force_lb > 0)


def test_alpha_tpp_changes_by_minus_the_flight_path_angle(sweep):
    # Eq 4.1: alpha_TPP ~ alpha_TPP(gamma = 0) - gamma, within 0.5 deg over a 12 deg change (Fig. 4.5).
    error = np.rad2deg((sweep.alpha_tpp[:, 2] - sweep.alpha_tpp[:, 0]) + DEG(-12.0))
    assert np.all(np.abs(error) < 0.5)


def test_level_flight_trends_of_fig_a1(sweep):
    s = _level(sweep)
    # "The thrust vector increases in magnitude slightly as advance ratio increases": C_T ~ C_w = 0.0033.
    assert np.all(np.diff(s.thrust_over_weight) > 0) and s.thrust_over_weight[-1] < 1.03
    np.testing.assert_allclose(s.thrust_coefficient, 0.0033, rtol=0.02)
    assert np.all(np.diff(s.alpha_tpp) < 0)  # "progressively more negative at higher flight velocities"
    assert np.all(np.diff(s.pitch_attitude) < 0)  # nose down with speed
    assert np.all(np.diff(-s.cyclic_1s) > 0)  # forward longitudinal cyclic grows with speed
    bucket = int(np.argmin(s.collective))  # the collective's power-required bucket: a minimum inside 40-100 kt
    assert 0 < bucket < s.collective.size - 1
    assert s.collective[-1] - s.collective[bucket] > DEG(1.0)


def test_lighter_aircraft_of_fig_a2_tilts_further_forward_at_lower_thrust_coefficient(ac, sweep):
    # Fig. A.2 is for W = 2400 lb: C_T scales with the weight (0.00246-0.00252, "increases
    # slightly" with speed), and the same drag on less weight tilts the disk further forward
    # (-1.08 to -5.82 deg against -0.80 to -4.33 deg at 3200 lb), still sin alpha_TPP = -D/T (T = W now costs
    # up to 0.15 deg: the stabilizer carries more of the lighter aircraft). "When the H-force is resolved
    # along the tip-path plane, its effect remains small, even up to an advance ratio of 0.2":
    # 15 % of the flat-plate drag at mu = 0.2 here.
    light = _level(qs.performance.trim(
        eqx.tree_at(lambda a: a.weight_lb, ac, jnp.asarray(2400.0)), KT(SPEEDS_KT)[:, None], DEG(GAMMAS_DEG)[None, :]
    ))
    heavy = _level(sweep)
    np.testing.assert_allclose(light.thrust_coefficient, 0.75 * heavy.thrust_coefficient, rtol=0.01)
    assert np.all(np.diff(light.thrust_coefficient) > 0)
    assert np.all(light.alpha_tpp < heavy.alpha_tpp) and np.all(np.diff(light.alpha_tpp) < 0)
    drag_over_thrust = light.drag_lb / (light.thrust_over_weight * 2400.0)
    np.testing.assert_allclose(light.alpha_tpp, np.arcsin(-drag_over_thrust), atol=1e-10)  # exact: sin, not small
    flat_plate_drag = 0.5 * RHO * light.airspeed_ft_s**2 * 6.5
    assert np.all((light.h_force_lb / flat_plate_drag)[light.mu <= 0.2] < 0.3)


def test_a_batch_matches_one_condition_at_a_time(ac, sweep):
    for i, j in ((0, 0), (3, 1), (6, 2)):
        one = qs.performance.trim(ac, KT(SPEEDS_KT[i]), DEG(GAMMAS_DEG[j]))
        assert one.alpha_tpp.shape == ()
        for a, b in zip(jax.tree.leaves(one), jax.tree.leaves(jax.tree.map(lambda leaf: leaf[i, j], sweep))):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)


def test_hover_limit_recovers_the_closed_form_collective(ac, params):
    # No tip loss, root cut-out or twist, V -> 0: theta_0.75 = 6 C_T / (sigma a) + 3/2 sqrt(C_T / 2).
    plain = eqx.tree_at(
        lambda p: (p.tip_loss, p.root_cutout, p.twist), params, (jnp.array(1.0), jnp.array(0.0), jnp.array(0.0))
    )
    s = qs.performance.trim(ac, 0.5, 0.0, params=plain)
    c_t = float(s.thrust_coefficient)
    expected = 6.0 * c_t / (float(ac.solidity) * 5.73) + 1.5 * np.sqrt(c_t / 2.0)
    assert float(s.collective) == pytest.approx(expected, abs=2e-5)
    assert float(s.thrust_over_weight) == pytest.approx(1.0, abs=1e-6)


def test_rotor_downwash_on_the_stabilizer_moves_attitude_not_the_rotor_state(ac, params):
    # Appendix A: downwash at the stabilizer changes pitch attitude, longitudinal flapping and cyclic
    # ("an error of about 1 deg"), while its effect on alpha_TPP, inflow, C_T and collective is small.
    felt = eqx.tree_at(lambda p: p.stabilizer_downwash_factor, params, jnp.array(1.0))
    for speed in (40.0, 100.0):
        base, wash = (qs.performance.trim(ac, KT(speed), 0.0, params=p) for p in (params, felt))
        for field in ("pitch_attitude", "beta_1c", "cyclic_1s"):
            assert 0.5 < abs(np.rad2deg(float(getattr(wash, field) - getattr(base, field)))) < 1.5, field
        assert abs(np.rad2deg(float(wash.alpha_tpp - base.alpha_tpp))) < 0.05
        assert abs(np.rad2deg(float(wash.collective - base.collective))) < 0.1
        assert abs(float(wash.thrust_coefficient / base.thrust_coefficient) - 1.0) < 0.02
        assert abs(float(wash.inflow_ratio - base.inflow_ratio)) < 5e-4


# --- differentiation, transformations, failures ---------------------------------------------------


def test_gradients_match_central_differences(ac):
    weights = jnp.array([1.0, 0.7, -0.4, 0.3, 2.0, 5.0])

    def output(v, gamma, weight, area):
        aircraft = eqx.tree_at(lambda a: (a.weight_lb, a.flat_plate_area_ft2), ac, (weight, area))
        s = qs.performance.trim(aircraft, v, gamma)
        fields = (s.alpha_tpp, s.collective, s.cyclic_1s, s.pitch_attitude, s.thrust_over_weight, s.inflow_ratio)
        return jnp.dot(weights, jnp.stack(fields))

    x = (jnp.array(KT(70.0)), jnp.array(DEG(-4.0)), ac.weight_lb, ac.flat_plate_area_ft2)
    grads = jax.grad(output, argnums=(0, 1, 2, 3))(*x)
    for i, g in enumerate(grads):
        fd = central_difference(lambda xi: output(*x[:i], xi, *x[i + 1 :]), x[i], step=1e-6)
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-12)


def test_jit_and_vmap_give_the_same_trim_and_jit_refuses_bad_input_at_run_time(ac, sweep):
    jitted = jax.jit(lambda v, gamma: qs.performance.trim(ac, v, gamma))
    s = jitted(jnp.asarray(KT(SPEEDS_KT[3])), jnp.asarray(DEG(GAMMAS_DEG[1])))
    np.testing.assert_allclose(s.collective, sweep.collective[3, 1], rtol=1e-12)
    mapped = jax.vmap(lambda v: qs.performance.trim(ac, v, DEG(GAMMAS_DEG[1])))(jnp.asarray(KT(SPEEDS_KT[::3])))
    np.testing.assert_allclose(mapped.cyclic_1s, sweep.cyclic_1s[::3, 1], rtol=1e-12)
    with pytest.raises(Exception, match="gamma"):
        jax.block_until_ready(jitted(jnp.asarray(KT(70.0)), jnp.asarray(DEG(40.0))))


@pytest.mark.parametrize(
    "airspeed, gamma, name",
    [(0.0, 0.0, "airspeed_ft_s"), (np.nan, 0.0, "airspeed_ft_s"), (100.0, DEG(31.0), "gamma"),
     (100.0, np.nan, "gamma"), (KT(170.0), 0.0, "advance ratio")],
)
def test_bad_flight_conditions_are_refused_with_the_parameter_name(ac, airspeed, gamma, name):
    with pytest.raises(ValueError, match=name):
        qs.performance.trim(ac, airspeed, gamma)


def test_a_trim_without_solution_or_with_a_singular_jacobian_fails_naming_v_and_gamma(ac, params):
    q = 0.5 * RHO * KT(70.0) ** 2
    # A nose-down fuselage moment of twice W h, with no stabilizer: the tilted thrust can give at most ~W h.
    untrimmable = eqx.tree_at(
        lambda p: (p.stabilizer_area_ft2, p.fuselage_moment_volume_ft3), params,
        (jnp.array(0.0), jnp.array(-2.0 * 3200.0 * 5.5 / q)),
    )
    # No hub height, hub offset or stabilizer: nothing depends on beta_1c, the Jacobian is singular.
    singular = eqx.tree_at(lambda p: (p.hub_height_ft, p.stabilizer_area_ft2), params, (jnp.array(0.0), jnp.array(0.0)))
    for bad in (untrimmable, singular):
        with pytest.raises(ValueError, match=r"no solution.*airspeed_ft_s = 118.1.*70 kt.*gamma = -0.0523599"):
            qs.performance.trim(ac, KT(70.0), DEG(-3.0), params=bad)
