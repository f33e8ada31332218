"""A sphere database's file: its `xarray.Dataset` (CF-style netCDF), its checksum, atomic writing
and checked reading. The database itself (`_database.SphereDatabase`) goes through these as
name -> array and name -> metadata mappings, laid out as `_schema` says."""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping

import jax.numpy as jnp
import numpy as np
import xarray as xr

from .. import __version__
from .._io import atomic_path
from ._checksum import content_checksum
from ._schema import AXIS_LONG_NAMES, DATA_VARIABLES, FIELDS, METADATA, OPTIONAL_AXES, SCHEMA_VERSION, field_dims

# How to recompute the checksum without this library: the `comment` attribute of every file.
CHECKSUM_RECIPE = (
    "spl_db is the one-third-octave band SPL over one rotor revolution on a sphere fixed to the medium, "
    "centred on the mid-interval hub position, its theta = 0 plane parallel to the tip-path plane; "
    "spheres where complete is 0 are missing (NaN). checksum: sha256 over, for each of mu, alpha_tpp, "
    "psi, theta, band_hz, spl_db, complete, radius_ft, drag_coefficient, thrust_coefficient, "
    "hover_tip_mach in turn, its name and shape (e.g. 'mu(3,)') and a NUL byte, then its values as "
    "float64 little-endian (NaN as 0x7ff8000000000000); then for each of aircraft_name, aircraft_json, "
    "model_json, schema_version its name, a NUL byte, its value and a NUL byte (UTF-8)."
)


def checksum(arrays: Mapping[str, object], metadata: Mapping[str, object]) -> str:
    """sha256 (hex) over the `FIELDS` arrays (canonical float64 little-endian) and the `METADATA`, in order."""
    return content_checksum(arrays.items(), ((name, str(value)) for name, value in metadata.items()))


def to_dataset(arrays: Mapping[str, object], metadata: Mapping[str, str | int], optional_axes: tuple[str, ...]) -> xr.Dataset:
    """The dataset of a database's `FIELDS` arrays and `METADATA`, whose grid has the `optional_axes` too."""
    variables = {  # copies, so that the dataset can be edited
        name: (
            field_dims(name, optional_axes),
            np.array(arrays[name]),
            {"units": unit, "long_name": AXIS_LONG_NAMES[name] if name in optional_axes else long_name},
        )
        for name, (_, unit, long_name) in FIELDS.items()
    }
    attrs = {
        "title": "qsam_jax radiation-sphere database (Q-SAM acoustic database, section 5.1.2)",
        "Conventions": "CF-1.10",
        "source": f"qsam_jax {__version__}",
        **metadata,
        "checksum": checksum(arrays, metadata),
        "comment": CHECKSUM_RECIPE,
    }
    return xr.Dataset({name: variables.pop(name) for name in DATA_VARIABLES}, coords=variables, attrs=attrs)


def dataset_fields(dataset: xr.Dataset) -> dict[str, object]:
    """The `FIELDS` arrays (JAX, in the database's dimension order) and the metadata but the schema
    version of a `to_dataset` dataset; its schema version and variables checked, not its checksum."""
    check_schema(dataset, "the dataset")
    missing = [name for name in FIELDS if name not in dataset.variables]
    if missing:
        raise ValueError(f"the dataset lacks the sphere database variable(s) {', '.join(missing)}")
    optional = tuple(name for name in OPTIONAL_AXES if name in dataset.dims)
    arrays = {name: jnp.asarray(dataset[name].transpose(*field_dims(name, optional)).values) for name in FIELDS}
    metadata = {name: dataset.attrs[name] for name in METADATA if name != "schema_version"}
    return {**arrays, **metadata}


def write(dataset: xr.Dataset, path: str | os.PathLike[str]) -> pathlib.Path:
    """Write `dataset` as a netCDF file at `path`, atomically (never half-written); returns the path."""
    path = pathlib.Path(path)
    with atomic_path(path) as temporary:
        dataset.to_netcdf(temporary)
    return path


def read(path: str | os.PathLike[str]) -> xr.Dataset:
    """The dataset of a sphere database file, its schema version and checksum checked (see `load`)."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"sphere database {str(path)!r} does not exist or is not a file")
    try:
        with xr.open_dataset(path) as opened:
            dataset = opened.load()
    except (OSError, ValueError) as error:
        raise ValueError(f"{path}: not a readable netCDF file, so not a sphere database ({error})") from error
    check_schema(dataset, str(path))
    # Verified on the file's own values, before any conversion to this process's JAX dtype.
    actual = checksum(
        {name: dataset[name].values for name in FIELDS if name in dataset.variables},
        {name: dataset.attrs.get(name, "") for name in METADATA},
    )
    if actual != dataset.attrs.get("checksum"):
        raise ValueError(
            f"{path}: the file is corrupt: its contents hash to {actual[:16]}..., not to the checksum it "
            f"records ({str(dataset.attrs.get('checksum'))[:16]}...)"
        )
    return dataset


def check_schema(dataset: xr.Dataset, where: str) -> None:
    """Refuse a dataset that is not a sphere database of a schema version this library reads."""
    version = dataset.attrs.get("schema_version")
    if version is None:
        raise ValueError(f"{where} is not a qsam_jax sphere database (it has no schema_version attribute)")
    if not 1 <= int(version) <= SCHEMA_VERSION:
        raise ValueError(
            f"{where} has sphere database schema_version {int(version)}; this qsam_jax reads versions 1 to "
            f"{SCHEMA_VERSION} (a newer qsam_jax wrote it)"
        )
