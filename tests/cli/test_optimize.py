"""`qsam optimize`: the spec's checks, the files it writes (summary last) and the optimum as a `qsam map` spec."""

import json
import re

import numpy as np
import pytest
import xarray as xr

import qsam_jax as qs
import qsam_jax.optimize as opt
from qsam_jax import ground, units
from qsam_jax.cli import _main, _map, _optimize

# A smooth synthetic database over the speeds and angles the small problem flies (mapping in ms).
MU = np.linspace(0.05, 0.30, 6)
ALPHA = np.deg2rad(np.linspace(-6.0, 16.0, 12))
PSI = np.arange(36) * (2 * np.pi / 36)
THETA = np.deg2rad(np.linspace(-90.0, 30.0, 13))
BANDS = np.array([250.0, 1000.0, 4000.0])

SMALL = """\
aircraft = "AH-1"
objective = "full-chain"
segments = 3
wind_kt = 10.0

[initial]
x_ft = 3000.0
z_ft = 400.0
airspeed_kt = 80.0

[final]
x_ft = -500.0
z_ft = 50.0
airspeed_kt = 62.0

[[start]]
x_ft = [1500.0, 0.0]
z_ft = [250.0, 100.0]
airspeed_kt = [75.0, 65.0]

[solver]
max_steps = 3
max_outer_steps = 1

[plane]
x_min_ft = 0.0
x_max_ft = 3000.0
y_min_ft = -1000.0
y_max_ft = 1000.0
spacing_ft = 500.0
"""


def _run(capsys, *argv):
    code = _main.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def db_path(tmp_path_factory):
    mu, alpha, psi, theta, band = np.meshgrid(MU, ALPHA, PSI, THETA, np.arange(BANDS.size), indexing="ij")
    spl = (95.0 + 40.0 * mu + 20.0 * alpha + 4.0 * np.sin(psi + 0.5) - 6.0 * np.sin(theta) - 3.0 * band
           + 8.0 * np.exp(-(((alpha - 0.05) / 0.05) ** 2)))
    db = qs.spheres.SphereDatabase.from_arrays(
        mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, spl_db=spl, radius_ft=30.0,
        aircraft=qs.aircraft.load("AH-1"),
    )
    path = tmp_path_factory.mktemp("db") / "synthetic.nc"
    db.save(path)
    return path


def test_help_prints_a_complete_example_spec_that_parses(capsys, tmp_path):
    """`--help` carries a whole spec; read back, its start is the Chapter-5 decelerating approach
    (93 -> 53 kt, -6 deg; section 5.2.2) between the fixes of Fig. 5.8."""
    code, out, _ = _run(capsys, "optimize", "--help")
    assert code == 0
    example = out[out.index('aircraft = "AH-1"'):]
    assert all(f"[{table}]" in example for table in ("initial", "final", "bounds", "constraints", "solver", "plane"))
    path = tmp_path / "example.toml"
    path.write_text(_optimize.EXAMPLE)
    spec = _optimize.read_spec(path)
    assert spec.objective == "full-chain" and spec.segments == 4 and spec.plane == ground.ObserverPlane()
    start = spec.waypoints(0)
    chapter5 = opt.chapter5_start(spec.aircraft, with_drag=False)
    np.testing.assert_allclose(start.x_ft, chapter5.x_ft, atol=1.0)
    np.testing.assert_allclose(start.z_ft, chapter5.z_ft, atol=0.1)
    np.testing.assert_allclose(start.airspeed_ft_s, chapter5.airspeed_ft_s, rtol=1e-12)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (('objective = "full-chain"', 'objective = "curve"'), "objective = 'curve' must be one of"),
        (("max_steps = 3", "max_steps = 0"), "solver.max_steps = 0 must be an integer >= 1"),
        (("[solver]", "[constraints]\nmax_accel_g = 0.2\n\n[solver]"), r"max_accel_g = 0.2 must be in \(0, 0.1\]"),
        (("segments = 3", "segments = 4"), r"start\[0\].x_ft = \[1500.0, 0.0\] has 2 values; 3 are needed"),
        (("[solver]", "[bounds]\nz_ft = [2000.0, 50.0]\n\n[solver]"), "bounds.z_ft = .* is inverted"),
        (('objective = "full-chain"', 'objective = "table"'), "wind_kt and strategy apply to objective = 'full-chain'"),
        (("x_ft = [1500.0, 0.0]", "x_ft = [0.0, 1500.0]"), "strictly decreasing"),
        (("z_ft = 50.0", "z_ft = 5.0"), r"final.z_ft = 5.0 is outside bounds.z_ft = \[50.0, 2000.0\]"),
        (('aircraft = "AH-1"', 'aircraft = "Bell206B"'), "Bell206B"),  # not the database's aircraft
    ],
)
def test_bad_specs_exit_2_with_one_line_before_any_output(capsys, tmp_path, db_path, change, message):
    spec = tmp_path / "bad.toml"
    spec.write_text(SMALL.replace(*change))
    out = tmp_path / "out"
    code, _, err = _run(capsys, "optimize", str(spec), "--db", str(db_path), "--out", str(out))
    assert code == 2 and err.count("\n") == 1
    assert re.search(message, err), err
    assert not (out / "summary.json").exists() and not (out / "optimum.toml").exists()


