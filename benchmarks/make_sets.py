"""Build the benchmark's instruction sets: ``python benchmarks/make_sets.py``.

``flight20.csv`` is 20 s, the length of a parabola's 0 g window (flight.md: about 22 s):
from rest to a ready pose, reach forward, swing out sideways with the forearm up and
turn the humerus (a slow wave), back through the ready pose to rest. Every key pose is
held still in 1 g (:func:`pantomime.sets.build.build_set`).
``flight80.csv`` repeats it four times (the duration-scaling benchmark).
Rebuild both after changing the bundled arm.
"""

from __future__ import annotations

from pathlib import Path

from pantomime import load_arm
from pantomime.sets.build import build_set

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
