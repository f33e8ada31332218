"""Pure-tone atmospheric absorption: ANSI S1.26-1995 / ISO 9613-1:1993.

The two standards give the same pure-tone equations (classical and rotational loss plus the
vibrational relaxation of oxygen and nitrogen); equation numbers below are ISO 9613-1:1993's.
Absorption is the seed's C_f of eq C.7, in dB per foot: Delta dB = -C_f |R_oh|.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import check_range
from .._arrays import as_float_arrays

REFERENCE_TEMPERATURE_K = 293.15  # T0, reference air temperature (20 C)
TRIPLE_POINT_TEMPERATURE_K = 273.16  # T01, triple-point isotherm of water (Annex B)
REFERENCE_PRESSURE_KPA = units.STANDARD_PRESSURE_KPA  # p_r, one standard atmosphere

# The temperatures over which ISO 9613-1 states the +/-10 % accuracy of eq (5) (clause 7) and
# computes its Table 1; beyond them the formula is an extrapolation we refuse to make silently.
TEMPERATURE_RANGE_C = (-20.0, 50.0)

# 20 / ln(10) = 8.68589...: nepers of amplitude (alpha is a pressure-amplitude attenuation) to
# decibels, twice `units.DB_PER_NEPER_ENERGY` -- another quantity than that one. Eq (5) writes it
# as 8.686; we keep the standard's constant (the difference, 1e-5 relative, is far below the
# table's rounding).
_DB_PER_NEPER = 8.686


def _saturation_pressure_ratio(temperature_k: Float[Array, "*shape"]) -> Float[Array, "*shape"]:
    """p_sat / p_r = 10^C, C = -6.8346 (T01/T)^1.261 + 4.6151 (ISO 9613-1 Annex B, eqs B.2, B.3)."""
    exponent = -6.8346 * (TRIPLE_POINT_TEMPERATURE_K / temperature_k) ** 1.261 + 4.6151
    return 10.0**exponent


def _checked_conditions(temperature_c, relative_humidity, pressure_kpa):
    temperature_c = check_range("temperature_c", temperature_c, *TEMPERATURE_RANGE_C, units="degC")
    relative_humidity = check_range("relative_humidity", relative_humidity, 0.0, 100.0, units="%")
    pressure_kpa = check_range("pressure_kpa", pressure_kpa, 0.0, None, lower_inclusive=False, units="kPa")
    return temperature_c, relative_humidity, pressure_kpa


def water_vapour_molar_concentration_percent(
    temperature_c: ArrayLike,
    relative_humidity: ArrayLike,
    pressure_kpa: ArrayLike = units.STANDARD_PRESSURE_KPA,
) -> Float[Array, "*shape"]:
    """Molar concentration of water vapour h, in percent (ISO 9613-1 Annex B, eq B.1).

    h = h_r (p_sat / p_r) / (p_a / p_r), with the relative humidity h_r in percent.
    """
    temperature_c, relative_humidity, pressure_kpa = _checked_conditions(
        *as_float_arrays(temperature_c, relative_humidity, pressure_kpa)
    )
    temperature_k = temperature_c + units.ZERO_CELSIUS_K
    pressure_ratio = pressure_kpa / REFERENCE_PRESSURE_KPA
    return relative_humidity * _saturation_pressure_ratio(temperature_k) / pressure_ratio


def _oxygen_relaxation_frequency_hz(h_percent, pressure_ratio):
    """f_rO = (p_a/p_r) (24 + 4.04e4 h (0.02 + h) / (0.391 + h))  (ISO 9613-1 eq 3)."""
    return pressure_ratio * (24.0 + 4.04e4 * h_percent * (0.02 + h_percent) / (0.391 + h_percent))


def _nitrogen_relaxation_frequency_hz(h_percent, temperature_ratio, pressure_ratio):
    """f_rN = (p_a/p_r) (T/T0)^(-1/2) (9 + 280 h exp{-4.170 [(T/T0)^(-1/3) - 1]})  (eq 4)."""
    return (
        pressure_ratio
        * temperature_ratio**-0.5
        * (9.0 + 280.0 * h_percent * jnp.exp(-4.170 * (temperature_ratio ** (-1.0 / 3.0) - 1.0)))
    )


def _relaxation_term(freq_hz, relaxation_hz):
    # 1 / (f_r + f^2/f_r), written as f_r / (f_r^2 + f^2): one division, smooth and positive.
    return relaxation_hz / (relaxation_hz**2 + freq_hz**2)


# Compiled as one kernel: eager evaluation would dispatch some forty small operations per call.
@jax.jit
def _absorption_db_per_m(freq_hz, temperature_c, relative_humidity, pressure_kpa):
    """Pure-tone attenuation coefficient alpha in dB/m (ISO 9613-1 eq 5)."""
    temperature_k = temperature_c + units.ZERO_CELSIUS_K
    temperature_ratio = temperature_k / REFERENCE_TEMPERATURE_K
    pressure_ratio = pressure_kpa / REFERENCE_PRESSURE_KPA
    h_percent = relative_humidity * _saturation_pressure_ratio(temperature_k) / pressure_ratio
    fr_o = _oxygen_relaxation_frequency_hz(h_percent, pressure_ratio)
    fr_n = _nitrogen_relaxation_frequency_hz(h_percent, temperature_ratio, pressure_ratio)
    classical = 1.84e-11 * temperature_ratio**0.5 / pressure_ratio
    oxygen = 0.01275 * jnp.exp(-2239.1 / temperature_k) * _relaxation_term(freq_hz, fr_o)
    nitrogen = 0.1068 * jnp.exp(-3352.0 / temperature_k) * _relaxation_term(freq_hz, fr_n)
    return _DB_PER_NEPER * freq_hz**2 * (classical + temperature_ratio**-2.5 * (oxygen + nitrogen))


def absorption_db_per_ft(
    freq_hz: ArrayLike,
    temperature_c: ArrayLike = 15.0,
    relative_humidity: ArrayLike = 40.0,
    pressure_kpa: ArrayLike = units.STANDARD_PRESSURE_KPA,
) -> Float[Array, "*shape"]:
    """Pure-tone atmospheric absorption coefficient C_f in dB per foot.

    ANSI S1.26-1995 / ISO 9613-1:1993 eq (5), with the relaxation frequencies of eqs (3)-(4)
    and the water-vapour concentration of Annex B. This is the seed's C_f (eq C.7, Fig C.11);
    the seed's nominal atmosphere is 40 % relative humidity, and 15 C is the sea-level standard
    temperature. The standard's band method (clause 6.4) evaluates this at the exact mid-band
    frequencies, i.e. `third_octave_bands(...).center_hz`.

    Arguments broadcast against each other; the result is smooth in all of them, so it can be
    differentiated with respect to frequency, temperature, humidity and pressure.

    **Arguments:**

    - `freq_hz`: frequency, Hz (> 0).
    - `temperature_c`: air temperature, degrees Celsius, in [-20, 50] (the standard's range).
    - `relative_humidity`: relative humidity, percent, in [0, 100].
    - `pressure_kpa`: ambient pressure, kPa (> 0).

    **Returns:** the attenuation coefficient, dB/ft, broadcast over the arguments.
    """
    freq_hz, temperature_c, relative_humidity, pressure_kpa = as_float_arrays(
        freq_hz, temperature_c, relative_humidity, pressure_kpa,
        names=("freq_hz", "temperature_c", "relative_humidity", "pressure_kpa"),
    )
    freq_hz = check_range("freq_hz", freq_hz, 0.0, None, lower_inclusive=False, units="Hz")
    temperature_c, relative_humidity, pressure_kpa = _checked_conditions(
        temperature_c, relative_humidity, pressure_kpa
    )
    alpha_db_per_m = _absorption_db_per_m(freq_hz, temperature_c, relative_humidity, pressure_kpa)
    return alpha_db_per_m * units.M_PER_FT
