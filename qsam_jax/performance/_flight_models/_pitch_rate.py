"""The rotor's quasi-steady response to the pitch rate (section 3.3, eq 3.36).

q enters the rotor through the controls: theta_0 and theta_1s are functions of q (eq 3.36),
the longitudinal cyclic and collective that keep the tip-path plane pitching with the shaft at
the same thrust (`pitch_rate_control_increments`). The flapping is quasi-static (its harmonic
balance holds beta_1c constant over each revolution, dbeta_1c/dt neglected in the flap
equation), so the rotor sees the body's q. It changes the controls only; the small change in
the H-force it causes is neglected. The tip-path plane's own rate q_TPP = q - dbeta_1c/dt
(eq 3.39) is reported beside q.
"""

from __future__ import annotations

from jaxtyping import Array, ArrayLike, Float

from .. import _trim
from .._rotor_blade_element import BladeElementRotor, span_integral
from .._trim import TrimState


def pitch_rate_control_increments(
    rotor: BladeElementRotor, mu: ArrayLike, pitch_rate_ratio: ArrayLike
) -> tuple[Float[Array, "..."], Float[Array, "..."]]:
    """(d theta_0.75, d theta_1s): the collective and longitudinal cyclic that hold the thrust
    and keep the tip-path plane pitching with the shaft at q (nose-up positive),
    `pitch_rate_ratio` = q / Omega (eq 3.36's dependence of the controls on q).

    A blade on a central hinge (or a teetering rotor) whose hub pitches at q feels the
    gyroscopic flap moment -2 (q / Omega) sin psi (psi = 0 aft): from the Coriolis acceleration
    2 q Omega r sin psi of its elements, I_b (beta'' + Omega^2 beta + 2 Omega q sin psi) = M_aero.
    With quasi-static flapping (beta_1c constant over the revolution) the tip-path plane turns
    with the shaft, and the first harmonic of the flap moment in TPP axes must balance
    <int r f_z sin psi dr> = 2 qbar / gamma (gamma the Lock number) instead of 0
    (`tpp_longitudinal_cyclic`). With the inflow and mu unchanged (thrust and alpha_TPP are set
    by the force balance), both equations are linear:

        D d theta_1s + mu I_2 d theta_a = 2 qbar / gamma,     D = I_3 / 2 + 3 mu^2 I_1 / 8
        (I_2 + mu^2 I_0 / 2) d theta_a + mu I_1 d theta_1s = 0      (thrust held)

    (I_n over [r0, B]). The cyclic grows by about 16 qbar / gamma: the classic lag of the
    tip-path plane behind a pitching shaft (W. Johnson, Helicopter Theory).
    """
    i0, i1, i2, i3 = (span_integral(n, rotor.root_cutout, rotor.tip_loss) for n in range(4))
    thrust_per_cyclic = mu * i1 / (i2 + 0.5 * mu**2 * i0)  # -d theta_a / d theta_1s at constant C_T
    flap_stiffness = 0.5 * i3 + 0.375 * mu**2 * i1 - mu * i2 * thrust_per_cyclic
    d_cyclic = 2.0 * pitch_rate_ratio / (rotor.lock_number * flap_stiffness)
    return -thrust_per_cyclic * d_cyclic, d_cyclic


def control_increments_at(ac, params, mu, pitch_rate):
    """`pitch_rate_control_increments` of the aircraft's rotor at q (rad/s)."""
    return pitch_rate_control_increments(_trim._blade_element_rotor(ac, params), mu, pitch_rate / ac.rotor_speed_rad_s)


def pilot_controls(ac, params, state: TrimState, pitch_rate) -> dict:
    """The pilot's `collective` and `cyclic`: the rotor model's with the response to q added (eq 3.36)."""
    d_collective, d_cyclic = control_increments_at(ac, params, state.mu, pitch_rate)
    return {"collective": state.collective + d_collective, "cyclic": state.cyclic_1s + d_cyclic}
