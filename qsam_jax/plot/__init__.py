"""Figures of the Q-SAM chain (matplotlib).

Every function takes data (and the aircraft where the figure computes from it) and returns a
`matplotlib.figure.Figure` made without pyplot: display it in a notebook by returning it, save
it with `fig.savefig(path)`. Nothing here calls `plt.show`. Axes and labels follow the
dissertation's figures, with units.

- `effective_inflow_angle_map`: Fig. 5.7, eq 5.4 over (mu, gamma_EFF).
- `wind_strategy1_parameters`: Fig. 5.24, piloting strategy 1 in a head- or tailwind.
- `wind_strategy2_parameters`: Fig. 5.30, piloting strategy 2.
- `trajectory_profile`: an approach's control points (height, airspeed, alpha_TPP).
- `maneuver_history`: a maneuver flown quasi-statically (Fig. 4.25-style panels).
- `maneuver_simulation`: a flight model's maneuver, trim dashed (Fig. 4.25-4.32).
- `trim_sweep`: longitudinal trim against airspeed and flight path angle (Fig. A.1).
- `sel_contour_map`: SEL over the observer plane with the ground track (Fig. 5.9, 5.17-5.19, 5.26, 5.35).
- `sla_time_histories`: SLA time histories at chosen observers (Fig. 5.9).
- `sel_av_contours`: SEL_av over (mu, R/S) and (mu, gamma) (Fig. 5.16).
- `sel_av_against_wind`: SEL_av against wind speed (Fig. 5.28, 5.32).
"""

from ._ground import nearest_observers, sel_av_against_wind, sel_av_contours, sel_contour_map, sla_time_histories
from ._maneuvers import maneuver_simulation, trim_sweep
from ._performance import effective_inflow_angle_map
from ._trajectory import maneuver_history, trajectory_profile
from ._wind import wind_strategy1_parameters, wind_strategy2_parameters

__all__ = [
    "effective_inflow_angle_map",
    "maneuver_history",
    "maneuver_simulation",
    "nearest_observers",
    "sel_av_against_wind",
    "sel_av_contours",
    "sel_contour_map",
    "sla_time_histories",
    "trajectory_profile",
    "trim_sweep",
    "wind_strategy1_parameters",
    "wind_strategy2_parameters",
]
