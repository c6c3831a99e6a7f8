"""Prediction cost against MuJoCo at equal hand error (issue 24): ``python benchmarks/bench_mujoco_cost.py``.

Both engines predict the same 20 s motion of the Hooke's-law arm (``tests/data/muscles_linear_k.toml``,
which the exported MJCF holds exactly) in 1 g: the set ``smooth20_linear_k.csv`` (100 Hz samples of
C2 blends, taut cords, no stop touched) read two ways, ``cubic`` (the C2 spline through the samples:
a smooth set) and ``linear`` (piecewise linear, a kink at every sample: how a drive log reads).

- **Hand error**: each engine against its own converged solution (ours: the tolerance tightened until
  the hand path stops changing; MuJoCo: RK4 at 25 us, checked against 50 us), the largest distance
  [m] over the samples both have.
- **Our setting**: for each target (0.1 mm, 0.01 mm) the setting among :data:`OUR_SETTINGS` that
  reaches it with the fewest evaluations.
- **MuJoCo's setting**: RK4 (``mujoco.rollout`` on the exported MJCF) at its *cheapest stable step*
  that reaches the target: steps from :data:`MUJOCO_STEPS` (40 ms down to 100 us, every millisecond
  above 10 ms); a step is stable when its hand path stays finite and within :data:`UNSTABLE_ERROR` of
  the reference. Above 10 ms MuJoCo's hand is compared at its own steps (it has no output between
  them), from 10 ms down at the 100 Hz samples. Our tolerances are as finely spaced (8 a decade).
  The control held over a step is the command at the step's midpoint.
- **Cost**: CPU time of this process (robust to the other jobs of a shared machine; wall time
  printed too), alternating the two engines ``repeat`` times in this process (both see the same
  load), ratio = median of the paired ratios. The integration: ours is
  the integrator's own time (``wall_time_s``: from the initial state to every output sample's
  state), MuJoCo's is ``rollout`` (the model compiled and the controls computed beforehand) plus
  copying its positions out. The whole prediction: ours is ``simulate()`` (set-up, integration and
  the observation pass: hand, tensions, energies at every sample), against the same MuJoCo time
  (which computes no hand: this ratio is MuJoCo's most favourable view).

Goal (issue 24): ours / MuJoCo <= :data:`RATIO_GOAL` for both kinds of set.
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from pantomime import InstructionSet, load_arm  # noqa: E402
from pantomime.errors import SimulationError  # noqa: E402
from pantomime.physics.arm import bundled_model_dir  # noqa: E402
from pantomime.simulation import simulate  # noqa: E402

SMOOTH20 = HERE / "sets" / "smooth20_linear_k.csv"
LINEAR_MUSCLES = HERE.parent / "tests" / "data" / "muscles_linear_k.toml"
GRAVITY = 9.81  # [m/s^2]
DURATION = 20.0  # [s]
RATIO_GOAL = 0.5  # ours / MuJoCo at equal hand error (issue 24)
TARGETS = (1e-4, 1e-5)  # [m] the equal hand errors compared
TOLERANCES = tuple(10.0 ** (-3 - k / 8) for k in range(41))  # 1e-3 to 1e-8, 8 a decade (as fine as MuJoCo's steps)
#: our settings tried (keyword arguments of simulate), each at every tolerance of TOLERANCES: both pairs, (for the
#: linear reading) the kinks stepped over, and both step controls
OUR_SETTINGS = tuple(
    {"method": method, **kinks, **control}
    for control in ({}, {"step_control": "pi"})
    for kinks in ({}, {"kinks": "step-over"})
    for method in ("dopri5", "bs3")
)
TIGHT_TOLERANCES = (1e-9, 1e-10, 1e-11, 1e-12)
CONVERGED = 1e-8  # [m] our reference is converged when tightening changes the hand path less
#: [s] MuJoCo steps tried, coarsest first: every millisecond from 40 ms to 11 ms (compared at its own steps), then
#: 10 ms / k (compared at the 100 Hz samples)
MUJOCO_STEPS = tuple(m / 1000 for m in range(40, 10, -1)) + tuple(0.01 / k for k in range(1, 41))
MUJOCO_STEPS += tuple(0.01 / k for k in (50, 64, 80, 100))
FINE_SPACING = 1e-3  # [s] MuJoCo's reference is kept at this spacing, for the steps above 10 ms
MUJOCO_REFERENCE_STEPS = (2.5e-5, 5e-5)  # [s] MuJoCo's converged path, and its check
UNSTABLE_ERROR = 0.01  # [m] a hand path this far from the reference has blown up (or is not worth a ratio)
SAMPLE_RATE = 100.0  # [Hz]


def hooke_arm():
    return load_arm(bundled_model_dir() / "pantomime_arm.urdf", LINEAR_MUSCLES)


def hand_error(hand: np.ndarray, reference: np.ndarray) -> float:
    """Largest distance [m] between two sampled hand paths (inf if either is not finite)."""
    if not (np.all(np.isfinite(hand)) and np.all(np.isfinite(reference))):
        return math.inf
    return float(np.max(np.linalg.norm(hand - reference, axis=1)))


def our_reference(arm, instructions):
    """(hand path, tolerance, last change [m]) at the first tight tolerance that changes it < CONVERGED."""
    previous, change, used = None, math.inf, None
    for tol in TIGHT_TOLERANCES:
        try:
            hand = simulate(arm, instructions, GRAVITY, tol=tol).hand
        except SimulationError:
            break
        if previous is not None:
            change = hand_error(hand, previous)
        previous, used = hand, tol
        if change < CONVERGED:
            break
    return previous, used, change


def our_cheapest(arm, instructions, reference, target):
    """The (kwargs, error [m], evaluations) of the setting reaching ``target`` with the fewest evaluations."""
    best = None
    for setting in OUR_SETTINGS:
        for tol in TOLERANCES:
            kwargs = {**setting, "tol": tol}
            traj = simulate(arm, instructions, GRAVITY, **kwargs)
            error, evaluations = hand_error(traj.hand, reference), int(traj.metadata["evaluations"])
            if error <= target and (best is None or evaluations < best[2]):
                best = (kwargs, error, evaluations)
            if error <= target:
                break  # tighter costs more
    return best


class MujocoRun:
    """MuJoCo RK4 on the exported MJCF: ``hand(h)`` (hand path at its sample times) and ``time(h)``."""

    def __init__(self, arm, instructions, gravity: float = GRAVITY, duration: float = DURATION):
        import mujoco
        from mujoco import rollout

        from pantomime.export import mjcf

        self.mujoco, self.rollout, self.mjcf = mujoco, rollout, mjcf
        self.arm, self.ins = arm, instructions.reorder(arm.muscle_names)
        self.q0 = arm.rest_q()
        self.gravity, self.duration = gravity, duration  # [m/s^2], [s]
        self.models = {}

    def _prepared(self, h):
        """(model, data, initial state, controls) at step h [s], built once per step."""
        if h not in self.models:
            mujoco, mjcf = self.mujoco, self.mjcf
            model = mujoco.MjModel.from_xml_string(mjcf.to_mjcf(self.arm, self.gravity, h))
            data = mujoco.MjData(model)
            x, y, z, w = self.q0[:4]  # Pinocchio (x, y, z, w) -> MuJoCo (w, x, y, z)
            data.qpos[:] = [w, x, y, z, self.q0[4]]
            mujoco.mj_forward(model, data)
            spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
            state0 = np.empty(mujoco.mj_stateSize(model, spec))
            mujoco.mj_getState(model, data, state0, spec)
            n = int(round(self.duration / h))
            lam, rate = self.ins.sample((np.arange(n) + 0.5) * h + self.ins.t[0])  # command at each step's midpoint
            self.models[h] = (model, data, state0, self.mjcf.control(self.arm, lam, rate)[None], n)
        return self.models[h]

    @staticmethod
    def _every(h, spacing=None):
        """Steps between compared samples: ``spacing`` [s], else every step above 10 ms, else the 100 Hz samples."""
        if spacing is None:
            spacing = h if h > 0.01 + 1e-12 else 1.0 / SAMPLE_RATE
        return max(1, int(round(spacing / h)))

    def run(self, h, spacing=None):
        """(qpos rows at the compared samples (w, x, y, z, theta2), wall time [s] of the rollout and the read-out)."""
        model, data, state0, control, n = self._prepared(h)
        every = self._every(h, spacing)
        start = time.perf_counter()
        states, _ = self.rollout.rollout(model, data, state0, control, nstep=n)
        qpos = states[0, every - 1 :: every, 1:6].copy()
        return qpos, time.perf_counter() - start

    def hand(self, h, spacing=None):
        """Hand path [m] at t = 0 and every compared sample, and the sample spacing [s]."""
        qpos, _ = self.run(h, spacing)
        hand = [_hand(self.arm, self.q0)] + [_hand(self.arm, np.r_[qp[1:4], qp[0], qp[4]]) for qp in qpos]
        return np.array(hand), self._every(h, spacing) * h


def _hand(arm, q):
    pin.framesForwardKinematics(arm.model, arm.data, q)
    return arm.data.oMf[arm.hand_frame].translation.copy()


def mujoco_reference(mj: MujocoRun):
    """MuJoCo's converged hand path every FINE_SPACING, and its change from the check step [m] (at 100 Hz)."""
    reference, _ = mj.hand(MUJOCO_REFERENCE_STEPS[0], FINE_SPACING)
    check, _ = mj.hand(MUJOCO_REFERENCE_STEPS[1])
    stride = int(round(1.0 / (SAMPLE_RATE * FINE_SPACING)))
    return reference, hand_error(check, reference[::stride])


