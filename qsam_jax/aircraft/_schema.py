"""What an aircraft TOML file may contain: its sections, quantities, units and valid ranges.

This module is data, not logic: `_load` walks these tables to check and convert a file. A
file looks like

    name = "AH-1"
    description = "..."                 # optional

    [rotor.radius]
    value = 22.0
    unit = "ft"
    source = "Table 5.1 (Blade Radius R)"
    note = "..."                        # optional

with every quantity of `SECTIONS` present (and nothing else), plus an optional `[reported]`
section holding derived values as the source states them, kept to check the data against.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from .. import units

_KGF_IN_N = 9.80665  # kilogram-force, exact (standard gravity)


@dataclasses.dataclass(frozen=True)
class Dimension:
    """The units a quantity may be given in, as factors to its base (the seed's) unit."""

    base: str
    factors: Mapping[str, float]


LENGTH = Dimension("ft", {"ft": 1.0, "in": 1.0 / 12.0, "m": units.FT_PER_M})
ANGULAR_SPEED = Dimension("rad/s", {"rad/s": 1.0, "rpm": units.RAD_S_PER_RPM})
FORCE = Dimension("lb", {"lb": 1.0, "N": units.LB_PER_N, "kgf": _KGF_IN_N * units.LB_PER_N})
AREA = Dimension("ft^2", {"ft^2": 1.0, "m^2": units.FT_PER_M**2})
SPEED = Dimension("ft/s", {"ft/s": 1.0, "m/s": units.FT_PER_M, "kt": units.FT_S_PER_KT})
TIME = Dimension("s", {"s": 1.0})
DIMENSIONLESS = Dimension("-", {"-": 1.0})


@dataclasses.dataclass(frozen=True)
class Quantity:
    """One entry of a file: the field it fills, the units it may be given in, its range.

    `field` is the `Rotorcraft` field (for `REPORTED`, the entry's own name); `lower` and
    `upper` bound the value in the base unit, `None` leaving that side open.
    """

    field: str
    dimension: Dimension
    lower: float | None = None
    upper: float | None = None
    lower_inclusive: bool = True
    upper_inclusive: bool = True
    integer: bool = False


def _positive(field: str, dimension: Dimension) -> Quantity:
    return Quantity(field, dimension, lower=0.0, lower_inclusive=False)


# Required sections and their (all required) quantities: Tables 4.1, 5.1, A.1 give the rotor
# and airframe entries; `bvi.effective_inflow_k` is the induced inflow factor k of eq 5.3-5.4
# (k = 1 is uniform momentum inflow; BVI correlates with k < 1, section 2.2.3 and 5.1.3).
SECTIONS: Mapping[str, Mapping[str, Quantity]] = {
    "rotor": {
        "n_blades": Quantity("n_blades", DIMENSIONLESS, lower=1, upper=12, integer=True),
        "radius": _positive("radius_ft", LENGTH),
        "chord": _positive("chord_ft", LENGTH),
        "speed": _positive("rotor_speed_rad_s", ANGULAR_SPEED),
    },
    "airframe": {
        "weight": _positive("weight_lb", FORCE),
        # zero is allowed: a drag-free airframe is a legitimate idealisation
        "flat_plate_area": Quantity("flat_plate_area_ft2", AREA, lower=0.0),
    },
    "bvi": {
        "effective_inflow_k": Quantity(
            "effective_inflow_k", DIMENSIONLESS, lower=0.0, upper=2.0, lower_inclusive=False
        ),
    },
}

# Optional section: derived values as the source tables state them (all entries optional).
# They are not used to build the aircraft; tests compare them with what the data implies.
REPORTED: Mapping[str, Quantity] = {
    "hover_tip_mach": _positive("hover_tip_mach", DIMENSIONLESS),  # M_HT, Table 5.1
    "thrust_coefficient": _positive("thrust_coefficient", DIMENSIONLESS),  # C_T, Table 5.1
    "weight_coefficient": _positive("weight_coefficient", DIMENSIONLESS),  # C_w, Tables 4.1, A.1
    "rotor_speed": _positive("rotor_speed", ANGULAR_SPEED),  # Omega in rad/s, Tables 4.1, A.1
    "tip_speed": _positive("tip_speed", SPEED),  # Omega R, Tables 4.1, A.1
    "revolution_period": _positive("revolution_period", TIME),  # T, Tables 4.1, A.1
}

TOP_LEVEL_OPTIONAL = ("description", "reported")
ENTRY_REQUIRED = ("value", "unit", "source")
ENTRY_OPTIONAL = ("note",)
