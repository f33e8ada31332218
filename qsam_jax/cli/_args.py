"""Reading and checking command-line values.

Knots, degrees and g live only here at the edge: each check names the option as the user typed
it and states the valid range in the user's units, before any computing starts.
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from .. import performance
from .._validation import check_range


def number_list(text: str) -> tuple[float, ...]:
    """`73`, a comma list `60,73,93`, or `A:B:N`: N evenly spaced values from A to B inclusive."""
    try:
        if text.count(":") == 2:
            start, stop, count = text.split(":")
            if int(count) < 1:
                raise ValueError(count)
            return tuple(np.linspace(float(start), float(stop), int(count)).tolist())
        return tuple(float(item) for item in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number, a comma list (60,73,93) or a range A:B:N (50:90:5)"
        ) from None


def output_file(*suffixes: str):
    """An argparse type: a path whose suffix is one of `suffixes`, in a directory that exists."""

    def parse(text: str) -> pathlib.Path:
        path = pathlib.Path(text)
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{text!r} must end in {' or '.join(suffixes)}")
        if not path.parent.is_dir():
            raise argparse.ArgumentTypeError(f"the directory of {text!r} does not exist")
        return path

    return parse


def output_folder(text: str) -> pathlib.Path:
    """An argparse type: a folder to write into, made if missing; refused at once if it names a file."""
    path = pathlib.Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, not a folder; name a folder (made if missing)")
    return path


def existing_file(text: str) -> pathlib.Path:
    """An argparse type: the path of a file that exists."""
    path = pathlib.Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} is not a file")
    return path


def check_airspeed_kt(option: str, value):
    """Refuse airspeeds that are not positive."""
    return check_range(option, np.asarray(value, dtype=float), 0.0, None, lower_inclusive=False, units="kt")


def check_gamma_deg(option: str, value):
    """Refuse flight path angles outside (-90, 90) degrees."""
    angle = np.asarray(value, dtype=float)
    return check_range(option, angle, -90.0, 90.0, lower_inclusive=False, upper_inclusive=False, units="deg")


def check_decel_g(option: str, value):
    """Refuse decelerations past the quasi-static bound |dV/dt| <= 0.1 g (section 5.1.1)."""
    limit = performance.QUASI_STATIC_ACCEL_LIMIT_G
    return check_range(f"{option} (quasi-static bound)", float(value), -limit, limit, units="g")


def check_area_ft2(option: str, value):
    """Refuse negative flat plate areas."""
    return check_range(option, float(value), 0.0, None, units="ft^2")
