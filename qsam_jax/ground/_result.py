"""The result of mapping a trajectory's noise to the ground: `GroundNoise`."""

from __future__ import annotations

import equinox as eqx
import numpy as np
import xarray as xr
from jaxtyping import Array, Float

from ._observers import AbstractObservers


class GroundNoise(eqx.Module):
    """The ground noise of a trajectory at a set of observers.

    - `sel_db` (n_obs,): SEL at each observer (eq 5.5), dB (dBA for A-weighting) re 1 s.
    - `sel_av_db` (): the area-averaged SEL_av (eq 5.6, C.9).
    - `level_db` (n_obs, n_t): SLA time histories on `time_s` (n_t,), the common uniform
      grid spanning every arrival (Appendix C); -inf where nothing has arrived yet or any
      more. `None` when `map_noise` ran with `n_time=None`.
    - `arrival_time_s`, `element_level_db` (n_obs, n_cp): each element's arrival time t_obs
      (eq C.8) and level SLA_n at each observer, the raw series the histories interpolate
      (invalid elements included, to be masked with `traj.valid`); `None` with `n_time=None`.
    - `observers`: the observers mapped to; `observers.grid(sel_db)` lays a plane out as
      (n_x, n_y).
    - `weighting`: `"A"` or `"Z"`.
    """

    sel_db: Float[Array, " n_obs"]
    sel_av_db: Float[Array, ""]
    level_db: Float[Array, "n_obs n_t"] | None
    time_s: Float[Array, " n_t"] | None
    arrival_time_s: Float[Array, "n_obs n_cp"] | None
    element_level_db: Float[Array, "n_obs n_cp"] | None
    observers: AbstractObservers
    weighting: str = eqx.field(static=True)

    def to_dataset(self) -> xr.Dataset:
        """The results as an `xarray.Dataset` over `"observer"` (and `"time"`, `"control_point"`).

        Observer positions are the `x_ft`, `y_ft`, `z_ft` coordinates; every variable carries
        `units` and `long_name`.
        """
        unit = "dBA" if self.weighting == "A" else "dB"
        points = np.asarray(self.observers.points)
        coords = {f"{axis}_ft": ("observer", points[:, k], {"units": "ft"}) for k, axis in enumerate("xyz")}
        data = {
            "sel_db": (
                "observer", np.asarray(self.sel_db), {"units": unit, "long_name": "sound exposure level (eq 5.5)"}
            ),
            "sel_av_db": ((), np.asarray(self.sel_av_db), {"units": unit, "long_name": "area-averaged SEL (eq 5.6)"}),
        }
        if self.level_db is not None:
            coords["time_s"] = ("time", np.asarray(self.time_s), {"units": "s"})
            data["level_db"] = (
                ("observer", "time"), np.asarray(self.level_db), {"units": unit, "long_name": "SLA time history"}
            )
            data["arrival_time_s"] = (
                ("observer", "control_point"), np.asarray(self.arrival_time_s),
                {"units": "s", "long_name": "arrival time of each element (eq C.8)"},
            )
            data["element_level_db"] = (
                ("observer", "control_point"), np.asarray(self.element_level_db),
                {"units": unit, "long_name": "level SLA_n of each element"},
            )
        attrs = {"title": "qsam_jax ground noise (Appendix C)", "weighting": self.weighting}
        return xr.Dataset(data, coords=coords, attrs=attrs)
