"""Build the benchmark's instruction sets: ``python benchmarks/make_sets.py``.

``flight20.csv`` is 20 s, the length of a parabola's 0 g window (flight.md: about 22 s):
from rest to a ready pose, reach forward, swing out sideways with the forearm up and
turn the humerus (a slow wave), back through the ready pose to rest. Every key pose is
held still in 1 g (:func:`pantomime.holding_angles`), blended by a smoothstep: the way the
bundled sets were made before the designer, kept here so the benchmark's input stays the same kind.
``flight80.csv`` repeats it four times (the duration-scaling benchmark).
``smooth20_linear_k.csv`` is the same poses as a smooth, taut set (issue 15), for the
Hooke's-law arm (``tests/data/muscles_linear_k.toml``, which the MJCF holds exactly: the
MuJoCo comparison): holding angles with 3 N of pretension (every cord stays taut, no stop
touched), blended with a C2 smootherstep and sampled at 100 Hz, declared ``cubic`` (read as
the C2 spline through the samples). ``python benchmarks/make_sets.py [NAME ...]`` rebuilds the named sets (default
all) after changing the bundled arm.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from pantomime import InstructionSet, bundled_model_dir, holding_angles, load_arm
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


SMOOTH_PRETENSION = 3.0  # [N] at the key poses: with 2 N a cord goes slack between two of them
SMOOTH_RATE = 100.0  # [Hz]


def smooth_set(arm, poses) -> InstructionSet:
    """Holding angles at the key poses, blended by the C2 smootherstep, 100 Hz, interpolation 'cubic'."""
    times = np.array([p[0] for p in poses])
    lams = np.array(
        [
            holding_angles(
                arm, arm.q_from_euler(euler_from_anatomical(arm.rest_euler, *p[1:])), 9.81, SMOOTH_PRETENSION
            ).lam
            for p in poses
        ]
    )
    t = np.arange(0.0, times[-1] + 1e-9, 1.0 / SMOOTH_RATE)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    s = np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0)
    s = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)  # smootherstep: zero rate and acceleration at the poses
    return InstructionSet(t, arm.muscle_names, lams[k] + s[:, None] * (lams[k + 1] - lams[k]), "cubic")


def main(argv=None) -> int:
    """Write the named sets (default flight20, flight80, smooth20) beside this script."""
    names = (sys.argv[1:] if argv is None else argv) or ["flight20", "flight80", "smooth20"]
    HERE.mkdir(exist_ok=True)
    arm = load_arm()
    if "smooth20" in names:
        hooke = load_arm(
            bundled_model_dir() / "pantomime_arm.urdf", HERE.parents[1] / "tests/data/muscles_linear_k.toml"
        )
        comment = (
            "PANTOMIME benchmark set 'smooth20' (benchmarks/make_sets.py) for the Hooke's-law arm "
            "(tests/data/muscles_linear_k.toml): key poses held in 1 g with 3 N pretension, C2 smootherstep "
            "blends, 100 Hz samples, read as a cubic spline"
        )
        print(f"wrote {smooth_set(hooke, FLIGHT).to_csv(HERE / 'smooth20_linear_k.csv', comment)}")
    for name, poses in (("flight20", FLIGHT), ("flight80", repeated(FLIGHT, 4, 20.0))):
        if name not in names:
            continue
        comment = (
            f"PANTOMIME benchmark set '{name}' (benchmarks/make_sets.py): key poses held still "
            "in 1 g, smoothstep blends, 20 Hz samples"
        )
        path = build_set(arm, poses).to_csv(HERE / f"{name}.csv", comment)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
