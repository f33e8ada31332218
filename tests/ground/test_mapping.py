"""Mapping spheres to the ground against closed forms (Appendix C, eq 5.5, 5.6, D.2; section 5.3.1)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax import ground, units
from qsam_jax.trajectory import CONTROL_POINT_FIELDS, Segment
from tests.ground.helpers import BANDS, L0, PSI, R0, THETA

A0 = units.SPEED_OF_SOUND_FT_S
L_TOTAL = L0 + 10 * np.log10(BANDS.size)  # the bands summed in energy
H = 300.0  # flight height of the level flyover (ft)
V = units.kt_to_ft_s(73.0)


def database(levels=None, dtype=np.float64):
    """Spheres over a 2 x 2 (mu, alpha_TPP) grid; `levels(psi, theta)` in dB (all bands), else uniform L0."""
    psi, theta = np.meshgrid(PSI, THETA, indexing="ij")
    one = np.full(psi.shape, L0) if levels is None else levels(psi, theta)
    spl = np.broadcast_to(one[None, None, :, :, None], (2, 2, PSI.size, THETA.size, BANDS.size))
    return qs.spheres.SphereDatabase.from_arrays(
        mu=np.array([0.0, 0.5], dtype), alpha_tpp=np.array([-0.5, 0.5], dtype), psi=PSI.astype(dtype),
        theta=THETA.astype(dtype), band_hz=BANDS.astype(dtype), spl_db=spl.astype(dtype), radius_ft=dtype(R0),
    )


def single(traj, k):
    """The trajectory made of its element k alone."""
    fields = list(CONTROL_POINT_FIELDS)
    return eqx.tree_at(lambda t: [getattr(t, f) for f in fields], traj, [getattr(traj, f)[k : k + 1] for f in fields])


def band_sum_db(levels_db):
    return 10 * np.log10(np.sum(10 ** (np.asarray(levels_db) / 10)))


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def uniform():
    return database()


@pytest.fixture(scope="module")
def flyover(ah1):
    """Level flight at 73 kt and 300 ft from x = 20,000 ft to x = -20,000 ft; t = 0 over x = 0."""
    return qs.trajectory.build(ah1, [Segment(0.0, 40000.0)], end_x_ft=-20000.0, end_z_ft=H, end_airspeed_kt=73.0)


@pytest.fixture(scope="module")
def element(flyover):
    """One element of the flyover, at x ~ 2000 ft."""
    k = int(np.argmin(np.abs(np.asarray(flyover.x_ft) - 2000.0)))
    return single(flyover, k)


FAR = ground.observers(np.array([[-1500.0, 1200.0, 0.0], [4500.0, -800.0, 0.0], [2000.0, 0.0, 0.0]]))


def element_levels(db, traj, obs=FAR, **kwargs):
    """SLA of a one-element trajectory at `obs`: SEL less 10 log10(Delta t) with Delta t its duration."""
    res = ground.map_noise(db, traj, obs, exposure="revolution", n_time=None, **kwargs)
    return np.asarray(res.sel_db) - 10 * np.log10(float(traj.duration_s[0]))


def distances(traj, obs=FAR):
    centre = np.array([float(traj.x_ft[0]), float(traj.y_ft[0]), float(traj.z_ft[0])])
    return np.linalg.norm(np.asarray(obs.points) - centre, axis=1)


# --- closed forms without wind ---------------------------------------------------------------------


@pytest.mark.xla_path
@pytest.mark.parametrize("exposure", ground.EXPOSURES)
def test_level_flyover_sel_is_the_closed_form(uniform, flyover, exposure):
    """int r0^2 / (d^2 + V^2 t^2) dt = pi r0^2 / (V d) for an omnidirectional sphere (eq 5.5)."""
    y = np.array([0.0, 300.0, -300.0])
    obs = ground.observers(np.stack([np.zeros(3), y, np.zeros(3)], axis=-1))
    res = ground.map_noise(uniform, flyover, obs, weighting="Z", absorption=False, exposure=exposure, n_time=None)
    d = np.hypot(H, y)
    infinite = L_TOTAL + 10 * np.log10(np.pi * R0**2 / (V * d))
    finite = L_TOTAL + 10 * np.log10(2 * R0**2 / (V * d) * np.arctan(20000.0 / d))  # the 40,000 ft track
    np.testing.assert_allclose(res.sel_db, infinite, atol=0.1)
    np.testing.assert_allclose(res.sel_db, finite, atol=0.005)
    # uniform observer field: SEL_av is the energy mean of the three
    assert float(res.sel_av_db) == pytest.approx(band_sum_db(res.sel_db) - 10 * np.log10(3), abs=1e-9)


def test_one_element_falls_by_spreading(uniform, element):
    levels = element_levels(uniform, element, weighting="Z", absorption=False)
    np.testing.assert_allclose(levels, L_TOTAL + 20 * np.log10(R0 / distances(element)), atol=1e-9)


@pytest.mark.parametrize("temperature_c, humidity", [(15.0, 40.0), (30.0, 70.0)])
def test_absorption_removes_c_f_r_from_each_band(uniform, element, temperature_c, humidity):
    r = distances(element)
    c_f = np.asarray(qs.atmosphere.absorption_db_per_ft(BANDS, temperature_c, humidity))
    expected = [band_sum_db(L0 + 20 * np.log10(R0 / ri) - c_f * ri) for ri in r]
    levels = element_levels(uniform, element, weighting="Z", temperature_c=temperature_c, relative_humidity=humidity)
    np.testing.assert_allclose(levels, expected, atol=1e-9)
    assert np.all(levels < L_TOTAL + 20 * np.log10(R0 / r))


def test_a_weighting_offsets_each_band(uniform, element):
    r = distances(element)
    a = np.asarray(qs.atmosphere.a_weighting_db(BANDS))
    np.testing.assert_allclose(a, [-8.6, 0.0, 1.0], atol=0.1)  # IEC 61672-1 table values at 250 Hz, 1 kHz, 4 kHz
    expected = [band_sum_db(L0 + 20 * np.log10(R0 / ri) + a) for ri in r]
    np.testing.assert_allclose(element_levels(uniform, element, absorption=False), expected, atol=1e-9)


def test_revolution_and_arrival_spread_differ_by_the_doppler_factor(uniform, element):
    spread, revolution = (
        ground.map_noise(uniform, element, FAR, weighting="Z", absorption=False, exposure=e, n_time=None).sel_db
        for e in ("arrival-spread", "revolution")
    )
    centre = np.array([float(element.x_ft[0]), 0.0, float(element.z_ft[0])])
    unit = (np.asarray(FAR.points) - centre) / distances(element)[:, None]
    mach_toward = V * -unit[:, 0] / A0  # flying toward -x
    np.testing.assert_allclose(np.asarray(spread - revolution), 10 * np.log10(1 - mach_toward), atol=1e-4)
    assert mach_toward[0] > 0 > mach_toward[1]  # ahead: heard for less than it flew; behind: longer


def test_the_advancing_side_is_psi_90_deg(element):
    """A sphere loud at psi = 90 deg (advancing side) is heard loudest to starboard (+y)."""
    db = database(lambda psi, theta: L0 + 6.0 * np.sin(psi))
    x = float(element.x_ft[0])
    obs = ground.observers(np.array([[x, 600.0, 0.0], [x, -600.0, 0.0], [x - 600.0, 0.0, 0.0], [x + 600.0, 0.0, 0.0]]))
    levels = ground.map_noise(db, element, obs, weighting="Z", absorption=False, n_time=None).sel_db
    assert float(levels[0] - levels[1]) > 4.0
    # ahead (psi = 180) and aft (psi = 0) both read sin(psi) = 0: equal but for the distance and Doppler
    m_r = V * 600.0 / np.hypot(600.0, H) / A0
    assert float(levels[2] - levels[3]) == pytest.approx(10 * np.log10((1 - m_r) / (1 + m_r)), abs=1e-4)


def test_invalid_elements_contribute_nothing(ah1, uniform):
    obs = ground.observers(np.array([[0.0, 0.0, 0.0], [500.0, 300.0, 0.0]]))
    segments = [Segment(0.0, 500.0), Segment(-6.0, 800.0)]
    exact = qs.trajectory.build(ah1, segments, end_x_ft=-500.0, end_airspeed_kt=73.0)
    padded = qs.trajectory.build(
        ah1, segments, end_x_ft=-500.0, end_airspeed_kt=73.0, element_counts=[n + 3 for n in exact.element_counts]
    )
    assert not np.all(padded.valid)
    a, b = (ground.map_noise(uniform, t, obs, n_time=None) for t in (exact, padded))
    np.testing.assert_allclose(a.sel_db, b.sel_db, atol=1e-10)


# --- time histories --------------------------------------------------------------------------------


def test_time_histories_integrate_to_sel(uniform, flyover):
    obs = ground.observers(np.array([[0.0, 0.0, 0.0], [3000.0, 500.0, 0.0]]))
    res = ground.map_noise(uniform, flyover, obs, n_time=4096)
    arrival, valid = np.asarray(res.arrival_time_s), np.asarray(flyover.valid)
    t = np.asarray(res.time_s)
    assert t[0] == pytest.approx(arrival[:, valid].min()) and t[-1] == pytest.approx(arrival[:, valid].max())
    level = np.asarray(res.level_db)
    # SEL by continuous time integration of the history (section 5.1.4) agrees with the element sum
    energy = np.where(np.isfinite(level), 10 ** (level / 10), 0.0)
    np.testing.assert_allclose(10 * np.log10(np.trapezoid(energy, t, axis=1)), res.sel_db, atol=0.02)
    np.testing.assert_allclose(level.max(axis=1), np.asarray(res.element_level_db).max(axis=1), atol=0.01)
    # nothing has arrived before an observer's first arrival
    assert np.all(np.isneginf(level[1][t < arrival[1, valid].min()]))


def test_resample_cubic_interpolates_knots_and_skips_padding():
    resample = jax.jit(ground.resample_cubic)
    t = jnp.array([0.0, 1.0, 1.5, 3.0, 3.0, 4.0])
    valid = jnp.array([True, True, True, False, True, True])
    y = 2.0 * t - 1.0
    grid = jnp.linspace(-1.0, 5.0, 25)
    out = np.asarray(resample(t, y, valid, grid))
    inside = (grid >= 0.0) & (grid <= 4.0)
    np.testing.assert_allclose(out[inside], 2.0 * grid[inside] - 1.0, atol=1e-12)  # linear data is reproduced
    assert np.all(np.isneginf(out[~inside]))
    knots = jnp.array([0.0, 1.0, 2.0, 3.0, 4.0])
    curve = knots**2
    np.testing.assert_allclose(resample(knots, curve, jnp.ones(5, bool), knots), curve, atol=1e-12)
    mid = resample(knots, curve, jnp.ones(5, bool), jnp.array([1.5, 2.5, 0.0, 0.0, 0.0]))[:2]
    np.testing.assert_allclose(mid, [2.25, 6.25], atol=1e-12)  # quadratics are exact on uniform knots


# --- wind (section 5.3.1) ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def windy(ah1):
    """Level flight at 73 kt ground speed into a 20 kt headwind (piloting strategy 2)."""
    traj = qs.trajectory.build(
        ah1, [Segment(0.0, 6000.0)], end_x_ft=-1000.0, end_z_ft=H, end_airspeed_kt=73.0, wind_kt=20.0,
        strategy="groundspeed",
    )
    assert float(traj.airspeed_ft_s[0]) > float(traj.groundspeed_ft_s[0])  # a headwind
    return traj


def test_uniform_sphere_in_a_steady_wind(uniform, windy):
    """The bubble drifts toward +x with a headwind; A-weighting at f (1 + M_w . n)."""
    k = int(np.argmin(np.abs(np.asarray(windy.x_ft) - 2000.0)))
    element = single(windy, k)
    mach = np.array([float(windy.wind_ft_s) / A0, 0.0, 0.0])
    assert mach[0] > 0  # headwind for a helicopter flying toward -x: the air moves toward +x
    centre = np.array([float(element.x_ft[0]), 0.0, H])
    expected = []
    for ray in np.asarray(FAR.points) - centre:
        # |R - M rho| = rho: (1 - M^2) rho^2 + 2 (R . M) rho - R^2 = 0, positive root
        rho = max(np.roots([1 - mach @ mach, 2 * ray @ mach, -ray @ ray]).real)
        shift = 1 + mach @ (ray - mach * rho) / rho
        weighting = np.asarray(qs.atmosphere.a_weighting_db(BANDS * shift))
        expected.append(band_sum_db(L0 + 20 * np.log10(R0 / rho) + weighting))
    np.testing.assert_allclose(element_levels(uniform, element, absorption=False), expected, atol=1e-6)
    # the aft observer at +x (downwind) is met sooner than the distance says
    res = ground.map_noise(uniform, windy, ground.observers(np.array([[4000.0, 0.0, 0.0]])), n_time=8)
    tau = np.asarray(windy.t_s)
    distance = np.hypot(4000.0 - np.asarray(windy.x_ft), H)
    behind = np.asarray(windy.x_ft) < 3000.0
    assert np.all((np.asarray(res.arrival_time_s)[0] - tau)[behind] < distance[behind] / A0)


def test_zero_wind_is_the_no_wind_path(uniform, flyover):
    obs = ground.observers(np.array([[0.0, 0.0, 0.0], [3000.0, 500.0, 0.0]]))
    calm = ground.map_noise(uniform, flyover, obs, n_time=None)
    # traced, the wind is not known to be zero: the Doppler-shifted weighting path runs, at s = 1
    traced = jax.jit(lambda t: ground.map_noise(uniform, t, obs, n_time=None).sel_db)(flyover)
    np.testing.assert_allclose(traced, calm.sel_db, rtol=0, atol=1e-12)


# --- invariance, precision, chunking --------------------------------------------------------------------


def test_jit_vmap_and_chunking_invariance(uniform, ah1):
    traj = qs.trajectory.build(ah1, [Segment(0.0, 400.0), Segment(-6.0, 900.0)], end_x_ft=-500.0, end_airspeed_kt=73.0)
    obs = ground.ObserverPlane(0.0, 1000.0, -500.0, 500.0, 250.0)
    eager = ground.map_noise(uniform, traj, obs, n_time=None)
    jitted = eqx.filter_jit(lambda t: ground.map_noise(uniform, t, obs, n_time=None))(traj)
    np.testing.assert_allclose(jitted.sel_db, eager.sel_db, atol=1e-12)
    chunked = ground.map_noise(uniform, traj, obs, n_time=None, observer_chunk=7, element_chunk=3)
    np.testing.assert_allclose(chunked.sel_db, eager.sel_db, atol=1e-10)

    def raised(dz):
        moved = eqx.tree_at(lambda t: t.z_ft, traj, traj.z_ft + dz)
        return ground.map_noise(uniform, moved, obs, n_time=None).sel_av_db

    dz = jnp.array([0.0, 50.0, 200.0])
    np.testing.assert_allclose(jax.vmap(raised)(dz), [raised(d) for d in dz], atol=1e-10)
    assert float(raised(200.0)) < float(raised(0.0))  # higher is quieter


def test_float32_matches_float64(ah1):
    levels = lambda psi, theta: L0 + 5.0 * np.cos(psi) + 8.0 * np.sin(theta)  # noqa: E731
    traj = qs.trajectory.build(ah1, [Segment(0.0, 400.0), Segment(-6.0, 900.0)], end_x_ft=-500.0, end_airspeed_kt=73.0)
    obs = ground.ObserverPlane(0.0, 1000.0, -500.0, 500.0, 250.0)
    as32 = lambda a: a.astype(np.float32) if jnp.issubdtype(a.dtype, jnp.floating) else a  # noqa: E731
    traj32 = jax.tree.map(as32, traj)
    wide = ground.map_noise(database(levels), traj, obs, n_time=None)
    narrow = ground.map_noise(database(levels, np.float32), traj32, obs, n_time=None)
    assert narrow.sel_db.dtype == jnp.float32
    np.testing.assert_allclose(narrow.sel_db, wide.sel_db, atol=0.01)
    # A float32 database (the cached small one is stored so) maps a float64 trajectory in float64.
    mixed = ground.map_noise(database(levels, np.float32), traj, obs, n_time=None)
    assert mixed.sel_db.dtype == jnp.float64
    np.testing.assert_allclose(mixed.sel_db, wide.sel_db, atol=1e-4)


def test_to_dataset(uniform, element):
    res = ground.map_noise(uniform, element, FAR, n_time=None)
    ds = res.to_dataset()
    np.testing.assert_array_equal(ds["sel_db"].values, np.asarray(res.sel_db))
    assert ds["sel_db"].attrs["units"] == "dBA" and "level_db" not in ds


# --- refusals ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(weighting="C"), "weighting"),
        (dict(exposure="second"), "exposure"),
        (dict(n_time=1), "n_time"),
        (dict(observer_chunk=0), "observer_chunk"),
        (dict(temperature_c=80.0), "temperature_c"),
        (dict(relative_humidity=-1.0), "relative_humidity"),
    ],
)
def test_bad_options_are_refused(uniform, element, kwargs, message):
    with pytest.raises(ValueError, match=message):
        ground.map_noise(uniform, element, FAR, **{"n_time": None, **kwargs})


def test_bad_trajectories_are_refused(uniform, element, ah1):
    narrow = qs.spheres.SphereDatabase.from_arrays(
        mu=np.array([0.2, 0.3]), alpha_tpp=np.array([-0.5, 0.5]), psi=PSI, theta=THETA, band_hz=BANDS,
        spl_db=np.full((2, 2, PSI.size, THETA.size, BANDS.size), L0), radius_ft=R0,
    )
    # mu = 0.165 is outside [0.2, 0.3]: the message names the control point, its state and the grid
    with pytest.raises(ValueError, match=r"control point 0 \(t = .* s, x = .* ft, airspeed 73.0 kt\): it needs "
                       r"mu = 0.1649, alpha_tpp = -1.37 deg, and the grid holds mu in \[0.2000, 0.3000\], "
                       r"alpha_tpp in \[-28.65, 28.65\] deg"):
        ground.map_noise(narrow, element, FAR, n_time=None)
    ground.map_noise(narrow, element, FAR, n_time=None, clamp=True)
    thrust_axis = qs.spheres.SphereDatabase.from_arrays(
        mu=np.array([0.0, 0.5]), alpha_tpp=np.array([-0.5, 0.5]), psi=PSI, theta=THETA, band_hz=BANDS,
        spl_db=np.full((2, 2, 2, PSI.size, THETA.size, BANDS.size), L0), radius_ft=R0, thrust_coefficient=[0.004, 0.006],
    )
    with pytest.raises(ValueError, match=r"map_noise needs .* db.at\(thrust_coefficient=...\)"):
        ground.map_noise(thrust_axis, element, FAR, n_time=None)
    high = ground.observers(np.array([[0.0, 0.0, 400.0]]))
    with pytest.raises(ValueError, match="at or below an observer"):
        ground.map_noise(uniform, element, high, n_time=None)
    with pytest.raises(ValueError, match="valid elements"):
        ground.map_noise(uniform, element, FAR, n_time=16)  # one element makes no history
    gale = eqx.tree_at(lambda t: t.wind_ft_s, element, jnp.asarray(-float(element.airspeed_ft_s[0])))
    with pytest.raises(ValueError, match=r"traj.wind_ft_s = -123.2 ft/s \(-73.0 kt\) is at or above the airspeed "
                       r"123.2 ft/s \(73.0 kt\) at control point 0"):
        ground.map_noise(uniform, gale, FAR, n_time=None)
    with pytest.raises(Exception, match="slower than the airspeed"):  # traced: equinox's run-time error
        eqx.filter_jit(lambda t: ground.map_noise(uniform, t, FAR, n_time=None).sel_db)(gale).block_until_ready()
    with pytest.raises(ValueError, match="sum to zero"):
        ground.map_noise(uniform, element, ground.observers(np.zeros((2, 3)), area_weights=[0.0, 0.0]), n_time=None)


def test_bands_outside_the_absorption_model_are_refused(element):
    """ISO 9613-1 gives absorption for the 50 Hz - 10 kHz bands; a 20 kHz band is refused unless absorption is off."""
    bands = np.array([1000.0, 20000.0])
    wide = qs.spheres.SphereDatabase.from_arrays(
        mu=np.array([0.0, 0.5]), alpha_tpp=np.array([-0.5, 0.5]), psi=PSI, theta=THETA, band_hz=bands,
        spl_db=np.full((2, 2, PSI.size, THETA.size, bands.size), L0), radius_ft=R0,
    )
    with pytest.raises(ValueError, match=r"db.band_hz = \[20000.0\] Hz: the absorption model .* absorption=False"):
        ground.map_noise(wide, element, FAR, n_time=None)
    levels = element_levels(wide, element, weighting="Z", absorption=False)
    np.testing.assert_allclose(levels, L0 + 10 * np.log10(2) + 20 * np.log10(R0 / distances(element)), atol=1e-9)


def test_the_doppler_shifted_a_weighting_is_iec_61672s_closed_form():
    """The mapping's energy factor 10^(A(f s)/10), a rational function of (f s)^2, is A(f s) of eq E.6."""
    from qsam_jax.ground._ray import band_weighting as _band_weighting

    bands = qs.atmosphere.third_octave_bands(50.0, 10000.0).center_hz
    weighting = _band_weighting("A", bands, True, jnp.float64)
    for s in (0.93, 1.0, 1.07):
        expected = np.asarray(qs.atmosphere.a_weighting_db(bands * s))
        np.testing.assert_allclose(10 * np.log10(np.asarray(weighting(jnp.asarray(s)))), expected, atol=1e-9)
    calm = _band_weighting("A", bands, False, jnp.float64)
    np.testing.assert_allclose(10 * np.log10(np.asarray(calm(jnp.asarray(1.3)))), qs.atmosphere.a_weighting_db(bands),
                               atol=1e-12)  # no shift: the weighting at the band centres
