"""Sphere selection (Appendix C, Fig. C.7, C.8): energy interpolation, its exact cases, refusals, derivatives."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.spheres import SphereDatabase
from tests.helpers import assert_grad_matches_fd

MU = np.array([0.10, 0.14, 0.17, 0.21])
ALPHA = np.deg2rad([-3.0, -1.0, 0.0, 2.0, 5.0])
PSI = np.deg2rad(np.arange(0.0, 360.0, 45.0))
THETA = np.deg2rad([-90.0, -60.0, -30.0, 0.0, 30.0])
BANDS = qs.atmosphere.third_octave_bands(50, 100).center_hz  # 50, 63, 80, 100 Hz
SPHERE = (PSI.size, THETA.size, BANDS.shape[0])


def database(spl_db, *, aircraft=None, complete=None, dtype=np.float64) -> SphereDatabase:
    """The test grid's database of `spl_db` (which may be traced), all in `dtype`."""
    coordinates = dict(mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, radius_ft=550.0)
    return SphereDatabase.from_arrays(
        **{name: np.asarray(values, dtype) for name, values in coordinates.items()},
        spl_db=jnp.asarray(spl_db, dtype),
        aircraft=aircraft,
        complete=complete,
    )


def bilinear_energy(mu, alpha):
    """Mean-square pressure bilinear in (mu, alpha), different at every (psi, theta, band), > 0 on the grid."""
    c = np.random.default_rng(0).random((4, *SPHERE))
    mu, alpha = np.asarray(mu)[..., None, None, None], np.asarray(alpha)[..., None, None, None]
    return 1e8 * (1.0 + c[0] + c[1] * 10 * mu + c[2] * 5 * alpha + c[3] * 50 * mu * alpha)


def grid_levels(energy):
    m, a = np.meshgrid(MU, ALPHA, indexing="ij")
    return 10 * np.log10(energy(m, a))


@pytest.fixture(scope="module")
def bilinear_db():
    return database(grid_levels(bilinear_energy))


QUERIES = (np.array([0.12, 0.155, 0.2, 0.10, 0.21]), np.deg2rad([-2.5, 0.7, 4.2, -3.0, 5.0]))


@pytest.mark.parametrize("method", ["bilinear", "gamma-effective"])
def test_an_omnidirectional_database_selects_its_level_everywhere(method):
    db = database(np.full((MU.size, ALPHA.size, *SPHERE), 85.0), aircraft=qs.aircraft.load("AH-1"))
    np.testing.assert_allclose(db.select(0.15, np.deg2rad(1.0), method=method), 85.0, rtol=1e-14)


def test_between_two_constant_spheres_the_energies_are_averaged_not_the_decibels():
    low, high = 70.0, 90.0
    spl = np.where((np.arange(MU.size) < 2)[:, None, None, None, None], low, high) * np.ones((1, ALPHA.size, *SPHERE))
    selected = np.asarray(database(spl).select((MU[1] + MU[2]) / 2, 0.01))
    expected = 10 * np.log10((10 ** (low / 10) + 10 ** (high / 10)) / 2)  # 87.0 dB, not 80 dB
    np.testing.assert_allclose(selected, expected, rtol=1e-13)
    assert abs(expected - (low + high) / 2) > 6.0


def test_bilinear_selection_is_exact_for_energies_bilinear_in_mu_and_alpha(bilinear_db):
    selected = bilinear_db.select(*QUERIES)
    assert selected.shape == (5, *SPHERE)
    np.testing.assert_allclose(selected, 10 * np.log10(bilinear_energy(*QUERIES)), rtol=1e-13)


def test_selection_at_every_grid_node_returns_the_stored_sphere(bilinear_db):
    m, a = np.meshgrid(MU, ALPHA, indexing="ij")
    np.testing.assert_allclose(bilinear_db.select(m, a), bilinear_db.spl_db, rtol=1e-13)


