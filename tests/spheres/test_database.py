"""`SphereDatabase.from_arrays`, its metadata and checksum, and the netCDF file (save, load, plain xarray)."""

import hashlib
import json

import numpy as np
import pytest
import xarray as xr

import qsam_jax as qs
from qsam_jax import units
from qsam_jax.spheres import SCHEMA_VERSION, SphereDatabase, load

MU = np.array([0.12, 0.16, 0.21])
ALPHA = np.deg2rad([-2.0, 0.0, 3.0])
PSI = np.deg2rad(np.arange(0.0, 360.0, 60.0))
THETA = np.deg2rad([-90.0, -45.0, 0.0, 30.0])
BANDS = np.array([50.0, 100.0])
SHAPE = (MU.size, ALPHA.size, PSI.size, THETA.size, BANDS.size)


def arrays(**changes):
    spl = 80.0 + np.random.default_rng(7).random(SHAPE)
    return {
        "mu": MU,
        "alpha_tpp": ALPHA,
        "psi": PSI,
        "theta": THETA,
        "band_hz": BANDS,
        "spl_db": spl,
        "radius_ft": 550.0,
        **changes,
    }


@pytest.fixture(scope="module")
def ah1():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="module")
def db(ah1):
    complete = np.ones(SHAPE[:2], dtype=bool)
    complete[2, 1] = False
    return SphereDatabase.from_arrays(**arrays(), aircraft=ah1, model={"wake_revolutions": 4}, complete=complete)


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"mu": MU[::-1]}, "mu must be strictly ascending"),
        ({"mu": MU - 0.5}, "mu"),
        ({"alpha_tpp": ALPHA[[0, 2, 1]]}, "alpha_tpp must be strictly ascending"),
        ({"psi": np.deg2rad([0.0, 60.0, 120.0, 180.0, 240.0, 290.0])}, "psi must be uniform"),
        ({"psi": PSI + np.pi}, "psi"),  # past 2 pi
        ({"theta": np.deg2rad([-90.0, -45.0, 0.0, 45.0])}, "theta"),  # above +30 deg
        ({"theta": np.deg2rad([0.0])}, "theta"),
        ({"band_hz": np.array([0.0, 100.0])}, "band_hz"),
        ({"radius_ft": -1.0}, "radius_ft"),
        ({"radius_ft": np.ones(2)}, "radius_ft"),
        ({"spl_db": np.zeros(SHAPE[:-1])}, "spl_db must have shape"),
        ({"spl_db": np.where(np.arange(SHAPE[-1]) == 1, np.inf, 80.0) * np.ones(SHAPE)}, "spl_db"),
        ({"complete": np.ones((2, 2), dtype=bool)}, "complete"),
        ({"model": {"solver": object()}}, "model"),
        ({"aircraft": "AH-1"}, "aircraft"),
    ],
)
def test_from_arrays_refuses_bad_input_by_name(changes, match):
    with pytest.raises(ValueError, match=match):
        SphereDatabase.from_arrays(**arrays(**changes))


def test_the_seeds_angle_ends_given_in_degrees_are_accepted():
    theta = units.deg_to_rad(np.arange(-90.0, 31.0, 5.0))
    psi = units.deg_to_rad(np.arange(0.0, 360.0, 5.0)).astype(np.float32)
    db = SphereDatabase.from_arrays(**arrays(psi=psi, theta=theta, spl_db=np.zeros((*SHAPE[:2], 72, 25, 2))))
    assert db.spl_db.shape == (*SHAPE[:2], 72, 25, 2)


