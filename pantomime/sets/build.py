"""Build the bundled instruction sets from key poses: ``python -m pantomime.sets.build``.

A key pose is (time [s], elevation, plane, twist, theta2 [rad]) in the anatomical terms
of :mod:`pantomime.model.poses`. At each one, the servo angles that hold it still in 1 g with
every tension >= PRETENSION are solved for; between key poses the angles are blended
with a smoothstep (zero slope at both ends, so the servos start and stop gently) and
sampled every SAMPLE_INTERVAL seconds.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..instructions import InstructionSet
from ..model.arm import load_arm
from ..model.poses import euler_from_anatomical
from ..physics.statics import holding_angles
from . import SET_NAMES

PRETENSION = 2.0  # [N] keeps every cord taut without destabilising the poses
SAMPLE_INTERVAL = 0.05  # [s] 20 Hz, the BrainStem link's budget is 16 Hz, the Maestro's 50 Hz

REST = (0.0, 0.0, 0.0, 0.3)
#: name -> [(time [s], elevation, plane, twist, theta2 [rad])]
KEY_POSES = {
    # reach forward and a little across, elbow opening, then back
    "reach": [
        (0.0, *REST),
        (0.5, *REST),
        (2.5, 1.0, 0.5, 0.0, 0.6),
        (3.5, 1.0, 0.5, 0.0, 0.6),
        (5.5, *REST),
        (6.0, *REST),
    ],
    # raise the arm sideways, forearm up, wave by rotating the humerus, lower
    "wave": [
        (0.0, *REST),
        (0.5, *REST),
        (2.5, 0.9, 1.2, 0.0, 1.5),
        (3.1, 0.9, 1.2, 0.35, 1.5),
        (3.7, 0.9, 1.2, -0.35, 1.5),
        (4.3, 0.9, 1.2, 0.35, 1.5),
        (4.9, 0.9, 1.2, -0.35, 1.5),
        (5.5, 0.9, 1.2, 0.0, 1.5),
        (7.5, *REST),
        (8.0, *REST),
    ],
    # hand up to the brow: humerus raised forward-out, elbow well bent, rotated in
    "salute": [
        (0.0, *REST),
        (0.5, *REST),
        (2.5, 1.2, 1.0, 0.4, 1.9),
        (4.0, 1.2, 1.0, 0.4, 1.9),
        (6.0, *REST),
        (6.5, *REST),
    ],
}


def key_lambdas(arm, poses) -> np.ndarray:
    """Holding servo angles [rad] at each key pose, shape (len(poses), muscles)."""
    rows = []
    for _, elevation, plane, twist, theta2 in poses:
        euler = euler_from_anatomical(arm.rest_euler, elevation, plane, twist, theta2)
        hold = holding_angles(arm, arm.q_from_euler(euler), 9.81, PRETENSION)
        if not hold.stable:
            print(
                f"warning: key pose {(elevation, plane, twist, theta2)} is held but not stably "
                f"(stiffness eigenvalues {np.round(np.linalg.eigvalsh(hold.stiffness), 3)} N m/rad)"
            )
        rows.append(hold.lam)
    return np.array(rows)


def build_set(arm, poses) -> InstructionSet:
    """Blend the key poses' holding angles into a sampled instruction set."""
    times = np.array([p[0] for p in poses])
    lams = key_lambdas(arm, poses)
    t = np.arange(0.0, times[-1] + 1e-9, SAMPLE_INTERVAL)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    s = np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0)
    s = s * s * (3.0 - 2.0 * s)  # smoothstep
    values = lams[k] + s[:, None] * (lams[k + 1] - lams[k])
    return InstructionSet(t, arm.muscle_names, values)


def main(argv=None) -> int:
    """Rebuild the bundled sets (or those named) into ``--out`` (default: this package)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=list(SET_NAMES), help="sets to build")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent, help="output directory")
    args = parser.parse_args(argv)
    arm = load_arm()
    for name in args.names:
        poses = KEY_POSES[name]
        table = "\n".join(
            f"  t = {p[0]:4.1f} s: elevation {p[1]:.2f}, plane {p[2]:.2f}, twist {p[3]:+.2f}, theta2 {p[4]:.2f} rad"
            for p in poses
        )
        comment = (
            f"PANTOMIME bundled instruction set '{name}' for the default arm (urdf/).\n"
            "Servo horn angles lambda [rad] versus time [s]; made by python -m pantomime.sets.build\n"
            f"from key poses held still in 1 g (tensions >= {PRETENSION} N), smoothstep blends:\n{table}"
        )
        path = build_set(arm, poses).to_csv(args.out / f"{name}.csv", comment)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
