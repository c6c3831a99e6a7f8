"""Build the benchmark's instruction sets: ``python benchmarks/make_sets.py``.

``flight20.csv`` is 20 s, the length of a parabola's 0 g window (flight.md: about 22 s):
from rest to a ready pose, reach forward, swing out sideways with the forearm up and
turn the humerus (a slow wave), back through the ready pose to rest. Every key pose is
held still in 1 g (:func:`pantomime.holding_angles`), blended by a smoothstep: the way the
bundled sets were made before the designer, kept here so the benchmark's input stays the same kind.
``flight80.csv`` repeats it four times (the duration-scaling benchmark).
Rebuild both after changing the bundled arm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pantomime import InstructionSet, holding_angles, load_arm
from pantomime.model.poses import euler_from_anatomical

HERE = Path(__file__).resolve().parent / "sets"
REST = (0.0, 0.0, 0.0, 0.3)  # (elevation, plane, twist, theta2) [rad]
READY = (0.3, 0.3, 0.0, 0.9)  # elbow bent: the straight-arm stop stays out of reach
REACH = (1.0, 0.5, 0.0, 1.0)
SIDE = (0.8, 1.1, 0.0, 1.4)
#: (time [s], elevation, plane, twist, theta2 [rad]) over one 20 s window: slow enough
#: that in 1 g the arm follows the poses without touching a stop
FLIGHT = [
    (0.0, *REST),
    (1.0, *REST),
    (4.0, *READY),
    (7.0, *REACH),
    (8.0, *REACH),
    (10.5, *SIDE),
    (11.5, 0.8, 1.1, 0.2, 1.4),
    (12.5, 0.8, 1.1, -0.2, 1.4),
    (13.5, *SIDE),
    (16.5, *READY),
    (19.0, *REST),
    (20.0, *REST),
]


PRETENSION = 2.0  # [N] tension floor of the holding angles
SAMPLE_INTERVAL = 0.05  # [s] 20 Hz command samples


def build_set(arm, poses) -> InstructionSet:
    """The key poses' holding angles (1 g) blended by a smoothstep, sampled every SAMPLE_INTERVAL."""
    times = np.array([p[0] for p in poses])
    lams = np.array(
        [
            holding_angles(arm, arm.q_from_euler(euler_from_anatomical(arm.rest_euler, *p[1:])), 9.81, PRETENSION).lam
            for p in poses
        ]
    )
    t = np.arange(0.0, times[-1] + 1e-9, SAMPLE_INTERVAL)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    s = np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0)
    s = s * s * (3.0 - 2.0 * s)
    return InstructionSet(t, arm.muscle_names, lams[k] + s[:, None] * (lams[k + 1] - lams[k]))


def repeated(poses, times: int, period: float):
    """The key poses ``times`` times over, each copy shifted by ``period`` [s]."""
    out = list(poses)
    for k in range(1, times):
        out += [(t + k * period, *rest) for t, *rest in poses[1:]]
    return out


def main() -> int:
    """Write flight20.csv and flight80.csv beside this script."""
    HERE.mkdir(exist_ok=True)
    arm = load_arm()
    for name, poses in (("flight20", FLIGHT), ("flight80", repeated(FLIGHT, 4, 20.0))):
        comment = (
            f"PANTOMIME benchmark set '{name}' (benchmarks/make_sets.py): key poses held still "
            "in 1 g, smoothstep blends, 20 Hz samples"
        )
        path = build_set(arm, poses).to_csv(HERE / f"{name}.csv", comment)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
