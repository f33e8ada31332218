"""Biot–Savart velocity of straight vortex segments with a Scully core (eq 2.15): physical facts.

Closed forms used: the potential line vortex Gamma / (2 pi h); the finite segment
Gamma / (4 pi h) (cos a1 - cos a2); the Scully swirl Gamma h / (2 pi (r_c^2 + h^2)); the velocity at
the centre of a regular N-gon of segments inscribed in a circle of radius R,
N Gamma tan(pi / N) / (2 pi R), which tends to the ring's Gamma / (2 R).
"""

import os

import hypothesis
import hypothesis.strategies as st
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from qsam_jax.source import segment_induced_velocity, segment_velocity

GAMMA = 1500.0  # ft^2/s, a tip vortex of a light helicopter
LONG = 1.0e3  # ft: the finite-length correction h^2 / (2 L^2) of a segment [-L, L] is 5e-7 at h = 1 ft


def scully_line_vortex(h, core_radius):
    """Swirl speed of an infinite straight vortex with a Scully core."""
    return GAMMA * h / (2.0 * np.pi * (core_radius**2 + h**2))


def x_axis_segment(x0, x1):
    return jnp.array([[x0, 0.0, 0.0]]), jnp.array([[x1, 0.0, 0.0]])


def induced(points, start, end, core_radius=1.0e-3):
    n = start.shape[0]
    return segment_induced_velocity(points, start, end, jnp.full(n, GAMMA), jnp.full(n, core_radius))


def test_long_segment_induces_the_line_vortex_swirl_all_around_it():
    # Gamma > 0 about +x: the velocity at distance h in direction e_r is Gamma/(2 pi h) e_x x e_r.
    h = jnp.array([0.5, 1.0, 2.0])
    angle = jnp.array([0.0, 1.0, 2.5])
    e_r = jnp.stack([jnp.zeros(3), jnp.cos(angle), jnp.sin(angle)], axis=-1)
    e_theta = jnp.stack([jnp.zeros(3), -jnp.sin(angle), jnp.cos(angle)], axis=-1)
    velocity = induced(h[:, None] * e_r, *x_axis_segment(-LONG, LONG), core_radius=1.0e-3)
    expected = scully_line_vortex(h, 1.0e-3)[:, None] * e_theta
    # r_c = 1e-3 ft puts every point far outside the core (the Scully factor is within 4e-6 of 1).
    # Tolerance: the finite-length correction, at most h^2 / (2 L^2) = 2e-6 for h = 2 ft.
    np.testing.assert_allclose(velocity, expected, rtol=3e-6, atol=3e-6 * float(jnp.max(expected)))


def test_right_hand_rule_directions():
    start, end = x_axis_segment(-LONG, LONG)
    velocity = induced(jnp.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), start, end)
    speed = scully_line_vortex(1.0, 1.0e-3)
    np.testing.assert_allclose(
        velocity, [[0.0, 0.0, speed], [0.0, -speed, 0.0]], rtol=1e-6, atol=1e-6 * speed
    )
    # Reversing the segment reverses the swirl.
    np.testing.assert_allclose(
        induced(jnp.array([[0.0, 1.0, 0.0]]), end, start), [[0.0, 0.0, -speed]], rtol=1e-6
    )


def test_semi_infinite_segment_induces_half_the_line_vortex_at_its_end():
    h = 1.0
    velocity = induced(jnp.array([[0.0, h, 0.0]]), *x_axis_segment(0.0, LONG))
    # cos a1 - cos a2 = 0 - (-L / sqrt(L^2 + h^2)): relative correction h^2 / (2 L^2) = 5e-7.
    np.testing.assert_allclose(velocity[0, 2], 0.5 * scully_line_vortex(h, 1.0e-3), rtol=1e-6)


