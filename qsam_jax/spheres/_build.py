"""Batch generation of a sphere database (Appendix C, "Aero-Acoustic module"): resumable and parallel.

A build computes one sphere per grid point -- (mu, alpha_TPP), and C_T and M_H where it is given
grids of them -- with a sphere function, here, in spawned local processes or on a Dask cluster,
and saves each sphere as it arrives in the database's parts folder (`_parts`), which it holds
the lock of: a second build of the same database is refused while one runs. An interrupted
build -- Ctrl-C, a failing sphere, a killed worker or a killed process -- keeps what it saved;
called again, it verifies and skips those spheres and computes the rest. When every sphere is
there it writes the database file atomically and removes the folder.

The sphere function is called once per grid point (it is vectorised over its own observers and
sources), in the build's float precision (`build`'s `float64`, by default the builder's), so
every sphere's values are the same whichever process computes it and however the grid is split:
a resumed or distributed build gives the same file, checksum included, as one uninterrupted run
on one machine kind.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import json
import math
import multiprocessing
import os
import pathlib
import shutil
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import ArrayLike, Float
from tqdm.auto import tqdm

from .. import __version__, source
from .._validation import check_number
from ..aircraft import Rotorcraft
from . import _checks, _parts
from ._database import SphereDatabase, aircraft_metadata, load, model_to_json
from ._schema import OPTIONAL_AXES, schema_version_of

SphereFunction = Callable[..., Any]  # (aircraft, mu, alpha_tpp, **kwargs) -> object with the SPHERE_ARRAYS
Point = tuple[_parts.Index, float, float, dict[str, float]]  # grid index, mu, alpha_tpp, C_T / M_H keywords


def default_sphere_fn() -> SphereFunction:
    """`qsam_jax.source.radiation_sphere`, the BVI source model: the sphere function `build` uses by default."""
    return source.radiation_sphere


class _Task(NamedTuple):
    """Grid points for one worker to compute, with everything it needs (all picklable)."""

    sphere_fn: SphereFunction
    aircraft: Rotorcraft  # with NumPy leaves, so that unpickling keeps their dtype
    points: tuple[Point, ...]
    sphere_kwargs: dict[str, Any]
    x64: bool


def _compute(task: _Task) -> list[tuple[_parts.Index, dict[str, np.ndarray]]]:
    """The spheres of `task`'s grid points as float64 NumPy arrays (run in a worker, or here).

    Spawned and Dask workers start with JAX's default precision, so the build's is set for the
    call (thread-locally, so a Dask worker's other tasks are unaffected).
    """
    with jax.enable_x64(task.x64):
        aircraft = jax.tree.map(jnp.asarray, task.aircraft)
        return [
            (index, _sphere_arrays(task.sphere_fn(aircraft, mu, alpha_tpp, **task.sphere_kwargs, **rotor)))
            for index, mu, alpha_tpp, rotor in task.points
        ]


def _sphere_arrays(sphere) -> dict[str, np.ndarray]:
    missing = [name for name in _parts.SPHERE_ARRAYS if not hasattr(sphere, name)]
    if missing:
        raise ValueError(f"sphere_fn must return an object with {', '.join(_parts.SPHERE_ARRAYS)}; it lacks {missing}")
    return {name: np.asarray(getattr(sphere, name), dtype=np.float64) for name in _parts.SPHERE_ARRAYS}


def _check_sphere(sphere: dict[str, np.ndarray], reference: dict[str, np.ndarray] | None, where: str) -> None:
    """Refuse a sphere with non-finite levels, or laid out unlike `reference` (else: with bad coordinates)."""
    if reference is None:
        try:
            source.check_sphere_grid(sphere["psi"], sphere["theta"])
            _checks.band_centres(sphere["band_hz"])
        except ValueError as error:
            raise ValueError(f"the sphere at {where}: {error}") from error
        shape = (sphere["psi"].size, sphere["theta"].size, sphere["band_hz"].size)
        if sphere["spl_db"].shape != shape:
            raise ValueError(
                f"the sphere at {where}: spl_db has shape {sphere['spl_db'].shape}, "
                f"not (n_psi, n_theta, n_band) = {shape}"
            )
    else:
        coordinates = [name for name in _parts.SPHERE_ARRAYS if name != "spl_db"]
        differ = [name for name in coordinates if not np.array_equal(sphere[name], reference[name])]
        if sphere["spl_db"].shape != reference["spl_db"].shape:
            differ.append("spl_db shape")
        if differ:
            raise ValueError(f"the sphere at {where} is laid out unlike the others (its {', '.join(differ)} differ)")
    if not np.all(np.isfinite(sphere["spl_db"])):
        raise ValueError(f"the sphere at {where} has non-finite levels (spl_db)")


def _where(manifest: dict, index: _parts.Index) -> str:
    return ", ".join(
        f"{name} = {manifest[name][i]!r}" + (" rad" if name == "alpha_tpp" else "")
        for name, i in zip(_parts.grid_axes(manifest), index, strict=True)
    )


MAX_SPHERES = 20_000
_SPHERE_CORE_S = 1.3  # one default AH-1 sphere on one core with the compiled kernels (benchmarks/README.md)


def _check_size(axes: dict[str, np.ndarray], max_spheres: int, workers: int) -> None:
    """Refuse a grid of more than `max_spheres` points before anything is computed, with its cost."""
    if not (isinstance(max_spheres, int) and max_spheres >= 1):
        raise ValueError(f"max_spheres = {max_spheres!r} must be a positive integer")
    n = math.prod(values.size for values in axes.values())
    if n > max_spheres:
        shape = " x ".join(f"{values.size} {name}" for name, values in axes.items())
        hours = n * _SPHERE_CORE_S / min(workers, os.cpu_count() or 1) / 3600.0
        raise ValueError(
            f"the grid holds {n:,} spheres ({shape}), more than max_spheres = {max_spheres:,}: at about "
            f"{_SPHERE_CORE_S} s of one core a sphere that is some {hours:,.0f} h with {workers} worker(s); "
            "use a coarser grid or raise max_spheres (qsam spheres build --max-spheres)"
        )


def _start_worker(threads: int) -> None:
    """Set up a spawned worker: its OpenMP threads (the compiled Farassat kernel's) are the cores
    split between the workers, unless the user set OMP_NUM_THREADS (read when the kernel first
    loads, after this); and it watches its parent, the build's process."""
    os.environ.setdefault("OMP_NUM_THREADS", str(threads))
    watch = threading.Thread(target=_exit_when_orphaned, args=(os.getppid(),), daemon=True, name="qsam-parent-watch")
    watch.start()


def _exit_when_orphaned(parent_pid: int, period_s: float = 0.5) -> None:
    """End this worker once its parent has died (killed, say): the spheres it would compute have
    nobody to collect them, and it would hold its memory for good. An orphan is adopted by
    another process, so its parent's pid changes."""
    while os.getppid() == parent_pid:
        time.sleep(period_s)
    os._exit(1)


@contextlib.contextmanager
def _executor(workers: int, scheduler: str | None) -> Iterator[Executor | None]:
    """A Dask cluster's executor, `workers` spawned processes (JAX is not fork-safe), or None for this process."""
    if scheduler is not None:
        distributed = importlib.import_module("distributed")  # optional: pip install "dask[distributed]"
        with distributed.Client(scheduler) as client:
            yield client.get_executor()
    elif workers > 1:
        threads = max(1, (os.cpu_count() or 1) // workers)
        executor = ProcessPoolExecutor(
            workers, mp_context=multiprocessing.get_context("spawn"), initializer=_start_worker, initargs=(threads,)
        )
        try:
            yield executor
        except BaseException:
            executor.shutdown(wait=False, cancel_futures=True)  # after Ctrl-C, don't wait for queued spheres
            raise
        executor.shutdown()
    else:
        yield None


def _computed(executor: Executor | None, tasks: Sequence[_Task]) -> Iterator[list]:
    """The tasks' results as they complete: here one after another, or all submitted to `executor`."""
    if executor is None:
        return map(_compute, tasks)
    return (future.result() for future in as_completed([executor.submit(_compute, task) for task in tasks]))


def _manifest(axes: dict[str, np.ndarray], aircraft_name: str, aircraft_json: str, model_json: str) -> dict:
    """What a build makes: the grid's axes (float64, as JSON keeps it exactly), aircraft, model and file schema.

    A (mu, alpha_TPP) build's manifest is the one of the versions before C_T and M_H axes, so
    their unfinished builds resume.
    """
    return {
        "schema_version": schema_version_of(tuple(name for name in axes if name in OPTIONAL_AXES)),
        **{name: np.asarray(values, dtype=np.float64).tolist() for name, values in axes.items()},
        "aircraft_name": aircraft_name,
        "aircraft_json": aircraft_json,
        "model_json": model_json,
    }


def _is_same_build(db: SphereDatabase, manifest: dict) -> bool:
    """Whether the finished database `db` is the one `manifest` describes (grid compared in db's dtype)."""
    axes = _parts.grid_axes(manifest)
    same_grid = db.axes == axes and all(
        np.array_equal(np.asarray(getattr(db, name)), np.asarray(manifest[name], dtype=getattr(db, name).dtype))
        for name in axes
    )
    metadata = ("schema_version", "aircraft_name", "aircraft_json", "model_json")
    return same_grid and all(getattr(db, name) == manifest[name] for name in metadata)


def _assemble(folder: pathlib.Path, manifest: dict, aircraft: Rotorcraft, model: dict) -> SphereDatabase:
    """The database of the folder's spheres, every one verified again and laid out alike."""
    spheres = _parts.completed(folder, manifest)
    grid = _parts.grid_shape(manifest)
    if len(spheres) != math.prod(grid):
        raise RuntimeError(f"{folder} lost spheres while the build was running; run the build again to redo them")
    first = spheres[(0,) * len(grid)]
    for index, sphere in spheres.items():
        _check_sphere(sphere, first, _where(manifest, index))
    spl_db = np.stack([spheres[index]["spl_db"] for index in np.ndindex(grid)])
    # C_T and M_H given to the sphere function (radiation_sphere's keywords) are what the
    # spheres hold: a grid axis, or one value; without them, the aircraft's (T = W, eq 5.1).
    sphere_kwargs = model["sphere_kwargs"]
    rotor = {name: np.asarray(manifest[name]) if name in manifest else sphere_kwargs.get(name)
             for name in OPTIONAL_AXES}
    return SphereDatabase.from_arrays(
        mu=np.asarray(manifest["mu"]),
        alpha_tpp=np.asarray(manifest["alpha_tpp"]),
        psi=first["psi"],
        theta=first["theta"],
        band_hz=first["band_hz"],
        spl_db=spl_db.reshape(*grid, *first["spl_db"].shape),
        radius_ft=first["radius_ft"],
        aircraft=aircraft,
        model=model,
        **rotor,
    )


def _rotor_grid(name: str, values) -> np.ndarray | float | None:
    """`build`'s C_T or M_H: None, one value (a float) or a grid axis of two or more (float64)."""
    if values is None:
        return None
    values = np.asarray(values, dtype=np.float64)
    if values.ndim > 1:
        raise ValueError(f"{name} must be a number or a 1-D grid, got shape {values.shape}")
    values = values.reshape(-1)
    _checks.rotor_axis(name, values)  # refuses NaN, values out of range and a grid not ascending
    return float(values[0]) if values.size == 1 else values


def _finished(path: pathlib.Path, manifest: dict) -> SphereDatabase:
    existing = load(path)
    if not _is_same_build(existing, manifest):
        other, other_x64 = _in_other_precision(manifest)
        if _is_same_build(existing, other):
            raise PrecisionMismatchError(f"{path} already holds this sphere database", other_x64)
        raise ValueError(f"{path} already holds a different sphere database; remove it or build to another path")
    return existing


def build(
    ac: Rotorcraft,
    *,
    mu: Float[ArrayLike, " n_mu"],
    alpha_tpp: Float[ArrayLike, " n_alpha"],
    path: str | os.PathLike[str],
    thrust_coefficient: float | Float[ArrayLike, " n_ct"] | None = None,
    hover_tip_mach: float | Float[ArrayLike, " n_mh"] | None = None,
    sphere_fn: SphereFunction | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    chunk: int | None = None,
    float64: bool | None = None,
    max_spheres: int = MAX_SPHERES,
    **sphere_kwargs,
) -> SphereDatabase:
    """Compute the spheres of every grid point and write the database to `path` (netCDF).

    **Arguments:**

    - `ac`: the helicopter; `mu`, `alpha_tpp` (rad): the grid, each strictly ascending; mu in
      [0, 1) (0, hover, is accepted), alpha_TPP in (-90, 90) deg.
    - `thrust_coefficient`, `hover_tip_mach`: C_T and M_H of the spheres, passed to `sphere_fn`
      under these names: None (the sphere function's default, the aircraft's), one value, or a
      strictly ascending grid (C_T > 0, 0 < M_H < 1) that becomes an axis of the database
      (`SphereDatabase.axes`). A grid of one value is that value.
    - `path`: the database file. While the build runs, its spheres are saved one file each in
      the folder ``<path>.parts`` (see `build_status`); the file is written, atomically, when all
      are done, and the folder removed.
    - `sphere_fn(ac, mu, alpha_tpp, **sphere_kwargs)`: returns an object with `spl_db`
      (n_psi, n_theta, n_band), `psi`, `theta`, `band_hz` and `radius_ft`, as
      `qsam_jax.source.radiation_sphere` (the default) does. In other processes it must be
      importable by name (a module-level function).
    - `workers`: local processes to spread the spheres over (spawned: JAX is not fork-safe);
      `scheduler`: instead, the address of a Dask distributed scheduler, e.g.
      ``"tcp://10.0.0.1:8786"`` (its workers need qsam_jax and `sphere_fn` installed).
    - `progress`: show a progress bar with ETA (tqdm); `chunk`: grid points per task sent to a
      worker (default 1; more spares task overhead for cheap spheres).
    - `float64`: compute the spheres in float64 (True) or float32 (False); None (the default):
      in this process's JAX precision (`jax_enable_x64`). The source model's float32 spheres
      agree with its float64 ones to within 0.1 dB within 30 dB of a sphere's maximum and 0.05 dB
      within 60 dB (the tolerances tests/source/test_sphere.py asserts), in about half the time. Only the spheres' computation is in that precision: the database's
      arrays are in the caller's (float64 under `jax_enable_x64`), its grid exact.
    - `sphere_kwargs`: JSON-serialisable parameters for `sphere_fn`; with its name, the float
      precision (``"float64"``: true or false) and the library version they are the database's
      `model_json` (so is a single C_T or M_H, as one of them; grids are the database's axes).
    - `max_spheres`: the most grid points a build takes before it refuses (default 20,000:
      about 7 hours at the default sphere's ~1.3 s of one core each); raise it for a bigger one.

    **Resuming:** calling `build` again with the same arguments resumes an interrupted build:
    saved spheres that verify are kept, anything damaged or half-written is computed again.
    A build resumes only in the float precision it was started in.
    The result is identical (same `checksum`) to an uninterrupted build. A finished database at
    `path` made with the same arguments is loaded and returned.

    **One at a time:** a build holds the lock of its parts folder (``<path>.parts/build.lock``,
    recording its pid and host) while it writes there; a second build of the same `path` is
    refused while the first runs. A lock left by a killed build on this host is taken over.

    **Raises:** `ValueError` for a bad grid or option, a parts folder or file at `path` that
    belongs to a different database, or a sphere with non-finite levels or a layout unlike the
    others; `PrecisionMismatchError` (a `ValueError`) for a database or parts folder at `path`
    that is this one computed in the other float precision; `BuildLockedError` (a
    `FileExistsError`) while another build holds the folder's lock, naming the lock file, its
    holder and how to clear a stale lock; whatever `sphere_fn` raises (with a note saying where
    the saved spheres are).
    """
    path = pathlib.Path(path)
    axes = {
        "mu": np.asarray(check_number("mu", mu), dtype=np.float64),
        "alpha_tpp": np.asarray(check_number("alpha_tpp", alpha_tpp, "rad"), dtype=np.float64),
    }
    _checks.advance_ratio(axes["mu"])
    _checks.tip_path_plane_angle(axes["alpha_tpp"])
    for name, values in (("thrust_coefficient", thrust_coefficient), ("hover_tip_mach", hover_tip_mach)):
        values = _rotor_grid(name, values)
        if isinstance(values, float):  # one value: a keyword of every sphere, as the others are
            sphere_kwargs[name] = values
        elif values is not None:
            axes[name] = values
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers = {workers!r} must be a positive integer")
    _check_size(axes, max_spheres, workers)
    if scheduler is not None and workers != 1:
        raise ValueError("give workers (local processes) or scheduler (a Dask cluster), not both")
    if chunk is not None and not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk = {chunk!r} must be None or a positive integer")
    model_to_json(sphere_kwargs, argument="sphere_kwargs")
    sphere_fn = default_sphere_fn() if sphere_fn is None else sphere_fn
    if float64 is not None and not isinstance(float64, bool):
        raise ValueError(f"float64 = {float64!r} must be None, True or False")
    x64 = bool(jax.config.jax_enable_x64) if float64 is None else float64
    model = {
        "sphere_fn": f"{sphere_fn.__module__}:{sphere_fn.__qualname__}",
        "sphere_kwargs": sphere_kwargs,
        "float64": x64,
        "qsam_jax_version": __version__,
    }
    aircraft_name, aircraft_json, *_ = aircraft_metadata(ac)
    manifest = _manifest(axes, aircraft_name, aircraft_json, model_to_json(model))
    folder = _parts.folder_of(path)

    if path.exists():
        existing = _finished(path, manifest)
        if folder.is_dir():  # left if the last build stopped right after writing the file
            with contextlib.suppress(_parts.BuildLockedError), _parts.locked(folder):  # held: its build removes it
                shutil.rmtree(folder)
        return existing

    folder.mkdir(parents=True, exist_ok=True)
    with _parts.locked(folder):
        if path.exists():  # another build finished it since the check above
            existing = _finished(path, manifest)
            shutil.rmtree(folder)
            return existing
        db = _build_locked(path, folder, manifest, ac, model, sphere_fn, workers, scheduler, progress, chunk, x64)
        shutil.rmtree(folder)  # the lock's file with it: the lock is released just after
    return db


class PrecisionMismatchError(ValueError):
    """The database or unfinished build at the path is this one computed in the other float precision."""

    def __init__(self, what: str, float64: bool, hint: str | None = None):
        self.what, self.float64 = what, float64  # float64: the precision of what is there
        hint = hint or f"pass float64={float64} to use it"
        super().__init__(f"{what}, computed in {_precision(float64)}: {hint}, or remove it or build to another path")


def _check_precision(folder: pathlib.Path, manifest: dict) -> None:
    """Refuse to resume, in the other float precision, a build that is otherwise this one."""
    if not (folder / _parts.MANIFEST).is_file():
        return
    other, other_x64 = _in_other_precision(manifest)
    if _parts.read_manifest(folder) == other:
        raise PrecisionMismatchError(f"{folder} holds an unfinished build of this database", other_x64)


def _in_other_precision(manifest: dict) -> tuple[dict, bool]:
    """`manifest` with its model's float precision flipped, and that precision (True: float64)."""
    model = json.loads(manifest["model_json"])
    other_x64 = not model["float64"]
    return {**manifest, "model_json": model_to_json({**model, "float64": other_x64})}, other_x64


def _precision(x64: bool) -> str:
    return "float64" if x64 else "float32"


def _build_locked(path, folder, manifest, ac, model, sphere_fn, workers, scheduler, progress, chunk, x64):
    """`build`'s work, holding the lock of `folder`: compute the missing spheres, then write the database."""
    _check_precision(folder, manifest)
    _parts.open_folder(folder, manifest)
    done = _parts.completed(folder, manifest)
    grid = _parts.grid_shape(manifest)
    axes = _parts.grid_axes(manifest)
    todo = [index for index in np.ndindex(grid) if index not in done]
    portable_ac = jax.tree.map(np.asarray, ac)
    step = chunk or 1
    points = [
        (
            index,
            manifest["mu"][index[0]],
            manifest["alpha_tpp"][index[1]],
            {name: manifest[name][i] for name, i in zip(axes[2:], index[2:], strict=True)},
        )
        for index in todo
    ]
    tasks = [
        _Task(sphere_fn, portable_ac, tuple(points[i : i + step]), model["sphere_kwargs"], x64)
        for i in range(0, len(points), step)
    ]
    reference = next(iter(done.values()), None)
    with tqdm(total=math.prod(grid), initial=len(done), unit="sphere", desc=path.name, disable=not progress) as bar:
        try:
            with _executor(workers, scheduler) as executor:
                for results in _computed(executor, tasks):
                    for index, sphere in results:
                        _check_sphere(sphere, reference, _where(manifest, index))
                        reference = sphere if reference is None else reference
                        _parts.write_sphere(folder, manifest, index, sphere)
                        bar.update()
        except BaseException as error:
            error.add_note(f"the spheres saved so far are in {folder}; calling build again resumes from them")
            raise
    db = _assemble(folder, manifest, ac, model)
    db.save(path)
    return db


@dataclasses.dataclass(frozen=True)
class BuildStatus:
    """An unfinished build: its parts folder, grid, what it makes, and which spheres are saved."""

    folder: pathlib.Path
    mu: np.ndarray
    alpha_tpp: np.ndarray
    complete: np.ndarray  # (n_mu, n_alpha[, n_ct][, n_mh]) bool: saved and verified
    aircraft_name: str
    aircraft_json: str
    model_json: str
    schema_version: int
    thrust_coefficient: np.ndarray | None = None  # the C_T axis, if the grid has one
    hover_tip_mach: np.ndarray | None = None  # the M_H axis, if the grid has one


def build_status(path: str | os.PathLike[str]) -> BuildStatus:
    """The progress of the build of the database `path` (or of its ``.parts`` folder), read from disk.

    **Raises:** `ValueError` if there is no such build folder.
    """
    folder = _parts.folder_of(pathlib.Path(path))
    manifest = _parts.read_manifest(folder)
    complete = np.zeros(_parts.grid_shape(manifest), dtype=bool)
    for index in _parts.completed(folder, manifest):
        complete[index] = True
    return BuildStatus(
        folder=folder,
        mu=np.asarray(manifest["mu"]),
        alpha_tpp=np.asarray(manifest["alpha_tpp"]),
        complete=complete,
        aircraft_name=manifest["aircraft_name"],
        aircraft_json=manifest["aircraft_json"],
        model_json=manifest["model_json"],
        schema_version=manifest["schema_version"],
        **{name: np.asarray(manifest[name]) for name in OPTIONAL_AXES if name in manifest},
    )
