"""The cached small AH-1 database: where it lives, what names it, and what it covers."""

import pathlib

import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.spheres import _small


def test_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("QSAM_JAX_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert qs.spheres.cache_dir() == tmp_path / "xdg" / "qsam_jax"
    monkeypatch.setenv("QSAM_JAX_CACHE", str(tmp_path / "mine"))
    assert qs.spheres.cache_dir() == tmp_path / "mine"
    assert qs.spheres.small_database_path().parent == tmp_path / "mine"
    assert qs.spheres.small_database_path(tmp_path / "other").parent == tmp_path / "other"


def test_a_changed_source_model_or_grid_names_another_file(monkeypatch, tmp_path):
    """A stale cache is never read: the file name hashes everything that made the spheres."""
    base = qs.spheres.small_database_path(tmp_path)
    monkeypatch.setattr(_small, "SMALL_MODEL", {**_small.SMALL_MODEL, "azimuth_step_deg": 0.5})
    assert qs.spheres.small_database_path(tmp_path) != base
    monkeypatch.undo()
    monkeypatch.setattr(_small, "SMALL_MU", _small.SMALL_MU[:-1])
    assert qs.spheres.small_database_path(tmp_path) != base
    monkeypatch.undo()
    assert qs.spheres.small_database_path(tmp_path) == base


def test_an_edit_to_the_sphere_code_names_another_file(monkeypatch, tmp_path):
    """The hash covers the code of the source model: a cache built by older code is not reused."""
    base = qs.spheres.small_database_path(tmp_path)
    real_read_bytes = pathlib.Path.read_bytes

    def edited(path):
        text = real_read_bytes(path)
        return text + b"# edited" if path.name == "_wake.py" else text

    monkeypatch.setattr(pathlib.Path, "read_bytes", edited)
    assert qs.spheres.small_database_path(tmp_path) != base


def test_the_source_model_keeps_the_converged_wake_and_span_settings():
    """The small database's spheres are the source model's at its converged (default) wake step
    and span stations, 2.5 deg and 64 (tests/source/test_convergence.py); only the sphere's grid,
    the azimuth step, the samples and the top band are coarser than the defaults."""
    model, default = qs.source.BVISourceModel.from_mapping(qs.spheres.SMALL_MODEL), qs.source.BVISourceModel()
    assert (model.wake_step_deg, model.span_stations) == (default.wake_step_deg, default.span_stations) == (2.5, 64)
    assert {name: getattr(model, name) for name in qs.spheres.SMALL_MODEL} == qs.spheres.SMALL_MODEL
    assert model.resolution_deg > default.resolution_deg and model.band_max_hz < default.band_max_hz


@pytest.mark.parametrize(
    "arguments",
    [
        {"gamma_deg": -6.0, "airspeed_kt": 73.0},
        {"gamma_deg": -8.0, "airspeed_kt": 73.0},
        {"gamma_deg": -6.0, "airspeed_kt": 93.0, "decel_g": 0.05, "final_airspeed_kt": 53.0},
    ],
)
def test_the_grid_covers_the_chapter_5_approaches(arguments):
    """Every control point of the demo's approaches (section 5.2.1, 5.2.2) lies inside the grid."""
    traj = qs.trajectory.approach(qs.aircraft.load("AH-1"), **arguments)
    mu, alpha_deg = np.asarray(traj.mu), np.rad2deg(np.asarray(traj.alpha_tpp))
    assert qs.spheres.SMALL_MU[0] <= mu.min() and mu.max() <= qs.spheres.SMALL_MU[-1]
    assert qs.spheres.SMALL_ALPHA_TPP_DEG[0] <= alpha_deg.min()
    assert alpha_deg.max() <= qs.spheres.SMALL_ALPHA_TPP_DEG[-1]
