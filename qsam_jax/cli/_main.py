"""The `qsam` program: argument parsing, process set-up and the one-line error contract."""

from __future__ import annotations

import argparse
import os
import sys

import jax

from .. import __version__
from . import _demo, _map, _optimize, _spheres, _state, _trajectory
from . import _simulate

# XLA's YNNPACK fusion made our all-pairs reductions 5-7x slower (benchmarks/README.md).
FAST_XLA_FLAGS = "--xla_cpu_experimental_ynn_fusion_type="


class UsageError(Exception):
    """Bad command-line syntax; the message is the one line to print."""


class _Parser(argparse.ArgumentParser):
    """An `ArgumentParser` whose errors are raised as one line instead of usage text plus exit."""

    def error(self, message: str):
        raise UsageError(f"{self.prog}: error: {message} (see '{self.prog} --help')")


def configure_process() -> None:
    """Set up JAX for a `qsam` process: float64 results, and faster XLA CPU reductions.

    XLA reads XLA_FLAGS when JAX starts its backend, at the first computation rather than at
    import, so setting it here still counts; a value the user has set is left alone. Only the
    program does this, never the library.
    """
    if "XLA_FLAGS" not in os.environ:
        os.environ["XLA_FLAGS"] = FAST_XLA_FLAGS
    jax.config.update("jax_enable_x64", True)


def build_parser() -> argparse.ArgumentParser:
    """The `qsam` parser with every command registered."""
    parser = _Parser(
        prog="qsam",
        description="Quasi-Static Acoustic Mapping (Q-SAM) of helicopter BVI noise.",
    )
    parser.add_argument("--version", action="version", version=f"qsam_jax {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _state.add_parser(subparsers)
    _trajectory.add_parser(subparsers)
    _demo.add_parser(subparsers)
    _spheres.add_parser(subparsers)
    _map.add_parser(subparsers)
    _simulate.add_parser(subparsers)
    _optimize.add_parser(subparsers)
    return parser


def _fail(error: BaseException, status: int) -> int:
    """Print `qsam: error: <reason>` on one line (library messages may wrap) and return `status`."""
    print(f"qsam: error: {' '.join(str(error).split())}", file=sys.stderr)
    return status


def main(argv: list[str] | None = None) -> int:
    """Run `qsam` with `argv` (default: the command line) and return the exit status.

    0 on success; 2 for bad input (the reason goes to stderr on one line); 1 when an output cannot
    be written. Called with `argv=None`, as the
    installed program is, it also configures this process's JAX (`configure_process`);
    in-process callers (tests, notebooks) keep their own configuration.
    """
    if argv is None:
        configure_process()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.run(args)
    except SystemExit as done:  # --help and --version exit through argparse
        return int(done.code or 0)
    except UsageError as error:  # already "qsam <command>: error: ..."
        print(error, file=sys.stderr)
        return 2
    except (ValueError, FileNotFoundError) as error:  # bad input
        return _fail(error, 2)
    except OSError as error:  # an output that cannot be written
        return _fail(error, 1)
