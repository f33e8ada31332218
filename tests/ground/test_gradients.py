"""Gradients of SEL_av (eq 5.6, D.1) against central finite differences in float64, and memory."""

import json
import subprocess
import sys
import textwrap

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax import ground
from tests.ground.helpers import PLANE, database, directional_spl, segments
from tests.helpers import central_difference


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


def assert_matches_central_differences(value_and_grad, x, step=1e-6, rtol=1e-5):
    """Each component of the gradient against a central difference of the value (one compilation)."""
    value, grad = value_and_grad(x)
    assert np.isfinite(float(value)) and np.all(np.isfinite(grad))
    for i in range(x.size):
        fd = central_difference(lambda t: value_and_grad(x.at[i].set(t))[0], float(x[i]), step=step)
        np.testing.assert_allclose(grad[i], fd, rtol=rtol, atol=1e-8)


def test_sel_av_gradient_in_descent_angle_deceleration_and_wind(ah1):
    """d SEL_av / d (gamma, dV/dt) through the whole chain build -> select -> map (eq D.1), and
    d / d V_w through the bubble's drift and radius and the Doppler-shifted A-weighting (5.3.1)."""
    db = database(directional_spl())
    counts = qs.trajectory.build(ah1, segments(-6.0, 0.05), end_x_ft=-500.0, end_airspeed_kt=60.0).element_counts

    def sel_av(params):
        gamma_deg, decel_g, wind_ft_s = params
        traj = qs.trajectory.build(
            ah1, segments(gamma_deg, decel_g), end_x_ft=-500.0, end_airspeed_kt=60.0, element_counts=counts
        )
        # the wind enters the propagation only: the flight is the same
        windy = eqx.tree_at(lambda t: t.wind_ft_s, traj, wind_ft_s)
        return ground.map_noise(db, windy, PLANE, n_time=None).sel_av_db

    value_and_grad = jax.jit(jax.value_and_grad(sel_av))
    # a calm (but traced) wind too: the Doppler table keeps its slope there
    for wind_ft_s in (0.0, 30.0):
        assert_matches_central_differences(value_and_grad, jnp.array([-6.0, 0.05, wind_ft_s]))


def test_sel_av_gradient_in_the_sphere_data(ah1):
    traj = qs.trajectory.build(ah1, segments(-6.0, 0.0)[:2], end_x_ft=-500.0, end_airspeed_kt=70.0)
    spl = jnp.asarray(directional_spl())

    def sel_av(levels):
        return ground.map_noise(database(levels), traj, PLANE, n_time=None).sel_av_db

    value_and_grad = jax.jit(jax.value_and_grad(sel_av))
    grad = value_and_grad(spl)[1]
    # the levels of spheres no element selects have no effect
    used = np.asarray(jnp.abs(grad).sum(axis=(2, 3, 4)) > 0)
    assert used.any() and not used.all()
    direction = jnp.asarray(np.random.default_rng(1).normal(size=spl.shape))
    fd = central_difference(lambda t: value_and_grad(spl + t * direction)[0], 0.0, step=1e-4)
    np.testing.assert_allclose(jnp.vdot(grad, direction), fd, rtol=1e-6)
    # one dB more everywhere is one dB more SEL_av
    assert float(jnp.sum(grad)) == pytest.approx(1.0, abs=1e-9)


