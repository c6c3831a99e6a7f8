"""``pantomime view``: the arm in meshcat, live (localhost only) or as an offline HTML page."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..cli.options import gravity_magnitude, number, output_file

#: subcommand -> one-line help (``pantomime --help`` lists these without importing the rest)
COMMANDS = {
    "view": "show the arm in meshcat (poses, calibration poses, motions); --html writes an offline page",
}


def _pose_deg(text: str) -> tuple[float, ...]:
    """(phi, theta1, psi, theta2) [rad] from 'PHI,THETA1,PSI,THETA2' in degrees."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: give phi,theta1,psi,theta2 in degrees, e.g. -90,90,180,17")
    return tuple(math.radians(v) for v in values)


def add_parser(subparsers) -> None:
    """Register ``pantomime view``."""
    p = subparsers.add_parser(
        "view",
        help=COMMANDS["view"],
        description="Show the arm (URDF skeleton, muscles coloured by tension, servos, hand, inertial axes) "
        "in a meshcat viewer served on 127.0.0.1 only, or write it as a self-contained HTML page.",
        epilog="examples:\n  pantomime view --pose=-90,60,180,90\n"
        "  pantomime view --trajectory out/reach.csv --ghost out/0g/reach.csv --html reach.html",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    what = p.add_mutually_exclusive_group()
    what.add_argument(
        "--pose",
        type=_pose_deg,
        metavar="PHI,THETA1,PSI,THETA2",
        help="one pose, the seed's Euler angles in degrees (default: the rest pose)",
    )
    what.add_argument(
        "--poses",
        type=Path,
        metavar="CSV",
        help="poses to step through: columns phi, theta1, psi, theta2 with [deg] or [rad], optional 'pose' label",
    )
    what.add_argument(
        "--calibration",
        type=Path,
        metavar="RESULT.json|CSV",
        help="calibration poses of `calibrate geometry`: measured vs fitted (JSON) or nominal (CSV) muscle lengths",
    )
    what.add_argument("--trajectory", type=Path, metavar="TRAJ.csv", help="animate a predicted motion")
    p.add_argument(
        "--ghost",
        type=Path,
        metavar="TRAJ.csv",
        help="with --trajectory: a second motion drawn as a translucent ghost arm",
    )
    output_file(p, "--html", metavar="FILE", help="write a self-contained offline page and exit")
    p.add_argument(
        "--gravity",
        type=gravity_magnitude,
        default=9.81,
        help="gravity [m/s^2] for the tensions that hold --pose/--poses still, within +/-50 (default 9.81)",
    )
    p.add_argument(
        "--fps",
        type=number(1, 120, "Hz", low_inclusive=True, integer=True),
        default=30,
        help="animation frames per second [Hz], 1 to 120 (default 30)",
    )
    p.add_argument("--urdf", type=Path, help="arm URDF (default: the trajectory's, else the bundled arm)")
    p.add_argument("--muscles", type=Path, help="muscle file (default: muscles.toml beside the URDF)")
    p.set_defaults(func=run)


def write_html(vis, path: Path) -> Path:
    """Write meshcat's static page of the current scene (three.js embedded: opens offline)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(vis.static_html(), encoding="utf-8")
    return path


def run(args) -> int:
    """``pantomime view``."""
    import meshcat

    from .contents import build
    from .server import start_server, stop_server

    proc, zmq_url, web_url = start_server()
    try:
        vis = meshcat.Visualizer(zmq_url=zmq_url) if args.html is None else _quiet_visualizer(zmq_url)
        scene, poses, summary = build(args, vis)
        print(f"view: {summary}")
        if args.html is not None:
            print(f"view: wrote {write_html(vis, args.html)} (self-contained, opens offline)")
            return 0
        print(f"view: meshcat on {web_url} (bound to 127.0.0.1 only); open it in a browser")
        if len(poses) > 1:
            for k, pose in enumerate(poses):
                scene.show(pose)
                print(f"view: pose {k + 1}/{len(poses)}: {pose.panel[0] if pose.panel else ''}")
                if input("Enter: next pose, q: quit > ").strip().lower() == "q":
                    break
        else:
            input("view: press Enter to stop the viewer > ")
        return 0
    except EOFError:
        return 0
    finally:
        stop_server(proc)


def _quiet_visualizer(zmq_url: str):
    """A visualizer without meshcat's 'open the URL' banner (nobody needs it for a page)."""
    import contextlib
    import io

    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer(zmq_url=zmq_url)
