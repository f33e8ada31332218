"""sel_av_map maps a grid of approaches as map_noise maps each one (Fig. 5.16, 5.28, 5.32 studies)."""

import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax import ground, units

BANDS = np.array([500.0, 1000.0, 2000.0])
PSI = np.arange(24) * (2 * np.pi / 24)
THETA = np.deg2rad(np.linspace(-90.0, 30.0, 9))
PLANE = ground.ObserverPlane(spacing_ft=800.0)
MU_GRID = np.array([0.10, 0.25])
ALPHA_GRID = np.deg2rad(np.array([-5.0, 10.0]))


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def db():
    """Directional spheres whose level changes across the (mu, alpha_TPP) grid, so every case differs."""
    psi, theta = np.meshgrid(PSI, THETA, indexing="ij")
    pattern = 5.0 * np.sin(psi) + 3.0 * np.cos(theta)
    corner = np.array([[95.0, 105.0], [100.0, 90.0]])  # (mu, alpha_TPP)
    spl = corner[:, :, None, None, None] + pattern[None, None, :, :, None] + np.zeros(BANDS.size)
    return qs.spheres.SphereDatabase.from_arrays(
        mu=MU_GRID, alpha_tpp=ALPHA_GRID, psi=PSI, theta=THETA, band_hz=BANDS, spl_db=spl, radius_ft=100.0,
    )


def _mu_of(ac, kt):
    return units.kt_to_ft_s(kt) / float(ac.tip_speed_ft_s)


KT = (60.0, 80.0)
GAMMA_DEG = np.array([-6.0, -9.0])


@pytest.fixture(scope="module")
def grid(db, ah1):
    mu = np.array([_mu_of(ah1, kt) for kt in KT])
    return ground.sel_av_map(db, ah1, mu[:, None], gamma_deg=GAMMA_DEG[None, :], obs=PLANE, progress=True)


def test_each_case_is_the_approach_map_noise_maps(db, ah1, grid):
    assert grid.sel_av_db.shape == (2, 2) and grid.sel_db.shape == (2, 2, PLANE.points.shape[0])
    for i, j in ((0, 1), (1, 0)):
        alone = ground.map_noise(db, qs.trajectory.approach(ah1, GAMMA_DEG[j], KT[i]), PLANE, n_time=None)
        np.testing.assert_allclose(grid.sel_db[i, j], alone.sel_db, atol=1e-9)
        np.testing.assert_allclose(grid.sel_av_db[i, j], alone.sel_av_db, atol=1e-9)
        assert grid.peak_sel_db[i, j] == pytest.approx(float(np.max(alone.sel_db)))
        case = grid.case(i, j)
        np.testing.assert_allclose(case.sel_db, alone.sel_db, atol=1e-9)
        assert case.observers is PLANE and case.level_db is None
    assert len({round(float(v), 6) for v in np.ravel(grid.sel_av_db)}) == 4  # the cases differ
    with pytest.raises(ValueError, match="one entry per case axis"):
        grid.case(0)


def test_rate_of_sink_sets_the_flight_path_angle(db, ah1, grid):
    speed = np.asarray(grid.mu) * float(ah1.tip_speed_ft_s)
    np.testing.assert_allclose(grid.rate_of_sink_ft_min, 60.0 * speed * np.sin(np.deg2rad(-GAMMA_DEG)), rtol=1e-12)
    by_sink = ground.sel_av_map(db, ah1, np.asarray(grid.mu), rate_of_sink_ft_min=np.asarray(grid.rate_of_sink_ft_min),
                                obs=PLANE)
    np.testing.assert_allclose(by_sink.gamma_deg, grid.gamma_deg, rtol=1e-12)
    np.testing.assert_allclose(by_sink.sel_db, grid.sel_db, atol=1e-9)


@pytest.mark.parametrize("strategy", ["airspeed", "groundspeed"])
def test_winds_are_flown_by_the_strategy(db, ah1, strategy):
    wind = np.array([-15.0, 15.0])
    study = ground.sel_av_map(db, ah1, _mu_of(ah1, 73.0), gamma_deg=-6.0, wind_kt=wind, strategy=strategy, obs=PLANE)
    for k, w in enumerate(wind):
        traj = qs.trajectory.approach(ah1, -6.0, 73.0, wind_kt=w, strategy=strategy)
        alone = ground.map_noise(db, traj, PLANE, n_time=None)
        np.testing.assert_allclose(study.sel_db[k], alone.sel_db, atol=1e-7)
    assert study.strategy == strategy


