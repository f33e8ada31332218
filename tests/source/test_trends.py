"""BVI noise trends the seed reports (section 2.2.3, 5.1.2; Fig. 2.8, 2.9, 5.5, 5.6, 5.7), ours beside its.

Every sphere here comes from one coarse source model per aircraft (`COARSE`: a 15 deg sphere
grid, 1 deg azimuth steps, 16 span stations, 2048 samples per revolution, bands 50 Hz - 2.5
kHz), so that the whole file, about 36 spheres and two compilations, runs in about a minute.
Why the trends survive that resolution:

- They are about where the noise peaks in (mu, alpha_TPP) and on the sphere, not about absolute
  levels (the seed: "must be viewed on a relative basis"). P_av is an area average dominated by
  the 0.5-2 kHz bands that 2.5 kHz keeps; `tests/source/test_sphere.py` and the `BVISourceModel`
  notes measure P_av within 0.05 dB of finer azimuth steps and 0.4 dB of 32 span stations, far
  below the 5-20 dB swings over alpha_TPP that these trends are made of.
- The sphere's maximum is located to its 15 deg grid cell; the directions checked are compared
  within one cell (15 deg), the seed's own figures being contour maps read by eye.
- The peak's alpha_TPP is the vertex of the parabola through the largest sample and its two
  neighbours (1 deg or 0.5 deg apart), good to a few tenths of a degree on these peaks.

Seed values (the dissertation's text; its figures are not available to us as data):
Bell 206B, mu = 0.172, 3 R sphere: level flight at 70 kt is alpha_TPP = -2.2 deg, chi' = -5.3
deg, relatively quiet; peak between chi' = -1.5 and +0.4 deg (alpha_TPP 1.6 to 3.4 deg); the
advancing-side parallel-BVI hotspot at psi = 135 deg, theta = -40 deg; k_1 = 0.7 (Fig. 2.9c).
AH-1, mu = 0.165, 25 R sphere: most intense between alpha_TPP = +1.63 and +5.63 deg; the peak
moves from psi = 180 deg towards 135 deg as alpha_TPP rises (Fig. 5.5a); P_av largest at the
highest mu near alpha_TPP = +2.5 deg, decreasing with mu; its maximum at R/S about 700 ft/min
for all mu (Fig. 5.6b); near gamma = -5.5 deg at high mu, about -7.5 deg at the lowest (Fig.
5.6c); the zero effective-inflow line with k = 0.6 follows the maximum (Fig. 5.7).
"""

import functools

import numpy as np
import pytest

import qsam_jax as qs
from qsam_jax.source import BVISourceModel, operating_state, radiation_sphere

COARSE = {
    "resolution_deg": 15.0,
    "azimuth_step_deg": 1.0,
    "span_stations": 16,
    "samples_per_revolution": 2048,
    "band_max_hz": 2500.0,
}
ONE_CELL = COARSE["resolution_deg"] + 1e-9  # deg: directions agree to one grid cell
SPHERE_RADIUS_R = {"Bell206B": 3.0, "AH-1": 25.0}  # chapter 2 (Fig. 2.8) and chapter 5 (Fig. 5.5)


@functools.cache
def aircraft(name):
    return qs.aircraft.load(name)


@functools.cache
def sphere(name: str, mu: float, alpha_deg: float):
    """(P_av dB, overall level (n_psi, n_theta) dB, psi deg, theta deg) of a coarse sphere."""
    model = BVISourceModel(radius_r=SPHERE_RADIUS_R[name], **COARSE)
    result = radiation_sphere(aircraft(name), mu, np.deg2rad(alpha_deg), model=model)
    spl = np.asarray(result.spl_db)
    overall = 10 * np.log10(np.sum(10 ** (spl / 10), axis=-1))
    return float(result.average_power_db), overall, np.rad2deg(np.asarray(result.psi)), np.rad2deg(np.asarray(result.theta))