def test_gradient_through_the_time_histories_and_observer_positions(ah1):
    """The hand-written derivative carries cotangents of each element's level and arrival time
    (eq C.8) and of the observers' positions: a directional derivative of an objective built
    from the histories, in a headwind, matches a central difference."""
    db = database(directional_spl())
    traj = qs.trajectory.build(ah1, segments(-6.0, 0.05), end_x_ft=-500.0, end_airspeed_kt=60.0)
    # off the track's vertical plane, where psi = 0 or 180 deg lies on a node of the sphere grid (a kink)
    points = jnp.array([[-300.0, 200.0, 0.0], [500.0, -700.0, 5.0], [0.0, 37.0, 0.0]])

    def objective(z_offset, wind_ft_s, points):
        moved = eqx.tree_at(lambda t: (t.z_ft, t.wind_ft_s), traj, (traj.z_ft + z_offset, wind_ft_s))
        noise = ground.map_noise(db, moved, ground.observers(points), n_time=32)
        weights = (jnp.arange(noise.element_level_db.size) % 7).reshape(noise.element_level_db.shape).astype(float)
        valid = moved.valid[None, :]
        return jnp.sum(jnp.where(valid, 1e-3 * weights * (noise.element_level_db + noise.arrival_time_s), 0.0))

    value_and_grad = jax.jit(jax.value_and_grad(objective, argnums=(0, 1, 2)))
    x = (jnp.asarray(0.0), jnp.asarray(25.0), points)
    grads = value_and_grad(*x)[1]
    direction = (jnp.asarray(0.7), jnp.asarray(-0.4), jnp.asarray(np.random.default_rng(4).normal(size=points.shape)))
    along = lambda t: value_and_grad(*(a + t * d for a, d in zip(x, direction)))[0]  # noqa: E731
    fd = central_difference(along, 0.0, step=1e-5)
    exact = sum(jnp.vdot(g, d) for g, d in zip(grads, direction))
    np.testing.assert_allclose(exact, fd, rtol=1e-6)


@pytest.mark.xla_path
def test_sel_av_gradient_in_the_atmosphere(ah1):
    """d SEL_av / d (temperature, humidity) through the absorption coefficients (eq C.7), the
    band constants of the hand-written derivative, against central differences."""
    db = database(directional_spl())
    traj = qs.trajectory.build(ah1, segments(-6.0, 0.05), end_x_ft=-500.0, end_airspeed_kt=60.0)

    def sel_av(air):
        return ground.map_noise(db, traj, PLANE, n_time=None, temperature_c=air[0], relative_humidity=air[1]).sel_av_db

    assert_matches_central_differences(jax.jit(jax.value_and_grad(sel_av)), jnp.array([15.0, 40.0]))


@pytest.mark.slow
def test_gradient_memory_is_bounded_by_chunking():
    """The gradient of the default plane (10,658 observers) x 150 elements x 24 bands in a fresh
    process peaks well under 2 GB: nothing of size observers x elements x bands is kept."""
    script = textwrap.dedent(
        """
        import json, resource, equinox as eqx, jax, numpy as np
        jax.config.update("jax_enable_x64", True)
        import qsam_jax as qs
        bands = qs.atmosphere.third_octave_bands(50.0, 10000.0).center_hz
        psi, theta = np.arange(72) * (2 * np.pi / 72), np.deg2rad(np.linspace(-90.0, 30.0, 25))
        db = qs.spheres.SphereDatabase.from_arrays(
            mu=np.array([0.1, 0.3]), alpha_tpp=np.array([-0.2, 0.2]), psi=psi, theta=theta, band_hz=bands,
            spl_db=np.full((2, 2, 72, 25, bands.size), 100.0), radius_ft=550.0)
        ac = qs.aircraft.load("AH-1")
        traj = qs.trajectory.build(ac, [qs.trajectory.Segment(-6.0, 3400.0)], end_x_ft=-500.0, end_airspeed_kt=73.0)
        def sel_av(offsets):  # height and tip-path-plane offsets: the geometry and the selected spheres
            moved = eqx.tree_at(
                lambda t: (t.z_ft, t.alpha_tpp), traj, (traj.z_ft + offsets[0], traj.alpha_tpp + offsets[1])
            )
            return qs.ground.map_noise(db, moved, qs.ground.ObserverPlane(), n_time=None).sel_av_db
        grad = jax.jit(jax.grad(sel_av))(jax.numpy.zeros(2))
        # This process's own peak: VmHWM (Linux). ru_maxrss is not: exec keeps the parent's
        # (pytest's) peak in it, which made this test read the suite's memory, not the mapping's.
        try:
            peak = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")) / 2**20
        except OSError:
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
        report = {"elements": traj.n_control_points, "bands": int(bands.size), "grad": grad.tolist(), "peak_gb": peak}
        print(json.dumps(report))
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=".")
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["elements"] >= 140 and report["bands"] == 24 and np.all(np.isfinite(report["grad"]))
    assert report["peak_gb"] < 2.0  # the bound; measured 0.6 GB (float64, the band-sum kernel)