def test_finite_segment_matches_the_angle_formula():
    rng = np.random.default_rng(0)
    start, end = rng.normal(size=(2, 1, 3))
    points = rng.normal(size=(20, 3)) * 2.0
    core_radius = 0.1
    r0, r1, r2 = end - start, points - start, points - end
    h = np.linalg.norm(np.cross(r0, r1), axis=-1) / np.linalg.norm(r0)
    cos_a1 = r1 @ r0[0] / (np.linalg.norm(r1, axis=-1) * np.linalg.norm(r0))
    cos_a2 = r2 @ r0[0] / (np.linalg.norm(r2, axis=-1) * np.linalg.norm(r0))
    direction = np.cross(r0, r1) / np.linalg.norm(np.cross(r0, r1), axis=-1, keepdims=True)
    scully = h**2 / (core_radius**2 + h**2)
    expected = (GAMMA / (4.0 * np.pi * h) * (cos_a1 - cos_a2) * scully)[:, None] * direction
    velocity = induced(jnp.asarray(points), jnp.asarray(start), jnp.asarray(end), core_radius)
    # Two algebraically equal closed forms: they differ by float64 rounding only.
    np.testing.assert_allclose(velocity, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_single_segment_function_broadcasts_and_sums_to_the_total():
    rng = np.random.default_rng(1)
    start, end = rng.normal(size=(2, 40, 3))
    circulation = rng.normal(size=40) * GAMMA
    points = rng.normal(size=(7, 3)) * 3.0
    each = segment_velocity(points[:, None, :], start, end, circulation, 0.05)
    total = segment_induced_velocity(points, start, end, circulation, 0.05)
    assert each.shape == (7, 40, 3)
    np.testing.assert_allclose(each.sum(axis=1), total, rtol=1e-12, atol=1e-12 * np.abs(total).max())


def test_scully_core_peaks_at_the_core_radius_at_half_the_potential_speed():
    core_radius = 0.2
    h = jnp.linspace(0.5, 2.0, 301) * core_radius  # steps of 0.005 r_c, one of them exactly r_c
    points = jnp.stack([jnp.zeros_like(h), h, jnp.zeros_like(h)], axis=-1)
    swirl = induced(points, *x_axis_segment(-LONG, LONG), core_radius)[:, 2]
    potential = GAMMA / (2.0 * np.pi * h)
    np.testing.assert_allclose(swirl, scully_line_vortex(h, core_radius), rtol=1e-6)  # finite length
    at_core = int(jnp.argmin(jnp.abs(h - core_radius)))
    assert int(jnp.argmax(swirl)) == at_core
    np.testing.assert_allclose(swirl[at_core] / potential[at_core], 0.5, rtol=1e-6)


def test_zero_and_finite_on_the_axis_and_at_the_end_points():
    start, end = x_axis_segment(-1.0, 1.0)
    on_axis = jnp.array([[-1.0, 0, 0], [1.0, 0, 0], [0.3, 0, 0], [2.5, 0, 0], [-4.0, 0, 0]])
    circulation, core = jnp.array([GAMMA]), jnp.array([0.05])
    np.testing.assert_array_equal(segment_induced_velocity(on_axis, start, end, circulation, core), 0.0)

    def velocity_sum(point, start, end):  # linear in the velocity, so its gradient is the Jacobian's
        return jnp.sum(segment_induced_velocity(point, start, end, circulation, core))

    gradient = jax.jit(jax.grad(velocity_sum, argnums=(0, 1, 2)))
    for point in on_axis:
        assert all(bool(jnp.all(jnp.isfinite(g))) for g in gradient(point, start, end))


def test_zero_length_segment_induces_nothing():
    point = jnp.array([[0.0, 1.0, 0.0]])
    segment = jnp.array([[0.5, 0.0, 0.0]])
    np.testing.assert_array_equal(segment_induced_velocity(point, segment, segment, GAMMA, 0.05), 0.0)


@pytest.mark.parametrize("n_sides", [8, 100])  # 100: not a whole number of 32-segment blocks
def test_polygonal_ring_matches_its_closed_form_along_its_axis(n_sides):
    radius, core_radius = 10.0, 0.05
    vertex = np.linspace(0.0, 2.0 * np.pi, n_sides + 1)
    ring = radius * np.stack([np.cos(vertex), np.sin(vertex), np.zeros_like(vertex)], axis=-1)
    z = np.linspace(-3.0, 3.0, 2500) * radius  # more points than one 2048-point chunk
    axis = jnp.asarray(np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=-1))
    velocity = induced(axis, jnp.asarray(ring[:-1]), jnp.asarray(ring[1:]), core_radius)
    # Each side, of half-length R sin(pi/N) at distance d = R cos(pi/N) from the axis, is at
    # h = sqrt(d^2 + z^2) from the point: (cos a1 - cos a2) = 2 R sin(pi/N) / sqrt(R^2 + z^2), and
    # d / h of its swirl is axial; with the Scully factor h^2 / (r_c^2 + h^2),
    # v_z = N Gamma R sin(pi/N) d / (2 pi (r_c^2 + h^2) sqrt(R^2 + z^2)).
    half_length, d = radius * np.sin(np.pi / n_sides), radius * np.cos(np.pi / n_sides)
    h_squared = d**2 + z**2
    expected = (
        n_sides
        * GAMMA
        * half_length
        * d
        / (2.0 * np.pi * (core_radius**2 + h_squared) * np.sqrt(radius**2 + z**2))
    )
    np.testing.assert_allclose(velocity[:, 2], expected, rtol=1e-12)
    np.testing.assert_allclose(velocity[:, :2], 0.0, atol=1e-12 * expected.max())


