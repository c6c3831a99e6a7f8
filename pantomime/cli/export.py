"""Export subcommands: ``export-mjcf`` (the arm for MuJoCo)."""

from __future__ import annotations

import argparse
from pathlib import Path

#: subcommand -> one-line help (``pantomime --help`` lists these without importing the rest)
COMMANDS = {
    "export-mjcf": "write the arm as a MuJoCo MJCF file (ball shoulder, tendons, actuators)",
}


def add_parser(subparsers) -> None:
    """Register ``pantomime export-mjcf``."""
    parser = subparsers.add_parser(
        "export-mjcf",
        help=COMMANDS["export-mjcf"],
    )
    parser.add_argument("--out", required=True, type=Path, help="MJCF file to write")
    parser.add_argument("--gravity", type=float, default=9.81, help="gravity [m/s^2] along -x_i (0 for 0 g)")
    parser.add_argument("--timestep", type=float, default=1e-4, help="MuJoCo RK4 step [s]")
    parser.add_argument("--urdf", type=Path, default=None, help="URDF (default: the bundled arm)")
    parser.add_argument("--muscles", type=Path, default=None, help="muscle file (default: beside the URDF)")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from ..model.arm import load_arm
    from ..model.mjcf import to_mjcf

    arm = load_arm(args.urdf, args.muscles)
    args.out.write_text(to_mjcf(arm, args.gravity, args.timestep), encoding="utf-8")
    print(f"wrote {args.out}")
    return 0
