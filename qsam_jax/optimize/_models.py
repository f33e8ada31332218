"""Ground-average noise models SPL_av^Ground(z, mu, alpha_TPP): the semi-empirical fit (eq D.3, D.4) and the table itself.

Both are fitted to (or made from) the table of `ground_average_table` and share one call,
`model(z_ft, mu, alpha_tpp) -> dB` (alpha_TPP in rad; arrays broadcast), smooth and
differentiable in all three.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import xarray as xr
from jaxtyping import Array, ArrayLike, Float

from .. import units
from ._spline import NaturalSpline

TABLE_DIMS = ("height_ft", "mu", "alpha_tpp")
HEIGHT_LAW_DEGREE = 3  # Delta SPL(z, z_o) = sum_k c_k ln(z / z_o)^k, k = 1..3


def _check_table(table) -> xr.DataArray:
    if not isinstance(table, xr.DataArray) or tuple(table.dims) != TABLE_DIMS:
        dims = getattr(table, "dims", None)
        raise ValueError(
            f"table has dims {dims!r}: expected an xarray.DataArray over {TABLE_DIMS} (ground_average_table's)"
        )
    values = np.asarray(table.values, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError("table holds NaN or inf levels: every (height, mu, alpha_tpp) entry must be a finite dB value")
    for dim in TABLE_DIMS:
        coord = np.asarray(table[dim].values, dtype=float)
        if np.any(np.diff(coord) <= 0):
            raise ValueError(f"table[{dim!r}] = {coord.tolist()!r} must be strictly increasing")
    if np.asarray(table["height_ft"].values).min() <= 0:
        raise ValueError(f"table['height_ft'] = {table['height_ft'].values.tolist()!r}: heights must be > 0 ft")
    return table


class AbstractGroundNoiseModel(eqx.Module):
    """SPL_av^Ground(z, mu, alpha_TPP) (eq D.2): the ground-plane average SPL of one trajectory
    element at height `z_ft` flying at advance ratio `mu` and tip-path-plane angle `alpha_tpp`
    (rad), in dB (dBA for an A-weighted table). Subclasses are made from a table by `fit`."""

    aircraft_name: eqx.AbstractVar[str]

    @abc.abstractmethod
    def __call__(self, z_ft: ArrayLike, mu: ArrayLike, alpha_tpp: ArrayLike) -> Array:
        """The level in dB; the arguments broadcast."""

    @classmethod
    @abc.abstractmethod
    def fit(cls, table: xr.DataArray) -> "AbstractGroundNoiseModel":
        """The model of a `ground_average_table`."""


class TableModel(AbstractGroundNoiseModel):
    """The un-fitted table as a smooth interpolant: natural cubic splines in ln z, mu and alpha_TPP
    (tensor product; C2 in each), queries clamped onto the table's ranges."""

    level_db: Float[Array, "n_z n_mu n_alpha"]
    log_height: NaturalSpline
    mu_spline: NaturalSpline
    alpha_spline: NaturalSpline
    aircraft_name: str = eqx.field(static=True)

    @classmethod
    def fit(cls, table: xr.DataArray) -> "TableModel":
        table = _check_table(table)
        return cls(
            level_db=jnp.asarray(table.values, dtype=float),
            log_height=NaturalSpline(np.log(table["height_ft"].values)),
            mu_spline=NaturalSpline(table["mu"].values),
            alpha_spline=NaturalSpline(table["alpha_tpp"].values),
            aircraft_name=str(table.attrs.get("aircraft_name", "")),
        )

    def __call__(self, z_ft, mu, alpha_tpp):
        z, mu, alpha = jnp.broadcast_arrays(*(jnp.asarray(a, dtype=float) for a in (z_ft, mu, alpha_tpp)))
        w_z = self.log_height.weights(jnp.log(z))
        w_mu = self.mu_spline.weights(mu)
        w_alpha = self.alpha_spline.weights(alpha)
        return jnp.einsum("...i,...j,...k,ijk->...", w_z, w_mu, w_alpha, self.level_db)


def bvi_trend_db(alpha_tpp, mu, spl_o_db, i21, i22, alpha_tpp0_eff):
    """SPL_o - 20 log10(1 + I_2 mu^2 (alpha_TPP,0,eff - alpha_TPP)^2), I_2 = I_2,1 below alpha_TPP,0,eff and
    I_2,2 above it (eq D.3; angles in rad, I_2 in rad^-2)."""
    d = alpha_tpp0_eff - alpha_tpp
    i2 = jnp.where(alpha_tpp < alpha_tpp0_eff, i21, i22)
    return spl_o_db - 2.0 * units.DB_PER_NEPER_ENERGY * jnp.log1p(i2 * mu**2 * d**2)


