"""Time `trim` over the 36 x 13 sweep (40-100 kt x 0 to -12 deg) against SciPy's fsolve.

The reference is the same five trim equations (qsam_jax/performance/_trim.py with the closed
forms of _rotor_blade_element.py and the airframe of _airframe.py), written again in plain
NumPy and solved one flight condition at a time by `scipy.optimize.fsolve` (MINPACK hybrd,
finite-difference Jacobian) from the same starting point. The ratio is what batching the
Newton solves under jit/vmap buys; the largest difference between the two solutions checks
the port. Run:  python benchmarks/bench_trim.py
"""

from __future__ import annotations

import os
import time

from _timing import median_time

RHO = 0.002378


def numpy_residuals(x, v, gamma, ac, p, extras=False):
    """The residuals of `qsam_jax.performance._trim._evaluate`, in NumPy (same order and scaling);
    with `extras`, also the H-force (lb), the TPP cyclic theta_1s,TPP and mu."""
    import numpy as np

    alpha, t_over_w, theta75, lam, beta_1c = x
    w, tip, area, sigma, f0 = ac["weight"], ac["tip_speed"], ac["area"], ac["solidity"], ac["f"]
    r0, b, tw, a = p["root_cutout"], p["tip_loss"], p["twist"], p["lift_curve_slope"]
    i0, i1, i2, i3 = ((b ** (n + 1) - r0 ** (n + 1)) / (n + 1) for n in range(4))
    j1 = (1.0 - r0**2) / 2.0
    thrust, rotor_force = t_over_w * w, RHO * area * tip**2
    lam_ft = lam * tip
    v_i = v * np.sin(alpha) - lam_ft
    e = 0.5 * abs(np.arctan2(v * np.cos(alpha), -lam_ft))
    mu, lam0, lam1c = v * np.cos(alpha) / tip, -lam, e * v_i / tip
    theta_a = theta75 - 0.75 * tw
    th1s = -mu * (theta_a * i2 + tw * i3 - 0.5 * lam0 * i1) / (0.5 * i3 + 0.375 * mu**2 * i1)
    beta0 = p["precone"]
    th1c = (lam1c * i3 + mu * beta0 * i2) / (i3 + 0.25 * mu**2 * i1)
    sa2 = 0.5 * sigma * a
    c_t = sa2 * (theta_a * (i2 + 0.5 * mu**2 * i0) + tw * (i3 + 0.5 * mu**2 * i1) + th1s * mu * i1 - lam0 * i1)
    c_h = sa2 * (
        0.5 * mu * lam0 * (theta_a * i0 + tw * i1)
        + 0.5 * th1s * lam0 * i1
        + 0.125 * th1c * mu * (lam1c * i1 + mu * beta0 * i0)
        - beta0 * th1c * (0.5 * i2 + 0.125 * mu**2 * i0)
        + 0.5 * beta0 * (lam1c * i2 + mu * beta0 * i1)
        + p["profile_drag_coefficient"] / a * mu * j1
    )
    h = c_h * rotor_force
    alpha_f = alpha + beta_1c - p["shaft_tilt"]
    q = 0.5 * RHO * v**2
    d_f = q * f0  # the baseline fuselage: constant f_o, no lift or moment (Appendix A)
    alpha_hs = alpha_f + p["stabilizer_incidence"] - np.arctan2(p["stabilizer_downwash_factor"] * v_i, v)
    l_hs = q * p["stabilizer_area_ft2"] * p["stabilizer_lift_slope"] * alpha_hs
    d_hs = l_hs**2 / (q * np.pi * p["stabilizer_span_ft"] ** 2)
    drag, lift = d_f + d_hs + h * np.cos(alpha), l_hs - h * np.sin(alpha)
    tilt = p["shaft_tilt"] - beta_1c
    fx, fz = -thrust * np.sin(tilt) - h * np.cos(tilt), thrust * np.cos(tilt) - h * np.sin(tilt)
    m_mr = p["hub_forward_of_cg_ft"] * fz - p["hub_height_ft"] * fx
    m_hs = -p["stabilizer_arm_ft"] * (d_hs * np.sin(alpha_f) + l_hs * np.cos(alpha_f))
    vh2 = thrust / (2 * RHO * area)
    residuals = [
        t_over_w * np.sin(alpha) + drag / w + np.sin(gamma),
        t_over_w * np.cos(alpha) + lift / w - np.cos(gamma),
        c_t * rotor_force / w - t_over_w,
        (v_i - vh2 / np.hypot(v * np.cos(alpha), lam_ft)) / np.sqrt(w / (2 * RHO * area)),
        (m_mr + m_hs) / p["pitch_inertia_slug_ft2"],
    ]
    return (residuals, dict(h_force=h, cyclic_tpp=th1s, mu=mu)) if extras else residuals


