"""The compiled kernels' build, cache and fallback (`qsam_jax._native`), on a kernel of the library.

The Farassat kernel stands for every `NativeKernel`: its library is cached under a name that
changes with whatever changes the binary, built atomically and readable like an installed
library, reused rather than rebuilt, and built without OpenMP where the compiler lacks it.
`xla_gradient` gives the XLA path's derivatives, in reverse and in forward mode.
"""

import pathlib
import stat
import subprocess

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from qsam_jax import _native
from qsam_jax._cache import cache_dir
from qsam_jax.source import _fast_farassat

KERNEL = _fast_farassat.KERNEL
needs_kernel = pytest.mark.skipif(not KERNEL.available(), reason="no C++ compiler here: nothing is built")


@needs_kernel
def test_a_built_library_is_reused_not_recompiled(monkeypatch):
    path = KERNEL.state["path"]
    # No temporary file of this library is left (the shared cache may hold other builds' in flight).
    assert path.exists() and not list(path.parent.glob(f"{path.stem}.*.tmp.so"))

    def refuse(*_):
        raise AssertionError("recompiled")

    monkeypatch.setattr(KERNEL, "state", {})
    monkeypatch.setattr(_native, "_build", refuse)
    assert KERNEL.available()
    assert KERNEL.state["path"] == path


@needs_kernel
def test_the_library_name_depends_on_the_source_the_compiler_the_cpu_and_the_flags(monkeypatch, tmp_path):
    version = _native._compiler_version(_native._compiler())
    here = _native._library_path(version, KERNEL.source, _native.FLAGS)
    other_flags = _native._library_path(version, KERNEL.source, (*_native.FLAGS, "-DANOTHER"))
    edited = tmp_path / KERNEL.source.name
    edited.write_bytes(KERNEL.source.read_bytes() + b"\n// edited\n")
    other_source = _native._library_path(version, edited, _native.FLAGS)
    monkeypatch.setattr(_native, "_cpu_identity", lambda: "another CPU")
    other_cpu = _native._library_path(version, KERNEL.source, _native.FLAGS)
    other_compiler = _native._library_path(version + "another release", KERNEL.source, _native.FLAGS)
    assert len({here, other_flags, other_source, other_cpu, other_compiler}) == 5
    assert here.parent == cache_dir() / "native" and here.name.startswith("farassat_kernel_")


def fake_compiler(monkeypatch, *, openmp: bool):
    """Stand in for the compiler: write the output as a linker would (mode 0600 + x bits), or
    fail as one without OpenMP does when given -fopenmp. Returns the commands it was given."""
    commands = []

    def run(command, **_):
        if "--version" in command:
            return subprocess.CompletedProcess(command, 0, "fake c++ 1.0\n", "")
        commands.append(command)
        if "-fopenmp" in command and not openmp:
            return subprocess.CompletedProcess(command, 1, "", "clang: error: unsupported option '-fopenmp'")
        target = pathlib.Path(command[command.index("-o") + 1])
        target.write_bytes(b"\x7fELF")
        target.chmod(target.stat().st_mode | 0o111)
        return subprocess.CompletedProcess(command, 0, "", "")

    monkeypatch.setattr(_native.subprocess, "run", run)
    return commands


def test_a_built_library_is_readable_like_an_installed_one(monkeypatch, tmp_path):
    """Written under a temporary name from `mkstemp` (mode 0600) and renamed: it ends up 0755,
    readable by other users of a shared cache, and no temporary file is left."""
    fake_compiler(monkeypatch, openmp=True)
    path = tmp_path / "native" / "farassat_kernel_test.so"
    _native._build(["c++"], path, KERNEL.source, _native.FLAGS)
    assert stat.S_IMODE(path.stat().st_mode) == 0o755
    assert [p.name for p in path.parent.iterdir()] == [path.name]


