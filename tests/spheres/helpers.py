"""An analytic sphere function and a small build of it, shared by the sphere-database build tests
(`tests/spheres/test_build.py`, `test_command.py`) and the processes they spawn, which import it."""

import os
import pathlib
import signal
import time
import types

import jax.numpy as jnp
import numpy as np

import qsam_jax as qs
from qsam_jax.spheres import build

MU = [0.10, 0.15, 0.20]
ALPHA = np.deg2rad([-2.0, 0.0, 2.0, 4.0]).tolist()
BANDS_HZ = 1000.0 * 10.0 ** (np.arange(-13, -9) / 10.0)  # 50 to 100 Hz, exact one-third-octave centres
STOP = "QSAM_TEST_STOP"  # "<action> <mu>": analytic_sphere stops the build at the first sphere of that mu
HANGING = "QSAM_TEST_HANGING"  # the folder where action "hang" marks each process it holds


def analytic_sphere(ac, mu, alpha_tpp, *, n_psi=8, n_theta=5, radius_ft=550.0, thrust_coefficient=None,
                    hover_tip_mach=None):
    """A cheap, smooth sphere, made a JAX array of the default float: the builder's precision must
    reach the workers for their spheres to equal this process's. Obeys $QSAM_TEST_STOP."""
    action, _, at = os.environ.get(STOP, "").partition(" ")
    if at == repr(mu) or action == "slow":
        if action == "interrupt":
            raise KeyboardInterrupt  # as Ctrl-C does
        if action == "exit-worker":
            os._exit(1)  # a worker process dying
        if action == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        if action == "slow":  # every sphere takes a while, so that a kill lands mid-build
            time.sleep(0.3)
        if action == "hang":  # a long sphere, during which the build's process is killed
            (pathlib.Path(os.environ[HANGING]) / str(os.getpid())).touch()
            time.sleep(600)
    psi = np.arange(n_psi) * (2 * np.pi / n_psi)
    theta = np.linspace(-np.pi / 2, np.pi / 6, n_theta)
    spl = (
        60.0
        + 100.0 * mu
        + 50.0 * np.sin(alpha_tpp + 0.1)
        + 5.0 * np.cos(psi)[:, None, None] * np.sin(theta)[None, :, None]
        - np.log10(BANDS_HZ) / 3.0
        + float(ac.weight_lb) / 1e4
        + (0.0 if thrust_coefficient is None else 1e3 * thrust_coefficient)
        + (0.0 if hover_tip_mach is None else 10.0 * hover_tip_mach**2)
    )
    return types.SimpleNamespace(
        spl_db=jnp.asarray(spl, dtype=float), psi=psi, theta=theta, band_hz=BANDS_HZ, radius_ft=radius_ft
    )


def build_analytic(path, ac="AH-1", **options):
    """`build` of `analytic_sphere` over MU x ALPHA at `path` (8 azimuths, no progress bar)."""
    return build(
        qs.aircraft.load(ac),
        mu=MU,
        path=path,
        sphere_fn=analytic_sphere,
        progress=False,
        n_psi=8,
        **{"alpha_tpp": ALPHA, **options},
    )
