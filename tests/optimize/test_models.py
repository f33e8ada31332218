"""Ground-average models: the natural spline, eq D.3's fit recovering known parameters, the height law (eq D.4),
the table interpolant, and what the small AH-1 database's table says beside the seed."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.interpolate
import xarray as xr

import qsam_jax as qs
from qsam_jax.optimize._spline import NaturalSpline

opt = qs.optimize


def test_the_natural_spline_is_scipys():
    knots = np.array([0.0, 0.3, 1.0, 1.7, 3.0, 3.2])
    y = np.sin(knots) + knots**2
    ref = scipy.interpolate.CubicSpline(knots, y, bc_type="natural")
    q = np.linspace(0.0, 3.2, 41)
    np.testing.assert_allclose(NaturalSpline(knots)(q, y), ref(q), rtol=1e-12, atol=1e-12)


def test_the_natural_spline_holds_its_end_values_outside():
    spline = NaturalSpline([1.0, 2.0, 4.0])
    np.testing.assert_allclose(spline(jnp.asarray([0.0, 5.0]), jnp.asarray([3.0, 1.0, 2.0])), [3.0, 2.0])


def test_eq_d3_peaks_at_alpha_0_and_falls_6_db_where_i2_mu2_dalpha2_is_one():
    mu, i21, alpha0 = 0.165, 300.0, 0.05
    d = 1.0 / (mu * math.sqrt(i21))
    levels = opt.bvi_trend_db(jnp.asarray([alpha0, alpha0 - d]), mu, 90.0, i21, 50.0, alpha0)
    np.testing.assert_allclose(levels, [90.0, 90.0 - 20.0 * math.log10(2.0)], rtol=1e-14)


def _table_of(model, heights, mu, alpha):
    values = model(np.asarray(heights)[:, None, None], np.asarray(mu)[None, :, None], np.asarray(alpha)[None, None, :])
    return xr.DataArray(np.asarray(values), dims=("height_ft", "mu", "alpha_tpp"),
                        coords={"height_ft": heights, "mu": mu, "alpha_tpp": alpha}, attrs={"aircraft_name": "AH-1"})


def test_the_fit_recovers_the_parameters_of_eq_d3_and_d4_data():
    mu = np.linspace(0.08, 0.24, 9)
    truth = opt.SemiEmpiricalModel(mu, 90.0 + 30.0 * mu, 200.0 + 500.0 * mu, 80.0 + 100.0 * mu,
                                   np.deg2rad(6.0 - 20.0 * (mu - 0.08)), [-6.0, -0.8, 0.1], reference_height_ft=500.0)
    table = _table_of(truth, [50.0, 150.0, 500.0, 1000.0, 2000.0], mu, np.deg2rad(np.linspace(-4.0, 13.0, 35)))
    fit = opt.SemiEmpiricalModel.fit(table, reference_height_ft=500.0)
    for name in ("spl_o_db", "i21", "i22", "alpha_tpp0_eff"):
        np.testing.assert_allclose(getattr(fit, name), getattr(truth, name), rtol=1e-6, err_msg=name)
    np.testing.assert_allclose(fit.height_coefficients, [-6.0, -0.8, 0.1], rtol=1e-8)
    report = fit.report
    np.testing.assert_array_less(report.fit_rms_db.values, 1e-6)
    np.testing.assert_array_less(report.height_spread_db.values, 1e-9)  # the law is the same at every condition
    assert bool(report.fit_converged.all())


def test_the_model_is_smooth_and_differentiable_in_all_three_arguments(known_model):
    def f(args):
        return known_model(*args)

    at = (jnp.asarray(420.0), jnp.asarray(0.171), jnp.asarray(0.04))
    grad = jax.grad(f)(at)
    for k, step in enumerate((1e-2, 1e-6, 1e-6)):
        up = list(at)
        down = list(at)
        up[k] = at[k] + step
        down[k] = at[k] - step
        np.testing.assert_allclose(grad[k], (f(up) - f(down)) / (2 * step), rtol=1e-6)


def test_the_table_model_returns_the_table_at_its_nodes_and_linear_trends_between():
    heights, mu, alpha = [50.0, 200.0, 800.0, 2000.0], np.linspace(0.08, 0.24, 5), np.linspace(-0.05, 0.2, 6)
    z, m, a = np.meshgrid(heights, mu, alpha, indexing="ij")
    level = 80.0 - 7.0 * np.log(z) + 30.0 * m - 20.0 * a  # linear in ln z, mu, alpha: the natural spline is exact
    table = xr.DataArray(level, dims=("height_ft", "mu", "alpha_tpp"),
                         coords={"height_ft": heights, "mu": mu, "alpha_tpp": alpha}, attrs={"aircraft_name": "AH-1"})
    model = opt.TableModel.fit(table)
    np.testing.assert_allclose(model(z, m, a), level, atol=1e-10)
    np.testing.assert_allclose(model(333.0, 0.171, 0.033), 80.0 - 7.0 * math.log(333.0) + 30.0 * 0.171 - 20.0 * 0.033,
                               atol=1e-10)
    # ... and differentiable: the exact partial derivatives of that linear trend.
    grad = jax.grad(lambda args: model(*args))((jnp.asarray(333.0), jnp.asarray(0.171), jnp.asarray(0.033)))
    np.testing.assert_allclose(grad, [-7.0 / 333.0, 30.0, -20.0], rtol=1e-9)


def test_a_table_that_is_not_a_ground_average_table_is_refused():
    with pytest.raises(ValueError, match="dims"):
        opt.SemiEmpiricalModel.fit(xr.DataArray(np.zeros((2, 2)), dims=("mu", "alpha_tpp")))
    bad = xr.DataArray(np.full((2, 2, 2), np.nan), dims=("height_ft", "mu", "alpha_tpp"),
                       coords={"height_ft": [50.0, 100.0], "mu": [0.1, 0.2], "alpha_tpp": [0.0, 0.1]})
    with pytest.raises(ValueError, match="NaN"):
        opt.TableModel.fit(bad)


def test_the_small_databases_ground_average_falls_with_height_above_the_reference(small_table):
    # Spreading and absorption: every flight condition is quieter at 2000 ft than at 500 ft.
    z500, z2000 = small_table.sel(height_ft=500.0), small_table.sel(height_ft=2000.0)
    assert bool((z2000 < z500).all())


def test_the_fit_is_better_at_higher_advance_ratios_as_the_seed_found(small_model):
    # Seed (Appendix D): "Equation D.3 correlates with trends corresponding to higher advance ratios better".
    report = small_model.report
    rms = report.fit_rms_db.sel(mu=slice(0.07, None)).values  # the first row peaks beyond the grid's 13.5 deg
    half = rms.size // 2
    print("eq D.3 rms error per mu (dB):", dict(zip(np.round(report.mu.values, 3), np.round(report.fit_rms_db.values, 2))))
    assert rms[half:].mean() < rms[:half].mean()


def test_the_height_law_spread_across_flight_conditions_beside_the_seeds_1_db(small_model):
    # Seed: the variation with z is independent of flight condition "within an error bound of about 1 dB".
    # Ours (the coarse 250 ft test plane) is within that at 1000 ft and above it near the ground, where the
    # directivity of each condition decides what the nearest observers hear.
    spread = small_model.report.height_spread_db
    print("height-law spread (largest deviation, dB) per height:", dict(zip(spread.height_ft.values,
                                                                            np.round(spread.values, 2))))
    print("seed: about 1 dB")
    assert float(spread.sel(height_ft=1000.0)) < 1.5
    assert float(spread.sel(height_ft=500.0)) == 0.0  # the reference height
