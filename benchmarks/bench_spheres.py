"""Time sphere selection on a Chapter-5-sized database, and the per-sphere overhead of `build`.

Selection: a 15 x 25 (mu x alpha_TPP) database of 5-degree spheres (72 x 25) in 24 bands,
queried at the control points of an approach (one per rotor revolution), bilinear in energy
(Appendix C), jitted, against NumPy doing the same gather-and-sum. Build: the bookkeeping of
a resumable build (one verified file per sphere, the final netCDF file) with a sphere function
that costs nothing, so what it shows is the overhead a real source model adds to.
Run:  python benchmarks/bench_spheres.py [n_queries]

With ``--real N``: the real thing instead, in float32 (the default precision, accurate since the
reception times are taken relative to each observer): N full-resolution AH-1 spheres per worker
built by `qsam_jax.spheres.build` with 1 and with 2 worker processes. Each sphere's wall and CPU
time is logged by the worker computing it; printed are the start-up (until every worker's first,
compiling, sphere is done), the steady seconds per sphere after it, the scaling of that rate, the
peak memory of a process, and the 15 x 25 database time extrapolated from them (a full build
takes too long to run as a benchmark on a shared machine). XLA's YNN fusion is off in the
workers (``XLA_FLAGS`` is inherited), as in the CLI; set ``OMP_NUM_THREADS=1`` to give the one
in-process worker the same single thread as each of two.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
import types

from _timing import median_time



def numpy_select(mu_grid, alpha_grid, spl, mu, alpha):
    import numpy as np

    i = np.clip(np.searchsorted(mu_grid, mu, side="right") - 1, 0, mu_grid.size - 2)
    j = np.clip(np.searchsorted(alpha_grid, alpha, side="right") - 1, 0, alpha_grid.size - 2)
    s = ((mu - mu_grid[i]) / (mu_grid[i + 1] - mu_grid[i]))[:, None, None, None]
    t = ((alpha - alpha_grid[j]) / (alpha_grid[j + 1] - alpha_grid[j]))[:, None, None, None]
    energy = 10.0 ** (spl / 10.0)
    mixed = (
        (1 - s) * (1 - t) * energy[i, j]
        + s * (1 - t) * energy[i + 1, j]
        + (1 - s) * t * energy[i, j + 1]
        + s * t * energy[i + 1, j + 1]
    )
    return 10.0 * np.log10(mixed)


def free_sphere(ac, mu, alpha_tpp):
    import numpy as np

    psi, theta = np.arange(72) * (2 * np.pi / 72), np.deg2rad(np.arange(-90.0, 31.0, 5.0))
    spl = np.full((72, 25, 24), 80.0 + 100.0 * mu + 20.0 * alpha_tpp)
    return types.SimpleNamespace(
        spl_db=spl, psi=psi, theta=theta, band_hz=np.geomspace(50, 10_000, 24), radius_ft=550.0
    )


def main(n_queries=500):
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")
    import equinox as eqx
    import jax
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    import qsam_jax as qs

    rng = np.random.default_rng(0)
    mu, alpha = np.linspace(0.10, 0.24, 15), np.deg2rad(np.linspace(-4.0, 8.0, 25))
    sphere = free_sphere(None, 0.0, 0.0)
    spl = 70.0 + 30.0 * rng.random((15, 25, 72, 25, 24))
    db = qs.spheres.SphereDatabase.from_arrays(
        mu=mu, alpha_tpp=alpha, psi=sphere.psi, theta=sphere.theta, band_hz=sphere.band_hz, spl_db=spl, radius_ft=550.0
    )
    queries = rng.uniform(mu[0], mu[-1], n_queries), rng.uniform(alpha[0], alpha[-1], n_queries)
    select = eqx.filter_jit(lambda db, m, a: db.select(m, a))
    t0 = time.perf_counter()
    select(db, *queries).block_until_ready()
    compile_s = time.perf_counter() - t0
    jax_s = median_time(lambda: select(db, *queries).block_until_ready())
    numpy_s = median_time(lambda: numpy_select(mu, alpha, spl, *queries), repeats=3)
    np.testing.assert_allclose(select(db, *queries), numpy_select(mu, alpha, spl, *queries), rtol=1e-10)
    levels = n_queries * 72 * 25 * 24
    print(f"select: {n_queries} queries x {72 * 25 * 24} levels, float64, {jax.devices()[0].device_kind}")
    print(f"  JAX jit  {jax_s * 1e3:8.1f} ms  ({levels / jax_s / 1e6:.0f} M levels/s; compile {compile_s:.2f} s)")
    print(
        f"  NumPy    {numpy_s * 1e3:8.1f} ms  ({levels / numpy_s / 1e6:.0f} M levels/s)  ratio {numpy_s / jax_s:.1f}x"
    )

    ac = qs.aircraft.load("AH-1")
    grid = dict(mu=mu[:5], alpha_tpp=alpha[:8])
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        qs.spheres.build(ac, **grid, path=os.path.join(folder, "db.nc"), sphere_fn=free_sphere, progress=False)
        build_s = time.perf_counter() - t0
    n = mu[:5].size * alpha[:8].size
    print(f"build bookkeeping: {n} spheres of {72 * 25 * 24} levels, {build_s:.2f} s ({build_s / n * 1e3:.0f} ms each)")


SPHERE_LOG = "QSAM_BENCH_SPHERE_LOG"  # file each worker appends "pid start end cpu" lines to


def logged_radiation_sphere(ac, mu, alpha_tpp, **kwargs):
    """`qsam_jax.source.radiation_sphere`, its wall times and CPU time logged to $QSAM_BENCH_SPHERE_LOG."""
    import numpy as np

    import qsam_jax as qs

    start, cpu = time.time(), time.process_time()
    sphere = qs.source.radiation_sphere(ac, mu, alpha_tpp, **kwargs)
    np.asarray(sphere.spl_db)  # wait for it
    with open(os.environ[SPHERE_LOG], "a") as log:
        log.write(f"{os.getpid()} {start!r} {time.time()!r} {time.process_time() - cpu!r}\n")
    return sphere


def real_build(n_per_worker: int) -> None:
    """Time `qsam_jax.spheres.build` of real float32 spheres with 1 and 2 workers; extrapolate to 15 x 25."""
    os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")
    import resource
    import statistics

    import numpy as np

    import qsam_jax as qs

    ac = qs.aircraft.load("AH-1")
    steady = {}
    for workers in (1, 2):
        n = n_per_worker * workers
        grid = dict(mu=np.linspace(0.12, 0.20, n), alpha_tpp=np.deg2rad(np.array([3.0])))
        with tempfile.TemporaryDirectory() as folder:
            os.environ[SPHERE_LOG] = os.path.join(folder, "spheres.log")
            t0 = time.time()
            qs.spheres.build(ac, **grid, path=os.path.join(folder, "db.nc"), workers=workers, progress=False,
                             sphere_fn=logged_radiation_sphere, float64=False)
            wall = time.time() - t0
            rows = [line.split() for line in open(os.environ[SPHERE_LOG])]
        by_worker = {}
        for pid, start, end, cpu in rows:
            by_worker.setdefault(pid, []).append((float(start), float(end), float(cpu)))
        # Each worker's first sphere compiles; its steady rate is that of the rest, from the end
        # of its first sphere to the end of its last; the build's is the sum of the workers'.
        spheres = [sorted(done) for done in by_worker.values()]
        firsts = [done[0][1] for done in spheres]
        steady[workers] = 1.0 / sum((len(done) - 1) / (done[-1][1] - done[0][1]) for done in spheres if len(done) > 1)
        cpu = statistics.median(s[2] for done in spheres for s in done[1:])
        last = max(done[-1][1] for done in spheres)
        print(f"build: {n} spheres with {workers} worker(s) in {wall:.1f} s; first sphere done after "
              f"{max(firsts) - t0:.1f} s (start-up and compilation); then {steady[workers]:.2f} s a sphere "
              f"(CPU {cpu:.2f} s a sphere in a worker)", flush=True)
        overhead = max(firsts) - t0 + wall - (last - t0)  # start-up, and writing the file
        print(f"  15 x 25 database extrapolated: {(overhead + (375 - workers) * steady[workers]) / 60:.1f} min")
    peak_gb = max(resource.getrusage(who).ru_maxrss for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)) / 2**20
    print(f"scaling 1 -> 2 workers (steady rate): {steady[1] / steady[2]:.2f}x; "
          f"peak memory of a process {peak_gb:.2f} GB; load {os.getloadavg()}")


if __name__ == "__main__":
    if "--real" in sys.argv:
        real_build(int(sys.argv[sys.argv.index("--real") + 1]))
    else:
        main(*map(int, sys.argv[1:]))
