"""Quasi-steady blade-element BVI airloads on the lifting line: closed forms and symmetries.

Closed forms used: a long straight vortex parallel to the blade, a distance h ahead of it in
the tip-path plane, induces the normal velocity Gamma h / (2 pi (h^2 + r_c^2)) (Scully core,
eq 2.15), and none when it lies a height h above the blade; the linear lift of a strip is
1/2 rho U_T c a w dr with U_T = (r + mu sin psi) Omega R.
"""

import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.source import (
    BVISourceModel,
    TipVortexWake,
    blade_airloads,
    blade_element_lift,
    induced_normal_velocity,
    lifting_line_points,
    operating_state,
    span_stations,
    tangential_velocity,
)

AH1 = qs.aircraft.load("AH-1")
GAMMA = 270.0  # ft^2/s: eq 2.16 for the AH-1 (Table 5.1) in hover
CORE = 0.11  # ft: 5 % of the 2.2 ft chord (eq 2.17 at age 0)
LONG = 1.0e4  # ft: a half-length L; the finite-length correction h^2 / (2 L^2) is <= 2e-8 for h <= 2 ft


def straight_vortex(start, end):
    """A one-segment wake (one 'blade', two nodes) from `start` to `end`, ft."""
    return TipVortexWake(
        nodes_ft=jnp.array([[start, end]]),
        circulation=jnp.array([[GAMMA]]),
        core_radius_ft=jnp.array([[CORE]]),
        wake_age=jnp.array([0.0]),
    )


def test_a_parallel_vortex_ahead_of_the_blade_gives_the_line_vortex_normal_velocity_and_lift():
    radius = 22.0
    r, width = span_stations(8)
    points = lifting_line_points(0.0, r, radius)  # blade along +x (psi = 0), moving towards +y
    for h in (0.05, 0.11, 0.5, 2.0):
        # Vorticity along +x at y = h: by the right-hand rule it induces w = -Gamma/(2 pi h) at y = 0.
        w = induced_normal_velocity(straight_vortex([-LONG, h, 0.0], [LONG, h, 0.0]), points)
        expected = -GAMMA * h / (2 * np.pi * (h**2 + CORE**2))
        np.testing.assert_allclose(w, expected, rtol=3e-8)
        u_t = tangential_velocity(r, 0.0, 0.165, 747.3)
        lift = blade_element_lift(w, u_t, 2.2, width * radius, 0.002378)
        u = r * 747.3
        dynamic_pressure = 0.5 * 0.002378 * u**2
        np.testing.assert_allclose(lift, dynamic_pressure * 2.2 * 2 * np.pi * (expected / u) * width * radius, rtol=3e-8)
        # The same vortex a height h above the blade induces a velocity in the plane only.
        w_above = induced_normal_velocity(straight_vortex([-LONG, 0.0, h], [LONG, 0.0, h]), points)
        np.testing.assert_allclose(w_above, 0.0, atol=1e-12 * abs(expected))


def test_tangential_velocity_is_the_rotor_speed_plus_the_advancing_free_stream():
    r = jnp.array([0.6, 1.0])
    np.testing.assert_allclose(tangential_velocity(r, np.pi / 2, 0.2, 700.0), (r + 0.2) * 700.0)
    np.testing.assert_allclose(tangential_velocity(r, 3 * np.pi / 2, 0.2, 700.0), (r - 0.2) * 700.0)
    np.testing.assert_allclose(tangential_velocity(r, 0.0, 0.2, 700.0), r * 700.0)


def test_stations_cover_the_outer_forty_percent_in_equal_strips():
    r, width = span_stations(32)
    np.testing.assert_allclose(width, 0.4 / 32)
    np.testing.assert_allclose(r[0] - width / 2, 0.6)
    np.testing.assert_allclose(r[-1] + width / 2, 1.0)
    np.testing.assert_allclose(np.diff(r), width)


def test_hover_with_an_axisymmetric_wake_loads_every_azimuth_alike():
    state = operating_state(AH1, 0.0, 0.0)
    loads = blade_airloads(state, BVISourceModel(wake_inflow="uniform", azimuth_step_deg=6.0))
    w = np.asarray(loads.normal_velocity_ft_s)
    assert np.all(w < 0)  # the wake below the disk induces downwash on the blade
    np.testing.assert_allclose(w, np.broadcast_to(w[:1], w.shape), rtol=1e-10)
    scale = float(np.max(np.abs(loads.lift_lb))) * float(state.rotor_speed_rad_s)  # lb/s
    np.testing.assert_allclose(loads.lift_rate_lb_s, 0.0, atol=1e-9 * scale)


@pytest.mark.xla_path
def test_lift_rate_is_the_time_derivative_of_the_lift():
    # With the wake well below the disk the loads are smooth, so a centred difference of the
    # sampled lift (error ~ dpsi^2 / 6 of the third derivative) checks the exact jvp. Uniform
    # inflow: Beddoes' field jumps at the disk's rear edge, which puts kinks in the lift.
    state = operating_state(AH1, 0.165, np.deg2rad(-6.0))
    model = BVISourceModel(wake_inflow="uniform", azimuth_step_deg=0.1, span_stations=4)
    loads = blade_airloads(state, model)
    lift, rate = np.asarray(loads.lift_lb), np.asarray(loads.lift_rate_lb_s)
    dtau = np.deg2rad(model.azimuth_step_deg) / float(state.rotor_speed_rad_s)
    centred = (np.roll(lift, -1, axis=0) - np.roll(lift, 1, axis=0)) / (2 * dtau)
    np.testing.assert_allclose(rate, centred, atol=1e-3 * np.max(np.abs(rate)))


def test_the_compiled_biot_savart_kernel_gives_the_xla_paths_airloads(monkeypatch):
    # The kernel (`_fast_biot_savart`) against the XLA path on a coarse model, float64, Beddoes'
    # wake in forward flight: the same loads and lift rate to rounding.
    from qsam_jax.source import _fast_biot_savart

    if not _fast_biot_savart.KERNEL.available():
        pytest.skip("no C++ compiler here: the compiled kernel is not built")
    state = operating_state(AH1, 0.165, np.deg2rad(3.63))
    model = BVISourceModel(azimuth_step_deg=6.0, span_stations=8)
    native = blade_airloads(state, model)
    monkeypatch.setenv("QSAM_JAX_NO_NATIVE", "1")
    xla = blade_airloads(state, model)
    for name in ("normal_velocity_ft_s", "lift_lb", "lift_rate_lb_s"):
        ours, theirs = np.asarray(getattr(native, name)), np.asarray(getattr(xla, name))
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * np.max(np.abs(theirs)))
