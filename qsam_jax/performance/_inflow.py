"""Main-rotor inflow: momentum theory, wake skew, Beddoes' non-uniform inflow, effective inflow.

Sign conventions are the seed's (section 2.1): the inflow lambda is positive *up* through the
disk, alpha_TPP is positive nose-up relative to the flight velocity, and all velocities are
dimensional (ft/s) unless the name says `ratio` (divided by the tip speed Omega R).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .._validation import check_range


def hover_induced_velocity_squared(thrust_lb, disk_area_ft2, density_slug_ft3) -> Float[Array, "..."]:
    """v_h^2 = T / (2 rho A), the squared momentum-theory induced velocity in hover."""
    return thrust_lb / (2.0 * density_slug_ft3 * disk_area_ft2)


def _momentum_residual(inflow, args):
    """f(lambda) = lambda - V sin(alpha) + v_h^2 / sqrt((V cos alpha)^2 + lambda^2)  (eq 2.7)."""
    normal_speed, edgewise_speed, vh2 = args
    return inflow - normal_speed + vh2 / jnp.sqrt(edgewise_speed**2 + inflow**2)


_BISECTION_STEPS = 64  # halvings of the bracket: below float64 resolution for any bracket width


def _momentum_bracket(normal_speed, edgewise_speed, vh2):
    """A bracket [lower, upper] holding the root of eq 2.7 for each element.

    f is increasing for lambda <= 0 (f' = 1 - v_h^2 lambda / (...)^(3/2) > 0), and
    f(lambda_lo) <= 0 at lambda_lo = min(V sin a - v_h, -v_h) (there |lambda| >= v_h, so the
    induced term is at most v_h), while f(V sin a) > 0. If f(0) >= 0 the root lies in
    [lambda_lo, 0] and is unique; otherwise it lies in (0, V sin a] (up-flow in descent), where
    it is unique whenever V cos a > 0.6204 v_h (f' > 0 there: the max over lambda > 0 of
    lambda / ((V cos a)^2 + lambda^2)^(3/2) is (2 / (3 sqrt 3)) / (V cos a)^2, at lambda = V cos a / sqrt 2,
    and sqrt(2 / (3 sqrt 3)) = 0.6204). Below that edgewise speed, in steep slow descent,
    momentum theory itself is invalid (vortex-ring state) and the root returned is the one
    bisection finds in that bracket.
    """
    vh = jnp.sqrt(vh2)
    downflow = _momentum_residual(jnp.zeros_like(vh), (normal_speed, edgewise_speed, vh2)) >= 0
    lower = jnp.where(downflow, jnp.minimum(normal_speed - vh, -vh), 0.0)
    upper = jnp.where(downflow, 0.0, normal_speed)
    return lower, upper


@jax.custom_jvp
def _solve_momentum(normal_speed, edgewise_speed, vh2):
    """Root of eq 2.7, elementwise, by a fixed number of vectorised bisection steps.

    A fixed-count `fori_loop` over whole arrays rather than `optimistix.Bisection` under `vmap`:
    the latter is scalar-only and ran 5.6x slower than NumPy on 1e5 states
    (benchmarks/bench_quasi_static.py). Gradients come from the implicit function theorem
    (`_solve_momentum_jvp`), not from differentiating the loop.
    """
    args = (normal_speed, edgewise_speed, vh2)
    lower, upper = _momentum_bracket(*args)

    def halve(_, bracket):
        lo, hi = bracket
        mid = 0.5 * (lo + hi)
        below = _momentum_residual(mid, args) < 0
        return jnp.where(below, mid, lo), jnp.where(below, hi, mid)

    lower, upper = jax.lax.fori_loop(0, _BISECTION_STEPS, halve, (lower, upper))
    return 0.5 * (lower + upper)


@_solve_momentum.defjvp
def _solve_momentum_jvp(primals, tangents):
    """d lambda = -(df/dp . dp) / (df/dlambda), f the residual of eq 2.7 at the root."""
    args = primals
    inflow = _solve_momentum(*args)
    df_dinflow = jax.grad(lambda lam: jnp.sum(_momentum_residual(lam, args)))(inflow)
    _, df_dargs_dot = jax.jvp(lambda *a: _momentum_residual(inflow, a), args, tangents)
    return inflow, -df_dargs_dot / df_dinflow


@jax.jit
def momentum_inflow(
    airspeed_ft_s: ArrayLike,
    alpha_tpp: ArrayLike,
    thrust_lb: ArrayLike,
    disk_area_ft2: ArrayLike,
    density_slug_ft3: ArrayLike,
) -> Float[Array, "..."]:
    """Uniform inflow lambda (ft/s, positive up) from momentum theory (eq 2.7, 3.26).

        lambda = -v_I + V sin(alpha_TPP),   v_I = (T/A) / (2 rho sqrt((V cos alpha_TPP)^2 + lambda^2))

    solved for any batch (inputs broadcast) by bracketed bisection to machine precision, in
    climb, level flight and descent; gradients come from the implicit function theorem. See
    `_momentum_bracket` for the bracket and where the root is unique.
    """
    airspeed, alpha, thrust, area, rho = jnp.broadcast_arrays(
        *map(jnp.asarray, (airspeed_ft_s, alpha_tpp, thrust_lb, disk_area_ft2, density_slug_ft3))
    )
    vh2 = hover_induced_velocity_squared(thrust, area, rho)
    return _solve_momentum(airspeed * jnp.sin(alpha), airspeed * jnp.cos(alpha), vh2)


def induced_velocity(inflow_ft_s, airspeed_ft_s, alpha_tpp) -> Float[Array, "..."]:
    """v_I = V sin(alpha_TPP) - lambda, the mean induced velocity (positive down), eq 2.7."""
    return airspeed_ft_s * jnp.sin(alpha_tpp) - inflow_ft_s


def wake_skew_angle(inflow_ft_s, airspeed_ft_s, alpha_tpp) -> Float[Array, "..."]:
    """chi = atan(V cos(alpha_TPP) / -lambda) in [0, pi) (eq 2.6): 0 in hover, pi/2 for an in-plane wake.

    Written with atan2 so that up-flow (lambda > 0, wake above the disk) gives chi > pi/2.
    """
    return jnp.arctan2(airspeed_ft_s * jnp.cos(alpha_tpp), -inflow_ft_s)


def inflow_angle(inflow_ft_s, airspeed_ft_s, alpha_tpp) -> Float[Array, "..."]:
    """chi' = chi - pi/2 = atan(lambda / (V cos alpha_TPP)) (eq 2.9), the wake angle to the disk."""
    return jnp.arctan2(inflow_ft_s, airspeed_ft_s * jnp.cos(alpha_tpp))


def beddoes_induced_velocity(induced_velocity_ft_s, skew_angle, azimuth, radius_ratio=1.0) -> Float[Array, "..."]:
    """Modified Beddoes non-uniform induced velocity (eq 2.10 with E = |chi|/2, Leishman).

        v_I,B = v_I (1 + E x - E |y|^3),  x = r cos(psi), y = r sin(psi),  E = |chi| / 2

    with psi = 0 aft. At the tip (r = 1) this is the seed's eq 2.10; the r-dependence is
    Beddoes' original form, which the seed evaluates at the tip vortex only.
    """
    wake_factor = 0.5 * jnp.abs(skew_angle)
    x = radius_ratio * jnp.cos(azimuth)
    y = radius_ratio * jnp.sin(azimuth)
    return induced_velocity_ft_s * (1.0 + wake_factor * x - wake_factor * jnp.abs(y) ** 3)


def effective_inflow(induced_velocity_ft_s, airspeed_ft_s, alpha_tpp, k) -> Float[Array, "..."]:
    """lambda' = -k v_I + V sin(alpha_TPP) (eq 2.11), zero at the likeliest strong-BVI condition."""
    return -k * induced_velocity_ft_s + airspeed_ft_s * jnp.sin(alpha_tpp)


def effective_inflow_angle(induced_velocity_ft_s, airspeed_ft_s, alpha_tpp, k) -> Float[Array, "..."]:
    """chi'' = atan(lambda' / (V cos alpha_TPP)); for small angles -k v_I / V + alpha_TPP (eq 5.3)."""
    lam_eff = effective_inflow(induced_velocity_ft_s, airspeed_ft_s, alpha_tpp, k)
    return jnp.arctan2(lam_eff, airspeed_ft_s * jnp.cos(alpha_tpp))


def level_induced_velocity(airspeed_ft_s, vh2) -> Float[Array, "..."]:
    """v_I,0, the momentum induced velocity at alpha_TPP = 0 (eq 2.12).

    From v_I = v_h^2 / sqrt(V^2 + v_I^2):  v_I,0^2 = (sqrt(V^4 + 4 v_h^4) - V^2) / 2.
    The seed prints (T/A)/(2 rho) = v_h^2 where this has 2 v_h^2 = (T/A)/rho (with its printed
    value the result is not a root of eq 2.7); eq 2.12's f_lambda carries the same factor.
    Written as sqrt(2) v_h^2 / sqrt(sqrt(V^4 + 4 v_h^4) + V^2) to avoid cancellation at high speed.
    """
    v2 = airspeed_ft_s**2
    return jnp.sqrt(2.0) * vh2 / jnp.sqrt(jnp.sqrt(v2**2 + 4.0 * vh2**2) + v2)


def inflow_factor(airspeed_ft_s, vh2, k) -> Float[Array, "..."]:
    """f_lambda = 1 - (k / V) dv_I/dalpha_TPP at alpha_TPP = 0 (eq 2.12).

    Differentiating eq 2.7 at alpha = 0 (lambda = -v_I,0) gives dv_I/dalpha = V s / (1 + s),
    s = (v_I,0 / v_h)^4, which simplifies to the seed's form

        f_lambda = (2 + k (1 / sqrt(1 + 4 v_h^4 / V^4) - 1)) / 2

    (with the factor 4 noted in `level_induced_velocity`).
    """
    return 0.5 * (2.0 + k * (1.0 / jnp.sqrt(1.0 + 4.0 * vh2**2 / airspeed_ft_s**4) - 1.0))


def zero_effective_inflow_alpha_linearised(airspeed_ft_s, vh2, k) -> Float[Array, "..."]:
    """alpha_TPP at zero effective inflow, linearised about alpha = 0 (eq 2.12-2.13).

        0 = -k v_I0 + V alpha f_lambda   =>   alpha = k v_I0 / (V f_lambda)
    """
    return k * level_induced_velocity(airspeed_ft_s, vh2) / (airspeed_ft_s * inflow_factor(airspeed_ft_s, vh2, k))


def zero_effective_inflow_alpha(mu: ArrayLike, thrust_coefficient: ArrayLike, k: ArrayLike) -> Float[Array, "..."]:
    """alpha_TPP (rad) where the effective inflow lambda' = -k v_I + V sin(alpha_TPP) vanishes (eq 2.11),
    exactly, with momentum theory's v_I (eq 2.7) at advance ratio mu = V cos(alpha_TPP) / (Omega R).

    At lambda' = 0, V sin(alpha) = k v_I and the inflow is lambda = V sin(alpha) - v_I =
    (k - 1) v_I, so eq 2.7, v_I = v_h^2 / sqrt((mu Omega R)^2 + lambda^2), is a quadratic in
    v_I^2. In tip-speed units (v_h^2 = C_T / 2) its positive root, written without
    cancellation (`level_induced_velocity` is the case |k - 1| = 1), and the angle are

        v_I / (Omega R) = sqrt(2) (C_T / 2) / sqrt(sqrt(mu^4 + (k - 1)^2 C_T^2) + mu^2),
        tan(alpha_TPP) = k v_I / (mu Omega R)

    so alpha_TPP depends on mu, C_T and k alone, and lies in (0, pi/2). The seed correlates this
    line with the peak of P_av (Fig. 2.9c with k = 0.7, Fig. 5.6-5.7 with k = 0.6);
    `zero_effective_inflow_alpha_linearised` is its linearisation about alpha = 0 (eq 2.12-2.13).
    Arguments broadcast. **Raises:** `ValueError` unless mu > 0, C_T > 0 and k > 0 (at run
    time under `jit`).
    """
    mu = check_range("mu", mu, 0.0, None, lower_inclusive=False)
    thrust_coefficient = check_range("thrust_coefficient", thrust_coefficient, 0.0, None, lower_inclusive=False)
    k = check_range("k", k, 0.0, None, lower_inclusive=False)
    mu2 = jnp.asarray(mu) ** 2
    root = jnp.sqrt(jnp.sqrt(mu2**2 + ((k - 1.0) * thrust_coefficient) ** 2) + mu2)
    induced = jnp.sqrt(2.0) * (0.5 * thrust_coefficient) / root
    return jnp.arctan2(k * induced, mu)


def effective_inflow_angle_high_speed(
    airspeed_ft_s, gamma_eff, thrust_lb, weight_lb, disk_area_ft2, flat_plate_area_ft2, density_slug_ft3, k
) -> Float[Array, "..."]:
    """chi'' ~ -k T / (2 rho A V^2) - rho V^2 f / (2 W) - gamma_eff (eq 5.4, mu > 0.1, T = W).

    The approximation behind the AH-1 map of Fig. 5.7.
    """
    v2 = airspeed_ft_s**2
    return (
        -k * thrust_lb / (2.0 * density_slug_ft3 * disk_area_ft2 * v2)
        - 0.5 * density_slug_ft3 * v2 * flat_plate_area_ft2 / weight_lb
        - gamma_eff
    )
