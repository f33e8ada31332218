"""Natural cubic splines as cardinal weights: the value at a query is a fixed linear combination of the data.

The second derivatives of a natural cubic spline through (t_j, y_j) are linear in y, M = S y
(S from the tridiagonal system with M_0 = M_{n-1} = 0), so the spline's value at q is w(q) . y
with w(q) a row of weights that depends on the knots and q only. Interpolating a table along
several axes is then one contraction of the table with one weight row per axis (C2 in each
query, so a gradient method sees no kinks), and the weights of a fixed set of knots are
computed once.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float


def _second_derivative_matrix(knots: np.ndarray) -> np.ndarray:
    """S (n, n) with M = S y the natural spline's second derivatives at the knots."""
    n = knots.size
    s = np.zeros((n, n))
    if n < 3:
        return s  # one knot: a constant; two: a straight line
    h = np.diff(knots)
    a = np.zeros((n - 2, n - 2))
    b = np.zeros((n - 2, n))
    for i in range(1, n - 1):
        r = i - 1
        a[r, r] = (h[i - 1] + h[i]) / 3.0
        if r > 0:
            a[r, r - 1] = h[i - 1] / 6.0
        if r < n - 3:
            a[r, r + 1] = h[i] / 6.0
        b[r, i - 1] = 1.0 / h[i - 1]
        b[r, i] = -1.0 / h[i - 1] - 1.0 / h[i]
        b[r, i + 1] = 1.0 / h[i]
    s[1:-1] = np.linalg.solve(a, b)
    return s


class NaturalSpline(eqx.Module):
    """Cardinal weights of the natural cubic spline on strictly increasing `knots`.

    `weights(q)` (n,) is the row w(q) with spline(q) = w(q) . y for any data y on the knots;
    queries outside [knots[0], knots[-1]] are clamped onto it (the spline is held at its end
    values there, with a zero derivative).
    """

    knots: Float[Array, " n"]
    second_derivatives: Float[Array, "n n"]

    def __init__(self, knots: ArrayLike):
        knots_np = np.asarray(knots, dtype=float)
        if knots_np.ndim != 1 or knots_np.size < 1 or np.any(np.diff(knots_np) <= 0):
            raise ValueError(f"knots = {knots_np!r} must be a non-empty, strictly increasing 1-D array")
        self.knots = jnp.asarray(knots_np)
        self.second_derivatives = jnp.asarray(_second_derivative_matrix(knots_np))

    def weights(self, q: Float[ArrayLike, "*b"]) -> Float[Array, "*b n"]:
        t = self.knots
        n = t.shape[0]
        q = jnp.asarray(q, dtype=t.dtype)
        if n == 1:
            return jnp.ones((*q.shape, 1), dtype=t.dtype)
        q = jnp.clip(q, t[0], t[-1])
        # The interval: a count of interior knots at or below q (cheaper to compile than a search).
        j = jnp.sum((q[..., None] >= t[1:-1]).astype(jnp.int32), axis=-1)
        h = t[j + 1] - t[j]
        b = (q - t[j]) / h
        a = 1.0 - b
        k = jnp.arange(n)
        s = self.second_derivatives
        c_a, c_b = (h**2 / 6.0) * (a**3 - a), (h**2 / 6.0) * (b**3 - b)
        return (jnp.where(k == j[..., None], a[..., None], 0.0) + jnp.where(k == j[..., None] + 1, b[..., None], 0.0)
                + c_a[..., None] * s[j] + c_b[..., None] * s[j + 1])

    def __call__(self, q: Float[ArrayLike, ""], y: Float[ArrayLike, " n *rest"]) -> Float[Array, " *rest"]:
        """The spline through `y` (leading axis on the knots) at `q` (any shape: the result has q's
        shape followed by y's trailing ones)."""
        return jnp.tensordot(self.weights(q), jnp.asarray(y, dtype=self.knots.dtype), axes=1)
