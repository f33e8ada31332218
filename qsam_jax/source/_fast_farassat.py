"""A compiled CPU kernel for `_farassat.xla_pressure_at_observers` (XLA FFI), drop-in.

`pressure_at_observers` takes the arguments and returns the values of the XLA path
`_farassat.xla_pressure_at_observers` (eq 2.19, 2.20 per source sample; knots on each
observer's grid relative to its distance; the C^1 cubic Hermite with three-point slopes; summed
over the sources; the least 1 - M_r of each source). XLA on CPU has no good form for the sequential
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

Build, cache and fallback: `qsam_jax._native` (built on first use into the cache folder's
``native/``; the XLA path without a compiler, with ``QSAM_JAX_NO_NATIVE=1`` or on a non-CPU
backend). Gradients (`_native.xla_gradient`): the forward pass is the kernel, the backward pass
`jax.vjp` of the XLA path, so gradients are exactly the XLA path's. Under `vmap` the kernel
runs once per batch element (``vmap_method="sequential"``).
"""

from __future__ import annotations

import pathlib

import jax
import jax.numpy as jnp

from .. import _native
from . import _farassat

KERNEL = _native.NativeKernel(
    pathlib.Path(__file__).with_name("_farassat_kernel.cc"),
    {jnp.float32: ("qsam_farassat_f32", "QsamFarassatF32"), jnp.float64: ("qsam_farassat_f64", "QsamFarassatF64")},
    "Farassat kernel",
)


def _kernel(observers, reference, window_start, window_step, source_time_start, source_time_step,
            source_time_residual, sources, sound_speed, n_t):
    """The FFI call, with the observer constants computed exactly as `_farassat` computes them."""
    dtype = observers.dtype
    n_tau = source_time_residual.size
    # As in _farassat.xla_pressure_at_observers and _knot_grid:
    start_index = (source_time_start - window_start) / window_step
    step_ratio = source_time_step / window_step
    sound_speed_steps = sound_speed * window_step
    hi, lo = _farassat.exact_product_split(step_ratio, n_tau)
    start_floor = jnp.floor(start_index)
    params = jnp.stack([start_floor, start_index - start_floor, hi, lo, sound_speed_steps, window_step], axis=-1)
    position, velocity, acceleration, force, force_rate = (jnp.moveaxis(x, -1, 1) for x in sources)
    n_obs, n_src = observers.shape[0], position.shape[0]
    call = jax.ffi.ffi_call(
        KERNEL.target(dtype),
        (jax.ShapeDtypeStruct((n_obs, n_t), dtype), jax.ShapeDtypeStruct((n_obs, n_src), dtype)),
        vmap_method="sequential",
    )
    pressure, min_doppler = call(
        observers, reference, params, source_time_residual, position, velocity / sound_speed,
        acceleration / sound_speed, force, force_rate, jnp.asarray(sound_speed, dtype),
    )
    return _farassat.PA_PER_PSF * pressure, jnp.min(min_doppler, axis=0)


_native_fn = _native.xla_gradient(
    _kernel, lambda *a: _farassat.xla_pressure_at_observers(*a[:-1], n_t=a[-1]), nondiff_argnums=(9,)
)
_native_jit = jax.jit(_native_fn, static_argnums=(9,))


def pressure_at_observers(
    observers, reference, window_start, window_step, source_time_start, source_time_step, source_time_residual,
    sources, sound_speed, *, n_t,
):
    """`_farassat.xla_pressure_at_observers` (same arguments and results) by the compiled kernel.

    Pressure (Pa, n_obs x n_t) at t_j = window_start + j window_step + |x - reference| / c, and
    the least 1 - M_r of each source over all observers. Falls back to the XLA path where the
    kernel is unavailable (module docstring) or JAX's default backend is not the CPU; the kernel
    takes float32 and float64 only.
    """
    arrays = (observers, reference, window_start, window_step, source_time_start, source_time_step,
              source_time_residual, tuple(sources), sound_speed)
    # The FFI targets are registered for the CPU only: on a GPU or TPU backend, the XLA path.
    if not KERNEL.runs(jnp.result_type(observers)):
        return _farassat.xla_pressure_at_observers(*arrays, n_t=n_t)
    return _native_jit(*arrays, n_t)
