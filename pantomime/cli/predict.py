"""Prediction subcommands: ``simulate``, ``gravity-compare`` and ``demo``."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..errors import SimulationError
from .progress import Progress


def _model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--urdf", type=Path, help="arm URDF (default: the bundled arm, urdf/pantomime_arm.urdf)")
    parser.add_argument("--muscles", type=Path, help="muscle file (default: muscles.toml beside the URDF)")
    parser.add_argument("--tol", type=float, default=None, help="integrator tolerance, relative (default 1e-7)")
    parser.add_argument(
        "--servo",
        choices=("ideal", "servo"),
        default="ideal",
        help="servo model: ideal (lambda = command) or servo (speed and stall limited)",
    )
    parser.add_argument("--rate", type=float, default=100.0, help="output samples per second [Hz] (default 100)")
    parser.add_argument(
        "--shoulder",
        choices=("spherical", "euler"),
        default="spherical",
        help="shoulder form of the model (default spherical: no gimbal lock)",
    )


def _predict(args, gravity, label, out_dir: Path, stem: str):
    from ..instructions import InstructionSet
    from ..model.arm import load_arm
    from ..simulation import DEFAULT_TOLERANCE, simulate

    arm = load_arm(args.urdf, args.muscles, shoulder=args.shoulder)
    instructions = InstructionSet.from_csv(args.set)
    progress = Progress(label)
    partial = out_dir / f"{stem}.partial.csv"
    try:
        traj = simulate(
            arm,
            instructions,
            gravity,
            tol=args.tol or DEFAULT_TOLERANCE,
            servo=args.servo,
            sample_rate=args.rate,
            progress=progress,
            partial_csv=partial,
        )
    except SimulationError as e:
        progress.done()
        saved = e.trajectory.to_csv(out_dir / f"{stem}.failed.csv") if e.trajectory is not None else None
        partial.unlink(missing_ok=True)
        raise SimulationError(f"{e} (motion up to the failure saved in {saved})", e.trajectory, e.time) from None
    progress.done()
    partial.unlink(missing_ok=True)
    return traj


def _summary(traj, label: str) -> str:
    hand = traj.hand
    reach = np.linalg.norm(hand, axis=1)
    lines = [
        f"{label}: {traj.t[-1] - traj.t[0]:.2f} s, {traj.metadata.get('steps', '?')} steps, "
        f"{traj.metadata.get('wall_time_s', '?')} s wall",
        f"  hand start {np.round(hand[0], 4).tolist()} m, end {np.round(hand[-1], 4).tolist()} m"
        " (x up, y right, z forward)",
        f"  hand travelled {np.sum(np.linalg.norm(np.diff(hand, axis=0), axis=1)):.3f} m, "
        f"distance from shoulder {reach.min():.3f}-{reach.max():.3f} m",
        f"  peak tension {traj.tension.max():.1f} N ({traj.muscle_names[int(np.argmax(traj.tension.max(axis=0)))]}), "
        f"peak servo torque {traj.servo_torque.max():.3f} N m",
    ]
    events = traj.stop_events()
    if events:
        lines.append(
            "  bone stops hit: "
            + ", ".join(f"{name} at {t:.2f} s ({np.degrees(p):.1f} deg)" for t, name, p in events[:6])
        )
    if traj.servo_stalled.any():
        j = int(np.argmax(traj.servo_stalled.any(axis=0)))
        lines.append(f"  servo stall reached ({traj.muscle_names[j]} first)")
    return "\n".join(lines)


def run_simulate(args) -> int:
    """``pantomime simulate``: one prediction, CSV and PNG plots."""
    from ..plots import plot_trajectory

    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = Path(args.set).stem
    traj = _predict(args, args.gravity, f"simulate {stem}", out_dir, stem)
    csv_path = traj.to_csv(out_dir / f"{stem}.csv")
    pngs = plot_trajectory(traj, out_dir, stem)
    print(_summary(traj, f"{stem} ({traj.metadata['gravity']})"))
    print("wrote " + ", ".join(str(p) for p in [csv_path, *pngs]))
    return 0


def run_gravity_compare(args) -> int:
    """``pantomime gravity-compare``: the same set in 1 g and 0 g, and their difference."""
    from ..plots import plot_comparison, plot_trajectory

    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = Path(args.set).stem
    one_g = _predict(args, args.g, f"{stem} in 1 g", out_dir, f"{stem}_1g")
    zero_g = _predict(args, 0.0, f"{stem} in 0 g", out_dir, f"{stem}_0g")
    files = [one_g.to_csv(out_dir / f"{stem}_1g.csv"), zero_g.to_csv(out_dir / f"{stem}_0g.csv")]
    files += plot_trajectory(one_g, out_dir, f"{stem}_1g") + plot_trajectory(zero_g, out_dir, f"{stem}_0g")
    files.append(plot_comparison(one_g, zero_g, ("1 g", "0 g"), out_dir / f"{stem}_1g_vs_0g.png"))
    gap = np.linalg.norm(one_g.hand - zero_g.hand, axis=1)
    k = int(np.argmax(gap))
    print(f"Same servo sequence '{stem}', 1 g ({args.g} m/s^2) versus 0 g:")
    print(_summary(one_g, "  1 g"))
    print(_summary(zero_g, "  0 g"))
    print(
        f"  hand separation: RMS {1000 * np.sqrt(np.mean(gap**2)):.1f} mm, "
        f"max {1000 * gap[k]:.1f} mm at t = {one_g.t[k]:.2f} s, "
        f"final {1000 * gap[-1]:.1f} mm"
    )
    print(f"  peak tension 1 g {one_g.tension.max():.1f} N vs 0 g {zero_g.tension.max():.1f} N")
    print("wrote " + ", ".join(str(p) for p in files))
    return 0


def run_demo(args) -> int:
    """``pantomime demo``: predict every bundled set in 1 g and 0 g."""
    from ..sets import SET_NAMES, set_path

    out_root = Path(args.out)
    for name in SET_NAMES:
        sub = argparse.Namespace(**vars(args))
        sub.set, sub.out, sub.g = set_path(name), out_root / name, 9.81
        print(f"== {name} ==")
        run_gravity_compare(sub)
    print(
        f"\nDemo done. Open the PNG files in {out_root.resolve()}/<set>/ (e.g. reach/reach_1g_vs_0g.png);"
        " the CSV files beside them hold every sample (see docs/trajectory-file.md)."
    )
    return 0


def add_parser(subparsers) -> None:
    """Register ``simulate``, ``gravity-compare`` and ``demo``."""
    p = subparsers.add_parser(
        "simulate",
        help="predict the motion for an instruction set",
        description="Integrate the equations of motion for SET.csv (servo angles [rad] vs time [s]) "
        "and write the trajectory CSV and PNG plots (inertial frame: x up, y right, z forward).",
    )
    p.add_argument("set", type=Path, help="instruction set CSV: 't [s]', then one 'NAME [rad]' column per muscle")
    p.add_argument(
        "--gravity",
        default="9.81",
        help="gravity: magnitude [m/s^2] along -x_i (9.81, 0, 1.8), 'parabola', or a CSV 't [s],gx,gy,gz [m/s^2]'",
    )
    p.add_argument("--out", default="pantomime-out", help="output directory (default pantomime-out)")
    _model_options(p)
    p.set_defaults(func=run_simulate)

    p = subparsers.add_parser(
        "gravity-compare",
        help="the same set in 1 g and in 0 g, and the difference",
        description="Run SET.csv in 1 g and in 0 g and plot how differently the arm moves "
        "for the exact same servo sequence (the seed's question).",
    )
    p.add_argument("set", type=Path, help="instruction set CSV")
    p.add_argument("--g", type=float, default=9.81, help="the '1 g' gravity magnitude [m/s^2] (default 9.81)")
    p.add_argument("--out", default="pantomime-out", help="output directory")
    _model_options(p)
    p.set_defaults(func=run_gravity_compare)

    p = subparsers.add_parser("demo", help="predict the bundled reach, wave and salute in 1 g and 0 g")
    p.add_argument("--out", default="pantomime-demo", help="output directory (default pantomime-demo)")
    _model_options(p)
    p.set_defaults(func=run_demo)
