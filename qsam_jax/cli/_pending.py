"""Commands of the `qsam` contract that later versions provide: listed, documented, and refused.

They exit with status 2 and say what is missing, rather than print placeholder output that could
be mistaken for a result.
"""

from __future__ import annotations

import argparse

# command -> (what it will do, the stage it waits for)
PENDING = {
    "optimize": ("Appendix-D low-noise approach design", "the optimisation stage"),
}


class NotAvailableError(Exception):
    """A command of the contract that this version does not implement yet."""


def add_parsers(subparsers) -> None:
    """Register every pending command; each takes any arguments, so that it can say it is not available."""
    for name, (does, waits_for) in PENDING.items():
        parser = subparsers.add_parser(
            name,
            help=f"{does} [not available yet]",
            description=f"{does}. Not available yet in this version: it needs {waits_for}.",
        )
        parser.set_defaults(run=_not_available, takes_any_arguments=True)


def _not_available(args: argparse.Namespace) -> int:
    _, waits_for = PENDING[args.command]
    raise NotAvailableError(f"'qsam {args.command}' is not available yet in this version (it needs {waits_for})")
