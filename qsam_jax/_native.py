"""Compiled CPU kernels (XLA FFI): built on first use, cached, loaded once, with an XLA fallback.

A `NativeKernel` is one C++ source file next to the module that calls it, exporting one XLA FFI
handler per float dtype. Its first use in a process compiles the source with the system C++
compiler ($CXX, else ``c++``) at `FLAGS` (OpenMP threads; ``OMP_NUM_THREADS`` sets how many;
``-march=native``) into ``qsam_jax.spheres.cache_dir() / "native"`` (``$QSAM_JAX_CACHE``,
``$XDG_CACHE_HOME/qsam_jax`` or ``~/.cache/qsam_jax``), under a name hashing the source, the
flags, the compiler's version, the JAX version (its FFI headers) and the CPU (machine, model name
and instruction-set flags: a ``-march=native`` library must not run on another CPU). The library
is written under a temporary name and renamed, so concurrent builds (spawned build workers)
never load a half-written file. A compiler that refuses -fopenmp gets a second, single-threaded
build (``-fopenmp-simd``: the parallel pragmas are ignored, the simd ones kept), with a warning.
If the compiler is missing or fails, one warning names the reason and the caller's XLA path is
used; ``QSAM_JAX_NO_NATIVE=1`` asks for the XLA path. The FFI targets are registered for the CPU only, so `NativeKernel.runs` is False
on another default backend.

The kernels are compiled without -ffast-math and with -ffp-contract=off (no fused multiply-adds
the XLA paths would not make either; -fno-math-errno and -fno-trapping-math only let sqrt, floor
and ceil vectorise), so that each performs its XLA path's floating-point operations, except
where its module says otherwise (the order of a sum, an exp of its own).

`xla_gradient` pairs a kernel with its XLA path's derivatives: the value is the kernel's, forward
mode (`jax.jvp`, `jax.jacfwd`) takes the XLA path's tangent, and reverse mode its transpose, which
recomputes the XLA path's forward pass in the backward pass (the forward pass is the kernel
alone), so derivatives of either mode are the XLA path's.
"""

from __future__ import annotations

import ctypes
import functools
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
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp

from ._cache import cache_dir

FLAGS = (
    "-O3", "-march=native", "-std=c++17", "-shared", "-fPIC", "-fopenmp",
    "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off",
)
COMPILE_TIMEOUT_S = 600  # a compile takes seconds; a hung compiler must not hang the caller
_LOCK = threading.Lock()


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


def _compiler_version(compiler: list[str]) -> str:
    return subprocess.run(
        [*compiler, "--version"], capture_output=True, text=True, check=True, timeout=COMPILE_TIMEOUT_S
    ).stdout


def _library_path(version: str, source: pathlib.Path, flags: Sequence[str]) -> pathlib.Path:
    """Where `source`'s library built at `flags` by the compiler that reports `version` is cached."""
    digest = hashlib.sha256()
    for part in (source.read_bytes(), " ".join(flags).encode(), version.encode(), jax.__version__.encode(),
                 _cpu_identity().encode()):
        digest.update(part + b"\0")
    return cache_dir() / "native" / f"{source.stem.lstrip('_')}_{digest.hexdigest()[:24]}.so"


