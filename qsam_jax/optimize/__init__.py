"""Low-noise approach design with gradients (Appendix D).

- `ground_average_table`: SPL_av^Ground(z, mu, alpha_TPP) of one trajectory element over a
  ground plane moving with the helicopter, from the project's own mapping (eq D.2).
- `SemiEmpiricalModel` (eq D.3, D.4) and `TableModel` (the table interpolated), both
  `AbstractGroundNoiseModel`s: `model(z_ft, mu, alpha_tpp) -> dB`, differentiable.
- `Waypoints`: piecewise-linear z(x) and V^2/2(x) trajectories (eq D.7, D.8);
  `insert_waypoint`, `straight_waypoints`.
- `semi_empirical_objective`, `SemiEmpiricalObjective`: F of eq D.8, in dB.
- `minimize_noise`, `Bounds`, `OptimizationResult`, `continuation`: constrained gradient
  optimisation, multi-start, and the n -> n + 1 waypoint continuation of Appendix D.
- `appendix_d_study`: Fig. D.4 / D.5, beside the seed's numbers.
"""

from ._full_chain import (
    FullChainConstraints, FullChainObjective, capacity_constraints, full_chain_constraints, full_chain_element_counts,
    full_chain_objective, full_chain_trajectory, grid_constraints, segment_durations, waypoint_segments, waypoints_of,
)
from ._full_chain_minimize import chapter5_start, minimize_full_chain
from ._minimize import CONSTRAINT_TOL, Bounds, OptimizationResult, continuation, minimize_noise
from ._models import AbstractGroundNoiseModel, SemiEmpiricalModel, TableModel, bvi_trend_db, height_law_db
from ._table import DEFAULT_PLANE, element_trajectory, ground_average_table, steady_flight_path_angle
from ._objective import SemiEmpiricalObjective, semi_empirical_objective
from ._study import SEED_FIG_D4_DB, AppendixDStudy, appendix_d_study, classify
from ._waypoints import Waypoints, insert_waypoint, straight_waypoints

__all__ = [
    "CONSTRAINT_TOL",
    "DEFAULT_PLANE",
    "SEED_FIG_D4_DB",
    "AppendixDStudy",
    "AbstractGroundNoiseModel",
    "Bounds",
    "OptimizationResult",
    "SemiEmpiricalModel",
    "SemiEmpiricalObjective",
    "TableModel",
    "Waypoints",
    "appendix_d_study",
    "bvi_trend_db",
    "classify",
    "continuation",
    "element_trajectory",
    "ground_average_table",
    "height_law_db",
    "insert_waypoint",
    "minimize_noise",
    "semi_empirical_objective",
    "steady_flight_path_angle",
    "straight_waypoints",
    "FullChainConstraints",
    "FullChainObjective",
    "capacity_constraints",
    "full_chain_constraints",
    "full_chain_element_counts",
    "full_chain_objective",
    "full_chain_trajectory",
    "grid_constraints",
    "segment_durations",
    "waypoint_segments",
    "waypoints_of",
    "chapter5_start",
    "minimize_full_chain",
]
