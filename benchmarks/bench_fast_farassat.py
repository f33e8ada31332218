"""Speed of the compiled Farassat kernel (`qsam_jax.source._fast_farassat`) on an AH-1 sphere's inputs.

Run ``python benchmarks/bench_fast_farassat.py`` from the repository root (about 3 minutes on
2 vCPU; ``--full`` adds the whole sphere through the XLA path, 1.5 minutes more). XLA's YNN
fusion is switched off here (``XLA_FLAGS=--xla_cpu_experimental_ynn_fusion_type=``, faster for
the XLA path, benchmarks/README.md). On the inputs `acoustic_pressure` gives
`_farassat.xla_pressure_at_observers` for the AH-1 at mu = 0.165, alpha_TPP = 3.63 deg and the
default `BVISourceModel` (2 blades x 64 stations, 2401 source samples, 6144 samples per window)
it times, in the same process:

- on 40 of the sphere's observers: the compiled kernel and the XLA path, float32 and float64,
  and the NumPy version of the same algorithm in benchmarks/bench_sphere.py
  (`numpy_band_levels`, float64; its FFT and bands are a few per cent of its time), with the
  largest difference of the kernel from the XLA path (relative to the peak pressure);
- on all 1800 observers: the compiled kernel in float32 (the sphere's dtype), the rate of cubic
  evaluations (observers x sources x window samples) and the airloads (`blade_airloads`) that
  the rest of a sphere costs;

and prints `uptime` (other jobs share this machine's two cores).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_experimental_ynn_fusion_type=")

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from _timing import median_time  # noqa: E402
from bench_sphere import ALPHA_DEG, MU, numpy_band_levels  # noqa: E402

import qsam_jax as qs  # noqa: E402
from qsam_jax.source import (  # noqa: E402
    BVISourceModel,
    blade_airloads,
    observer_windows,
    operating_state,
    rotor_dipoles,
    sphere_grid,
    sphere_observers,
)
from qsam_jax.source import _fast_farassat  # noqa: E402
from qsam_jax.source._farassat import xla_pressure_at_observers  # noqa: E402

jax.config.update("jax_enable_x64", True)


def sphere_inputs(dtype, model=BVISourceModel()):
    """`xla_pressure_at_observers`'s arguments for every sphere observer, as `acoustic_pressure` makes them."""
    ac = jax.tree.map(lambda x: jnp.asarray(x, dtype), qs.aircraft.load("AH-1"))
    state = operating_state(ac, jnp.asarray(MU, dtype), jnp.asarray(math.radians(ALPHA_DEG), dtype))
    loads = jax.jit(lambda s: blade_airloads(s, model))(state)
    dipoles = rotor_dipoles(state, loads, model)
    psi, theta = sphere_grid(model.resolution_deg, dtype)
    observers = sphere_observers(psi, theta, model.radius_r * state.radius_ft).reshape(-1, 3)
    start, duration = observer_windows(state, observers)
    c = state.sound_speed_ft_s
    n_tau = dipoles.source_time.size
    relative_start = start - jnp.linalg.norm(observers, axis=-1) / c
    sources = (dipoles.position, dipoles.velocity, dipoles.acceleration, dipoles.force, dipoles.force_rate)
    arguments = (
        observers, jnp.zeros_like(observers), relative_start, duration / model.samples_per_revolution,
        dipoles.source_time[0], (dipoles.source_time[-1] - dipoles.source_time[0]) / (n_tau - 1),
        jnp.zeros(n_tau, dtype), sources, c,
    )
    return state, dipoles, start, duration, arguments


