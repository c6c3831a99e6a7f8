"""``pantomime rig-design``: the tubing, cords and spools per muscle that make given gestures spread least."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from .options import number, output_dir, seed, servo_option
from .outputs import plan_outputs

log = logging.getLogger("pantomime.cli.rig_design")

COMMANDS = {"rig-design": "rig advice: per muscle the tubing, cord and spool that make given gestures spread least"}
BUNDLED = "bundled"
GRAVITIES = (9.81, 0.0)  # [m/s^2] the lab and weightlessness
MAX_GRAVITY = 30.0  # [m/s^2] 3 g: beyond, a unit mistake (mm/s^2)
FILES = ("muscles.toml", "rig_report.md")


def _gestures(arm, words):
    """(name, target) of each word: a gesture, ``bundled`` (reach, wave, salute) or a target file."""
    from ..design import GESTURES, gesture, read_target
    from ..errors import DesignError
    from ..sets import SET_NAMES

    out = []
    for word in words:
        if word == BUNDLED:
            out += [(name, gesture(arm, name)) for name in SET_NAMES]
        elif word in GESTURES:
            out.append((word, gesture(arm, word)))
        elif Path(word).is_file():
            out.append((Path(word).stem, read_target(Path(word))))
        else:
            raise DesignError(
                f"{word!r} is neither a gesture ({', '.join(GESTURES)}), '{BUNDLED}', nor an existing target file"
            )
    return out


def _label(name: str, gravity: float) -> str:
    return name if gravity == 9.81 else f"{name}_0g" if gravity == 0 else f"{name}_g{gravity:g}"


def run_rig_design(args) -> int:
    """Search, write the muscle file, read it back, design and re-score every set on both rigs, report."""
    import os

    from ..design.designer import DesignOptions
    from ..design.report import arm_label
    from ..design.rig import report
    from ..design.rig.colours import tubing_range
    from ..design.rig.search import search
    from ..design.rig.verification import check_sets, ensemble_checks, servo_use
    from ..design.rig.writer import check_read_back, muscle_text, write_whole
    from ..physics.arm import load_arm

    start = time.perf_counter()
    arm = load_arm(args.urdf, args.muscles).with_shoulder("spherical")
    gravities = tuple(dict.fromkeys(GRAVITIES if args.gravity is None else args.gravity))
    sets = [(_label(n, g), t, g) for n, t in _gestures(arm, args.gestures) for g in gravities]
    options = DesignOptions(servo=args.servo, rate=args.rate)
    result = search(arm, sets, options, say=log.info, rounds=args.rounds, colours=args.colours)
    out = Path(args.out)
    curves = tubing_range(arm.muscle_file.curves)
    header = (f"# rig-design: tubing, cords and spools chosen for {', '.join(result.labels)} (pantomime rig-design; "
              f"{out / FILES[1]}).\n# Everything else is from {arm_label(arm)}.\n")  # fmt: skip
    scratch = out / f".{FILES[0]}.unchecked"  # the final name only once it has been read back and checked
    write_whole(scratch, muscle_text(arm, result.suggested.rig, curves, header))
    try:
        suggested = load_arm(args.urdf, scratch).with_shoulder("spherical")
        check_read_back(suggested, result.suggested.rig)
        checks = check_sets(suggested, sets, options, log.info)
        base_checks = check_sets(arm, sets, options, log.info)
        ens = base_ens = []
        if args.ensemble >= 2:
            log.info("rig: forward ensembles of %s, %d members at 0.3 and 1 x the sigmas, each rig", sets[0][0],
                     args.ensemble)  # fmt: skip
            base_ens = ensemble_checks(base_checks[0], args.ensemble, args.seed)
            ens = ensemble_checks(checks[0], args.ensemble, args.seed)
    except BaseException:
        scratch.unlink(missing_ok=True)
        raise
    timing = f"Run: {time.perf_counter() - start:.0f} s, load average {os.getloadavg()[0]:.1f} at the end."
    text = report.markdown(arm, result, base_checks, checks, servo_use(base_checks), servo_use(checks), ens, base_ens,
                           _command(args, gravities), timing, args.colours or tuple(curves))  # fmt: skip
    os.replace(scratch, out / FILES[0])
    write_whole(out / FILES[1], text)
    print(report.summary(result, base_checks, checks))
    print(report.limiting_term(checks))
    print("wrote " + ", ".join(str(out / f) for f in FILES))
    return 0


def _command(args, gravities) -> str:
    """The run's command line, for the report."""
    words = ["pantomime rig-design", *args.gestures, *(f"--gravity {g:g}" for g in gravities), f"--out {args.out}"]
    if args.colours:
        words.append("--colours " + ",".join(args.colours))
    return " ".join(words + [f"--rounds {args.rounds}", f"--ensemble {args.ensemble}"])


