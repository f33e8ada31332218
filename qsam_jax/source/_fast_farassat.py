"""A compiled CPU kernel for `_farassat._pressure_at_observers` (XLA FFI), drop-in.

`pressure_at_observers` takes the arguments and returns the values of
`_farassat._pressure_at_observers` (eq 2.19, 2.20 per source sample; knots on each observer's
grid relative to its distance; the C^1 cubic Hermite with three-point slopes; summed over the
sources; the least 1 - M_r of each source). XLA on CPU has no good form for the sequential
merge of knots and grid points (it spends ~120 core-ns per observer, source and grid point on
the histogram, cumulative sum and gathers); `_farassat_kernel.cc`, next to this file, does the
merge as a loop, evaluating each interval's cubic at the grid points it holds (a few ns each).

The kernel performs the XLA path's floating-point operations in the same order (the observer
constants, among them the exact split of the step ratio, are computed here by the XLA path's own
functions), so float64 agrees with it to rounding (measured: 1.5e-13 of the peak pressure on
the default AH-1 sphere's inputs, where h = q_{k+1} - q_k of knot positions ~1e4 steps loses
digits in both) and float32 keeps the reception times to ~1e-5 of a step as that path does
(measured: 9e-6 of the peak pressure from the XLA float32 path). It is compiled without
-ffast-math and with -ffp-contract=off (no fused multiply-adds the XLA path would not make
either; -fno-math-errno and -fno-trapping-math only let sqrt, floor and ceil vectorise). It
computes the pressure only at the source samples whose cubic reaches the window, plus the
neighbours its slopes need: the knots are sorted while M_r < 1, so the result is unchanged.

Build: on first use the source is compiled with the system C++ compiler ($CXX, else ``c++``)
with OpenMP (threads over observers; ``OMP_NUM_THREADS`` sets how many) and ``-march=native``
into ``qsam_jax.spheres.cache_dir()`` (``$QSAM_JAX_CACHE``, ``$XDG_CACHE_HOME/qsam_jax`` or
``~/.cache/qsam_jax``), under a name hashing the source, the flags, the compiler's version, the
JAX version (its FFI headers) and the CPU (machine, model name and instruction-set flags: a
``-march=native`` library must not run on another CPU). It is written under a temporary name
and renamed, so concurrent builds (spawned build workers) never load a half-written file. If
the compiler is missing or fails, one warning names the reason and the XLA path is used;
``QSAM_JAX_NO_NATIVE=1`` asks for the XLA path.

Gradients (`jax.custom_vjp`): the forward pass is the kernel, the backward pass `jax.vjp` of
the XLA path (it recomputes the forward pass), so gradients are exactly the XLA path's. Under
`vmap` the kernel runs once per batch element (``vmap_method="sequential"``).
"""

from __future__ import annotations

import ctypes
import functools as ft
import hashlib
import os
import pathlib
import platform
import shlex
import shutil
import subprocess
import tempfile
import threading
import warnings

import jax
import jax.numpy as jnp

from . import _farassat

_SOURCE = pathlib.Path(__file__).with_name("_farassat_kernel.cc")
_FLAGS = (
    "-O3", "-march=native", "-std=c++17", "-shared", "-fPIC", "-fopenmp",
    "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off",
)
_TARGETS = {jnp.dtype(jnp.float32): "qsam_farassat_f32", jnp.dtype(jnp.float64): "qsam_farassat_f64"}
_SYMBOLS = {"qsam_farassat_f32": "QsamFarassatF32", "qsam_farassat_f64": "QsamFarassatF64"}
_LOCK = threading.Lock()
_STATE: dict[str, object] = {}  # "ready": bool once decided; "library", "path", "reason"


def _compiler() -> list[str] | None:
    command = shlex.split(os.environ.get("CXX", "")) or ["c++"]
    return command if shutil.which(command[0]) else None


def _cpu_identity() -> str:
    """The machine, the CPU model name and its instruction-set flags (Linux: /proc/cpuinfo)."""
    fields = {}
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    return "|".join([platform.machine(), platform.processor(), fields.get("model name", ""), fields.get("flags", "")])


def _library_path(compiler: list[str], source: pathlib.Path = _SOURCE) -> pathlib.Path:
    """Where `source`'s library is cached (also used by `_fast_biot_savart` for its kernel)."""
    from ..spheres._small import cache_dir  # not at import: spheres imports source

    version = subprocess.run([*compiler, "--version"], capture_output=True, text=True, check=True).stdout
    digest = hashlib.sha256()
    for part in (source.read_bytes(), " ".join(_FLAGS).encode(), version.encode(), jax.__version__.encode(),
                 _cpu_identity().encode()):
        digest.update(part + b"\0")
    return cache_dir() / "native" / f"{source.stem.lstrip('_')}_{digest.hexdigest()[:24]}.so"


