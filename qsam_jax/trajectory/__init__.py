"""Trajectories: segments, backward-chained control points, maneuvers and wind (Ch. 3.5, 5.1.4, 5.3, App. C)."""

from ._build import END_X_FT, MAX_CONTROL_POINTS, approach, build
from ._io import write_control_points
from ._maneuvers import (
    PATH_ANGLES,
    PRESETS,
    Maneuver,
    ManeuverHistory,
    ManeuverProfile,
    maneuver,
    maneuver_trajectory,
)
from ._segments import Segment
from ._sigmoids import (
    double_sigmoid_delta_v,
    double_sigmoid_half_width,
    double_sigmoid_peak_jerk,
    double_sigmoid_speed,
    sigmoid_flight_path,
)
from ._trajectory import CONTROL_POINT_FIELDS, SegmentInterfaces, Trajectory
from ._wind import (
    STRATEGIES,
    WindState,
    air_from_ground,
    ground_from_air,
    strategy1_effective_inflow_change,
    strategy1_rate_of_sink_small_angle,
    strategy1_tip_path_plane_small_angle,
    wind_state,
)

__all__ = [
    "END_X_FT",
    "MAX_CONTROL_POINTS",
    "PATH_ANGLES",
    "PRESETS",
    "Maneuver",
    "ManeuverHistory",
    "ManeuverProfile",
    "double_sigmoid_delta_v",
    "double_sigmoid_half_width",
    "double_sigmoid_peak_jerk",
    "double_sigmoid_speed",
    "maneuver",
    "maneuver_trajectory",
    "sigmoid_flight_path",
    "CONTROL_POINT_FIELDS",
    "Segment",
    "SegmentInterfaces",
    "Trajectory",
    "approach",
    "build",
    "write_control_points",
    "STRATEGIES",
    "WindState",
    "air_from_ground",
    "ground_from_air",
    "strategy1_effective_inflow_change",
    "strategy1_rate_of_sink_small_angle",
    "strategy1_tip_path_plane_small_angle",
    "wind_state",
]
