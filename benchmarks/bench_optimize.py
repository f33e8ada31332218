"""Time the Appendix-D optimisation: the semi-empirical objective F (eq D.8) and its gradient, a whole Fig. D.4
study (16 starts, vmapped), our gradient against finite differences, and SciPy's SLSQP against our solver.

Problem: the AH-1, the semi-empirical model (eq D.3 + D.4) fitted to the small database's ground-average table
(the test suite's: a 250 ft plane of the Fig. 5.8 plane's size, 11 advance ratios, 19 tip-path-plane angles,
6 heights; its computation and fit are timed too), 32 Gauss-Legendre nodes a segment. Rows:

- F and dF/d(waypoints) for 2 and 3 segments after compilation (jit), against a plain NumPy F of the same
  quadrature (the same eq D.3 parameters interpolated by SciPy's natural cubic spline, alpha_TPP from eq 5.1);
- the cost of the gradient by central finite differences of the same jitted F (2 evaluations a coordinate);
- a Fig. D.4 study: 50,000 ft, 70 kt, 2 segments, 16 starts in one vmapped `minimize_noise`, first call
  (compilation included) and again;
- SciPy's SLSQP (with our jitted F and gradient) from the same 16 starts, one after another, and how far its
  optima are from ours.

Run:  python benchmarks/bench_optimize.py [--synthetic]   (--synthetic: a model of chosen parameters instead of
the fitted one, skipping the table)
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")


def main() -> None:
    import jax

    jax.config.update("jax_enable_x64", True)
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np
    import scipy.interpolate
    import scipy.optimize

    import qsam_jax as qs
    from _timing import median_time

    opt = qs.optimize
    ac = qs.aircraft.load("AH-1")
    if "--synthetic" not in sys.argv:
        t0 = time.perf_counter()
        db = qs.spheres.small_database()
        plane = qs.ground.ObserverPlane(x_min_ft=-4000.0, x_max_ft=4000.0, y_min_ft=-2000.0, y_max_ft=2000.0,
                                        spacing_ft=250.0)
        table = opt.ground_average_table(db, ac, [50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0], plane=plane,
                                         mu=np.asarray(db.mu)[::2], alpha_tpp=np.asarray(db.alpha_tpp)[::4])
        t1 = time.perf_counter()
        model = opt.SemiEmpiricalModel.fit(table)
        print(f"ground-average table {table.shape} in {t1 - t0:.1f} s, eq D.3/D.4 fit in {time.perf_counter() - t1:.1f} s "
              "(first calls, compilation included)")
    else:
        mu = np.linspace(0.06, 0.26, 21)
        model = opt.SemiEmpiricalModel(mu, 85.0 + 50.0 * mu, 1e5 * (1.0 + 0.0 * mu), 2e5 * (1.0 + 0.0 * mu),
                                       np.deg2rad(8.0 - 40.0 * (mu - 0.1)), [-4.0, -0.8, 0.1], reference_height_ft=500.0,
                                       aircraft_name="AH-1")
    objective = opt.SemiEmpiricalObjective(model, ac)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__}")

    # The same F in NumPy: Gauss-Legendre on each segment, eq D.3 + D.4, alpha_TPP = -D/W - gamma - (dV/dt)/g.
    nodes, weights = np.polynomial.legendre.leggauss(32)
    splines = [scipy.interpolate.CubicSpline(np.asarray(model.mu), np.asarray(p), bc_type="natural")
               for p in (model.spl_o_db, model.i21, model.i22, model.alpha_tpp0_eff)]
    coefficients = np.asarray(model.height_coefficients)
    tip, f_area, weight = float(ac.tip_speed_ft_s), float(ac.flat_plate_area_ft2), float(ac.weight_lb)

    def numpy_f(x, z, v):
        total = 0.0
        for i in range(x.size - 1):
            dx, dz = x[i] - x[i + 1], z[i + 1] - z[i]
            s, gamma = math.hypot(dx, dz), math.atan2(dz, dx)
            accel = (v[i + 1] ** 2 - v[i] ** 2) / (2 * s)
            tau = 0.5 * (nodes + 1.0)
            zq, vq = z[i] + dz * tau, np.sqrt(v[i] ** 2 + (v[i + 1] ** 2 - v[i] ** 2) * tau)
            mu_q = np.clip(vq / tip, model.mu[0], model.mu[-1])
            alpha = -0.5 * qs.units.AIR_DENSITY_SLUG_FT3 * vq**2 * f_area / weight - gamma - accel / qs.units.GRAVITY_FT_S2
            spl_o, i21, i22, a0 = (sp(mu_q) for sp in splines)
            i2 = np.maximum(np.where(alpha < a0, i21, i22), 0.0)
            lg = np.log(zq / model.reference_height_ft)
            level = spl_o - 20 * np.log10(1 + i2 * (vq / tip) ** 2 * (a0 - alpha) ** 2) + sum(
                c * lg ** (k + 1) for k, c in enumerate(coefficients))
            total += np.sum(0.5 * weights * s / vq * 10 ** (level / 10))
        return 10 * np.log10(total)

    v70 = float(qs.units.kt_to_ft_s(70.0))
    f_jit = eqx.filter_jit(objective)
    g_jit = eqx.filter_jit(lambda w: jax.grad(objective)(w))
    print("\nF (eq D.8) and its gradient, after compilation")
    for n in (2, 3):
        wp = opt.Waypoints(np.linspace(50000.0, 0.0, n + 1), np.linspace(1000.0, 50.0, n + 1) + np.r_[0, [300.0] * (n - 1), 0],
                           np.linspace(150.0, 100.0, n + 1))
        jax.block_until_ready(f_jit(wp)), jax.block_until_ready(g_jit(wp))
        t_f = median_time(lambda: jax.block_until_ready(f_jit(wp)), 50)
        t_g = median_time(lambda: jax.block_until_ready(g_jit(wp)), 50)
        x, z, v = (np.asarray(a) for a in (wp.x_ft, wp.z_ft, wp.airspeed_ft_s))
        t_np = median_time(lambda: numpy_f(x, z, v), 50)
        n_coords = 3 * (n - 1)  # the free coordinates: interior x, z, V
        step = lambda a: jax.block_until_ready(f_jit(a))  # noqa: E731
        t_fd = median_time(lambda: [step(wp) for _ in range(2 * n_coords)], 5)
        print(f"  {n} segments: F {t_f * 1e3:.3f} ms, gradient {t_g * 1e3:.3f} ms ({t_g / t_f:.1f}x F; target <= 5 ms), "
              f"NumPy F {t_np * 1e3:.3f} ms (ours {t_np / t_f:.1f}x faster); F = {float(f_jit(wp)):.12f}, NumPy "
              f"{numpy_f(x, z, v):.12f} dB")
        print(f"    central differences over the {n_coords} free coordinates: {t_fd * 1e3:.3f} ms = {t_fd / t_g:.1f}x our "
              "gradient (and all 3(n+1) coordinates would be "
              f"{t_fd * (3 * (n + 1)) / n_coords * 1e3:.3f} ms)")

    print("\nFig. D.4 study: 50,000 ft, 70 kt, 2 segments, 16 starts vmapped")
    t0 = time.perf_counter()
    study = opt.appendix_d_study(model, ac, starts=16)
    t_first = time.perf_counter() - t0
    t_again = median_time(lambda: opt.appendix_d_study(model, ac, starts=16), 3)
    print(f"  first call {t_first:.1f} s (compilation included), again {t_again:.2f} s (target <= 30 s); "
          f"{int(np.sum(np.asarray(study.result.converged)))}/16 converged")
    print("  " + study.summary().replace("\n", "\n  "))

    print("\nSciPy SLSQP with our jitted F and gradient, the same 16 starts one after another")
    starts = study.starts
    f2 = eqx.filter_jit(lambda p: objective(opt.Waypoints(jnp.stack([50000.0, p[0], 0.0]), jnp.stack([1000.0, p[1], 50.0]),
                                                          jnp.full(3, v70))))
    g2 = eqx.filter_jit(jax.grad(f2))
    tan9 = math.tan(math.radians(9.0))

    def tan_gamma(p):
        return np.array([(p[1] - 1000.0) / (50000.0 - p[0]), (50.0 - p[1]) / p[0]])

    cons = [{"type": "ineq", "fun": lambda p: np.concatenate([tan9 - tan_gamma(p), tan9 + tan_gamma(p)])},
            {"type": "ineq", "fun": lambda p: np.array([50000.0 - p[0] - 1.0, p[0] - 1.0])}]
    f2(jnp.asarray([25000.0, 500.0])), g2(jnp.asarray([25000.0, 500.0]))

    def slsqp_all():
        out = []
        for k in range(16):
            p0 = np.array([float(starts.x_ft[k, 1]), float(starts.z_ft[k, 1])])
            out.append(scipy.optimize.minimize(lambda p: float(f2(jnp.asarray(p))), p0,
                                               jac=lambda p: np.asarray(g2(jnp.asarray(p))), method="SLSQP",
                                               bounds=[(1.0, 49999.0), (50.0, 1500.0)], constraints=cons,
                                               options={"ftol": 1e-12, "maxiter": 500}))
        return out

    refs = slsqp_all()
    t_slsqp = median_time(slsqp_all, 3)
    ours = np.asarray(study.result.value_db)
    theirs = np.array([r.fun for r in refs])
    same = np.abs(ours - theirs) < 0.01
    print(f"  SLSQP {t_slsqp:.2f} s for 16 starts vs ours {t_again:.2f} s vmapped ({t_slsqp / t_again:.2f}x); "
          f"{sum(r.success for r in refs)}/16 succeeded; {int(same.sum())}/16 starts reach the same F (within 0.01 dB; "
          f"the others other local minima: ours {np.round(ours[~same], 2).tolist()}, SLSQP "
          f"{np.round(theirs[~same], 2).tolist()} dB); lowest F: ours {ours.min():.4f}, SLSQP {theirs.min():.4f} dB")


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    main()
