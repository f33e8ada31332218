"""Generated bad values at every public entry point: each is refused naming its parameter.

A refusal is a `ValueError` or `TypeError` whose message names the parameter -- never a NaN
result, a traceback from deep inside JAX, or a hang. The values are the kinds a user's script
or spec gets wrong: NaN, infinities, negative or zero where a positive value is needed, values
past the physical range, huge ones, and values that are not numbers at all. Each test is
bounded (`max_examples`): every refusal happens before heavy work, so an example costs
milliseconds, and only a value wrongly accepted would cost a computation.
"""

import math

import jax
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import qsam_jax as qs
from qsam_jax.cli import _map, _spec

BOUNDED = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

NOT_NUMBERS = st.sampled_from(["73", "", None, True, [1.0, "x"], {"value": 1.0}])
NOT_NUMBERS_BUT_NONE = NOT_NUMBERS.filter(lambda v: v is not None)  # for parameters where None means a default
NOT_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
HUGE = st.floats(min_value=1e12, max_value=1e300)


def not_positive():
    return st.floats(max_value=0.0, allow_nan=False, allow_infinity=False)


def negative():
    return st.floats(max_value=-1e-9, allow_nan=False, allow_infinity=False)


def outside(lower, upper, *, open_interval=False):
    """Finite values beyond [lower, upper] (or (lower, upper), whose bounds are refused too)."""
    return st.one_of(
        st.floats(max_value=lower, exclude_max=not open_interval, allow_nan=False, allow_infinity=False),
        st.floats(min_value=upper, exclude_min=not open_interval, allow_nan=False, allow_infinity=False),
    )


def bad(*strategies):
    return st.one_of(NOT_NUMBERS, NOT_FINITE, *strategies)


def assert_refused(call, name: str):
    """`call()` raises a ValueError/TypeError naming `name`; were it accepted, nothing may be NaN."""
    try:
        result = call()
    except (ValueError, TypeError) as error:
        assert name in str(error), f"the refusal does not name {name!r}: {error}"
        return
    finite = [np.all(np.isfinite(np.asarray(leaf))) for leaf in jax.tree.leaves(result)
              if np.issubdtype(np.asarray(leaf).dtype, np.inexact)]
    raise AssertionError(f"{name} was accepted (every result finite: {all(finite)}); it should be refused")


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def bell():
    return qs.aircraft.load("Bell206B")


# --- performance ------------------------------------------------------------------------------------

ACCEL_LIMIT = qs.performance.QUASI_STATIC_ACCEL_LIMIT_G * qs.units.GRAVITY_FT_S2  # 0.1 g, section 5.1.1
QUASI_STATIC = {
    "airspeed_ft_s": bad(not_positive(), HUGE),
    "gamma": bad(outside(-math.pi / 2, math.pi / 2, open_interval=True)),
    "accel_ft_s2": bad(outside(-ACCEL_LIMIT, ACCEL_LIMIT)),
    "flat_plate_area_ft2": st.one_of(NOT_NUMBERS_BUT_NONE, NOT_FINITE, negative()),
    "x_force_area_ft2": bad(negative()),
    "gamma_rate": bad(),
    "jerk_ft_s3": bad(outside(-0.1 * ACCEL_LIMIT, 0.1 * ACCEL_LIMIT)),
}


@pytest.mark.parametrize("name", QUASI_STATIC)
def test_quasi_static_refuses(ah1, name):
    @BOUNDED
    @given(value=QUASI_STATIC[name])
    def check(value):
        arguments = {"airspeed_ft_s": 123.0, "gamma": -0.1} | {name: value}
        assert_refused(lambda: qs.performance.quasi_static(ah1, **arguments), name)

    check()


@pytest.mark.parametrize("name", ["airspeed_ft_s", "gamma"])
def test_trim_refuses(bell, name):
    @BOUNDED
    @given(value=QUASI_STATIC[name])
    def check(value):
        arguments = {"airspeed_ft_s": 100.0, "gamma": -0.1} | {name: value}
        assert_refused(lambda: qs.performance.trim(bell, arguments["airspeed_ft_s"], arguments["gamma"]), name)

    check()


# --- trajectory -------------------------------------------------------------------------------------

APPROACH = {
    "gamma_deg": bad(st.floats(min_value=0.0, max_value=1e6), st.floats(max_value=-90.0, min_value=-1e6)),
    "airspeed_kt": bad(not_positive(), HUGE),
    "decel_g": bad(negative(), st.floats(min_value=0.1, exclude_min=True, max_value=1e6)),
    "final_airspeed_kt": bad(not_positive(), HUGE),
    "wind_kt": bad(st.floats(min_value=73.0, max_value=1e6)),  # a headwind that stops the held 73 kt airspeed
    "x_force_area_ft2": bad(negative()),
}