def height_law_db(z_ft, reference_height_ft, coefficients):
    """Delta SPL(z, z_o) = sum_k c_k ln(z / z_o)^k (eq D.4's height law, our polynomial form)."""
    s = jnp.log(jnp.asarray(z_ft, dtype=float) / reference_height_ft)
    coefficients = jnp.asarray(coefficients, dtype=s.dtype)
    powers = s[..., None] ** jnp.arange(1, coefficients.shape[0] + 1, dtype=s.dtype)
    return powers @ coefficients


def _initial_guess(alpha, level, mu):
    """(SPL_o, ln I_2,1, ln I_2,2, alpha_0) from the row's peak and its -6 dB width."""
    k = int(np.argmax(level))
    peak = level[k]
    below = alpha[level >= peak - 6.0]
    half_width = max(0.5 * (below.max() - below.min()), np.deg2rad(1.0))
    log_i = np.log(1.0 / (mu**2 * half_width**2))
    return np.array([peak, log_i, log_i, alpha[k]])


def _fit_row(alpha, level, mu, guess):
    """Least squares of eq D.3 to one advance ratio's levels (Levenberg-Marquardt; I_2 = exp(q) > 0)."""

    def residuals(p, args):
        return bvi_trend_db(alpha, mu, p[0], jnp.exp(p[1]), jnp.exp(p[2]), p[3]) - level

    sol = optx.least_squares(residuals, optx.LevenbergMarquardt(rtol=1e-10, atol=1e-10), guess, max_steps=512,
                             throw=False)
    return sol.value, sol.result == optx.RESULTS.successful


