"""The compiled Farassat kernel computes what the XLA path `_farassat.xla_pressure_at_observers` does.

Independent implementation checked against: the XLA path (eq 2.19-2.20, the relative knot grid,
the three-point-slope cubic Hermite), on random moving dipoles and on a coarse AH-1 sphere's
inputs. float64 agrees to rounding; float32 meets the sphere's float32 standard
(tests/source/test_sphere.py: band levels within 0.1 dB of float64 within 30 dB of the
maximum, 0.05 dB within 60 dB).
"""

import math
import os
import pathlib
import stat
import subprocess
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.source import (
    BVISourceModel,
    band_mean_square,
    blade_airloads,
    observer_windows,
    operating_state,
    rotor_dipoles,
    sound_pressure_level_db,
    sphere_grid,
    sphere_observers,
)
from qsam_jax import _native
from qsam_jax.source import _fast_farassat
from qsam_jax.source._farassat import xla_pressure_at_observers

# The fallback tests run everywhere; those of the kernel itself need a C++ compiler.
native = pytest.mark.skipif(
    not _fast_farassat.KERNEL.available(), reason="no C++ compiler here: the compiled kernel is not built"
)

C = 1125.0  # ft/s


@pytest.mark.skipif(_native._compiler() is None or os.environ.get("QSAM_JAX_NO_NATIVE", "") not in ("", "0"),
                    reason="no C++ compiler on the PATH (or QSAM_JAX_NO_NATIVE set): nothing to build")
def test_the_kernel_builds_wherever_a_compiler_exists():
    # Otherwise the kernel's tests below would be skipped silently (CI has g++ with OpenMP).
    assert _fast_farassat.KERNEL.available(), _fast_farassat.KERNEL.state.get("reason")


def random_dipoles(seed, n_obs=6, n_src=4, n_tau=240, n_t=256, dtype=jnp.float64, uniform=False):
    """Dipoles on circles (radius 10-15 ft, tip Mach 0.6) with random loads, observers at 60-200 ft.

    Windows of 0.05 s relative to each observer's distance: some start before the sources'
    first sound arrives and some end after the last, so the received span's ends are inside them.
    """
    rng = np.random.default_rng(seed)
    tau = np.linspace(0.0, 0.1, n_tau)
    if not uniform:
        tau = tau + rng.uniform(-0.3, 0.3, n_tau) * (tau[1] - tau[0])
    radius = rng.uniform(10.0, 15.0, n_src)[:, None]
    omega = 0.6 * C / radius
    phi = omega * tau + rng.uniform(0.0, 2 * np.pi, (n_src, 1))
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], -1)
    turn = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], -1)
    position = radius[..., None] * ring + np.array([0.0, 0.0, 2.0])
    velocity = (omega * radius)[..., None] * turn
    acceleration = -(omega**2 * radius)[..., None] * ring
    wobble = 1.0 + 0.3 * np.sin(3.0 * phi)[..., None]
    force = rng.normal(size=(n_src, 1, 3)) * wobble
    force_rate = rng.normal(size=(n_src, n_tau, 3))
    direction = rng.normal(size=(n_obs, 3))
    observers = rng.uniform(60.0, 200.0, (n_obs, 1)) * direction / np.linalg.norm(direction, axis=-1, keepdims=True)
    reference = rng.normal(size=(n_obs, 3))
    step = rng.uniform(0.8, 1.2, n_obs) * 0.05 / n_t
    start = rng.uniform(0.01, 0.04, n_obs)  # received span ~ [0.0, 0.1] relative
    start[0], start[-1] = -0.03, 0.08  # before the first sound arrives, after the last
    source_step = (tau[-1] - tau[0]) / (n_tau - 1)
    residual = tau - (tau[0] + source_step * np.arange(n_tau))
    arrays = [jnp.asarray(a, dtype) for a in (observers, reference, start, step, tau[0], source_step, residual)]
    sources = tuple(jnp.asarray(a, dtype) for a in (position, velocity, acceleration, force, force_rate))
    return (*arrays, sources, jnp.asarray(C, dtype)), n_t


SPHERE_MODEL = BVISourceModel(
    resolution_deg=60.0, azimuth_step_deg=1.0, span_stations=16, wake_step_deg=5.0, samples_per_revolution=2048
)


@jax.jit
def sphere_inputs(mu, alpha_tpp):
    """`xla_pressure_at_observers`'s arguments for a coarse AH-1 sphere, as `acoustic_pressure` makes
    them, and the observers' window durations."""
    model = SPHERE_MODEL
    state = operating_state(qs.aircraft.load("AH-1"), mu, alpha_tpp)
    dipoles = rotor_dipoles(state, blade_airloads(state, model), model)
    psi, theta = sphere_grid(model.resolution_deg, mu.dtype)
    observers = sphere_observers(psi, theta, model.radius_r * state.radius_ft).reshape(-1, 3)
    start, duration = observer_windows(state, observers)
    n_tau = dipoles.source_time.size
    c = state.sound_speed_ft_s
    sources = (dipoles.position, dipoles.velocity, dipoles.acceleration, dipoles.force, dipoles.force_rate)
    arguments = (
        observers, jnp.zeros_like(observers), start - jnp.linalg.norm(observers, axis=-1) / c,
        duration / model.samples_per_revolution, dipoles.source_time[0],
        (dipoles.source_time[-1] - dipoles.source_time[0]) / (n_tau - 1), jnp.zeros(n_tau, mu.dtype), sources, c,
    )
    return arguments, duration