@pytest.mark.parametrize("n_sides", [[16, 32, 64], pytest.param([64, 128, 256, 512], marks=pytest.mark.slow)])
def test_polygonal_ring_converges_to_the_circular_ring_as_one_over_n_squared(n_sides):
    radius = 10.0
    error = []
    for n in n_sides:
        vertex = np.linspace(0.0, 2.0 * np.pi, n + 1)
        ring = jnp.asarray(
            radius * np.stack([np.cos(vertex), np.sin(vertex), np.zeros_like(vertex)], axis=-1)
        )
        centre = induced(jnp.zeros((1, 3)), ring[:-1], ring[1:], core_radius=1.0e-6)[0, 2]
        error.append(float(centre / (GAMMA / (2.0 * radius)) - 1.0))
    error = np.array(error)
    # tan(x)/x - 1 = x^2/3 + O(x^4): N^2 times the error tends to pi^2/3, within (pi/N)^2 * 0.4 = 1.5 % at N = 16.
    np.testing.assert_allclose(error * np.array(n_sides) ** 2, np.pi**2 / 3.0, rtol=0.02)


@hypothesis.settings(deadline=None, max_examples=20)
@hypothesis.given(fraction=st.floats(0.05, 0.95), seed=st.integers(0, 2**16))
def test_splitting_a_segment_changes_nothing(fraction, seed):
    # The line integral is additive and both halves share the line, hence h and the core factor.
    rng = np.random.default_rng(seed)
    start, end = rng.normal(size=(2, 1, 3))
    middle = start + fraction * (end - start)
    points = jnp.asarray(rng.normal(size=(5, 3)) * 2.0)
    whole = induced(points, jnp.asarray(start), jnp.asarray(end), 0.1)
    halves = induced(
        points, jnp.asarray(np.concatenate([start, middle])), jnp.asarray(np.concatenate([middle, end])), 0.1
    )
    np.testing.assert_allclose(halves, whole, rtol=1e-10, atol=1e-10 * float(jnp.max(jnp.abs(whole))))


def helical_wake(dtype):
    """Two turns of a helix of 96 segments (core 0.5 ft) and 300 random points around it."""
    rng = np.random.default_rng(2)
    psi = np.linspace(0.0, 4.0 * np.pi, 97)
    helix = np.stack([20.0 * np.cos(psi), 20.0 * np.sin(psi), -0.5 * psi], axis=-1)
    points = rng.uniform(-25.0, 25.0, size=(300, 3)) * np.array([1.0, 1.0, 0.3])
    args = (points, helix[:-1], helix[1:], np.full(96, GAMMA), np.full(96, 0.5))
    return tuple(jnp.asarray(a, dtype) for a in args)


def test_float32_agrees_with_float64():
    v64 = segment_induced_velocity(*helical_wake(jnp.float64))
    v32 = segment_induced_velocity(*helical_wake(jnp.float32))
    assert v32.dtype == jnp.float32
    # Each term is good to a few float32 ulps (~3e-7 relative); 96 of them sum to at worst
    # 96 * 3e-7 ~ 3e-5 of the largest velocity.
    np.testing.assert_allclose(v32, v64, atol=3e-5 * float(jnp.max(jnp.abs(v64))))


