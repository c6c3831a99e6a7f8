"""Write the example data sets of calibration/data/ (all SYNTHETIC, seeded, reproducible).

Known parameters (pantomime.calibrate.synthetic: UPPER_ARM, FOREARM, BLUE, and the
perturbed muscle paths and servo maps drawn here) plus the instrument noise of
PROTOCOL.md. The truth goes to calibration/data/truth.json so a fit can be checked.

    python calibration/make_synthetic_data.py [--seed 2025] [--out calibration/data]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pantomime import load_arm  # noqa: E402
from pantomime.calibrate import synthetic as S  # noqa: E402


def main(argv=None) -> int:
    """Generate every example CSV and truth.json; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2025)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "data"))
    args = parser.parse_args(argv)
    out = Path(args.out)
    rng = np.random.default_rng(args.seed)
    seed = args.seed
    written = [
        S.write(out / "pendulum_upper_arm.csv", S.pendulum_csv(S.UPPER_ARM, rng, seed, two_pivots=True)),
        S.write(out / "pendulum_forearm_record.csv", S.pendulum_record_csv(S.FOREARM, rng, seed)),
        S.write(out / "torsion_upper_arm.csv", S.torsion_csv(S.UPPER_ARM, rng, seed)),
        S.write(out / "torsion_forearm.csv", S.torsion_csv(S.FOREARM, rng, seed)),
        S.write(out / "hooke_blue.csv", S.hooke_csv(rng, seed)),
        S.write(out / "hooke_yellow_published.csv", S.published_yellow_csv()),
    ]
    arm = load_arm(shoulder="euler")
    names = [m.name for m in arm.muscle_file.muscles]
    servo_truth = S.servo_truth(names, rng)
    pulse, horn = S.servo_csvs(servo_truth, rng, seed)
    written += [S.write(out / "servo_pulse.csv", pulse), S.write(out / "servo_horn.csv", horn)]
    # One consistent synthetic world: the muscles' true tubing stiffness (blue) and horn
    # radii are the ones the hooke and servo data sets are generated from.
    true_muscles = S.perturbed_muscles(S.with_true_tubing_and_horns(arm.muscle_file.muscles, S.BLUE, servo_truth), rng)
    written.append(S.write(out / "geometry_tensions.csv", S.geometry_csv(arm, true_muscles, rng, seed)))
    truth = {
        "seed": seed,
        "upper_arm": S.UPPER_ARM,
        "forearm": S.FOREARM,
        "blue_tubing": S.BLUE,
        "servo": {
            n: {"pulse_at_zero": p0, "us_per_rad": spr, "horn_radius": r} for n, (p0, spr, r) in servo_truth.items()
        },
        "paths": {m.name: [list(p.xyz) for p in m.path] for m in true_muscles},
    }
    written.append(S.write(out / "truth.json", json.dumps(truth, indent=1) + "\n"))
    for path in written:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