def test_gamma_effective_selection_is_exact_when_energy_depends_on_gamma_eff_alone():
    ac = qs.aircraft.load("AH-1")
    k_d = (
        qs.units.AIR_DENSITY_SLUG_FT3
        * float(ac.tip_speed_ft_s) ** 2
        * float(ac.flat_plate_area_ft2)
        / (2 * float(ac.weight_lb))
    )

    def energy(mu, alpha):  # linear in gamma_eff = -alpha - k_d mu^2 (eq 5.1), so quadratic in mu
        gamma_eff = np.asarray(-alpha - k_d * mu**2)[..., None, None, None]
        return 1e8 * (1.0 + np.linspace(1, 2, np.prod(SPHERE)).reshape(SPHERE) * (0.3 - gamma_eff))

    db = database(grid_levels(energy), aircraft=ac)
    np.testing.assert_allclose(float(db.drag_coefficient), k_d, rtol=1e-14)
    mu, alpha = np.array([0.12, 0.155, 0.19]), np.deg2rad([0.5, 1.0, 2.0])  # their curves stay in the grid
    exact = 10 * np.log10(energy(mu, alpha))
    np.testing.assert_allclose(db.select(mu, alpha, method="gamma-effective"), exact, rtol=1e-13)
    assert np.max(np.abs(np.asarray(db.select(mu, alpha)) - exact)) > 1e-3  # bilinear is not exact here


def test_queries_outside_the_grid_are_refused_with_the_grids_range(bilinear_db):
    with pytest.raises(ValueError, match=r"^mu .* = 0\.25 is outside the valid range \[0\.1, 0\.21\]"):
        bilinear_db.select(0.25, 0.0)
    with pytest.raises(ValueError, match=r"^alpha_tpp .*outside the valid range \[-0\.0523599, 0\.0872665\] rad"):
        bilinear_db.select(0.15, np.deg2rad(6.0))
    with pytest.raises(ValueError, match="mu"):
        bilinear_db.select(np.nan, 0.0, clamp=True)  # NaN is never clamped


def test_clamp_selects_the_nearest_point_of_the_grid(bilinear_db):
    np.testing.assert_allclose(
        bilinear_db.select([0.05, 0.3], [-1.0, 1.0], clamp=True),
        bilinear_db.select([MU[0], MU[-1]], [ALPHA[0], ALPHA[-1]]),
        rtol=1e-14,
    )


def test_gamma_effective_refuses_without_k_d_and_when_its_curve_leaves_the_grid(bilinear_db):
    with pytest.raises(ValueError, match="drag_coefficient"):
        bilinear_db.select(0.15, 0.0, method="gamma-effective")
    db = eqx.tree_at(lambda d: d.drag_coefficient, bilinear_db, jnp.asarray(0.9))
    with pytest.raises(ValueError, match="alpha_tpp on the constant-gamma_eff curve"):
        db.select(0.2, ALPHA[0], method="gamma-effective")  # at mu = 0.21 the curve is below the grid
    assert db.select(0.2, ALPHA[0], method="gamma-effective", clamp=True).shape == SPHERE
    with pytest.raises(ValueError, match="method"):
        db.select(0.15, 0.0, method="nearest")


def test_missing_spheres_are_refused_but_never_leak_into_neighbouring_cells():
    complete = np.ones((MU.size, ALPHA.size), dtype=bool)
    complete[2, 3] = False
    db = database(grid_levels(bilinear_energy), complete=complete)
    with pytest.raises(ValueError, match="complete is False"):
        db.select(0.16, np.deg2rad(1.0))
    on_node = db.select(MU[1], ALPHA[2])  # the cell above it holds the missing sphere, at zero weight
    assert np.all(np.isfinite(on_node))
    np.testing.assert_allclose(on_node, db.spl_db[1, 2], rtol=1e-13)
    gradient = jax.grad(lambda m: db.select(m, ALPHA[2])[0, 0, 0])(MU[1])
    assert np.isfinite(gradient)


