"""Fig. D.4 and D.5 (Appendix D) with the small AH-1 database's semi-empirical model: the local minima, their
order and the 5-deg maxima, beside the seed's numbers (our levels run higher than the seed's: its source model)."""

import math

import numpy as np
import pytest

import qsam_jax as qs

opt = qs.optimize


@pytest.fixture(scope="module")
def studies(small_model, ac):
    return {
        "fig_d4": opt.appendix_d_study(small_model, ac, starts=16),
        "no_climb": opt.appendix_d_study(small_model, ac, starts=16, allow_climb=False),
        "fig_d5": opt.appendix_d_study(small_model, ac, range_ft=20_000.0, starts=16),
    }


def test_every_start_converges_within_the_constraints(studies):
    for name, study in studies.items():
        result = study.result
        assert bool(np.all(np.asarray(result.converged))), (name, result.message)
        assert np.all(np.abs(np.degrees(np.asarray(result.waypoints.gamma))) <= 9.0 + 1e-4)


def test_fig_d4_the_minima_and_maxima_stand_in_the_seeds_order(studies):
    study = studies["fig_d4"]
    print(study.summary())
    c = study.comparison()
    ours = dict(zip(c.trajectory.values, c.ours_db.values))
    # The seed: climb then steep (78) < steep then shallow (84) < the straight line (86) < the 5 deg maxima (92).
    assert ours["climb then steep descent"] < ours["steep then shallow"] < ours["straight line"]
    assert ours["straight line"] < ours["5 deg descent with level flight"]


def test_fig_d4_the_straight_line_cut_in_two_stays_a_straight_line(studies):
    # Seed: joining the boundary points is a local minimum; with a waypoint on it "the solution converges to a
    # very similar trajectory with a flight path angle close to -1 deg".
    study = studies["fig_d4"]
    assert study.labels[0] == "straight line"  # start 0 is the straight line cut in two; within 0.3 deg of it
    np.testing.assert_allclose(study.result.value_db[0], study.references["straight line"], atol=0.01)
    np.testing.assert_allclose(np.degrees(np.asarray(study.result.waypoints.gamma[0])), -1.09, atol=0.3)


def test_fig_d4_the_global_minimum_climbs_to_the_ceiling_then_descends_at_the_limit(studies):
    study = studies["fig_d4"]
    best = study.result.best()
    assert study.labels[int(np.argmin(np.asarray(study.result.value_db)))] == "climb then steep descent"
    np.testing.assert_allclose(best.waypoints.z_ft[1], 1500.0, atol=0.5)
    np.testing.assert_allclose(np.degrees(float(best.waypoints.gamma[1])), -9.0, atol=1e-3)


def test_without_climbs_the_minimum_is_level_flight_then_a_steep_descent(studies):
    study = studies["no_climb"]
    best = study.result.best()
    assert study.labels[int(np.argmin(np.asarray(study.result.value_db)))] == "level then steep descent"
    np.testing.assert_allclose(np.degrees(np.asarray(best.waypoints.gamma)), [0.0, -9.0], atol=1e-3)
    assert float(best.value_db) > studies["fig_d4"].value_of("climb then steep descent")


def test_fig_d5_the_shorter_range_is_quieter_at_its_minima_and_maxima(studies):
    d4, d5 = studies["fig_d4"], studies["fig_d5"]
    print(d5.summary())
    for label in ("climb then steep descent", "steep then shallow"):
        assert d5.value_of(label) < d4.value_of(label), label
    for name in ("5 deg then level", "level then 5 deg"):
        assert d5.references[name] < d4.references[name], name
    # Where we differ from the seed ("lower throughout"): our straight line over 20,000 ft descends at 2.7 deg,
    # nearer the BVI peak of 70 kt than the 1.1 deg line over 50,000 ft, and is louder despite its shorter time.
    print(f"straight line: 50,000 ft {d4.references['straight line']:.1f} dB, 20,000 ft "
          f"{d5.references['straight line']:.1f} dB (seed: lower at 20,000 ft)")
    assert d5.references["straight line"] > d4.references["straight line"]
    assert math.isclose(np.degrees(math.atan(950.0 / 20_000.0)), 2.72, abs_tol=0.01)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(range_ft=5000.0), "range_ft = 5000.0"),
        (dict(starts=0), "starts = 0"),
        (dict(n_segments=0), "n_segments = 0"),
        (dict(max_gamma_deg=0.0), "max_gamma_deg"),
    ],
)
def test_bad_studies_are_refused_before_solving(known_model, ac, kwargs, match):
    with pytest.raises(ValueError, match=match):
        opt.appendix_d_study(known_model, ac, **kwargs)


def test_a_study_of_another_aircraft_is_refused(known_model):
    with pytest.raises(ValueError, match="ac.name = 'UH-60'"):
        opt.appendix_d_study(known_model, qs.aircraft.load("UH-60"))