def _build(compiler: list[str], path: pathlib.Path, source: pathlib.Path, flags: Sequence[str]) -> None:
    """Compile to a temporary name in the same folder, then rename: atomic for concurrent builders."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp.so", dir=path.parent)
    os.close(handle)
    try:
        command = [*compiler, *flags, f"-I{jax.ffi.include_dir()}", str(source), "-o", temporary]
        done = subprocess.run(command, capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S)
        if done.returncode:
            raise RuntimeError(f"`{' '.join(command)}` failed:\n{done.stderr[-2000:]}")
        # mkstemp made it 0600 and the linker only adds execute bits: make the library readable
        # by whoever may read the cache folder, as an installed shared library is.
        os.chmod(temporary, 0o755)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


SERIAL_FLAGS = tuple("-fopenmp-simd" if f == "-fopenmp" else f for f in FLAGS)  # the simd pragmas still count


def _built_library(compiler: list[str], source: pathlib.Path) -> pathlib.Path:
    """The cached library of `source`, built if missing: with OpenMP, else, where the compiler
    says it has no OpenMP (Apple's clang), single-threaded, with a warning each time it loads."""
    version = _compiler_version(compiler)  # once for both names
    threaded, serial = (_library_path(version, source, flags) for flags in (FLAGS, SERIAL_FLAGS))
    if not threaded.exists() and not serial.exists():
        try:
            _build(compiler, threaded, source, FLAGS)
        except RuntimeError as error:
            # Only OpenMP's absence earns the serial build (a full disk or a bad edit must not
            # leave a cached single-threaded library behind).
            if "openmp" not in str(error).split("failed:", 1)[-1].lower():
                raise
            _build(compiler, serial, source, SERIAL_FLAGS)
    if threaded.exists():
        return threaded
    warnings.warn(f"qsam_jax: {source.name} is built without OpenMP ({compiler[0]} has none), so it runs on one "
                  "thread", RuntimeWarning, stacklevel=5)
    return serial


class NativeKernel:
    """The FFI targets of one C++ source: ``targets`` maps each float dtype to (target, symbol).

    `runs(dtype)` says whether calls in `dtype` go to the compiled kernel (built and registered
    on the first ask, once per process); `target(dtype)` is the name to `jax.ffi.ffi_call`.
    `state` holds "ready" once decided, then "path" or "reason".
    """

    def __init__(self, source: pathlib.Path, targets: dict, name: str):
        self.source = source
        self.targets = {jnp.dtype(dtype): pair for dtype, pair in targets.items()}
        self.name = name
        self.state: dict[str, object] = {}

    def available(self) -> bool:
        """Whether the library is built and its targets registered (``QSAM_JAX_NO_NATIVE=1``: never)."""
        return os.environ.get("QSAM_JAX_NO_NATIVE", "") in ("", "0") and self._load()

    def runs(self, dtype) -> bool:
        """Whether a call in `dtype` uses the kernel: a float dtype it has, on the CPU backend."""
        return jnp.dtype(dtype) in self.targets and jax.default_backend() == "cpu" and self.available()

    def target(self, dtype) -> str:
        return self.targets[jnp.dtype(dtype)][0]

    def _load(self) -> bool:
        with _LOCK:
            if "ready" in self.state:
                return bool(self.state["ready"])
            try:
                compiler = _compiler()
                if compiler is None:
                    raise RuntimeError(f"no C++ compiler found ($CXX = {os.environ.get('CXX')!r}, else `c++`)")
                path = _built_library(compiler, self.source)
                library = ctypes.cdll.LoadLibrary(str(path))
                for target, symbol in self.targets.values():
                    jax.ffi.register_ffi_target(target, jax.ffi.pycapsule(getattr(library, symbol)), platform="cpu")
            except (OSError, RuntimeError, subprocess.SubprocessError, AttributeError) as error:
                self.state.update(ready=False, reason=str(error))
                warnings.warn(
                    f"qsam_jax: the compiled {self.name} is unavailable, using the slower XLA path: {error}",
                    RuntimeWarning,
                    stacklevel=5,
                )
                return False
            self.state.update(ready=True, path=path)
            return True


def xla_gradient(kernel: Callable, xla: Callable, nondiff_argnums: tuple[int, ...] = ()) -> Callable:
    """`kernel` with the derivatives of `xla` (same arguments, same results to rounding), in
    forward mode (`jax.jvp`, `jax.jacfwd`) and reverse mode (`jax.grad`, `jax.vjp`) alike.

    The returned function is a `jax.custom_jvp`: its value is `kernel`'s; its tangent is that of
    `xla` at the same arguments (`nondiff_argnums`: static ones, passed to both), computed under
    `jax.checkpoint` inside a `jax.jit`. Reverse mode transposes that tangent, so the forward
    pass runs the kernel alone (the XLA path's value, unused, is never computed) and the
    backward pass recomputes the XLA path's forward pass and runs its transpose, as `jax.vjp` of
    `xla` would: gradients are the XLA path's.
    """
    nondiff_argnums = tuple(sorted(nondiff_argnums))
    function = jax.custom_jvp(kernel, nondiff_argnums=nondiff_argnums)

    def merged(static, values):
        static_it, values_it = iter(static), iter(values)
        return tuple(next(static_it) if i in nondiff_argnums else next(values_it)
                     for i in range(len(static) + len(values)))

    @functools.partial(jax.jit, static_argnums=0)
    def tangent(static, primals, tangents):
        return jax.jvp(jax.checkpoint(lambda *values: xla(*merged(static, values))), primals, tangents)[1]

    @function.defjvp
    def jvp(*args):
        *static, primals, tangents = args
        # The value through `function` itself, so that the tangent rule can be differentiated again.
        return function(*merged(static, primals)), tangent(tuple(static), tuple(primals), tuple(tangents))

    return function
