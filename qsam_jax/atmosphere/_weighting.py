"""Frequency weightings A and C of IEC 61672-1:2013 (Annex E closed forms).

The A-weighting is written two ways from the same poles: in dB as a sum of logarithms
(`a_weighting_db`), and as an energy factor 10^(A/10), a product of ratios of order one with its
slope (`a_weighting_energy`), which the ground mapping evaluates at Doppler-shifted frequencies
inside its ray loop and differentiates there.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_range
from .._arrays import as_float_arrays


def _pole_frequencies_hz() -> tuple[float, float, float, float]:
    """f1, f2, f3, f4 from the standard's design frequencies (IEC 61672-1 Annex E).

    The weightings are defined by f_r = 1 kHz, the -3 dB points f_L = 10^1.5 Hz and
    f_H = 10^3.9 Hz (D^2 = 1/2), and the A-weighting's f_A = 10^2.45 Hz; the standard prints
    the resulting poles rounded (20.60, 107.7, 737.9, 12194 Hz), so we compute them instead.
    """
    f_r, f_l, f_h, f_a = 1000.0, 10.0**1.5, 10.0**3.9, 10.0**2.45
    d = math.sqrt(0.5)
    b = (f_r**2 + (f_l * f_h / f_r) ** 2 - d * (f_l**2 + f_h**2)) / (1.0 - d)  # eq E.4
    c = (f_l * f_h) ** 2  # eq E.5
    root = math.sqrt(b**2 - 4.0 * c)
    f1 = math.sqrt((-b - root) / 2.0)  # eq E.2
    f4 = math.sqrt((-b + root) / 2.0)  # eq E.3
    f2 = (3.0 - math.sqrt(5.0)) / 2.0 * f_a  # eq E.7
    f3 = (3.0 + math.sqrt(5.0)) / 2.0 * f_a  # eq E.8
    return f1, f2, f3, f4


F1_HZ, F2_HZ, F3_HZ, F4_HZ = _pole_frequencies_hz()  # 20.598997, 107.65265, 737.86223, 12194.217

# Normalisation constants of eqs E.6 (A) and E.1 (C): the weightings' value at 1 kHz before shifting.
A1000_DB = -2.000
C1000_DB = -0.062

# The A-weighting's normalisation as an energy factor, 10^(-A1000/10): eq E.6's product of ratios
# times it is 1 at 1 kHz.
A_WEIGHTING_NORMALISATION = math.exp(-A1000_DB / units.DB_PER_NEPER_ENERGY)

# 20 lg(x) = (20 / ln 10) ln(x) for an amplitude ratio x: twice the energy's 10 / ln 10.
_DB_PER_LN_AMPLITUDE = 2.0 * units.DB_PER_NEPER_ENERGY


def _checked_frequency(freq_hz):
    (freq_hz,) = as_float_arrays(freq_hz)
    return check_range("freq_hz", freq_hz, 0.0, None, lower_inclusive=False, units="Hz")


# The kernels are compiled once per shape: eagerly, each of their dozen small operations would
# be dispatched separately, which costs more than the arithmetic.
@jax.jit
def _a_weighting_db(freq_hz):
    f2 = freq_hz**2
    ln_amplitude = (
        math.log(F4_HZ**2)
        + 2.0 * jnp.log(f2)
        - jnp.log(f2 + F1_HZ**2)
        - 0.5 * jnp.log(f2 + F2_HZ**2)
        - 0.5 * jnp.log(f2 + F3_HZ**2)
        - jnp.log(f2 + F4_HZ**2)
    )
    return _DB_PER_LN_AMPLITUDE * ln_amplitude - A1000_DB


@jax.jit
def _c_weighting_db(freq_hz):
    f2 = freq_hz**2
    ln_amplitude = math.log(F4_HZ**2) + jnp.log(f2) - jnp.log(f2 + F1_HZ**2) - jnp.log(f2 + F4_HZ**2)
    return _DB_PER_LN_AMPLITUDE * ln_amplitude - C1000_DB


def a_weighting_db(freq_hz: ArrayLike) -> Float[Array, "*shape"]:
    """A-weighting in dB (IEC 61672-1:2013 eq E.6).

    A(f) = 20 lg[f4^2 f^4 / ((f^2 + f1^2) (f^2 + f2^2)^1/2 (f^2 + f3^2)^1/2 (f^2 + f4^2))] - A1000,

    so A(1 kHz) = 0. Evaluated as a sum of logarithms of f^2, which stays accurate in float32
    from 1 Hz to 100 kHz and has a simple derivative. Seed: Fig C.12; apply it after the
    Doppler shift, to the observer's frequencies (Appendix C).

    **Arguments:** `freq_hz`, frequency (Hz, > 0), any shape.

    **Returns:** the weighting in dB, same shape.
    """
    return _a_weighting_db(_checked_frequency(freq_hz))


def c_weighting_db(freq_hz: ArrayLike) -> Float[Array, "*shape"]:
    """C-weighting in dB (IEC 61672-1:2013 eq E.1).

    C(f) = 20 lg[f4^2 f^2 / ((f^2 + f1^2) (f^2 + f4^2))] - C1000, so C(1 kHz) = 0.

    **Arguments:** `freq_hz`, frequency (Hz, > 0), any shape.

    **Returns:** the weighting in dB, same shape.
    """
    return _c_weighting_db(_checked_frequency(freq_hz))


def a_weighting_energy(
    freq_sq_hz2: Float[Array, "*shape"],
) -> tuple[Float[Array, "*shape"], Float[Array, "*shape"]]:
    """The A-weighting as an energy factor, 10^(A(f)/10), and its logarithmic slope in f^2.

    Eq E.6 squared, as a product of ratios of order one,

        W = (f^2/(f^2+f1^2))^2 (f^2/(f^2+f2^2)) (f^2/(f^2+f3^2)) (f4^2/(f^2+f4^2))^2 10^(-A1000/10),

    with no logarithm or exponential: it stays in range in float32 and is cheap to evaluate and
    differentiate inside a loop over rays (at Doppler-shifted frequencies, which no table holds).
    For the ratios r1, r2, r3 and r4 above, the slope is

        d ln W / d ln(f^2) = 2 (1 - r1) + (1 - r2) + (1 - r3) - 2 (1 - r4),

    so dW/d(f^2) = W slope / f^2, and for f = f_b s, dW/ds = W (2 / s) slope.

    A pure closed form for traced inner loops: it does not check its argument (f^2 > 0; at 0
    it is 0). `a_weighting_db` is the same weighting in dB, checked.

    **Arguments:** `freq_sq_hz2`, the squared frequency f^2 (Hz^2), any shape and float dtype.

    **Returns:** (W, d ln W / d ln(f^2)), each shaped as `freq_sq_hz2`.
    """
    f2 = freq_sq_hz2
    r1, r2, r3 = f2 / (f2 + F1_HZ**2), f2 / (f2 + F2_HZ**2), f2 / (f2 + F3_HZ**2)
    r4 = F4_HZ**2 / (f2 + F4_HZ**2)
    value = (r1 * r1) * r2 * r3 * (r4 * r4) * A_WEIGHTING_NORMALISATION
    return value, 2.0 - 2.0 * r1 - r2 - r3 + 2.0 * r4