class SemiEmpiricalModel(AbstractGroundNoiseModel):
    """The semi-empirical model of Appendix D: eq D.3 in alpha_TPP at the reference height, its
    four parameters interpolated in mu, plus the flight-condition-independent height law (eq D.4):

        SPL_av^Ground(z, mu, alpha) = SPL_o(mu) - 20 log10(1 + I_2(mu) mu^2 (alpha_0(mu) - alpha)^2)
                                      + Delta SPL(z, z_o).

    **Fields:** `mu` (the fitted advance ratios), per mu `spl_o_db`, `i21`, `i22` (rad^-2) and
    `alpha_tpp0_eff` (rad); `reference_height_ft` z_o and `height_coefficients` c_k of
    Delta SPL = sum_k c_k ln(z / z_o)^k; `report` (an `xarray.Dataset`) the fit's quality.

    **Interpolation in mu** (our choice; the seed is silent): each parameter along the natural
    cubic spline through its fitted values (C2, so the objective's gradient is smooth), mu
    clamped onto the fitted range; I_2 is held >= 0.
    """

    mu: Float[Array, " n_mu"]
    spl_o_db: Float[Array, " n_mu"]
    i21: Float[Array, " n_mu"]
    i22: Float[Array, " n_mu"]
    alpha_tpp0_eff: Float[Array, " n_mu"]
    height_coefficients: Float[Array, " k"]
    mu_spline: NaturalSpline
    reference_height_ft: float = eqx.field(static=True)
    aircraft_name: str = eqx.field(static=True)
    # Fit diagnostics (`report`): per mu, per height; None for a model built from parameters.
    fit_rms_db: Float[Array, " n_mu"] | None
    model_rms_db: Float[Array, " n_mu"] | None
    fit_converged: Float[Array, " n_mu"] | None
    height_ft: Float[Array, " n_z"] | None
    height_law_table_db: Float[Array, " n_z"] | None
    height_spread_db: Float[Array, " n_z"] | None
    height_spread_by_mu_db: Float[Array, " n_mu"] | None

    def __init__(self, mu, spl_o_db, i21, i22, alpha_tpp0_eff, height_coefficients=(), *,
                 reference_height_ft: float = 500.0, aircraft_name: str = "", **diagnostics):
        """The model of given parameters: per advance ratio `mu` (concrete, strictly increasing)
        SPL_o (dB), I_2,1 and I_2,2 (rad^-2, >= 0) and alpha_TPP,0,eff (rad); the height law's
        `height_coefficients` c_1, c_2, ... about `reference_height_ft` z_o. `fit` builds one from
        a table (and fills the diagnostics)."""
        self.mu = jnp.asarray(mu, dtype=float)
        self.mu_spline = NaturalSpline(np.asarray(mu, dtype=float))
        n = self.mu.shape[0]
        for name, value in (("spl_o_db", spl_o_db), ("i21", i21), ("i22", i22), ("alpha_tpp0_eff", alpha_tpp0_eff)):
            arr = jnp.asarray(value, dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"{name} has shape {arr.shape}: expected ({n},), one value per mu")
            setattr(self, name, arr)
        if np.any(np.asarray(self.i21) < 0) or np.any(np.asarray(self.i22) < 0):
            raise ValueError(f"i21 = {np.asarray(self.i21).tolist()}, i22 = {np.asarray(self.i22).tolist()} must be >= 0")
        self.height_coefficients = jnp.asarray(height_coefficients, dtype=float).reshape(-1)
        if not reference_height_ft > 0:
            raise ValueError(f"reference_height_ft = {reference_height_ft!r} must be > 0 ft")
        self.reference_height_ft = float(reference_height_ft)
        self.aircraft_name = str(aircraft_name)
        for name in ("fit_rms_db", "model_rms_db", "fit_converged", "height_ft", "height_law_table_db",
                     "height_spread_db", "height_spread_by_mu_db"):
            value = diagnostics.pop(name, None)
            setattr(self, name, None if value is None else jnp.asarray(value, dtype=float))
        if diagnostics:
            raise TypeError(f"unexpected keyword arguments {sorted(diagnostics)}")

    def parameters(self, mu: ArrayLike):
        """(SPL_o, I_2,1, I_2,2, alpha_TPP,0,eff) at advance ratio `mu` (any shape)."""
        w = self.mu_spline.weights(mu)
        return (w @ self.spl_o_db, jnp.maximum(w @ self.i21, 0.0), jnp.maximum(w @ self.i22, 0.0),
                w @ self.alpha_tpp0_eff)

    def __call__(self, z_ft, mu, alpha_tpp):
        z, mu, alpha = jnp.broadcast_arrays(*(jnp.asarray(a, dtype=float) for a in (z_ft, mu, alpha_tpp)))
        spl_o, i21, i22, alpha0 = self.parameters(mu)
        return bvi_trend_db(alpha, mu, spl_o, i21, i22, alpha0) + height_law_db(
            z, self.reference_height_ft, self.height_coefficients)

    @classmethod
    def fit(cls, table: xr.DataArray, *, reference_height_ft: float | None = None) -> "SemiEmpiricalModel":
        """Fit eq D.3 per advance ratio at the reference height and the height law of eq D.4.

        - Height law: D(z, mu, alpha) = table(z) - table(z_o) for every flight condition; its
          mean over the conditions, D(z), is fitted by least squares by sum_k c_k ln(z/z_o)^k;
          the report gives, per height and per mu, the largest |D(z, mu, alpha) - D(z)|: the
          seed's "independent of flight condition within about 1 dB".
        - Eq D.3: at each mu, (SPL_o, I_2,1, I_2,2, alpha_TPP,0,eff) by Levenberg-Marquardt
          (optimistix) to table(z_o, mu, :), started at the row's peak and -6 dB width.

        `reference_height_ft` z_o must be one of the table's heights (default: the middle one).
        """
        table = _check_table(table)
        heights = np.asarray(table["height_ft"].values, dtype=float)
        if reference_height_ft is None:
            z_index = heights.size // 2
        else:
            matches = np.flatnonzero(np.isclose(heights, reference_height_ft))
            if matches.size == 0:
                raise ValueError(
                    f"reference_height_ft = {reference_height_ft!r} is not one of the table's heights {heights.tolist()}"
                )
            z_index = int(matches[0])
        z_o = float(heights[z_index])
        mu = np.asarray(table["mu"].values, dtype=float)
        alpha = np.asarray(table["alpha_tpp"].values, dtype=float)
        level = np.asarray(table.values, dtype=float)

        # Height law (eq D.4).
        rel = level - level[z_index][None]  # (z, mu, alpha)
        mean = rel.mean(axis=(1, 2))
        degree = min(HEIGHT_LAW_DEGREE, heights.size - 1)
        s = jnp.log(jnp.asarray(heights) / z_o)
        design = jnp.stack([s ** (k + 1) for k in range(degree)], axis=-1) if degree else jnp.zeros((heights.size, 0))

        def height_residuals(c, args):
            return design @ c - jnp.asarray(mean)

        if degree:
            coefficients = optx.least_squares(
                height_residuals, optx.GaussNewton(rtol=1e-12, atol=1e-12), jnp.zeros(degree), throw=False
            ).value
        else:
            coefficients = jnp.zeros(0)
        deviation = np.abs(rel - mean[:, None, None])

        # Eq D.3 at z_o, every mu at once.
        row = level[z_index]
        guesses = jnp.asarray(np.stack([_initial_guess(alpha, row[j], mu[j]) for j in range(mu.size)]))
        params, ok = jax.vmap(_fit_row, in_axes=(None, 0, 0, 0))(
            jnp.asarray(alpha), jnp.asarray(row), jnp.asarray(mu), guesses
        )
        spl_o, i21, i22, alpha0 = params[:, 0], jnp.exp(params[:, 1]), jnp.exp(params[:, 2]), params[:, 3]
        fitted = jax.vmap(bvi_trend_db, in_axes=(None, 0, 0, 0, 0, 0))(jnp.asarray(alpha), jnp.asarray(mu), spl_o, i21,
                                                                       i22, alpha0)
        fit_rms = jnp.sqrt(jnp.mean((fitted - jnp.asarray(row)) ** 2, axis=-1))
        model = cls(
            mu, spl_o, i21, i22, alpha0, coefficients, reference_height_ft=z_o,
            aircraft_name=str(table.attrs.get("aircraft_name", "")),
            fit_rms_db=fit_rms, fit_converged=ok.astype(float), height_ft=jnp.asarray(heights),
            height_law_table_db=jnp.asarray(mean), height_spread_db=jnp.asarray(deviation.max(axis=(1, 2))),
            height_spread_by_mu_db=jnp.asarray(deviation.max(axis=(0, 2))),
        )
        everywhere = model(heights[:, None, None], mu[None, :, None], alpha[None, None, :])
        model_rms = jnp.sqrt(jnp.mean((everywhere - jnp.asarray(level)) ** 2, axis=(0, 2)))
        return eqx.tree_at(lambda m: m.model_rms_db, model, model_rms, is_leaf=lambda x: x is None)

    @property
    def report(self) -> xr.Dataset:
        """The fit's quality: per mu the rms error of eq D.3 at z_o (`fit_rms_db`), of the whole
        model over every height (`model_rms_db`), whether the least squares converged, the fitted
        parameters; per height the height law (table mean and fit) and its spread across flight
        conditions (`height_spread_db`, the largest |deviation|); per mu that spread's maximum."""
        if self.fit_rms_db is None:
            raise ValueError("report: this model was built from parameters, not fitted to a table (SemiEmpiricalModel.fit)")
        mu = {"mu": np.asarray(self.mu)}
        z = {"height_ft": np.asarray(self.height_ft)}
        data = {
            "spl_o_db": ("mu", np.asarray(self.spl_o_db), {"units": "dB", "long_name": "SPL_o (eq D.3)"}),
            "i21": ("mu", np.asarray(self.i21), {"units": "rad^-2", "long_name": "I_2,1 (alpha < alpha_0)"}),
            "i22": ("mu", np.asarray(self.i22), {"units": "rad^-2", "long_name": "I_2,2 (alpha > alpha_0)"}),
            "alpha_tpp0_eff_deg": ("mu", np.rad2deg(np.asarray(self.alpha_tpp0_eff)),
                                   {"units": "deg", "long_name": "alpha_TPP,0,eff"}),
            "fit_rms_db": ("mu", np.asarray(self.fit_rms_db), {"units": "dB", "long_name": "rms error of eq D.3 at z_o"}),
            "model_rms_db": ("mu", np.asarray(self.model_rms_db),
                             {"units": "dB", "long_name": "rms error of eq D.3 + D.4 over every height"}),
            "fit_converged": ("mu", np.asarray(self.fit_converged) > 0, {"long_name": "least squares converged"}),
            "height_spread_by_mu_db": ("mu", np.asarray(self.height_spread_by_mu_db),
                                       {"units": "dB", "long_name": "largest deviation from the height law"}),
            "height_law_table_db": ("height_ft", np.asarray(self.height_law_table_db),
                                    {"units": "dB", "long_name": "mean over flight conditions of table(z) - table(z_o)"}),
            "height_law_db": ("height_ft", np.asarray(height_law_db(self.height_ft, self.reference_height_ft,
                                                                    self.height_coefficients)),
                              {"units": "dB", "long_name": "fitted Delta SPL(z, z_o) (eq D.4)"}),
            "height_spread_db": ("height_ft", np.asarray(self.height_spread_db),
                                 {"units": "dB", "long_name": "largest |deviation| across flight conditions"}),
        }
        return xr.Dataset(data, coords={**mu, **z}, attrs={"reference_height_ft": self.reference_height_ft,
                                                           "aircraft_name": self.aircraft_name})