def test_refusals_inside_jit_are_run_time_errors(bilinear_db):
    select = eqx.filter_jit(lambda db, mu: db.select(mu, 0.0))
    with pytest.raises(eqx.EquinoxRuntimeError, match="mu"):
        select(bilinear_db, 0.3)


# --- derivatives, transformations and precision -------------------------------------------------


def _one_level(db, method="bilinear"):
    return lambda mu, alpha: db.select(mu, alpha, method=method)[3, 1, 2]


@pytest.mark.xla_path
@pytest.mark.parametrize("method", ["bilinear", "gamma-effective"])
def test_gradients_match_central_differences_inside_cells(bilinear_db, method):
    db = eqx.tree_at(lambda d: d.drag_coefficient, bilinear_db, jnp.asarray(0.9))
    level = _one_level(db, method)
    mu, alpha = 0.155, np.deg2rad(0.7)
    assert_grad_matches_fd(lambda m: level(m, alpha), jnp.asarray(mu))
    assert_grad_matches_fd(lambda a: level(mu, a), jnp.asarray(alpha))


def test_gradients_at_grid_nodes_are_one_sided():
    # Random levels: the interpolant has a kink at each node, so the two one-sided slopes differ.
    level = _one_level(database(80.0 + 10.0 * np.random.default_rng(1).random((MU.size, ALPHA.size, *SPHERE))))
    alpha, h = np.deg2rad(0.7), 1e-7

    def slope(mu, side):
        return (level(mu + side * h, alpha) - level(mu, alpha)) / (side * h)

    def gradient(mu):
        return jax.grad(level)(jnp.asarray(mu), alpha)

    assert abs(slope(MU[1], +1) - slope(MU[1], -1)) > 1e-2  # a kink, so the checks below can fail
    np.testing.assert_allclose(gradient(MU[1]), slope(MU[1], +1), rtol=1e-5)  # interior node: the cell above
    np.testing.assert_allclose(gradient(MU[0]), slope(MU[0], +1), rtol=1e-5)
    np.testing.assert_allclose(gradient(MU[-1]), slope(MU[-1], -1), rtol=1e-5)  # upper end: the cell below


def test_gradient_with_respect_to_the_stored_levels():
    spl = grid_levels(bilinear_energy)
    index = (1, 2, 3, 1, 2)

    def level(x):
        edited = jnp.asarray(spl).at[index].set(x)
        return database(edited).select(0.155, np.deg2rad(0.7))[3, 1, 2]

    assert_grad_matches_fd(level, jnp.asarray(spl[index]))
    gradient = jax.grad(lambda s: database(s).select(0.155, np.deg2rad(0.7))[3, 1, 2])(jnp.asarray(spl))
    np.testing.assert_allclose(gradient.sum(), 1.0, rtol=1e-12)  # the interpolant of a uniform shift shifts


def test_jit_and_vmap_give_the_eager_result(bilinear_db):
    eager = bilinear_db.select(*QUERIES)
    jitted = eqx.filter_jit(lambda db, m, a: db.select(m, a))(bilinear_db, *QUERIES)
    mapped = jax.vmap(lambda m, a: bilinear_db.select(m, a))(*map(jnp.asarray, QUERIES))
    np.testing.assert_allclose(jitted, eager, rtol=1e-14)
    np.testing.assert_allclose(mapped, eager, rtol=1e-14)
    assert bilinear_db.select(np.zeros((2, 3)) + 0.15, 0.0).shape == (2, 3, *SPHERE)


def test_float32_selection_agrees_with_float64():
    spl = grid_levels(bilinear_energy)
    db32 = database(spl, dtype=np.float32)
    selected = db32.select(*(q.astype(np.float32) for q in QUERIES))
    assert db32.spl_db.dtype == selected.dtype == jnp.float32
    np.testing.assert_allclose(selected, database(spl).select(*QUERIES), atol=1e-4)  # dB


