"""The parameters of the Appendix-A trim model that a `Rotorcraft` does not hold, and their files.

A trim file (``qsam_jax/data/trim/<aircraft>.toml``) has the layout of the aircraft files
(`qsam_jax.aircraft`): every number is a table ``{value, unit, source[, note]}``, converted to
the seed's units (ft, slug, rad) and range-checked, unknown or missing keys refused:

```toml
name = "Bell206B"
coning_model = "precone"          # or "flap-equation"

[rotor.twist]
value = -10.0
unit = "deg"
source = "..."
note = "..."                      # optional
```

| section | entries |
| --- | --- |
| `rotor` | `twist`, `lift_curve_slope`, `profile_drag_coefficient`, `precone`, `lock_number`, `hinge_offset` (must be 0), `root_cutout`, `tip_loss`, `shaft_tilt` (positive aft) |
| `geometry` | `hub_height` (above the c.g.), `hub_forward_of_cg`, `pitch_inertia` |
| `stabilizer` | `area`, `span`, `lift_curve_slope`, `arm` (aft of the c.g.), `incidence`, `downwash_factor` |
| `fuselage` | `drag_area_slope`, `drag_area_curvature`, `lift_area`, `lift_area_slope`, `moment_volume`, `moment_volume_slope` (the polynomials of Appendix A divided by the dynamic pressure) |
"""

from __future__ import annotations

import functools
import importlib.resources
import math
import os
import pathlib
import tomllib
from collections.abc import Mapping
from importlib.resources.abc import Traversable
from typing import Literal

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .. import units
from ..aircraft import AREA, DIMENSIONLESS, LENGTH, AircraftDataError, Dimension, Quantity, check_document
from ._rotor_blade_element import CONING_MODELS

Scalar = Float[Array, ""]

_DEG = units.RAD_PER_DEG
ANGLE = Dimension("rad", {"rad": 1.0, "deg": _DEG})
PER_ANGLE = Dimension("1/rad", {"1/rad": 1.0, "1/deg": 1.0 / _DEG})
AREA_PER_ANGLE = Dimension("ft^2/rad", {"ft^2/rad": 1.0, "ft^2/deg": 1.0 / _DEG})
AREA_PER_ANGLE_SQUARED = Dimension("ft^2/rad^2", {"ft^2/rad^2": 1.0, "ft^2/deg^2": 1.0 / _DEG**2})
VOLUME = Dimension("ft^3", {"ft^3": 1.0, "m^3": LENGTH.factors["m"] ** 3})
VOLUME_PER_ANGLE = Dimension("ft^3/rad", {"ft^3/rad": 1.0, "ft^3/deg": 1.0 / _DEG})
_KG_PER_SLUG = 14.59390293720636  # 1 slug = 1 lbf s^2 / ft
INERTIA = Dimension("slug ft^2", {"slug ft^2": 1.0, "kg m^2": LENGTH.factors["m"] ** 2 / _KG_PER_SLUG})

_Q = Quantity
_SECTIONS: Mapping[str, Mapping[str, Quantity]] = {
    "rotor": {
        "twist": _Q("twist", ANGLE, -0.6, 0.6),
        "lift_curve_slope": _Q("lift_curve_slope", PER_ANGLE, 0.0, 2.0 * math.pi * 1.2, lower_inclusive=False),
        "profile_drag_coefficient": _Q("profile_drag_coefficient", DIMENSIONLESS, 0.0, 0.05),
        "precone": _Q("precone", ANGLE, 0.0, 10.0 * _DEG),
        "lock_number": _Q("lock_number", DIMENSIONLESS, 0.0, 20.0, lower_inclusive=False),
        "hinge_offset": _Q("hinge_offset", DIMENSIONLESS, 0.0, 0.0),
        "root_cutout": _Q("root_cutout", DIMENSIONLESS, 0.0, 0.5, upper_inclusive=False),
        "tip_loss": _Q("tip_loss", DIMENSIONLESS, 0.5, 1.0, lower_inclusive=False),
        "shaft_tilt": _Q("shaft_tilt", ANGLE, -15.0 * _DEG, 15.0 * _DEG),
    },
    "geometry": {
        "hub_height": _Q("hub_height_ft", LENGTH, 0.0, 30.0),
        "hub_forward_of_cg": _Q("hub_forward_of_cg_ft", LENGTH, -10.0, 10.0),
        "pitch_inertia": _Q("pitch_inertia_slug_ft2", INERTIA, 0.0, None, lower_inclusive=False),
    },
    "stabilizer": {
        "area": _Q("stabilizer_area_ft2", AREA, 0.0, None),
        "span": _Q("stabilizer_span_ft", LENGTH, 0.0, None, lower_inclusive=False),
        "lift_curve_slope": _Q("stabilizer_lift_slope", PER_ANGLE, 0.0, 2.0 * math.pi * 1.2),
        "arm": _Q("stabilizer_arm_ft", LENGTH, 0.0, 100.0),
        "incidence": _Q("stabilizer_incidence", ANGLE, -20.0 * _DEG, 20.0 * _DEG),
        "downwash_factor": _Q("stabilizer_downwash_factor", DIMENSIONLESS, 0.0, 2.0),
    },
    "fuselage": {
        "drag_area_slope": _Q("fuselage_drag_area_slope_ft2", AREA_PER_ANGLE),
        "drag_area_curvature": _Q("fuselage_drag_area_curvature_ft2", AREA_PER_ANGLE_SQUARED),
        "lift_area": _Q("fuselage_lift_area_ft2", AREA, None, None),
        "lift_area_slope": _Q("fuselage_lift_area_slope_ft2", AREA_PER_ANGLE),
        "moment_volume": _Q("fuselage_moment_volume_ft3", VOLUME),
        "moment_volume_slope": _Q("fuselage_moment_volume_slope_ft3", VOLUME_PER_ANGLE),
    },
}


