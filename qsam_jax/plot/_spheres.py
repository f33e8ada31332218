"""Radiation spheres and their database: sphere SPL maps (Fig. 2.7, 2.8, 5.4, 5.5), P_av maps
(Fig. 2.9, 5.6) and blade-vortex intersection loci (Fig. 2.1).

**Sphere maps.** The seed draws its spheres flat "using a transformation that preserves area of
surface elements formed by the latitudes and longitudes, but not orthogonality of
latitude-longitude intersections" (section 2.2.3, 5.1.2). It does not name it; the Hammer
(Hammer-Aitoff) projection is such a map, and so are the sinusoidal and Mollweide ones. The
Hammer projection is the default here (`projection="sinusoidal"` gives the other closed form):

    hammer:      x = 2 sqrt(2) cos(theta) sin(l / 2) / D,  y = sqrt(2) sin(theta) / D,
                 D = sqrt(1 + cos(theta) cos(l / 2))
    sinusoidal:  x = l cos(theta),                         y = theta

with l = pi - psi the longitude: the map is centred on psi = 180 deg (directly ahead), the
advancing side (psi = 90 deg) to the right, as the pilot sees it, and psi = 0 (aft) on the right
and left edges. Both are equal-area: dx dy = cos(theta) dpsi dtheta (times a constant), so
equal areas of the map are equal areas of the sphere and, since the levels are drawn per unit
area, a hotspot's size on the map is its share of P_av.

**P_av maps.** Over (mu, alpha_TPP), the database's own grid, and re-plotted over (mu, R/S),
(mu, gamma) and the inflow angles by the steady quasi-static relations
(`qsam_jax.performance.flight_path_angle`, section 5.1.2: "if acceleration parallel to the
flight path is assumed to be zero, then the choice of flight path angle or rate of sink
uniquely determines the steady performance-state").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from .. import performance, units
from .._validation import check_choice
from ..source import RadiationSphere, blade_vortex_intersections, trace_mach_number
from ..spheres import SphereDatabase
from ._style import as_numpy, new_figure

PROJECTIONS = ("hammer", "sinusoidal")
ORDINATES = ("alpha_tpp", "rate_of_sink", "gamma", "inflow_angle", "effective_inflow_angle")

# The zero effective-inflow line is drawn up to this alpha_TPP (rad, 23 deg): at low mu it climbs
# steeply out of any sphere grid.
_ZERO_INFLOW_LINE_TOP = 0.4
_ORDINATE_LABELS = {
    "alpha_tpp": r"tip-path-plane angle $\alpha_{TPP}$ (deg)",
    "rate_of_sink": "rate of sink R/S (ft/min)",
    "gamma": r"flight path angle $\gamma$ (deg)",
    "inflow_angle": r"inflow angle $\chi'$ (deg)",
    "effective_inflow_angle": r"effective inflow angle $\chi''$ (deg)",
}


# --- projection -----------------------------------------------------------------------------


def equal_area_projection(psi, theta, projection: str = "hammer") -> tuple[np.ndarray, np.ndarray]:
    """Map coordinates (x, y) of sphere points (psi, theta), rad, on an equal-area projection.

    Centred on psi = pi (ahead), psi = pi/2 (advancing side) to the right (module docstring).
    psi = 0 (aft) is the right edge and psi = 2 pi the left one, so a periodic grid closed with
    its first column repeated at 2 pi draws without a seam; psi outside [0, 2 pi] is wrapped
    into [0, 2 pi) first.
    """
    check_choice("projection", projection, PROJECTIONS)
    psi, theta = np.broadcast_arrays(np.asarray(psi, dtype=float), np.asarray(theta, dtype=float))
    wrapped = np.where((psi < 0) | (psi > 2 * np.pi), np.mod(psi, 2 * np.pi), psi)
    longitude = np.pi - wrapped  # in [-pi, pi]
    if projection == "sinusoidal":
        return longitude * np.cos(theta), theta.copy()
    d = np.sqrt(1.0 + np.cos(theta) * np.cos(longitude / 2))
    return 2 * np.sqrt(2) * np.cos(theta) * np.sin(longitude / 2) / d, np.sqrt(2) * np.sin(theta) / d


def _periodic(psi: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """psi and the (n_psi, ...) values with the first column repeated at psi + 2 pi, closing the seam."""
    return np.append(psi, psi[0] + 2 * np.pi), np.concatenate([values, values[:1]], axis=0)


def _overall_db(spl_db: np.ndarray, band_hz: np.ndarray, band: float | None) -> tuple[np.ndarray, str]:
    """The bands summed in energy (OASPL), or the one band nearest `band` Hz; and its name."""
    if band is None:
        return as_numpy(units.energy_to_db(np.sum(as_numpy(units.db_to_energy(spl_db)), axis=-1))), "OASPL"
    k = int(np.argmin(np.abs(np.log(band_hz / band))))
    return spl_db[..., k], f"{band_hz[k]:.0f} Hz band"


def _sphere_levels(source, mu, alpha_tpp, band):
    """(psi, theta, level (n_psi, n_theta), what the level is, the state) of a sphere or a database's."""
    if isinstance(source, RadiationSphere):
        spl, psi, theta, band_hz = (as_numpy(x) for x in (source.spl_db, source.psi, source.theta, source.band_hz))
        state = (float(source.mu), float(source.alpha_tpp))
    elif isinstance(source, SphereDatabase):
        if mu is None or alpha_tpp is None:
            raise ValueError("a SphereDatabase needs mu and alpha_tpp (rad) to choose the sphere to draw")
        spl = as_numpy(source.select(mu, alpha_tpp))
        psi, theta, band_hz = (as_numpy(x) for x in (source.psi, source.theta, source.band_hz))
        state = (float(mu), float(alpha_tpp))
    else:
        raise ValueError(f"source must be a RadiationSphere or a SphereDatabase, got {type(source).__name__}")
    level, name = _overall_db(spl, band_hz, band)
    return psi, theta, level, name, state


