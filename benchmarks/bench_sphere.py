"""Speed of one full-resolution AH-1 radiation sphere, with and without XLA's YNN fusion.

Run ``python benchmarks/bench_sphere.py`` from the repository root (about 10 minutes on 2
vCPU; ``--repeats 1 --ynn-off-only`` takes a quarter of that). For each XLA setting, in its own process (XLA reads
`XLA_FLAGS` when JAX starts): the default, and ``XLA_FLAGS=--xla_cpu_experimental_ynn_fusion_type=``
(YNN fusion off; see benchmarks/README.md), it times in float32:

- `qsam_jax.source.radiation_sphere` at the default `BVISourceModel` (25 R sphere on a 5 deg
  grid: 1800 observers; 0.3 deg azimuth steps over two revolutions; 2 blades x 64 stations;
  6144 samples per observer window; 24 bands, 50 Hz to 10 kHz), AH-1 at mu = 0.165,
  alpha_TPP = 3.63 deg: the first call (compilation included) and the median of later calls;
- the XLA compilation time in the first call (JAX's backend-compile events), and in the first
  call at another (mu, alpha_TPP), which must be ~0 (no recompilation per sphere);
- its two stages: the airloads (`blade_airloads`: Biot–Savart with its exact psi-derivative)
  and the acoustics (dipoles, per-observer loading noise, FFT and bands);
- the same airloads and the same acoustics algorithm (on a subset of observers: knots on each
  observer's sample grid relative to its distance, histogram + cumulative sum for the
  intervals, the cubic Hermite there) in vectorised NumPy, in the same process, for the ratio
  NumPy time / JAX time;

and a 2048^2 float32 matmul as the machine's reference rate for the GFLOP/s quoted (operation
counts per kernel are estimates, stated at the constants below).

The acoustics (ours and NumPy's) run on the source samples that can reach a window
(`qsam_jax.source._acoustics.audible_dipoles`, 1803 of the 2401). Options for quicker or
comparative runs: ``--subset N`` observers for the NumPy (and baseline) acoustics (24);
``--baseline REV`` also times, on that subset and in the same process, the acoustics as they
were at git revision REV (its `_farassat.py` kernel on all the source samples; e.g. 6931be8,
before the audible span and the packed table; REV must predate the move of
`windowed_loading_noise` to `_loading_noise.py`), checks the two agree (float32 here, and in
float64 on 8 observers at the end), and prints the speed-up; ``--no-sphere`` skips the
full sphere and the NumPy airloads (the subset comparisons only, a few minutes less).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
YNN_OFF = "--xla_cpu_experimental_ynn_fusion_type="
MU, ALPHA_DEG = 0.165, 3.63
NUMPY_OBSERVERS = 24  # observers of the sphere the NumPy acoustics is timed on
PA_PER_PSF = 4.4482216152605 / 0.3048**2
# Estimated floating-point operations (rsqrt and divide counted as one each):
BIOT_SAVART_FLOP = 180  # per point-segment pair, value and forward-mode derivative (3 x 60)
DIPOLE_FLOP = 50  # per source sample and observer: eq 2.19, 2.20
RESAMPLE_FLOP = 30  # per output sample and source: three-point slopes and the Hermite cubic


def median_seconds(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


# --- NumPy: the same airloads and acoustics ------------------------------------------------------


def numpy_wake_heights(formation, age, mu, normal, induced, e):
    """Beddoes' closed-form element heights (qsam_jax.source._wake.wake_height), in R."""
    x0, y0 = np.cos(formation), np.sin(formation)
    lateral = 1.0 - e * np.abs(y0) ** 3
    front = x0 < 0
    inside = front & (mu * age <= -2.0 * x0)
    behind = 2.0 * lateral * np.where(front, (x0 + mu * age) / mu, age)
    return normal * age - induced * np.where(inside, age * (lateral + e * (x0 + 0.5 * mu * age)), behind)


