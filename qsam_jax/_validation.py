"""Input checks shared by every stage.

Each check raises a `ValueError` that names the parameter, its value and the valid range when
the value is concrete (plain Python or NumPy, or a JAX array outside any trace), so bad input
is refused before heavy work. Inside `jit`/`grad` the value is a tracer and the same check is
made at run time with `equinox.error_if`, so a traced call still fails loudly instead of
returning NaN.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np


def is_concrete(x) -> bool:
    """True when `x` holds values now (not a tracer inside jit/grad/vmap)."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(x))


def _describe(value) -> str:
    arr = np.asarray(value)
    if arr.size == 1:
        return f"{arr.reshape(()).item()!r}"
    return f"array of shape {arr.shape} (min {np.nanmin(arr)!r}, max {np.nanmax(arr)!r})"


def check_number(name: str, value, units: str = ""):
    """Refuse, with a `TypeError` naming `name`, a concrete value that is not a number or an array
    of numbers (a string, None, a bool, a mapping) -- NumPy would convert "73" quietly, and JAX
    fail deep inside. Return `value` unchanged; traced values pass (their dtype is numeric)."""
    if is_concrete(value):
        try:
            kind = np.asarray(value).dtype.kind
        except (TypeError, ValueError):  # ragged or otherwise not an array
            kind = "O"
        if kind not in "iuf":
            raise TypeError(
                f"{name} = {value!r} must be a number or an array of numbers{f' (in {units})' if units else ''}, "
                f"not {type(value).__name__}"
            )
    return value


def check_range(
    name: str,
    value,
    lower: float | None = None,
    upper: float | None = None,
    *,
    lower_inclusive: bool = True,
    upper_inclusive: bool = True,
    units: str = "",
):
    """Refuse NaN/inf and values outside [lower, upper]; return `value` (tied to the check in jit).

    A value that is not numeric (a string, None, a bool) is refused with a `TypeError` naming `name`.

    The bound is inclusive unless the `*_inclusive` flag says otherwise. `units` is only
    used in the message.
    """
    lo = "-inf" if lower is None else f"{lower:g}"
    hi = "inf" if upper is None else f"{upper:g}"
    interval = ("[" if lower_inclusive and lower is not None else "(") + f"{lo}, {hi}" + (
        "]" if upper_inclusive and upper is not None else ")"
    )
    unit = f" {units}" if units else ""
    check_number(name, value, units)
    if is_concrete(value):
        given = np.asarray(value)
        arr = given.astype(float)
        bad = ~np.isfinite(arr)
        if lower is not None:
            bad |= (arr < lower) if lower_inclusive else (arr <= lower)
        if upper is not None:
            bad |= (arr > upper) if upper_inclusive else (arr >= upper)
        if np.any(bad):
            raise ValueError(
                f"{name} = {_describe(given[bad] if given.ndim else given)}{unit} is outside the valid range {interval}{unit}"
            )
        return value
    x = jnp.asarray(value)
    bad = ~jnp.isfinite(x)
    if lower is not None:
        bad = bad | ((x < lower) if lower_inclusive else (x <= lower))
    if upper is not None:
        bad = bad | ((x > upper) if upper_inclusive else (x >= upper))
    return eqx.error_if(x, jnp.any(bad), f"{name} is NaN or outside the valid range {interval}{unit}")


def refuse_if(value, bad, message: str):
    """Return `value`, refusing it where `bad` holds: `ValueError(message)` now when `bad` is
    concrete, an `equinox.error_if` run-time error when it is traced."""
    if is_concrete(bad):
        if np.any(np.asarray(bad)):
            raise ValueError(message)
        return value
    return eqx.error_if(value, bad, message)


def check_finite(name: str, value):
    """Refuse NaN and inf (concretely or in jit)."""
    return check_range(name, value)


def check_choice(name: str, value, choices) -> None:
    """Refuse a string (or other static option) that is not one of `choices`."""
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not one of {sorted(choices)!r}")


def check_axis(
    name: str,
    values,
    *,
    lower: float | None = None,
    upper: float | None = None,
    lower_inclusive: bool = True,
    upper_inclusive: bool = True,
    units: str = "",
):
    """A grid coordinate: a non-empty, strictly ascending 1-D array within [lower, upper] (as `check_range`)."""
    values = jnp.asarray(values)
    if values.ndim != 1 or values.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {values.shape}")
    values = check_range(
        name, values, lower, upper, lower_inclusive=lower_inclusive, upper_inclusive=upper_inclusive, units=units
    )
    xp = np if is_concrete(values) else jnp  # NumPy: no per-shape compilation of eager JAX ops
    return refuse_if(values, xp.any(xp.diff(values) <= 0), f"{name} must be strictly ascending")