def test_the_aircraft_gives_k_d_c_t_m_h_and_its_sourced_values(db, ah1):
    # k_d = rho (Omega R)^2 f / (2 W): D/W = k_d mu^2 in eq 5.1; AH-1 (Table 5.1): 0.877.
    k_d = units.AIR_DENSITY_SLUG_FT3 * float(ah1.tip_speed_ft_s) ** 2 * 14.0 / (2 * 10600.0)
    np.testing.assert_allclose(float(db.drag_coefficient), k_d, rtol=1e-14)
    np.testing.assert_allclose(float(db.thrust_coefficient), float(ah1.thrust_coefficient()), rtol=1e-14)
    np.testing.assert_allclose(float(db.hover_tip_mach), 0.664, atol=5e-4)  # Table 5.1: M_HT = 0.664
    document = json.loads(db.aircraft_json)
    assert db.aircraft_name == document["name"] == "AH-1"
    assert document["radius_ft"] == 22.0 and "Table 5.1" in document["sources"]["radius_ft"]
    assert json.loads(db.model_json) == {"wake_revolutions": 4}
    assert db.schema_version == 1  # a (mu, alpha_TPP) database keeps the first file layout


def test_without_an_aircraft_the_rotor_constants_are_unknown():
    db = SphereDatabase.from_arrays(**arrays())
    assert np.isnan(float(db.drag_coefficient)) and np.isnan(float(db.thrust_coefficient))
    assert db.aircraft_name == "" and db.aircraft_json == "{}" and db.model_json == "{}"
    assert np.all(db.complete)
    measured = SphereDatabase.from_arrays(**arrays(), drag_coefficient=0.9, thrust_coefficient=0.005)
    assert float(measured.drag_coefficient) == 0.9 and float(measured.thrust_coefficient) == 0.005


def test_missing_spheres_hold_nan_whatever_was_given_there(db):
    assert np.all(np.isnan(db.spl_db[2, 1])) and np.all(np.isfinite(db.spl_db[0, 0]))
    junk = arrays()
    junk["spl_db"][2, 1] = -5.0
    again = SphereDatabase.from_arrays(
        **junk, aircraft=qs.aircraft.load("AH-1"), model={"wake_revolutions": 4}, complete=np.asarray(db.complete)
    )
    assert again.checksum == db.checksum
    assert np.isnan(np.asarray(db.average_power_db())[2, 1])


def test_the_checksum_follows_the_values_not_their_dtype(db):
    values = arrays(spl_db=np.round(arrays()["spl_db"], 3).astype(np.float32))
    as32 = SphereDatabase.from_arrays(**{k: np.asarray(v, np.float32) for k, v in values.items()})
    as64 = SphereDatabase.from_arrays(**{k: np.asarray(v, np.float32).astype(np.float64) for k, v in values.items()})
    assert as32.spl_db.dtype == np.float32 and as64.spl_db.dtype == np.float64
    assert as32.checksum == as64.checksum
    nudged = values["spl_db"].copy()
    nudged[1, 1, 1, 1, 1] = np.nextafter(nudged[1, 1, 1, 1, 1], np.float32(200.0))
    assert SphereDatabase.from_arrays(**{**values, "spl_db": nudged}).checksum != as32.checksum
    assert len(db.checksum) == 64


# --- the file ---------------------------------------------------------------------------------


def test_save_and_load_round_trip_bit_for_bit(db, tmp_path):
    path = db.save(tmp_path / "db.nc")
    loaded = load(path)
    for name in (
        "mu",
        "alpha_tpp",
        "psi",
        "theta",
        "band_hz",
        "spl_db",
        "complete",
        "radius_ft",
        "drag_coefficient",
        "thrust_coefficient",
        "hover_tip_mach",
    ):
        original, read = np.asarray(getattr(db, name)), np.asarray(getattr(loaded, name))
        assert read.dtype == original.dtype and read.tobytes() == original.tobytes(), name
    for name in ("aircraft_name", "aircraft_json", "model_json", "schema_version"):
        assert getattr(loaded, name) == getattr(db, name)
    assert loaded.checksum == db.checksum
    assert [p.name for p in tmp_path.iterdir()] == ["db.nc"]  # no temporary file left


def test_plain_xarray_reads_the_file_with_units_and_names(db, tmp_path):
    db.save(tmp_path / "db.nc")
    with xr.open_dataset(tmp_path / "db.nc") as dataset:
        spl = dataset["spl_db"]
        assert spl.dims == ("mu", "alpha_tpp", "psi", "theta", "band_hz")
        assert spl.attrs["units"] == "dB" and "20 uPa" in spl.attrs["long_name"]
        assert dataset["alpha_tpp"].attrs["units"] == "rad" and dataset["band_hz"].attrs["units"] == "Hz"
        assert float(dataset["radius_ft"]) == 550.0 and dataset["radius_ft"].attrs["units"] == "ft"
        assert dataset["complete"].dtype == bool and not bool(dataset["complete"][2, 1])
        np.testing.assert_array_equal(dataset["theta"], THETA)
        np.testing.assert_allclose(spl.sel(mu=0.16, band_hz=100.0).isel(alpha_tpp=0), db.spl_db[1, 0, :, :, 1])
        assert dataset.attrs["checksum"] == db.checksum and dataset.attrs["schema_version"] == 1
        assert json.loads(dataset.attrs["aircraft_json"])["name"] == "AH-1"


def test_an_edited_dataset_makes_a_database(db):
    subset = SphereDatabase.from_dataset(db.to_dataset().isel(mu=[0, 1]))
    assert subset.spl_db.shape == (2, *SHAPE[1:])
    np.testing.assert_array_equal(subset.spl_db, db.spl_db[:2])


def test_a_tampered_value_is_detected_as_corruption(db, tmp_path):
    dataset = db.to_dataset()
    dataset["spl_db"][0, 0, 0, 0, 0] += 0.1  # the attributes, checksum included, are kept
    dataset.to_netcdf(tmp_path / "tampered.nc")
    with pytest.raises(ValueError, match="corrupt"):
        load(tmp_path / "tampered.nc")


def test_a_flipped_bit_in_the_file_is_detected_as_corruption(db, tmp_path):
    path = db.save(tmp_path / "db.nc")
    content = bytearray(path.read_bytes())
    stored = np.asarray(db.spl_db[0, 0, 0]).tobytes()  # contiguous in the file's spl_db variable
    at = content.find(stored)
    assert at > 0
    content[at + 3] ^= 0x01
    path.write_bytes(bytes(content))
    with pytest.raises(ValueError, match="corrupt"):
        load(path)


def test_other_schema_versions_other_files_and_missing_files_are_refused(db, tmp_path):
    dataset = db.to_dataset()
    dataset.attrs["schema_version"] = SCHEMA_VERSION + 1
    dataset.to_netcdf(tmp_path / "future.nc")
    with pytest.raises(ValueError, match=f"schema_version {SCHEMA_VERSION + 1}"):
        load(tmp_path / "future.nc")
    xr.Dataset({"x": ("i", np.arange(3.0))}).to_netcdf(tmp_path / "other.nc")
    with pytest.raises(ValueError, match="not a qsam_jax sphere database"):
        load(tmp_path / "other.nc")
    (tmp_path / "text.nc").write_text("not netCDF")
    with pytest.raises(ValueError, match="not a readable netCDF file"):
        load(tmp_path / "text.nc")
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "absent.nc")


def test_the_files_comment_tells_how_to_recompute_its_checksum_without_this_library(db, tmp_path):
    db.save(tmp_path / "db.nc")
    with xr.open_dataset(tmp_path / "db.nc") as dataset:
        digest = hashlib.sha256()
        for name in ("mu", "alpha_tpp", "psi", "theta", "band_hz", "spl_db", "complete", "radius_ft",
                     "drag_coefficient", "thrust_coefficient", "hover_tip_mach"):  # fmt: skip
            values = np.asarray(dataset[name].values, dtype="<f8")
            digest.update(f"{name}{values.shape}\0".encode() + np.where(np.isnan(values), np.nan, values).tobytes())
        for name in ("aircraft_name", "aircraft_json", "model_json", "schema_version"):
            digest.update(f"{name}\0{dataset.attrs[name]}\0".encode())
        assert "sha256" in dataset.attrs["comment"]
        assert digest.hexdigest() == dataset.attrs["checksum"]


