"""Low-noise approach design: objectives and gradient-based optimisers (Appendix D and beyond)."""

from ._full_chain import (
    capacity_constraints,
    full_chain_constraints,
    full_chain_element_counts,
    full_chain_objective,
    full_chain_trajectory,
    grid_constraints,
    segment_durations,
    waypoint_segments,
    waypoints_of,
)

__all__ = [
    "capacity_constraints",
    "full_chain_constraints",
    "full_chain_element_counts",
    "full_chain_objective",
    "full_chain_trajectory",
    "grid_constraints",
    "segment_durations",
    "waypoint_segments",
    "waypoints_of",
]
