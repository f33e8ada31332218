"""Radiation spheres: the band levels a rotor in steady flight radiates over one revolution.

Geometry (section 2.2.2, Fig. 2.5, 2.6; Appendix C, Fig. C.2, C.3): the sphere is fixed to the
medium and centred on the mid-interval hub position (the hub's position half-way through the
revolution heard); its median plane theta = 0 is parallel to the tip-path plane; psi = 0 points
aft (opposite the flight velocity) and psi grows in the direction of rotation, counter-clockwise
seen from above, so psi = 90 deg is the advancing side; theta runs from -90 deg (below) to
+30 deg. In the sphere's cartesian axes (x_s along psi = 0, y_s along psi = 90 deg, z_s up) a
point is R_s (cos theta cos psi, cos theta sin psi, sin theta): the same axes as the rotor's
(`_acoustics.CompactDipoles`).

```python
import jax.numpy as jnp
import qsam_jax as qs

ac = qs.aircraft.load("AH-1")
sphere = qs.source.radiation_sphere(ac, 0.165, jnp.deg2rad(3.0))  # 25 R, 5 deg, 0.3 deg steps
sphere.spl_db            # (n_psi, n_theta, n_band) dB re 20 uPa
sphere.average_power_db  # P_av, eq 2.21
coarse = qs.source.BVISourceModel(resolution_deg=15.0, azimuth_step_deg=1.0, radius_r=3.0)
qs.source.radiation_sphere(ac, 0.172, 0.03, model=coarse)
```
"""

from __future__ import annotations

from collections.abc import Mapping

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .. import units
from .._validation import refuse_if
from ..aircraft import Rotorcraft
from ..atmosphere import third_octave_bands
from ._acoustics import (
    _value,
    acoustic_pressure,
    audible_dipoles,
    band_mean_square,
    observer_windows,
    refuse_inaudible,
    rotor_dipoles,
    sound_pressure_level_db,
)
from ._airloads import blade_airloads
from ._model import BVISourceModel, OperatingState, operating_state
from ._power import average_power_db


class RadiationSphere(eqx.Module):
    """One radiation sphere: band levels on the (psi, theta) grid and its average power.

    - `spl_db`: band sound pressure level, dB re 20 uPa, (n_psi, n_theta, n_band).
    - `psi`: azimuth, rad, uniform on [0, 2 pi), 0 aft, positive in the rotation direction.
    - `theta`: elevation, rad, -pi/2 to pi/6 inclusive, negative below the median plane.
    - `band_hz`: exact one-third-octave mid-band frequencies (IEC 61260-1), Hz.
    - `radius_ft`: the sphere's radius, ft.
    - `average_power_db`: P_av (eq 2.21, 5.2), each grid point's bands summed in energy and
      weighted by its cell's exact area (`qsam_jax.source.average_power_db`).
    - `mu`, `alpha_tpp`: the state it was computed at (alpha_TPP in rad).
    """

    spl_db: Float[Array, "n_psi n_theta n_band"]
    psi: Float[Array, " n_psi"]
    theta: Float[Array, " n_theta"]
    band_hz: Float[Array, " n_band"]
    radius_ft: Float[Array, ""]
    average_power_db: Float[Array, ""]
    mu: Float[Array, ""]
    alpha_tpp: Float[Array, ""]


def sphere_grid(resolution_deg: float = 5.0, dtype=float) -> tuple[Float[Array, " n_psi"], Float[Array, " n_theta"]]:
    """(psi, theta), rad: psi every `resolution_deg` on [0, 360), theta every `resolution_deg` on [-90, 30]."""
    n_psi = round(360.0 / resolution_deg)
    n_theta = round(120.0 / resolution_deg) + 1
    psi = jnp.deg2rad(resolution_deg * jnp.arange(n_psi, dtype=dtype))
    theta = jnp.deg2rad(-90.0 + resolution_deg * jnp.arange(n_theta, dtype=dtype))
    return psi, theta


def sphere_observers(
    psi: Float[Array, " n_psi"], theta: Float[Array, " n_theta"], radius_ft: Float[ArrayLike, ""]
) -> Float[Array, "n_psi n_theta 3"]:
    """Observer positions, ft, in the sphere's axes: R_s (cos theta cos psi, cos theta sin psi, sin theta)."""
    psi, theta = psi[:, None], theta[None, :]
    unit = jnp.stack(
        jnp.broadcast_arrays(jnp.cos(theta) * jnp.cos(psi), jnp.cos(theta) * jnp.sin(psi), jnp.sin(theta)),
        axis=-1,
    )
    return radius_ft * unit


@eqx.filter_jit
def _band_levels(
    state: OperatingState,
    model: BVISourceModel,
    observers: Float[Array, "n_obs 3"],
    window_start_s: Float[Array, " n_obs"],
    window_duration_s: Float[Array, " n_obs"],
    lower_edge_hz: Float[Array, " n_band"],
    upper_edge_hz: Float[Array, " n_band"],
) -> Float[Array, "n_obs n_band"]:
    """Airloads -> dipoles -> one-revolution pressure at each observer -> band SPL (module `_acoustics`)."""
    dipoles = audible_dipoles(state, rotor_dipoles(state, blade_airloads(state, model), model), model)
    pressure = acoustic_pressure(
        dipoles, observers, window_start_s, window_duration_s, model.samples_per_revolution, state.sound_speed_ft_s
    )
    return sound_pressure_level_db(band_mean_square(pressure, window_duration_s, lower_edge_hz, upper_edge_hz))