@pytest.fixture(scope="module")
def sphere():
    """The coarse sphere's inputs (float64; and rounded to float32) and the XLA path's float64 result."""
    double = sphere_inputs(jnp.asarray(0.165), jnp.asarray(math.radians(3.0)))
    single = jax.tree.map(lambda x: x.astype(jnp.float32), double)
    return double, single, xla_pressure_at_observers(*double[0], n_t=SPHERE_MODEL.samples_per_revolution)


def assert_same_pressure(ours, theirs, rtol):
    (p, d), (q, e) = ours, theirs
    assert p.dtype == q.dtype and p.shape == q.shape and d.shape == e.shape
    scale = np.max(np.abs(np.asarray(q, np.float64)))
    assert scale > 0.0
    np.testing.assert_allclose(np.asarray(p, np.float64), np.asarray(q, np.float64), rtol=0, atol=rtol * scale)
    np.testing.assert_allclose(np.asarray(d), np.asarray(e), rtol=rtol)


@native
@pytest.mark.parametrize("seed, n_obs", [(0, 6), (1, 6), (2, 21)])  # 21: several blocks and a remainder
def test_random_moving_dipoles_match_the_xla_path_in_float64(seed, n_obs):
    args, n_t = random_dipoles(seed, n_obs=n_obs)
    ours = _fast_farassat.pressure_at_observers(*args, n_t=n_t)
    theirs = xla_pressure_at_observers(*args, n_t=n_t)
    assert_same_pressure(ours, theirs, rtol=1e-12)
    # The windows reach past the received span: some samples get no sound (zero), as in XLA.
    silent = np.asarray(theirs[0]) == 0.0
    assert silent.any() and not silent.all()
    np.testing.assert_array_equal(np.asarray(ours[0]) == 0.0, silent)


@native
def test_float32_random_dipoles_stay_as_close_to_float64_as_the_xla_path():
    args64, n_t = random_dipoles(3, uniform=True)
    args32, _ = random_dipoles(3, uniform=True, dtype=jnp.float32)
    exact = np.asarray(xla_pressure_at_observers(*args64, n_t=n_t)[0])
    ours = np.asarray(_fast_farassat.pressure_at_observers(*args32, n_t=n_t)[0], np.float64)
    theirs = np.asarray(xla_pressure_at_observers(*args32, n_t=n_t)[0], np.float64)
    scale = np.max(np.abs(exact))
    # Rounding of the same float32 operations: the kernel's error is the XLA path's, to a few ulp.
    assert np.max(np.abs(ours - exact)) < 2.0 * np.max(np.abs(theirs - exact)) + 1e-6 * scale


@native
def test_a_coarse_ah1_sphere_matches_the_xla_path_in_float64(sphere):
    (args, _), _, expected = sphere
    ours = _fast_farassat.pressure_at_observers(*args, n_t=SPHERE_MODEL.samples_per_revolution)
    assert_same_pressure(ours, expected, rtol=1e-12)


@native
def test_float32_sphere_band_levels_meet_the_float32_standard(sphere):
    (_, duration), (args32, duration32), expected = sphere
    n_t = SPHERE_MODEL.samples_per_revolution
    bands = qs.atmosphere.third_octave_bands(50.0, 2500.0)

    @jax.jit
    def levels(pressure, window):
        lower, upper = (jnp.asarray(x, pressure.dtype) for x in (bands.lower_edge_hz, bands.upper_edge_hz))
        return sound_pressure_level_db(band_mean_square(pressure, window, lower, upper))

    pressure, min_doppler = _fast_farassat.pressure_at_observers(*args32, n_t=n_t)
    double, single = (np.asarray(levels(*x), np.float64) for x in ((expected[0], duration), (pressure, duration32)))
    top = max(double.max(), single.max())
    difference = np.abs(single - double)
    assert np.max(difference[np.maximum(single, double) > top - 30.0]) < 0.1
    assert np.max(difference[np.maximum(single, double) > top - 60.0]) < 0.05
    np.testing.assert_allclose(min_doppler, expected[1], rtol=1e-6)


