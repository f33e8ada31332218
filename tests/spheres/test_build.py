"""`qs.spheres.build`: batch generation with an analytic sphere function; interruption, resume, processes, Dask.

A build stopped in any way (Ctrl-C, a killed process, a killed worker), then resumed, must give
the same database -- the same checksum -- as one uninterrupted run.
"""

import filecmp
import json
import os
import pathlib
import signal
import socket
import subprocess
import sys
import time
import types

import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.spheres import BuildLockedError, PrecisionMismatchError, build, build_status, load
from qsam_jax.spheres._parts import locked
from tests.spheres.helpers import ALPHA, HANGING, MU, STOP, analytic_sphere, build_analytic

REPOSITORY = pathlib.Path(__file__).parents[2]  # where `tests.spheres.helpers` imports from


def bad_sphere(ac, mu, alpha_tpp):
    sphere = analytic_sphere(ac, mu, alpha_tpp)
    return types.SimpleNamespace(**{**vars(sphere), "spl_db": sphere.spl_db.at[0, 0, 0].set(jnp.nan)})


@pytest.fixture(scope="module")
def reference_file(tmp_path_factory):
    """The database of one uninterrupted single-process build."""
    path = tmp_path_factory.mktemp("reference") / "db.nc"
    build_analytic(path)
    return path


@pytest.fixture(scope="module")
def reference(reference_file):
    return load(reference_file)


def test_a_build_holds_each_grid_points_sphere_and_what_made_it(reference, tmp_path):
    ac = qs.aircraft.load("AH-1")
    for i, j in [(0, 0), (2, 3), (1, 2)]:
        expected = analytic_sphere(ac, MU[i], ALPHA[j]).spl_db
        np.testing.assert_array_equal(reference.spl_db[i, j], expected)
    assert reference.aircraft_name == "AH-1" and bool(np.all(reference.complete))
    model = reference.model_json
    assert "tests.spheres.helpers:analytic_sphere" in model and '"n_psi":8' in model and '"float64":true' in model
    np.testing.assert_allclose(float(reference.radius_ft), 550.0)
    np.testing.assert_allclose(reference.select(0.15, 0.0), reference.spl_db[1, 1], rtol=1e-13)


def test_a_build_records_the_thrust_coefficient_its_spheres_were_made_at(reference, tmp_path):
    """C_T given to the sphere function, not the aircraft's W / (rho A (Omega R)^2), labels the spheres."""
    ac = qs.aircraft.load("AH-1")
    np.testing.assert_allclose(float(reference.thrust_coefficient), float(ac.thrust_coefficient()), rtol=1e-12)
    heavier = build_analytic(tmp_path / "heavy.nc", thrust_coefficient=0.0062)
    np.testing.assert_allclose(float(heavier.thrust_coefficient), 0.0062, rtol=1e-12)
    np.testing.assert_allclose(float(heavier.hover_tip_mach), float(reference.hover_tip_mach), rtol=1e-12)