def mujoco_error(mj: MujocoRun, reference, h) -> float:
    """MuJoCo's hand error [m] at step h against its reference (every FINE_SPACING), at the samples both have."""
    hand, spacing = mj.hand(h)
    stride = int(round(spacing / FINE_SPACING))
    n = min(len(hand), (len(reference) - 1) // stride + 1)
    return hand_error(hand[:n], reference[::stride][:n])


def mujoco_cheapest(mj: MujocoRun, reference, target):
    """MuJoCo's cheapest stable step [s] reaching ``target`` and the errors seen (step -> error [m]).

    The steps of MUJOCO_STEPS are tried coarsest first; the first that is stable and within the
    target is the cheapest (RK4's cost is 4 evaluations per step whatever the step).
    """
    seen = {}
    for h in MUJOCO_STEPS:
        error = mujoco_error(mj, reference, h)
        seen[h] = error if error < UNSTABLE_ERROR else math.inf
        if seen[h] <= target:
            return h, seen
    return None, seen


def paired_ratio(ours, theirs, repeat):
    """Medians over alternate runs, CPU time and wall time: {(what, clock): median [s] or ratio}.

    ``ours()`` returns its integration's (CPU, wall) times [s]; ``theirs()`` is timed here.
    what: ``ours`` (the integration), ``whole`` (all of ours()), ``mujoco``, ``ratio``
    (integration / MuJoCo, the median of the paired ratios), ``ratio_whole``.
    """
    ours(), theirs()  # warm
    runs = {key: [] for key in ("ours", "whole", "mujoco")}
    for _ in range(repeat):
        cpu, wall = time.process_time(), time.perf_counter()
        integration = ours()
        whole = (time.process_time() - cpu, time.perf_counter() - wall)
        cpu, wall = time.process_time(), time.perf_counter()
        theirs()
        runs["ours"].append(integration)
        runs["whole"].append(whole)
        runs["mujoco"].append((time.process_time() - cpu, time.perf_counter() - wall))
    med = statistics.median
    result = {}
    for k, clock in enumerate(("cpu", "wall")):
        for key, values in runs.items():
            result[key, clock] = med(v[k] for v in values)
        for name, key in (("ratio", "ours"), ("ratio_whole", "whole")):
            result[name, clock] = med(a[k] / b[k] for a, b in zip(runs[key], runs["mujoco"]))
    return result


def compare(arm, interpolation: str, repeat: int) -> list[dict]:
    """One row per target: our setting and MuJoCo's step at equal hand error, and their cost."""
    instructions = InstructionSet.from_csv(SMOOTH20, interpolation)
    reference, ref_tol, ref_change = our_reference(arm, instructions)
    mj = MujocoRun(arm, instructions)
    mj_reference, mj_ref_change = mujoco_reference(mj)
    rows = []
    for target in TARGETS:
        ours = our_cheapest(arm, instructions, reference, target)
        h, seen = mujoco_cheapest(mj, mj_reference, target)
        row = {"set": interpolation, "target": target, "ours": ours, "h": h, "seen": seen, "ref": (ref_tol, ref_change)}
        row["mj_ref_change"] = mj_ref_change
        if ours is not None and h is not None:
            kwargs = ours[0]
            row["times"] = paired_ratio(
                lambda kwargs=kwargs: _integration_times(simulate(arm, instructions, GRAVITY, **kwargs)),
                lambda h=h: mj.run(h),
                repeat,
            )
            row["mj_evaluations"] = 4 * int(round(DURATION / h))
        rows.append(row)
    return rows


def _integration_times(trajectory) -> tuple[float, float]:
    """(CPU, wall) time [s] of a prediction's integration, from its metadata."""
    return float(trajectory.metadata["cpu_time_s"]), float(trajectory.metadata["wall_time_s"])


def describe(row) -> list[tuple[str, str, str, bool | None]]:
    """(what, measured, goal, met) of one comparison row: the integration, then the whole prediction."""
    what = f"{row['set']}, hand error <= {1e3 * row['target']:g} mm"
    if row["ours"] is None or row["h"] is None:
        return [(what, f"unreached: ours {row['ours']}, MuJoCo steps {row['seen']}", "", False)]
    kwargs, error, evaluations = row["ours"]
    setting = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in kwargs.items())
    t = row["times"]
    measured = (
        f"ours ({setting}: {error:.1e} m, {evaluations} evaluations) {1e3 * t['ours', 'cpu']:.1f} ms / "
        f"MuJoCo ({1e3 * row['h']:.3g} ms: {row['seen'][row['h']]:.1e} m, {row['mj_evaluations']} evaluations) "
        f"{1e3 * t['mujoco', 'cpu']:.1f} ms = {t['ratio', 'cpu']:.2f}"
    )
    wall = f"{1e3 * t['ours', 'wall']:.1f} ms / {1e3 * t['mujoco', 'wall']:.1f} ms = {t['ratio', 'wall']:.2f}"
    whole = f"{1e3 * t['whole', 'cpu']:.1f} ms / {1e3 * t['mujoco', 'cpu']:.1f} ms = {t['ratio_whole', 'cpu']:.2f}"
    return [
        (what + ", integration, CPU time", measured, f"<= {RATIO_GOAL:g}", t["ratio", "cpu"] <= RATIO_GOAL),
        ("  the same, wall time", wall, "", None),
        ("  whole prediction: simulate() (+ observation pass) / the same MuJoCo, CPU time", whole, "", None),
    ]


