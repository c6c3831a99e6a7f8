"""Build the benchmark's instruction sets: ``python benchmarks/make_sets.py``.

``flight20.csv`` is 20 s, the length of a parabola's 0 g window (flight.md: about 22 s):
from rest, reach forward, raise the arm sideways with the forearm up and wave, salute,
and back to rest. Every key pose is held still in 1 g (:func:`pantomime.sets.build.build_set`).
``flight80.csv`` repeats it four times (the duration-scaling benchmark).
Rebuild both after changing the bundled arm.
"""

from __future__ import annotations

from pathlib import Path

from pantomime import load_arm
from pantomime.sets.build import build_set

HERE = Path(__file__).resolve().parent / "sets"
REST = (0.0, 0.0, 0.0, 0.3)  # (elevation, plane, twist, theta2) [rad]
REACH = (1.0, 0.5, 0.0, 0.6)
SIDE = (0.9, 1.2, 0.0, 1.5)
SALUTE = (1.2, 1.0, 0.4, 1.9)
#: (time [s], elevation, plane, twist, theta2 [rad]) over one 20 s window
FLIGHT = [
    (0.0, *REST), (1.0, *REST), (4.0, *REACH), (5.5, *REACH), (8.5, *SIDE),
    (9.1, 0.9, 1.2, 0.35, 1.5), (9.7, 0.9, 1.2, -0.35, 1.5), (10.3, 0.9, 1.2, 0.35, 1.5),
    (10.9, *SIDE), (13.5, *SALUTE), (15.5, *SALUTE), (19.0, *REST), (20.0, *REST),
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
