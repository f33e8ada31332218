"""`EnergyTable`: a database's spheres in energy, selected bilinearly with their derivative in the state (Fig. C.7)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.spheres import EnergyTable, SphereDatabase
from tests.helpers import central_difference

MU = np.array([0.10, 0.14, 0.17, 0.21])
ALPHA = np.deg2rad([-3.0, -1.0, 0.0, 2.0, 5.0])
PSI = np.deg2rad(np.arange(0.0, 360.0, 45.0))
THETA = np.deg2rad([-90.0, -60.0, -30.0, 0.0, 30.0])
BANDS = qs.atmosphere.third_octave_bands(50, 100).center_hz  # 50, 63, 80, 100 Hz
SPL = 80.0 + 20.0 * np.random.default_rng(7).random((MU.size, ALPHA.size, PSI.size, THETA.size, BANDS.size))
# States inside cells, away from the grid lines (where the derivative is one-sided).
STATES_MU = np.array([0.11, 0.155, 0.19, 0.2])
STATES_ALPHA = np.deg2rad([-2.2, 1.1, 3.7, -0.4])


def database(spl=SPL, complete=None, dtype=np.float64) -> SphereDatabase:
    coordinates = dict(mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS, radius_ft=550.0)
    return SphereDatabase.from_arrays(
        **{name: np.asarray(values, dtype) for name, values in coordinates.items()},
        spl_db=np.asarray(spl, dtype), complete=complete,
    )


@pytest.fixture(scope="module")
def table():
    return EnergyTable.from_database(database())


def test_at_grid_nodes_the_selection_is_the_stored_spheres_energy(table):
    mu, alpha = (a.ravel() for a in np.meshgrid(MU, ALPHA, indexing="ij"))
    energy, _ = table.select(mu, alpha)
    stored = 10.0 ** (SPL.reshape(-1, *SPL.shape[2:]) / 10.0)
    np.testing.assert_allclose(energy, stored, rtol=1e-13)


def test_inside_a_cell_the_selection_is_the_databases_energy_interpolation(table):
    """The same spheres as `SphereDatabase.select` (in dB, energy-interpolated), without the dB round trip."""
    energy, _ = table.select(STATES_MU, STATES_ALPHA)
    levels = database().select(STATES_MU, STATES_ALPHA)
    np.testing.assert_allclose(energy, 10.0 ** (np.asarray(levels) / 10.0), rtol=1e-12)


@pytest.mark.parametrize("k", [0, 1])
def test_the_derivative_in_the_state_is_the_central_difference(table, k):
    """d(sphere)/d(mu) and d/d(alpha_TPP), float64, against central differences inside the cells."""
    _, d_state = table.select(STATES_MU, STATES_ALPHA)
    for n in range(STATES_MU.size):
        state = [STATES_MU[n], STATES_ALPHA[n]]

        def sphere(x):
            query = [np.array([s]) for s in state]
            query[k] = np.array([x])
            return table.select(*query)[0][0]

        fd = central_difference(sphere, state[k], step=1e-5)
        np.testing.assert_allclose(d_state[n, k], fd, rtol=1e-7)


def test_the_selection_is_differentiable_in_the_energies(table):
    """The spheres are linear in the stored energies: their gradient is the selection weights."""
    weights = jax.grad(lambda e: jnp.sum(EnergyTable(e, table.mu, table.alpha_tpp, table.present,
                                                     table.drag_coefficient).select(STATES_MU[:1], STATES_ALPHA[:1])[0]))
    grad = weights(table.energy)
    per_sphere = np.asarray(grad[..., 0, 0, 0])  # the same weight at every (psi, theta, band)
    np.testing.assert_allclose(per_sphere.sum(), 1.0, rtol=1e-13)
    assert np.count_nonzero(per_sphere) == 4  # the four corners of the state's cell


def test_jit_and_vmap_give_the_eager_selection(table):
    eager = table.select(STATES_MU, STATES_ALPHA)
    jitted = jax.jit(lambda t, m, a: t.select(m, a))(table, STATES_MU, STATES_ALPHA)
    batched = jax.vmap(lambda m, a: table.select(m, a))(STATES_MU.reshape(2, 2), STATES_ALPHA.reshape(2, 2))
    for want, got_jit, got_vmap in zip(eager, jitted, batched):
        np.testing.assert_allclose(got_jit, want, rtol=1e-14)
        np.testing.assert_allclose(got_vmap.reshape(want.shape), want, rtol=1e-14)


def test_float32_table_agrees_with_float64(table):
    single = EnergyTable.from_database(database(), jnp.float32)
    assert all(leaf.dtype == jnp.float32 for leaf in jax.tree.leaves(single))
    energy32, d32 = single.select(STATES_MU.astype(np.float32), STATES_ALPHA.astype(np.float32))
    energy64, d64 = table.select(STATES_MU, STATES_ALPHA)
    np.testing.assert_allclose(energy32, energy64, rtol=1e-5)
    # The derivatives are differences of float32 spheres over a cell width: float32's error of the spheres' scale.
    np.testing.assert_allclose(d32, d64, rtol=1e-5, atol=1e-5 * float(np.abs(d64).max()))


def test_missing_spheres_are_no_energy_and_are_reported_where_needed():
    complete = np.ones((MU.size, ALPHA.size), bool)
    complete[2, 3] = False  # (mu 0.17, alpha 2 deg)
    spl = SPL.copy()
    spl[2, 3] = np.nan
    partial = EnergyTable.from_database(database(spl, complete))
    assert float(partial.present[2, 3]) == 0.0 and np.all(np.asarray(partial.energy[2, 3]) == 0.0)
    near, far = (np.array([0.19]), np.deg2rad([3.7])), (np.array([0.11]), np.deg2rad([-2.2]))
    assert bool(partial.missing(*near)) and not bool(partial.missing(*far))
    assert not bool(partial.missing(*near, where=np.array([False])))
    # On the grid line mu = 0.14 the missing corner at mu = 0.17 has zero weight: not needed.
    assert not bool(partial.missing(np.array([0.14]), np.deg2rad([1.0])))
    energy, d_state = partial.select(*near)
    assert np.all(np.isfinite(energy)) and np.all(np.isfinite(d_state))


def test_a_concrete_state_outside_the_grid_is_refused_by_name(table):
    with pytest.raises(ValueError, match="mu = .*outside the energy table's grid"):
        table.select(np.array([0.3]), np.array([0.0]))
    with pytest.raises(ValueError, match="alpha_tpp"):
        table.select(np.array([0.15]), np.array([np.nan]))


def test_a_database_with_a_thrust_axis_is_refused():
    c_t = np.array([0.004, 0.006])
    spl = np.broadcast_to(SPL[:, :, None], (MU.size, ALPHA.size, 2, *SPL.shape[2:]))
    with_axis = SphereDatabase.from_arrays(mu=MU, alpha_tpp=ALPHA, psi=PSI, theta=THETA, band_hz=BANDS,
                                           radius_ft=550.0, spl_db=spl, thrust_coefficient=c_t)
    with pytest.raises(ValueError, match="EnergyTable needs a sphere database over \\(mu, alpha_tpp\\) alone"):
        EnergyTable.from_database(with_axis)