def test_jit_and_vmap_give_the_same_numbers():
    points, start, end, circulation, core = helical_wake(jnp.float64)
    eager = segment_induced_velocity(points, start, end, circulation, core)
    np.testing.assert_allclose(
        jax.jit(segment_induced_velocity)(points, start, end, circulation, core), eager, rtol=1e-13
    )
    batched = points.reshape(3, 100, 3)
    np.testing.assert_allclose(
        jax.vmap(segment_induced_velocity, in_axes=(0, None, None, None, None))(
            batched, start, end, circulation, core
        ),
        eager.reshape(3, 100, 3),
        rtol=1e-13,
    )
    strengths = jnp.stack([circulation, -2.0 * circulation])
    per_strength = jax.vmap(segment_induced_velocity, in_axes=(None, None, None, 0, None))(
        points, start, end, strengths, core
    )
    np.testing.assert_allclose(per_strength[1], -2.0 * eager, rtol=1e-13)


def test_gradients_match_central_finite_differences():
    points, start, end, circulation, core = helical_wake(jnp.float64)
    primals = (points[:20], start, end, circulation, core)
    rng = np.random.default_rng(3)
    tangents = tuple(jnp.asarray(rng.normal(size=x.shape)) * jnp.std(x) for x in primals)
    cotangent = jnp.asarray(rng.normal(size=primals[0].shape))

    def projected(*args):  # one scalar of every input: one reverse pass gives all five gradients
        return jnp.vdot(cotangent, segment_induced_velocity(*args))

    # Reverse mode, through the checkpointed block loop, along a random direction of all inputs.
    gradients = jax.grad(projected, argnums=range(5))(*primals)
    directional = sum(jnp.vdot(g, t) for g, t in zip(gradients, tangents))
    # Central differences, steps of 1e-6 of each input's spread L (~10 ft): relative truncation
    # O((eps L / d)^2) ~ 1e-10 for these points' distances d > 1.6 ft to the filament, and
    # rounding ~ 1e-16 / eps = 1e-10.
    eps = 1e-6
    plus = projected(*(x + eps * t for x, t in zip(primals, tangents)))
    minus = projected(*(x - eps * t for x, t in zip(primals, tangents)))
    np.testing.assert_allclose(directional, (plus - minus) / (2.0 * eps), rtol=1e-8)


def test_refuses_a_non_positive_core_radius_and_bad_shapes():
    start, end = x_axis_segment(-1.0, 1.0)
    with pytest.raises(ValueError, match="core_radius"):
        segment_induced_velocity(jnp.ones((1, 3)), start, end, GAMMA, 0.0)
    with pytest.raises(ValueError, match="points"):
        segment_induced_velocity(jnp.ones((1, 2)), start, end, GAMMA, 0.1)
    with pytest.raises(RuntimeError, match="core_radius"):
        jax.jit(segment_induced_velocity)(jnp.ones((1, 3)), start, end, GAMMA, -0.1).block_until_ready()


# The compiled kernel (`_fast_biot_savart`): the XLA path's jvp, by other means.
from qsam_jax.source import _fast_biot_savart  # noqa: E402

needs_kernel = pytest.mark.skipif(
    not _fast_biot_savart.KERNEL.available(), reason="no C++ compiler here: the compiled kernel is not built"
)


def helical_jvp_arguments(dtype):
    """The helical wake with random tangents of every input (a moving, strengthening wake)."""
    primals = helical_wake(dtype)
    rng = np.random.default_rng(4)
    tangents = tuple(jnp.asarray(rng.normal(size=x.shape) * float(jnp.std(x) + 1.0), dtype) for x in primals)
    return primals, tangents


def relative_error(ours, reference):
    ours, reference = np.asarray(ours, np.float64), np.asarray(reference, np.float64)
    return float(np.max(np.abs(ours - reference)) / np.max(np.abs(reference)))


@pytest.mark.skipif(_fast_biot_savart._native._compiler() is None
                    or os.environ.get("QSAM_JAX_NO_NATIVE", "") not in ("", "0"),
                    reason="no C++ compiler, or the XLA path asked for")
def test_the_kernel_builds_wherever_a_compiler_exists():
    assert _fast_biot_savart.KERNEL.available(), _fast_biot_savart.KERNEL.state.get("reason")


