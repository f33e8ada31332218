"""Ground observers: the rectangular plane of Fig 5.8 and arbitrary observer lists (section 5.1.4, 5.2.1)."""

import abc
import math
from collections.abc import Mapping

import equinox as eqx
from equinox import AbstractVar
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from .._validation import check_number, check_range

# Section 5.2.1: A on the retreating side, B below the flight path, C on the advancing side.
SEED_OBSERVERS: Mapping[str, tuple[float, float, float]] = {
    "A": (2200.0, -1100.0, 0.0),
    "B": (2200.0, 0.0, 0.0),
    "C": (2200.0, 1100.0, 0.0),
}

# Relative slack when deciding whether a plane edge falls on a multiple of the spacing, so that
# 8000 / 55 style quotients that are integers up to rounding keep their edge point.
_EDGE_RTOL = 1e-9


class AbstractObservers(eqx.Module):
    """Ground observers: positions, the area each one stands for, and how their values lay out.

    `points[i]` is observer i in the ground frame (ft; x along the approach axis, z up);
    `area_weights[i]` its share of the area (ft^2 for a plane) used by the area average of
    eq 5.6; `grid(values)` reshapes a leading observer axis to `shape`.
    """

    points: AbstractVar[Float[Array, "n_obs 3"]]
    area_weights: AbstractVar[Float[Array, " n_obs"]]

    @property
    @abc.abstractmethod
    def shape(self) -> tuple[int, ...]:
        """Layout of the observers (`(n_x, n_y)` for a plane, `(n_obs,)` for a list)."""

    def grid(self, values: ArrayLike) -> Array:
        """`values` with its leading observer axis reshaped to `shape` (later axes kept)."""
        values = jnp.asarray(values)
        return values.reshape(*self.shape, *values.shape[1:])


MAX_OBSERVERS = 1_000_000
_RAY_S = 0.9 / (10_658 * 595)  # the default plane and approach's forward mapping, 2 cores (benchmarks/README.md)
_GRADIENT_BYTES_PER_OBSERVER = 24 * 16 * 8  # the backward pass keeps 24 sums a ray for element_chunk = 16 elements, float64


def _grid_range(lower: float, upper: float, spacing: float) -> tuple[int, int]:
    """The first and last integer k with k * spacing in [lower, upper]."""
    return math.ceil(lower / spacing - _EDGE_RTOL), math.floor(upper / spacing + _EDGE_RTOL)


def _grid_line(lower: float, upper: float, spacing: float) -> np.ndarray:
    """The multiples of `spacing` in [lower, upper] (float64)."""
    first, last = _grid_range(lower, upper, spacing)
    return np.arange(first, last + 1, dtype=np.float64) * spacing


def _cell_widths(line: np.ndarray, lower: float, upper: float) -> np.ndarray:
    """Widths of the cells [midpoint to the previous point, midpoint to the next], the outer
    ones running to the plane's edges: they sum to `upper - lower`."""
    edges = np.concatenate([[lower], 0.5 * (line[1:] + line[:-1]), [upper]])
    return np.diff(edges)


