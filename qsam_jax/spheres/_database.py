"""`SphereDatabase`: the stored matrix of radiation spheres (section 5.1.2), its metadata and selection;
its file is `_netcdf`'s, its layout `_schema`'s."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
from collections.abc import Mapping

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import Array, ArrayLike, Bool, Float

from .. import performance, source, units
from .._validation import _describe, check_choice, check_finite, check_number, check_range, is_concrete, refuse_if
from ..aircraft import Rotorcraft
from . import _checks, _netcdf, _select
from ._schema import FIELDS, METADATA, OPTIONAL_AXES, SYMBOLS, schema_version_of


class SphereDatabase(eqx.Module):
    """Radiation spheres over a rectangular (mu, alpha_TPP[, C_T][, M_H]) grid: Q-SAM's acoustic database (5.1.2).

    Each sphere (section 2.2.2, Fig. 2.5, 2.6) holds one-third-octave band levels `spl_db` in dB
    re 20 uPa at the points (psi, theta) of a sphere of radius `radius_ft` fixed to the medium and
    centred on the mid-interval hub position: psi uniform on [0, 2 pi) (periodic), 0 aft and
    positive in the rotor's direction of rotation; theta strictly ascending within [-pi/2, pi/6],
    negative below the tip-path plane. `mu` and `alpha_tpp` (rad) are strictly ascending.

    Q-SAM holds C_T and M_H constant over a database (section 5.1.1): `thrust_coefficient` and
    `hover_tip_mach` are then scalars (NaN when unknown). Either may instead be a grid axis, a
    strictly ascending 1-D coordinate of two or more values; `axes` lists the grid's axes in the
    order of `spl_db`'s leading dimensions (mu, alpha_tpp, then C_T, then M_H where present),
    and `at` takes a database's slice at one C_T or M_H. An axis of one value is stored as the
    scalar, so such a database is exactly one made at that value. `drag_coefficient` k_d
    places the constant-gamma_eff curves alpha_TPP = -k_d mu^2 - gamma_eff (eq 5.1) for
    `select(method="gamma-effective")`; NaN when unknown (no aircraft given).

    `complete` marks the spheres present; a partial database (an unfinished build) has NaN
    levels elsewhere, and selection refuses to use them. Metadata: `aircraft_json` (the
    `Rotorcraft`'s values and their sources), `model_json` (the parameters of the model that made
    the spheres), `schema_version` of the file layout (1 without C_T or M_H axes, 2 with them);
    `checksum` is a digest of it all.

    Make one with `from_arrays`, `build` or `load`; the fields are JAX arrays (differentiate
    `select` with respect to `spl_db`) and static strings.
    """

    mu: Float[Array, " n_mu"]
    alpha_tpp: Float[Array, " n_alpha"]
    psi: Float[Array, " n_psi"]
    theta: Float[Array, " n_theta"]
    band_hz: Float[Array, " n_band"]
    spl_db: Float[Array, "n_mu n_alpha *n_ct_n_mh n_psi n_theta n_band"]
    complete: Bool[Array, "n_mu n_alpha *n_ct_n_mh"]
    radius_ft: Float[Array, ""]
    drag_coefficient: Float[Array, ""]
    thrust_coefficient: Float[Array, ""] | Float[Array, " n_ct"]
    hover_tip_mach: Float[Array, ""] | Float[Array, " n_mh"]
    aircraft_name: str = eqx.field(static=True)
    aircraft_json: str = eqx.field(static=True)
    model_json: str = eqx.field(static=True)
    schema_version: int = eqx.field(static=True)

    @classmethod
    def from_arrays(
        cls,
        *,
        mu: Float[ArrayLike, " n_mu"],
        alpha_tpp: Float[ArrayLike, " n_alpha"],
        psi: Float[ArrayLike, " n_psi"],
        theta: Float[ArrayLike, " n_theta"],
        band_hz: Float[ArrayLike, " n_band"],
        spl_db: Float[ArrayLike, "n_mu n_alpha *n_ct_n_mh n_psi n_theta n_band"],
        radius_ft: Float[ArrayLike, ""],
        aircraft: Rotorcraft | None = None,
        model: Mapping | None = None,
        complete: Bool[ArrayLike, "n_mu n_alpha *n_ct_n_mh"] | None = None,
        drag_coefficient: float | None = None,
        thrust_coefficient: float | Float[ArrayLike, " n_ct"] | None = None,
        hover_tip_mach: float | Float[ArrayLike, " n_mh"] | None = None,
    ) -> SphereDatabase:
        """A database of measured, third-party or predicted spheres (the RNM-style use of Q-SAM).

        **Arguments:** the coordinates and levels as in the class description (angles in rad);
        `aircraft`, the `Rotorcraft` they belong to (it gives k_d, C_T and M_H, which the keyword
        arguments of those names override); `model`, a JSON-serialisable mapping of the
        parameters of the model or measurement; `complete`, which spheres `spl_db` holds
        (default all; the levels of the others are ignored).

        `thrust_coefficient` and `hover_tip_mach` are each a scalar, every sphere's value, or a
        1-D grid axis (strictly ascending; C_T > 0, 0 < M_H < 1): `spl_db` and `complete` then
        have its dimension after alpha_tpp, C_T's before M_H's. An axis of length 1 is kept as
        its scalar (its dimension dropped).

        The arrays keep their common float dtype (float32 inputs make a float32 database).
        Coordinates must be concrete; `spl_db` may be traced, so gradients can flow from
        selection back through this constructor.

        **Raises:** `ValueError` naming the argument for a wrong shape, a coordinate that is not
        strictly ascending or is out of range (psi in [0, 2 pi) and uniform, theta within
        [-pi/2, pi/6], band_hz > 0, mu >= 0, |alpha_tpp| < pi/2, the C_T and M_H axes as above),
        radius_ft <= 0, or a level that is not finite where `complete`.
        """
        dtype = _common_float_dtype(mu, alpha_tpp, psi, theta, band_hz, spl_db, radius_ft)
        name, aircraft_json, aircraft_k_d, aircraft_c_t, aircraft_m_h = aircraft_metadata(aircraft)
        return cls._checked(
            mu=jnp.asarray(mu, dtype),
            alpha_tpp=jnp.asarray(alpha_tpp, dtype),
            psi=jnp.asarray(psi, dtype),
            theta=jnp.asarray(theta, dtype),
            band_hz=jnp.asarray(band_hz, dtype),
            spl_db=jnp.asarray(spl_db, dtype),
            complete=complete,
            radius_ft=jnp.asarray(radius_ft, dtype),
            drag_coefficient=jnp.asarray(aircraft_k_d if drag_coefficient is None else drag_coefficient, dtype),
            thrust_coefficient=jnp.asarray(aircraft_c_t if thrust_coefficient is None else thrust_coefficient, dtype),
            hover_tip_mach=jnp.asarray(aircraft_m_h if hover_tip_mach is None else hover_tip_mach, dtype),
            aircraft_name=name,
            aircraft_json=aircraft_json,
            model_json=model_to_json(model),
        )

    @classmethod
    def _checked(cls, *, complete, **fields) -> SphereDatabase:
        """The database of `fields`, each checked (see `from_arrays`); missing spheres' levels become NaN."""
        mu = _checks.advance_ratio(fields.pop("mu"))
        alpha_tpp = _checks.tip_path_plane_angle(fields.pop("alpha_tpp"))
        psi, theta = source.check_sphere_grid(fields.pop("psi"), fields.pop("theta"))
        band_hz = _checks.band_centres(fields.pop("band_hz"))
        optional = {name: _checks.rotor_axis(name, fields.pop(name)) for name in OPTIONAL_AXES}
        axes = tuple(name for name, values in optional.items() if values.ndim == 1)
        grid = (mu.shape[0], alpha_tpp.shape[0], *(optional[name].shape[0] for name in axes))
        labels = ", ".join(("n_mu", "n_alpha", *(f"n_{SYMBOLS[name].lower().replace('_', '')}" for name in axes)))
        complete = jnp.ones(grid, dtype=bool) if complete is None else jnp.asarray(complete, dtype=bool)
        if complete.shape != grid:
            raise ValueError(f"complete must have shape ({labels}) = {grid}, got {complete.shape}")
        spl_db = fields.pop("spl_db")
        expected = (*grid, psi.shape[0], theta.shape[0], band_hz.shape[0])
        if spl_db.shape != expected:
            raise ValueError(
                f"spl_db must have shape ({labels}, n_psi, n_theta, n_band) = {expected}, got {spl_db.shape}"
            )
        # An axis of one value is that value held constant: the database one made at it is.
        for name in reversed(axes):
            if optional[name].shape[0] == 1:
                position = 2 + axes.index(name)
                optional[name] = optional[name][0]
                spl_db, complete = jnp.squeeze(spl_db, position), jnp.squeeze(complete, position)
        axes = tuple(name for name in axes if optional[name].ndim == 1)
        present = complete[(..., *(None,) * 3)]
        spl_db = jnp.where(present, check_finite("spl_db (where complete)", jnp.where(present, spl_db, 0.0)), jnp.nan)
        radius_ft = fields.pop("radius_ft")
        if radius_ft.ndim != 0:
            raise ValueError(f"radius_ft must be a scalar, got shape {radius_ft.shape}")
        return cls(
            mu=mu,
            alpha_tpp=alpha_tpp,
            psi=psi,
            theta=theta,
            band_hz=band_hz,
            spl_db=spl_db,
            complete=complete,
            radius_ft=check_range("radius_ft", radius_ft, 0.0, None, lower_inclusive=False, units="ft"),
            **optional,
            **fields,
            schema_version=schema_version_of(axes),
        )

    @property
    def axes(self) -> tuple[str, ...]:
        """The grid's axes, in the order of `spl_db`'s leading dimensions: ("mu", "alpha_tpp"), then
        "thrust_coefficient" and "hover_tip_mach" where the database varies over them."""
        return ("mu", "alpha_tpp", *(name for name in OPTIONAL_AXES if getattr(self, name).ndim == 1))

    # --- selection and averages ----------------------------------------------------------------

    def select(
        self,
        mu: Float[ArrayLike, "*batch"],
        alpha_tpp: Float[ArrayLike, "*batch"],
        *,
        thrust_coefficient: Float[ArrayLike, "*batch"] | None = None,
        hover_tip_mach: Float[ArrayLike, "*batch"] | None = None,
        clamp: bool = False,
        method: str = "bilinear",
    ) -> Float[Array, "*batch n_psi n_theta n_band"]:
        """The sphere at the quasi-static state (mu, alpha_tpp[, C_T][, M_H]), interpolated in energy (Appendix C).

        Mean-square pressures 10^(SPL/10) are interpolated, band by band at every (psi, theta),
        and the result returned in dB: between L1 and L2 the mid point is
        10 log10((10^(L1/10) + 10^(L2/10)) / 2), not their mean. `method`:

        - ``"bilinear"``: linear in mu and alpha_TPP on the rectangular grid (Fig. C.7, C.8);
          exact for energies bilinear in (mu, alpha_TPP), and the stored sphere at a node.
        - ``"gamma-effective"``: 1-D linear interpolation along the constant-gamma_eff curve
          alpha_TPP = -k_d mu^2 - gamma_eff through the query (Fig. C.8, eq 5.1), between its
          crossings with the neighbouring mu grid lines, each linear in alpha_TPP on its line.
          Needs `drag_coefficient` (a database made with an aircraft).

        Along a C_T or M_H axis the energies are, in addition, linear in that coordinate: the
        interpolation is multilinear over every axis of the grid (16 stored spheres with both).
        `thrust_coefficient` and `hover_tip_mach` are needed for a database with that axis; for
        one without it they may be left out, and if given must equal the database's value (a
        grid of one node: refused otherwise, unless clamping). With a C_T axis,
        ``"gamma-effective"`` uses the database's one k_d at every C_T (an assumption: the
        quasi-static k_d = f / (2 A C_T) of a rotor at T = W would change with C_T).

        Batched over the queries' broadcast shape; queries are cast to the database's float
        dtype. Differentiable with respect to every query coordinate and the database's
        `spl_db`. At an interior grid node the derivative is the one-sided one of the cell above
        it (the cell below at the upper end of the grid): the interpolant is only continuous there.

        **Raises:** `ValueError` naming mu, alpha_tpp, thrust_coefficient or hover_tip_mach, the
        value and the grid's range for queries outside the grid (`equinox.error_if` inside jit),
        unless `clamp=True` clips them onto it (for ``"gamma-effective"``, also the curve's
        crossings); `ValueError` if a query needs a sphere that `complete` says is missing, a C_T
        or M_H the database has an axis of is not given, or k_d is unknown for ``"gamma-effective"``.
        """
        check_choice("method", method, _select.METHODS)
        dtype = self.spl_db.dtype
        given = {"thrust_coefficient": thrust_coefficient, "hover_tip_mach": hover_tip_mach}
        axes, off_grid = self._rotor_queries(given, dtype, clamp=clamp, needed="select")
        mu = _select.in_grid("mu", jnp.asarray(check_number("mu", mu), dtype), self.mu, clamp=clamp)
        alpha_tpp = _select.in_grid(
            "alpha_tpp", jnp.asarray(check_number("alpha_tpp", alpha_tpp, "rad"), dtype), self.alpha_tpp, clamp=clamp,
            units="rad",
        )
        k_d = self.drag_coefficient
        if method == "gamma-effective":
            k_d = refuse_if(
                k_d,
                jnp.isnan(k_d),
                "method='gamma-effective' needs the database's drag_coefficient k_d = rho (Omega R)^2 f / (2 W), "
                "which is unknown (NaN): make the database with an aircraft, or pass drag_coefficient to from_arrays",
            )
        spl_db, outside, missing = _select.select(
            self.mu, self.alpha_tpp, self.spl_db, self.complete, k_d, mu, alpha_tpp, axes, method=method, clamp=clamp
        )
        for message, bad in off_grid:
            spl_db = refuse_if(spl_db, bad, message)
        if not clamp:
            spl_db = refuse_if(
                spl_db,
                outside,
                "alpha_tpp on the constant-gamma_eff curve through the query leaves the sphere database's "
                "alpha_tpp grid at a neighbouring mu grid line (clamp=True clamps)",
            )
        return refuse_if(
            spl_db,
            missing,
            "the query needs spheres that this sphere database does not have (complete is False there: "
            "an unfinished build); finish the build or query elsewhere",
        )

    def _rotor_queries(self, given: Mapping, dtype, *, clamp: bool, needed: str):
        """The (grid, query) of each C_T / M_H axis the database has, checked (`needed` says what
        needs them), and the (message, flag) refusals of values given for ones it does not have."""
        axes, off_grid = [], []
        for name, value in given.items():
            held = getattr(self, name)
            if held.ndim == 1:
                if value is None:
                    raise ValueError(
                        f"{name}: this sphere database has a {SYMBOLS[name]} axis ({_span(held)}), so {needed} "
                        f"needs {name}=; or take the database's slice at one {SYMBOLS[name]} with db.at({name}=...)"
                    )
                axes.append((held, _select.in_grid(name, jnp.asarray(check_number(name, value), dtype), held, clamp=clamp)))
            elif value is not None:
                value = jnp.asarray(value, dtype)
                if is_concrete(held) and np.isnan(held):
                    raise ValueError(
                        f"{name} = {_describe(value)} was given, but this sphere database's {name} is unknown (NaN): "
                        f"leave {name} out, or give the database its {SYMBOLS[name]}"
                    )
                # No axis: the spheres are all at the one value held, a grid of one node. Checked
                # now when concrete; in jit the flag is refused on the result (the value is unused).
                grid = held[None].astype(dtype)
                _select.in_grid(name, value, grid, clamp=clamp)
                bad = ~jnp.isfinite(value) if clamp else _select.off_grid(value, grid)
                message = f"{name} is NaN or not the sphere database's {name} (clamp=True clamps)"
                off_grid.append((message, jnp.any(bad)))
        return tuple(axes), off_grid

    def at(
        self,
        *,
        thrust_coefficient: Float[ArrayLike, ""] | None = None,
        hover_tip_mach: Float[ArrayLike, ""] | None = None,
        clamp: bool = False,
    ) -> SphereDatabase:
        """The database's slice at one C_T and/or M_H: spheres over the remaining axes, interpolated in energy.

        Along each axis given, the two stored spheres around the value are interpolated in
        energy, linearly in that coordinate (as `select` does), and the axis becomes the scalar
        coordinate holding the value; axes not given are kept. The result is what the ground
        mapping needs of a database with C_T or M_H axes: ``db.at(thrust_coefficient=c_t,
        hover_tip_mach=m_h)``. `db.at(thrust_coefficient=c).select(mu, alpha)` equals
        `db.select(mu, alpha, thrust_coefficient=c)`. A value given for an axis the database
        does not have must equal its held value (as in `select`). Differentiable with respect to
        the values and `spl_db`; a slice sphere is missing (`complete` False) where a stored
        sphere it needs is.

        **Raises:** `ValueError` naming the argument, its value and the axis' range for a value
        outside the axis (unless `clamp=True` clips it onto it) or not a scalar.
        """
        given = {"thrust_coefficient": thrust_coefficient, "hover_tip_mach": hover_tip_mach}
        for name, value in given.items():
            if value is not None and jnp.ndim(value) != 0:
                raise ValueError(f"{name} must be a scalar for at, got shape {jnp.shape(value)}")
        dtype = self.spl_db.dtype
        spl_db, complete, kept = self.spl_db, self.complete, list(self.axes)
        values = {}
        for name, value in given.items():
            if value is None:
                continue
            axes, off_grid = self._rotor_queries({name: value}, dtype, clamp=clamp, needed="at")
            if off_grid:  # an axis the database does not have: checked, nothing to interpolate
                (message, bad), = off_grid
                spl_db = refuse_if(spl_db, bad, message)
                continue
            (grid, x), = axes
            spl_db, complete = _select.along_axis(spl_db, complete, kept.index(name), grid, x)
            kept.remove(name)
            values[name] = x
        fields = {name: getattr(self, name) for name in FIELDS if name not in ("spl_db", "complete")}
        metadata = {name: getattr(self, name) for name in ("aircraft_name", "aircraft_json", "model_json")}
        return SphereDatabase._checked(**{**fields, **values}, spl_db=spl_db, complete=complete, **metadata)

    def check_mu_alpha_only(self, purpose: str) -> None:
        """Refuse, naming `purpose`, a database with a C_T or M_H axis where spheres over (mu, alpha_TPP)
        alone are needed (the ground mapping's element states have no C_T or M_H).

        **Raises:** `ValueError` naming each axis, its range, and how to take a slice (`at`).
        """
        extra = [name for name in self.axes if name in OPTIONAL_AXES]
        if extra:
            described = " and ".join(f"a {SYMBOLS[name]} axis ({_span(getattr(self, name))})" for name in extra)
            call = ", ".join(f"{name}=..." for name in extra)
            raise ValueError(
                f"{purpose} needs a sphere database over (mu, alpha_tpp) alone, but this one also has {described}: "
                f"take its slice at one value with db.at({call}), which interpolates the spheres in energy"
            )

    def cell_area_weights(self) -> Float[Array, "n_psi n_theta"]:
        """dA_j / A_s of every (psi, theta) cell (see `qsam_jax.source.cell_area_weights`)."""
        return source.cell_area_weights(self.psi, self.theta)

    def average_power_db(self) -> Float[Array, "n_mu n_alpha *n_ct_n_mh"]:
        """P_av (eq 2.21, 5.2) of every sphere (over every grid axis), bands summed in energy; NaN where a
        sphere is missing."""
        return source.average_power_db(self.spl_db, self.psi, self.theta)

    # --- identity, file and dataset ------------------------------------------------------------

    @property
    def checksum(self) -> str:
        """sha256 (hex) over every array (canonical float64 little-endian) and the metadata.

        Computed from the values held, so it always describes them; `save` records it and
        `load` checks it. A float32 database hashes its float32 values (exactly upcast).
        """
        return _netcdf.checksum(self._arrays(), self._metadata())

    def _arrays(self) -> dict[str, Array]:
        return {name: getattr(self, name) for name in FIELDS}

    def _metadata(self) -> dict[str, str | int]:
        return {name: getattr(self, name) for name in METADATA}

    def to_dataset(self) -> xr.Dataset:
        """The database as an `xarray.Dataset` (CF-style `units` and `long_name` on every variable).

        Coordinates mu, alpha_tpp, psi, theta, band_hz and the scalar coordinates radius_ft,
        thrust_coefficient, hover_tip_mach (or, for a C_T or M_H axis, that dimension's
        coordinate); data variables spl_db (mu, alpha_tpp[, thrust_coefficient][, hover_tip_mach],
        psi, theta, band_hz), complete (the grid's axes) and drag_coefficient; the metadata and
        `checksum` as global attributes (the JSON ones as strings).
        """
        return _netcdf.to_dataset(self._arrays(), self._metadata(), self.axes[2:])

    @classmethod
    def from_dataset(cls, dataset: xr.Dataset) -> SphereDatabase:
        """The database a `to_dataset` dataset (possibly edited, e.g. subset with `.sel`) describes.

        Checks the schema version and the arrays as `from_arrays` does; the `checksum` attribute
        is not checked here (`load` does). A C_T or M_H dimension is an axis of the database
        (one selected to a scalar, e.g. ``.sel(thrust_coefficient=0.005)``, is not), and the
        database's `schema_version` is the one its layout needs.
        """
        return cls._checked(**_netcdf.dataset_fields(dataset))

    def save(self, path: str | os.PathLike[str]) -> pathlib.Path:
        """Write the database as a netCDF file (`to_dataset`), atomically; returns the path.

        The file is self-describing: ``xarray.open_dataset(path)`` reads it without this library.
        """
        return _netcdf.write(self.to_dataset(), path)