@native
def test_jit_and_vmap_give_the_same_pressure():
    args, n_t = random_dipoles(4)
    direct = _fast_farassat.pressure_at_observers(*args, n_t=n_t)
    jitted = jax.jit(lambda *a: _fast_farassat.pressure_at_observers(*a, n_t=n_t))(*args)
    np.testing.assert_array_equal(jitted[0], direct[0])
    other, _ = random_dipoles(5)
    # vmap over two source sets (same observers): each as computed alone.
    stacked = jax.tree.map(lambda x, y: jnp.stack([x, y]), args[7], other[7])
    batched = jax.vmap(lambda s: _fast_farassat.pressure_at_observers(*args[:7], s, args[8], n_t=n_t))(stacked)
    alone = _fast_farassat.pressure_at_observers(*args[:7], other[7], args[8], n_t=n_t)
    np.testing.assert_array_equal(batched[0][0], direct[0])
    np.testing.assert_array_equal(batched[0][1], alone[0])
    np.testing.assert_array_equal(batched[1][1], alone[1])


@native
def test_gradients_are_the_xla_paths():
    args, n_t = random_dipoles(6, n_obs=3, n_src=2, n_tau=120, n_t=128)
    weight = jnp.asarray(np.random.default_rng(7).normal(size=(3, n_t)))

    def loss(fn):
        def value(observers, force, sound_speed):
            sources = (*args[7][:3], force, args[7][4])
            pressure, min_doppler = fn(observers, *args[1:7], sources, sound_speed, n_t=n_t)
            return jnp.sum(weight * pressure) + jnp.sum(min_doppler)

        return jax.jit(jax.grad(value, argnums=(0, 1, 2)))(args[0], args[7][3], args[8])

    ours, theirs = loss(_fast_farassat.pressure_at_observers), loss(xla_pressure_at_observers)
    for g, h in zip(ours, theirs):
        np.testing.assert_allclose(g, h, rtol=1e-12, atol=1e-14 * float(jnp.max(jnp.abs(h))))
    assert float(jnp.max(jnp.abs(theirs[1]))) > 0.0



@native
def test_forward_mode_is_the_xla_paths():
    """jax.jvp in the forces and the observers through the kernel: the XLA path's tangent."""
    args, n_t = random_dipoles(6, n_obs=3, n_src=2, n_tau=120, n_t=128)
    rng = np.random.default_rng(8)
    directions = (jnp.asarray(rng.normal(size=args[0].shape)), jnp.asarray(rng.normal(size=args[7][3].shape)))

    def tangent(fn):
        def pressure(observers, force):
            return fn(observers, *args[1:7], (*args[7][:3], force, args[7][4]), args[8], n_t=n_t)

        return jax.jit(lambda o, f: jax.jvp(pressure, (o, f), directions))(args[0], args[7][3])

    (ours, ours_dot), (theirs, theirs_dot) = tangent(_fast_farassat.pressure_at_observers), tangent(xla_pressure_at_observers)
    for a, b in zip(ours_dot, theirs_dot):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14 * float(jnp.max(jnp.abs(b))))
    assert float(jnp.max(jnp.abs(theirs_dot[0]))) > 0.0
    np.testing.assert_allclose(ours[0], theirs[0], rtol=1e-12, atol=1e-12 * float(jnp.max(jnp.abs(theirs[0]))))

def test_the_environment_variable_selects_the_xla_path(monkeypatch):
    monkeypatch.setenv("QSAM_JAX_NO_NATIVE", "1")
    assert not _fast_farassat.KERNEL.available()
    args, n_t = random_dipoles(8)
    fallback = _fast_farassat.pressure_at_observers(*args, n_t=n_t)
    expected = xla_pressure_at_observers(*args, n_t=n_t)
    np.testing.assert_array_equal(fallback[0], expected[0])
    np.testing.assert_array_equal(fallback[1], expected[1])


def test_without_a_compiler_it_warns_once_and_uses_the_xla_path(monkeypatch, tmp_path):
    monkeypatch.setattr(_fast_farassat.KERNEL, "state", {})
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-compiler"))
    args, n_t = random_dipoles(9)
    with pytest.warns(RuntimeWarning, match="no C\\+\\+ compiler found"):
        fallback = _fast_farassat.pressure_at_observers(*args, n_t=n_t)
    np.testing.assert_array_equal(fallback[0], xla_pressure_at_observers(*args, n_t=n_t)[0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _fast_farassat.pressure_at_observers(*args, n_t=n_t)  # no second warning


def test_on_another_backend_the_xla_path_is_used(monkeypatch):
    """The FFI targets exist for the CPU only: with a GPU as JAX's default backend the kernel is
    not called (lowering it there would fail), the XLA path is."""

    def refuse(*_):
        raise AssertionError("the CPU kernel was called on a GPU backend")

    monkeypatch.setattr(_fast_farassat, "_native_jit", refuse)
    monkeypatch.setattr(_fast_farassat.jax, "default_backend", lambda: "gpu")
    args, n_t = random_dipoles(10, n_obs=2, n_src=1, n_tau=60, n_t=64)
    fallback = _fast_farassat.pressure_at_observers(*args, n_t=n_t)
    np.testing.assert_array_equal(fallback[0], xla_pressure_at_observers(*args, n_t=n_t)[0])