class ObserverPlane(AbstractObservers):
    """A horizontal rectangle of ground observers on a square grid (Fig 5.8).

    The defaults are the seed's plane (section 5.1.4): it begins 1000 ft up-range of the
    landing point (x = -1000 ft), i.e. at x = 0, and runs 8000 ft along the approach axis and
    2000 ft to either side of the flight path, with observers every 55 ft (2.5 R of the AH-1).

    **Arguments:** the rectangle's bounds `x_min_ft`, `x_max_ft`, `y_min_ft`, `y_max_ft`, the
    grid spacing `spacing_ft` and the plane's height `z_ft` (ft).

    **Layout** (our reading where the seed is silent): observers stand at the integer
    multiples of the spacing inside the rectangle, i.e. the grid is registered to the point
    x = 0, y = 0 that the helicopter overflies at t = 0 (section 5.1.4). For the defaults this
    gives 146 x 73 = 10,658 observers, x = 0 ... 7975 ft, y = -1980 ... 1980 ft, with the
    flight path (y = 0) and the seed's observers A, B, C (x = 2200 ft, y = -1100, 0, 1100 ft)
    on grid points. Observer `i_x * n_y + i_y` is at (x_ft[i_x], y_ft[i_y]); `shape` is
    (n_x, n_y).

    **Size:** a plane of more than `max_observers` observers (default 1,000,000) is refused at
    once, with the time and memory mapping it would take; raise `max_observers` to allow it.

    **Area weights:** each observer stands for the cell between the midpoints to its
    neighbours, the outer cells running to the rectangle's edges, so the weights sum to the
    plane's area exactly. When the grid reaches an edge this is the composite trapezoid rule
    (half cells on the edges, quarter cells at the corners).
    """

    x_min_ft: float = eqx.field(static=True, default=0.0)
    x_max_ft: float = eqx.field(static=True, default=8000.0)
    y_min_ft: float = eqx.field(static=True, default=-2000.0)
    y_max_ft: float = eqx.field(static=True, default=2000.0)
    spacing_ft: float = eqx.field(static=True, default=55.0)
    z_ft: float = eqx.field(static=True, default=0.0)
    max_observers: int = eqx.field(static=True, default=MAX_OBSERVERS)

    def __check_init__(self):
        for name in ("x_min_ft", "x_max_ft", "y_min_ft", "y_max_ft", "z_ft"):
            check_range(name, getattr(self, name), units="ft")
        check_range("spacing_ft", self.spacing_ft, 0.0, None, lower_inclusive=False, units="ft")
        for axis in ("x", "y"):
            lower, upper = getattr(self, f"{axis}_min_ft"), getattr(self, f"{axis}_max_ft")
            if not upper > lower:
                raise ValueError(
                    f"{axis}_max_ft = {upper!r} must exceed {axis}_min_ft = {lower!r}: the observer plane has zero area"
                )
            first, last = _grid_range(lower, upper, self.spacing_ft)
            if last < first:
                raise ValueError(
                    f"no multiple of spacing_ft = {self.spacing_ft!r} lies in [{axis}_min_ft, {axis}_max_ft] = "
                    f"[{lower!r}, {upper!r}]: the plane holds no observer"
                )
        n_x, n_y = (last - first + 1 for first, last in (
            _grid_range(self.x_min_ft, self.x_max_ft, self.spacing_ft),
            _grid_range(self.y_min_ft, self.y_max_ft, self.spacing_ft),
        ))
        if not (isinstance(self.max_observers, int) and self.max_observers >= 1):
            raise ValueError(f"max_observers = {self.max_observers!r} must be a positive integer")
        if n_x * n_y > self.max_observers:
            n = n_x * n_y
            raise ValueError(
                f"the plane [x_min_ft, x_max_ft] x [y_min_ft, y_max_ft] = [{self.x_min_ft!r}, {self.x_max_ft!r}] x "
                f"[{self.y_min_ft!r}, {self.y_max_ft!r}] ft holds {n:,} observers ({n_x:,} x {n_y:,} at spacing_ft = "
                f"{self.spacing_ft!r}), more "
                f"than max_observers = {self.max_observers:,}: mapping a Chapter-5 approach on it would take about "
                f"{n * 595 * _RAY_S / 60.0:,.0f} min and its gradient about {n * _GRADIENT_BYTES_PER_OBSERVER / 1e9:,.1f}"
                " GB; use a larger spacing_ft or raise max_observers"
            )

    @property
    def x_ft(self) -> np.ndarray:
        """Grid lines along the approach axis (n_x,), ft."""
        return _grid_line(self.x_min_ft, self.x_max_ft, self.spacing_ft)

    @property
    def y_ft(self) -> np.ndarray:
        """Grid lines across the flight path (n_y,), ft."""
        return _grid_line(self.y_min_ft, self.y_max_ft, self.spacing_ft)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.x_ft.size, self.y_ft.size)

    @property
    def area_ft2(self) -> float:
        """The plane's area A of eq 5.6."""
        return (self.x_max_ft - self.x_min_ft) * (self.y_max_ft - self.y_min_ft)

    @property
    def points(self) -> Float[Array, "n_obs 3"]:
        x, y = np.meshgrid(self.x_ft, self.y_ft, indexing="ij")
        return jnp.asarray(np.stack([x.ravel(), y.ravel(), np.full(x.size, self.z_ft)], axis=-1), dtype=float)

    @property
    def area_weights(self) -> Float[Array, " n_obs"]:
        wx = _cell_widths(self.x_ft, self.x_min_ft, self.x_max_ft)
        wy = _cell_widths(self.y_ft, self.y_min_ft, self.y_max_ft)
        return jnp.asarray(np.outer(wx, wy).ravel(), dtype=float)


class Observers(AbstractObservers):
    """An arbitrary list of observers; build it with `observers`."""

    points: Float[Array, "n_obs 3"]
    area_weights: Float[Array, " n_obs"]
    names: tuple[str, ...] | None = eqx.field(static=True, default=None)

    @property
    def shape(self) -> tuple[int]:
        return (self.points.shape[0],)


def observers(
    xyz: ArrayLike | Mapping[str, ArrayLike],
    area_weights: ArrayLike | None = None,
    names: tuple[str, ...] | None = None,
) -> Observers:
    """Observers at arbitrary positions.

    **Arguments:**

    - `xyz`: positions (n_obs, 3) in ft, or a mapping name -> (x, y, z) such as
      `SEED_OBSERVERS` (the names are then kept).
    - `area_weights`: the area each stands for in the area average; `None` weighs them
      equally (the area average is then the energy mean over the observers).
    - `names`: optional labels, one per observer.
    """
    if isinstance(xyz, Mapping):
        if names is not None:
            raise ValueError("names is given and xyz is a mapping of names: give the names once")
        names, xyz = tuple(xyz), list(xyz.values())
    points = jnp.asarray(check_number("xyz", xyz, units="ft"), dtype=float)
    if points.ndim != 2 or points.shape[-1] != 3 or points.shape[0] == 0:
        raise ValueError(f"xyz has shape {points.shape}: expected (n_obs, 3) observer positions in ft, n_obs >= 1")
    points = check_range("xyz", points, units="ft")
    if area_weights is None:
        weights = jnp.ones(points.shape[0], dtype=points.dtype)
    else:
        weights = jnp.asarray(check_number("area_weights", area_weights, units="ft^2"), dtype=points.dtype)
        if weights.shape != points.shape[:1]:
            raise ValueError(f"area_weights has shape {weights.shape}: expected ({points.shape[0]},), one per observer")
        weights = check_range("area_weights", weights, 0.0, None, units="ft^2")
    if names is not None and len(names) != points.shape[0]:
        raise ValueError(f"names has {len(names)} entries for {points.shape[0]} observers")
    return Observers(points, weights, None if names is None else tuple(names))
