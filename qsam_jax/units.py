"""Constants and unit conversions (the seed's units: ft, s, slug, lb, rad).

The seed's constants (nomenclature of the dissertation) are the defaults everywhere a user
does not set an atmosphere: speed of sound a0 = 1125 ft/s, air density rho = 0.002378
slug/ft^3, gravity g = 32.2 ft/s^2. Knots and degrees appear only at the edges (TOML files,
CLI, plots) and are converted here.
"""

from __future__ import annotations

import math

import jax.numpy as jnp

# --- the seed's constants ----------------------------------------------------------------------
SPEED_OF_SOUND_FT_S = 1125.0  # a_o, nomenclature
AIR_DENSITY_SLUG_FT3 = 0.002378  # rho, nomenclature (standard sea level)
GRAVITY_FT_S2 = 32.2  # g, nomenclature
REFERENCE_PRESSURE_PA = 20e-6  # SPL reference, 20 uPa

# --- exact conversion factors ------------------------------------------------------------------
FT_PER_M = 1.0 / 0.3048  # international foot, exact
M_PER_FT = 0.3048
FT_S_PER_KT = 1852.0 / 3600.0 / 0.3048  # international knot, exact: 1.687809857...
FT_MIN_PER_FT_S = 60.0
RAD_PER_DEG = math.pi / 180.0
RAD_S_PER_RPM = 2.0 * math.pi / 60.0
LB_PER_N = 1.0 / 4.4482216152605  # avoirdupois pound-force, exact N
STANDARD_PRESSURE_KPA = 101.325
ZERO_CELSIUS_K = 273.15

# --- decibels of energy (mean-square) ratios ---------------------------------------------------
DB_PER_NEPER_ENERGY = 10.0 / math.log(10.0)  # 10 log10(x) = DB_PER_NEPER_ENERGY * ln(x)


def kt_to_ft_s(v_kt):
    """Knots to ft/s."""
    return v_kt * FT_S_PER_KT


def ft_s_to_kt(v_ft_s):
    """ft/s to knots."""
    return v_ft_s / FT_S_PER_KT


def deg_to_rad(angle_deg):
    """Degrees to radians."""
    return angle_deg * RAD_PER_DEG


def rad_to_deg(angle_rad):
    """Radians to degrees."""
    return angle_rad / RAD_PER_DEG


def g_to_ft_s2(accel_g):
    """Acceleration in g (the seed's g = 32.2 ft/s^2) to ft/s^2."""
    return accel_g * GRAVITY_FT_S2


def ft_s2_to_g(accel_ft_s2):
    """ft/s^2 to g."""
    return accel_ft_s2 / GRAVITY_FT_S2


def ft_s_to_ft_min(v_ft_s):
    """ft/s to ft/min (rates of sink)."""
    return v_ft_s * FT_MIN_PER_FT_S


def db_to_energy(level_db):
    """10^(L/10): a level in dB to the energy (mean-square) ratio it stands for, as exp(L / (10 / ln 10))."""
    return jnp.exp(jnp.asarray(level_db) / DB_PER_NEPER_ENERGY)


def energy_to_db(ratio):
    """10 log10(ratio): an energy (mean-square) ratio to its level in dB."""
    return DB_PER_NEPER_ENERGY * jnp.log(ratio)