def _graticule(ax, projection: str, theta_min: float, theta_max: float) -> None:
    """Longitudes every 45 deg and latitudes every 30 deg, labelled, and the map's outline."""
    theta = np.linspace(theta_min, theta_max, 61)
    for psi_deg in range(0, 361, 45):
        x, y = equal_area_projection(np.deg2rad(psi_deg), theta, projection)
        edge = psi_deg in (0, 360)
        ax.plot(x, y, color="black" if edge else "0.35", linewidth=0.9 if edge else 0.4)
        lx, ly = equal_area_projection(np.deg2rad(psi_deg), 0.0, projection)
        ax.annotate(f"{psi_deg % 360}", (float(lx), float(ly)), fontsize=7, ha="center", va="bottom", color="0.2")
    psi = np.linspace(0.0, 2 * np.pi, 181)
    for theta_deg in np.arange(-90, 31, 30):
        if np.deg2rad(theta_deg) < theta_min - 1e-9 or np.deg2rad(theta_deg) > theta_max + 1e-9:
            continue
        x, y = equal_area_projection(psi, np.deg2rad(theta_deg), projection)
        ax.plot(x, y, color="0.35", linewidth=0.4)
        ax.annotate(f"{theta_deg}", (float(x[0]), float(y[0])), fontsize=7, ha="right", va="center", color="0.2")
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ax.spines.values():
        side.set_visible(False)


