"""A compiled CPU kernel for the summed Biot–Savart velocity and its forward-mode derivative.

`summed_velocity_jvp(primals, tangents)` returns what ``jax.jvp(_biot_savart._summed_velocity,
primals, tangents)`` returns: the velocity the straight Scully-core vortex segments induce at the
points (eq 2.15, summed over the segments) and its directional derivative. `blade_airloads` needs
exactly this (the lift and its exact psi-derivative), and XLA on CPU ran it at ~5 GFLOP/s; the
kernel (`_biot_savart_kernel.cc`, next to this file) loops over the segments of each point,
vectorised across segments, with OpenMP threads over points.

Exactness: the value performs `_scully_segment`'s floating-point operations in its order (1 / |r|
as 1 / sqrt, where XLA's rsqrt may differ by an ulp); the sum over segments runs in another order
(SIMD lanes, then across lanes) than the XLA path's blocks of 32; the derivative is the chain
rule of the same formula, its operations not necessarily in the order of JAX's jvp rules. So
float64 agrees with the XLA path to rounding (~1e-13 relative, tests/source/test_biot_savart.py),
float32 within the XLA path's own float32 error. Built, cached and loaded by `qsam_jax._native`
(its docstring: the flags, the cache name, the atomic build, the one warning and the XLA
fallback without a compiler or with ``QSAM_JAX_NO_NATIVE=1``, the XLA path on non-CPU backends).

Derivatives (`_native.xla_gradient` of the primal-and-tangent function): those of the XLA
path's jvp, in reverse mode (the backward pass recomputes the XLA path) and in forward mode
alike, so `blade_airloads` differentiates as the XLA path does. Under `vmap` the
kernel takes the batch as a leading axis of every argument (``vmap_method="broadcast_all"``).
"""

from __future__ import annotations

import pathlib

import jax
import jax.numpy as jnp

from .. import _native
from . import _biot_savart

KERNEL = _native.NativeKernel(
    pathlib.Path(__file__).with_name("_biot_savart_kernel.cc"),
    {jnp.float32: ("qsam_biot_savart_f32", "QsamBiotSavartF32"),
     jnp.float64: ("qsam_biot_savart_f64", "QsamBiotSavartF64")},
    "Biot-Savart kernel",
)


def _xla_jvp(primals, tangents):
    return jax.jvp(_biot_savart._summed_velocity, primals, tangents)


def _kernel(primals, tangents):
    points = primals[0]
    call = jax.ffi.ffi_call(
        KERNEL.target(points.dtype),
        (jax.ShapeDtypeStruct(points.shape, points.dtype),) * 2,
        vmap_method="broadcast_all",
    )
    return tuple(call(*primals, *tangents))


_native_fn = _native.xla_gradient(_kernel, _xla_jvp)


def summed_velocity_jvp(primals, tangents):
    """``jax.jvp(_biot_savart._summed_velocity, primals, tangents)`` by the compiled kernel.

    `primals` = (points (n, 3), start (m, 3), end (m, 3), circulation (m,), core_radius (m,)),
    `tangents` alike; returns (velocity, its tangent), both (n, 3). Falls back to the XLA path
    where the kernel is unavailable, JAX's default backend is not the CPU or the dtype is not
    float32 / float64.
    """
    points, start, end, circulation, core_radius = primals
    n_seg = start.shape[0]
    # The kernel takes one circulation and core radius per segment.
    primals = (points, start, end, jnp.broadcast_to(circulation, (n_seg,)), jnp.broadcast_to(core_radius, (n_seg,)))
    tangents = tuple(jnp.broadcast_to(t, p.shape).astype(p.dtype) for t, p in zip(tangents, primals))
    dtype = jnp.dtype(points.dtype)
    if (
        points.ndim != 2
        or any(jnp.dtype(x.dtype) != dtype for x in (*primals, *tangents))
        or not KERNEL.runs(dtype)
    ):
        return _xla_jvp(primals, tangents)
    return _native_fn(primals, tangents)
