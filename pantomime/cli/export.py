"""Export subcommands: ``export-mjcf`` (the arm for MuJoCo)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .options import gravity_magnitude, number, output_file

#: subcommand -> one-line help (``pantomime --help`` lists these without importing the rest)
COMMANDS = {
    "export-mjcf": "write the arm as a MuJoCo MJCF file (ball shoulder, tendons, actuators)",
}
DEFAULT_TIMESTEP = 1e-4  # [s] RK4 step of the cross-engine check (docs/mujoco.md)
MAX_TIMESTEP = 0.01  # [s] MuJoCo's default is 0.002 s; a longer step is not a simulation of this arm


def add_parser(subparsers) -> None:
    """Register ``pantomime export-mjcf``."""
    parser = subparsers.add_parser(
        "export-mjcf",
        help=COMMANDS["export-mjcf"],
        description="Write the arm (URDF and muscle file) as a MuJoCo MJCF model: one ball joint for the "
        "shoulder, a hinge for the elbow, each muscle a spatial tendon through its path points with a "
        "pulling-only position actuator (kp = k, kv = c), gravity along -x_i and the RK4 integrator. "
        "What differs from PANTOMIME's own prediction (bone stops, slack damping): docs/mujoco.md.",
        epilog="examples:\n  pantomime export-mjcf --out arm.xml\n"
        "  pantomime export-mjcf --gravity 0 --timestep 5e-4 --urdf my-arm/pantomime_arm.urdf --out my_arm_0g.xml",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    output_file(parser, "--out", required=True, help="MJCF file to write")
    parser.add_argument(
        "--gravity",
        type=gravity_magnitude,
        default=9.81,
        help="gravity magnitude [m/s^2] along -x_i, within +/-50; 0 for 0 g (default %(default)s)",
    )
    parser.add_argument(
        "--timestep",
        type=number(0.0, MAX_TIMESTEP, "s"),
        default=DEFAULT_TIMESTEP,
        help=f"MuJoCo RK4 step [s], in (0, {MAX_TIMESTEP:g}] (default %(default)g)",
    )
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
