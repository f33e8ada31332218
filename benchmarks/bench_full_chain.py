"""Full-chain optimisation cost: SEL_av (eq 5.6) of the Chapter-5 approach, its gradient, finite
differences of it, and a whole optimisation (<= 50 iterations), in one run.

    XLA_FLAGS=--xla_cpu_experimental_ynn_fusion_type= python benchmarks/bench_full_chain.py [--spacing-ft 55]

Targets (issue 13): the gradient <= 3x its forward; an optimisation of the Chapter-5 decelerating
approach (93 -> 53 kt, -6 deg) with <= 50 iterations <= 5 min on 2 cores. Finite differences of the
same objective need 2 forwards per design variable (central), the comparison our one reverse
pass replaces. Times are after compilation (the compile times are printed apart), the median of
`--repeat` runs, on the small AH-1 database and the Fig. 5.8 plane at `--spacing-ft`.
"""

from __future__ import annotations

import argparse
import time

import jax

jax.config.update("jax_enable_x64", True)

import equinox as eqx  # noqa: E402
import jax.flatten_util  # noqa: E402
import numpy as np  # noqa: E402

import qsam_jax as qs  # noqa: E402
import qsam_jax.optimize as opt  # noqa: E402


def _timed(fn, repeat: int) -> tuple[float, float]:
    """(first call incl. compilation, median of `repeat` later calls), seconds."""
    start = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - start
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - start)
    return first, float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spacing-ft", type=float, default=55.0, help="observer spacing of the Fig. 5.8 plane")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--max-steps", type=int, default=10, help="inner BFGS steps per update")
    parser.add_argument("--max-outer-steps", type=int, default=5, help="augmented-Lagrangian updates")
    parser.add_argument("--wind-kt", type=float, default=0.0)
    parser.add_argument("--no-optimisation", action="store_true", help="time the objective and its gradient only")
    args = parser.parse_args()

    ac = qs.aircraft.load("AH-1")
    db = qs.spheres.small_database()
    plane = qs.ground.ObserverPlane(spacing_ft=args.spacing_ft)
    start = opt.chapter5_start(ac, wind_kt=args.wind_kt)
    counts = opt.full_chain_element_counts(ac, start, wind_kt=args.wind_kt)
    flat, rebuild = jax.flatten_util.ravel_pytree(start)
    print(f"plane: {plane.points.shape[0]} observers ({args.spacing_ft:g} ft); elements {counts} "
          f"(= {sum(counts)}, the start needs {opt.full_chain_trajectory(ac, start).n_control_points}); "
          f"{flat.size} design numbers")

    # The database is an argument of the compiled functions (a Module's leaves), not a constant.
    objective = opt.FullChainObjective(db, ac, plane, counts, args.wind_kt)
    forward = eqx.filter_jit(lambda f, x: f(rebuild(x)))
    gradient = eqx.filter_jit(lambda f, x: jax.value_and_grad(lambda y: f(rebuild(y)))(x))
    f_first, f_time = _timed(lambda: forward(objective, flat), args.repeat)
    g_first, g_time = _timed(lambda: gradient(objective, flat), args.repeat)
    n_free = 3 * (start.x_ft.size - 2) + start.flat_plate_area_ft2.size  # minimize_noise's default free set
    print(f"forward   {f_time:8.2f} s  (first call {f_first:.1f} s)  SEL_av = {float(forward(objective, flat)):.2f} dBA")
    print(f"gradient  {g_time:8.2f} s  (first call {g_first:.1f} s)  ratio gradient / forward = {g_time / f_time:.2f}")
    print(f"central finite differences of the {n_free} free design variables: {2 * n_free} forwards = "
          f"{2 * n_free * f_time:.1f} s, {2 * n_free * f_time / g_time:.1f}x our gradient")

    if args.no_optimisation:
        return
    began = time.perf_counter()
    result = opt.minimize_full_chain(db, ac, start, observers=plane, wind_kt=args.wind_kt,
                                     max_steps=args.max_steps, max_outer_steps=args.max_outer_steps)
    jax.block_until_ready(result.value_db)
    wall = time.perf_counter() - began
    steps = int(result.n_steps)
    before = float(forward(objective, flat))
    print(f"optimisation: {steps} inner steps ({args.max_outer_steps} x <= {args.max_steps}), {wall:.1f} s "
          f"incl. compilation; SEL_av {before:.2f} -> {float(result.value_db):.2f} dBA "
          f"({before - float(result.value_db):.2f} dB lower); {result.message}; "
          f"constraint violation {float(result.constraint_violation):.2g}")


if __name__ == "__main__":
    main()
