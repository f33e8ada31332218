"""Helicopter parameter sets: the `Rotorcraft` pytree and the TOML files it is loaded from.

```python
import qsam_jax as qs

ac = qs.aircraft.load("AH-1")        # also "Bell206B", "UH-60", or the path of a TOML file
ac.hover_tip_mach(), ac.thrust_coefficient(), ac.source_of("radius_ft")
qs.aircraft.available()              # ('AH-1', 'Bell206B', 'UH-60')
qs.aircraft.reported("AH-1")         # the table's own derived values, e.g. M_HT = 0.664
```

The built-in aircraft are the dissertation's three: the AH-1 of chapter 5 (Table 5.1), the
Bell 206B of chapters 2 and 4 (Table A.1) and the UH-60 of chapter 4 (Table 4.1).

**File layout.** Every number carries its unit and its source:

```toml
name = "AH-1"
description = "..."                    # optional

[rotor.radius]                         # or: radius = { value = 22.0, unit = "ft", source = "..." }
value = 22.0
unit = "ft"
source = "Table 5.1 (Blade Radius R)"
note = "..."                           # optional
```

| entry | units accepted | valid range |
| --- | --- | --- |
| `rotor.n_blades` | `-` (an integer) | 1 to 12 |
| `rotor.radius`, `rotor.chord` | `ft`, `in`, `m` | > 0, chord < radius |
| `rotor.speed` | `rpm`, `rad/s` | > 0, Omega R / 1125 ft/s < 1 |
| `airframe.weight` | `lb`, `N`, `kgf` | > 0 |
| `airframe.flat_plate_area` | `ft^2`, `m^2` | >= 0 |
| `bvi.effective_inflow_k` | `-` | (0, 2] (k of eq 5.3-5.4) |
| `reported.*` (optional) | see below | > 0 |

The optional `[reported]` section keeps derived values as the source states them, to check
the data against (`reported`): `hover_tip_mach`, `thrust_coefficient`, `weight_coefficient`
(`-`), `rotor_speed` (`rpm`, `rad/s`), `tip_speed` (`ft/s`, `m/s`, `kt`) and
`revolution_period` (`s`).

All other entries are required, and unknown keys are refused (so that typos are caught).
Values are converted to the seed's units (ft, s, lb, rad/s).

**Other files of this layout.** `check_document` checks a parsed file against tables of
`Quantity`s (a field, its `Dimension` -- the units it may be given in, e.g. `LENGTH`, `AREA`,
`DIMENSIONLESS` -- and its valid range), as the trim-parameter files of `qsam_jax.performance`
are read; problems raise `AircraftDataError`.
"""

from ._load import AircraftDataError, SourcedValue, available, check_document, load, reported
from ._rotorcraft import Rotorcraft
from ._schema import AREA, DIMENSIONLESS, LENGTH, Dimension, Quantity

__all__ = [
    "AREA",
    "AircraftDataError",
    "DIMENSIONLESS",
    "Dimension",
    "LENGTH",
    "Quantity",
    "Rotorcraft",
    "SourcedValue",
    "available",
    "check_document",
    "load",
    "reported",
]