def test_an_output_path_that_is_a_file_is_refused(capsys, tmp_path, db_path):
    spec = tmp_path / "small.toml"
    spec.write_text(SMALL)
    (tmp_path / "taken").write_text("")
    code, _, err = _run(capsys, "optimize", str(spec), "--db", str(db_path), "--out", str(tmp_path / "taken"))
    assert code == 2 and "is a file, not a folder" in err


def test_full_chain_run_writes_a_map_ready_optimum_and_summary_last(capsys, tmp_path, db_path):
    """The files, summary.json last; the optimum's spec flown by `qsam map`'s reader passes through
    the optimum's waypoints (in the 10 kt headwind); F there, mapped again independently, is the
    summary's value, and no higher than the start's."""
    spec_path = tmp_path / "small.toml"
    spec_path.write_text(SMALL)
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, "optimize", str(spec_path), "--db", str(db_path), "--out", str(out))
    assert code == 0, err
    assert "start 1/1: F =" in stdout
    summary = json.loads((out / "summary.json").read_text())
    for name in summary["files"]:
        assert (out / name).stat().st_mtime <= (out / "summary.json").stat().st_mtime
    assert set(summary["files"]) == {"optimum.toml", "optimum.nc", "history.nc", "optimum.png", "convergence.png"}
    best = summary["starts"][summary["best_start"]]
    assert summary["value_db"] <= summary["start_value_db"] + 1e-9

    spec = _map.read_map_spec(out / "optimum.toml")
    traj = qs.trajectory.build(spec.aircraft, spec.segments, **spec.options)
    np.testing.assert_allclose(traj.interfaces.x_ft, best["x_ft"], atol=1e-6)
    np.testing.assert_allclose(traj.interfaces.z_ft, best["z_ft"], atol=1e-6)
    np.testing.assert_allclose(units.ft_s_to_kt(traj.interfaces.airspeed_ft_s), best["airspeed_kt"], rtol=1e-9)
    db = qs.spheres.load(db_path)
    plane = ground.ObserverPlane(**spec.plane)
    again = ground.map_noise(db, traj, plane, n_time=None).sel_av_db
    np.testing.assert_allclose(again, summary["value_db"], rtol=1e-9)
    optima = xr.open_dataset(out / "optimum.nc")
    assert optima.sizes["start"] == 1 and optima.sizes["point"] == 4


def test_semi_empirical_run_fits_its_table_and_writes_the_same_files(capsys, tmp_path, db_path):
    """objective = "semi-empirical": the ground-average table (eq D.2) on the spec's grid, the eq
    D.3-D.4 fit, F of eq D.8 minimised; the optimum's spec flies through the optimum's waypoints."""
    text = SMALL.replace('objective = "full-chain"', 'objective = "semi-empirical"').replace("wind_kt = 10.0\n", "")
    text = text[:text.index("[plane]")] + (
        "[table]\nheights_ft = [100.0, 500.0, 2000.0]\nmu = [0.1, 0.15, 0.2, 0.25]\n"
        "alpha_tpp_deg = [-4.0, 0.0, 3.0, 6.0, 10.0]\nspacing_ft = 1000.0\n"
    )
    spec_path = tmp_path / "semi.toml"
    spec_path.write_text(text)
    out = tmp_path / "out"
    code, stdout, err = _run(capsys, "optimize", str(spec_path), "--db", str(db_path), "--out", str(out), "--no-plots")
    assert code == 0, err
    assert "ground-average table {'height_ft': 3, 'mu': 4, 'alpha_tpp': 5}" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["objective"] == "semi-empirical" and summary["value_db"] <= summary["start_value_db"] + 1e-9
    spec = _map.read_map_spec(out / "optimum.toml")
    traj = qs.trajectory.build(spec.aircraft, spec.segments, **spec.options)
    best = summary["starts"][summary["best_start"]]
    np.testing.assert_allclose(traj.interfaces.z_ft, best["z_ft"], atol=1e-6)
    np.testing.assert_allclose(units.ft_s_to_kt(traj.interfaces.airspeed_ft_s), best["airspeed_kt"], rtol=1e-9)
