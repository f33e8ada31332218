"""`qsam spheres build | info`, run in-process through `qsam_jax.cli.main`."""

import json

import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.cli import main
from tests.spheres.helpers import STOP, analytic_sphere

GRID = ("--mu", "0.1:0.2:3", "--alpha-deg=-2:4:4")


def _run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(
    "options, names",
    [
        (("--mu", "0.2,0.1", "--alpha-deg", "0"), "--mu"),
        (("--mu", "0.1", "--alpha-deg", "95"), "--alpha-deg"),
        ((*GRID, "--workers", "0"), "--workers"),
        ((*GRID, "--radius-r", "0"), "--radius-r"),
        ((*GRID, "--thrust-coefficient", "0.006,0.005"), "--thrust-coefficient"),
        ((*GRID, "--hover-tip-mach", "0.6,1.2"), "--hover-tip-mach"),
    ],
)
def test_build_refuses_bad_options_on_one_line(capsys, tmp_path, options, names):
    code, _, err = _run(capsys, "spheres", "build", "AH-1", *options, "--out", str(tmp_path / "db.nc"))
    assert code == 2 and err.count("\n") == 1 and names in err, err
    assert list(tmp_path.iterdir()) == []


def analytic_source_sphere(ac, mu, alpha_tpp, *, model, thrust_coefficient=None, hover_tip_mach=None):
    """The analytic sphere, called as the CLI calls qs.source.radiation_sphere (model={"radius_r": ...})."""
    return analytic_sphere(
        ac,
        mu,
        alpha_tpp,
        radius_ft=model["radius_r"] * float(ac.radius_ft),
        thrust_coefficient=thrust_coefficient,
        hover_tip_mach=hover_tip_mach,
    )


@pytest.fixture
def source_model(monkeypatch):
    """The analytic sphere standing in for qs.source.radiation_sphere."""
    monkeypatch.setattr(qs.source, "radiation_sphere", analytic_source_sphere, raising=False)


def test_build_then_info_of_the_database(capsys, source_model, tmp_path):
    path = tmp_path / "db.nc"
    code, out, _ = _run(
        capsys, "spheres", "build", "AH-1", *GRID, "--out", str(path), "--radius-r", "3", "--no-progress"
    )
    assert code == 0 and str(path) in out
    db = qs.spheres.load(path)
    np.testing.assert_allclose(float(db.radius_ft), 3 * 22.0)  # 3R, as in chapter 2
    np.testing.assert_allclose(np.rad2deg(np.asarray(db.alpha_tpp)), [-2.0, 0.0, 2.0, 4.0], atol=1e-12)

    code, out, _ = _run(capsys, "spheres", "info", str(path), "--json")
    info = json.loads(out)
    assert code == 0 and info["aircraft"] == "AH-1" and info["checksum"] == db.checksum
    assert (info["spheres_complete"], info["spheres_total"]) == (12, 12)
    assert info["radius_r"] == pytest.approx(3.0) and info["schema_version"] == 1  # no C_T or M_H axis
    assert info["model"]["sphere_kwargs"] == {"model": {"radius_r": 3.0}}
    np.testing.assert_allclose(info["alpha_tpp_deg"], [-2.0, 0.0, 2.0, 4.0], atol=1e-12)
    code, text, _ = _run(capsys, "spheres", "info", str(path))
    assert code == 0 and "-2 to 4 (4 values)" in text and db.checksum in text


