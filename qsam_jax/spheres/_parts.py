"""The folder an unfinished build keeps its spheres in, one verifiable file per grid point.

```
DB.nc.parts/
    manifest.json               what is being built: grid, aircraft, model, schema version
    build.lock                  the running build's pid, host and start (see `locked`)
    sphere_0003_0012.npz        the sphere at (mu[3], alpha_tpp[12]) and its own checksum
    sphere_0003_0012_0001.npz   ... at (mu[3], alpha_tpp[12], thrust_coefficient[1]), with a C_T axis
    ...
```

Every file appears whole or not at all (`qsam_jax._io.atomic_path`); a sphere counts only if
its checksum, which covers the build's manifest and its grid point, verifies, so a damaged
file, or one from another build, is computed again rather than used. One build writes a folder
at a time: `locked` refuses a second.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import pathlib
import socket
import zipfile
from collections.abc import Iterator

import numpy as np

from .._io import atomic_path
from ._checksum import content_checksum
from ._schema import GRID_AXES

try:
    import fcntl
except ImportError:  # not POSIX: the lock is the file alone
    fcntl = None

SUFFIX = ".parts"
MANIFEST = "manifest.json"
LOCK = "build.lock"
SPHERE_ARRAYS = ("spl_db", "psi", "theta", "band_hz", "radius_ft")  # what a sphere part holds

Index = tuple[int, ...]  # (mu index, alpha_tpp index[, C_T index][, M_H index])


class BuildLockedError(FileExistsError):
    """Another build holds the lock of the parts folder (see `locked`)."""


def grid_axes(manifest: dict) -> tuple[str, ...]:
    """The axes of the build's grid (mu, alpha_tpp, then C_T and M_H where it has them)."""
    return tuple(name for name in GRID_AXES if name in manifest)


def grid_shape(manifest: dict) -> tuple[int, ...]:
    return tuple(len(manifest[name]) for name in grid_axes(manifest))


def folder_of(path: pathlib.Path) -> pathlib.Path:
    """The parts folder of the database file `path` (``DB.nc`` -> ``DB.nc.parts``); a folder stays itself."""
    return path if path.name.endswith(SUFFIX) else path.with_name(path.name + SUFFIX)


def _manifest_text(manifest: dict) -> str:
    return json.dumps(manifest, sort_keys=True, indent=1) + "\n"


def _digest(manifest: dict) -> str:
    return hashlib.sha256(_manifest_text(manifest).encode()).hexdigest()


def open_folder(folder: pathlib.Path, manifest: dict) -> None:
    """Start `folder` with `manifest`, or check that the build already in it is this one.

    Temporary files a killed build left behind are removed: call it holding the folder's lock.
    """
    existing = folder / MANIFEST
    if existing.is_file():
        found = read_manifest(folder)
        if found != manifest:
            differ = sorted(key for key in {*manifest, *found} if manifest.get(key) != found.get(key))
            raise ValueError(
                f"{folder} holds an unfinished build of a different database (it differs in {', '.join(differ)}); "
                "remove the folder, or build to another path"
            )
    else:
        folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(existing) as temporary:
            temporary.write_text(_manifest_text(manifest), encoding="utf-8")
    for leftover in folder.glob(".*.partial*"):
        leftover.unlink(missing_ok=True)


def read_manifest(folder: pathlib.Path) -> dict:
    """The manifest of the build in `folder`; `ValueError` if there is none."""
    try:
        return json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise ValueError(f"{folder} is not a sphere database build folder (no readable {MANIFEST})") from error


def _file(folder: pathlib.Path, index: Index) -> pathlib.Path:
    return folder / f"sphere_{'_'.join(f'{i:04d}' for i in index)}.npz"


def _checksum(manifest: dict, index: Index, sphere: dict[str, np.ndarray]) -> str:
    grid_point = tuple(manifest[name][i] for name, i in zip(grid_axes(manifest), index, strict=True))
    return content_checksum(
        [("grid_point", grid_point), *((name, sphere[name]) for name in SPHERE_ARRAYS)],
        [("build", _digest(manifest))],
    )


