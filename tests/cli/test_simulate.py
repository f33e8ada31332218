"""`qsam simulate`: trim sweeps and maneuvers through the flight models, run in-process."""

import json

import numpy as np
import pytest
import xarray as xr

import qsam_jax as qs
from qsam_jax.cli import main

POINTS = "400"  # the time grid of tests/performance/test_flight_models.py: one compilation serves both


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize("command", [(), ("trim",), ("maneuver",)])
def test_simulate_commands_have_help(capsys, command):
    code, out, _ = _run(capsys, "simulate", *command, "--help")
    assert code == 0 and out.startswith(f"usage: qsam simulate {' '.join(command)}".rstrip())


def test_trim_sweep_writes_the_states_of_performance_trim(capsys, tmp_path):
    code, out, err = _run(
        capsys, "simulate", "trim", "Bell206B", "--airspeed-kt", "40:100:3", "--gamma-deg", "0,-6",
        "--out", str(tmp_path),
    )
    assert (code, err) == (0, "") and "6 trim states" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trim.nc", "trim.png"]
    with xr.open_dataset(tmp_path / "trim.nc") as ds:
        assert ds.alpha_tpp.dims == ("airspeed_kt", "gamma_deg") and ds.alpha_tpp.attrs["units"] == "rad"
        ac = qs.aircraft.load("Bell206B")
        state = qs.performance.trim(ac, qs.units.kt_to_ft_s(70.0), np.deg2rad(-6.0))
        np.testing.assert_allclose(ds.pitch_attitude.sel(airspeed_kt=70.0, gamma_deg=-6.0), state.pitch_attitude)


@pytest.fixture(scope="module")
def slow_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("slow")
    (out / "summary.json").write_text("{}")  # a stale summary from an earlier run is replaced
    argv = ["simulate", "maneuver", "slow-deceleration", "--order", "4", "--points", POINTS, "--out", str(out)]
    assert main(argv) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_maneuver_writes_the_inverse_simulation_and_the_quasi_static_verdict(slow_run):
    out, summary = slow_run
    assert sorted(p.name for p in out.iterdir()) == ["inverse.nc", "inverse.png", "summary.json"]
    assert summary["order"] == 4 and summary["quasi_static"]["within"] is True
    assert summary["inverse"]["airspeed_kt_range"] == pytest.approx([40.0, 90.0], abs=0.2)
    with xr.open_dataset(out / "inverse.nc") as ds:
        assert ds.sizes["time"] == int(POINTS) and ds.attrs["model"] == "FourthOrderModel"
        assert {"collective", "cyclic", "pitch", "trim_pitch", "pitch_rate_estimate"} <= set(ds.data_vars)


@pytest.mark.parametrize("order, controls, kind", [("1", (), "effective"), ("4", ("--controls", "pitch"), "pitch")])
def test_forward_integrates_the_controls_back_to_the_prescribed_trajectory(capsys, tmp_path, order, controls, kind):
    code, out, err = _run(
        capsys, "simulate", "maneuver", "slow-deceleration", "--order", order, "--forward", *controls,
        "--points", POINTS, "--out", str(tmp_path),
    )
    assert (code, err) == (0, "") and "within the quasi-static limits" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["forward"]["control_kind"] == kind
    # The round trip's tolerance of tests/performance/test_flight_models.py.
    assert summary["forward"]["max_airspeed_error_ft_s"] < 5e-3
    assert {"forward.nc", "forward.png"} <= {p.name for p in tmp_path.iterdir()}
    with xr.open_dataset(tmp_path / "forward.nc") as ds:
        assert ds.attrs["control_kind"] == kind and ds.attrs["kind"] == "time integration"


def test_a_toml_maneuver_starts_from_a_preset_in_the_users_units(capsys, tmp_path):
    spec = tmp_path / "steeper.toml"
    spec.write_text('preset = "slow-deceleration"\ngamma0_deg = -7.0\n')
    out = tmp_path / "out"
    code, _, err = _run(capsys, "simulate", "maneuver", str(spec), "--points", POINTS, "--out", str(out))
    assert (code, err) == (0, "")
    with xr.open_dataset(out / "inverse.nc") as ds:
        assert ds.attrs["maneuver"] == "steeper"
        np.testing.assert_allclose(np.rad2deg(ds.gamma), -7.0)


@pytest.mark.parametrize(
    "argv, says",
    [
        (("maneuver", "extreme-quick-stop"), "beyond the quasi-static bounds"),
        (("maneuver", "hover-turn"), "maneuver name = 'hover-turn' is not one of"),
        (("maneuver", "slow-deceleration", "--order", "5"), "invalid choice: 5"),
        (("maneuver", "slow-deceleration", "--order", "2", "--forward", "--controls", "pitch"),
         "--controls pitch is not one the order-2 model takes: effective"),
        (("maneuver", "slow-deceleration", "--controls", "path"), "--controls is for --forward"),
        (("maneuver", "slow-deceleration", "--dt", "0.1", "--points", "10"), "--dt or --points, not both"),
        (("maneuver", "missing.toml"), "does not exist"),
        (("trim", "AH-1"), "no trim parameters for 'AH-1'"),
        (("trim", "Bell206B", "--gamma-deg", "-95"), "--gamma-deg = -95.0 deg is outside"),
    ],
)
def test_bad_requests_exit_2_with_one_line_and_write_nothing(capsys, tmp_path, argv, says):
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, "simulate", *argv, "--out", str(out))
    assert code == 2 and stdout == ""
    assert err.count("\n") == 1 and says in err, err
    assert not out.exists()


def test_a_toml_file_with_an_unknown_key_is_refused_naming_it(capsys, tmp_path):
    spec = tmp_path / "typo.toml"
    spec.write_text('preset = "slow-deceleration"\ngamma_deg = -7.0\n')
    code, _, err = _run(capsys, "simulate", "maneuver", str(spec), "--out", str(tmp_path / "out"))
    assert code == 2 and str(spec) in err and "'gamma_deg'" in err