class TrimParameters(eqx.Module):
    """Blade, hub, airframe and empennage data of the Appendix-A trim model (seed's units, rad).

    Numeric fields are JAX scalars, so trim outputs can be differentiated with respect to any
    of them. Sign conventions: `shaft_tilt` theta_S positive aft (nomenclature), `twist`
    theta_tw per unit r (negative washes out the tip), `hub_forward_of_cg_ft` positive when the
    hub is ahead of the c.g., `stabilizer_arm_ft` positive aft. The fuselage polynomials of
    Appendix A are stored divided by the dynamic pressure q = rho V^2 / 2:
    D_F = q (f_o + f_1 alpha_F + f_2 alpha_F^2), L_F = q (l_0 + l_1 alpha_F),
    M_F = q (m_0 + m_1 alpha_F), with f_o the `Rotorcraft`'s flat plate area.
    """

    name: str = eqx.field(static=True)
    coning: Literal["precone", "flap-equation"] = eqx.field(static=True)
    twist: Scalar
    lift_curve_slope: Scalar
    profile_drag_coefficient: Scalar
    precone: Scalar
    lock_number: Scalar
    root_cutout: Scalar
    tip_loss: Scalar
    shaft_tilt: Scalar
    hub_height_ft: Scalar
    hub_forward_of_cg_ft: Scalar
    pitch_inertia_slug_ft2: Scalar
    stabilizer_area_ft2: Scalar
    stabilizer_span_ft: Scalar
    stabilizer_lift_slope: Scalar
    stabilizer_arm_ft: Scalar
    stabilizer_incidence: Scalar
    stabilizer_downwash_factor: Scalar
    fuselage_drag_area_slope_ft2: Scalar
    fuselage_drag_area_curvature_ft2: Scalar
    fuselage_lift_area_ft2: Scalar
    fuselage_lift_area_slope_ft2: Scalar
    fuselage_moment_volume_ft3: Scalar
    fuselage_moment_volume_slope_ft3: Scalar
    sources: tuple[tuple[str, str], ...] = eqx.field(static=True, default=())

    def source_of(self, field: str) -> str:
        """Where the value of `field` comes from (``"<value> <unit>: <source>[; <note>]"``)."""
        return dict(self.sources).get(field, "not recorded")


def _built_in_trim_files() -> dict[str, Traversable]:
    folder = importlib.resources.files("qsam_jax") / "data" / "trim"
    return {f.name.removesuffix(".toml"): f for f in folder.iterdir() if f.name.endswith(".toml")}


def available_trim_parameters() -> tuple[str, ...]:
    """Names of the aircraft with built-in trim parameters (``qsam_jax/data/trim``), sorted."""
    return tuple(sorted(_built_in_trim_files()))


def load_trim_parameters(aircraft: str | os.PathLike[str] = "Bell206B") -> TrimParameters:
    """The trim parameters of a built-in aircraft (by its `Rotorcraft.name`) or of a TOML file.

    Built-in files are read once and kept (`trim` asks for them on every call); a path is read
    each time.

    **Raises:** `qsam_jax.aircraft.AircraftDataError` (a `ValueError`) naming the file and the
    entry for a missing or unknown key, a wrong unit, a value out of range, a non-zero hinge
    offset (the closed-form rotor model is for zero offset) or a root cut-out not inboard of
    the tip-loss station; also for a name that is neither built in nor a file.
    """
    name = os.fspath(aircraft)
    if name in _built_in_trim_files():
        return _built_in(name)
    path = pathlib.Path(name)
    if not path.is_file():
        raise AircraftDataError(
            f"no trim parameters for {name!r}; built in: {', '.join(map(repr, available_trim_parameters()))}, "
            "or give the path of a trim TOML file"
        )
    return _read(path, str(path))


@functools.cache
def _built_in(name: str) -> TrimParameters:
    return _read(_built_in_trim_files()[name], f"built-in trim parameters {name!r}")


def _read(file: Traversable | pathlib.Path, label: str) -> TrimParameters:
    try:
        return _parse(tomllib.loads(file.read_text(encoding="utf-8")))
    except (tomllib.TOMLDecodeError, ValueError) as error:  # ours or check_range's: say which file
        raise AircraftDataError(f"{label}: {error}") from error


def _parse(document: Mapping) -> TrimParameters:
    name, values = check_document(document, _SECTIONS, required=("coning_model",))
    coning = document["coning_model"]
    if coning not in CONING_MODELS:
        raise AircraftDataError(f"coning_model = {coning!r} is not one of {list(CONING_MODELS)!r}")
    if values["root_cutout"].value >= values["tip_loss"].value:
        raise AircraftDataError("rotor.root_cutout must be inboard of rotor.tip_loss")
    del values["hinge_offset"]  # checked to be zero: the model has no offset term
    return TrimParameters(
        name=name,
        coning=coning,
        sources=tuple((field, entry.source) for field, entry in values.items()),
        **{field: jnp.asarray(entry.value, dtype=float) for field, entry in values.items()},
    )
