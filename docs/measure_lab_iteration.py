"""Measure the lab iteration after identification on seeded true arms (docs/design.md, "the rule").

SYNTHETIC. For each seed, the chain tests/identify/test_tracking.py runs on seed 3: the
force-sensor geometry fit of a true arm drawn from the default uncertainties (3 mm path
points), the prior from its record (cords, points, curves), the holds of 12 seeded poses
seen by the camera model with that seed, the identification; then the 1 g reach designed on
the identified arm, driven on the true arm and corrected from the camera's view over three
trials (``iterate_in_lab``, the registration as the identification fitted it). Prints the
true tracking on the true arm [mm RMS] before the first trial and after each.

    python docs/measure_lab_iteration.py 3 5 7 11
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from pantomime import load_arm
from pantomime.design.designer import design
from pantomime.design.gestures import gesture
from pantomime.identify.camera_registration import identified_camera
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.fit import identify
from pantomime.identify.lab import run_lab
from pantomime.identify.lab_geometry import calibrate_geometry
from pantomime.identify.lab_iteration import iterate_in_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, from_records

KINDS = ("cord", "point", "curve")  # what the holds determine, as test_tracking
POSES, TRIALS = 12, 3


def one_seed(seed: int) -> str:
    """The line of one seeded true arm (module docstring)."""
    started = time.perf_counter()
    folder = Path(tempfile.mkdtemp(prefix=f"iteration{seed}-"))
    truth = true_arm(load_arm(), seed)
    step = calibrate_geometry(truth, folder / "geometry", seed=seed)
    arm = step.arm
    prior = from_records(arm, step.records, ParameterSpace.of(arm, KINDS))
    plan = Plan(tuple(hold_candidates(arm, prior, candidate_holds(arm, poses=POSES))), None, 0.0, 0.0, (), 0.0)
    manifest = write_plan(folder / "lab", arm, plan, "iteration")
    data = read_lab(read_manifest(run_lab(manifest, truth, seed=seed).manifest), arm)
    result = identify(arm, prior, data, workers=1)
    model = prior.space.apply(arm, result.posterior.mean)
    reach = design(model, gesture(model, "reach"), 9.81)
    camera = identified_camera(result, data)
    trials = iterate_in_lab(model, truth, reach.instructions, 9.81, reach.t, reach.target_hand, TRIALS,
                            folder / "trials", camera_seed=seed, registration=camera)  # fmt: skip
    rms = np.round(1e3 * np.array([trial.true_rms for trial in trials]), 2)
    took = time.perf_counter() - started
    return (f"seed {seed}: chi2/dof {result.chi2 / result.dof:.2f}, {len(result.dropped)} holds dropped; true "
            f"tracking [mm RMS] before the trials and after each {rms.tolist()}; {took:.0f} s")  # fmt: skip


def main() -> None:
    """Print the line of each seed given."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("seeds", type=int, nargs="+")
    for seed in p.parse_args().seeds:
        print(one_seed(seed), flush=True)


if __name__ == "__main__":
    main()
