"""The layer order of the packages and the privacy of their `_modules`, as pyproject.toml's
`[tool.importlinter]` contracts state them (README, "Architecture"), checked by import-linter."""

import os
import pathlib
import subprocess
import sys

import qsam_jax

REPOSITORY = pathlib.Path(__file__).parents[1]


def test_the_checked_package_is_this_checkout():
    assert pathlib.Path(qsam_jax.__file__).parent == REPOSITORY / "qsam_jax"


def test_each_stage_imports_only_the_stages_below_it_and_no_other_packages_private_modules():
    """The `layers` contract (cli > plot > optimize | flight > ground > spheres > source >
    trajectory > performance > aircraft | atmosphere > units > the bottom floor) and the
    `private_modules` one; the output names each offending import and its line."""
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPOSITORY), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(
        [sys.executable, "-c", "from importlinter.cli import lint_imports_command; lint_imports_command()",
         str(REPOSITORY / "pyproject.toml"), "--no-cache"],
        cwd=REPOSITORY, env=environment, capture_output=True, text=True, timeout=300,
    )
    assert "Contracts: 2 kept, 0 broken." in done.stdout, done.stdout + done.stderr
    assert done.returncode == 0, done.stdout + done.stderr
