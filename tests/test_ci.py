"""The test command: CI (.ci/run) runs exactly the README's, and its second part, the chain on
the XLA path (``QSAM_JAX_NO_NATIVE=1 ... -m xla_path``), selects tests of every stage it names
(pytest exits with status 5 when a selection is empty)."""

import ast
import pathlib
import re

REPOSITORY = pathlib.Path(__file__).parents[1]
XLA_PATH_STAGES = ("source", "spheres", "ground")


def readme_test_command() -> str:
    commands = [line for line in (REPOSITORY / "README.md").read_text().splitlines()
                if line.startswith("python3 -m venv .venv") and "pytest" in line]
    assert len(commands) == 1, commands
    return commands[0]


def test_ci_runs_the_readmes_test_command():
    ci = [line for line in (REPOSITORY / ".ci" / "run").read_text().splitlines() if "pytest" in line]
    assert ci == [readme_test_command()]


def marked_xla_path(path: pathlib.Path) -> list[str]:
    """The test functions of a file decorated with ``pytest.mark.xla_path``."""
    return [node.name for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test_")
            and any("pytest.mark.xla_path" in ast.unparse(d) for d in node.decorator_list)]


def test_the_xla_path_run_selects_tests_of_every_stage_it_names():
    command = readme_test_command()
    run = re.search(r"QSAM_JAX_NO_NATIVE=1 \S+ -m pytest -m xla_path ((?:tests/\w+ ?)+)", command)
    assert run is not None, command
    assert run.group(1).split() == [f"tests/{stage}" for stage in XLA_PATH_STAGES]
    for stage in XLA_PATH_STAGES:
        files = sorted((REPOSITORY / "tests" / stage).glob("test_*.py"))
        assert any(marked_xla_path(f) for f in files), stage
