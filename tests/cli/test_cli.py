"""The `qsam` command line, run in-process through `main(argv)`."""

import json
import os
import re
import runpy
import sys

import numpy as np
import pytest
import xarray as xr

import qsam_jax as qs
from qsam_jax import units
from qsam_jax.cli import _files, _main, _spec, main

COMMANDS = ("state", "trajectory", "demo", "spheres", "map", "simulate")


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _table(text: str) -> list[dict[str, str]]:
    """Rows of `qsam state`'s table, keyed by header (headers hold single spaces, cells none)."""
    lines = text.strip().splitlines()[1:]  # the first line names the aircraft and form
    headers = re.split(r"\s{2,}", lines[0].strip())
    return [dict(zip(headers, line.split(), strict=True)) for line in lines[1:]]


# --- help and the command list -------------------------------------------------------------------


def test_top_level_help_lists_every_command(capsys):
    code, out, _ = _run(capsys, "--help")
    assert code == 0
    for command in COMMANDS:
        assert re.search(rf"^\s+{command}\s", out, re.MULTILINE), command


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(capsys, command):
    code, out, _ = _run(capsys, command, "--help")
    assert code == 0
    assert out.startswith(f"usage: qsam {command}")


def test_python_dash_m_runs_the_cli(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["qsam", "--version"])
    monkeypatch.setenv("XLA_FLAGS", "")  # the program's set-up must not leak into this test process
    with pytest.raises(SystemExit) as done:
        runpy.run_module("qsam_jax.cli", run_name="__main__")
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"qsam_jax {qs.__version__}"


# --- qsam state ----------------------------------------------------------------------------------


@pytest.mark.parametrize("gamma_deg, seed_alpha_deg", [("0", "-1.37"), ("-4", "2.63")])
def test_state_prints_the_seeds_alpha_tpp_at_73_kt(capsys, gamma_deg, seed_alpha_deg):
    code, out, err = _run(capsys, "state", "AH-1", "--airspeed-kt", "73", "--gamma-deg", gamma_deg)
    assert (code, err) == (0, "")
    (row,) = _table(out)
    assert row["alpha_TPP (deg)"] == seed_alpha_deg  # section 5.2.1
    assert row["mu"] == "0.1649"


def test_state_json_covers_every_combination_of_lists_and_ranges(capsys):
    code, out, _ = _run(
        capsys, "state", "AH-1", "--airspeed-kt", "60,73", "--gamma-deg=-6:0:4", "--decel-g", "0.05", "--json"
    )
    assert code == 0
    document = json.loads(out)
    states = document["states"]
    assert len(states) == 2 * 4
    ac = qs.aircraft.load("AH-1")
    airspeed_kt = np.array([s["airspeed_kt"] for s in states])
    gamma_deg = np.array([s["gamma_deg"] for s in states])
    np.testing.assert_allclose(sorted(set(gamma_deg)), [-6.0, -4.0, -2.0, 0.0])
    expected = qs.performance.quasi_static(
        ac, units.kt_to_ft_s(airspeed_kt), units.deg_to_rad(gamma_deg), accel_ft_s2=-0.05 * units.GRAVITY_FT_S2
    )
    np.testing.assert_allclose([s["alpha_tpp_deg"] for s in states], np.rad2deg(expected.alpha_tpp), rtol=1e-12)
    np.testing.assert_allclose([s["gamma_eff_deg"] for s in states], gamma_deg - np.rad2deg(0.05), rtol=1e-12)