# --- C_T and M_H axes -------------------------------------------------------------------------

C_T = np.array([0.0045, 0.0055])
M_H = np.array([0.60, 0.64, 0.68])


@pytest.fixture(scope="module")
def rotor_db(ah1):
    spl = 80.0 + np.random.default_rng(8).random((*SHAPE[:2], C_T.size, M_H.size, *SHAPE[2:]))
    complete = np.ones((*SHAPE[:2], C_T.size, M_H.size), dtype=bool)
    complete[1, 2, 0, 1] = False
    return SphereDatabase.from_arrays(
        **arrays(spl_db=spl), aircraft=ah1, complete=complete, thrust_coefficient=C_T, hover_tip_mach=M_H
    )


def test_a_database_with_c_t_and_m_h_axes_round_trips_through_its_file(rotor_db, tmp_path):
    assert rotor_db.axes == ("mu", "alpha_tpp", "thrust_coefficient", "hover_tip_mach")
    assert rotor_db.schema_version == 2
    path = rotor_db.save(tmp_path / "rotor.nc")
    loaded = load(path)
    for name in ("mu", "alpha_tpp", "thrust_coefficient", "hover_tip_mach", "spl_db", "complete", "drag_coefficient"):
        original, read = np.asarray(getattr(rotor_db, name)), np.asarray(getattr(loaded, name))
        assert read.shape == original.shape and read.tobytes() == original.tobytes(), name
    assert loaded.checksum == rotor_db.checksum and loaded.schema_version == 2
    with xr.open_dataset(path) as dataset:  # what a user of plain xarray sees
        assert dataset["spl_db"].dims == ("mu", "alpha_tpp", "thrust_coefficient", "hover_tip_mach", "psi", "theta",
                                          "band_hz")  # fmt: skip
        np.testing.assert_array_equal(dataset["thrust_coefficient"], C_T)
        assert "grid axis" in dataset["hover_tip_mach"].attrs["long_name"]
        at_node = SphereDatabase.from_dataset(dataset.sel(thrust_coefficient=C_T[1]))  # a scalar: no C_T axis
    assert at_node.axes == ("mu", "alpha_tpp", "hover_tip_mach")
    np.testing.assert_array_equal(at_node.spl_db, rotor_db.spl_db[:, :, 1])
    np.testing.assert_allclose(rotor_db.at(thrust_coefficient=C_T[1]).spl_db, at_node.spl_db, rtol=1e-13)


def test_an_axis_of_one_value_is_the_database_made_at_that_value(db, ah1):
    spl = np.asarray(db.spl_db)[:, :, None]  # a C_T axis of length 1
    c_t = float(db.thrust_coefficient)
    one = SphereDatabase.from_arrays(
        **arrays(spl_db=spl), aircraft=ah1, model={"wake_revolutions": 4}, complete=np.asarray(db.complete)[:, :, None],
        thrust_coefficient=[c_t],
    )  # fmt: skip
    assert one.axes == ("mu", "alpha_tpp") and one.thrust_coefficient.ndim == 0
    assert one.checksum == db.checksum and one.schema_version == 1


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"thrust_coefficient": C_T[::-1]}, "thrust_coefficient must be strictly ascending"),
        ({"thrust_coefficient": np.array([0.0, 0.005])}, r"thrust_coefficient = 0\.0 is outside the valid range \(0"),
        ({"hover_tip_mach": np.array([0.6, 1.0, 1.1])}, r"hover_tip_mach = .* is outside the valid range \(0, 1\)"),
        ({"hover_tip_mach": np.ones((2, 2))}, "hover_tip_mach must be a scalar or a 1-D grid axis"),
        ({}, r"spl_db must have shape \(n_mu, n_alpha, n_ct, n_psi, n_theta, n_band\)"),
    ],
)
def test_bad_c_t_and_m_h_axes_are_refused_by_name(changes, match):
    with pytest.raises(ValueError, match=match):
        SphereDatabase.from_arrays(**arrays(), **{"thrust_coefficient": C_T, **changes})
