"""Time the lower-order flight models on the seed's 60-second maneuvers against NumPy/SciPy.

Each maneuver of about 60 s ("slow-deceleration", Fig. 4.25, and "gamma-effective", Fig. 4.31),
on the default grid of half a rotor revolution (773 times), through every model, both ways:

- inverse simulation: `qsam_jax.performance.inverse_simulation` (the labelled Dataset, with the
  trim values and the eq 3.23 estimate) and the model's own `inverse` (the compiled solve);
- time integration under the controls the inverse found: `time_integration` (Tsit5, PID), for
  every kind of controls the model takes (the fourth order's "pitch": collective and cyclic).

The target is at most 1 s for each after compilation (issue 4). The reference does the same
work in plain NumPy/SciPy, one flight condition at a time (the first order's closed form at
once): the Appendix-A equations of benchmarks/bench_trim.py with the inertial terms,
`scipy.optimize.fsolve` for every algebraic solve (per time for the second order and the third
order's forces, per trapezoidal step of eq 3.38 for the fourth and the third order's pitch,
inside the right-hand side for time integration)
and `scipy.integrate.solve_ivp` (RK45, the same tolerances) for the trajectories. JAX times are medians of several runs after compilation,
SciPy's one run; the largest difference between the two results checks the port.
Run:  python benchmarks/bench_flight_models.py
"""

from __future__ import annotations

import os
import time

from bench_trim import numpy_initial_guess, numpy_residuals
from _timing import median_time

G = 32.2
MANEUVERS = ("slow-deceleration", "gamma-effective")



def timed(fn):
    """(seconds, result) of one run: the SciPy references take seconds each."""
    t0 = time.perf_counter()
    result = fn()
    return time.perf_counter() - t0, result


def maneuver_residuals(x, v, gamma, accel, normal_accel, q, ac, p, extras=False):
    """The second/fourth-order equations: bench_trim's, the inertial terms, q on the stabilizer."""
    p = dict(p, stabilizer_incidence=p["stabilizer_incidence"] + q * p["stabilizer_arm_ft"] / v)
    r, more = numpy_residuals(x, v, gamma, ac, p, extras=True)
    r = [r[0] + accel / G, r[1] - normal_accel / G, r[2], r[3], r[4]]
    return (r, more) if extras else r


def third_order_accel(x, v, gamma, h_force, ac):
    """Eq 3.34: dV/dt = -g (D_F,0 + H) / W - g alpha T/W - g gamma."""
    return -G * (0.5 * 0.002378 * v**2 * ac["f"] / ac["weight"] + h_force / ac["weight"] + x[0] * x[1] + gamma)


def pitch_rate_increments(mu, q, ac, p):
    """`pitch_rate_control_increments` in NumPy: (d collective, d cyclic) for the pitch rate q."""
    r0, b = p["root_cutout"], p["tip_loss"]
    i0, i1, i2, i3 = ((b ** (n + 1) - r0 ** (n + 1)) / (n + 1) for n in range(4))
    per_cyclic = mu * i1 / (i2 + 0.5 * mu**2 * i0)
    d_cyclic = 2.0 * q / ac["omega"] / (p["lock_number"] * (0.5 * i3 + 0.375 * mu**2 * i1 - mu * i2 * per_cyclic))
    return -per_cyclic * d_cyclic, d_cyclic


def numpy_inverse_first(k, ac):
    """Eq 3.30: alpha_TPP = (-D/W - gamma - (dV/dt)/g) / (1 + V gamma'/g), flat-plate drag (eq 3.13)."""
    drag = 0.5 * 0.002378 * k["v"] ** 2 * ac["f"] / ac["weight"]
    return (-drag - k["gamma"] - k["accel"] / G) / (1.0 + k["normal"] / G)


def scipy_inverse_second(k, ac, p):
    import numpy as np
    from scipy.optimize import fsolve

    out = []
    for v, g, a, n in zip(k["v"], k["gamma"], k["accel"], k["normal"]):
        guess = numpy_initial_guess(v, g + a / G, ac, p)
        out.append(fsolve(maneuver_residuals, guess, args=(v, g, a, n, 0.0, ac, p), xtol=1e-12))
    return np.array(out)[:, 0]


