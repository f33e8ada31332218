"""The small AH-1 sphere database that the demo, the ground-trend tests and the notebooks share.

It is built once with `qsam_jax.spheres.build` into a cache folder and reused: a build is
resumable and returns a finished database unchanged, so the cache needs no bookkeeping of its
own. The file name carries a hash of everything that made it (aircraft data, grid, source
model settings, and the code of the packages that compute spheres), so a changed model never
reads a stale file. The spheres are always computed
in float32, so the float64 test suite and the float32 command line share one file:
tests/source/test_sphere.py asserts the source model's float32 band levels within 0.1 dB of
float64 within 30 dB of a sphere's maximum, and within 0.05 dB within 60 dB
(`test_float32_keeps_the_kilohertz_bands_at_25_radii`).
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib

import jax
import numpy as np

from .. import __version__, aircraft, units
from .._cache import cache_dir
from ._build import build
from ._database import SphereDatabase, load

SMALL_AIRCRAFT = "AH-1"
# The grid covers the chapter-5 approaches the demo and the trend checks fly: the -2 to -8 deg
# descents at 73 kt (mu = 0.165, alpha_TPP -1.4 to +6.6 deg), the 93 -> 53 kt 0.05 g
# deceleration at -6 deg (mu 0.12 to 0.21, alpha_TPP up to +8.1 deg), and that deceleration
# flown by strategy 2 in 20 kt winds (section 5.3.4: 113 kt airspeed in the headwind, mu 0.255;
# 33 kt at the end in the tailwind, mu 0.075 and alpha_TPP +12.2 deg); the SEL_av sweep of
# Fig. 5.16 reaches alpha_TPP +13.5 deg at mu = 0.10 and R/S ~ 1100 ft/min.
# The grid is fine enough that the ground trends no longer depend on it: our P_av has features
# about 1 deg wide in alpha_TPP (the interactions' peaks; at mu 0.12 two, at 6.0 and 7.5 deg), and
# its ridge moves by up to 1.5 deg of alpha_TPP per 0.01 of mu at low speed, so linear
# interpolation in energy smooths it unless both steps are small. On the earlier 0.02 x 1.5 deg
# grid (143 spheres) the trend approaches' SEL_av were up to 4.6 dB off; at this 0.01 x 0.25 deg
# (1533 spheres) halving the mu step moves them by at most 0.65 dB (the -6 deg tailwind of
# strategy 1) and halving the alpha_TPP step by at most 0.2 dB (tests/ground/test_seed_trends.py).
SMALL_MU = np.linspace(0.06, 0.26, 21)
SMALL_ALPHA_TPP_DEG = np.linspace(-4.5, 13.5, 73)
# Coarser than the seed's source model (BVISourceModel defaults) where that costs little: a
# 10 deg sphere grid, 1 deg azimuth steps and bands to 2.5 kHz, which hold the A-weighted BVI
# energy (its peak bands are 0.5-2 kHz for the AH-1). The wake step and span stations are the
# model's converged 2.5 deg and 64 (tests/source/test_convergence.py). With the compiled kernels
# the 1533 spheres build in under three minutes with two worker processes on two cores (165 s,
# compilation included; about 4 minutes in one process), on the XLA path in about 40 minutes
# (1.5 s a sphere).
SMALL_MODEL = {
    "wake_step_deg": 2.5,
    "span_stations": 64,
    "resolution_deg": 10.0,
    "azimuth_step_deg": 1.0,
    "samples_per_revolution": 2048,
    "band_max_hz": 2500.0,
}


# The packages whose code decides a sphere's values: any edit to them names a new cache file.
_SPHERE_CODE = ("source", "performance", "atmosphere")


def _code_digest() -> str:
    """sha256 of the sphere-making code and of the aircraft's data file."""
    root = pathlib.Path(__file__).parents[1]
    files = [
        path for package in _SPHERE_CODE for pattern in ("*.py", "*.cc") for path in sorted((root / package).glob(pattern))
    ]
    files.append(root / "data" / "aircraft" / f"{SMALL_AIRCRAFT}.toml")
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def small_database_path(folder: str | os.PathLike[str] | None = None) -> pathlib.Path:
    """The file `small_database` builds or reuses, in `folder` (default `cache_dir()`)."""
    made_of = {
        "aircraft": SMALL_AIRCRAFT,
        "mu": SMALL_MU.tolist(),
        "alpha_tpp_deg": SMALL_ALPHA_TPP_DEG.tolist(),
        "model": SMALL_MODEL,
        "qsam_jax_version": __version__,
        "code": _code_digest(),
    }
    digest = hashlib.sha256(json.dumps(made_of, sort_keys=True).encode()).hexdigest()[:12]
    return pathlib.Path(folder or cache_dir()) / f"small-{SMALL_AIRCRAFT}-{digest}.nc"


def small_database(
    folder: str | os.PathLike[str] | None = None, *, workers: int = 1, progress: bool = True
) -> SphereDatabase:
    """The small AH-1 database (`SMALL_MU` x `SMALL_ALPHA_TPP_DEG`, source model `SMALL_MODEL`),
    built on first use (about 4 min on two cores; 165 s with `workers=2` local processes) and
    loaded after, in the caller's float precision."""
    path = small_database_path(folder)
    path.parent.mkdir(parents=True, exist_ok=True)
    with jax.enable_x64(False):
        build(
            aircraft.load(SMALL_AIRCRAFT),
            mu=SMALL_MU,
            alpha_tpp=units.deg_to_rad(SMALL_ALPHA_TPP_DEG),
            path=path,
            workers=workers,
            progress=progress,
            model=SMALL_MODEL,
        )
    return load(path)
