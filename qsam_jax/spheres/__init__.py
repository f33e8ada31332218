"""The radiation-sphere database: Q-SAM's stored matrix of spheres and sphere selection.

Section 5.1.2 and Appendix C ("Aero-Acoustic module", "The Sphere Selection module") of the
dissertation. A radiation sphere (section 2.2.2, Fig. 2.5, 2.6) holds the one-third-octave band
levels a rotor radiates over one revolution in steady flight, on a sphere fixed to the medium;
the database holds one sphere per (mu, alpha_TPP) point of a rectangular grid, C_T and M_H
held constant (section 5.1.1) -- or, optionally, also over a C_T and/or an M_H axis.

```python
import qsam_jax as qs

db = qs.spheres.SphereDatabase.from_arrays(mu=..., alpha_tpp=..., psi=..., theta=..., band_hz=...,
                                            spl_db=..., radius_ft=..., aircraft=ac)  # measured or predicted
db = qs.spheres.build(ac, mu=..., alpha_tpp=..., path="ah1.nc", workers=2)    # batch, resumable
db = qs.spheres.load("ah1.nc"); db.save("copy.nc"); db.to_dataset()            # netCDF, xarray
db.select(mu, alpha_tpp)            # (*batch, n_psi, n_theta, n_band) dB, energy-interpolated
db.select(mu, alpha_tpp, method="gamma-effective")   # along constant-gamma_eff curves (Fig. C.8)
db = qs.spheres.build(ac, mu=..., alpha_tpp=..., thrust_coefficient=[...], path=...)  # a C_T axis too
db.select(mu, alpha_tpp, thrust_coefficient=c_t)   # multilinear in energy over every axis
db.at(thrust_coefficient=c_t, hover_tip_mach=m_h)  # the (mu, alpha_TPP) slice the ground mapping takes
db.average_power_db()               # P_av (eq 2.21, 5.2) of every sphere
qs.spheres.average_power_db(spl_db, psi, theta)  # = qs.source.average_power_db; cell_area_weights too
qs.spheres.build_status("ah1.nc")   # an unfinished build's progress (a running one holds ah1.nc.parts/build.lock)
qs.spheres.small_database()         # the cached small AH-1 database of the demo and the trend checks
```

Files are netCDF with CF-style attributes; ``xarray.open_dataset`` reads them without this
library. Their `checksum` attribute is a sha256 over every array as canonical float64
little-endian bytes and the metadata (`qsam_jax.spheres._checksum`), checked by `load`.
"""

from ..source import average_power_db, cell_area_weights  # P_av is a sphere's: re-exported here
from ._build import MAX_SPHERES, BuildStatus, PrecisionMismatchError, build, build_status, default_sphere_fn
from ._parts import BuildLockedError
from ._database import SphereDatabase, load
from ._energy_table import EnergyTable
from ._schema import GRID_AXES, SCHEMA_VERSION
from ._select import METHODS
from ._small import SMALL_AIRCRAFT, SMALL_ALPHA_TPP_DEG, SMALL_MODEL, SMALL_MU, cache_dir, small_database, small_database_path

__all__ = [
    "GRID_AXES",
    "MAX_SPHERES",
    "METHODS",
    "SMALL_AIRCRAFT",
    "SMALL_ALPHA_TPP_DEG",
    "SMALL_MODEL",
    "SMALL_MU",
    "SCHEMA_VERSION",
    "BuildLockedError",
    "BuildStatus",
    "EnergyTable",
    "PrecisionMismatchError",
    "SphereDatabase",
    "average_power_db",
    "build",
    "build_status",
    "cache_dir",
    "cell_area_weights",
    "default_sphere_fn",
    "load",
    "small_database",
    "small_database_path",
]
