"""Exposure metrics: SEL per observer (eq 5.5) and its area average SEL_av (eq 5.6, C.9, D.1)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..units import db_to_energy, energy_to_db

REFERENCE_DURATION_S = 1.0  # T_o of eq 5.5 and D.1


def sound_exposure_level(exposure: Float[Array, "*obs"]) -> Float[Array, "*obs"]:
    """SEL = 10 log10(sum_n 10^(SLA_n/10) Delta t_n / 1 s) (eq 5.5), from the summed exposure.

    `exposure` is sum_n 10^(SLA_n/10) Delta t_n in s (energy relative to (20 uPa)^2 times time).
    """
    return energy_to_db(exposure / REFERENCE_DURATION_S)


def area_average_db(level_db: Float[Array, " n_obs"], area_weights: Float[Array, " n_obs"]) -> Float[Array, ""]:
    """SEL_av = 10 log10(sum_i 10^(SEL_i/10) Delta A_i / A), A = sum_i Delta A_i (eq 5.6, C.9).

    The energy average over the plane, computed relative to the loudest level so that levels
    of a hundred dB and more do not overflow float32 (the shift cancels, so it carries no
    gradient).
    """
    top = jax.lax.stop_gradient(jnp.max(level_db))
    mean = jnp.sum(area_weights * db_to_energy(level_db - top)) / jnp.sum(area_weights)
    return top + energy_to_db(mean)
