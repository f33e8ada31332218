"""Spheres, a plane and approach segments that several ground test files share."""

import numpy as np

import qsam_jax as qs
from qsam_jax import ground
from qsam_jax.trajectory import Segment

# The sphere grid of the closed-form mapping tests (tests/ground/test_mapping.py) and the gradients.
BANDS = np.array([250.0, 1000.0, 4000.0])
PSI = np.arange(36) * (2 * np.pi / 36)
THETA = np.deg2rad(np.linspace(-90.0, 30.0, 13))
L0, R0 = 100.0, 100.0  # band level on the sphere (dB) and sphere radius (ft)

# A (mu, alpha_TPP) grid wide enough for the descents of `segments`, and a small plane.
MU = np.array([0.1, 0.2, 0.3])
ALPHA = np.deg2rad(np.array([-4.0, 2.0, 8.0, 14.0]))
PLANE = ground.ObserverPlane(-1000.0, 1500.0, -1000.0, 1000.0, 500.0)


def directional_spl():
    """Smooth band levels over (mu, alpha_TPP, psi, theta, band): loud ahead-advancing and below."""
    mu, alpha, psi, theta, band = np.meshgrid(MU, ALPHA, PSI, THETA, np.arange(BANDS.size), indexing="ij")
    return 95.0 + 40.0 * mu + 20.0 * alpha + 4.0 * np.sin(psi + 0.5) - 6.0 * np.sin(theta) - 3.0 * band


def database(spl):
    """A `SphereDatabase` of levels `spl` over (MU, ALPHA, PSI, THETA, BANDS), radius R0."""
    return qs.spheres.SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, spl_db=spl, radius_ft=R0
    )


def segments(gamma_deg, decel_g):
    """A 500 ft constant-speed descent at `gamma_deg`, then 400 ft decelerating at `decel_g`."""
    return [Segment(gamma_deg, 500.0), Segment(gamma_deg, 400.0, decel_g=decel_g)]