def scipy_inverse_fourth(k, ac, p):
    import numpy as np
    from scipy.optimize import fsolve

    dt = k["t"][1] - k["t"][0]
    x = fsolve(
        maneuver_residuals,
        numpy_initial_guess(k["v"][0], k["gamma"][0] + k["accel"][0] / G, ac, p),
        args=(k["v"][0], k["gamma"][0], k["accel"][0], k["normal"][0], 0.0, ac, p),
        xtol=1e-12,
    )
    theta, q, qdot = x[0] + k["gamma"][0] + x[4] - p["shaft_tilt"], 0.0, 0.0
    alphas = [x[0]]

    def step(x, v, g, a, n, theta_p, q_p, qdot_p):
        theta = x[0] + g + x[4] - p["shaft_tilt"]
        q = 2.0 * (theta - theta_p) / dt - q_p
        r = maneuver_residuals(x, v, g, a, n, q, ac, p)
        qdot = r[4]
        r[4] = 0.5 * dt * (q - q_p - 0.5 * dt * (qdot + qdot_p))
        return r, theta, q, qdot

    for v, g, a, n in zip(k["v"][1:], k["gamma"][1:], k["accel"][1:], k["normal"][1:]):
        x = fsolve(lambda y: step(y, v, g, a, n, theta, q, qdot)[0], x, xtol=1e-12)
        _, theta, q, qdot = step(x, v, g, a, n, theta, q, qdot)
        alphas.append(x[0])
    return np.array(alphas)


def scipy_inverse_third(k, ac, p):
    """Eq 3.34 per time for (alpha_TPP, theta_0.75, lambda), then eq 3.38 per step for beta_1c alone."""
    import numpy as np
    from scipy.optimize import fsolve

    forces = []
    for v, g, a, n in zip(k["v"], k["gamma"], k["accel"], k["normal"]):
        x = np.array(numpy_initial_guess(v, g + a / G, ac, p))
        x[1] = 1.0 + n / G  # eq 3.27

        def eqs(z, x=x, v=v, g=g, a=a):
            x[[0, 2, 3]] = z
            r, more = maneuver_residuals(x, v, g, 0.0, 0.0, 0.0, ac, p, extras=True)
            return [(a - third_order_accel(x, v, g, more["h_force"], ac)) / G, r[2], r[3]]

        x[[0, 2, 3]] = fsolve(eqs, x[[0, 2, 3]], xtol=1e-12)
        forces.append(x.copy())
    dt = k["t"][1] - k["t"][0]
    x = forces[0]
    x[4] = fsolve(lambda b: [maneuver_residuals(np.r_[x[:4], b], k["v"][0], k["gamma"][0], 0, 0, 0, ac, p)[4]],
                  [0.0], xtol=1e-12)[0]
    theta, q, qdot = x[0] + k["gamma"][0] + x[4] - p["shaft_tilt"], 0.0, 0.0
    pitches = [theta]

    def step(b, x, v, g, theta_p, q_p, qdot_p):
        theta = x[0] + g + b - p["shaft_tilt"]
        q = 2.0 * (theta - theta_p) / dt - q_p
        qdot = maneuver_residuals(np.r_[x[:4], b], v, g, 0.0, 0.0, q, ac, p)[4]
        return 0.5 * dt * (q - q_p - 0.5 * dt * (qdot + qdot_p)), theta, q, qdot

    beta = x[4]
    for x, v, g in zip(forces[1:], k["v"][1:], k["gamma"][1:]):
        beta = fsolve(lambda b: [step(b[0], x, v, g, theta, q, qdot)[0]], [beta], xtol=1e-10)[0]
        _, theta, q, qdot = step(beta, x, v, g, theta, q, qdot)
        pitches.append(theta)
    return np.array([f[0] for f in forces]), np.array(pitches)


