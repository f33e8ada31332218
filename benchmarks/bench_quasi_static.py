"""Time `quasi_static` over a batch of flight conditions against plain NumPy doing the same work.

The NumPy version is the same algorithm (small-angle force balance, eq 5.1, then the momentum
inflow of eq 2.7 by vectorised bisection on the same bracket, 60 halvings), so the ratio is
what JAX/XLA buys. Run:  python benchmarks/bench_quasi_static.py [n_states]
"""

from __future__ import annotations

import os
import sys
import time

from _timing import median_time


def numpy_quasi_static(v, gamma, accel, radius, omega, weight, f, rho=0.002378, k=0.6, g=32.2):
    import numpy as np

    area = np.pi * radius**2
    dw = 0.5 * rho * v**2 * f / weight
    alpha = -dw - gamma - accel / g
    vh2 = weight / (2 * rho * area)
    vh = np.sqrt(vh2)
    normal, edge = v * np.sin(alpha), v * np.cos(alpha)

    def resid(lam):
        return lam - normal + vh2 / np.sqrt(edge**2 + lam**2)

    down = resid(np.zeros_like(v)) >= 0
    lo = np.where(down, np.minimum(normal - vh, -vh), 0.0)
    hi = np.where(down, 0.0, normal)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        neg = resid(mid) < 0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    lam = 0.5 * (lo + hi)
    v_i = normal - lam
    lam_eff = -k * v_i + normal
    return alpha, v / (omega * radius), lam / (omega * radius), np.arctan2(lam_eff, edge)



def main(n=100_000):
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    import qsam_jax as qs

    ac = qs.aircraft.load("AH-1")
    rng = np.random.default_rng(0)
    v = rng.uniform(80.0, 160.0, n)
    gamma = np.deg2rad(rng.uniform(-9.0, 0.0, n))
    accel = rng.uniform(-3.0, 0.0, n)

    @jax.jit
    def jax_qs(v, gamma, accel):
        st = qs.performance.quasi_static(ac, v, gamma, accel)
        return st.alpha_tpp, st.mu, st.inflow_ratio, st.effective_inflow_angle

    args = tuple(map(jnp.asarray, (v, gamma, accel)))
    t_compile = time.perf_counter()
    jax.block_until_ready(jax_qs(*args))
    t_compile = time.perf_counter() - t_compile
    t_jax = median_time(lambda: jax.block_until_ready(jax_qs(*args)))
    radius, omega = float(ac.radius_ft), float(ac.rotor_speed_rad_s)
    ref = numpy_quasi_static(v, gamma, accel, radius, omega, float(ac.weight_lb), float(ac.flat_plate_area_ft2))
    t_np = median_time(
        lambda: numpy_quasi_static(v, gamma, accel, radius, omega, float(ac.weight_lb), float(ac.flat_plate_area_ft2)), 3
    )
    err = max(float(np.max(np.abs(np.asarray(a) - b))) for a, b in zip(jax_qs(*args), ref))
    print(f"quasi_static, {n} states, float64 (machine: {os.cpu_count()} CPUs)")
    print(f"  compile  {t_compile * 1e3:8.1f} ms")
    print(f"  jax      {t_jax * 1e3:8.1f} ms   ({n / t_jax / 1e6:.2f} M states/s)")
    print(f"  numpy    {t_np * 1e3:8.1f} ms")
    print(f"  ratio numpy/jax = {t_np / t_jax:.1f}   max |difference| = {err:.1e}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