def write_sphere(folder: pathlib.Path, manifest: dict, index: Index, sphere: dict[str, np.ndarray]) -> None:
    """Save the sphere at grid point `index`, with its checksum, atomically."""
    with atomic_path(_file(folder, index)) as temporary:
        np.savez(temporary, **sphere, checksum=np.array(_checksum(manifest, index, sphere)))


def read_sphere(folder: pathlib.Path, manifest: dict, index: Index) -> dict[str, np.ndarray] | None:
    """The sphere saved at grid point `index`, or None if there is none or it does not verify."""
    try:
        with np.load(_file(folder, index), allow_pickle=False) as saved:
            sphere = {name: saved[name] for name in SPHERE_ARRAYS}
            recorded = str(saved["checksum"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # missing, truncated or not an npz archive
        return None
    return sphere if recorded == _checksum(manifest, index, sphere) else None


def completed(folder: pathlib.Path, manifest: dict) -> dict[Index, dict[str, np.ndarray]]:
    """Every sphere of the build in `folder` that is saved and verifies, by grid point."""
    spheres = {index: read_sphere(folder, manifest, index) for index in np.ndindex(grid_shape(manifest))}
    return {index: sphere for index, sphere in spheres.items() if sphere is not None}


# --- the lock ----------------------------------------------------------------------------------


def _holder_text() -> str:
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    return json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started_utc": started}) + "\n"


def _read_holder(path: pathlib.Path) -> dict | None:
    """The holder a lock file records, or None (none yet, or being written)."""
    try:
        holder = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return holder if isinstance(holder, dict) else None


def _refusal(path: pathlib.Path, holder: dict | None, why: str = "") -> BuildLockedError:
    if holder is None:
        who = "another process (it is writing its record)"
    else:
        who = f"pid {holder.get('pid')} on host {holder.get('host')!r} (since {holder.get('started_utc')})"
    return BuildLockedError(
        f"{path.parent} is being written by another build: {who} holds its lock {path}{why}. Two builds must not "
        f"write one parts folder: wait for that build to finish, or build to another path; if that build is no "
        f"longer running (a stale lock), delete {path}"
    )


def _same_file(fd: int, path: pathlib.Path) -> bool:
    try:
        named = os.stat(path)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (held.st_dev, held.st_ino) == (named.st_dev, named.st_ino)


@contextlib.contextmanager
def locked(folder: pathlib.Path) -> Iterator[None]:
    """Hold the lock of the build in `folder` (which must exist) while the block runs.

    The lock is the file ``build.lock`` in the folder, recording the holder's pid, host and
    start time, with an exclusive `flock` on it (POSIX) for as long as the block runs. The
    kernel drops the flock when its process ends, however it ends, so a lock file on this host
    whose flock is free was left by a killed build (its pid no longer alive) and is taken over.
    A lock recorded by another host is refused even with its flock free (whether that build
    runs cannot be checked from here, and a shared file system need not carry flocks between
    machines), as is any lock file where there is no flock (not POSIX). On leaving, the file is
    removed.

    **Raises:** `BuildLockedError` (a `FileExistsError`) naming the lock file, the holder's pid
    and host, and how to clear a stale lock.
    """
    path = folder / LOCK
    host = socket.gethostname()
    for _ in range(100):  # the file can be removed between opening and locking it (its holder leaving)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            if fcntl is not None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    raise _refusal(path, _read_holder(path)) from None
                if not _same_file(fd, path):
                    os.close(fd)
                    continue
            holder = _read_holder(path)
            if holder is not None and (fcntl is None or holder.get("host") != host):
                raise _refusal(path, holder, "" if fcntl is None else " (another host's lock)")
            os.ftruncate(fd, 0)
            os.pwrite(fd, _holder_text().encode(), 0)
        except BaseException:
            os.close(fd)
            raise
        break
    else:
        raise BuildLockedError(f"could not take the lock {path}: it keeps being removed and made again")
    try:
        yield
    finally:
        # Removed before it is unlocked: whoever opened it meanwhile finds it is no longer the lock.
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        os.close(fd)