def rows(table, repeat: int) -> None:
    """Add this comparison's rows to the benchmark's table (run.py section 3c)."""
    arm = hooke_arm()
    load = os.getloadavg()[0]
    for interpolation in ("cubic", "linear"):
        results = compare(arm, interpolation, repeat)
        table.section(
            f"3c. {SMOOTH20.name} read {interpolation}, 1 g, vs MuJoCo RK4 at its cheapest stable step, "
            f"equal hand error (medians of {repeat} alternating runs)"
        )
        for row in results:
            for line in describe(row):
                table.add(*line)
        first = results[0]
        sweep = ", ".join(f"{1e3 * h:.3g} ms {e:.0e}" for h, e in first["seen"].items())
        table.add("  MuJoCo hand error by step (coarsest first, to the first within 0.1 mm)", sweep)
        table.add(
            "  references: ours (tolerance, last change), MuJoCo 25 us vs 50 us",
            f"{first['ref'][0]:g}, {first['ref'][1]:.1e} m; {first['mj_ref_change']:.1e} m",
        )
    table.add("  load average (2 cores, shared) at start, end", f"{load:.2f}, {os.getloadavg()[0]:.2f}")


def main() -> int:
    import logging

    from run import Table

    logging.getLogger("pantomime.simulation").setLevel(logging.ERROR)  # sets start off this arm's equilibrium
    repeat = int(sys.argv[1]) if len(sys.argv) > 1 else 11
    table = Table()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}", flush=True)
    rows(table, repeat)
    table.print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