# --- C_T and M_H axes -------------------------------------------------------------------------

C_T = np.array([0.004, 0.005, 0.0065])
M_H = np.array([0.60, 0.66])


def rotor_energy(mu, alpha, c_t, m_h):
    """Mean-square pressure multilinear in (mu, alpha, C_T, M_H), different at every (psi, theta, band)."""
    c = np.random.default_rng(2).random((6, *SPHERE))
    mu, alpha, c_t, m_h = (np.asarray(x)[..., None, None, None] for x in (mu, alpha, c_t, m_h))
    return 1e8 * (1.0 + c[0] + c[1] * 10 * mu + c[2] * 5 * alpha + c[3] * 400 * c_t * (1 + 2 * m_h)
                  + c[4] * 50 * mu * alpha * c_t / 0.005 + c[5] * m_h * mu)  # fmt: skip


@pytest.fixture(scope="module")
def rotor_db():
    nodes = np.meshgrid(MU, ALPHA, C_T, M_H, indexing="ij")
    coordinates = dict(mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, radius_ft=550.0)
    return SphereDatabase.from_arrays(
        **coordinates, spl_db=10 * np.log10(rotor_energy(*nodes)), thrust_coefficient=C_T, hover_tip_mach=M_H
    )


ROTOR_QUERIES = (*QUERIES, np.array([0.0045, 0.004, 0.006, 0.0065, 0.0052]), np.array([0.61, 0.66, 0.63, 0.6, 0.65]))


def test_a_database_over_c_t_and_m_h_interpolates_multilinearly_in_energy(rotor_db):
    assert rotor_db.axes == ("mu", "alpha_tpp", "thrust_coefficient", "hover_tip_mach")
    mu, alpha, c_t, m_h = ROTOR_QUERIES
    selected = rotor_db.select(mu, alpha, thrust_coefficient=c_t, hover_tip_mach=m_h)
    assert selected.shape == (5, *SPHERE)
    np.testing.assert_allclose(selected, 10 * np.log10(rotor_energy(*ROTOR_QUERIES)), rtol=1e-13)


def test_selection_at_every_node_of_the_four_axes_returns_the_stored_sphere(rotor_db):
    m, a, c, h = np.meshgrid(MU, ALPHA, C_T, M_H, indexing="ij")
    np.testing.assert_allclose(
        rotor_db.select(m, a, thrust_coefficient=c, hover_tip_mach=h), rotor_db.spl_db, rtol=1e-13
    )


def test_between_two_c_t_nodes_the_energy_is_linear_in_c_t():
    """Random levels (no multilinear structure): a quarter of the way from C_T node 1 to node 2,
    the mean-square pressure is 3/4 of node 1's plus 1/4 of node 2's, not a mix of decibels."""
    spl = 70.0 + 20.0 * np.random.default_rng(3).random((MU.size, ALPHA.size, C_T.size, *SPHERE))
    db = SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, radius_ft=550.0, spl_db=spl,
        thrust_coefficient=C_T,
    )  # fmt: skip
    c_t = 0.75 * C_T[1] + 0.25 * C_T[2]
    expected = 10 * np.log10(0.75 * 10 ** (spl[2, 3, 1] / 10) + 0.25 * 10 ** (spl[2, 3, 2] / 10))
    np.testing.assert_allclose(db.select(MU[2], ALPHA[3], thrust_coefficient=c_t), expected, rtol=1e-13)
    assert np.max(np.abs(expected - (0.75 * spl[2, 3, 1] + 0.25 * spl[2, 3, 2]))) > 0.1  # dB would differ


