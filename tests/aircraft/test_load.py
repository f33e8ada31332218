"""The built-in aircraft are the dissertation's tables; bad aircraft files are refused.

Table, section and equation numbers are those of the seed, reference/qsam-dissertation.txt.
Derived quantities use its definitions and constants: M_H = Omega R / a0 and
C_T = W / (rho pi R^2 (Omega R)^2) (eq 2.22, 5.1 with T = W), a0 = 1125 ft/s,
rho = 0.002378 slug/ft^3. Unit factors are written out from their definitions (1 ft = 0.3048
m, 1 lbf = 4.4482216152605 N = 0.45359237 kgf) rather than taken from `qsam_jax.units`.
"""

import importlib.resources
import json
import math
import re
import tomllib

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from qsam_jax import aircraft
from qsam_jax.aircraft import AircraftDataError, Rotorcraft

A0_FT_S = 1125.0
RHO_SLUG_FT3 = 0.002378
FIELDS = (
    "n_blades",
    "radius_ft",
    "chord_ft",
    "rotor_speed_rad_s",
    "weight_lb",
    "flat_plate_area_ft2",
    "effective_inflow_k",
)


def _rad_s(rpm):
    return rpm * 2.0 * math.pi / 60.0


def _thrust_coefficient(weight_lb, radius_ft, rpm):
    """C_T = W / (rho pi R^2 (Omega R)^2), the seed's closed form (eq 2.22 with T = W)."""
    tip_speed = _rad_s(rpm) * radius_ft
    return weight_lb / (RHO_SLUG_FT3 * math.pi * radius_ft**2 * tip_speed**2)


def _significant(x, digits):
    """`x` rounded to `digits` significant figures, as the tables print their values."""
    return float(f"{float(x):.{digits}g}")


def _values(ac: Rotorcraft) -> dict[str, float]:
    return {field: float(getattr(ac, field)) for field in FIELDS}


# --- writing test files ---------------------------------------------------------------------


def _built_in_document(name):
    resource = importlib.resources.files("qsam_jax") / "data" / "aircraft" / f"{name}.toml"
    return tomllib.loads(resource.read_text(encoding="utf-8"))


def _toml_value(value):
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # JSON string escapes are valid TOML basic-string escapes
    return repr(value)  # int or float; TOML spells inf and nan as Python's repr does


