"""Prediction subcommands: ``simulate``, ``gravity-compare`` and ``demo``."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import SimulationError
from .options import model_options
from .plot_worker import PlotWorker
from .progress import Progress

#: subcommand -> one-line help (``pantomime --help`` lists these without importing the rest)
COMMANDS = {
    "simulate": "predict the motion for an instruction set",
    "gravity-compare": "the same set in 1 g and in 0 g, and the difference",
    "demo": "predict the bundled reach, wave and salute in 1 g and 0 g",
}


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
    import numpy as np

    hand = traj.hand
    reach = np.linalg.norm(hand, axis=1)
    lines = [
        f"{label}: {traj.t[-1] - traj.t[0]:.2f} s, {traj.metadata.get('steps', '?')} steps, "
        f"{traj.metadata.get('wall_time_s', '?')} s wall"
        + (f" (and {traj.metadata['compile_time_s']} s compiling, once)" if "compile_time_s" in traj.metadata else ""),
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
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = Path(args.set).stem
    with PlotWorker() as plots:  # imports matplotlib while the prediction runs
        traj = _predict(args, args.gravity, f"simulate {stem}", out_dir, stem)
        csv_path = traj.to_csv(out_dir / f"{stem}.csv")
        _submit_trajectory_plots(plots, traj, out_dir, stem)
        print(_summary(traj, f"{stem} ({traj.metadata['gravity']})"))
        pngs = plots.results()
    print("wrote " + ", ".join(str(p) for p in [csv_path, *pngs]))
    return 0


def run_gravity_compare(args) -> int:
    """``pantomime gravity-compare``: the same set in 1 g and 0 g, and their difference."""
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = Path(args.set).stem
    with PlotWorker() as plots:  # draws the 1 g plots while the 0 g prediction runs
        one_g = _predict(args, args.g, f"{stem} in 1 g", out_dir, f"{stem}_1g")
        _submit_trajectory_plots(plots, one_g, out_dir, f"{stem}_1g")
        zero_g = _predict(args, 0.0, f"{stem} in 0 g", out_dir, f"{stem}_0g")
        _submit_trajectory_plots(plots, zero_g, out_dir, f"{stem}_0g")
        plots.submit("plot_comparison", one_g, zero_g, ("1 g", "0 g"), out_dir / f"{stem}_1g_vs_0g.png")
        files = [one_g.to_csv(out_dir / f"{stem}_1g.csv"), zero_g.to_csv(out_dir / f"{stem}_0g.csv")]
        print(f"Same servo sequence '{stem}', 1 g ({args.g} m/s^2) versus 0 g:")
        print(_summary(one_g, "  1 g"))
        print(_summary(zero_g, "  0 g"))
        print(_separation(one_g, zero_g))
        pngs = plots.results()
    print("wrote " + ", ".join(str(p) for p in [*files, *pngs]))
    return 0


def _submit_trajectory_plots(plots: PlotWorker, traj, out_dir: Path, stem: str) -> None:
    """The figures of ``pantomime.plots.plot_trajectory``, one job each (the largest first)."""
    for name in ("hand", "muscles", "angles"):
        plots.submit(f"plot_{name}", traj, out_dir / f"{stem}_{name}.png")


def _separation(one_g, zero_g) -> str:
    import numpy as np

    gap = np.linalg.norm(one_g.hand - zero_g.hand, axis=1)
    k = int(np.argmax(gap))
    return (
        f"  hand separation: RMS {1000 * np.sqrt(np.mean(gap**2)):.1f} mm, "
        f"max {1000 * gap[k]:.1f} mm at t = {one_g.t[k]:.2f} s, final {1000 * gap[-1]:.1f} mm\n"
        f"  peak tension 1 g {one_g.tension.max():.1f} N vs 0 g {zero_g.tension.max():.1f} N"
    )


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
        help=COMMANDS["simulate"],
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
    model_options(p)
    p.set_defaults(func=run_simulate)

    p = subparsers.add_parser(
        "gravity-compare",
        help=COMMANDS["gravity-compare"],
        description="Run SET.csv in 1 g and in 0 g and plot how differently the arm moves "
        "for the exact same servo sequence (the seed's question).",
    )
    p.add_argument("set", type=Path, help="instruction set CSV")
    p.add_argument("--g", type=float, default=9.81, help="the '1 g' gravity magnitude [m/s^2] (default 9.81)")
    p.add_argument("--out", default="pantomime-out", help="output directory")
    model_options(p)
    p.set_defaults(func=run_gravity_compare)

    p = subparsers.add_parser("demo", help=COMMANDS["demo"])
    p.add_argument("--out", default="pantomime-demo", help="output directory (default pantomime-demo)")
    model_options(p)
    p.set_defaults(func=run_demo)
