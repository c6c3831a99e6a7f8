"""The ``pantomime`` command line: one subcommand per job.

Each subcommand lives in the module that does the job and exposes
``add_parser(subparsers)``, which registers the parser and sets ``func(args) -> int``.
Heavy imports happen inside the subcommand that needs them.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import PantomimeError

#: Modules that contribute subcommands, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "pantomime.cli.predict",
    "pantomime.cli.design",
    "pantomime.cli.export",
    "pantomime.calibrate.cli",
    "pantomime.driver.cli",
    "pantomime.observe.cli",
    "pantomime.viewer.cli",
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand (SI units throughout)."""
    parser = argparse.ArgumentParser(
        prog="pantomime",
        description="Predict, drive and check the motion of the PANTOMIME muscle-driven arm. "
        "SI units: seconds, metres, radians, newtons (degrees only where an option says so).",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"pantomime {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except PantomimeError as e:
        print(f"pantomime {args.command}: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"pantomime {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