def add_parser(subparsers) -> None:
    """Register ``rig-design``."""
    from ..design.designer import DEFAULT_RATE, RATE_RANGE
    from ..design.rig.colours import CHART
    from ..design.rig.search import MAX_ROUNDS

    p = subparsers.add_parser(
        "rig-design",
        help=COMMANDS["rig-design"],
        description="Per muscle, the Thera-Band colour, tubing rest length, cord length and spool radius that "
        "minimise the gestures' quasi-static linear hand spread over the documented uncertainties (the robust "
        "design's objective, docs/design.md) on the designer's own plan for each gesture, every set within each "
        "servo's horn range, slew and torque. Writes OUT/muscles.toml (the arm's muscle file with the suggested "
        "rig: pantomime design ... --muscles OUT/muscles.toml) and OUT/rig_report.md. SI units (mm in the text).",
        epilog="examples:\n  pantomime rig-design bundled --out out/rig\n"
        "  pantomime rig-design reach my_path.csv --gravity 0 --out out/rig-0g",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("gestures", nargs="+", help=f"gestures (reach, wave, salute, hold), '{BUNDLED}' (the three "
                   "bundled gestures) or target CSV files, as pantomime design takes them")  # fmt: skip
    p.add_argument(
        "--gravity",
        type=number(0.0, MAX_GRAVITY, unit="m/s^2", low_inclusive=True),
        action="append",
        help="gravity magnitude [m/s^2] along -x_i each gesture is designed for; repeat for several "
        "(default: 9.81 and 0, the lab and weightlessness)",
    )
    output_dir(p, "--out", default="pantomime-rig", help="output directory (default %(default)s)")
    plan_outputs(p, lambda args: [Path(args.out) / f for f in FILES])
    p.add_argument("--urdf", type=Path, help="arm URDF (default: the bundled arm)")
    p.add_argument("--muscles", type=Path, help="muscle file to start from (default: muscles.toml beside the URDF)")
    servo_option(p, "servo model designed for")
    p.add_argument(
        "--rate",
        type=number(*RATE_RANGE, unit="Hz", low_inclusive=True),
        default=DEFAULT_RATE,
        help="command samples per second [Hz] of the designs (default %(default)s)",
    )
    p.add_argument(
        "--rounds",
        type=number(0, 10, low_inclusive=True, integer=True),
        default=2,
        help=f"rounds of redesign and descent (default %(default)s; the search stops earlier when a round gains "
        f"nothing; at most {MAX_ROUNDS} are useful on the bundled arm)",
    )
    p.add_argument(
        "--colours",
        type=lambda text: _colours(text, CHART),
        help=f"comma-separated colours to choose from (default all: {', '.join(CHART)})",
    )
    p.add_argument(
        "--ensemble",
        type=number(0, 100, low_inclusive=True, integer=True),
        default=4,
        help="forward ensemble members per rig and scale for the check of the linear figure on the first set; "
        "0 = none (default %(default)s)",
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the ensemble draws, >= 0 (default %(default)s)")
    p.set_defaults(func=run_rig_design)


def _colours(text: str, chart) -> tuple[str, ...]:
    words = tuple(w.strip() for w in text.split(","))
    unknown = [w for w in words if w not in chart]
    if unknown or not words:
        raise argparse.ArgumentTypeError(f"{', '.join(unknown) or text!r}: choose colours from {', '.join(chart)}")
    return words


__all__ = ["add_parser"]