def numpy_initial_guess(v, gamma, ac, p):
    """`_trim._initial_guess` in NumPy: flat-plate force balance, level momentum inflow, hover collective."""
    import numpy as np

    w, area, tip = ac["weight"], ac["area"], ac["tip_speed"]
    x, z = -0.5 * RHO * v**2 * ac["f"] / w - np.sin(gamma), np.cos(gamma)
    alpha = np.arctan2(x, z)
    vh2 = w / (2 * RHO * area)
    v_i = np.sqrt(2.0) * vh2 / np.sqrt(np.sqrt(v**4 + 4.0 * vh2**2) + v**2)
    c_w = w / (RHO * area * tip**2)
    theta = 6.0 * c_w / (ac["solidity"] * p["lift_curve_slope"]) + 1.5 * np.sqrt(0.5 * c_w)
    return [alpha, np.hypot(x, z), theta, (v * np.sin(alpha) - v_i) / tip, 0.0]



def main():
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")
    import jax
    import jax.numpy as jnp
    import numpy as np
    from scipy.optimize import fsolve

    jax.config.update("jax_enable_x64", True)
    import qsam_jax as qs

    ac = qs.aircraft.load("Bell206B")
    params = qs.performance.load_trim_parameters("Bell206B")
    speeds = qs.units.kt_to_ft_s(np.linspace(40.0, 100.0, 36))
    gammas = np.deg2rad(np.linspace(0.0, -12.0, 13))
    v_grid, g_grid = (a.ravel() for a in np.meshgrid(speeds, gammas, indexing="ij"))

    v_jax, g_jax = jnp.asarray(v_grid), jnp.asarray(g_grid)
    t_compile = time.perf_counter()
    state = jax.block_until_ready(qs.performance.trim(ac, v_jax, g_jax))
    t_compile = time.perf_counter() - t_compile
    t_jax = median_time(lambda: jax.block_until_ready(qs.performance.trim(ac, v_jax, g_jax)))

    ac_np = dict(
        weight=float(ac.weight_lb), tip_speed=float(ac.tip_speed_ft_s), area=float(ac.disk_area_ft2),
        solidity=float(ac.solidity), f=float(ac.flat_plate_area_ft2),
    )
    numeric = (f for f in params.__dataclass_fields__ if f not in ("name", "coning", "sources"))
    p_np = {field: float(getattr(params, field)) for field in numeric}

    def scipy_sweep():
        return np.array([
            fsolve(numpy_residuals, numpy_initial_guess(v, g, ac_np, p_np), args=(v, g, ac_np, p_np), xtol=1e-13)
            for v, g in zip(v_grid, g_grid)
        ])

    t_scipy = median_time(scipy_sweep, 3)
    ref = scipy_sweep()
    unknowns = ("alpha_tpp", "thrust_over_weight", "collective", "inflow_ratio", "beta_1c")
    ours = np.stack([np.asarray(getattr(state, f)) for f in unknowns], axis=1)
    worst = max(np.max(np.abs(numpy_residuals(x, v, g, ac_np, p_np))) for x, v, g in zip(ours, v_grid, g_grid))
    print(f"trim, {v_grid.size} flight conditions (36 speeds x 13 flight path angles), float64, {os.cpu_count()} CPUs")
    print(f"  compile + first call  {t_compile * 1e3:9.1f} ms")
    print(f"  jax (jit, vmap)       {t_jax * 1e3:9.2f} ms   ({v_grid.size / t_jax:,.0f} trims/s)")
    print(f"  scipy fsolve loop     {t_scipy * 1e3:9.1f} ms")
    print(f"  ratio scipy/jax = {t_scipy / t_jax:.0f}")
    print(f"  max |jax - scipy| over the 5 unknowns = {np.max(np.abs(ours - ref)):.1e}; "
          f"largest NumPy residual at the JAX solution = {worst:.1e}")


if __name__ == "__main__":
    main()