def scipy_forward(order, k, controls, ac, p):
    import numpy as np
    from scipy.integrate import solve_ivp
    from scipy.optimize import fsolve

    t, alpha_c, tw_c = controls[:3]

    def algebraic(y, alpha, tw, free, equations, q, beta_1c=None):
        v, g = y[0], y[1]
        x = np.array(numpy_initial_guess(v, g, ac, p))
        x[0], x[1] = alpha, tw
        if beta_1c is not None:
            x[4] = beta_1c

        def eqs(z):
            x[free] = z
            r = maneuver_residuals(x, v, g, 0.0, 0.0, q, ac, p)
            return [r[e] for e in equations]

        x[free] = fsolve(eqs, x[free], xtol=1e-10)
        return maneuver_residuals(x, v, g, 0.0, 0.0, q, ac, p)

    def pitch_driven(y, collective, cyclic):
        """Eq 3.36: (alpha_TPP, T/W, lambda) from the thrust, inflow and cyclic equations."""
        v, g, q, theta = y
        x = np.array(numpy_initial_guess(v, g, ac, p))

        def complete(z):
            x[[0, 1, 3]] = z
            d_collective, d_cyclic = pitch_rate_increments(v * np.cos(x[0]) / ac["tip_speed"], q, ac, p)
            x[2], x[4] = collective - d_collective, theta - x[0] - g + p["shaft_tilt"]
            r, more = maneuver_residuals(x, v, g, 0.0, 0.0, q, ac, p, extras=True)
            return r, more["cyclic_tpp"] - x[4] + d_cyclic - cyclic

        def eqs(z):
            r, cyclic_residual = complete(z)
            return [r[2], r[3], cyclic_residual]

        return complete(fsolve(eqs, x[[0, 1, 3]], xtol=1e-10))[0]

    def rhs(time_s, y):
        alpha, tw = np.interp(time_s, t, alpha_c), np.interp(time_s, t, tw_c)
        if order == "4-pitch":
            collective, cyclic = (np.interp(time_s, t, c) for c in controls[3:])
            r = pitch_driven(y, collective, cyclic)
            return [-G * r[0], G * r[1] / y[0], r[4], y[2]]
        if order == 3:  # alpha_c, tw_c are alpha_TPP and gamma; controls[3] the gamma rate
            v, q, theta = y
            g, g_rate = tw, np.interp(time_s, t, controls[3])
            x = np.array(numpy_initial_guess(v, g, ac, p))
            x[0], x[1], x[4] = alpha, 1.0 + v * g_rate / G, theta - alpha - g + p["shaft_tilt"]

            def eqs(z):
                x[[2, 3]] = z
                r = maneuver_residuals(x, v, g, 0.0, 0.0, q, ac, p)
                return [r[2], r[3]]

            x[[2, 3]] = fsolve(eqs, x[[2, 3]], xtol=1e-10)
            r, more = maneuver_residuals(x, v, g, 0.0, 0.0, q, ac, p, extras=True)
            return [third_order_accel(x, v, g, more["h_force"], ac), r[4], q]
        if order == 1:
            return [-G * (0.5 * 0.002378 * y[0] ** 2 * ac["f"] / ac["weight"] + k["gamma"][0]) - G * alpha]
        if order == 2:
            r = algebraic(y, alpha, tw, [2, 3, 4], [2, 3, 4], 0.0)
            return [-G * r[0], G * r[1] / y[0]]
        beta_1c = y[3] - alpha - y[1] + p["shaft_tilt"]
        r = algebraic(y, alpha, tw, [2, 3], [2, 3], y[2], beta_1c)
        return [-G * r[0], G * r[1] / y[0], r[4], y[2]]

    four = [k["v"][0], k["gamma"][0], 0.0, k["theta0"]]
    y0 = {1: [k["v"][0]], 2: four[:2], 3: [k["v"][0], 0.0, k["theta0"]], 4: four, "4-pitch": four}[order]
    sol = solve_ivp(rhs, (t[0], t[-1]), y0, method="RK45", t_eval=t, rtol=1e-8, atol=1e-8)
    return sol.y[0]