def _build(compiler: list[str], path: pathlib.Path, source: pathlib.Path = _SOURCE) -> None:
    """Compile to a temporary name in the same folder, then rename: atomic for concurrent builders."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp.so", dir=path.parent)
    os.close(handle)
    try:
        command = [*compiler, *_FLAGS, f"-I{jax.ffi.include_dir()}", str(source), "-o", temporary]
        # A compile takes seconds; a hung compiler must not hang the import (TimeoutExpired: the XLA path).
        done = subprocess.run(command, capture_output=True, text=True, timeout=600)
        if done.returncode:
            raise RuntimeError(f"`{' '.join(command)}` failed:\n{done.stderr[-2000:]}")
        # mkstemp made it 0600 and the linker only adds execute bits: make the library readable
        # by whoever may read the cache folder, as an installed shared library is.
        os.chmod(temporary, 0o755)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def _load(source: pathlib.Path = _SOURCE, symbols: dict[str, str] | None = None,
          state: dict[str, object] | None = None, kernel_name: str = "Farassat kernel") -> bool:
    """Build (or find) the library and register its FFI targets once per process; False: use XLA.

    By default this module's kernel; `_fast_biot_savart` passes its own source, symbols and state.
    """
    symbols = _SYMBOLS if symbols is None else symbols
    state = _STATE if state is None else state  # looked up at call time (tests replace _STATE)
    with _LOCK:
        if "ready" in state:
            return bool(state["ready"])
        try:
            compiler = _compiler()
            if compiler is None:
                raise RuntimeError(f"no C++ compiler found ($CXX = {os.environ.get('CXX')!r}, else `c++`)")
            path = _library_path(compiler, source)
            if not path.exists():
                _build(compiler, path, source)
            library = ctypes.cdll.LoadLibrary(str(path))
            for target, symbol in symbols.items():
                jax.ffi.register_ffi_target(target, jax.ffi.pycapsule(getattr(library, symbol)), platform="cpu")
        except (OSError, RuntimeError, subprocess.SubprocessError, AttributeError) as error:
            state.update(ready=False, reason=str(error))
            warnings.warn(
                f"qsam_jax: the compiled {kernel_name} is unavailable, using the slower XLA path: {error}",
                RuntimeWarning,
                stacklevel=4,
            )
            return False
        state.update(ready=True, library=library, path=path)
        return True


def native_available() -> bool:
    """Whether `pressure_at_observers` runs the compiled kernel (``QSAM_JAX_NO_NATIVE=1``: never)."""
    return os.environ.get("QSAM_JAX_NO_NATIVE", "") in ("", "0") and _load()


def _kernel(observers, reference, window_start, window_step, source_time_start, source_time_step,
            source_time_residual, sources, sound_speed, n_t):
    """The FFI call, with the observer constants computed exactly as `_farassat` computes them."""
    dtype = observers.dtype
    n_tau = source_time_residual.size
    # As in _farassat._pressure_at_observers and _knot_grid:
    start_index = (source_time_start - window_start) / window_step
    step_ratio = source_time_step / window_step
    sound_speed_steps = sound_speed * window_step
    hi, lo = _farassat._exact_product_split(step_ratio, n_tau)
    start_floor = jnp.floor(start_index)
    params = jnp.stack([start_floor, start_index - start_floor, hi, lo, sound_speed_steps, window_step], axis=-1)
    position, velocity, acceleration, force, force_rate = (jnp.moveaxis(x, -1, 1) for x in sources)
    n_obs, n_src = observers.shape[0], position.shape[0]
    call = jax.ffi.ffi_call(
        _TARGETS[jnp.dtype(dtype)],
        (jax.ShapeDtypeStruct((n_obs, n_t), dtype), jax.ShapeDtypeStruct((n_obs, n_src), dtype)),
        vmap_method="sequential",
    )
    pressure, min_doppler = call(
        observers, reference, params, source_time_residual, position, velocity / sound_speed,
        acceleration / sound_speed, force, force_rate, jnp.asarray(sound_speed, dtype),
    )
    return _farassat.PA_PER_PSF * pressure, jnp.min(min_doppler, axis=0)


@ft.partial(jax.custom_vjp, nondiff_argnums=(9,))
def _native(observers, reference, window_start, window_step, source_time_start, source_time_step,
            source_time_residual, sources, sound_speed, n_t):
    return _kernel(observers, reference, window_start, window_step, source_time_start, source_time_step,
                   source_time_residual, sources, sound_speed, n_t)


def _native_forward(*args):
    *arrays, n_t = args
    return _kernel(*arrays, n_t), tuple(arrays)


def _native_backward(n_t, arrays, cotangent):
    _, vjp = jax.vjp(lambda *a: _farassat._pressure_at_observers(*a, n_t=n_t), *arrays)
    return vjp(cotangent)


_native.defvjp(_native_forward, _native_backward)
_native_jit = jax.jit(_native, static_argnums=(9,))


def pressure_at_observers(
    observers, reference, window_start, window_step, source_time_start, source_time_step, source_time_residual,
    sources, sound_speed, *, n_t,
):
    """`_farassat._pressure_at_observers` (same arguments and results) by the compiled kernel.

    Pressure (Pa, n_obs x n_t) at t_j = window_start + j window_step + |x - reference| / c, and
    the least 1 - M_r of each source over all observers. Falls back to the XLA path where the
    kernel is unavailable (module docstring) or JAX's default backend is not the CPU; the kernel
    takes float32 and float64 only.
    """
    arrays = (observers, reference, window_start, window_step, source_time_start, source_time_step,
              source_time_residual, tuple(sources), sound_speed)
    # The FFI targets are registered for the CPU only: on a GPU or TPU backend, the XLA path.
    on_cpu = jax.default_backend() == "cpu"
    if jnp.dtype(jnp.result_type(observers)) not in _TARGETS or not on_cpu or not native_available():
        return _farassat._pressure_at_observers(*arrays, n_t=n_t)
    return _native_jit(*arrays, n_t)
