"""The shared input checks: a bad value is refused naming the parameter, never passed on."""

import jax
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax._validation import check_range


@pytest.mark.parametrize("value", ["73", None, True, np.array(["1.0"]), object()])
def test_a_value_that_is_not_a_number_is_a_type_error_naming_the_parameter(value):
    with pytest.raises(TypeError, match=r"airspeed_ft_s = .* must be a number or an array of numbers \(in ft/s\)"):
        check_range("airspeed_ft_s", value, 0.0, None, units="ft/s")


@pytest.mark.parametrize("value", [73, 73.0, np.float32(73.0), np.arange(3) + 1, jax.numpy.ones(2)])
def test_numbers_of_any_numeric_dtype_pass_unchanged(value):
    assert check_range("airspeed_ft_s", value, 0.0, None) is value


def test_public_entry_points_name_the_parameter_a_string_was_given_for():
    ac = qs.aircraft.load("AH-1")
    with pytest.raises(TypeError, match="airspeed_ft_s = '73'"):
        qs.performance.quasi_static(ac, "73", -0.1)
    with pytest.raises(TypeError, match="spacing_ft = '400'"):
        qs.ground.ObserverPlane(spacing_ft="400")
