"""BVI source model (seed ch. 2.2): the induced velocity of the prescribed tip-vortex wake
(Biot–Savart with a Scully core, eq 2.15) and the loading noise of compact lift dipoles
(Farassat formulation 1A, eq 2.18–2.20), on radiation spheres with their average power P_av (eq 2.21)."""

from ._acoustics import (
    CompactDipoles,
    acoustic_pressure,
    band_mean_square,
    hub_position,
    observer_windows,
    rotor_dipoles,
    sound_pressure_level_db,
)
from ._airloads import (
    BladeAirloads,
    blade_airloads,
    blade_element_lift,
    induced_normal_velocity,
    lifting_line_points,
    span_stations,
    tangential_velocity,
)
from ._biot_savart import segment_induced_velocity, segment_velocity
from ._bvi_geometry import BVIIntersections, blade_vortex_intersections, trace_mach_number
from ._loading_noise import loading_noise
from ._model import BVISourceModel, OperatingState, operating_state
from ._power import average_power_db, cell_area_weights, check_sphere_grid
from ._sphere import RadiationSphere, radiation_sphere, sphere_grid, sphere_observers
from ._wake import TipVortexWake, beddoes_inflow, core_radius, prescribed_wake, vortex_circulation, wake_height

__all__ = [
    "BVIIntersections",
    "BVISourceModel",
    "BladeAirloads",
    "CompactDipoles",
    "OperatingState",
    "RadiationSphere",
    "TipVortexWake",
    "acoustic_pressure",
    "average_power_db",
    "band_mean_square",
    "beddoes_inflow",
    "blade_airloads",
    "blade_element_lift",
    "blade_vortex_intersections",
    "cell_area_weights",
    "check_sphere_grid",
    "core_radius",
    "hub_position",
    "induced_normal_velocity",
    "lifting_line_points",
    "loading_noise",
    "observer_windows",
    "operating_state",
    "prescribed_wake",
    "radiation_sphere",
    "rotor_dipoles",
    "segment_induced_velocity",
    "segment_velocity",
    "sound_pressure_level_db",
    "span_stations",
    "sphere_grid",
    "sphere_observers",
    "tangential_velocity",
    "trace_mach_number",
    "vortex_circulation",
    "wake_height",
]
