"""Shared helpers of the command-line tests."""

import pytest

from qsam_jax.cli import main


@pytest.fixture
def run_qsam(capsys):
    """Run `qsam ARGV...` in-process: (exit status, stdout, stderr)."""

    def run(*argv: str) -> tuple[int, str, str]:
        code = main([str(a) for a in argv])
        captured = capsys.readouterr()
        return code, captured.out, captured.err

    return run