@pytest.mark.parametrize(
    "argv, names",
    [
        (("state", "AH-1", "--airspeed-kt", "-5", "--gamma-deg", "0"), "--airspeed-kt"),
        (("state", "Chinook", "--airspeed-kt", "73", "--gamma-deg", "0"), "aircraft"),
        (("state", "AH-1", "--airspeed-kt", "73", "--gamma-deg", "-6", "--decel-g", "0.3"), "--decel-g"),
        (("state", "AH-1", "--airspeed-kt", "fast", "--gamma-deg", "0"), "--airspeed-kt"),
        (("state", "AH-1", "--gamma-deg", "0"), "--airspeed-kt"),
        (("trajectory", "AH-1", "--out", "control_points.txt"), "--out"),
        (("trajectory", "AH-1", "--decel-g", "0.3", "--out", "control_points.nc"), "--decel-g"),
        (("state", "AH-1", "--airspeed-kt", "73", "--gamma-deg", "0", "--bogus"), "--bogus"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_parameter(capsys, tmp_path, monkeypatch, argv, names):
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("qsam") and "error:" in err and names in err
    assert list(tmp_path.iterdir()) == []


# --- qsam trajectory -----------------------------------------------------------------------------


def test_trajectory_writes_the_approach_geometry(capsys, tmp_path):
    csv, netcdf = tmp_path / "approach.csv", tmp_path / "approach.nc"
    for path in (csv, netcdf):
        code, out, _ = _run(capsys, "trajectory", "AH-1", "--gamma-deg=-6", "--airspeed-kt", "73", "--out", str(path))
        assert code == 0 and str(path) in out
    assert sorted(tmp_path.iterdir()) == [csv, netcdf]  # no temporary files left behind

    points = np.genfromtxt(csv, delimiter=",", skip_header=2)
    header = csv.read_text().splitlines()[1].split(",")
    column = {name.split(" [")[0]: points[:, i] for i, name in enumerate(header)}
    np.testing.assert_allclose(column["z_ft"][0], 1000.0)  # level entry at 1000 ft (Fig. 5.8)
    revolution_ft = column["groundspeed_ft_s"][-1] * float(qs.aircraft.load("AH-1").revolution_period_s)
    assert -500.0 < column["x_ft"][-1] < -500.0 + revolution_ft  # last control point mid-revolution before the end
    np.testing.assert_allclose(np.diff(column["z_ft"][-3:]), np.diff(column["x_ft"][-3:]) * np.tan(np.deg2rad(6.0)))

    with xr.open_dataset(netcdf) as dataset:
        np.testing.assert_allclose(dataset["interface_x_ft"][-1], -500.0)  # ends 500 ft past x = 0 (section 5.1.4)
        np.testing.assert_allclose(dataset["interface_z_ft"][0], 1000.0)
        np.testing.assert_allclose(dataset["z_ft"], column["z_ft"], rtol=1e-12)


SPEC = _spec.EXAMPLE  # the example `qsam trajectory --help` shows: the Chapter-5 approach at 73 kt


def test_trajectory_from_toml_is_the_same_approach(capsys, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out_file = tmp_path / "from_spec.nc"
    assert _run(capsys, "trajectory", "--toml", str(spec), "--out", str(out_file))[0] == 0
    expected = qs.trajectory.approach(qs.aircraft.load("AH-1"), -6.0, 73.0)
    with xr.open_dataset(out_file) as dataset:
        np.testing.assert_allclose(dataset["x_ft"], expected.x_ft, rtol=1e-12)
        np.testing.assert_allclose(dataset["alpha_tpp"], expected.alpha_tpp, rtol=1e-12)


@pytest.mark.parametrize(
    "text, names",
    [
        (
            SPEC.replace("gamma_deg = -6.0", "gamma_deg = -6.0\nlenght_ft = 3000"),
            "segment[1] has unknown key(s) 'lenght_ft'",
        ),
        (SPEC.replace("gamma_deg = 0.0", 'gamma_deg = "level"'), "segment[0].gamma_deg must be a number"),
        (SPEC.replace('aircraft = "AH-1"', ""), "'aircraft'"),
        (SPEC.replace("wind_kt = 0.0", "wind = 20"), "unknown key(s) 'wind'"),
        ('aircraft = "AH-1"\n', "[[segment]]"),
        (SPEC.replace("gamma_deg = -6.0", "gamma_deg = -6.0\ndecel_g = 0.3"), "segments[1].decel_g"),
        ("aircraft = ", "not a valid TOML file"),
    ],
)
def test_bad_toml_specs_are_refused_naming_the_key(capsys, tmp_path, text, names):
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    code, _, err = _run(capsys, "trajectory", "--toml", str(spec), "--out", str(tmp_path / "out.nc"))
    assert code == 2
    assert err.count("\n") == 1 and str(spec) in err and names in err, err
    assert list(tmp_path.iterdir()) == [spec]


# --- qsam demo ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    (out / "summary.json").write_text("{}")  # a stale summary from an earlier run is replaced
    assert main(["demo", "--out", str(out)]) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_demo_summary_lists_the_stages_run(demo):
    _, summary = demo
    for stage in ("quasi-static-states", "approach-trajectories", "sphere-database", "ground-noise-mapping"):
        assert stage in summary["stages"]["run"]
    assert "pending" not in summary["stages"]


def test_demo_states_are_the_seeds_checks(demo):
    _, summary = demo
    alpha = {s["label"]: s["alpha_tpp_deg"] for s in summary["states"]}
    assert alpha["73 kt level"] == pytest.approx(-1.37, abs=0.006)
    assert alpha["73 kt, -2 deg"] == pytest.approx(0.63, abs=0.006)
    assert alpha["73 kt, -4 deg"] == pytest.approx(2.63, abs=0.006)
    # 0.05 g acts like 0.05 rad more descent (eq 3.21): "about 2.9 deg" (section 5.2.2)
    assert alpha["73 kt, -6 deg, 0.05 g deceleration"] - alpha["73 kt, -6 deg"] == pytest.approx(2.865, abs=1e-3)


def test_demo_writes_every_file_it_lists(demo):
    out, summary = demo
    trajectories = summary["trajectories"]
    listed = {"states.nc", "summary.json", *summary["figures"], *(t["file"] for t in trajectories.values())}
    written = {path.name for path in out.iterdir()}
    assert listed <= written
    assert not [name for name in written if name.startswith(".")]  # no temporary files left
    for entry in trajectories.values():
        with xr.open_dataset(out / entry["file"]) as dataset:
            assert int(dataset["valid"].sum()) == entry["n_control_points"]
            np.testing.assert_allclose(float(dataset["duration_s"].sum()), entry["duration_s"])
            np.testing.assert_allclose(dataset["interface_x_ft"][-1], -500.0)
    decelerating = trajectories["decelerating"]["airspeed_kt_range"]
    np.testing.assert_allclose(decelerating, [53.0, 93.0], atol=0.2)
    for entry in summary["ground_noise"]["approaches"].values():
        assert set(entry["files"]) <= written


def test_demo_sel_maps_and_histories_agree(demo):
    """The plane's SEL at (2200, 0) ft, a grid point, is observer B's (section 5.2.1), mapped apart;
    SEL_av is the area-weighted energy mean of the map (eq 5.6)."""
    out, summary = demo
    for name, entry in summary["ground_noise"]["approaches"].items():
        with xr.open_dataset(out / f"{name}_sel_map.nc") as grid, xr.open_dataset(out / f"{name}_histories.nc") as at:
            assert grid.sizes["x_ft"] * grid.sizes["y_ft"] == 10658  # the seed's plane, Fig. 5.8
            b = list(at["name"].values).index("B")
            assert float(grid["sel_db"].sel(x_ft=2200.0, y_ft=0.0)) == pytest.approx(float(at["sel_db"][b]), abs=1e-6)
            weights, sel = grid["area_weight_ft2"].values, grid["sel_db"].values
            mean = 10 * np.log10(np.sum(weights * 10 ** (sel / 10)) / np.sum(weights))
            assert entry["sel_av_db"] == pytest.approx(mean, abs=1e-6)
            assert np.isfinite(at["level_db"].values).any()


def test_demo_deceleration_lowers_sel_below_the_decelerating_segment(demo):
    """Section 5.2.2, Fig. 5.17: SEL under the 0.05 g deceleration (x ~ 5200 ft to 0) falls below the
    constant-speed -6 deg approach's; at B (x = 2200 ft, below the track) ours falls by 20 dB."""
    _, summary = demo
    approaches = summary["ground_noise"]["approaches"]
    constant, decelerating = (approaches[name]["observers"]["B"]["sel_db"] for name in ("constant_speed", "decelerating"))
    assert decelerating < constant - 3.0


# --- process set-up and atomic files ---------------------------------------------------------------


def test_configure_process_keeps_the_users_xla_flags(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", "--user-choice")
    _main.configure_process()
    assert os.environ["XLA_FLAGS"] == "--user-choice"
    monkeypatch.delenv("XLA_FLAGS")
    _main.configure_process()
    assert os.environ["XLA_FLAGS"] == _main.FAST_XLA_FLAGS


def test_a_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "figure.png"
    with pytest.raises(RuntimeError), _files.atomic_path(target) as temporary:
        temporary.write_text("half a file")
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []
