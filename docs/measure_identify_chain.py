"""Measure the synthetic lab's whole chain on a seeded true arm (docs/identify.md, "Measured").

SYNTHETIC. The lab's order: the force-sensor geometry fit of the true arm (points, cords
and each colour's curve), applied to copies of the model files; the prior from its record
(``from_records``); holds planned on that arm, driven on the true arm and seen by the
camera model (1 mm, 100 Hz); the identification (cords, points, curves); then the bundled
reach designed on the identified arm for 1 g and 0 g and driven on the true arm from its
rest. Prints the hand's RMS (max) error against the designed target [mm], for the arm of
each step (nominal files, geometry fit, identified).

    python docs/measure_identify_chain.py --seed 3 --poses 12
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from pantomime import load_arm
from pantomime.design.designer import design
from pantomime.design.gestures import gesture
from pantomime.errors import PantomimeError
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import identify
from pantomime.identify.lab import reach_tracking, run_lab
from pantomime.identify.lab_geometry import calibrate_geometry
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, from_records

KINDS = ("cord", "point", "curve")  # what statics determine (holds carry nothing of inertias or damping)


def row(label: str, arm, truth) -> str:
    """One line: the reach designed on ``arm`` and driven on the truth, RMS (max) [mm] in 1 g and 0 g."""
    out = []
    for gravity in (9.81, 0.0):
        try:
            e = reach_tracking(arm, truth, gravity)
            out.append(f"{gravity / 9.81:g} g: {1e3 * float(np.sqrt(np.mean(e**2))):.1f} ({1e3 * e.max():.1f}) mm")
        except PantomimeError as error:  # the set's start has no rest pose on the true arm
            out.append(f"{gravity / 9.81:g} g: no start ({error})")
    return f"{label}: " + ", ".join(out)


def z_scores(belief, truth) -> np.ndarray:
    """(mean - truth) / sigma of each of ``belief``'s parameters."""
    true = truth.theta_of(belief.space.names)
    return (belief.mean - true) / belief.sigma


def planned(arm, prior):
    """What ``identify plan`` chooses on ``arm`` for the reach in 0 g designed on it (holds, the 1 g excitation)."""
    from pantomime.identify.plan import Target, plan_runs
    from pantomime.instructions import InstructionSet
    from pantomime.sets import set_path

    # the reach designed on this arm: the bundled sets (designed on the nominal arm) may start it past a stop
    flight, lab = (design(arm, gesture(arm, "reach"), g).instructions for g in (0.0, 9.81))
    target = Target("reach", flight, 0.0, lab)
    t = time.perf_counter()
    plan, _ = plan_runs(arm, prior, [target], validation=("wave", InstructionSet.from_csv(set_path("wave", ""))))
    holds = sum(c.kind == "hold" for c in plan.chosen)
    print(f"  plan: {holds} holds, {len(plan.chosen) - holds} excitation(s), {plan.lab_time / 60:.1f} min, "
          f"{time.perf_counter() - t:.0f} s")  # fmt: skip
    return plan


def main() -> None:
    """Run the chain on the seed given and print what each step's arm tracks."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--poses", type=int, default=12, help="seeded poses of the holds (two pretensions each)")
    p.add_argument("--skip-nominal", action="store_true", help="leave out the nominal arm's design")
    p.add_argument(
        "--plan",
        action="store_true",
        help="the holds identify plan chooses for the 0 g reach (15 min; its 1 g excitation left out)",
    )
    args = p.parse_args()
    nominal = load_arm()
    truth = true_arm(nominal, args.seed)
    folder = Path(tempfile.mkdtemp(prefix=f"chain{args.seed}-"))
    t = time.perf_counter()
    step = calibrate_geometry(truth, folder, seed=args.seed)
    g = step.result.residuals
    print(f"seed {args.seed} ({folder}): geometry fit {time.perf_counter() - t:.1f} s, "
          f"normalized RMS {g['rms_normalized']:.2f}, max {g['max_abs_normalized']:.1f}")  # fmt: skip
    arm = step.arm
    prior = from_records(arm, step.records, ParameterSpace.of(arm, KINDS))
    z = z_scores(prior, truth)
    print(f"  prior from the record: {np.mean(np.abs(z) < 3):.0%} within 3 sigma, worst {np.abs(z).max():.1f}")
    if not args.skip_nominal:
        print("  " + row("nominal arm's design", nominal, truth))
    print("  " + row("geometry-fit arm's design", arm, truth))
    if args.plan:
        plan = planned(arm, prior)
    else:
        plan = Plan(tuple(hold_candidates(arm, prior, candidate_holds(arm, poses=args.poses))), None, 0.0, 0.0, (),
                    0.0)  # fmt: skip
    manifest = write_plan(folder / "lab", arm, plan, "chain")
    data = read_lab(read_manifest(run_lab(manifest, truth, seed=args.seed).manifest), arm)
    data = dataclasses.replace(data, motions=())  # holds only: a motion costs a Batch of predictions per evaluation
    t = time.perf_counter()
    result = identify(arm, prior, data, workers=1)
    z = z_scores(result.posterior, truth)
    print(f"  identified from {len(data.holds)} holds ({len(result.dropped)} dropped) in "
          f"{time.perf_counter() - t:.0f} s: chi2/dof {result.chi2:.0f}/{result.dof:.0f}, "
          f"{np.mean(np.abs(z) < 3):.0%} within 3 sigma, worst {np.abs(z).max():.1f}")  # fmt: skip
    print("  " + row("identified arm's design", prior.space.apply(arm, result.posterior.mean), truth))


if __name__ == "__main__":
    main()