def test_a_compiler_without_openmp_gets_a_single_threaded_build(monkeypatch, tmp_path):
    monkeypatch.setenv("QSAM_JAX_CACHE", str(tmp_path))
    commands = fake_compiler(monkeypatch, openmp=False)
    with pytest.warns(RuntimeWarning, match="without OpenMP"):
        path = _native._built_library(["c++"], KERNEL.source)
    assert path.exists() and path.parent == tmp_path / "native"
    assert [("-fopenmp" in c, "-fopenmp-simd" in c) for c in commands] == [(True, False), (False, True)]
    # Found in the cache the next time: not built again, and the warning repeats (one thread).
    with pytest.warns(RuntimeWarning, match="without OpenMP"):
        assert _native._built_library(["c++"], KERNEL.source) == path
    assert len(commands) == 2


def test_a_failure_that_is_not_openmp_s_is_reported_and_caches_nothing(monkeypatch, tmp_path):
    monkeypatch.setenv("QSAM_JAX_CACHE", str(tmp_path))
    commands = []

    def broken(command, **_):
        if "--version" in command:
            return subprocess.CompletedProcess(command, 0, "fake c++ 1.0\n", "")
        commands.append(command)
        return subprocess.CompletedProcess(command, 1, "", "No space left on device")

    monkeypatch.setattr(_native.subprocess, "run", broken)
    with pytest.raises(RuntimeError, match="No space left"):
        _native._built_library(["c++"], KERNEL.source)
    assert len(commands) == 1 and not list((tmp_path / "native").iterdir())


def test_xla_gradient_is_the_kernel_forward_and_the_xla_reverse_mode():
    # A "kernel" with the same values as the XLA function but another (non-differentiable) route.
    def kernel(x, n):
        return jax.pure_callback(lambda v: np.asarray(v) ** n, jax.ShapeDtypeStruct(x.shape, x.dtype), x)

    def xla(x, n):
        return x**n

    power = _native.xla_gradient(kernel, xla, nondiff_argnums=(1,))
    x = jnp.linspace(0.5, 2.0, 5)
    np.testing.assert_allclose(power(x, 3), x**3, rtol=1e-15)
    np.testing.assert_allclose(jax.grad(lambda v: jnp.sum(power(v, 3)))(x), 3.0 * x**2, rtol=1e-15)
    np.testing.assert_allclose(jax.jit(jax.grad(lambda v: jnp.sum(power(v, 3))))(x), 3.0 * x**2, rtol=1e-15)


def test_xla_gradient_differentiates_in_forward_mode_and_to_second_order():
    """jax.jvp, jax.jacfwd and a Hessian (forward over reverse) through the non-differentiable
    "kernel": the XLA function's derivatives, d x^3 = 3 x^2 dx, d^2 / dx^2 = 6 x."""
    calls = []

    def kernel(x, n):
        calls.append(n)
        return jax.pure_callback(lambda v: np.asarray(v) ** n, jax.ShapeDtypeStruct(x.shape, x.dtype), x)

    power = _native.xla_gradient(kernel, lambda x, n: x**n, nondiff_argnums=(1,))
    x, dx = jnp.linspace(0.5, 2.0, 5), jnp.linspace(1.0, -1.0, 5)
    value, tangent = jax.jvp(lambda v: power(v, 3), (x,), (dx,))
    np.testing.assert_allclose(value, x**3, rtol=1e-15)
    np.testing.assert_allclose(tangent, 3.0 * x**2 * dx, rtol=1e-15)
    assert calls, "the value is the kernel's"
    np.testing.assert_allclose(jax.jit(jax.jacfwd(lambda v: power(v, 3)))(x), jnp.diag(3.0 * x**2), rtol=1e-15)
    hessian = jax.jacfwd(jax.grad(lambda v: jnp.sum(power(v, 3))))(x)
    np.testing.assert_allclose(hessian, jnp.diag(6.0 * x), rtol=1e-15)