def test_a_shallow_descent_begins_at_start_x(db, ah1):
    """-3 deg from 1000 ft would begin at x = 18,081 ft; the sweep begins it at start_x_ft, lower."""
    study = ground.sel_av_map(db, ah1, _mu_of(ah1, 73.0), gamma_deg=-3.0, obs=PLANE, start_x_ft=13000.0)
    seg = qs.trajectory.Segment(-3.0, 13000.0 + 500.0)
    traj = qs.trajectory.build(ah1, [seg], end_airspeed_kt=73.0)
    np.testing.assert_allclose(float(traj.z_ft[0]), 14000.0 * np.tan(np.deg2rad(3.0)), rtol=1e-3)
    alone = ground.map_noise(db, traj, PLANE, n_time=None)
    np.testing.assert_allclose(study.sel_db, alone.sel_db, atol=1e-9)


def test_bad_sweeps_are_refused_before_mapping(db, ah1):
    with pytest.raises(ValueError, match="exactly one"):
        ground.sel_av_map(db, ah1, 0.16)
    with pytest.raises(ValueError, match="exactly one"):
        ground.sel_av_map(db, ah1, 0.16, gamma_deg=-6.0, rate_of_sink_ft_min=700.0)
    with pytest.raises(ValueError, match="gamma_deg"):
        ground.sel_av_map(db, ah1, 0.16, gamma_deg=2.0)
    with pytest.raises(ValueError, match=r"case \(1,\).*mu = 0\.3000.*\[0\.1000, 0\.2500\]"):
        ground.sel_av_map(db, ah1, np.array([0.16, 0.30]), gamma_deg=-6.0)
    with pytest.raises(ValueError, match=r"descent has alpha_tpp = .* deg"):
        ground.sel_av_map(db, ah1, 0.12, gamma_deg=-20.0)
    with pytest.raises(ValueError, match="n_time"):
        ground.sel_av_map(db, ah1, 0.16, gamma_deg=-6.0, n_time=64)
    with pytest.raises(ValueError, match="batch_size"):
        ground.sel_av_map(db, ah1, 0.16, gamma_deg=-6.0, batch_size=0)


def test_repeated_sweeps_reuse_the_compiled_map_and_differentiate(db, ah1, monkeypatch):
    """A second sweep of the same shapes and options, even with other levels, traces (compiles)
    nothing again (counted as optax's test_utils counts traces), and jax.grad of SEL_av with
    respect to the levels goes through the sweep: it matches a central difference."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    from qsam_jax.ground import _studies
    from tests.helpers import central_difference

    traces = []

    def counted(*args, **kwargs):
        traces.append(1)  # runs while `_sweep` is traced, not when it is called compiled
        return ground.map_noise(*args, **kwargs)

    monkeypatch.setattr(_studies, "map_noise", counted)
    mu = _mu_of(ah1, 73.0)

    def sweep(levels):
        return ground.sel_av_map(eqx.tree_at(lambda d: d.spl_db, db, levels), ah1, mu, gamma_deg=-6.0, obs=PLANE)

    first = sweep(db.spl_db)
    again = sweep(db.spl_db + 1.0)
    assert len(traces) == 1
    np.testing.assert_allclose(again.sel_av_db, first.sel_av_db + 1.0, atol=1e-9)  # levels 1 dB up: SEL_av too
    value = lambda levels: sweep(levels).sel_av_db  # noqa: E731
    grad = jax.grad(value)(jnp.asarray(db.spl_db))
    direction = jnp.asarray(np.random.default_rng(2).normal(size=db.spl_db.shape))
    fd = central_difference(lambda t: value(db.spl_db + t * direction), 0.0, step=1e-4)
    np.testing.assert_allclose(jnp.vdot(grad, direction), fd, rtol=1e-6)


def test_sweeps_in_two_threads_each_advance_their_own_progress_bar(db, ah1, monkeypatch):
    """Each sweep's progress callback finds its own bar (by an id the compiled sweep carries),
    so concurrent sweeps do not advance each other's."""
    import threading

    from qsam_jax.ground import _studies

    bars = []

    class Recorded:
        def __init__(self, total, **_):
            self.total, self.n = total, 0
            bars.append(self)

        def update(self, k):
            self.n += k

        def close(self):
            pass

    monkeypatch.setattr(_studies, "tqdm", Recorded)
    start = threading.Barrier(2)

    def sweep(mu):
        start.wait()
        ground.sel_av_map(db, ah1, mu, gamma_deg=-6.0, obs=PLANE, progress=True)

    threads = [threading.Thread(target=sweep, args=(np.full(n, _mu_of(ah1, 73.0)),)) for n in (2, 2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert [(bar.total, bar.n) for bar in bars] == [(2, 2), (2, 2)]  # mixed up: (2, 0) and (2, 4)
    assert not _studies._BARS