def radiation_sphere(
    ac: Rotorcraft,
    mu: Float[ArrayLike, ""],
    alpha_tpp: Float[ArrayLike, ""],
    *,
    model: BVISourceModel | Mapping | None = None,
    thrust_coefficient: Float[ArrayLike, ""] | None = None,
    hover_tip_mach: Float[ArrayLike, ""] | None = None,
    sound_speed_ft_s: float = units.SPEED_OF_SOUND_FT_S,
    density_slug_ft3: float = units.AIR_DENSITY_SLUG_FT3,
) -> RadiationSphere:
    """The BVI radiation sphere of `ac`'s main rotor in steady flight at (mu, alpha_TPP).

    The seed's source model (section 2.2.1): prescribed modified-Beddoes tip-vortex wake,
    quasi-steady blade-element BVI lift over the outer 40 % of the span, Farassat 1A compact
    dipoles forward in time, one revolution per observer, FFT, one-third-octave bands; on a
    sphere fixed to the medium (module docstring for its axes). Every parameter is a field of
    `model` (`BVISourceModel`, defaults: 25 R sphere, 5 deg grid, 0.3 deg azimuth steps); a
    mapping of field names overrides the defaults, so a database build can pass it as JSON.

    **Arguments:**

    - `ac`: the helicopter (its rotor radius, chord, blade count, rotor speed and weight).
    - `mu`: advance ratio V cos(alpha_TPP) / (Omega R), in [0, 0.5].
    - `alpha_tpp`: tip-path-plane angle, rad, positive nose-up (eq 2.7).
    - `thrust_coefficient`: C_T; default the aircraft's W / (rho A (Omega R)^2) (T = W, eq 5.1).
    - `hover_tip_mach`: M_H; default the aircraft's Omega R / a0. Given, it sets Omega.
    - `sound_speed_ft_s`, `density_slug_ft3`: the atmosphere (the seed's by default).

    **Returns:** a `RadiationSphere`. Its dtype follows the inputs' (float32 aircraft and
    angles give a float32 sphere).

    **Raises:** `ValueError`, before the heavy work, for a state outside the model's range
    (`operating_state`), an advancing tip at Mach 1 or more, a state whose sound reaches the
    heard revolution from beyond the acoustics' source span (`_acoustics.refuse_inaudible`:
    |alpha_TPP| beyond about 65 deg), a model whose azimuth step does not
    split the revolution evenly between the blades, or too few samples per revolution for the
    top band; inside `jit` these are run-time errors, as is `loading_noise`'s refusal of any
    source reaching M_r >= 1 at an observer.
    """
    model = BVISourceModel.from_mapping(model)
    state = operating_state(
        ac,
        mu,
        alpha_tpp,
        thrust_coefficient=thrust_coefficient,
        hover_tip_mach=hover_tip_mach,
        sound_speed_ft_s=sound_speed_ft_s,
        density_slug_ft3=density_slug_ft3,
    )
    tip_mach = state.advancing_tip_mach
    state = refuse_if(
        state,
        tip_mach >= 1.0,
        f"the advancing blade tip moves through the air at Mach {_value(tip_mach)} >= 1 (M_H (1 + mu) at "
        "alpha_TPP = 0): the compact-dipole loading noise (eq 2.19) is singular where M_r reaches 1",
    )
    state = refuse_inaudible(state, state, model)
    dtype = state.radius_ft.dtype
    psi, theta = sphere_grid(model.resolution_deg, dtype)
    radius = model.radius_r * state.radius_ft
    observers = sphere_observers(psi, theta, radius).reshape(-1, 3)
    bands = third_octave_bands(model.band_min_hz, model.band_max_hz)
    lower, upper = bands.lower_edge_hz.astype(dtype), bands.upper_edge_hz.astype(dtype)
    start, duration = observer_windows(state, observers)
    # The longest window has the lowest sampling rate; its Nyquist frequency must clear the top band.
    nyquist = 0.5 * model.samples_per_revolution / jnp.max(duration)
    duration = refuse_if(
        duration,
        nyquist < upper[-1],
        f"samples_per_revolution = {model.samples_per_revolution} puts the Nyquist frequency of the longest "
        f"observer window, {_value(nyquist)} Hz, below the top band's upper edge, "
        f"{_value(upper[-1])} Hz; raise it or lower band_max_hz",
    )
    levels = _band_levels(state, model, observers, start, duration, lower, upper)
    spl = levels.reshape(psi.size, theta.size, -1)
    return RadiationSphere(
        spl_db=spl,
        psi=psi,
        theta=theta,
        band_hz=bands.center_hz.astype(dtype),
        radius_ft=radius,
        average_power_db=average_power_db(spl, psi, theta),
        mu=state.mu,
        alpha_tpp=state.alpha_tpp,
    )
