"""Ground noise figures for the command line: an SEL contour map with the ground track (Fig. 5.9)
and SLA time histories at chosen observers (Fig. 5.9's lower panels).

Minimal on purpose; the ground plotting module may absorb them.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._style import as_numpy, new_figure

# Contour steps of the seed's SEL maps are a few dB; 2 dB keeps a 30 dB range readable.
_SEL_STEP_DB = 2.0


def sel_contour_map(noise, traj=None, *, marked=None, title: str | None = None) -> Figure:
    """Filled SEL contours over an observer plane, the ground track, and marked observers.

    **Arguments:**

    - `noise`: a `qsam_jax.ground.GroundNoise` mapped on an `ObserverPlane`.
    - `traj`: the mapped `Trajectory`; its control points' ground track (x, y) is drawn over
      the plane, the helicopter flying toward -x.
    - `marked`: optional mapping name -> (x, y, z) ft of observers to label (e.g.
      `qsam_jax.ground.SEED_OBSERVERS`).
    - `title`: the axes' title; SEL_av is appended.
    """
    plane = noise.observers
    sel = as_numpy(plane.grid(noise.sel_db))  # (n_x, n_y)
    unit = "dBA" if noise.weighting == "A" else "dB"
    top = np.ceil(np.max(sel) / _SEL_STEP_DB) * _SEL_STEP_DB
    levels = np.arange(top - 15 * _SEL_STEP_DB, top + 0.5 * _SEL_STEP_DB, _SEL_STEP_DB)
    x, y = as_numpy(plane.x_ft), as_numpy(plane.y_ft)
    aspect = (y[-1] - y[0]) / max(x[-1] - x[0], 1.0)
    fig, axes = new_figure(1, 1, width_in=9.0, height_in=max(2.5, 9.0 * aspect + 1.2))
    ax = axes[0, 0]
    filled = ax.contourf(x, y, sel.T, levels=levels, cmap="viridis", extend="both")
    ax.contour(x, y, sel.T, levels=levels[::2], colors="k", linewidths=0.4)
    fig.colorbar(filled, ax=ax, label=f"SEL ({unit})")
    if traj is not None:
        valid = np.asarray(traj.valid, dtype=bool)
        ax.plot(as_numpy(traj.x_ft)[valid], as_numpy(traj.y_ft)[valid], "w--", linewidth=1.2, label="ground track")
        ax.legend(loc="lower right")
    for name, (ox, oy, _) in (marked or {}).items():
        ax.plot(ox, oy, "wo", markeredgecolor="k")
        ax.annotate(name, (ox, oy), textcoords="offset points", xytext=(5, 5), color="w")
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])
    ax.invert_xaxis()  # flown toward -x: the flight reads left to right (Fig. 5.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x along the approach axis (ft)")
    ax.set_ylabel("y, advancing side > 0 (ft)")
    ax.set_title(f"{title + ': ' if title else ''}SEL$_{{av}}$ = {float(noise.sel_av_db):.1f} {unit}")
    return fig


def level_histories(noise, *, title: str | None = None) -> Figure:
    """SLA against observer time at each observer of `noise` (mapped with `n_time`), one line each,
    labelled by the observers' names where they have them."""
    if noise.level_db is None:
        raise ValueError("noise has no time histories: map with n_time set (not None)")
    obs = noise.observers
    names = getattr(obs, "names", None) or tuple(f"observer {i}" for i in range(obs.points.shape[0]))
    unit = "dBA" if noise.weighting == "A" else "dB"
    fig, axes = new_figure(1, 1, width_in=8.0, height_in=4.0)
    ax = axes[0, 0]
    time, level = as_numpy(noise.time_s), as_numpy(noise.level_db)
    for name, row, sel in zip(names, level, as_numpy(noise.sel_db), strict=True):
        ax.plot(time, np.where(np.isfinite(row), row, np.nan), label=f"{name} (SEL {sel:.1f} {unit})")
    finite = level[np.isfinite(level)]
    if finite.size:
        ax.set_ylim(max(finite.min(), finite.max() - 50.0), finite.max() + 3.0)
    ax.set_xlabel("observer time $t_{obs}$ (s), 0 when the helicopter is above x = 0")
    ax.set_ylabel(f"SLA ({unit})")
    ax.grid(True, alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    return fig