def subset(arguments, rows):
    per_observer = tuple(x[rows] for x in arguments[:4])
    return (*per_observer, *arguments[4:])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--full", action="store_true", help="also the whole sphere through the XLA path")
    args = parser.parse_args()
    model = BVISourceModel()
    n_t = model.samples_per_revolution
    print(f"uptime before: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")
    print(f"compiled kernel available: {_fast_farassat.KERNEL.available()}; OpenMP threads: "
          f"{os.environ.get('OMP_NUM_THREADS', 'default (all cores)')}")
    kernel = jax.jit(lambda *a: _fast_farassat.pressure_at_observers(*a, n_t=n_t))
    xla = jax.jit(lambda *a: xla_pressure_at_observers(*a, n_t=n_t))

    results = {}
    for dtype in (jnp.float32, jnp.float64):
        state, dipoles, start, duration, arguments = sphere_inputs(dtype, model)
        n_obs = arguments[0].shape[0]
        rows = np.arange(0, n_obs, n_obs // 40)[:40]
        few = subset(arguments, rows)
        ours = jax.block_until_ready(kernel(*few))
        theirs = jax.block_until_ready(xla(*few))
        difference = float(jnp.max(jnp.abs(ours[0] - theirs[0])) / jnp.max(jnp.abs(theirs[0])))
        doppler = float(jnp.max(jnp.abs(ours[1] - theirs[1])))
        kernel_s = median_time(lambda: jax.block_until_ready(kernel(*few)), args.repeats)
        xla_s = median_time(lambda: jax.block_until_ready(xla(*few)), args.repeats)
        results[dtype] = (kernel_s, xla_s)
        print(f"{jnp.dtype(dtype).name}, 40 observers: kernel {kernel_s:.3f} s, XLA {xla_s:.2f} s "
              f"(XLA / kernel {xla_s / kernel_s:.1f}x); max |kernel - XLA| = {difference:.1e} of the peak "
              f"pressure, min 1 - M_r to {doppler:.1e}")

    # NumPy (float64) on the same 40 observers.
    state, dipoles, start, duration, arguments = sphere_inputs(jnp.float64, model)
    fields = ("source_time", "position", "velocity", "acceleration", "force", "force_rate")
    numpy_dipoles = {name: np.asarray(getattr(dipoles, name)) for name in fields}
    bands = qs.atmosphere.third_octave_bands(model.band_min_hz, model.band_max_hz)
    observers = np.asarray(arguments[0])[rows]
    numpy_s = median_time(
        lambda: numpy_band_levels(
            numpy_dipoles, observers, np.asarray(start)[rows], np.asarray(duration)[rows], n_t,
            float(state.sound_speed_ft_s), np.asarray(bands.lower_edge_hz), np.asarray(bands.upper_edge_hz),
        ),
        1,
    )
    print(f"NumPy float64, 40 observers: {numpy_s:.2f} s (NumPy / kernel float64 "
          f"{numpy_s / results[jnp.float64][0]:.1f}x, float32 {numpy_s / results[jnp.float32][0]:.1f}x)")

    # The whole sphere, float32.
    state, dipoles, start, duration, arguments = sphere_inputs(jnp.float32, model)
    n_obs, n_src = arguments[0].shape[0], dipoles.position.shape[0]
    jax.block_until_ready(kernel(*arguments))
    sphere_s = median_time(lambda: jax.block_until_ready(kernel(*arguments)), args.repeats)
    airloads = jax.jit(lambda s: blade_airloads(s, model))
    jax.block_until_ready(airloads(state).lift_lb)
    airloads_s = median_time(lambda: jax.block_until_ready(airloads(state).lift_lb), args.repeats)
    cubics = n_obs * n_src * n_t
    print(f"float32, all {n_obs} observers: kernel {sphere_s:.2f} s = {sphere_s / cubics * 1e9 * os.cpu_count():.2f} "
          f"core-ns per cubic evaluation ({cubics:.2e}); airloads {airloads_s:.2f} s")
    if args.full:
        jax.block_until_ready(xla(*arguments))
        full_xla_s = median_time(lambda: jax.block_until_ready(xla(*arguments)), 1)
        print(f"float32, all {n_obs} observers: XLA {full_xla_s:.1f} s (XLA / kernel {full_xla_s / sphere_s:.1f}x)")
    print(f"uptime after: {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")


if __name__ == "__main__":
    main()