@pytest.mark.parametrize("name", APPROACH)
def test_approach_refuses(ah1, name):
    @BOUNDED
    @given(value=APPROACH[name])
    def check(value):
        arguments = {"gamma_deg": -6.0, "airspeed_kt": 93.0, "decel_g": 0.05, "final_airspeed_kt": 53.0}
        arguments |= {name: value}
        if name == "wind_kt":
            arguments |= {"decel_g": 0.0, "airspeed_kt": 73.0}
        assert_refused(lambda: qs.trajectory.approach(ah1, **arguments), name)

    check()


SEGMENT = {
    "gamma_deg": bad(outside(-30.0, 30.0)),
    "length_ft": st.one_of(NOT_NUMBERS_BUT_NONE, NOT_FINITE, not_positive()),  # None: found by build
    "decel_g": bad(outside(-0.1, 0.1)),
    "end_airspeed_kt": st.one_of(NOT_NUMBERS_BUT_NONE, NOT_FINITE, not_positive(), HUGE),
    "flat_plate_area_ft2": st.one_of(NOT_NUMBERS_BUT_NONE, NOT_FINITE, negative()),
}


@pytest.mark.parametrize("name", SEGMENT)
def test_build_refuses_a_segment_field(ah1, name):
    @BOUNDED
    @given(value=SEGMENT[name])
    def check(value):
        def fly():  # a non-number is refused by Segment (Segment.<name>), the rest by build (segments[0].<name>)
            segment = qs.trajectory.Segment(**({"gamma_deg": -6.0, "length_ft": 2000.0} | {name: value}))
            return qs.trajectory.build(ah1, [segment], end_airspeed_kt=73.0)

        assert_refused(fly, name)

    check()


# --- ground -----------------------------------------------------------------------------------------

PLANE = {
    "x_min_ft": bad(),
    "x_max_ft": bad(HUGE),
    "y_max_ft": bad(HUGE),
    "spacing_ft": bad(not_positive(), st.floats(min_value=1e-9, max_value=1e-3)),
    "z_ft": bad(),
}


@pytest.mark.parametrize("name", PLANE)
def test_observer_plane_refuses(name):
    @BOUNDED
    @given(value=PLANE[name])
    def check(value):
        assert_refused(lambda: qs.ground.ObserverPlane(**{name: value}), name)

    check()


@pytest.fixture(scope="module")
def small_case(ah1):
    """A one-level-segment trajectory, a 2 x 2 omnidirectional database and three observers."""
    psi, theta = np.arange(8) * (np.pi / 4), np.deg2rad(np.linspace(-90.0, 30.0, 5))
    db = qs.spheres.SphereDatabase.from_arrays(
        mu=np.array([0.1, 0.3]), alpha_tpp=np.array([-0.5, 0.5]), psi=psi, theta=theta,
        band_hz=np.array([1000.0]), spl_db=np.full((2, 2, 8, 5, 1), 100.0), radius_ft=500.0, aircraft=ah1,
    )
    traj = qs.trajectory.build(ah1, [qs.trajectory.Segment(0.0, 500.0)], end_z_ft=300.0, end_airspeed_kt=73.0)
    return db, traj, qs.ground.observers(np.array([[0.0, 0.0, 0.0], [100.0, 50.0, 0.0], [200.0, -50.0, 0.0]]))


MAP_NOISE = {
    "temperature_c": bad(outside(-60.0, 60.0)),
    "relative_humidity": bad(outside(0.0, 100.0)),
    "pressure_kpa": bad(not_positive()),
    "sound_speed_ft_s": bad(not_positive()),
    "n_time": st.one_of(NOT_NUMBERS_BUT_NONE, st.integers(max_value=1), st.floats(allow_nan=True)),  # None: none
    "weighting": st.one_of(st.text(max_size=4).filter(lambda s: s not in ("A", "Z")), st.integers()),
    "exposure": st.one_of(st.text(max_size=8).filter(lambda s: s not in qs.ground.EXPOSURES), st.none()),
}


@pytest.mark.parametrize("name", MAP_NOISE)
def test_map_noise_refuses(small_case, name):
    db, traj, obs = small_case

    @BOUNDED
    @given(value=MAP_NOISE[name])
    def check(value):
        assert_refused(lambda: qs.ground.map_noise(db, traj, obs, **{name: value}), name)

    check()


