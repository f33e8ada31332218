"""The band-sum kernel's own copy of the A-weighting closed form is `atmosphere.a_weighting_energy` (IEC 61672-1 eq E.6).

Each element's sphere holds energy 1 in one band alone, read at a grid node, without absorption:
the kernel's band sum of ray (o, e) is then the weighting W(f_e s_o) of band e at the Doppler factor
s_o, and its d/ds the weighting's slope, so every frequency and Doppler factor is one kernel call.
"""

import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.ground import _fast_ray, _ray

needs_kernel = pytest.mark.skipif(not _fast_ray.PARTIALS_KERNEL.available(), reason="no C++ compiler here")
FREQ_HZ = np.geomspace(10.0, 20000.0, 61)  # the elements' bands, beyond the seed's 50 Hz - 10 kHz
DOPPLER = np.linspace(0.8, 1.25, 37)  # the rays' Doppler factors, |M_w| up to ~0.2
PSI, THETA = np.arange(8) * (2 * np.pi / 8), np.deg2rad(np.linspace(-90.0, 30.0, 5))


def kernel_weighting(dtype):
    """(W, dW/ds) of every band (element) at every Doppler factor (observer), from the kernel."""
    n_elem = FREQ_HZ.size
    one_hot = np.eye(n_elem)[:, None, None, :] * np.ones((1, PSI.size, THETA.size, 1))
    energy = jnp.asarray(one_hot, dtype)
    d_state = jnp.zeros((n_elem, 2, *energy.shape[1:]), dtype)
    rays = (DOPPLER.size, n_elem)
    node = lambda value: jnp.full(rays, value, dtype)  # noqa: E731
    weighting = _ray.band_weighting("A", FREQ_HZ, True, dtype)
    assert _fast_ray._uses_kernel((energy, weighting.band_hz_sq)), "the kernel must run for this check"
    band = _fast_ray.band_sum_partials(
        energy, d_state, jnp.asarray(PSI[0], dtype), jnp.asarray(THETA, dtype), node(PSI[2]), node(THETA[1]),
        node(900.0), jnp.asarray(np.broadcast_to(DOPPLER[:, None], rays), dtype), jnp.zeros(n_elem, dtype), weighting,
    )
    return np.asarray(band.value), np.asarray(band.d_doppler)


def closed_form(dtype):
    """`a_weighting_energy` at f^2 s^2, and its slope in s, W (2 / s) d ln W / d ln f^2, in `dtype`."""
    s = jnp.asarray(DOPPLER[:, None], dtype)
    value, log_slope = qs.atmosphere.a_weighting_energy(jnp.asarray(FREQ_HZ, dtype) ** 2 * s**2)  # as band_weighting squares
    return np.asarray(value), np.asarray(value * ((2.0 / s) * log_slope))


@needs_kernel
@pytest.mark.parametrize("dtype, ulps", [(jnp.float64, 4), (jnp.float32, 4)])
def test_the_kernels_weighting_and_slope_are_the_python_closed_form(dtype, ulps):
    value, slope = kernel_weighting(dtype)
    want_value, want_slope = closed_form(dtype)
    eps = float(jnp.finfo(dtype).eps)
    np.testing.assert_allclose(value, want_value, rtol=ulps * eps, atol=0)
    np.testing.assert_allclose(slope, want_slope, rtol=ulps * eps, atol=ulps * eps * np.abs(want_slope).max())


@needs_kernel
def test_the_kernels_weighting_is_iec_61672s_a_weighting_at_the_shifted_frequency():
    """Independently of the closed form's arrangement: 10^(A(f s)/10), A in dB from `a_weighting_db`."""
    value, _ = kernel_weighting(jnp.float64)
    a_db = np.asarray(qs.atmosphere.a_weighting_db(FREQ_HZ[None, :] * DOPPLER[:, None]))
    np.testing.assert_allclose(10.0 * np.log10(value), a_db, rtol=0, atol=1e-11)
