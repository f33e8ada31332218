"""What drives the flight models: prescribed kinematics and control histories (section 3.3).

*Inverse simulation* takes V(t) and gamma(t) with their derivatives (`ManeuverKinematics`);
*time integration* takes the controls, samples over time linearly interpolated between them:

| controls | variables | equations |
| --- | --- | --- |
| `EffectiveControls` | alpha_TPP, T/W | eq 3.16, 3.29, 3.33 |
| `PathControls` | alpha_TPP, gamma, dgamma/dt (thrust eliminated, T/W = 1 + V gamma'/g) | eq 3.27, 3.31, 3.34 |
| `PitchControls` | collective theta_0.75, longitudinal cyclic theta_1s (the pilot's) | eq 3.36 |

`ForwardProblem` bundles them with the aircraft as the `args` of a model's `vector_field`.
"""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ...aircraft import Rotorcraft
from .._trim_parameters import TrimParameters

Scalar = Float[Array, ""]

class ManeuverKinematics(eqx.Module):
    """V(t), gamma(t) and their derivatives at increasing times `time_s` (ft, s, rad).

    Arrays rather than a `Maneuver`, so that one compilation serves every maneuver with the
    same number of times.
    """

    time_s: Float[Array, " n"]
    airspeed_ft_s: Float[Array, " n"]
    accel_ft_s2: Float[Array, " n"]
    jerk_ft_s3: Float[Array, " n"]
    gamma: Float[Array, " n"]
    gamma_rate: Float[Array, " n"]

    @classmethod
    def from_maneuver(cls, man, times: Float[Array, " n"]) -> ManeuverKinematics:
        """Sample a `qsam_jax.trajectory.Maneuver` at `times` (differentiable in its fields)."""
        p = man(times)
        return cls(times, p.airspeed_ft_s, p.accel_ft_s2, p.jerk_ft_s3, p.gamma, p.gamma_rate)


class AbstractControls(eqx.Module):
    """Control histories of time integration: samples at increasing `time_s`, linearly
    interpolated between them (`__call__`). `variables` names the sampled fields, in the order
    `__call__` returns them (they are also the `inverse_simulation` Dataset's variable names);
    `kind` is the name `time_integration` knows them by."""

    time_s: eqx.AbstractVar[Float[Array, " n"]]
    variables: eqx.AbstractClassVar[tuple[str, ...]]
    kind: eqx.AbstractClassVar[str]

    def __call__(self, t: ArrayLike) -> tuple[Float[Array, "*t"], ...]:
        """The controls at time(s) `t`, in the order of `variables`."""
        return tuple(jnp.interp(t, self.time_s, getattr(self, name)) for name in self.variables)


class EffectiveControls(AbstractControls):
    """The effective controls alpha_TPP(t) and T(t)/W (eq 3.16, 3.29, 3.33); the first-order
    model reads `alpha_tpp` only (T = W, gamma held)."""

    time_s: Float[Array, " n"]
    alpha_tpp: Float[Array, " n"]
    thrust_over_weight: Float[Array, " n"]
    variables: ClassVar[tuple[str, ...]] = ("alpha_tpp", "thrust_over_weight")
    kind: ClassVar[str] = "effective"


class PathControls(AbstractControls):
    """alpha_TPP(t) and the flight path gamma(t), dgamma/dt(t) as controls (eq 3.31, 3.34): thrust
    eliminated by T/W = 1 + V gamma'/g (eq 3.27). `gamma_rate` is sampled, not differentiated
    from the interpolated `gamma`."""

    time_s: Float[Array, " n"]
    alpha_tpp: Float[Array, " n"]
    gamma: Float[Array, " n"]
    gamma_rate: Float[Array, " n"]
    variables: ClassVar[tuple[str, ...]] = ("alpha_tpp", "gamma", "gamma_rate")
    kind: ClassVar[str] = "path"


class PitchControls(AbstractControls):
    """The pilot's main-rotor controls (eq 3.36): collective theta_0.75(t) and longitudinal
    cyclic theta_1s(t) relative to the shaft, rad (the `collective` and `cyclic` of an inverse
    simulation)."""

    time_s: Float[Array, " n"]
    collective: Float[Array, " n"]
    cyclic: Float[Array, " n"]
    variables: ClassVar[tuple[str, ...]] = ("collective", "cyclic")
    kind: ClassVar[str] = "pitch"


CONTROL_KINDS: dict[str, type[AbstractControls]] = {
    cls.kind: cls for cls in (EffectiveControls, PathControls, PitchControls)
}


class ForwardProblem(eqx.Module):
    """The `args` of a model's `vector_field`: aircraft, trim parameters, controls, and the
    flight path angle that the first-order model holds under `EffectiveControls`."""

    ac: Rotorcraft
    params: TrimParameters
    controls: AbstractControls
    gamma: Scalar