def numpy_normal_velocity(points, start, end, circulation, core):
    """Biot–Savart with a Scully core (eq 2.15), z-component, summed over segments, per azimuth."""
    r1 = points[:, :, None, :] - start[:, None]
    r2 = points[:, :, None, :] - end[:, None]
    r0 = (end - start)[:, None]
    cross = np.cross(r1, r2)
    denominator = np.einsum("...k,...k->...", cross, cross) + core**2 * np.einsum("...k,...k->...", r0, r0)
    along = np.einsum("...k,...k->...", r0, r1) / np.linalg.norm(r1, axis=-1) - np.einsum(
        "...k,...k->...", r0, r2
    ) / np.linalg.norm(r2, axis=-1)
    return np.sum(circulation[:, None] * along * cross[..., 2] / (4.0 * np.pi * denominator), axis=-1)


def numpy_airloads(p, model, delta=1e-5, chunk=60):
    """Lift (lb) and its rate (lb/s) per azimuth and station; the rate by a centred difference."""
    n_psi, n_b = model.azimuth_steps, p["n_blades"]
    step = math.radians(model.wake_step_deg)
    ages = step * np.arange(model.wake_segments + 1)
    mid = ages[:-1] + 0.5 * step
    width = (1.0 - model.inboard_radius_ratio) / model.span_stations
    r = model.inboard_radius_ratio + width * (np.arange(model.span_stations) + 0.5)
    core = model.initial_core_chords * p["chord"] * np.sqrt(1.0 + np.rad2deg(mid) / model.core_growth_deg)
    own = mid >= math.radians(model.near_wake_cut_deg)

    def lift(psi):  # (n,) azimuths -> (n, n_span)
        blade = psi[:, None] + 2.0 * np.pi / n_b * np.arange(n_b)  # (n, n_b)
        formation = blade[..., None] - ages
        z = numpy_wake_heights(formation, ages, p["mu"], p["normal"], p["induced"], p["e"])
        nodes = p["radius"] * np.stack([np.cos(formation) + p["mu"] * ages, np.sin(formation), z], axis=-1)
        gamma = (
            2.0 * np.pi * p["omega"] * p["radius"] ** 2 * p["c_t"] / n_b
            * (1.0 - 1.5 * p["mu"] * np.sin(blade[..., None] - mid)) / (1.0 - 1.5 * p["mu"] ** 2)
        )
        gamma[:, 0] *= own
        shape = (psi.size, -1, 3)
        points = p["radius"] * np.stack(
            [np.outer(np.cos(psi), r), np.outer(np.sin(psi), r), np.zeros((psi.size, r.size))], -1
        )
        w = numpy_normal_velocity(
            points,
            nodes[:, :, :-1].reshape(shape),
            nodes[:, :, 1:].reshape(shape),
            gamma.reshape(psi.size, -1),
            np.tile(core, n_b),
        )
        u_t = (r + p["mu"] * np.sin(psi)[:, None]) * p["tip_speed"]
        return 0.5 * p["density"] * u_t * p["chord"] * model.lift_curve_slope * w * width * p["radius"]

    psi = 2.0 * np.pi / n_psi * np.arange(n_psi)
    chunks = np.array_split(psi, max(1, n_psi // chunk))
    lift_lb = np.concatenate([lift(q) for q in chunks])
    rate = np.concatenate([(lift(q + delta) - lift(q - delta)) * p["omega"] / (2.0 * delta) for q in chunks])
    return lift_lb, rate


def numpy_band_levels(d, observers, start, duration, n_samples, sound_speed, lower, upper):
    """The same algorithm as `qsam_jax.source.acoustic_pressure` (eq 2.19-2.20; knots placed on the
    observer's sample grid relative to its distance from the sphere centre; a histogram of the
    knots' grid indices and its cumulative sum for each sample's interval; the three-point-slope
    cubic Hermite there), then FFT and bands; float64, one source at a time over all observers."""
    n_obs = observers.shape[0]
    n_tau = d["source_time"].size
    step = duration / n_samples
    reference = np.linalg.norm(observers, axis=-1)
    start_index = (d["source_time"][0] - (start - reference / sound_speed)) / step
    ratio = (d["source_time"][-1] - d["source_time"][0]) / (n_tau - 1) / step
    k = np.arange(n_tau)
    target = np.arange(n_samples)
    rows = (n_samples + 1) * np.arange(n_obs)[:, None]
    base = n_tau * np.arange(n_obs)[:, None]
    total = np.zeros((n_obs, n_samples))
    for y, v, a, f, f_rate in zip(d["position"], d["velocity"], d["acceleration"], d["force"], d["force_rate"]):
        separation = observers[:, None, :] - y
        distance = np.linalg.norm(separation, axis=-1)
        radiation = separation / distance[..., None]
        mach, mach_rate = v / sound_speed, a / sound_speed
        amplification = 1.0 / (1.0 - np.einsum("otk,tk->ot", radiation, mach))
        force_r = np.einsum("otk,tk->ot", radiation, f)
        mach_rate_r = np.einsum("otk,tk->ot", radiation, mach_rate)
        far = (np.einsum("otk,tk->ot", radiation, f_rate) + force_r * mach_rate_r * amplification) / sound_speed
        mach_squared, force_mach = np.einsum("tk,tk->t", mach, mach), np.einsum("tk,tk->t", f, mach)
        near = (force_r * (1.0 - mach_squared) * amplification - force_mach) / distance
        pressure = (far + near) * amplification**2 / (4.0 * np.pi * distance)
        delay = np.einsum("otk,otk->ot", -y[None], separation + observers[:, None, :]) / (distance + reference[:, None])
        position = start_index[:, None] + k * ratio[:, None] + delay / (sound_speed * step[:, None])
        index = np.ceil(position).astype(np.int64)
        offset = index - position
        h = np.diff(position, axis=1)
        s = np.diff(pressure, axis=1) / h
        slope = np.empty_like(pressure)
        slope[:, 1:-1] = (h[:, 1:] * s[:, :-1] + h[:, :-1] * s[:, 1:]) / (h[:, :-1] + h[:, 1:])
        slope[:, 0] = ((2.0 * h[:, 0] + h[:, 1]) * s[:, 0] - h[:, 0] * s[:, 1]) / (h[:, 0] + h[:, 1])
        slope[:, -1] = ((2.0 * h[:, -1] + h[:, -2]) * s[:, -1] - h[:, -1] * s[:, -2]) / (h[:, -1] + h[:, -2])
        m0, m1 = slope[:, :-1], slope[:, 1:]
        quadratic, cubic = (3.0 * s - 2.0 * m0 - m1) / h, (m0 + m1 - 2.0 * s) / h**2
        counts = np.bincount((np.clip(index, 0, n_samples) + rows).ravel(), minlength=n_obs * (n_samples + 1))
        counts = counts.reshape(n_obs, n_samples + 1)[:, :-1]
        knot = np.clip(np.cumsum(counts, axis=1) - 1, 0, n_tau - 2)
        flat, interval = base + knot, base - np.arange(n_obs)[:, None] + knot
        x = (target - index.ravel()[flat]) + offset.ravel()[flat]
        p, m, c2, c3 = (c.ravel()[interval] for c in (pressure[:, :-1], m0, quadratic, cubic))
        value = p + x * (m + x * (c2 + x * c3))
        received = (target >= index[:, :1]) & (target < index[:, -1:])
        total += np.where(received, value, 0.0)
    spectrum = np.fft.rfft(PA_PER_PSF * total, axis=-1)
    m = np.arange(spectrum.shape[-1])
    energy = np.where((m == 0) | (2 * m == n_samples), 1.0, 2.0) * np.abs(spectrum) ** 2 / n_samples**2
    frequency = m / duration[:, None]
    in_band = [(frequency >= lo) & (frequency < hi) for lo, hi in zip(lower, upper)]
    bands = np.stack([np.sum(energy * inside, axis=-1) for inside in in_band], -1)
    return 10.0 * np.log10(np.maximum(bands / 4e-10, 1e-10))


# --- one process: one XLA flag setting -----------------------------------------------------------


def load_baseline_kernel(revision: str):
    """`qsam_jax.source._farassat` as it was at git `revision`, imported under another name."""
    text = subprocess.run(
        ["git", "-C", REPO_ROOT, "show", f"{revision}:qsam_jax/source/_farassat.py"],
        capture_output=True, text=True, check=True,
    ).stdout
    path = os.path.join(tempfile.mkdtemp(), "_farassat_baseline.py")
    with open(path, "w") as f:
        f.write(text)
    spec = importlib.util.spec_from_file_location("qsam_jax.source._farassat_baseline", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    if not hasattr(module, "windowed_loading_noise"):
        raise SystemExit(f"--baseline {revision}: its _farassat.py has no windowed_loading_noise (a revision after "
                         "the move to _loading_noise.py); name an older one")
    return module


def worker(repeats: int, subset_size: int, baseline: str | None, sphere_too: bool) -> None:
    """Time the sphere, its stages and the NumPy kernels; print one JSON line."""
    import jax
    import jax.numpy as jnp

    import qsam_jax as qs
    from qsam_jax.source import (
        BVISourceModel,
        acoustic_pressure,
        band_mean_square,
        blade_airloads,
        observer_windows,
        operating_state,
        radiation_sphere,
        rotor_dipoles,
        sound_pressure_level_db,
        sphere_grid,
        sphere_observers,
    )
    from qsam_jax.source._acoustics import audible_dipoles

    compile_seconds = []  # XLA backend compilations, as JAX reports them
    jax.monitoring.register_event_duration_secs_listener(
        lambda event, duration, **_: compile_seconds.append(duration) if event.endswith("backend_compile_duration") else None
    )

    def timed(fn):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        first = time.perf_counter() - start
        return first, median_seconds(lambda: jax.block_until_ready(fn()), repeats)

    a = jnp.asarray(np.random.default_rng(0).normal(size=(2048, 2048)), jnp.float32)
    matmul = jax.jit(jnp.matmul)
    matmul_gflops = 2 * 2048**3 / timed(lambda: matmul(a, a))[1] / 1e9

    ac, model = qs.aircraft.load("AH-1"), BVISourceModel()
    alpha = math.radians(ALPHA_DEG)
    first_s = sphere_s = compile_s = other_state_compile_s = p_av_db = float("nan")
    if sphere_too:
        before = len(compile_seconds)
        first_s, sphere_s = timed(lambda: radiation_sphere(ac, MU, alpha, model=model).spl_db)
        compile_s = sum(compile_seconds[before:])
        p_av_db = float(radiation_sphere(ac, MU, alpha, model=model).average_power_db)
        # Another state: its first call must not compile again (compile time per sphere count).
        before = len(compile_seconds)
        jax.block_until_ready(radiation_sphere(ac, MU + 0.02, alpha - 0.01, model=model).spl_db)
        other_state_compile_s = sum(compile_seconds[before:])

    state = operating_state(ac, MU, alpha)
    psi, theta = sphere_grid(model.resolution_deg, jnp.float32)
    observers = sphere_observers(psi, theta, model.radius_r * state.radius_ft).reshape(-1, 3)
    bands = qs.atmosphere.third_octave_bands(model.band_min_hz, model.band_max_hz)
    lower, upper = bands.lower_edge_hz.astype(jnp.float32), bands.upper_edge_hz.astype(jnp.float32)
    airloads_fn = jax.jit(lambda s: blade_airloads(s, model))

    def make_acoustics(kernel=None):
        """The sphere's acoustics (`_sphere._band_levels` after the airloads); with `kernel`, a
        baseline `_farassat` module run as `acoustic_pressure` ran it, on all the source samples."""

        @jax.jit
        def acoustics(s, loads, x):
            start, duration = observer_windows(s, x)
            dipoles = rotor_dipoles(s, loads, model)
            n = model.samples_per_revolution
            if kernel is None:
                dipoles = audible_dipoles(s, dipoles, model)
                pressure = acoustic_pressure(dipoles, x, start, duration, n, s.sound_speed_ft_s)
            else:
                c, n_tau = s.sound_speed_ft_s, dipoles.source_time.size
                pressure = kernel.windowed_loading_noise(
                    start - jnp.linalg.norm(x, axis=-1) / c, duration / n, n, x, jnp.zeros_like(x),
                    dipoles.source_time[0], (dipoles.source_time[-1] - dipoles.source_time[0]) / (n_tau - 1),
                    dipoles.position, dipoles.velocity, dipoles.acceleration, dipoles.force, dipoles.force_rate, c,
                )
            return sound_pressure_level_db(band_mean_square(pressure, duration, lower, upper))

        return acoustics

    acoustics = make_acoustics()
    airloads_s = timed(lambda: airloads_fn(state).lift_lb)[1]
    loads = airloads_fn(state)
    subset = observers[:: observers.shape[0] // subset_size][:subset_size]
    acoustics_subset_s = timed(lambda: acoustics(state, loads, subset))[1]
    baseline_numbers = {}
    if baseline:
        kernel = load_baseline_kernel(baseline)
        old_acoustics = make_acoustics(kernel)
        jax.block_until_ready(old_acoustics(state, loads, subset))
        new_times, old_times = [], []
        for _ in range(max(3, repeats)):  # alternated, so both see the same load
            new_times.append(median_seconds(lambda: jax.block_until_ready(acoustics(state, loads, subset)), 1))
            old_times.append(median_seconds(lambda: jax.block_until_ready(old_acoustics(state, loads, subset)), 1))
        new_levels, old_levels = np.asarray(acoustics(state, loads, subset)), np.asarray(old_acoustics(state, loads, subset))
        baseline_numbers = {
            "baseline": baseline,
            "jax_acoustics_subset_s": statistics.median(new_times),
            "baseline_acoustics_subset_s": statistics.median(old_times),
            "baseline_vs_jax_max_db": float(np.max(np.abs(new_levels - old_levels))),
        }

    numbers = {
        "n_blades": state.n_blades,
        "mu": MU,
        "omega": float(state.rotor_speed_rad_s),
        "radius": float(state.radius_ft),
        "chord": float(state.chord_ft),
        "c_t": float(state.thrust_coefficient),
        "density": float(state.density_slug_ft3),
        "tip_speed": float(state.tip_speed_ft_s),
        "normal": float(state.airspeed_ft_s * jnp.sin(state.alpha_tpp) / state.tip_speed_ft_s),
        "induced": float(state.induced_velocity_ft_s / state.tip_speed_ft_s),
        "e": model.beddoes_e_factor * abs(float(state.wake_skew_angle)),
    }
    numpy_airloads_s = median_seconds(lambda: numpy_airloads(numbers, model), 1) if sphere_too else float("nan")
    kinematics = audible_dipoles(state, rotor_dipoles(state, loads, model), model)
    fields = ("source_time", "position", "velocity", "acceleration", "force", "force_rate")
    dipoles = {name: np.asarray(getattr(kinematics, name), np.float64) for name in fields}
    start, duration = (np.asarray(x, np.float64) for x in observer_windows(state, subset))
    numpy_args = (
        dipoles,
        np.asarray(subset, np.float64),
        start,
        duration,
        model.samples_per_revolution,
        float(state.sound_speed_ft_s),
        np.asarray(lower),
        np.asarray(upper),
    )
    numpy_acoustics_s = median_seconds(lambda: numpy_band_levels(*numpy_args), 1)
    numpy_levels, jax_levels = numpy_band_levels(*numpy_args), np.asarray(acoustics(state, loads, subset))
    # float32 JAX against float64 NumPy, where the level is within 30 dB of the top (the issue's
    # criterion; with times relative to each observer float32 keeps the weak kHz bands too).
    strong = np.maximum(numpy_levels, jax_levels) > numpy_levels.max() - 30.0
    agreement = float(np.max(np.abs(numpy_levels - jax_levels)[strong]))

    n_obs, (n_src, n_tau, _) = observers.shape[0], dipoles["position"].shape
    pairs = model.azimuth_steps * model.span_stations * state.n_blades * model.wake_segments
    acoustic_flop = n_obs * n_src * (n_tau * DIPOLE_FLOP + model.samples_per_revolution * RESAMPLE_FLOP)
    print(
        json.dumps(
            {
                "xla_flags": os.environ.get("XLA_FLAGS", ""),
                "matmul_gflops": matmul_gflops,
                "sphere_first_call_s": first_s,
                "sphere_s": sphere_s,
                "compile_s": compile_s,
                "other_state_compile_s": other_state_compile_s,
                "p_av_db": p_av_db,
                "airloads_s": airloads_s,
                "airloads_gflops": pairs * BIOT_SAVART_FLOP / airloads_s / 1e9,
                "acoustics_s": sphere_s - airloads_s,
                "acoustics_gflops": acoustic_flop / (sphere_s - airloads_s) / 1e9,
                "numpy_airloads_s": numpy_airloads_s,
                "jax_acoustics_subset_s": acoustics_subset_s,
                "numpy_acoustics_subset_s": numpy_acoustics_s,
                "numpy_vs_jax_max_db": agreement,
                "subset": subset_size,
                **baseline_numbers,
                **(float64_agreement(baseline, model, loads_fn=blade_airloads) if baseline else {}),
            }
        )
    )


def float64_agreement(baseline, model, loads_fn, n_obs=8):
    """Largest band-level difference, dB, of the acoustics now and at `baseline`, in float64 on `n_obs` observers."""
    import jax
    import jax.numpy as jnp

    import qsam_jax as qs
    from qsam_jax.source import (
        acoustic_pressure, band_mean_square, observer_windows, operating_state, rotor_dipoles,
        sound_pressure_level_db, sphere_grid, sphere_observers,
    )
    from qsam_jax.source._acoustics import audible_dipoles

    jax.config.update("jax_enable_x64", True)
    kernel = sys.modules["qsam_jax.source._farassat_baseline"]
    state = operating_state(qs.aircraft.load("AH-1"), jnp.float64(MU), jnp.float64(math.radians(ALPHA_DEG)))
    psi, theta = sphere_grid(model.resolution_deg, jnp.float64)
    x = sphere_observers(psi, theta, model.radius_r * state.radius_ft).reshape(-1, 3)
    x = x[:: x.shape[0] // n_obs][:n_obs]
    bands = qs.atmosphere.third_octave_bands(model.band_min_hz, model.band_max_hz)
    start, duration = observer_windows(state, x)
    whole = rotor_dipoles(state, jax.jit(lambda s: loads_fn(s, model))(state), model)
    n, c = model.samples_per_revolution, state.sound_speed_ft_s

    def levels(pressure):
        return np.asarray(sound_pressure_level_db(band_mean_square(pressure, duration, bands.lower_edge_hz, bands.upper_edge_hz)))

    new = levels(acoustic_pressure(audible_dipoles(state, whole, model), x, start, duration, n, c))
    n_tau = whole.source_time.size
    old = levels(kernel.windowed_loading_noise(
        start - jnp.linalg.norm(x, axis=-1) / c, duration / n, n, x, jnp.zeros_like(x), whole.source_time[0],
        (whole.source_time[-1] - whole.source_time[0]) / (n_tau - 1), whole.position, whole.velocity,
        whole.acceleration, whole.force, whole.force_rate, c,
    ))
    return {"baseline_vs_jax_float64_max_db": float(np.max(np.abs(new - old))), "float64_observers": n_obs}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="timed calls after the first (median reported)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--ynn-off-only", action="store_true", help="time only with YNN fusion off (halves the run)")
    parser.add_argument("--subset", type=int, default=NUMPY_OBSERVERS, help="observers for the NumPy and baseline acoustics")
    parser.add_argument("--baseline", help="a git revision whose acoustics kernel is timed beside ours, e.g. 6931be8")
    parser.add_argument("--no-sphere", action="store_true", help="skip the full sphere and the NumPy airloads")
    args = parser.parse_args()
    if args.worker:
        worker(args.repeats, args.subset, args.baseline, not args.no_sphere)
        return
    results = []
    for flags in (YNN_OFF,) if args.ynn_off_only else ("", YNN_OFF):
        env = {**os.environ, "XLA_FLAGS": flags, "PYTHONPATH": REPO_ROOT}
        command = [sys.executable, os.path.abspath(__file__), "--worker", "--repeats", str(args.repeats),
                   "--subset", str(args.subset)]
        command += (["--baseline", args.baseline] if args.baseline else []) + (["--no-sphere"] if args.no_sphere else [])
        done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
        results.append(json.loads(done.stdout.strip().splitlines()[-1]))
    print(f"AH-1 sphere at mu = {MU}, alpha_TPP = {ALPHA_DEG} deg, default BVISourceModel, float32; 2048^2 matmul "
          f"{results[0]['matmul_gflops']:.0f} GFLOP/s")
    print(f"{'XLA_FLAGS':<44}{'first call':>11}{'sphere':>9}{'airloads':>10}{'acoustics':>11}{'GFLOP/s a|ac':>14}"
          f"{'NumPy/JAX airloads':>20}{'NumPy/JAX acoustics':>21}")
    for r in results:
        print(
            f"{r['xla_flags'] or '(default)':<44}{r['sphere_first_call_s']:>10.1f}s{r['sphere_s']:>8.1f}s"
            f"{r['airloads_s']:>9.2f}s{r['acoustics_s']:>10.1f}s"
            f"{r['airloads_gflops']:>7.1f}|{r['acoustics_gflops']:<6.2f}"
            f"{r['numpy_airloads_s'] / r['airloads_s']:>19.1f}x"
            f"{r['numpy_acoustics_subset_s'] / r['jax_acoustics_subset_s']:>20.1f}x"
        )
    for r in results:
        print(f"{r['xla_flags'] or '(default)'}: XLA compilation {r['compile_s']:.1f} s in the first call, "
              f"{r['other_state_compile_s']:.2f} s in the first call at another (mu, alpha_TPP); "
              f"acoustics on {r['subset']} observers: JAX {r['jax_acoustics_subset_s']:.2f} s, NumPy "
              f"{r['numpy_acoustics_subset_s']:.2f} s; airloads NumPy {r['numpy_airloads_s']:.1f} s")
        if "baseline" in r:
            print(f"  acoustics at revision {r['baseline']} on the same {r['subset']} observers, alternated in the same "
                  f"process: {r['baseline_acoustics_subset_s']:.2f} s, now {r['jax_acoustics_subset_s']:.2f} s "
                  f"({r['baseline_acoustics_subset_s'] / r['jax_acoustics_subset_s']:.2f}x); band levels differ by at "
                  f"most {r['baseline_vs_jax_max_db']:.2g} dB in float32, "
                  f"{r['baseline_vs_jax_float64_max_db']:.2g} dB in float64 ({r['float64_observers']} observers)")
    r = results[0]
    print(f"P_av = {r['p_av_db']:.2f} dB; NumPy (float64) and JAX (float32) band levels within 30 dB of the "
          f"maximum, on {r['subset']} observers, agree to {r['numpy_vs_jax_max_db']:.3f} dB")


if __name__ == "__main__":
    main()