def test_info_reports_the_progress_of_an_unfinished_build(capsys, source_model, tmp_path, monkeypatch):
    path = tmp_path / "db.nc"
    monkeypatch.setenv(STOP, f"interrupt {float(np.linspace(0.1, 0.2, 3)[1])!r}")  # the second mu of GRID
    code, _, err = _run(capsys, "spheres", "build", "AH-1", *GRID, "--out", str(path), "--no-progress")
    assert code == 130 and err.count("\n") == 1 and "db.nc.parts" in err and "resumes" in err
    for where in (path, tmp_path / "db.nc.parts"):
        code, out, _ = _run(capsys, "spheres", "info", str(where), "--json")
        info = json.loads(out)
        assert code == 0 and "unfinished build" in info["kind"]
        assert (info["spheres_complete"], info["spheres_total"]) == (4, 12)
    monkeypatch.delenv(STOP)
    assert main(["spheres", "build", "AH-1", *GRID, "--out", str(path), "--no-progress"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.nc"]


def test_info_of_nothing_or_a_corrupt_file_exits_2(capsys, tmp_path):
    code, _, err = _run(capsys, "spheres", "info", str(tmp_path / "absent.nc"))
    assert code == 2 and "neither a sphere database file nor an unfinished build" in err
    (tmp_path / "junk.nc").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(100))
    code, _, err = _run(capsys, "spheres", "info", str(tmp_path / "junk.nc"))
    assert code == 2 and err.count("\n") == 1


def test_build_over_a_c_t_grid_and_info_of_its_axes(capsys, source_model, tmp_path, monkeypatch):
    path = tmp_path / "db.nc"
    rotor = ("--thrust-coefficient", "0.005,0.006", "--hover-tip-mach", "0.62", "--no-progress")
    monkeypatch.setenv(STOP, f"interrupt {float(np.linspace(0.1, 0.2, 3)[1])!r}")
    assert _run(capsys, "spheres", "build", "AH-1", *GRID, "--out", str(path), *rotor)[0] == 130
    code, out, _ = _run(capsys, "spheres", "info", str(path), "--json")
    info = json.loads(out)
    assert code == 0 and info["thrust_coefficient"] == [0.005, 0.006]
    assert (info["spheres_complete"], info["spheres_total"]) == (8, 24)
    monkeypatch.delenv(STOP)
    assert _run(capsys, "spheres", "build", "AH-1", *GRID, "--out", str(path), *rotor)[0] == 0
    db = qs.spheres.load(path)
    assert db.axes == ("mu", "alpha_tpp", "thrust_coefficient") and float(db.hover_tip_mach) == 0.62
    code, out, _ = _run(capsys, "spheres", "info", str(path), "--json")
    info = json.loads(out)
    assert info["axes"] == ["mu", "alpha_tpp", "thrust_coefficient"] and info["thrust_coefficient"] == [0.005, 0.006]
    assert info["hover_tip_mach"] == 0.62 and info["schema_version"] == 2
    code, text, _ = _run(capsys, "spheres", "info", str(path))
    assert "mu, alpha_tpp, thrust_coefficient" in text and "0.005 to 0.006 (2 values)" in text


def test_build_refused_by_the_lock_of_a_running_build_exits_1_on_one_line(capsys, source_model, tmp_path):
    from qsam_jax.spheres._parts import locked

    path, folder = tmp_path / "db.nc", tmp_path / "db.nc.parts"
    folder.mkdir()
    with locked(folder):
        code, _, err = _run(capsys, "spheres", "build", "AH-1", *GRID, "--out", str(path), "--no-progress")
    assert code == 1 and err.count("\n") == 1 and "build.lock" in err and "stale" in err


def test_build_computes_in_float32_unless_asked_and_resumes_only_in_its_precision(
    capsys, source_model, tmp_path, monkeypatch
):
    path, build = tmp_path / "db.nc", ("spheres", "build", "AH-1", *GRID, "--no-progress")
    monkeypatch.setenv(STOP, f"interrupt {float(np.linspace(0.1, 0.2, 3)[1])!r}")
    assert _run(capsys, *build, "--out", str(path))[0] == 130
    code, _, err = _run(capsys, *build, "--out", str(path), "--float64")
    assert code == 2 and err.count("\n") == 1 and "computed in float32: leave out --float64 to use it" in err, err
    monkeypatch.delenv(STOP)
    assert _run(capsys, *build, "--out", str(path))[0] == 0
    single = qs.spheres.load(path)
    assert '"float64":false' in single.model_json and single.spl_db.dtype == np.float64
    code, _, err = _run(capsys, *build, "--out", str(path), "--float64")
    assert code == 2 and err.count("\n") == 1 and "already holds this sphere database" in err and "leave out" in err
    assert _run(capsys, *build, "--out", str(tmp_path / "double.nc"), "--float64")[0] == 0
    double = qs.spheres.load(tmp_path / "double.nc")
    assert '"float64":true' in double.model_json
    np.testing.assert_array_equal(single.spl_db, np.asarray(double.spl_db).astype(np.float32))
    assert not np.array_equal(single.spl_db, double.spl_db)
    code, _, err = _run(capsys, *build, "--out", str(tmp_path / "double.nc"))
    assert code == 2 and "computed in float64: add --float64 to use it" in err