def load(path: str | os.PathLike[str]) -> SphereDatabase:
    """Read a database that `SphereDatabase.save` (or `build`) wrote.

    **Raises:** `FileNotFoundError` if there is no such file; `ValueError` if it is not a
    readable netCDF sphere database, has another schema version, or its content does not match
    its recorded checksum (the file is corrupt).
    """
    return SphereDatabase.from_dataset(_netcdf.read(path))


# --- helpers -------------------------------------------------------------------------------


def _span(axis) -> str:
    """A grid axis as "first to last, n values" (its length alone when traced)."""
    if not is_concrete(axis):
        return f"{axis.shape[0]} values"
    values = np.asarray(axis)
    return f"{values[0]:g} to {values[-1]:g}, {values.size} values"


def _common_float_dtype(*values) -> np.dtype:
    """The float dtype JAX's standard promotion gives `values` (integers promote to the default float)."""
    with jax.numpy_dtype_promotion("standard"):
        dtype = jnp.result_type(*(jnp.asarray(value) for value in values))
    return dtype if jnp.issubdtype(dtype, jnp.floating) else jnp.result_type(float)


def _canonical_json(document) -> str:
    return json.dumps(document, sort_keys=True, separators=(",", ":"), allow_nan=True)


def aircraft_metadata(aircraft: Rotorcraft | None) -> tuple[str, str, float, float, float]:
    """(name, JSON of every value and source, k_d, C_T, M_H) of `aircraft`; ("", "{}", NaN...) for None.

    k_d = rho (Omega R)^2 f / (2 W) = D / W at mu = 1 (eq 3.13, 5.1), C_T and M_H (eq 2.22) at the
    seed's sea-level constants, as Q-SAM holds them (section 5.1.1).
    """
    if aircraft is None:
        return "", "{}", math.nan, math.nan, math.nan
    if not isinstance(aircraft, Rotorcraft):
        raise ValueError(f"aircraft must be a qsam_jax.aircraft.Rotorcraft or None, got {type(aircraft).__name__}")
    values = {
        field.name: getattr(aircraft, field.name) for field in dataclasses.fields(aircraft) if field.name != "sources"
    }
    document = {
        **{key: value if isinstance(value, str | int) else float(value) for key, value in values.items()},
        "sources": dict(aircraft.sources),
    }
    k_d = performance.drag_over_weight(
        aircraft.tip_speed_ft_s, aircraft.flat_plate_area_ft2, aircraft.weight_lb, units.AIR_DENSITY_SLUG_FT3
    )
    return (
        aircraft.name,
        _canonical_json(document),
        float(k_d),
        float(aircraft.thrust_coefficient()),
        float(aircraft.hover_tip_mach()),
    )


def model_to_json(model: Mapping | None, argument: str = "model") -> str:
    """Canonical JSON (sorted keys) of the model parameters; `ValueError` naming `argument` if not serialisable."""
    if model is None:
        return "{}"
    if not isinstance(model, Mapping):
        raise ValueError(f"{argument} must be a mapping of parameter names to JSON values, got {type(model).__name__}")
    try:
        return _canonical_json(dict(model))
    except TypeError as error:
        raise ValueError(
            f"{argument} must hold JSON-serialisable values (numbers, strings, lists, mappings): {error}"
        ) from error