def _dumps(document):
    """Just enough TOML for these tests: top-level keys, then one level of sections."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in document.items() if not isinstance(v, dict)]
    for section, table in document.items():
        if isinstance(table, dict):
            lines.append(f"[{section}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


@pytest.fixture
def write(tmp_path):
    """write(document or text, name) -> path of a TOML file holding it."""

    def _write(document, name="aircraft.toml"):
        path = tmp_path / name
        path.write_text(document if isinstance(document, str) else _dumps(document))
        return path

    return _write


def _set(key_path, value):
    def mutate(document):
        *parents, last = key_path.split(".")
        for key in parents:
            document = document[key]
        document[last] = value

    return mutate


def _delete(key_path):
    def mutate(document):
        *parents, last = key_path.split(".")
        for key in parents:
            document = document[key]
        del document[last]

    return mutate


# --- names ----------------------------------------------------------------------------------


def test_the_built_in_aircraft_are_the_three_of_the_dissertation():
    assert aircraft.available() == ("AH-1", "Bell206B", "UH-60")


@pytest.mark.parametrize(
    "alias, name",
    [
        ("AH-1", "AH-1"),
        ("AH1", "AH-1"),
        ("ah-1", "AH-1"),
        ("Bell206B", "Bell206B"),
        ("Bell 206B", "Bell206B"),
        ("bell206b", "Bell206B"),
        ("BELL-206B", "Bell206B"),
        ("UH-60", "UH-60"),
        ("UH60", "UH-60"),
        ("uh 60", "UH-60"),
    ],
)
def test_names_ignore_case_spaces_and_hyphens(alias, name):
    assert aircraft.load(alias).name == name


def test_an_unknown_name_lists_the_built_in_aircraft():
    with pytest.raises(AircraftDataError, match=re.escape("'AH-1', 'Bell206B', 'UH-60'")):
        aircraft.load("Bell 47")


def test_an_unknown_name_is_a_value_error():
    with pytest.raises(ValueError, match="unknown aircraft 'Bell 47'"):
        aircraft.load("Bell 47")


def test_a_missing_file_is_reported_as_such(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.toml"):
        aircraft.load(tmp_path / "nowhere.toml")


def test_neither_a_name_nor_a_path_is_a_type_error():
    with pytest.raises(TypeError, match="name or a path"):
        aircraft.load(22.0)


# --- AH-1, Table 5.1 ------------------------------------------------------------------------


def test_ah1_is_table_5_1():
    """Table 5.1, "AH-1 Helicopter Parameters":

        Number of Blades        N     2
        Blade Radius            R     22 ft
        Blade Chord             c     2.2 ft
        Angular Rotation        Omega 324.35 RPM
        Equiv. Flat Plate Area  f     14 ft^2
        Helicopter Weight       W     10,600 lb

    and section 5.1.3: "Using a nominal value of 0.6 for the induced inflow factor k".
    """
    assert _values(aircraft.load("AH-1")) == pytest.approx(
        {
            "n_blades": 2,
            "radius_ft": 22.0,
            "chord_ft": 2.2,
            "rotor_speed_rad_s": _rad_s(324.35),
            "weight_lb": 10600.0,
            "flat_plate_area_ft2": 14.0,
            "effective_inflow_k": 0.6,
        },
        rel=1e-15,
    )


def test_ah1_hover_tip_mach_number_is_the_tables_0_664():
    # Table 5.1: "Hover-Tip Mach Number M_HT 0.664". Omega R / a0 = 33.966 * 22 / 1125.
    ac = aircraft.load("AH-1")
    assert float(ac.hover_tip_mach()) == pytest.approx(_rad_s(324.35) * 22.0 / A0_FT_S, rel=1e-14)
    assert _significant(ac.hover_tip_mach(), 3) == 0.664


def test_ah1_thrust_coefficient_from_the_tables_own_data_is_0_00525_not_the_stated_0_0054():
    # Table 5.1 states "Thrust Coefficient C_T 0.0054", but its own W = 10,600 lb, R = 22 ft
    # and Omega = 324.35 RPM with the seed's rho = 0.002378 slug/ft^3 give
    # C_T = W / (rho pi R^2 (Omega R)^2) = 0.005250, 2.8 % lower. (0.0054 would need, e.g.,
    # W = 10,900 lb, or rho = 0.00231 slug/ft^3, about the standard density at 1,000 ft.)
    # The data are kept as tabulated and the discrepancy recorded here, not tuned away.
    ac = aircraft.load("AH-1")
    closed_form = _thrust_coefficient(10600.0, 22.0, 324.35)
    assert float(ac.thrust_coefficient()) == pytest.approx(closed_form, rel=1e-14)
    assert _significant(ac.thrust_coefficient(), 3) == 0.00525
    assert aircraft.reported("AH-1")["thrust_coefficient"].value == 0.0054
    assert float(ac.thrust_coefficient()) / 0.0054 == pytest.approx(0.972, abs=1e-3)


# --- Bell 206B, Table A.1 -------------------------------------------------------------------


def test_bell206b_is_table_a_1():
    """Table A.1, "Bell206-B Operational Parameters":

        Gross Weight              GW   3200 lb (2400-3200)
        Main Rotor RPM            RPM  394 RPM
        Main Rotor Radius         R    16.65 feet
        No. of Blades             N_b  2
        Effective flat-plate area f_o  6.5 feet^2

    section 2.2.3: "a value of k1=0.7 gives reasonable correlation"; and the blade chord,
    which the dissertation does not give: 13 in (a published Bell 206 figure, see the file).
    """
    assert _values(aircraft.load("Bell206B")) == pytest.approx(
        {
            "n_blades": 2,
            "radius_ft": 16.65,
            "chord_ft": 13.0 / 12.0,
            "rotor_speed_rad_s": _rad_s(394.0),
            "weight_lb": 3200.0,
            "flat_plate_area_ft2": 6.5,
            "effective_inflow_k": 0.7,
        },
        rel=1e-15,
    )


def test_bell206b_weight_coefficient_is_the_tables_0_0033():
    # Table A.1: "Gross Weight Coefficient C_w 0.0033" (two significant figures); the closed
    # form gives 0.003274.
    ac = aircraft.load("Bell206B")
    closed_form = _thrust_coefficient(3200.0, 16.65, 394.0)
    assert float(ac.thrust_coefficient()) == pytest.approx(closed_form, rel=1e-14)
    assert _significant(ac.thrust_coefficient(), 2) == 0.0033


def test_bell206b_rotor_speed_tip_speed_and_period_are_the_tables():
    # Table A.1: "Omega 41.3 rad/sec", "Omega R 688 fps", "T 0.15 sec".
    ac = aircraft.load("Bell206B")
    assert round(float(ac.rotor_speed_rad_s), 1) == 41.3
    assert round(float(ac.revolution_period_s), 2) == 0.15
    # 394 RPM x 16.65 ft is 686.97 ft/s, which rounds to 687, not the stated 688: the table
    # multiplied its rounded 41.3 rad/s by R (41.3 x 16.65 = 687.6). Within 0.15 % of 688.
    assert float(ac.tip_speed_ft_s) == pytest.approx(_rad_s(394.0) * 16.65, rel=1e-14)
    assert round(float(ac.tip_speed_ft_s)) == 687
    assert round(41.3 * 16.65) == 688
    assert float(ac.tip_speed_ft_s) == pytest.approx(688.0, rel=1.5e-3)


# --- UH-60, Table 4.1 -----------------------------------------------------------------------


def test_uh60_is_table_4_1():
    """Table 4.1, "Relevant design and operational parameters for the UH-60 model":

        Gross Weight                  GW   14262 Lb
        Main rotor RPM                RPM  258 RPM
        Main rotor Radius             R    26.83 Feet
        Number of Blades              N_b  4
        Equivalent flat plate area    f_x  37 feet^2

    and two values the dissertation does not give: the chord, 1.73 ft (Howlett, NASA
    CR-166309, the GenHel model of the UH-60A), and k, assumed 0.6 as for the AH-1.
    """
    assert _values(aircraft.load("UH-60")) == pytest.approx(
        {
            "n_blades": 4,
            "radius_ft": 26.83,
            "chord_ft": 1.73,
            "rotor_speed_rad_s": _rad_s(258.0),
            "weight_lb": 14262.0,
            "flat_plate_area_ft2": 37.0,
            "effective_inflow_k": 0.6,
        },
        rel=1e-15,
    )


def test_uh60_weight_coefficient_is_the_tables_0_00505():
    # Table 4.1: "Gross Weight Coefficient C_w 0.00505"; the closed form gives 0.005047.
    ac = aircraft.load("UH-60")
    closed_form = _thrust_coefficient(14262.0, 26.83, 258.0)
    assert float(ac.thrust_coefficient()) == pytest.approx(closed_form, rel=1e-14)
    assert _significant(ac.thrust_coefficient(), 3) == 0.00505


def test_uh60_rotor_speed_tip_speed_and_period_are_the_tables():
    # Table 4.1: "Omega 27 rad/sec", "Omega R 724 feet/sec", "T 0.23 Sec".
    ac = aircraft.load("UH-60")
    assert round(float(ac.rotor_speed_rad_s)) == 27
    assert round(float(ac.revolution_period_s), 2) == 0.23
    # 258 RPM x 26.83 ft is 724.88 ft/s, which rounds to 725, not the stated 724: the table
    # multiplied its rounded 27 rad/s by R (27 x 26.83 = 724.4). Within 0.15 % of 724.
    assert float(ac.tip_speed_ft_s) == pytest.approx(_rad_s(258.0) * 26.83, rel=1e-14)
    assert round(float(ac.tip_speed_ft_s)) == 725
    assert round(27 * 26.83) == 724
    assert float(ac.tip_speed_ft_s) == pytest.approx(724.0, rel=1.5e-3)


# --- what every built-in file records -------------------------------------------------------


@pytest.mark.parametrize("name", ["AH-1", "Bell206B", "UH-60"])
def test_every_value_records_its_source(name):
    ac = aircraft.load(name)
    assert [field for field, _ in ac.sources] == list(FIELDS)
    table = {"AH-1": "Table 5.1", "Bell206B": "Table A.1", "UH-60": "Table 4.1"}[name]
    for field in ("n_blades", "radius_ft", "rotor_speed_rad_s", "weight_lb"):
        assert table in ac.source_of(field)


def test_values_not_in_the_dissertation_say_so():
    assert "NASA CR-166309" in aircraft.load("UH-60").source_of("chord_ft")
    assert "assumption" in aircraft.load("UH-60").source_of("effective_inflow_k")
    assert "dissertation gives none" in aircraft.load("Bell206B").source_of("chord_ft")
    assert "Section 2.2.3" in aircraft.load("Bell206B").source_of("effective_inflow_k")
    assert "Section 5.1.3" in aircraft.load("AH-1").source_of("effective_inflow_k")


def test_a_source_keeps_the_value_and_unit_as_given():
    assert aircraft.load("AH-1").source_of("rotor_speed_rad_s").startswith("324.35 rpm: Table 5.1")
    assert aircraft.load("Bell206B").source_of("chord_ft").startswith("13.0 in: ")


def test_reported_values_are_the_tables_in_the_seeds_units():
    assert {k: v.value for k, v in aircraft.reported("AH-1").items()} == {
        "hover_tip_mach": 0.664,
        "thrust_coefficient": 0.0054,
    }
    bell = aircraft.reported("Bell206B")
    assert (bell["rotor_speed"].value, bell["rotor_speed"].unit) == (41.3, "rad/s")
    assert (bell["tip_speed"].value, bell["tip_speed"].unit) == (688.0, "ft/s")
    uh60 = aircraft.reported("UH-60")
    assert (uh60["weight_coefficient"].value, uh60["revolution_period"].value) == (0.00505, 0.23)


# --- user files -----------------------------------------------------------------------------


def test_a_users_file_loads_from_a_path(write):
    document = _built_in_document("AH-1")
    document["name"] = "AH-1 light"
    document["airframe"]["weight"]["value"] = 9000.0
    path = write(document, "ah1_light.toml")
    for given in (path, str(path)):
        ac = aircraft.load(given)
        assert (ac.name, float(ac.weight_lb)) == ("AH-1 light", 9000.0)
        assert float(ac.radius_ft) == 22.0


def test_a_users_file_needs_no_reported_section(write):
    document = _built_in_document("AH-1")
    del document["reported"]
    assert aircraft.load(write(document)).name == "AH-1"
    assert aircraft.reported(write(document)) == {}


@pytest.mark.parametrize(
    "key_path, value, unit",
    [
        ("rotor.radius", 22.0 * 0.3048, "m"),
        ("rotor.radius", 22.0 * 12.0, "in"),
        ("rotor.chord", 2.2 * 12.0, "in"),
        ("rotor.chord", 2.2 * 0.3048, "m"),
        ("rotor.speed", 324.35 * math.pi / 30.0, "rad/s"),
        ("airframe.weight", 10600.0 * 4.4482216152605, "N"),
        ("airframe.weight", 10600.0 * 0.45359237, "kgf"),
        ("airframe.flat_plate_area", 14.0 * 0.3048**2, "m^2"),
    ],
)
def test_the_same_aircraft_in_other_units_is_the_same_aircraft(write, key_path, value, unit):
    document = _built_in_document("AH-1")
    _set(key_path, {"value": value, "unit": unit, "source": "Table 5.1, converted"})(document)
    assert _values(aircraft.load(write(document))) == pytest.approx(
        _values(aircraft.load("AH-1")), rel=1e-14
    )


@pytest.mark.parametrize(
    "key_path, value, field",
    [
        ("airframe.flat_plate_area.value", 0.0, "flat_plate_area_ft2"),  # a drag-free airframe
        ("bvi.effective_inflow_k.value", 2.0, "effective_inflow_k"),
        ("rotor.n_blades.value", 1, "n_blades"),
        ("rotor.n_blades.value", 12, "n_blades"),
    ],
)
def test_the_ends_of_the_valid_ranges_are_accepted(write, key_path, value, field):
    """An edge value loads as itself, and the rest of the aircraft is the built-in one."""
    document = _built_in_document("AH-1")
    _set(key_path, value)(document)
    ac, built_in = aircraft.load(write(document)), aircraft.load("AH-1")
    assert float(getattr(ac, field)) == value
    others = {k: v for k, v in _values(ac).items() if k != field}
    assert others == {k: v for k, v in _values(built_in).items() if k != field}


def test_a_file_that_is_not_toml_names_the_file_and_the_parse_error(write):
    path = write('name = "AH-1"\n[rotor\n', "broken.toml")
    with pytest.raises(AircraftDataError, match=r"broken\.toml: not a valid TOML file: .*line 2"):
        aircraft.load(path)


BAD_FILES = [
    # missing entries
    (_delete("name"), "the file is missing 'name'"),
    (_delete("airframe"), "the file is missing 'airframe'"),
    (_delete("rotor.chord"), "[rotor] is missing 'chord'"),
    (_delete("rotor.radius.unit"), "rotor.radius is missing 'unit'"),
    (_delete("airframe.weight.source"), "airframe.weight is missing 'source'"),
    # wrong types
    (_set("name", 1), "name must be a non-empty string, got 1"),
    (_set("airframe.weight.source", " "), "airframe.weight.source must be a non-empty string"),
    (_set("rotor.radius.note", 3), "rotor.radius.note must be a non-empty string, got 3"),
    (_set("rotor.radius.value", "22"), "rotor.radius.value must be a number, got str '22'"),
    (_set("airframe.weight.value", True), "airframe.weight.value must be a number, got bool"),
    (_set("rotor.n_blades.value", 2.5), "rotor.n_blades.value must be an integer, got 2.5"),
    (_set("rotor.radius", 22.0), "rotor.radius must be a table with 'value', 'unit' and 'source'"),
    (_set("bvi", 0.6), "[bvi] must be a table, got 0.6"),
    # unknown units
    (_set("rotor.radius.unit", "furlong"),
     "rotor.radius.unit = 'furlong' is not an accepted unit; accepted: 'ft', 'in', 'm'"),
    (_set("rotor.speed.unit", "Hz"),
     "rotor.speed.unit = 'Hz' is not an accepted unit; accepted: 'rad/s', 'rpm'"),
    (_set("airframe.weight.unit", "kg"),
     "airframe.weight.unit = 'kg' is not an accepted unit; accepted: 'lb', 'N', 'kgf'"),
    (_set("airframe.flat_plate_area.unit", "ft2"),
     "airframe.flat_plate_area.unit = 'ft2' is not an accepted unit"),
    (_set("bvi.effective_inflow_k.unit", 1),
     "bvi.effective_inflow_k.unit = 1 is not an accepted unit; accepted: '-'"),
    (_set("reported.hover_tip_mach.unit", "%"),
     "reported.hover_tip_mach.unit = '%' is not an accepted unit"),
    # out of range
    (_set("rotor.radius.value", -22.0),
     "rotor.radius = -22.0 ft is outside the valid range (0, inf) ft"),
    (_set("rotor.radius.value", math.nan), "rotor.radius = nan ft is outside the valid range"),
    (_set("rotor.chord.value", 0.0), "rotor.chord = 0.0 ft is outside the valid range (0, inf) ft"),
    (_set("rotor.speed.value", 0.0),
     "rotor.speed = 0.0 rad/s is outside the valid range (0, inf) rad/s"),
    (_set("airframe.weight.value", -1.0),
     "airframe.weight = -1.0 lb is outside the valid range (0, inf) lb"),
    (_set("airframe.weight.value", math.inf),
     "airframe.weight = inf lb is outside the valid range"),
    (_set("airframe.flat_plate_area.value", -1.0),
     "airframe.flat_plate_area = -1.0 ft^2 is outside the valid range [0, inf) ft^2"),
    (_set("bvi.effective_inflow_k.value", 0.0),
     "bvi.effective_inflow_k = 0.0 is outside the valid range (0, 2]"),
    (_set("bvi.effective_inflow_k.value", 2.5),
     "bvi.effective_inflow_k = 2.5 is outside the valid range (0, 2]"),
    (_set("rotor.n_blades.value", 0), "rotor.n_blades = 0.0 is outside the valid range [1, 12]"),
    (_set("rotor.n_blades.value", 13), "rotor.n_blades = 13.0 is outside the valid range [1, 12]"),
    (_set("reported.thrust_coefficient.value", -0.0054),
     "reported.thrust_coefficient = -0.0054 is outside"),
    # inconsistent rotor: a 30 ft chord on a 22 ft blade; 600 rpm puts the AH-1 tip at Mach 1.23
    (_set("rotor.chord.value", 30.0),
     "rotor.chord = 30 ft is not smaller than rotor.radius = 22 ft"),
    (_set("rotor.speed.value", 600.0),
     "hover tip Mach number rotor.speed * rotor.radius / 1125 ft/s = 1.228"),
    # unknown keys, so that typos are caught rather than silently ignored
    (_set("colour", "olive drab"), "the file has unknown key(s) 'colour'"),
    (_set("engine", {}), "the file has unknown key(s) 'engine'"),
    (_set("rotor.raduis", {"value": 22.0, "unit": "ft", "source": "x"}),
     "[rotor] has unknown key(s) 'raduis'"),
    (_set("rotor.radius.vaule", 22.0), "rotor.radius has unknown key(s) 'vaule'"),
    (_set("reported.tip_mach", {"value": 0.66, "unit": "-", "source": "x"}),
     "[reported] has unknown key(s) 'tip_mach'"),
]  # fmt: skip


@pytest.mark.parametrize("mutate, message", BAD_FILES, ids=[m for _, m in BAD_FILES])
def test_a_bad_file_is_refused_with_a_message_naming_the_file_and_entry(write, mutate, message):
    document = _built_in_document("AH-1")
    mutate(document)
    path = write(document, "bad.toml")
    with pytest.raises(AircraftDataError, match=re.escape(message)) as error:
        aircraft.load(path)
    assert str(error.value).startswith(f"{path}: ")
    assert isinstance(error.value, ValueError)


# --- Rotorcraft is a pytree -----------------------------------------------------------------


def test_derived_quantities_work_under_jit():
    ac = aircraft.load("AH-1")
    mach = jax.jit(lambda ac: ac.hover_tip_mach())(ac)
    assert float(mach) == pytest.approx(_rad_s(324.35) * 22.0 / A0_FT_S, rel=1e-14)


def test_thrust_coefficient_gradients_are_the_closed_forms():
    # C_T = W / (rho pi Omega^2 R^4): dC_T/dW = 1 / (rho A (Omega R)^2), dC_T/dR = -4 C_T / R,
    # dC_T/dOmega = -2 C_T / Omega, and no dependence on drag or k.
    ac = aircraft.load("AH-1")
    grads = jax.grad(lambda ac: ac.thrust_coefficient())(ac)
    ct = _thrust_coefficient(10600.0, 22.0, 324.35)
    tip_speed = _rad_s(324.35) * 22.0
    assert float(grads.weight_lb) == pytest.approx(
        1.0 / (RHO_SLUG_FT3 * math.pi * 22.0**2 * tip_speed**2), rel=1e-13
    )
    assert float(grads.radius_ft) == pytest.approx(-4.0 * ct / 22.0, rel=1e-13)
    assert float(grads.rotor_speed_rad_s) == pytest.approx(-2.0 * ct / _rad_s(324.35), rel=1e-13)
    assert float(grads.flat_plate_area_ft2) == 0.0
    assert float(grads.effective_inflow_k) == 0.0


def test_a_batch_of_weights_vmaps():
    ac = aircraft.load("Bell206B")
    weights = jnp.linspace(2400.0, 3200.0, 5)  # Table A.1's weight range

    def thrust_coefficient(weight):
        return eqx.tree_at(lambda ac: ac.weight_lb, ac, weight).thrust_coefficient()

    expected = [_thrust_coefficient(float(w), 16.65, 394.0) for w in weights]
    np.testing.assert_allclose(jax.vmap(thrust_coefficient)(weights), expected, rtol=1e-13)


# --- check_document: the layout other files of this kind (the trim parameters) are read with -----

SECTIONS = {
    "tail": {
        "arm": aircraft.Quantity("tail_arm_ft", aircraft.LENGTH, 0.0, 100.0),
        "area": aircraft.Quantity("tail_area_ft2", aircraft.AREA, 0.0, None, lower_inclusive=False),
        "count": aircraft.Quantity("n_tails", aircraft.DIMENSIONLESS, 1, 2, integer=True),
    }
}


def tail(arm=(300.0, "in"), area=(1.0, "m^2"), count=(1, "-")):
    entries = {"arm": arm, "area": area, "count": count}
    return {"tail": {key: {"value": v, "unit": u, "source": "test"} for key, (v, u) in entries.items()}}


def test_check_document_converts_each_quantity_to_its_base_unit():
    name, values = aircraft.check_document({"name": "X", "kind": "a", **tail()}, SECTIONS, required=("kind",))
    assert name == "X"
    assert values["tail_arm_ft"].value == pytest.approx(25.0, rel=1e-15)  # 300 in
    assert values["tail_area_ft2"].value == pytest.approx(1.0 / 0.3048**2, rel=1e-15)  # 1 m^2
    assert values["n_tails"].value == 1.0 and values["tail_arm_ft"].source == "300.0 in: test"


@pytest.mark.parametrize(
    "document, message",
    [
        ({"name": "X", **tail()}, "missing 'kind'"),
        ({"name": "X", "kind": "a", "colour": "red", **tail()}, "unknown key.*'colour'"),
        ({"name": "X", "kind": "a", **tail(arm=(101.0, "ft"))}, r"tail\.arm = 101.*\[0, 100\]"),
        ({"name": "X", "kind": "a", **tail(area=(1.0, "acre"))}, r"tail\.area\.unit = 'acre'"),
        ({"name": "X", "kind": "a", **tail(count=(1.5, "-"))}, r"tail\.count\.value must be an integer"),
        ({"name": "", "kind": "a", **tail()}, "name must be a non-empty string"),
    ],
)
def test_check_document_refuses_a_bad_document_naming_the_entry(document, message):
    with pytest.raises(AircraftDataError, match=message):
        aircraft.check_document(document, SECTIONS, required=("kind",))