def peak_direction(name, mu, alpha_deg, psi_range_deg=(0.0, 360.0)):
    """(psi, theta) deg of the largest overall level with psi in `psi_range_deg`."""
    _, overall, psi, theta = sphere(name, mu, alpha_deg)
    inside = (psi >= psi_range_deg[0]) & (psi < psi_range_deg[1])
    i, j = np.unravel_index(np.argmax(np.where(inside[:, None], overall, -np.inf)), overall.shape)
    return psi[i], theta[j]


def vertex(x, y):
    """Abscissa of the maximum of the parabola through the largest sample of y(x) and its neighbours."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    i = int(np.argmax(y))
    assert 0 < i < x.size - 1, f"the maximum {y[i]:.2f} dB is at the end of the sampled range, x = {x[i]}"
    (x0, x1, x2), (y0, y1, y2) = x[i - 1 : i + 2], y[i - 1 : i + 2]
    numerator = (x1 - x0) ** 2 * (y1 - y2) - (x1 - x2) ** 2 * (y1 - y0)
    denominator = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)
    return x1 - 0.5 * numerator / denominator


def inflow_state(name, mu, alpha_deg):
    """(chi' deg, V sin(alpha) / v_I, gamma deg, R/S ft/min) of the steady state at (mu, alpha_TPP).

    chi' = atan(lambda / (V cos alpha)) (eq 2.9); V sin(alpha) / v_I is the k that makes the
    effective inflow lambda' = -k v_I + V sin(alpha) vanish there (eq 2.11); gamma = -alpha - D/W
    with D/W = rho V^2 f / (2 W) (eq 5.1, T = W, dV/dt = 0) and R/S = -V sin(gamma).
    """
    ac = aircraft(name)
    state = operating_state(ac, mu, np.deg2rad(alpha_deg))
    speed, alpha = float(state.airspeed_ft_s), np.deg2rad(alpha_deg)
    chi = np.rad2deg(np.arctan2(float(state.inflow_ft_s), speed * np.cos(alpha)))
    k = speed * np.sin(alpha) / float(state.induced_velocity_ft_s)
    drag = float(qs.performance.drag_over_weight(speed, ac.flat_plate_area_ft2, ac.weight_lb, qs.units.AIR_DENSITY_SLUG_FT3))
    gamma = -alpha - drag
    return chi, k, np.rad2deg(gamma), float(qs.performance.rate_of_sink_ft_min(speed, gamma))


# --- Fig. 2.8: the Bell 206B at mu = 0.172 over the inflow angle ----------------------------------

BELL_MU = 0.172
BELL_ALPHA_DEG = (-2.2, 0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.5)


def test_bell206b_level_flight_state_is_the_seeds():
    # Section 2.2.3: alpha_TPP = -2.2 deg at mu = 0.172 (70 kt level flight) has chi' = -5.3 deg.
    # Ours: -5.34 deg (momentum theory, eq 2.7 and 2.9, at the Table A.1 weight and rotor).
    chi, *_ = inflow_state("Bell206B", BELL_MU, -2.2)
    assert chi == pytest.approx(-5.3, abs=0.1)


def test_bell206b_peak_lies_between_inflow_angles_minus_1_5_and_plus_0_4_deg():
    # Seed (Fig. 2.8): the sphere maximum and P_av peak between chi' = -1.5 and +0.4 deg,
    # alpha_TPP between 1.6 and 3.4 deg; level flight (chi' = -5.3 deg) relatively low.
    # Ours (COARSE, 3 R): P_av 96.8 dB at -2.2 deg, 117.8 at 2.0, 118.2 at 2.5, 113.6 at 3.0;
    # P_av peaks at alpha_TPP = 2.29 deg, chi' = -0.88 deg; the sphere maximum (128.8 dB at 2.5
    # deg) at 2.33 deg, chi' = -0.84 deg; level flight is 21 dB below the peak.
    p_av = [sphere("Bell206B", BELL_MU, a)[0] for a in BELL_ALPHA_DEG]
    maximum = [float(np.max(sphere("Bell206B", BELL_MU, a)[1])) for a in BELL_ALPHA_DEG]
    for series in (p_av, maximum):
        alpha_peak = vertex(BELL_ALPHA_DEG, series)
        chi_peak, *_ = inflow_state("Bell206B", BELL_MU, alpha_peak)
        assert -1.5 <= chi_peak <= 0.4, (alpha_peak, chi_peak)
        assert 1.6 <= alpha_peak <= 3.4
    assert max(p_av) > p_av[0] + 10.0  # level flight is far quieter


def test_bell206b_advancing_side_parallel_bvi_hotspot_is_near_psi_135_theta_minus_40():
    # Seed (section 2.2.3, Fig. 2.8): the advancing-side BVI, the parallel interaction, radiates
    # its peak at psi = 135 deg, theta = -40 deg. Ours (15 deg grid): the loudest point of the
    # advancing quarter psi in [90, 180) is at psi 135, theta -30 deg at alpha_TPP = 0; 150, -30
    # at 1 deg; 120, -45 from 1.5 to 4.5 deg, the P_av peak (2.5 deg) included, where it is the
    # loudest point of the whole sphere.
    for alpha in BELL_ALPHA_DEG[1:]:
        psi, theta = peak_direction("Bell206B", BELL_MU, alpha, (90.0, 180.0))
        assert abs(psi - 135.0) <= ONE_CELL and abs(theta + 40.0) <= ONE_CELL, (alpha, psi, theta)
    psi, theta = peak_direction("Bell206B", BELL_MU, 2.5)  # the whole sphere's maximum
    assert abs(psi - 135.0) <= ONE_CELL and abs(theta + 40.0) <= ONE_CELL


# --- Fig. 5.5a: the AH-1 at mu = 0.165 over alpha_TPP -------------------------------------------

AH1_MU = 0.165
# Level flight (-1.37 deg) and the -3, -6 and -9 deg descents of Fig. 5.5a, with 1 deg between.
AH1_ALPHA_DEG = (-1.37, 1.63, 2.63, 3.63, 4.63, 5.63, 7.63)


def test_ah1_most_intense_bvi_between_alpha_1_63_and_5_63_deg():
    # Seed (section 5.1.2): the most intense BVI for alpha_TPP between +1.63 and +5.63 deg.
    # Ours (COARSE, 25 R): P_av 87.4 dB in level flight, 101.1 at 1.63, 106.3 at 3.63 (the
    # peak, vertex at 3.62 deg), 103.2 at 4.63, 98.0 at 5.63, 88.8 at 7.63 deg: 18.9 dB above
    # level flight (the default 5 deg sphere: 106.5 dB at 3.6 deg, 19 dB above).
    # The seed gives no dB for the rise, so the test asserts its statement: every state in
    # +1.63..+5.63 deg is louder than level flight and than the -9 deg descent (7.63 deg).
    p_av = [sphere("AH-1", AH1_MU, a)[0] for a in AH1_ALPHA_DEG]
    assert 1.63 <= vertex(AH1_ALPHA_DEG, p_av) <= 5.63
    most_intense = min(p_av[1:-1])
    assert p_av[0] < most_intense and p_av[-1] < most_intense


def test_ah1_peak_moves_from_ahead_to_the_advancing_side_as_alpha_rises():
    # Seed (Fig. 5.5a): the oblique BVI amplifies noise directly ahead (psi = 180 deg) at the
    # lower alpha_TPP (+1.63 deg), the parallel BVI towards psi = 135 deg at +4.63 deg.
    # Ours (15 deg grid): the sphere maximum at psi = 195 deg, theta = -30 deg at +1.63 and
    # +2.63 deg, at psi = 150 deg, theta = -60 deg at +3.63 and +4.63 deg.
    psi_low, _ = peak_direction("AH-1", AH1_MU, 1.63)
    psi_high, _ = peak_direction("AH-1", AH1_MU, 4.63)
    assert abs(psi_low - 180.0) <= ONE_CELL
    assert abs(psi_high - 135.0) <= ONE_CELL
    assert psi_high < psi_low - 30.0


# --- Fig. 2.9c, 5.6, 5.7: P_av over (mu, alpha_TPP) follows zero effective inflow ----------------

# alpha_TPP samples (deg) 1 deg apart around where lambda' = 0 with k = 0.65 (eq 2.11); the
# middle mu of each aircraft reuses the sweeps above.
K_GRID = {
    ("Bell206B", 0.10): (4.0, 5.0, 6.0, 7.0, 8.0),
    ("Bell206B", 0.21): (-0.5, 0.5, 1.5, 2.5, 3.5),
    ("AH-1", 0.12): (5.0, 6.0, 7.0, 8.0, 9.0),
    ("AH-1", 0.21): (0.0, 1.0, 2.0, 3.0, 4.0),
}


def ridge(name):
    """[(mu, alpha_TPP of the P_av peak deg, P_av there dB)] over the aircraft's mu samples."""
    rows = []
    middle = {"Bell206B": (BELL_MU, BELL_ALPHA_DEG), "AH-1": (AH1_MU, AH1_ALPHA_DEG)}[name]
    columns = sorted([(mu, grid) for (who, mu), grid in K_GRID.items() if who == name] + [middle])
    for mu, grid in columns:
        p_av = [sphere(name, mu, a)[0] for a in grid]
        rows.append((mu, vertex(grid, p_av), max(p_av)))
    return rows


@pytest.mark.parametrize(
    "name, seed_k",
    [("Bell206B", 0.7), ("AH-1", 0.6)],  # Fig. 2.9c (k_1 = 0.7) and Fig. 5.7 (k = 0.6)
)
def test_average_power_peaks_along_the_zero_effective_inflow_line(name, seed_k):
    # At each mu, the k that puts lambda' = -k v_I + V sin(alpha_TPP) = 0 (eq 2.11) at the P_av
    # peak. The seed: k about 0.7 for the Bell 206B, 0.6 for the AH-1, "could be a function of
    # the advance ratio". Ours (COARSE): Bell 206B mu 0.10 / 0.172 / 0.21: peak at alpha_TPP
    # 6.69 / 2.29 / 1.24 deg, k = 0.72 / 0.72 / 0.58, mean 0.67; AH-1 mu 0.12 / 0.165 / 0.21:
    # 7.02 / 3.62 / 2.21 deg, k = 0.68 / 0.66 / 0.65, mean 0.66. At high mu the peak's alpha_TPP
    # moves only 1.5-2 deg per unit of k (v_I / V is small), so a 0.2 deg error there is 0.1 in
    # k; hence the band.
    ks = [inflow_state(name, mu, alpha)[1] for mu, alpha, _ in ridge(name)]
    assert all(0.45 <= k <= 0.9 for k in ks), ks
    assert np.mean(ks) == pytest.approx(seed_k, abs=0.1)


def test_ah1_average_power_ridge_sits_near_700_ft_min_and_steepens_at_low_speed():
    # Seed (Fig. 5.6a-c): the largest P_av at the highest mu, near alpha_TPP = +2.5 deg, falling
    # as mu decreases; the maximum at R/S about 700 ft/min for all mu; near gamma = -5.5 deg at
    # high mu, about -7.5 deg at the lowest. Ours (COARSE), mu 0.12 / 0.165 / 0.21: P_av peak
    # 104.1 / 106.3 / 106.3 dB (flat above mu = 0.165, where the seed's still rises) at
    # alpha_TPP 7.02 / 3.62 / 2.21 deg; R/S 732 / 645 / 727 ft/min; gamma -7.8 / -5.0 / -4.4 deg.
    rows = ridge("AH-1")
    (mu_low, alpha_low, p_low), _, (mu_high, alpha_high, p_high) = rows
    assert alpha_high == pytest.approx(2.5, abs=1.0)
    assert p_high > p_low + 1.0
    states = [inflow_state("AH-1", mu, alpha) for mu, alpha, _ in rows]
    rates = [rate for *_, rate in states]
    assert all(500.0 <= rate <= 900.0 for rate in rates), rates
    gammas = [gamma for _, _, gamma, _ in states]
    assert gammas[0] < gammas[-1] - 2.0  # steeper at low speed
