"""The first-order model (section 3.3, eq 3.12-3.16, 3.30-3.31): V the state.

T = W, small angles and the flat-plate drag of eq 3.13 only (no H-force):

    dV/dt = -g (D/W + gamma) - g alpha_TPP,   D/W = rho V^2 f / (2 W)

(eq 3.12 prints -g{D/W - gamma}: the force balance, eq 3.9, has +gamma). With gamma(t) a
control too (eq 3.30-3.31), T/W = 1 + V gamma'/g (eq 3.27) multiplies alpha_TPP. Its inverse is
`quasi_static` in the small-angle form (eq 3.20), so the first order adds no new algebra.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ... import units
from .. import _tip_path_plane
from .._quasi_static import quasi_static
from ._base import AbstractLongitudinalModel, LongitudinalSolution
from ._controls import PathControls

_G = units.GRAVITY_FT_S2


def _from_quasi_static(time, gamma_rate, state) -> LongitudinalSolution:
    """A `LongitudinalSolution` from a batch of `QuasiStaticState`s (the first order)."""
    return LongitudinalSolution.from_state(
        time,
        state,
        accel_ft_s2=state.accel_ft_s2,
        gamma_rate=gamma_rate,
        effective_inflow_angle=state.effective_inflow_angle,
        converged=jnp.ones_like(state.mu, dtype=bool),  # closed forms and a bracketed bisection
        residual_norm=jnp.zeros_like(state.mu),
    )


class FirstOrderModel(AbstractLongitudinalModel):
    """Eq 3.12-3.16: V the state, alpha_TPP the control, T = W, flat-plate drag (eq 3.13), small angles.

    Inverse simulation is eq 3.20 (`quasi_static`, small-angle form); a varying gamma(t) is
    taken as the second control of eq 3.30-3.31 (T/W = 1 + V gamma'/g). Time integration under
    `EffectiveControls` holds gamma at the initial trim's (eq 3.12, T/W not read); under
    `PathControls` it is eq 3.30. Linearised, dV/dt has the single root -rho V f g / W =
    -(dD/dV) / m (eq 3.16). `params` is not used: the first order has no rotor or airframe model.
    """

    order: ClassVar[int] = 1
    states: ClassVar[tuple[str, ...]] = ("airspeed_ft_s",)
    control_kinds: ClassVar[tuple[str, ...]] = ("effective", "path")

    def inverse(self, ac, params, kinematics) -> LongitudinalSolution:
        k = kinematics
        state = quasi_static(
            ac, k.airspeed_ft_s, k.gamma, k.accel_ft_s2, gamma_rate=k.gamma_rate, allow_beyond_quasi_static=True
        )
        return _from_quasi_static(k.time_s, k.gamma_rate, state)

    def initial_state(self, trim, args, t0) -> Float[Array, " 1"]:
        return jnp.stack([trim.airspeed_ft_s])

    def _path(self, t, args):
        """(alpha_TPP, gamma, dgamma/dt) at `t`."""
        if isinstance(args.controls, PathControls):
            return args.controls(t)
        alpha, _ = args.controls(t)
        return alpha, jnp.broadcast_to(args.gamma, jnp.shape(alpha)), jnp.zeros_like(alpha)

    def vector_field(self, t, y, args) -> Float[Array, " 1"]:
        """Eq 3.30: dV/dt = -g (D/W + gamma) - g (1 + V gamma'/g) alpha_TPP (eq 3.12 for gamma' = 0)."""
        ac, (alpha, gamma, gamma_rate) = args.ac, self._path(t, args)
        drag = _tip_path_plane.drag_over_weight(y[0], ac.flat_plate_area_ft2, ac.weight_lb, units.AIR_DENSITY_SLUG_FT3)
        return jnp.stack([-_G * (drag + gamma) - _G * (1.0 + y[0] * gamma_rate / _G) * alpha])

    def solution(self, ts, ys, args) -> LongitudinalSolution:
        accel = jax.vmap(self.vector_field, in_axes=(0, 0, None))(ts, ys, args)[:, 0]
        _, gamma, gamma_rate = self._path(ts, args)
        state = quasi_static(args.ac, ys[:, 0], gamma, accel, gamma_rate=gamma_rate, allow_beyond_quasi_static=True)
        return _from_quasi_static(ts, gamma_rate, state)
