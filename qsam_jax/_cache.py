"""The cache folder: where built kernels (`qsam_jax._native`) and cached sphere databases live."""

from __future__ import annotations

import os
import pathlib


def cache_dir() -> pathlib.Path:
    """Where cached files live: ``$QSAM_JAX_CACHE``, else ``$XDG_CACHE_HOME/qsam_jax``, else
    ``~/.cache/qsam_jax``."""
    if "QSAM_JAX_CACHE" in os.environ:
        return pathlib.Path(os.environ["QSAM_JAX_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or pathlib.Path.home() / ".cache"
    return pathlib.Path(base) / "qsam_jax"