def test_building_again_loads_the_finished_database(reference, tmp_path, monkeypatch):
    path = tmp_path / "db.nc"
    first = build_analytic(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.nc"]  # the parts folder is gone
    monkeypatch.setenv(STOP, f"interrupt {MU[0]!r}")  # would stop any computing
    assert build_analytic(path).checksum == first.checksum == reference.checksum


def test_ctrl_c_keeps_the_saved_spheres_and_the_build_resumes_to_the_same_database(
    reference, reference_file, tmp_path, monkeypatch
):
    path = tmp_path / "db.nc"
    monkeypatch.setenv(STOP, f"interrupt {MU[1]!r}")
    with pytest.raises(KeyboardInterrupt) as stopped:
        build_analytic(path)
    assert any("db.nc.parts" in note and "resume" in note for note in stopped.value.__notes__)
    status = build_status(path)
    assert not path.exists() and status.complete.sum() == len(ALPHA)  # the first mu line
    assert bool(np.all(status.complete[0])) and status.aircraft_name == "AH-1"
    monkeypatch.delenv(STOP)
    assert build_analytic(path).checksum == reference.checksum
    assert filecmp.cmp(path, reference_file, shallow=False)  # netCDF-4 writes no time stamps: the same bytes


def test_a_killed_process_and_damaged_files_resume_to_the_same_database(reference, tmp_path):
    path = tmp_path / "db.nc"
    script = (
        "import jax; jax.config.update('jax_enable_x64', True)\n"
        "from tests.spheres.helpers import build_analytic\n"
        f"build_analytic({str(path)!r})\n"
    )
    environment = {**os.environ, STOP: f"kill {MU[2]!r}"}
    done = subprocess.run([sys.executable, "-c", script], cwd=REPOSITORY, env=environment, capture_output=True)
    assert done.returncode == -signal.SIGKILL, done.stderr.decode()
    folder = tmp_path / "db.nc.parts"
    assert build_status(path).complete.sum() == 2 * len(ALPHA)
    # The killed build's lock is left, naming this host and a pid no longer alive: it is taken over.
    holder = json.loads((folder / "build.lock").read_text())
    assert holder["host"] == socket.gethostname() and holder["pid"] != os.getpid()
    with pytest.raises(ProcessLookupError):
        os.kill(holder["pid"], 0)
    # What a crash mid-write, or a disk fault, can leave: a temporary file and a truncated sphere.
    (folder / ".sphere_0002_0000.0123456789ab.partial.npz").write_bytes(b"PK\x03\x04 half")
    saved = folder / "sphere_0001_0002.npz"
    saved.write_bytes(saved.read_bytes()[:100])
    assert build_status(path).complete.sum() == 2 * len(ALPHA) - 1
    assert build_analytic(path).checksum == reference.checksum
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.nc"]


def test_spheres_from_worker_processes_equal_this_processs_even_after_a_worker_dies(reference, tmp_path, monkeypatch):
    path = tmp_path / "db.nc"
    monkeypatch.setenv(STOP, f"exit-worker {MU[2]!r}")
    with pytest.raises(Exception, match="terminated abruptly") as stopped:
        build_analytic(path, workers=2)
    assert "db.nc.parts" in " ".join(stopped.value.__notes__)
    from_workers = build_status(path).complete.sum()
    assert 0 < from_workers < len(MU) * len(ALPHA)
    monkeypatch.delenv(STOP)
    # The workers' spheres and this process's make the same bytes as the single-process build.
    assert build_analytic(path).checksum == reference.checksum


def _kill_a_two_worker_build(path, environment, ready, waiting_for: str):
    """Start a 2-worker analytic build of `path` in another process, SIGKILL that process once
    `ready()` holds, and return (its descendants then, those still alive 20 s later, killed)."""
    psutil = pytest.importorskip("psutil")
    script = (
        "import jax; jax.config.update('jax_enable_x64', True)\n"
        "from tests.spheres.helpers import build_analytic\n"
        f"build_analytic({str(path)!r}, workers=2)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], cwd=REPOSITORY, env={**os.environ, **environment})
    try:
        deadline = time.monotonic() + 240
        while not ready():
            assert time.monotonic() < deadline and parent.poll() is None, f"the build ended before {waiting_for}"
            time.sleep(0.05)
        descendants = psutil.Process(parent.pid).children(recursive=True)  # the workers, a resource tracker
    finally:
        parent.kill()
        parent.wait()
    _, alive = psutil.wait_procs(descendants, timeout=20)
    for process in alive:
        process.kill()
    return descendants, alive


def test_workers_end_when_the_build_process_is_killed(tmp_path):
    hanging = tmp_path / "hanging"
    hanging.mkdir()
    descendants, alive = _kill_a_two_worker_build(
        tmp_path / "db.nc", {STOP: f"hang {MU[0]!r}", HANGING: str(hanging)},
        lambda: len(list(hanging.iterdir())) >= 2, "both workers were inside a sphere",
    )
    assert {int(p.name) for p in hanging.iterdir()} <= {p.pid for p in descendants}
    assert alive == [], f"{len(alive)} of the build's {len(descendants)} processes outlived it: {alive}"


@pytest.mark.parametrize("saved", sorted(np.random.default_rng(20261224).choice(np.arange(1, 12), 2, replace=False)))
def test_a_multi_worker_build_killed_at_any_point_resumes_to_the_same_bytes(reference_file, tmp_path, saved):
    path, folder = tmp_path / "db.nc", tmp_path / "db.nc.parts"
    _, alive = _kill_a_two_worker_build(
        path, {STOP: "slow all"}, lambda: folder.is_dir() and len(list(folder.glob("sphere_*.npz"))) >= saved,
        f"{saved} spheres were saved",
    )
    assert alive == [], f"{len(alive)} of the build's processes outlived it"
    assert 0 < build_status(path).complete.sum() < len(MU) * len(ALPHA)
    build_analytic(path)  # resumed, in this process
    assert filecmp.cmp(path, reference_file, shallow=False)


@pytest.mark.slow
def test_a_dask_cluster_builds_the_same_database(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        db = build_analytic(tmp_path / "db.nc", scheduler=cluster.scheduler_address)
    assert db.checksum == reference.checksum


# --- refusals --------------------------------------------------------------------------------------


def test_a_build_refuses_to_mix_with_another_database(reference, tmp_path, monkeypatch):
    path = tmp_path / "db.nc"
    monkeypatch.setenv(STOP, f"interrupt {MU[1]!r}")
    with pytest.raises(KeyboardInterrupt):
        build_analytic(path)
    with pytest.raises(ValueError, match="different database .*alpha_tpp"):
        build_analytic(path, alpha_tpp=ALPHA[:2])
    with pytest.raises(ValueError, match="different database .*aircraft_json"):
        build_analytic(path, ac="Bell206B")
    with pytest.raises(ValueError, match="different database .*thrust_coefficient"):
        build_analytic(path, thrust_coefficient=[0.005, 0.006])
    monkeypatch.delenv(STOP)
    finished = tmp_path / "finished.nc"
    reference.save(finished)
    with pytest.raises(ValueError, match="already holds a different sphere database"):
        build_analytic(finished, n_theta=4)


def test_a_float32_build_stores_float32_spheres_in_float64_and_resumes_only_in_float32(
    reference, tmp_path, monkeypatch
):
    path = tmp_path / "db.nc"
    monkeypatch.setenv(STOP, f"interrupt {MU[1]!r}")
    with pytest.raises(KeyboardInterrupt):
        build_analytic(path, float64=False)
    with pytest.raises(PrecisionMismatchError, match="unfinished build of .*, computed in float32: pass float64=False"):
        build_analytic(path)
    monkeypatch.delenv(STOP)
    single = build_analytic(path, float64=False)
    assert '"float64":false' in single.model_json and single.spl_db.dtype == jnp.float64
    # The analytic sphere rounded once to float32: the float64 reference to float32's 6e-8 relative.
    np.testing.assert_array_equal(single.spl_db, np.asarray(reference.spl_db).astype(np.float32))
    np.testing.assert_array_equal(single.mu, reference.mu)  # the grid exact, not rounded
    with pytest.raises(PrecisionMismatchError, match="already holds this sphere database, computed in float32"):
        build_analytic(path, float64=True)


def test_bad_spheres_and_options_are_refused(tmp_path):
    ac = qs.aircraft.load("AH-1")
    with pytest.raises(ValueError, match=r"the sphere at mu = 0\.1, alpha_tpp = .* non-finite"):
        build(ac, mu=MU, alpha_tpp=ALPHA, path=tmp_path / "bad.nc", sphere_fn=bad_sphere, progress=False)
    for options, match in [
        ({"workers": 0}, "workers"),
        ({"workers": 2, "scheduler": "tcp://localhost:8786"}, "not both"),
        ({"chunk": 0}, "chunk"),
        ({"float64": 1}, "float64"),
        ({"solver": object()}, "sphere_kwargs"),
        ({"mu": [0.2, 0.1]}, "mu must be strictly ascending"),
        ({"max_spheres": 0}, "max_spheres"),
        ({"max_spheres": 11}, r"12 spheres \(3 mu x 4 alpha_tpp\), more than max_spheres = 11.* h with 1 worker"),
    ]:
        arguments = {"mu": MU, "alpha_tpp": ALPHA, "path": tmp_path / "x.nc", "sphere_fn": analytic_sphere, **options}
        with pytest.raises(ValueError, match=match):
            build(ac, **arguments)


def test_build_status_refuses_a_folder_that_is_not_a_build(tmp_path):
    with pytest.raises(ValueError, match="not a sphere database build folder"):
        build_status(tmp_path / "nothing.nc")


def test_the_finished_file_is_an_ordinary_sphere_database(reference, tmp_path):
    path = tmp_path / "db.nc"
    build_analytic(path)
    assert load(path).checksum == reference.checksum


# --- C_T and M_H grids ------------------------------------------------------------------------

C_T = [0.0050, 0.0062]


@pytest.fixture(scope="module")
def thrust_grid_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("thrust") / "db.nc"
    build_analytic(path, thrust_coefficient=C_T)
    return path


def test_a_build_over_two_c_t_equals_two_builds_at_one_c_t_each(thrust_grid_file, tmp_path):
    db = load(thrust_grid_file)
    assert db.axes == ("mu", "alpha_tpp", "thrust_coefficient") and db.schema_version == 2
    np.testing.assert_array_equal(db.thrust_coefficient, C_T)
    for k, c_t in enumerate(C_T):
        single = build_analytic(tmp_path / f"single{k}.nc", thrust_coefficient=c_t)
        assert single.axes == ("mu", "alpha_tpp") and float(single.thrust_coefficient) == c_t
        np.testing.assert_array_equal(db.spl_db[:, :, k], single.spl_db)  # the same spheres, bit for bit
        np.testing.assert_allclose(db.at(thrust_coefficient=c_t).spl_db, single.spl_db, rtol=1e-13)
    assert not np.array_equal(db.spl_db[:, :, 0], db.spl_db[:, :, 1])  # C_T reached the sphere function


def test_an_interrupted_c_t_and_m_h_build_resumes_to_the_same_database(thrust_grid_file, tmp_path, monkeypatch):
    path = tmp_path / "db.nc"
    monkeypatch.setenv(STOP, f"interrupt {MU[1]!r}")
    with pytest.raises(KeyboardInterrupt):
        build_analytic(path, thrust_coefficient=C_T, hover_tip_mach=[0.62, 0.66])
    status = build_status(path)
    assert status.complete.shape == (len(MU), len(ALPHA), 2, 2) and status.complete.sum() == len(ALPHA) * 4
    np.testing.assert_array_equal(status.thrust_coefficient, C_T)
    assert sorted(p.name for p in status.folder.glob("*.npz"))[0] == "sphere_0000_0000_0000_0000.npz"
    monkeypatch.delenv(STOP)
    rotor = {"thrust_coefficient": C_T, "hover_tip_mach": [0.62, 0.66]}
    resumed = build_analytic(path, **rotor)
    assert resumed.checksum == build_analytic(tmp_path / "once.nc", **rotor).checksum
    np.testing.assert_allclose(resumed.at(hover_tip_mach=0.62).spl_db[:, :, 0], load(thrust_grid_file).spl_db[:, :, 0]
                               + 10.0 * 0.62**2, rtol=1e-13)  # fmt: skip


# --- the lock -------------------------------------------------------------------------------------


def test_a_second_build_of_the_same_database_is_refused_while_the_first_holds_the_lock(reference, tmp_path):
    path = tmp_path / "db.nc"
    folder = tmp_path / "db.nc.parts"
    folder.mkdir()
    with locked(folder):  # as a build running in another process holds it
        lock = folder / "build.lock"
        with pytest.raises(BuildLockedError) as refused:
            build_analytic(path)
        message = str(refused.value)
        assert str(lock) in message and f"pid {os.getpid()}" in message and socket.gethostname() in message
        assert f"delete {lock}" in message and "stale" in message
        assert not list(folder.glob("sphere_*"))  # the refused build wrote nothing
    assert build_analytic(path).checksum == reference.checksum  # released: the next build runs
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.nc"]


def test_a_lock_recorded_by_another_host_is_refused_and_a_dead_processs_is_taken_over(reference, tmp_path):
    path = tmp_path / "db.nc"
    folder = tmp_path / "db.nc.parts"
    folder.mkdir()
    lock = folder / "build.lock"
    lock.write_text(json.dumps({"pid": os.getpid(), "host": "elsewhere.example", "started_utc": "2026-01-01"}))
    with pytest.raises(BuildLockedError, match=r"pid \d+ on host 'elsewhere.example' .*another host's lock.*delete"):
        build_analytic(path)
    finished = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    lock.write_text(json.dumps({"pid": int(finished.stdout), "host": socket.gethostname(), "started_utc": "x"}))
    assert build_analytic(path).checksum == reference.checksum


def test_a_grid_from_hover_is_built_and_one_at_mu_1_refused(tmp_path):
    # Decided: mu = 0 (hover) is a state the source model takes (tests/source: an axisymmetric sphere).
    ac = qs.aircraft.load("AH-1")
    db = build(ac, mu=[0.0, 0.1], alpha_tpp=ALPHA, path=tmp_path / "hover.nc", sphere_fn=analytic_sphere, progress=False)
    assert float(db.mu[0]) == 0.0 and bool(np.all(db.complete))
    with pytest.raises(ValueError, match=r"mu .* outside the valid range \[0, 1\)"):
        build(ac, mu=[0.5, 1.0], alpha_tpp=ALPHA, path=tmp_path / "fast.nc", sphere_fn=analytic_sphere)
