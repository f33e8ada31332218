"""Low-noise approach design: waypoint trajectories per start (Fig. D.4, D.5) and an optimiser's convergence."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from .. import units
from ._style import as_numpy, new_figure


def _trajectories(waypoints) -> dict:
    """{label: (x, z, V in kt)} from a mapping of `Waypoints`, one `Waypoints` or a batch of them."""
    if isinstance(waypoints, Mapping):
        items = list(waypoints.items())
    else:
        items = [(None, waypoints)]
    profiles = {}
    for label, wp in items:
        x, z, v = (as_numpy(getattr(wp, name)) for name in ("x_ft", "z_ft", "airspeed_ft_s"))
        v = np.asarray(units.ft_s_to_kt(v))
        if x.ndim == 1:
            profiles[label] = (x, z, v)
        else:
            profiles.update({f"start {i}": (x[i], z[i], v[i]) for i in range(x.shape[0])})
    return profiles


def waypoint_profiles(waypoints, values_db=None, *, title: str | None = None, unit: str = "dB") -> Figure:
    """Height z(x) and airspeed V(x) of waypoint trajectories, and the objective F of each (Fig. D.4).

    **Arguments:**

    - `waypoints`: a mapping `{label: Waypoints}`, one `Waypoints`, or a batch of them (one per start).
    - `values_db`: the objective of each trajectory (a mapping by label, or a sequence in order),
      shown in the legend and as bars; `None` leaves the third panel out.
    - `title`, `unit`: the figure's title and the objective's unit (dB or dBA).

    **Returns:** the figure: (a) z over x with the waypoints marked, (b) V in knots over x (the
    helicopter flies toward -x) and (c) F per trajectory.
    """
    profiles = _trajectories(waypoints)
    labels = list(profiles)
    if values_db is not None and not isinstance(values_db, Mapping):
        values_db = dict(zip(labels, np.atleast_1d(as_numpy(values_db)).tolist(), strict=True))
    panels = 2 if values_db is None else 3
    fig, axes = new_figure(panels, 1, width_in=8.0, height_in=3.0 * panels)
    height_ax, speed_ax = axes[0, 0], axes[1, 0]
    for label, (x, z, v) in profiles.items():
        shown = label if values_db is None else f"{label or 'trajectory'}: F = {values_db[label]:.1f} {unit}"
        (line,) = height_ax.plot(x, z, marker="o", label=shown)
        speed_ax.plot(x, v, marker="o", color=line.get_color())
    height_ax.set_ylabel("height z (ft)")
    speed_ax.set_ylabel("airspeed V (kt)")
    speed_ax.set_xlabel("x (ft), flown toward -x")
    if any(label is not None for label in labels) or values_db is not None:
        height_ax.legend(fontsize="small")
    if values_db is not None:
        bar_ax = axes[2, 0]
        names = [label or "trajectory" for label in labels]
        bar_ax.bar(names, [values_db[label] for label in labels])
        low = min(values_db.values())
        bar_ax.set_ylim(low - 3.0, max(values_db.values()) + 1.0)
        bar_ax.set_ylabel(f"F ({unit})")
    if title:
        fig.suptitle(title)
    return fig


def optimization_convergence(history, *, title: str | None = None) -> Figure:
    """The objective and the largest constraint violation over an optimiser's iterations.

    **Arguments:** `history`, an `OptimizationResult.history` (`xarray.Dataset` over `iteration`,
    and `start` for a batch) or a mapping `{label: history}`; `title`.

    **Returns:** the figure: (a) the objective (dB) and (b) the largest scaled constraint
    violation (log scale; 0 drawn at the axis floor) against the augmented-Lagrangian update,
    one line per start, the updates that did not run (converged earlier) left out.
    """
    runs = dict(history) if isinstance(history, Mapping) else _runs(history)
    fig, axes = new_figure(2, 1, width_in=8.0, height_in=6.0)
    value_ax, violation_ax = axes[:, 0]
    floor = 1e-12
    for label, run in runs.items():
        ran = np.asarray(run["ran"], dtype=bool)
        iteration = np.asarray(run["iteration"])[ran]
        (line,) = value_ax.plot(iteration, np.asarray(run["value_db"])[ran], marker="o", label=label)
        violation = np.maximum(np.asarray(run["constraint_violation"])[ran], floor)
        violation_ax.semilogy(iteration, violation, marker="o", color=line.get_color())
    value_ax.set_ylabel("objective (dB)")
    violation_ax.set_ylabel("constraint violation")
    violation_ax.set_xlabel("augmented-Lagrangian update")
    if any(label is not None for label in runs):
        value_ax.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def _runs(history) -> dict:
    if "start" in history.dims:
        return {f"start {i}": history.isel(start=i) for i in range(history.sizes["start"])}
    return {None: history}
