"""The lean synthetic lab of the motion tests: test_loop's cords and curves, 8 holds and one 1 g motion.

Seeded true arm 3 (its cords and tubing curves redrawn, 27 parameters: where the holds'
optimum is a point, not the path points' slide), 8 planned holds and one motion driven in
1 g, seen by the camera model. Shared by tests/identify/test_tangent.py and test_slack_motion.py.
"""

from __future__ import annotations

import numpy as np

from pantomime import InstructionSet, load_arm
from pantomime.identify.candidates import candidate_holds
from pantomime.identify.lab import run_lab
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Candidate, Plan, hold_candidates
from pantomime.identify.plan_files import write_plan
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, default_prior
from pantomime.sets import set_path

KINDS = ("cord", "curve")
HOLDS = 8
SEED = 3


def reach_start(arm, duration: float) -> InstructionSet:
    """The first ``duration`` [s] of the bundled reach, in ``arm``'s muscle order."""
    reach = InstructionSet.from_csv(set_path("reach", "")).reorder(arm.muscle_names)
    keep = reach.t <= reach.t[0] + duration
    return InstructionSet(reach.t[keep], reach.names, reach.values[keep], reach.interpolation)


def lean_lab(out, label: str, name: str, instructions: InstructionSet, lab_time: float):
    """(arm, prior, data): the lab above, written in ``out``, with motion ``label`` (set ``name``, ``lab_time`` [s])."""
    arm = load_arm()
    prior = default_prior(arm, ParameterSpace.of(arm, KINDS))
    holds = hold_candidates(arm, prior, candidate_holds(arm, poses=HOLDS // 2 + 4)[:HOLDS])
    motion = Candidate("motion", label, lab_time, np.zeros((0, prior.factor().shape[1])), (name, instructions, 9.81))
    plan = Plan((*holds, motion), None, 0.0, 0.0, (), 0.0)
    session = run_lab(write_plan(out, arm, plan, "test"), true_arm(arm, SEED, KINDS), seed=SEED)
    data = read_lab(read_manifest(session.manifest), arm)
    assert [m.label for m in data.of_role("fit").motions] == [label]
    return arm, prior, data