@pytest.mark.parametrize("position", ["db", "traj", "obs"])
@pytest.mark.parametrize("value", [None, "ah1.nc", 3.0])
def test_map_noise_refuses_what_is_not_its_inputs(small_case, position, value):
    arguments = dict(zip(("db", "traj", "obs"), small_case)) | {position: value}
    with pytest.raises(TypeError, match=position):
        qs.ground.map_noise(arguments["db"], arguments["traj"], arguments["obs"])


def test_observers_refuse_non_finite_positions():
    @BOUNDED  # (a bool among numbers is a number to NumPy's conversion of a list: 1.0)
    @given(value=st.one_of(NOT_FINITE, st.sampled_from(["73", "", None, [1.0, "x"]])), index=st.integers(0, 5))
    def check(value, index):
        xyz = np.zeros((2, 3), dtype=object)
        xyz.flat[index] = value
        assert_refused(lambda: qs.ground.observers(xyz.tolist()), "xyz")

    check()


# --- spheres ----------------------------------------------------------------------------------------

def test_sphere_build_refuses_a_bad_grid_before_any_sphere(ah1, tmp_path):
    grids = st.one_of(  # a bad value at either end of a two-point axis (a valid one is never drawn)
        st.tuples(st.just("mu"), bad(negative(), st.floats(min_value=1.0, max_value=1e300)).map(lambda v: [0.0, v])),
        st.tuples(st.just("alpha_tpp"), bad(outside(-math.pi / 2, 0.1, open_interval=True)).map(lambda v: [v, 0.1])),
    )

    @BOUNDED
    @given(axis_values=grids)
    def check(axis_values):
        axis, values = axis_values
        grid = {"mu": [0.1, 0.2], "alpha_tpp": [0.0, 0.1]} | {axis: values}
        assert_refused(lambda: qs.spheres.build(ah1, path=tmp_path / "db.nc", progress=False, **grid), axis)
        assert not (tmp_path / "db.nc.parts").exists()

    check()


def test_database_selection_refuses_states_off_its_grid(small_case):
    db = small_case[0]

    states = st.one_of(  # the grid: mu 0.1-0.3, alpha_TPP -0.5..0.5 rad
        st.tuples(st.just("mu"), bad(outside(0.1, 0.3))),
        st.tuples(st.just("alpha_tpp"), bad(outside(-0.5, 0.5))),
    )

    @BOUNDED
    @given(axis_value=states)
    def check(axis_value):
        axis, value = axis_value
        state = {"mu": 0.2, "alpha_tpp": 0.0} | {axis: value}
        assert_refused(lambda: db.select(**state), axis)

    check()


# --- the command line's spec loader -----------------------------------------------------------------

TOML_BAD = st.sampled_from(['"73"', "nan", "inf", "-inf", "-1.0", "1e300", "true", "[1.0]", "{ a = 1 }"])
SPEC = """aircraft = "AH-1"
end_airspeed_kt = {end_airspeed_kt}
wind_kt = {wind_kt}

[[segment]]
gamma_deg = {gamma_deg}
length_ft = {length_ft}
decel_g = {decel_g}
"""
SPEC_VALID = {"end_airspeed_kt": "73.0", "wind_kt": "0.0", "gamma_deg": "-6.0", "length_ft": "3000.0", "decel_g": "0.0"}
SPEC_REFUSED = {  # which bad TOML values each key must refuse (1e300 is a valid length, -1 a valid wind...)
    "end_airspeed_kt": ['"73"', "nan", "inf", "-inf", "-1.0", "1e300", "true", "[1.0]", "{ a = 1 }"],
    "wind_kt": ['"73"', "nan", "inf", "-inf", "1e300", "true", "[1.0]", "{ a = 1 }"],
    "gamma_deg": ['"73"', "nan", "inf", "-inf", "1e300", "true", "[1.0]", "{ a = 1 }"],
    "length_ft": ['"73"', "nan", "inf", "-inf", "-1.0", "true", "[1.0]", "{ a = 1 }"],
    "decel_g": ['"73"', "nan", "inf", "-inf", "-1.0", "1e300", "true", "[1.0]", "{ a = 1 }"],
}


@pytest.mark.parametrize("name", SPEC_REFUSED)
def test_the_spec_loader_refuses_naming_the_key(tmp_path, name):
    @BOUNDED
    @given(value=st.sampled_from(SPEC_REFUSED[name]))
    def check(value):
        path = tmp_path / "spec.toml"
        path.write_text(SPEC.format(**(SPEC_VALID | {name: value})))
        for read in (_spec.build_from_spec, _map.read_map_spec):
            with pytest.raises(ValueError, match=name):
                spec = read(path)
                if read is _map.read_map_spec:  # a map spec builds its trajectory when it is run
                    qs.trajectory.build(spec.aircraft, spec.segments, **spec.options)

    check()
