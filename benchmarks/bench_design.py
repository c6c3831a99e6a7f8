"""Design time of a 6 s gesture (issue 17): ``python benchmarks/bench_design.py [--repeats N]``.

Prints, for the bundled arm and the 6 s ``reach`` gesture in 1 g, the goal beside each figure:

- the design without refinement (inverse kinematics, dynamics, the tension SDP, servo
  angles and the verifying prediction): goal 2 s on 2 cores;
- with refinement forced to run (tolerance 0, a budget of 3 Gauss-Newton iterations) on
  the same gesture read ``linear``, whose open-loop error (~0.03 mm) leaves it something
  to correct (a cubic set's ~0.1 um does not): goal 30 s;
- the stages of the first, from one profiled run.

Each figure is the median of ``--repeats`` runs in this process after a warm-up run (numba
compiled, solvers loaded). The machine's load average is printed: a shared machine makes
every wall time longer.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pantomime import load_arm  # noqa: E402
from pantomime.design import design, gesture  # noqa: E402

GOAL_OPEN_LOOP = 2.0  # [s]
GOAL_REFINED = 30.0  # [s]
STAGES = (
    ("inverse kinematics", "solve_hand_path"),
    ("inverse dynamics", "muscle_torques"),
    ("stiffness terms", "stiffness_terms"),
    ("tension QP/SDP", "distribute_tensions"),
    ("servo angles", "servo_plan"),
    ("verifying prediction", "verify"),
)


def timed(function, repeats: int) -> tuple[float, float, object]:
    """(median, best) wall time [s] of ``function()`` over ``repeats`` runs, and its last result."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), result


def stage_times(function) -> dict[str, float]:
    """Cumulative time [s] of each pipeline stage in one profiled run (profiling adds overhead)."""
    profile = cProfile.Profile()
    profile.runcall(function)
    stats = pstats.Stats(profile).stats
    out = {}
    for label, name in STAGES:
        out[label] = sum(v[3] for (_, _, fn), v in stats.items() if fn == name)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    arm = load_arm()
    target = gesture(arm, "reach")

    def open_loop():
        return design(arm, target, 9.81, refine=False)

    def refined():
        return design(arm, target, 9.81, interpolation="linear", tolerance=0.0, max_iterations=3)

    open_loop()  # warm-up: numba's cache, the solvers' imports
    load = os.getloadavg()
    print(f"design of the 6 s 'reach' in 1 g, bundled arm; load average {load[0]:.2f} {load[1]:.2f} (2 cores)")
    median, best, result = timed(open_loop, args.repeats)
    print(f"  without refinement: {median:6.2f} s (best {best:.2f} s)   goal <= {GOAL_OPEN_LOOP:g} s   "
          f"[{result.tracking.summary()}]")  # fmt: skip
    for label, seconds in stage_times(open_loop).items():
        print(f"      {label:22s} {seconds:6.3f} s (profiled)")
    median, best, result = timed(refined, max(1, args.repeats // 3))
    r = result.refinement
    print(f"  with refinement:    {median:6.2f} s (best {best:.2f} s)   goal <= {GOAL_REFINED:g} s   "
          f"[{r.iterations} iterations, {r.predictions} predictions, RMS {1e3 * r.rms_before:.4f} -> "
          f"{1e3 * r.rms_after:.4f} mm]")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