def main():
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    import qsam_jax as qs

    P = qs.performance
    ac = qs.aircraft.load("Bell206B")
    params = P.load_trim_parameters("Bell206B")
    ac_np = dict(
        weight=float(ac.weight_lb), tip_speed=float(ac.tip_speed_ft_s), area=float(ac.disk_area_ft2),
        solidity=float(ac.solidity), f=float(ac.flat_plate_area_ft2), radius=float(ac.radius_ft),
        omega=float(ac.rotor_speed_rad_s),
    )
    numeric = (f for f in params.__dataclass_fields__ if f not in ("name", "coning", "sources"))
    p_np = {field: float(getattr(params, field)) for field in numeric}
    # Every leaf a float64 array, as inverse_simulation passes them to the model.
    ac_arrays, params_arrays = jax.tree.map(lambda leaf: jnp.asarray(leaf, dtype=jnp.float64), (ac, params))

    print(f"lower-order flight models, Bell 206B, float64, {os.cpu_count()} CPUs; medians, seconds")
    header = ("maneuver", "model", "way", "entry", "core", "scipy", "scipy/entry", "scipy/core")
    print("{:<18} {:<6} {:<8} {:>8} {:>8} {:>8} {:>11} {:>10}  check".format(*header))
    for name in MANEUVERS:
        man = qs.trajectory.maneuver(name)
        times = man.times(dt=float(ac.revolution_period_s) / 2)  # inverse_simulation's grid: half a revolution
        kinematics = P.ManeuverKinematics.from_maneuver(man, times)
        k = {key: np.asarray(value) for key, value in dict(
            t=kinematics.time_s, v=kinematics.airspeed_ft_s, gamma=kinematics.gamma,
            accel=kinematics.accel_ft_s2, normal=kinematics.airspeed_ft_s * kinematics.gamma_rate,
        ).items()}
        for order in (1, 2, 3, 4):
            model = P.LONGITUDINAL_MODELS[order]()
            inverse = P.inverse_simulation(ac, man, order)  # compiles
            jax.block_until_ready(model.inverse(ac_arrays, params_arrays, kinematics))
            t_entry = median_time(lambda: P.inverse_simulation(ac, man, order), 5)
            t_core = median_time(lambda: jax.block_until_ready(model.inverse(ac_arrays, params_arrays, kinematics)), 7)
            reference = {1: lambda: numpy_inverse_first(k, ac_np), 2: lambda: scipy_inverse_second(k, ac_np, p_np),
                         3: lambda: scipy_inverse_third(k, ac_np, p_np)[0],
                         4: lambda: scipy_inverse_fourth(k, ac_np, p_np)}[order]
            t_scipy, alpha = timed(reference)
            check = np.max(np.abs(np.asarray(inverse.alpha_tpp) - alpha))
            print(f"{name:<18} {order:<6} {'inverse':<8} {t_entry:8.3f} {t_core:8.4f} {t_scipy:8.3f} "
                  f"{t_scipy / t_entry:11.1f} {t_scipy / t_core:10.1f}  max|d alpha_TPP| {check:.1e} rad")

            start = P.trim(ac, float(inverse.airspeed_ft_s[0]), float(inverse.gamma[0]))
            for kind in model.control_kinds:
                run = lambda: P.time_integration(ac, inverse, order, initial_trim=start, control_kind=kind)  # noqa: E731
                forward = run()  # compiles
                t_entry = median_time(run, 5)
                variables = {"effective": ("alpha_tpp", "thrust_over_weight"), "path": ("alpha_tpp", "gamma"),
                             "pitch": ("alpha_tpp", "thrust_over_weight", "collective", "cyclic")}[kind]
                controls = tuple(np.asarray(inverse[v]) for v in ("time", *variables))
                if kind == "path":
                    controls += (np.asarray(inverse.gamma_rate),)
                reference_order = "4-pitch" if kind == "pitch" else order
                if order == 1 and kind == "path":  # eq 3.30: the closed-form right-hand side of "effective"
                    print(f"{name:<18} {order:<6} {'fwd-path':<8} {t_entry:8.3f}")
                    continue
                k["theta0"] = float(forward.pitch[0]) if order == 3 else float(start.pitch_attitude)
                t_scipy, airspeed = timed(lambda: scipy_forward(reference_order, k, controls, ac_np, p_np))
                check = np.max(np.abs(np.asarray(forward.airspeed_ft_s) - airspeed))
                print(f"{name:<18} {order:<6} {'fwd-' + kind[:4]:<8} {t_entry:8.3f} {'':>8} {t_scipy:8.3f} "
                      f"{t_scipy / t_entry:11.1f} {'':>10}  max|d V| {check:.1e} ft/s")
    print("entry: the public call (checks, Dataset, trim values); core: model.inverse alone")


if __name__ == "__main__":
    main()
