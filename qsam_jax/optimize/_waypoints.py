"""Waypoint trajectories of Appendix D: piecewise-linear z(x) and V^2/2(x) between node points (eq D.7, D.8).

The helicopter travels toward decreasing x (the seed's "reverse x direction"), so the first
point is the initial approach fix and the last the final one. On segment i, between points
i - 1 and i, the height z and the specific kinetic energy V^2/2 are linear in x; hence the
segment is straight, with a constant flight path angle and a constant acceleration along it.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import is_concrete


def _as_points(name: str, value) -> Array:
    arr = jnp.asarray(value)
    if not jnp.issubdtype(arr.dtype, jnp.floating):
        arr = arr.astype(float)
    return arr


class Waypoints(eqx.Module):
    """Node points {x_i, z_i, V_i} of an n-segment approach, boundary points included (Appendix D).

    **Fields** (arrays of shape (n + 1,), or (n_starts, n + 1) for a batch of trajectories):

    - `x_ft`: position along the approach axis, strictly decreasing (travel toward -x).
    - `z_ft`: height above the ground.
    - `airspeed_ft_s`: airspeed V (no wind in Appendix D: also the speed along the path).
    - `flat_plate_area_ft2`: optional, shape (n,): the total equivalent flat plate area of each
      segment (an X-force device's added area included, section 5.2.3); `None` flies every
      segment with the aircraft's own.

    Concrete inputs are checked when built: at least two points (one segment), equal lengths,
    x strictly decreasing, z and V finite, V > 0, flat plate areas >= 0 (a `ValueError` names the
    field, its value and what is valid). Traced values (inside `jit`/`grad`) are not checked.
    """

    x_ft: Float[Array, "*b p"]
    z_ft: Float[Array, "*b p"]
    airspeed_ft_s: Float[Array, "*b p"]
    flat_plate_area_ft2: Float[Array, "*b s"] | None = None

    def __init__(self, x_ft: ArrayLike, z_ft: ArrayLike, airspeed_ft_s: ArrayLike,
                 flat_plate_area_ft2: ArrayLike | None = None):
        self.x_ft = _as_points("x_ft", x_ft)
        self.z_ft = _as_points("z_ft", z_ft)
        self.airspeed_ft_s = _as_points("airspeed_ft_s", airspeed_ft_s)
        self.flat_plate_area_ft2 = None if flat_plate_area_ft2 is None else _as_points(
            "flat_plate_area_ft2", flat_plate_area_ft2)

    def __check_init__(self):
        if not is_concrete((self.x_ft, self.z_ft, self.airspeed_ft_s, self.flat_plate_area_ft2)):
            return
        # Under vmap/jax.tree.map the leaves may be other objects (e.g. bool masks): check float arrays only.
        if not all(hasattr(a, "dtype") and jnp.issubdtype(a.dtype, jnp.floating)
                   for a in (self.x_ft, self.z_ft, self.airspeed_ft_s)):
            return
        x, z, v = (np.asarray(a) for a in (self.x_ft, self.z_ft, self.airspeed_ft_s))
        if x.ndim < 1 or x.shape[-1] < 2:
            raise ValueError(
                f"x_ft has shape {x.shape}: a trajectory needs at least two points (one segment), "
                "the boundary points included"
            )
        for name, arr in (("z_ft", z), ("airspeed_ft_s", v)):
            if arr.shape != x.shape:
                raise ValueError(f"{name} has shape {arr.shape}, x_ft {x.shape}: one value per waypoint")
        for name, arr in (("x_ft", x), ("z_ft", z), ("airspeed_ft_s", v)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} = {arr.tolist()!r} holds NaN or inf: waypoints must be finite")
        steps = np.diff(x, axis=-1)
        if np.any(steps >= 0):
            k = np.argwhere(steps >= 0)[0]
            raise ValueError(
                f"x_ft = {x.tolist()!r} is not strictly decreasing (from point {k[-1]} to {k[-1] + 1}: "
                f"{x[tuple(k)]:g} -> {x[tuple(k[:-1]) + (k[-1] + 1,)]:g} ft): the helicopter travels toward "
                "decreasing x, every x_ft must be below the one before"
            )
        if np.any(v <= 0):
            raise ValueError(f"airspeed_ft_s = {v.tolist()!r} must be > 0 ft/s at every waypoint")
        if self.flat_plate_area_ft2 is not None:
            f = np.asarray(self.flat_plate_area_ft2)
            if f.shape != x.shape[:-1] + (x.shape[-1] - 1,):
                raise ValueError(
                    f"flat_plate_area_ft2 has shape {f.shape}: expected {x.shape[:-1] + (x.shape[-1] - 1,)}, one per segment"
                )
            if not np.all(np.isfinite(f)) or np.any(f < 0):
                raise ValueError(f"flat_plate_area_ft2 = {f.tolist()!r} ft^2 must be finite and >= 0")

    @property
    def n_segments(self) -> int:
        return self.x_ft.shape[-1] - 1

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.x_ft.shape[:-1]

    @property
    def horizontal_length_ft(self) -> Float[Array, "*b s"]:
        """x_{i-1} - x_i of each segment (> 0)."""
        return self.x_ft[..., :-1] - self.x_ft[..., 1:]

    @property
    def tan_gamma(self) -> Float[Array, "*b s"]:
        """tan(gamma) = (z_i - z_{i-1}) / (x_{i-1} - x_i) of each segment (the seed's gamma, eq D.8)."""
        return (self.z_ft[..., 1:] - self.z_ft[..., :-1]) / self.horizontal_length_ft

    @property
    def gamma(self) -> Float[Array, "*b s"]:
        """Flight path angle of each straight segment (rad, < 0 in descent): atan of the seed's
        small-angle gamma ~ dz/dx (eq D.8)."""
        return jnp.arctan(self.tan_gamma)

    @property
    def path_length_ft(self) -> Float[Array, "*b s"]:
        """Length of each segment along its path, sqrt(dx^2 + dz^2)."""
        return jnp.hypot(self.horizontal_length_ft, self.z_ft[..., 1:] - self.z_ft[..., :-1])

    @property
    def accel_ft_s2(self) -> Float[Array, "*b s"]:
        """dV/dt along each segment: d(V^2/2)/ds for V^2/2 linear in x, (V_i^2 - V_{i-1}^2) cos(gamma)
        / (2 (x_{i-1} - x_i)) (eq D.8's dV/dt ~ d(V^2/2)/dx, with the path's cos(gamma))."""
        v = self.airspeed_ft_s
        return (v[..., 1:] ** 2 - v[..., :-1] ** 2) / (2.0 * self.path_length_ft)

    @property
    def energy_gradient(self) -> Float[Array, "*b s"]:
        """(1/g) dE/ds = sin(gamma) + (dV/dt)/g along each segment, E = g z + V^2/2 (eq D.7)."""
        return jnp.sin(self.gamma) + self.accel_ft_s2 / units.GRAVITY_FT_S2

    @property
    def duration_s(self) -> Float[Array, "*b s"]:
        """Time on each segment: path length / mean of V over it, 2 s / (V_{i-1} + V_i) (V^2 linear in s)."""
        v = self.airspeed_ft_s
        return 2.0 * self.path_length_ft / (v[..., 1:] + v[..., :-1])


def insert_waypoint(waypoints: Waypoints, segment: int) -> Waypoints:
    """`waypoints` with one more point at the middle of segment `segment` (0-based, in flight order):
    x and z halfway, V^2 halfway (the piecewise-linear z(x) and V^2/2(x) are unchanged, so the
    trajectory and its objective are the same with n + 1 segments; the Appendix-D continuation)."""
    n = waypoints.n_segments
    if waypoints.batch_shape:
        raise ValueError(f"insert_waypoint takes one trajectory, not a batch of shape {waypoints.batch_shape}")
    if not 0 <= int(segment) < n:
        raise ValueError(f"segment = {segment!r} must be an integer in [0, {n - 1}] ({n} segments)")
    i = int(segment)
    x, z, v = waypoints.x_ft, waypoints.z_ft, waypoints.airspeed_ft_s
    mid = lambda a: 0.5 * (a[i] + a[i + 1])  # noqa: E731
    v_mid = jnp.sqrt(0.5 * (v[i] ** 2 + v[i + 1] ** 2))
    f = waypoints.flat_plate_area_ft2
    return Waypoints(
        jnp.insert(x, i + 1, mid(x)), jnp.insert(z, i + 1, mid(z)), jnp.insert(v, i + 1, v_mid),
        None if f is None else jnp.insert(f, i, f[i]),
    )


def straight_waypoints(x_ft: tuple[float, float], z_ft: tuple[float, float], airspeed_ft_s: tuple[float, float],
                       n_segments: int) -> Waypoints:
    """The straight trajectory between two boundary points cut into `n_segments` equal segments
    (x and z linear, V^2 linear): the start Appendix D begins from."""
    if not isinstance(n_segments, (int, np.integer)) or n_segments < 1:
        raise ValueError(f"n_segments = {n_segments!r} must be an integer >= 1")
    s = np.linspace(0.0, 1.0, n_segments + 1)
    v2 = airspeed_ft_s[0] ** 2 + (airspeed_ft_s[1] ** 2 - airspeed_ft_s[0] ** 2) * s
    return Waypoints(x_ft[0] + (x_ft[1] - x_ft[0]) * s, z_ft[0] + (z_ft[1] - z_ft[0]) * s, np.sqrt(v2))