def test_the_slice_at_one_c_t_and_m_h_selects_as_the_database_does(rotor_db):
    c_t, m_h = 0.0057, 0.64
    sliced = rotor_db.at(thrust_coefficient=c_t, hover_tip_mach=m_h)
    assert sliced.axes == ("mu", "alpha_tpp") and sliced.spl_db.shape == (MU.size, ALPHA.size, *SPHERE)
    assert float(sliced.thrust_coefficient) == c_t and sliced.schema_version == 1
    sliced.check_mu_alpha_only("the ground mapping")  # what ground needs: no refusal
    mu, alpha = QUERIES
    np.testing.assert_allclose(
        sliced.select(mu, alpha), rotor_db.select(mu, alpha, thrust_coefficient=c_t, hover_tip_mach=m_h), rtol=1e-13
    )
    with_k_d = eqx.tree_at(lambda d: d.drag_coefficient, rotor_db, jnp.asarray(0.9))
    np.testing.assert_allclose(
        with_k_d.at(thrust_coefficient=c_t, hover_tip_mach=m_h).select(0.15, 0.01, method="gamma-effective"),
        with_k_d.select(0.15, 0.01, thrust_coefficient=c_t, hover_tip_mach=m_h, method="gamma-effective"),
        rtol=1e-13,
    )
    partial = rotor_db.at(hover_tip_mach=M_H[1])  # at a node: the stored spheres, C_T kept as an axis
    assert partial.axes == ("mu", "alpha_tpp", "thrust_coefficient")
    np.testing.assert_allclose(partial.spl_db, rotor_db.spl_db[:, :, :, 1], rtol=1e-13)


def test_gradients_with_respect_to_c_t_and_m_h_match_central_differences(rotor_db):
    def level(c_t, m_h):
        return rotor_db.select(0.155, np.deg2rad(0.7), thrust_coefficient=c_t, hover_tip_mach=m_h)[3, 1, 2]

    c_t, m_h = 0.0057, 0.64
    assert_grad_matches_fd(lambda c: level(c, m_h), jnp.asarray(c_t), step=1e-8)  # h = 1e-8 of 0.0057
    assert_grad_matches_fd(lambda h: level(c_t, h), jnp.asarray(m_h))
    assert_grad_matches_fd(lambda c: rotor_db.at(thrust_coefficient=c, hover_tip_mach=m_h).spl_db[1, 2, 3, 1, 2],
                           jnp.asarray(c_t), step=1e-8)  # fmt: skip
    # Energy linear in C_T between nodes: d E / d C_T is the nodes' energy difference over their spacing.
    energy = lambda c: 10 ** (level(c, M_H[0]) / 10)  # noqa: E731
    slope = (energy(C_T[2]) - energy(C_T[1])) / (C_T[2] - C_T[1])
    np.testing.assert_allclose(jax.grad(energy)(jnp.asarray(c_t)), slope, rtol=1e-10)


def test_c_t_and_m_h_outside_their_axes_or_left_out_are_refused_by_name(rotor_db):
    mu, alpha = 0.15, 0.0
    outside = r"^thrust_coefficient .* = 0\.007 is outside the valid range \[0\.004, 0\.0065\]"
    with pytest.raises(ValueError, match=outside):
        rotor_db.select(mu, alpha, thrust_coefficient=0.007, hover_tip_mach=0.62)
    with pytest.raises(ValueError, match=r"^hover_tip_mach .* = 0\.5 is outside the valid range \[0\.6, 0\.66\]"):
        rotor_db.select(mu, alpha, thrust_coefficient=0.005, hover_tip_mach=0.5)
    with pytest.raises(ValueError, match=r"thrust_coefficient: .* C_T axis \(0\.004 to 0\.0065, 3 values\).*db\.at"):
        rotor_db.select(mu, alpha, hover_tip_mach=0.62)
    with pytest.raises(ValueError, match=r"^thrust_coefficient .* = 0\.003 is outside"):
        rotor_db.at(thrust_coefficient=0.003)
    np.testing.assert_allclose(  # clamping clips onto the axis
        rotor_db.select(mu, alpha, thrust_coefficient=0.009, hover_tip_mach=0.5, clamp=True),
        rotor_db.select(mu, alpha, thrust_coefficient=C_T[-1], hover_tip_mach=M_H[0]),
        rtol=1e-14,
    )
    select = eqx.filter_jit(lambda db, c: db.select(mu, alpha, thrust_coefficient=c, hover_tip_mach=0.62))
    with pytest.raises(eqx.EquinoxRuntimeError, match="thrust_coefficient"):
        select(rotor_db, 0.01)


