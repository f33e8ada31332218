"""The energy one ray receives, summed over the bands, with a one-pass derivative (Appendix C, eq C.5-C.7).

For an element's selected sphere E_b(psi, theta) and a ray of length rho (the bubble's radius)
leaving it at (psi, theta), with Doppler factor s (section 5.3.1),

    S = sum_b W_b(s) exp(-C_b rho / (10 / ln 10)) E_b(psi, theta),

the band energies read on the sphere, absorbed over the ray (eq C.7) at the medium frequency and
weighted at the shifted one. Spherical spreading (eq C.6) multiplies the sum and is left to the
caller. `received_band_sum` computes S; `received_band_sum_partials` S and, in the same pass
over the bands, every partial derivative the mapping's gradient needs, so that reverse mode
multiplies one scalar per input and per ray instead of reducing band vectors once for each input.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..atmosphere import _weighting, a_weighting_db
from ._sphere_lookup import _bilinear, _cell, sphere_energy

_DB = 10.0 / math.log(10.0)  # 10 log10(x) = _DB ln(x)
_A1000_FACTOR = 10.0 ** (-_weighting.A1000_DB / 10.0)  # the A-weighting's normalisation, as energy


class Weighting(eqx.Module):
    """A band weighting as a factor on energy, 10^(W_b/10), as a function of the Doppler factor s.

    Without a shift (`shifted` False) it is the constant `factor` per band. With one it is the
    A-weighting's closed form (IEC 61672-1 eq E.6) at f_b s, squared into a product of ratios
    of order one, (f^2/(f^2+f1^2))^2 (f^2/(f^2+f2^2)) (f^2/(f^2+f3^2)) (f4^2/(f^2+f4^2))^2 10^(-A1000/10),
    which has no logarithm or exponential, stays in range in float32, and differentiates in s
    without any table to gather from (a tabulated weighting made most of the gradient's cost).
    """

    factor: Float[Array, " n_band"]
    band_hz_sq: Float[Array, " n_band"]
    shifted: bool = eqx.field(static=True)

    def __call__(self, doppler: Float[Array, ""]) -> Float[Array, " n_band"]:
        return self.value_and_slope(doppler)[0]

    def value_and_slope(self, doppler: Float[Array, ""]):
        """(10^(W_b/10), its derivative in s), the derivative `None` without a shift.

        d ln W / ds = (2 / s) (2 (1 - r1) + (1 - r2) + (1 - r3) - 2 (1 - r4)) for the ratios r_k
        above, since d ln(f^2) / ds = 2 / s.
        """
        if not self.shifted:
            return self.factor, None
        f2 = self.band_hz_sq * doppler**2
        r1, r2, r3 = f2 / (f2 + _weighting.F1_HZ**2), f2 / (f2 + _weighting.F2_HZ**2), f2 / (f2 + _weighting.F3_HZ**2)
        r4 = _weighting.F4_HZ**2 / (f2 + _weighting.F4_HZ**2)
        value = (r1 * r1) * r2 * r3 * (r4 * r4) * _A1000_FACTOR
        return value, value * ((2.0 / doppler) * (2.0 - 2.0 * r1 - r2 - r3 + 2.0 * r4))


def band_weighting(weighting: str, band_hz, doppler: bool, dtype) -> Weighting:
    """The weighting of `weighting` ("A" or "Z") at the band centres, shifted by the Doppler factor if `doppler`."""
    band_hz = jnp.asarray(band_hz, dtype)
    if weighting == "Z":
        return Weighting(jnp.ones_like(band_hz), band_hz**2, False)
    return Weighting(jnp.exp(a_weighting_db(band_hz).astype(dtype) / _DB), band_hz**2, doppler)


def pairs(fn, kinds: str):
    """`fn` over (observers, elements): `kinds` has a letter per argument, "o" for one that
    varies with the observer, "e" with the element, "p" with both (observer, element), "s"
    for one shared by all."""
    inner = tuple(0 if k in "ep" else None for k in kinds)
    outer = tuple(0 if k in "op" else None for k in kinds)
    return jax.vmap(jax.vmap(fn, in_axes=inner), in_axes=outer)


def received_band_sum(
    energy: Float[Array, "n_psi n_theta n_band"],
    psi0: Float[Array, ""],
    theta_grid: Float[Array, " n_theta"],
    psi: Float[Array, ""],
    theta: Float[Array, ""],
    rho: Float[Array, ""],
    doppler: Float[Array, ""],
    absorption_db_per_ft: Float[Array, " n_band"],
    weighting: Weighting,
) -> Float[Array, ""]:
    """S = sum_b W_b(s) 10^(-C_b rho / 10) E_b(psi, theta): the band energies of a sphere read by
    `sphere_energy` at (psi, theta), absorbed over `rho` ft (eq C.7, C_b = `absorption_db_per_ft`)
    and weighted at the Doppler factor s = `doppler` (section 5.3.1), summed."""
    gains = weighting(doppler) * jnp.exp(absorption_db_per_ft * (-rho / _DB))
    return jnp.sum(sphere_energy(energy, psi0, theta_grid, psi, theta) * gains)


def _band_sums(*terms):
    """The sum over the band axis (last) of each of `terms`, as one variadic reduction, so that
    XLA reads the gathered corners and computes the gains once for all of the sums."""
    zeros = tuple(jnp.zeros((), t.dtype) for t in terms)
    return jax.lax.reduce(terms, zeros, lambda a, b: tuple(x + y for x, y in zip(a, b)), (terms[0].ndim - 1,))


class BandSumPartials(eqx.Module):
    """`received_band_sum` S and its partial derivatives at one ray."""

    value: Float[Array, ""]
    d_rho: Float[Array, ""]
    d_doppler: Float[Array, ""]
    d_psi: Float[Array, ""]
    d_theta: Float[Array, ""]
    d_state: Float[Array, "2"]


def received_band_sum_partials(
    energy: Float[Array, "n_psi n_theta n_band"],
    d_energy_d_state: Float[Array, "2 n_psi n_theta n_band"],
    psi0: Float[Array, ""],
    theta_grid: Float[Array, " n_theta"],
    psi: Float[Array, ""],
    theta: Float[Array, ""],
    rho: Float[Array, ""],
    doppler: Float[Array, ""],
    absorption_db_per_ft: Float[Array, " n_band"],
    weighting: Weighting,
) -> BandSumPartials:
    """`received_band_sum` and its partial derivatives with respect to rho, s, psi, theta and the
    state (mu, alpha_TPP) the sphere was selected at, from one reading of the band corners:

        dS/drho = -sum_b (C_b / (10 / ln 10)) T_b,   dS/ds = sum_b (dW_b/ds) e_b E_b,
        dS/dpsi, dS/dtheta = sum_b g_b (slopes of the bilinear cell),
        dS/dstate_k = sum_b g_b (the same bilinear reading of `d_energy_d_state[k]`),

    T_b = g_b E_b the terms, g_b = W_b e_b the gains, e_b the absorption factor. `d_energy_d_state`
    are the selected sphere's derivatives with respect to (mu, alpha_TPP) (leading axis: a
    trailing one made every gathered pair a copy). dS/dtheta is 0 where theta is clamped to
    the sphere's first or last row, as `sphere_energy` is constant there; psi wraps.
    """
    i0, i1, j0, w_psi, w_theta, dw_theta = _cell(energy.shape[0], psi0, theta_grid, psi, theta)
    bands, (c00, c01, c10, c11) = _bilinear(energy, i0, i1, j0, w_psi, w_theta)
    decay = jnp.exp(absorption_db_per_ft * (-rho / _DB))
    factor, slope_s = weighting.value_and_slope(doppler)
    gains = factor * decay
    terms = bands * gains
    slope_psi = (1.0 - w_theta) * (c10 - c00) + w_theta * (c11 - c01)
    slope_theta = (1.0 - w_psi) * (c01 - c00) + w_psi * (c11 - c10)
    state = [_bilinear(d_energy_d_state[k], i0, i1, j0, w_psi, w_theta)[0] * gains for k in range(2)]
    parts = [terms, terms * absorption_db_per_ft, slope_psi * gains, slope_theta * gains, *state]
    if weighting.shifted:
        parts.append(bands * decay * slope_s)
    value, d_rho, d_psi, d_theta, d_mu, d_alpha, *d_doppler = _band_sums(*parts)
    return BandSumPartials(
        value=value,
        d_rho=d_rho * (-1.0 / _DB),
        d_doppler=d_doppler[0] if d_doppler else jnp.zeros_like(value),
        d_psi=d_psi * (energy.shape[0] / (2.0 * math.pi)),
        d_theta=d_theta * dw_theta,
        d_state=jnp.stack([d_mu, d_alpha]),
    )