def sphere_maps(
    spheres: Sequence[RadiationSphere] | SphereDatabase,
    states: Sequence[tuple[float, float]] | None = None,
    *,
    titles: Sequence[str] | None = None,
    band_hz: float | None = None,
    projection: str = "hammer",
    level_step_db: float = 3.0,
    range_db: float | None = 30.0,
    ncols: int | None = None,
) -> Figure:
    """SPL on radiation spheres, side by side on one colour scale (Fig. 2.8, 5.5).

    **Arguments:**

    - `spheres`: `RadiationSphere`s, or a `SphereDatabase` with `states`, the (mu, alpha_TPP
      in rad) of each sphere to draw (interpolated in energy between the stored ones).
    - `titles`: one per panel; default "mu = ..., alpha_TPP = ... deg".
    - `band_hz`: draw the one-third-octave band nearest this frequency; default the overall
      level (the bands summed in energy), as the seed's maps do.
    - `projection`: ``"hammer"`` or ``"sinusoidal"`` (module docstring), both equal-area.
    - `level_step_db`: spacing of the filled contours, dB; the top level is the maximum.
    - `range_db`: the colour scale spans this many dB below the maximum (lower levels share its
      lowest colour), so the dipole's null in the rotor plane does not take the scale; None
      spans every level drawn.
    - `ncols`: panels per row (default all in one row, up to 4).

    **Returns:** the figure; each panel marks its own maximum with a white star.
    """
    check_choice("projection", projection, PROJECTIONS)
    if isinstance(spheres, SphereDatabase):
        if states is None:
            raise ValueError("a SphereDatabase needs states: a sequence of (mu, alpha_tpp) to draw")
        panels = [_sphere_levels(spheres, mu, alpha, band_hz) for mu, alpha in states]
    else:
        panels = [_sphere_levels(sphere, None, None, band_hz) for sphere in spheres]
    if not panels:
        raise ValueError("nothing to draw: give at least one sphere")
    if titles is not None and len(titles) != len(panels):
        raise ValueError(f"titles has {len(titles)} entries for {len(panels)} spheres")
    if not level_step_db > 0:
        raise ValueError(f"level_step_db = {level_step_db!r} must be > 0 dB")
    top = max(float(np.max(p[2])) for p in panels)
    bottom = min(float(np.min(p[2])) for p in panels)
    if range_db is not None:
        if not range_db > 0:
            raise ValueError(f"range_db = {range_db!r} must be > 0 dB or None")
        bottom = max(bottom, top - range_db)
    levels = top - level_step_db * np.arange(np.ceil((top - bottom) / level_step_db) + 1)[::-1]
    if levels.size < 2:
        levels = np.array([top - level_step_db, top])
    n = len(panels)
    ncols = ncols or min(n, 4)
    nrows = -(-n // ncols)
    fig, axes = new_figure(nrows, ncols, width_in=3.6 * ncols + 0.8, height_in=2.4 * nrows + 0.4)
    filled = None
    for index, ax in enumerate(axes.ravel()):
        if index >= n:
            ax.set_visible(False)
            continue
        psi, theta, level, name, (mu, alpha) = panels[index]
        closed_psi, closed = _periodic(psi, level)
        grid_psi, grid_theta = np.meshgrid(closed_psi, theta, indexing="ij")
        x, y = equal_area_projection(grid_psi, grid_theta, projection)
        filled = ax.contourf(x, y, closed, levels=levels, cmap="jet", extend="min")
        i, j = np.unravel_index(np.argmax(level), level.shape)
        sx, sy = equal_area_projection(psi[i], theta[j], projection)
        ax.plot([sx], [sy], marker="*", color="white", markeredgecolor="black", markersize=9)
        _graticule(ax, projection, float(theta[0]), float(theta[-1]))
        ax.set_title(
            titles[index] if titles is not None else rf"$\mu$ = {mu:.3f}, $\alpha_{{TPP}}$ = {np.rad2deg(alpha):+.2f} deg",
            fontsize=9,
        )
        ax.set_xlabel(r"azimuth $\psi$ (deg; 180 ahead, 90 advancing side)", fontsize=7)
        ax.set_ylabel(r"elevation $\theta$ (deg)", fontsize=7)
    fig.colorbar(filled, ax=axes.ravel().tolist(), label=f"{name} (dB re 20 uPa)", shrink=0.9)
    return fig


def sphere_map(
    source: RadiationSphere | SphereDatabase,
    *,
    mu: float | None = None,
    alpha_tpp: float | None = None,
    band_hz: float | None = None,
    projection: str = "hammer",
    level_step_db: float = 3.0,
    range_db: float | None = 30.0,
    title: str | None = None,
) -> Figure:
    """One radiation sphere's SPL on an equal-area map (Fig. 2.7, 5.4): `sphere_maps` of one.

    `source` is a `RadiationSphere`, or a `SphereDatabase` with the state (`mu`, `alpha_tpp`
    in rad) to draw.
    """
    if isinstance(source, SphereDatabase):
        return sphere_maps(
            source, [(mu, alpha_tpp)], titles=None if title is None else [title], band_hz=band_hz,
            projection=projection, level_step_db=level_step_db, range_db=range_db,
        )
    if mu is not None or alpha_tpp is not None:
        raise ValueError("mu and alpha_tpp choose a database's sphere; a RadiationSphere has its own")
    return sphere_maps(
        [source], titles=None if title is None else [title], band_hz=band_hz, projection=projection,
        level_step_db=level_step_db, range_db=range_db,
    )


# --- P_av over the flight state ---------------------------------------------------------------


def _momentum_state(mu, alpha_tpp, thrust_coefficient, tip_speed_ft_s):
    """(V, lambda, v_I) ft/s of momentum theory (eq 2.7) at (mu, alpha_TPP), non-dimensionally.

    Only C_T and Omega R matter: with T = C_T rho A (Omega R)^2, rho and A cancel (set to 1).
    """
    airspeed = mu * tip_speed_ft_s / np.cos(alpha_tpp)
    thrust = thrust_coefficient * tip_speed_ft_s**2
    inflow = as_numpy(performance.momentum_inflow(airspeed, alpha_tpp, thrust, 1.0, 1.0))
    return airspeed, inflow, airspeed * np.sin(alpha_tpp) - inflow


def _database_constants(db: SphereDatabase) -> tuple[float, float, float]:
    """(C_T, Omega R in ft/s, k_d) the database was made at."""
    c_t, m_h, k_d = float(db.thrust_coefficient), float(db.hover_tip_mach), float(db.drag_coefficient)
    return c_t, m_h * units.SPEED_OF_SOUND_FT_S, k_d


def average_power_ordinate(
    db: SphereDatabase, ordinate: str = "alpha_tpp", *, form: str = "small-angle", k: float | None = None
) -> np.ndarray:
    """The value of `ordinate` at each (mu, alpha_TPP) node of `db`, (n_mu, n_alpha), in display units.

    ``"alpha_tpp"`` and the angles in deg, ``"rate_of_sink"`` R/S = -V sin(gamma) in ft/min.
    gamma and R/S use `performance.flight_path_angle` (`form`) and need the database's k_d; the inflow
    angles chi' = atan(lambda / (V cos alpha)) (eq 2.9) and chi'' (eq 2.11, 5.3, factor `k`) use
    momentum theory at its C_T and M_H. **Raises:** `ValueError` when the database lacks what
    the ordinate needs (made without an aircraft: C_T, M_H and k_d are NaN), or one with a C_T
    or M_H axis (draw a slice, `db.at(...)`).
    """
    check_choice("ordinate", ordinate, ORDINATES)
    db.check_mu_alpha_only("a P_av map")
    mu, alpha = np.meshgrid(as_numpy(db.mu), as_numpy(db.alpha_tpp), indexing="ij")
    if ordinate == "alpha_tpp":
        return np.rad2deg(alpha)
    c_t, tip_speed, k_d = _database_constants(db)
    if ordinate in ("gamma", "rate_of_sink"):
        if not (np.isfinite(k_d) and np.isfinite(tip_speed)):
            raise ValueError(
                f"ordinate={ordinate!r} needs the database's drag_coefficient k_d and hover_tip_mach, which are "
                "unknown (NaN): make the database with an aircraft, or pass them to SphereDatabase.from_arrays"
            )
        gamma = as_numpy(performance.flight_path_angle(alpha, mu, k_d, form))
        if ordinate == "gamma":
            return np.rad2deg(gamma)
        airspeed = mu * tip_speed / (np.cos(alpha) if form == "exact" else 1.0)
        return as_numpy(performance.rate_of_sink_ft_min(airspeed, gamma))
    if not (np.isfinite(c_t) and np.isfinite(tip_speed)):
        raise ValueError(
            f"ordinate={ordinate!r} needs the database's thrust_coefficient and hover_tip_mach, which are unknown "
            "(NaN): make the database with an aircraft, or pass them to SphereDatabase.from_arrays"
        )
    airspeed, inflow, induced = _momentum_state(mu, alpha, c_t, tip_speed)
    if ordinate == "inflow_angle":
        return np.rad2deg(np.arctan2(inflow, airspeed * np.cos(alpha)))
    if k is None:
        raise ValueError("ordinate='effective_inflow_angle' needs k, the induced inflow factor of eq 2.11")
    return np.rad2deg(np.arctan2(-k * induced + airspeed * np.sin(alpha), airspeed * np.cos(alpha)))


def average_power_map(
    db: SphereDatabase,
    ordinate: str = "alpha_tpp",
    *,
    k: float | None = None,
    form: str = "small-angle",
    level_step_db: float = 1.0,
    ax=None,
) -> Figure:
    """Filled contours of P_av (eq 2.21, 5.2) over advance ratio and `ordinate` (Fig. 2.9, 5.6).

    **Arguments:**

    - `db`: the database (its complete spheres; missing ones are left blank).
    - `ordinate`: ``"alpha_tpp"`` (Fig. 2.9a, 5.6a), ``"rate_of_sink"`` (Fig. 5.6b),
      ``"gamma"`` (Fig. 5.6c), ``"inflow_angle"`` (Fig. 2.9b) or ``"effective_inflow_angle"``
      (Fig. 2.9c; needs `k`), each node moved to its value (`average_power_ordinate`).
    - `k`: if given, the zero effective-inflow line lambda' = 0 (eq 2.11) with this k is drawn
      bold, mapped onto the ordinate (`performance.zero_effective_inflow_alpha`): the seed's correlation.
    - `form`: the steady relation from alpha_TPP to gamma and R/S (`performance.flight_path_angle`).
    - `level_step_db`: contour spacing.
    - `ax`: draw into this axes instead of a new figure.

    **Returns:** the figure. The maximum of each mu column is marked (dots), the ridge the seed
    reads off (e.g. R/S about 700 ft/min for the AH-1, Fig. 5.6b).
    """
    p_av = as_numpy(db.average_power_db())
    y = average_power_ordinate(db, ordinate, form=form, k=k)
    mu = np.broadcast_to(as_numpy(db.mu)[:, None], p_av.shape)
    if ax is None:
        fig, axes = new_figure(1, 1, width_in=6.0, height_in=4.6)
        ax = axes[0, 0]
    else:
        fig = ax.figure
    finite = np.isfinite(p_av)
    if not finite.any():
        raise ValueError("the database has no complete sphere to draw")
    top, bottom = float(np.nanmax(p_av)), float(np.nanmin(p_av))
    levels = np.arange(np.floor(bottom / level_step_db), np.ceil(top / level_step_db) + 1) * level_step_db
    filled = ax.contourf(mu, y, np.ma.masked_invalid(p_av), levels=levels, cmap="jet")
    ax.contour(mu, y, np.ma.masked_invalid(p_av), levels=levels[::3], colors="0.25", linewidths=0.4)
    fig.colorbar(filled, ax=ax, label=r"$P_{av}$ (dB)")
    ridge = np.nanargmax(np.where(finite, p_av, -np.inf), axis=1)
    rows = np.arange(p_av.shape[0])
    ax.plot(mu[rows, ridge], y[rows, ridge], "o", color="white", markeredgecolor="black", markersize=4,
            label=r"max $P_{av}$ at each $\mu$")
    if k is not None:
        c_t, tip_speed, k_d = _database_constants(db)
        mu_line = np.linspace(float(db.mu[0]), float(db.mu[-1]), 60)
        alpha_line = as_numpy(performance.zero_effective_inflow_alpha(mu_line, c_t, k))
        alpha_line = np.where(alpha_line <= _ZERO_INFLOW_LINE_TOP, alpha_line, np.nan)
        y_line = _line_ordinate(ordinate, mu_line, alpha_line, c_t, tip_speed, k_d, form, k)
        ax.plot(mu_line, y_line, color="black", linewidth=2.5, label=rf"$\lambda' = 0$, k = {k:g} (eq 2.11)")
    ax.legend(fontsize=8, loc="best")
    ax.set_xlabel(r"advance ratio $\mu$")
    ax.set_ylabel(_ORDINATE_LABELS[ordinate])
    name = f"{db.aircraft_name}: " if db.aircraft_name else ""
    ax.set_title(f"{name}average radiated BVI noise $P_{{av}}$", fontsize=10)
    return fig


def _line_ordinate(ordinate, mu, alpha, c_t, tip_speed, k_d, form, k):
    """`ordinate` along the curve (mu, alpha(mu)) (the same relations as `average_power_ordinate`)."""
    if ordinate == "alpha_tpp":
        return np.rad2deg(alpha)
    if ordinate in ("gamma", "rate_of_sink"):
        gamma = as_numpy(performance.flight_path_angle(alpha, mu, k_d, form))
        if ordinate == "gamma":
            return np.rad2deg(gamma)
        airspeed = mu * tip_speed / (np.cos(alpha) if form == "exact" else 1.0)
        return as_numpy(performance.rate_of_sink_ft_min(airspeed, gamma))
    airspeed, inflow, induced = _momentum_state(mu, alpha, c_t, tip_speed)
    if ordinate == "inflow_angle":
        return np.rad2deg(np.arctan2(inflow, airspeed * np.cos(alpha)))
    return np.rad2deg(np.arctan2(-k * induced + airspeed * np.sin(alpha), airspeed * np.cos(alpha)))


# --- intersection loci ------------------------------------------------------------------------


def intersection_loci(
    mu: Sequence[float] = (0.1, 0.15, 0.2, 0.25),
    n_blades: int = 2,
    *,
    hover_tip_mach: float | None = None,
    azimuth_step_deg: float = 5.0,
) -> Figure:
    """Blade-vortex intersection locations in the tip-path plane, one panel per advance ratio (Fig. 2.1).

    The intersections of eq 2.4 (`qsam_jax.source.blade_vortex_intersections`), sampled every
    `azimuth_step_deg` of the reference blade as the seed's figure is, so their spacing along a
    locus shows its speed (widely spaced: a near-parallel interaction). Seen from above with the
    flight direction (psi = 180 deg) up and the advancing side (psi = 90 deg) to the right: the
    horizontal axis is y / R, the vertical -x / R. Given `hover_tip_mach`, the points are coloured
    by |M_tr| (eq 2.5), clipped at 3.
    """
    mu = [float(m) for m in mu]
    if not mu:
        raise ValueError("mu must hold at least one advance ratio")
    if not 0 < azimuth_step_deg <= 90:
        raise ValueError(f"azimuth_step_deg = {azimuth_step_deg!r} must be in (0, 90] deg")
    fig, axes = new_figure(1, len(mu), width_in=3.3 * len(mu) + 0.6, height_in=3.6)
    psi = np.deg2rad(np.arange(0.0, 360.0, azimuth_step_deg))
    circle = np.linspace(0, 2 * np.pi, 200)
    scatter = None
    for ax, advance in zip(axes.ravel(), mu):
        loci = blade_vortex_intersections(advance, n_blades, psi)
        valid = as_numpy(loci.valid).astype(bool)
        x, y = as_numpy(loci.x)[valid], as_numpy(loci.y)[valid]
        ax.plot(np.sin(circle), np.cos(circle), color="black", linewidth=0.8)
        if hover_tip_mach is None:
            ax.plot(y, -x, ".", color="black", markersize=2.5)
        else:
            azimuth = np.broadcast_to(psi[:, None, None], valid.shape)[valid]
            m_tr = np.abs(as_numpy(trace_mach_number(
                advance, azimuth, as_numpy(loci.radius_ratio)[valid], as_numpy(loci.interaction_angle)[valid],
                hover_tip_mach,
            )))
            scatter = ax.scatter(y, -x, c=np.minimum(m_tr, 3.0), s=4, cmap="viridis", vmin=0.0, vmax=3.0)
        ax.set_aspect("equal")
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        ax.set_xlabel(r"$y/R$ (advancing side +)")
        ax.set_ylabel(r"$-x/R$ (forward +)")
        ax.set_title(rf"$\mu$ = {advance:g}, $N_b$ = {n_blades}", fontsize=10)
    if scatter is not None:
        fig.colorbar(scatter, ax=axes.ravel().tolist(), label=r"trace Mach number $|M_{tr}|$ (eq 2.5)")
    return fig
