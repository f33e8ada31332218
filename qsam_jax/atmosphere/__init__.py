"""The atmosphere between a radiation sphere and the ground observer (Appendix C).

- `third_octave_bands`: the one-third-octave bands of IEC 61260-1 (exact base-10 centres).
- `a_weighting_db`, `c_weighting_db`: IEC 61672-1 frequency weightings (Fig C.12);
  `a_weighting_energy`, the A-weighting as an energy factor with its slope (eq E.6), and the
  standard's poles `F1_HZ` ... `F4_HZ`, normalisations `A1000_DB`, `C1000_DB` and
  `A_WEIGHTING_NORMALISATION` (10^(-A1000/10)).
- `absorption_db_per_ft`: ANSI S1.26 / ISO 9613-1 absorption, the seed's C_f (eq C.7, Fig C.11).
- `sound_speed_ft_s`, `air_density_slug_ft3`: ideal-gas air properties.
- `Atmosphere`: temperature, humidity and pressure as one pytree; by default the seed's
  atmosphere (a0 = 1125 ft/s, rho = 0.002378 slug/ft^3, absorption at 15 C and 40 %).

Every function is pure, broadcasts over its arguments and works under `jit`, `vmap` and `grad`.
"""

from ._absorption import absorption_db_per_ft, water_vapour_molar_concentration_percent
from ._air import air_density_slug_ft3, sound_speed_ft_s
from ._atmosphere import Atmosphere
from ._bands import ThirdOctaveBands, third_octave_bands
from ._weighting import (
    A1000_DB,
    A_WEIGHTING_NORMALISATION,
    C1000_DB,
    F1_HZ,
    F2_HZ,
    F3_HZ,
    F4_HZ,
    a_weighting_db,
    a_weighting_energy,
    c_weighting_db,
)

__all__ = [
    "A1000_DB",
    "A_WEIGHTING_NORMALISATION",
    "Atmosphere",
    "C1000_DB",
    "F1_HZ",
    "F2_HZ",
    "F3_HZ",
    "F4_HZ",
    "ThirdOctaveBands",
    "a_weighting_db",
    "a_weighting_energy",
    "absorption_db_per_ft",
    "air_density_slug_ft3",
    "c_weighting_db",
    "sound_speed_ft_s",
    "third_octave_bands",
    "water_vapour_molar_concentration_percent",
]
