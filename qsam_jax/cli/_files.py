"""Writing the command line's output files atomically (see `qsam_jax._io.atomic_path`)."""

from __future__ import annotations

import argparse
import functools
import json
import os
import pathlib
import uuid
from collections.abc import Callable

from .._io import atomic_path

SUMMARY = "summary.json"  # written last by every command with an output folder: the marker of a complete run


class OutputFolderError(OSError):
    """An output folder that cannot be made or written (the `qsam` program exits 1, one line)."""


def start_run(out: pathlib.Path) -> list[pathlib.Path]:
    """Ready the output folder `out` before any work; return the folders this made (outermost first).

    It is made if missing and a probe file is written and removed in it, so that a folder that
    cannot be written is found before minutes of computing rather than after. The summary an
    earlier run left there is removed at once: until this run writes its own, last, no marker
    claims that the files beside it are complete -- even if this run is refused a moment later.
    """
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"--out {str(out)!r} is a file, not a folder; name a folder (made if missing)")
    made = [folder for folder in (out, *out.parents) if not folder.exists()][::-1]
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".qsam-write-check-{uuid.uuid4().hex[:12]}"
        probe.write_bytes(b"")
        probe.unlink()
        (out / SUMMARY).unlink(missing_ok=True)
    except OSError as error:
        _remove_empty(made)
        raise OutputFolderError(
            f"--out {str(out)!r} cannot be written ({error.strerror or error}); name a folder you can write to"
        ) from None
    return made


def _remove_empty(folders: list[pathlib.Path]) -> None:
    """Remove `folders` (outermost first) innermost first, as far as they are empty."""
    for folder in reversed(folders):
        try:
            folder.rmdir()
        except OSError:
            return


def with_output_folder(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Decorate a command's `run(args)`: `start_run(args.out)` first; a run that fails or is refused
    leaves no folder it made behind (files it wrote stay, and no summary vouches for them)."""

    @functools.wraps(run)
    def checked(args: argparse.Namespace) -> int:
        made = start_run(args.out)
        try:
            return run(args)
        except BaseException:
            _remove_empty(made)
            raise

    return checked


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write `text` (UTF-8) to `path` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")


def write_json(path: str | os.PathLike[str], data) -> None:
    """Write `data` as indented JSON to `path` atomically."""
    write_text(path, json.dumps(data, indent=2) + "\n")


def write_figure(path: str | os.PathLike[str], figure) -> None:
    """Save a matplotlib `figure` to `path` (format from the suffix) atomically."""
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=120)


def write_dataset(path: str | os.PathLike[str], dataset) -> None:
    """Write an `xarray.Dataset` to a netCDF file at `path` atomically."""
    with atomic_path(path) as temporary:
        dataset.to_netcdf(temporary)
