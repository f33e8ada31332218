"""A- and C-weighting: facts of IEC 61672-1:2013.

Reference values are IEC 61672-1:2013 Table 3 (design goals, dB, rounded to 0.1 dB), the
same numbers as transcribed in pyfar (pyfar/pyfar, pyfar/dsp/filter/frequency_weighting.py).
The table is computed at the exact base-10 frequencies 1000 * 10^(x/10) and rounded, so the
formula must agree with it to 0.05 dB there.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from qsam_jax.atmosphere import A1000_DB, A_WEIGHTING_NORMALISATION, a_weighting_db, a_weighting_energy, c_weighting_db
from qsam_jax.atmosphere import _weighting

# nominal Hz: (A dB, C dB), IEC 61672-1:2013 Table 3; x runs from -20 (10 Hz) to 13 (20 kHz).
TABLE_3 = {
    10: (-70.4, -14.3), 12.5: (-63.4, -11.2), 16: (-56.7, -8.5), 20: (-50.5, -6.2),
    25: (-44.7, -4.4), 31.5: (-39.4, -3.0), 40: (-34.6, -2.0), 50: (-30.2, -1.3),
    63: (-26.2, -0.8), 80: (-22.5, -0.5), 100: (-19.1, -0.3), 125: (-16.1, -0.2),
    160: (-13.4, -0.1), 200: (-10.9, 0.0), 250: (-8.6, 0.0), 315: (-6.6, 0.0),
    400: (-4.8, 0.0), 500: (-3.2, 0.0), 630: (-1.9, 0.0), 800: (-0.8, 0.0),
    1000: (0.0, 0.0), 1250: (0.6, 0.0), 1600: (1.0, -0.1), 2000: (1.2, -0.2),
    2500: (1.3, -0.3), 3150: (1.2, -0.5), 4000: (1.0, -0.8), 5000: (0.5, -1.3),
    6300: (-0.1, -2.0), 8000: (-1.1, -3.0), 10000: (-2.5, -4.4), 12500: (-4.3, -6.2),
    16000: (-6.6, -8.5), 20000: (-9.3, -11.2),
}  # fmt: skip
EXACT_HZ = 1000.0 * 10.0 ** (np.arange(-20, 14) / 10.0)
TABLE_A_DB = np.array([a for a, _ in TABLE_3.values()])
TABLE_C_DB = np.array([c for _, c in TABLE_3.values()])
ROUNDING_DB = 0.05
# One cell sits on a rounding tie: at 158.49 Hz eq E.6 gives -13.34996 dB, printed -13.4
# (with the poles rounded as Annex E prints them, 20.60/107.7/737.9/12194 Hz, it is -13.352).
TIE_DB = 1e-4


def test_a_weighting_matches_iec_61672_table_3_at_exact_frequencies():
    np.testing.assert_allclose(a_weighting_db(EXACT_HZ), TABLE_A_DB, rtol=0, atol=ROUNDING_DB + TIE_DB)


def test_c_weighting_matches_iec_61672_table_3_at_exact_frequencies():
    np.testing.assert_allclose(c_weighting_db(EXACT_HZ), TABLE_C_DB, rtol=0, atol=ROUNDING_DB)


def test_a_weighting_is_zero_at_1khz():
    assert abs(float(a_weighting_db(1000.0))) < 0.001


def test_c_weighting_is_zero_at_1khz():
    assert abs(float(c_weighting_db(1000.0))) < 0.001


def test_pole_frequencies_are_those_printed_in_annex_e():
    # IEC 61672-1:2013 Annex E prints f1 = 20.60 Hz, f2 = 107.7 Hz, f3 = 737.9 Hz, f4 = 12194 Hz;
    # the commonly quoted values to eight figures are 20.598997, 107.65265, 737.86223, 12194.217.
    poles = (_weighting.F1_HZ, _weighting.F2_HZ, _weighting.F3_HZ, _weighting.F4_HZ)
    np.testing.assert_allclose(poles, (20.598997, 107.65265, 737.86223, 12194.217), rtol=1e-7)


def test_a_weighting_peaks_near_2_5_khz_at_about_plus_1_3_db():
    freq_hz = jnp.geomspace(1000.0, 5000.0, 2001)
    weight_db = a_weighting_db(freq_hz)
    assert 2000.0 < float(freq_hz[jnp.argmax(weight_db)]) < 3150.0
    assert float(jnp.max(weight_db)) == pytest.approx(1.3, abs=ROUNDING_DB)


def test_float32_agrees_with_float64():
    weight_32 = a_weighting_db(jnp.asarray(EXACT_HZ, dtype=jnp.float32))
    assert weight_32.dtype == jnp.float32
    np.testing.assert_allclose(weight_32, a_weighting_db(EXACT_HZ), atol=2e-4)


def test_jit_and_vmap_give_the_same_weights():
    eager = a_weighting_db(EXACT_HZ)
    np.testing.assert_allclose(jax.jit(a_weighting_db)(EXACT_HZ), eager, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(jax.vmap(a_weighting_db)(EXACT_HZ), eager, rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("freq_hz", [31.5, 1000.0, 8000.0])
def test_gradient_matches_central_differences(freq_hz):
    step_hz = 1e-5 * freq_hz
    central = (a_weighting_db(freq_hz + step_hz) - a_weighting_db(freq_hz - step_hz)) / (2 * step_hz)
    assert float(jax.grad(a_weighting_db)(freq_hz)) == pytest.approx(float(central), rel=1e-7)


@pytest.mark.parametrize("freq_hz", [0.0, -100.0, float("nan")])
def test_non_positive_frequency_is_refused(freq_hz):
    with pytest.raises(ValueError, match="freq_hz"):
        a_weighting_db(freq_hz)


def test_non_positive_frequency_is_refused_inside_jit():
    with pytest.raises(eqx.EquinoxRuntimeError, match="freq_hz"):
        eqx.filter_jit(a_weighting_db)(jnp.asarray([1000.0, 0.0]))


def test_the_energy_factor_is_ten_to_the_a_weighting_over_ten():
    """`a_weighting_energy` (eq E.6 as a product of ratios) is 10^(A/10) of the dB form, 1 at 1 kHz."""
    freq_hz = np.geomspace(1.0, 1.0e5, 301)
    value, _ = a_weighting_energy(jnp.asarray(freq_hz**2))
    np.testing.assert_allclose(10.0 * np.log10(np.asarray(value)), a_weighting_db(freq_hz), rtol=0, atol=1e-11)
    assert A_WEIGHTING_NORMALISATION == pytest.approx(10.0 ** (-A1000_DB / 10.0), rel=1e-15)
    assert float(a_weighting_energy(jnp.asarray(1.0e6))[0]) == pytest.approx(1.0, abs=2.5e-4)  # A(1 kHz) = 0 to 0.001 dB


def test_the_energy_factors_log_slope_is_the_central_difference():
    """d ln W / d ln f^2, float64, against a central difference of ln W in ln f^2."""
    from tests.helpers import central_difference

    for freq_hz in (12.0, 95.0, 700.0, 2500.0, 11000.0, 40000.0):
        log_f2 = np.log(freq_hz**2)
        _, slope = a_weighting_energy(jnp.asarray(freq_hz**2))
        fd = central_difference(lambda x: np.log(a_weighting_energy(jnp.exp(jnp.asarray(x)))[0]), log_f2, step=1e-6)
        assert float(slope) == pytest.approx(float(fd), rel=1e-7, abs=1e-9)


def test_the_energy_factor_stays_in_range_in_float32():
    freq_hz = np.geomspace(1.0, 1.0e5, 301)
    value32, slope32 = a_weighting_energy(jnp.asarray(freq_hz**2, jnp.float32))
    value64, slope64 = a_weighting_energy(jnp.asarray(freq_hz**2))
    assert value32.dtype == jnp.float32 and np.all(np.isfinite(value32)) and np.all(np.asarray(value32) > 0)
    np.testing.assert_allclose(value32, value64, rtol=1e-5)
    np.testing.assert_allclose(slope32, slope64, rtol=1e-5, atol=1e-5)