def test_a_database_without_a_c_t_axis_is_a_grid_of_one_c_t(bilinear_db):
    db = eqx.tree_at(lambda d: d.thrust_coefficient, bilinear_db, jnp.asarray(0.005))
    np.testing.assert_array_equal(db.select(0.15, 0.0, thrust_coefficient=0.005), db.select(0.15, 0.0))
    one_node = r"^thrust_coefficient .* = 0\.006 is outside the valid range \[0\.005, 0\.005\]"
    with pytest.raises(ValueError, match=one_node):
        db.select(0.15, 0.0, thrust_coefficient=0.006)
    with pytest.raises(ValueError, match="thrust_coefficient is unknown"):
        bilinear_db.select(0.15, 0.0, thrust_coefficient=0.005)  # no aircraft: C_T is NaN


def test_the_ground_mappings_selection_refuses_c_t_and_m_h_axes_and_says_how_to_slice(rotor_db):
    from qsam_jax.spheres import _select

    table = _select.energy_table(rotor_db.spl_db, rotor_db.complete)
    with pytest.raises(ValueError, match=r"2 C_T / M_H grid axis\(es\) .*ground mapping .*db\.at\(thrust_coeff"):
        _select.select_energy(rotor_db.mu, rotor_db.alpha_tpp, table, rotor_db.complete, rotor_db.drag_coefficient,
                              jnp.array([0.15]), jnp.array([0.0]), method="bilinear", clamp=False)  # fmt: skip
    with pytest.raises(ValueError, match=r"2 C_T / M_H grid axis\(es\) .*for 0: select needs one query for each"):
        _select.select(rotor_db.mu, rotor_db.alpha_tpp, rotor_db.spl_db, rotor_db.complete, rotor_db.drag_coefficient,
                       jnp.array([0.15]), jnp.array([0.0]), method="bilinear", clamp=False)  # fmt: skip
    with pytest.raises(ValueError, match=r"map_noise needs .* alone, .*a C_T axis \(0\.004 to 0\.0065, 3 values\) and "
                                         r"a M_H axis .*db\.at\(thrust_coefficient=\.\.\., hover_tip_mach=\.\.\.\)"):
        rotor_db.check_mu_alpha_only("map_noise")
    # With the queries of both axes, select_energy gives the energies of select and their four state
    # derivatives: the closed form's, as it is multilinear (its central differences are exact but for rounding).
    mu, alpha, c_t, m_h = (jnp.asarray(q) for q in ROTOR_QUERIES)
    axes = ((rotor_db.thrust_coefficient, c_t), (rotor_db.hover_tip_mach, m_h))
    select_energy = jax.jit(_select.select_energy, static_argnames=("method", "clamp"))  # as ground calls it
    energy, d_state, _, _ = select_energy(
        rotor_db.mu, rotor_db.alpha_tpp, table, rotor_db.complete, rotor_db.drag_coefficient, mu, alpha,
        method="bilinear", clamp=False, axes=axes,
    )  # fmt: skip
    np.testing.assert_allclose(energy, rotor_energy(*ROTOR_QUERIES), rtol=1e-12)
    assert d_state.shape == (5, 4, *SPHERE)
    for k, h in enumerate([1e-4, 1e-4, 1e-6, 1e-4]):
        step = np.eye(4)[k][:, None] * h
        slope = (rotor_energy(*(ROTOR_QUERIES + step)) - rotor_energy(*(ROTOR_QUERIES - step))) / (2 * h)
        np.testing.assert_allclose(d_state[:, k], slope, rtol=1e-7)