@needs_kernel
def test_kernel_gives_the_xla_path_velocity_and_derivative_to_rounding():
    primals, tangents = helical_jvp_arguments(jnp.float64)
    velocity, derivative = _fast_biot_savart.summed_velocity_jvp(primals, tangents)
    expected, expected_derivative = _fast_biot_savart._xla_jvp(primals, tangents)
    # Same formula and operations; only the order of the 96-term sum (and the derivative's
    # chain-rule order) differ: a few ulps of the terms.
    assert relative_error(velocity, expected) < 1e-12
    assert relative_error(derivative, expected_derivative) < 1e-12
    # float32: as close to float64 as the XLA path's own float32 (within 1.5x of its error).
    primals32, tangents32 = (tuple(x.astype(jnp.float32) for x in xs) for xs in (primals, tangents))
    ours32 = _fast_biot_savart.summed_velocity_jvp(primals32, tangents32)
    xla32 = _fast_biot_savart._xla_jvp(primals32, tangents32)
    assert ours32[0].dtype == jnp.float32
    for ours, theirs, exact in zip(ours32, xla32, (expected, expected_derivative)):
        assert relative_error(ours, exact) < 1.5 * relative_error(theirs, exact) + 1e-7


@needs_kernel
def test_kernel_under_jit_and_vmap_gives_the_same_numbers():
    primals, tangents = helical_jvp_arguments(jnp.float64)
    eager = _fast_biot_savart.summed_velocity_jvp(primals, tangents)
    jitted = jax.jit(_fast_biot_savart.summed_velocity_jvp)(primals, tangents)
    for a, b in zip(jitted, eager):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=0)
    # A batch of three wakes (each moved and scaled), each with its own points.
    shift = jnp.array([0.0, 1.5, -2.0], jnp.float64)
    batch = tuple(jnp.stack([x + s if x.ndim == 2 else x * (1.0 + s) for s in shift]) for x in primals)
    batched = jax.vmap(_fast_biot_savart.summed_velocity_jvp, in_axes=(0, None))(batch, tangents)
    for i in range(3):
        alone = _fast_biot_savart.summed_velocity_jvp(tuple(x[i] for x in batch), tangents)
        for a, b in zip(batched, alone):
            np.testing.assert_allclose(a[i], b, rtol=1e-14, atol=0)


@needs_kernel
def test_kernel_gradients_are_the_xla_paths():
    primals, tangents = helical_jvp_arguments(jnp.float64)
    rng = np.random.default_rng(5)
    cotangents = tuple(jnp.asarray(rng.normal(size=primals[0].shape)) for _ in range(2))

    def projected(jvp):  # a scalar of the velocity and its derivative
        return lambda p, t: sum(jnp.vdot(c, v) for c, v in zip(cotangents, jvp(p, t)))

    ours = jax.grad(projected(_fast_biot_savart.summed_velocity_jvp), argnums=(0, 1))(primals, tangents)
    theirs = jax.grad(projected(_fast_biot_savart._xla_jvp), argnums=(0, 1))(primals, tangents)
    for a, b in zip(jax.tree.leaves(ours), jax.tree.leaves(theirs)):
        np.testing.assert_array_equal(a, b)  # the backward pass is the XLA path's own



@needs_kernel
def test_kernel_differentiates_in_forward_mode_as_the_xla_path():
    """jax.jvp through the kernel (e.g. a tangent in the wake's geometry): the XLA path's tangent."""
    primals, tangents = helical_jvp_arguments(jnp.float64)
    rng = np.random.default_rng(6)
    directions = jax.tree.map(lambda a: jnp.asarray(rng.normal(size=a.shape)), (primals, tangents))
    ours = jax.jvp(_fast_biot_savart.summed_velocity_jvp, (primals, tangents), directions)
    theirs = jax.jvp(_fast_biot_savart._xla_jvp, (primals, tangents), directions)
    for a, b in zip(jax.tree.leaves(ours[1]), jax.tree.leaves(theirs[1])):
        assert relative_error(a, b) < 1e-12  # the XLA path's tangent (compiled there: rounding)
    for a, b in zip(ours[0], theirs[0]):  # the value the kernel's, to rounding (the order of the sum)
        assert relative_error(a, b) < 1e-12

def test_the_environment_variable_selects_the_xla_path(monkeypatch):
    monkeypatch.setenv("QSAM_JAX_NO_NATIVE", "1")
    assert not _fast_biot_savart.KERNEL.available()
    primals, tangents = helical_jvp_arguments(jnp.float64)
    for a, b in zip(_fast_biot_savart.summed_velocity_jvp(primals, tangents),
                    _fast_biot_savart._xla_jvp(primals, tangents)):
        np.testing.assert_array_equal(a, b)
