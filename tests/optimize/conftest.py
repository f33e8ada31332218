"""Shared fixtures of the optimize tests: the AH-1, a semi-empirical model of known parameters, and one
ground-average table of the small sphere database (computed once per session, on a coarse plane)."""

import numpy as np
import pytest

import qsam_jax as qs

# The table the tests fit: a coarse plane (250 ft spacing, the Fig. 5.8 plane's size), every other
# mu of the small database and every fourth alpha_TPP (1 deg steps), six heights.
TABLE_HEIGHTS_FT = (50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0)
TABLE_PLANE = qs.ground.ObserverPlane(x_min_ft=-4000.0, x_max_ft=4000.0, y_min_ft=-2000.0, y_max_ft=2000.0,
                                      spacing_ft=250.0)


@pytest.fixture(scope="session")
def ac():
    return qs.aircraft.load("AH-1")


@pytest.fixture(scope="session")
def known_model():
    """Eq D.3 + D.4 with chosen parameters: alpha_0 = 3 deg, SPL_o rising with mu, a -20 log10(z) law."""
    mu = np.linspace(0.06, 0.26, 11)
    return qs.optimize.SemiEmpiricalModel(
        mu, 95.0 + 40.0 * mu, 300.0 + 0.0 * mu, 120.0 + 0.0 * mu, np.deg2rad(3.0 + 10.0 * (mu - 0.165)),
        [-20.0 / np.log(10.0)], reference_height_ft=500.0, aircraft_name="AH-1",
    )


@pytest.fixture(scope="session")
def small_table(ac):
    db = qs.spheres.small_database()
    return qs.optimize.ground_average_table(
        db, ac, TABLE_HEIGHTS_FT, plane=TABLE_PLANE, mu=np.asarray(db.mu)[::2], alpha_tpp=np.asarray(db.alpha_tpp)[::4],
        batch_size=16,
    )


@pytest.fixture(scope="session")
def small_model(small_table):
    return qs.optimize.SemiEmpiricalModel.fit(small_table)
