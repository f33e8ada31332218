"""The mapping's hand-derived derivatives equal autodiff of the plain formulas (eq C.4-C.8, D.2; section 5.3.1)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.ground import _adjoint, _exposure, _inputs, _ray
from qsam_jax.spheres import _select

BANDS = np.array([100.0, 500.0, 2000.0, 8000.0])
PSI = np.arange(24) * (2 * np.pi / 24)
THETA = np.deg2rad(np.linspace(-90.0, 30.0, 9))
MU, ALPHA = np.array([0.1, 0.2, 0.3]), np.array([-0.1, 0.0, 0.1])


@pytest.fixture(scope="module")
def table():
    """Energies of random spheres over a 3 x 3 (mu, alpha_TPP) grid."""
    spl = 90.0 + 10.0 * np.random.default_rng(3).random((MU.size, ALPHA.size, PSI.size, THETA.size, BANDS.size))
    return _select.energy_table(jnp.asarray(spl), jnp.ones((MU.size, ALPHA.size), bool))


def selected(table, mu, alpha):
    """The sphere at (mu, alpha_TPP), differentiable in both (bilinear in energy, Fig. C.7)."""
    stencil = _select.bilinear(jnp.asarray(MU), jnp.asarray(ALPHA), mu[None], alpha[None])
    return jnp.einsum("k,k...->...", stencil.weight[0], table[stencil.mu_index[0], stencil.alpha_index[0]])


def derivative_spheres(table, mu, alpha):
    energy, d_state, _, _ = _select.select_energy(
        jnp.asarray(MU), jnp.asarray(ALPHA), table, jnp.ones((3, 3), bool), jnp.asarray(0.0), mu[None], alpha[None],
        method="bilinear", clamp=False,
    )
    return energy[0], d_state[0]


def path(weighting: str, shifted: bool, absorption: bool, wind_kt: float, exposure: str):
    a0 = 1125.0
    coefficients = qs.atmosphere.absorption_db_per_ft(BANDS) if absorption else np.zeros(BANDS.size)
    return _inputs._Propagation(
        wind_mach=jnp.array([qs.units.kt_to_ft_s(wind_kt) / a0, 0.0, 0.0]), sound_speed_ft_s=jnp.asarray(a0),
        radius_ft=jnp.asarray(150.0), psi0=jnp.asarray(PSI[0]), theta=jnp.asarray(THETA),
        absorption_db_per_ft=jnp.asarray(coefficients), weighting=_ray.band_weighting(weighting, BANDS, shifted, float),
        exposure=exposure,
    )


CASES = [  # (weighting, Doppler-shifted, absorption, wind kt, exposure)
    ("A", True, True, 0.0, "arrival-spread"),
    ("A", True, True, 25.0, "arrival-spread"),
    ("A", True, False, -20.0, "revolution"),
    ("A", False, True, 0.0, "revolution"),
    ("Z", False, True, 15.0, "arrival-spread"),
    ("Z", False, False, 0.0, "arrival-spread"),
]


@pytest.mark.parametrize("weighting, shifted, absorption", [("A", True, True), ("A", False, True), ("Z", False, False)])
def test_the_one_pass_band_sum_partials_are_autodiffs(table, weighting, shifted, absorption):
    """Every partial of S = sum_b W_b(s) 10^(-C_b rho/10) E_b(psi, theta) (one pass over the bands)
    equals jax.grad of the plain band sum, the state's through the sphere selection too, away
    from cell edges."""
    p = path(weighting, shifted, absorption, 0.0, "revolution")
    mu, alpha = jnp.asarray(0.17), jnp.asarray(0.03)

    def plain(mu, alpha, psi, theta, rho, doppler):
        return _ray.received_band_sum(
            selected(table, mu, alpha), p.psi0, p.theta, psi, theta, rho, doppler, p.absorption_db_per_ft, p.weighting
        )

    args = (mu, alpha, jnp.asarray(2.0), jnp.asarray(-0.7), jnp.asarray(2300.0), jnp.asarray(1.04))
    want = jax.grad(plain, argnums=range(6))(*args)
    got = _ray.received_band_sum_partials(
        *derivative_spheres(table, mu, alpha), p.psi0, p.theta, *args[2:], p.absorption_db_per_ft, p.weighting
    )
    assert float(got.value) == pytest.approx(float(plain(*args)), rel=1e-13)
    for one, expected in zip((*got.d_state, got.d_psi, got.d_theta, got.d_rho, got.d_doppler), want):
        np.testing.assert_allclose(one, expected, rtol=1e-11, atol=1e-300)


@pytest.mark.parametrize("weighting, shifted, absorption, wind_kt, exposure", CASES)
def test_the_hand_written_ray_vjp_is_autodiff_of_the_ray(table, weighting, shifted, absorption, wind_kt, exposure):
    """ray_vjp's cotangents of the observer, control point, sphere axes, element duration and
    half flight, state, wind, sound speed and sphere radius equal jax.vjp of the plain ray
    (`_exposure._received`, eq C.4-C.8, D.2) for cotangents on its exposure, energy and arrival time."""
    p = path(weighting, shifted, absorption, wind_kt, exposure)
    observer = jnp.array([400.0, -900.0, 0.0])
    centre, tilt = jnp.array([-1500.0, 80.0, 600.0]), jnp.asarray(0.11)
    duration, half_flight = jnp.asarray(0.11), jnp.array([-6.0, 0.0, 0.6])
    mu, alpha, t_s = jnp.asarray(0.17), jnp.asarray(0.03), jnp.asarray(3.0)
    bars = jnp.asarray(1.0e-9), jnp.asarray(2.0e-10), jnp.asarray(0.3)  # exposure, energy, arrival time

    def plain(observer, centre, axes, duration, half_flight, mu, alpha, t_s, wind_mach, a0, radius):
        source = _inputs._Sources(
            centre=centre, axes=axes, source_time_s=t_s, duration_s=duration, half_flight=half_flight, mu=mu,
            alpha_tpp=alpha, weight=jnp.asarray(1.0),
        )
        medium = p.__class__(wind_mach, a0, radius, p.psi0, p.theta, p.absorption_db_per_ft, p.weighting, exposure)
        received, arrival, spread = _exposure._received(observer, source, selected(table, mu, alpha), medium)
        return received * spread, received, arrival

    axes = qs.ground.sphere_axes(tilt)
    args = (observer, centre, axes, duration, half_flight, mu, alpha, t_s, p.wind_mach, p.sound_speed_ft_s, p.radius_ft)
    want = jax.vjp(plain, *args)[1](bars)
    got = _adjoint.ray_vjp(observer, centre, axes, duration, half_flight, *derivative_spheres(table, mu, alpha), p, *bars)
    expected = dict(
        ray=want[0], axes=want[2], duration_s=want[3], half_flight=want[4], state=jnp.stack(want[5:7]),
        source_time_s=want[7], wind_mach=want[8], sound_speed_ft_s=want[9], radius_ft=want[10],
    )
    np.testing.assert_allclose(want[1], -want[0], rtol=1e-14)  # R = r_o - r_h
    for name, value in expected.items():
        scale = np.max(np.abs(np.asarray(value)))
        np.testing.assert_allclose(got[name], value, rtol=1e-10, atol=1e-12 * scale, err_msg=name)
