"""Speed of the two source kernels against plain NumPy, with and without XLA's YNN fusion.

Run ``python benchmarks/bench_source_kernels.py`` from the repository root (about a minute on
2 vCPU). It times, after compilation and as medians of several runs:

- `qsam_jax.source.segment_induced_velocity` (Biot–Savart with a Scully core, eq 2.15): 4096
  points x 1024 segments, forward and gradient;
- `qsam_jax.source.loading_noise` (Farassat 1A, eq 2.19-2.20): 16 sources x 1201 samples (two
  revolutions at 0.6 deg) heard at 256 observers on 512 observer times, forward and gradient;

each beside a vectorised NumPy implementation of the same computation timed in the same process
(ratios are NumPy time / JAX time), and a 2048^2 float32 matmul as the machine's reference rate.
XLA reads `XLA_FLAGS` when JAX starts, so each setting runs in its own process: the default, and
``XLA_FLAGS=--xla_cpu_experimental_ynn_fusion_type=`` (YNN fusion off; see
benchmarks/README.md). The largest relative difference from a float64 NumPy reference is
printed too, because on jax 0.10.2 the YNN fusion was seen to return wrong float32 sums.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
YNN_OFF = "--xla_cpu_experimental_ynn_fusion_type="
SOUND_SPEED = 1125.0
PA_PER_PSF = 4.4482216152605 / 0.3048**2
BIOT_SAVART_FLOP_PER_PAIR = 60  # counting rsqrt and divide as one flop each


def median_seconds(fn, args, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


# --- NumPy references ---------------------------------------------------------------------------


def numpy_biot_savart(points, start, end, circulation, core_radius, chunk=128):
    """The closed-form segment velocity of `qsam_jax.source._biot_savart`, 128 points at a time."""
    r0 = end - start
    core_term = core_radius**2 * np.einsum("sk,sk->s", r0, r0)
    velocity = np.empty_like(points)
    for i in range(0, len(points), chunk):
        r1 = points[i : i + chunk, None, :] - start
        r2 = points[i : i + chunk, None, :] - end
        normal = np.cross(r1, r2)
        denominator = np.einsum("psk,psk->ps", normal, normal) + core_term
        along = np.einsum("psk,sk->ps", r1, r0) / np.linalg.norm(r1, axis=-1) - np.einsum(
            "psk,sk->ps", r2, r0
        ) / np.linalg.norm(r2, axis=-1)
        strength = circulation * along / (4.0 * np.pi * denominator)
        velocity[i : i + chunk] = np.einsum("ps,psk->pk", strength, normal)
    return velocity


def numpy_loading_noise(
    observer_time, observers, source_time, position, velocity, acceleration, force, force_rate
):
    """Eq 2.19-2.20 and the same three-point-slope Hermite resampling, one source at a time."""
    n_obs, n_t, n_tau = observers.shape[0], observer_time.size, source_time.size
    step = observer_time[1] - observer_time[0]
    rows = (n_t + 1) * np.arange(n_obs)[:, None]
    total = np.zeros((n_obs, n_t), observers.dtype)
    for y, v, a, f, f_rate in zip(position, velocity, acceleration, force, force_rate):
        separation = observers[:, None, :] - y
        distance = np.linalg.norm(separation, axis=-1)
        radiation = separation / distance[..., None]
        mach, mach_rate = v / SOUND_SPEED, a / SOUND_SPEED
        amplification = 1.0 / (1.0 - np.einsum("otk,tk->ot", radiation, mach))
        force_r = np.einsum("otk,tk->ot", radiation, f)
        far = (
            np.einsum("otk,tk->ot", radiation, f_rate)
            + force_r * np.einsum("otk,tk->ot", radiation, mach_rate) * amplification
        ) / SOUND_SPEED
        near = (
            force_r * (1.0 - np.einsum("tk,tk->t", mach, mach)) * amplification
            - np.einsum("tk,tk->t", f, mach)
        ) / distance
        pressure = (far + near) * amplification**2 / (4.0 * np.pi * distance)
        knot = source_time + distance / SOUND_SPEED

        h = np.diff(knot, axis=1)
        d = np.diff(pressure, axis=1) / h
        slope = np.empty_like(pressure)
        slope[:, 1:-1] = (h[:, 1:] * d[:, :-1] + h[:, :-1] * d[:, 1:]) / (h[:, :-1] + h[:, 1:])
        slope[:, 0] = ((2.0 * h[:, 0] + h[:, 1]) * d[:, 0] - h[:, 0] * d[:, 1]) / (h[:, 0] + h[:, 1])
        slope[:, -1] = ((2.0 * h[:, -1] + h[:, -2]) * d[:, -1] - h[:, -1] * d[:, -2]) / (h[:, -1] + h[:, -2])

        preceding = np.clip(np.ceil((knot - observer_time[0]) / step), 0, n_t).astype(np.int64) + rows
        counts = np.bincount(preceding.ravel(), minlength=n_obs * (n_t + 1)).reshape(n_obs, n_t + 1)
        i = np.clip(np.cumsum(counts[:, :-1], axis=1) - 1, 0, n_tau - 2)
        t0, t1 = np.take_along_axis(knot, i, 1), np.take_along_axis(knot, i + 1, 1)
        h = t1 - t0
        s = (observer_time - t0) / h
        value = (1.0 - s) ** 2 * (
            (1.0 + 2.0 * s) * np.take_along_axis(pressure, i, 1) + s * h * np.take_along_axis(slope, i, 1)
        ) + s**2 * (
            (3.0 - 2.0 * s) * np.take_along_axis(pressure, i + 1, 1)
            - (1.0 - s) * h * np.take_along_axis(slope, i + 1, 1)
        )
        received = (observer_time >= knot[:, :1]) & (observer_time <= knot[:, -1:])
        total += np.where(received, value, 0.0)
    return PA_PER_PSF * total


# --- problems -----------------------------------------------------------------------------------


def wake_problem(n_points=4096, n_segments=1024):
    """Two interleaved helical tip vortices (a 2-bladed rotor's wake) and points around the disc."""
    rng = np.random.default_rng(0)
    psi = np.linspace(0.0, 8.0 * np.pi, n_segments // 2 + 1)
    helices = [
        np.stack([20.0 * np.cos(psi + k * np.pi), 20.0 * np.sin(psi + k * np.pi), -0.8 * psi], -1)
        for k in (0, 1)
    ]
    start = np.concatenate([h[:-1] for h in helices])
    end = np.concatenate([h[1:] for h in helices])
    points = rng.uniform(-25.0, 25.0, size=(n_points, 3)) * np.array([1.0, 1.0, 0.4])
    return points, start, end, np.full(n_segments, 1500.0), np.full(n_segments, 0.5)


def rotor_problem(n_sources=16, samples_per_revolution=600, n_obs=256, n_t=512):
    """A 2-bladed rotor (R = 20 ft, tip Mach 0.6), 8 stations a blade, observers on a 3R sphere."""
    radius, omega = 20.0, 0.6 * SOUND_SPEED / 20.0
    period = 2.0 * np.pi / omega
    tau = np.arange(2 * samples_per_revolution + 1) * period / samples_per_revolution
    station = np.tile(np.linspace(0.6, 1.0, n_sources // 2), 2)[:, None, None] * radius
    phase = np.repeat([0.0, np.pi], n_sources // 2)[:, None]
    phi = omega * tau + phase
    e_r = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], -1)
    e_phi = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], -1)
    force = np.array([0.0, 0.0, -50.0]) + 5.0 * e_phi
    direction = np.random.default_rng(1).normal(size=(n_obs, 3))
    observers = 3.0 * radius * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    observer_time = 3.0 * radius / SOUND_SPEED + 0.3 * period + np.arange(n_t) * period / n_t
    return (
        observer_time,
        observers,
        tau,
        station * e_r,
        omega * station * e_phi,
        -(omega**2) * station * e_r,
        force,
        -5.0 * omega * e_r,
    )


# --- one process: one XLA flag setting ----------------------------------------------------------


def worker():
    """Time every case under this process's XLA flags and print the results as one JSON line."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from qsam_jax.source import loading_noise, segment_induced_velocity

    def jax_seconds(fn, args, repeats):
        jax.block_until_ready(fn(*args))  # compile
        return median_seconds(lambda *a: jax.block_until_ready(fn(*a)), args, repeats)

    def case(kernel, numpy_kernel, problem, reference, grad_argnums, dtype, work, unit):
        """One kernel in one dtype: JAX forward and gradient, NumPy forward, error vs float64 NumPy."""
        args = tuple(jnp.asarray(x, dtype) for x in problem)
        forward = jax.jit(kernel)
        gradient = jax.jit(jax.grad(lambda *x: jnp.sum(kernel(*x) ** 2), argnums=grad_argnums))
        jax_s = jax_seconds(forward, args, 7)
        error = np.max(np.abs(np.asarray(forward(*args), np.float64) - reference)) / np.max(np.abs(reference))
        return {
            "kernel": kernel.__name__,
            "dtype": dtype.__name__,
            "jax_ms": 1e3 * jax_s,
            "grad_ms": 1e3 * jax_seconds(gradient, args, 3),
            "numpy_ms": 1e3 * median_seconds(numpy_kernel, tuple(x.astype(dtype) for x in problem), 3),
            "rate": f"{work / jax_s / 1e6:.0f} M {unit}/s",
            "max_rel_error": float(error),
        }

    a = jnp.asarray(np.random.default_rng(2).normal(size=(2048, 2048)), jnp.float32)
    matmul_gflops = 2 * 2048**3 / jax_seconds(jax.jit(jnp.matmul), (a, a), 5) / 1e9
    wake, rotor = wake_problem(), rotor_problem()
    wake_reference, rotor_reference = numpy_biot_savart(*wake), numpy_loading_noise(*rotor)
    pairs = wake[0].shape[0] * wake[1].shape[0]
    samples = rotor[3].shape[0] * rotor[3].shape[1] * rotor[1].shape[0]
    cases = []
    for dtype in (np.float32, np.float64):
        biot_savart = case(
            segment_induced_velocity,
            numpy_biot_savart,
            wake,
            wake_reference,
            (0, 1, 2, 3),
            dtype,
            pairs,
            "pairs",
        )
        biot_savart["rate"] += (
            f", {BIOT_SAVART_FLOP_PER_PAIR * pairs / biot_savart['jax_ms'] / 1e6:.1f} GFLOP/s"
        )
        farassat = case(
            loading_noise,
            numpy_loading_noise,
            rotor,
            rotor_reference,
            (6, 7),
            dtype,
            samples,
            "samples x observers",
        )
        cases += [biot_savart, farassat]
    print(json.dumps({"matmul_gflops": matmul_gflops, "cases": cases}))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    if parser.parse_args().worker:
        worker()
        return
    settings = (("default XLA flags", None), ("YNN fusion off", YNN_OFF))
    print(f"{os.cpu_count()} CPUs; times are medians after compilation; ratio = NumPy / JAX forward")
    for label, flag in settings:
        env = dict(os.environ)
        # The worker imports qsam_jax from this checkout, installed or not.
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [REPO_ROOT, env.get("PYTHONPATH")]))
        if flag is not None:
            env["XLA_FLAGS"] = f"{env.get('XLA_FLAGS', '')} {flag}".strip()
        run = subprocess.run(
            [sys.executable, __file__, "--worker"], env=env, capture_output=True, text=True, check=True
        )
        results = json.loads(run.stdout.strip().splitlines()[-1])
        print(f"\n== {label}: 2048^2 float32 matmul {results['matmul_gflops']:.0f} GFLOP/s")
        print(
            f"{'kernel':26} {'dtype':8} {'JAX ms':>9} {'grad ms':>9} {'NumPy ms':>9} {'ratio':>7}  {'max rel err':>11}  rate"
        )
        for case in results["cases"]:
            print(
                f"{case['kernel']:26} {case['dtype']:8} {case['jax_ms']:9.1f} {case['grad_ms']:9.1f} "
                f"{case['numpy_ms']:9.1f} {case['numpy_ms'] / case['jax_ms']:7.1f}  {case['max_rel_error']:11.1e}  {case['rate']}"
            )


if __name__ == "__main__":
    main()
