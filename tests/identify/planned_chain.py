"""The lab's chain up to the observations, shared by the tests that fit what ``identify plan`` proposes.

A seeded true arm drawn from the default uncertainties (path points 3 mm per coordinate); the
force-sensor geometry fit of it, applied; the prior from its record over every kind ``identify
fit`` takes; the reach designed on that arm for 0 g (the flight) and its 1 g version; ``identify
plan`` for the flight; every planned run driven on the true arm and seen by the camera model (1 mm
per axis, 100 Hz). Used by tests/identify/test_planned_lab.py, test_starts.py and
test_force_rows_lab.py, with :func:`determined_z` for their check of the posterior against the truth
and :func:`basin_costs` for their check that the fit ended in the truth's basin.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pantomime import load_arm
from pantomime.design.designer import design
from pantomime.design.gestures import gesture
from pantomime.identify.lab import run_lab
from pantomime.identify.lab_geometry import calibrate_geometry
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Target, plan_runs
from pantomime.identify.plan_files import write_plan
from pantomime.identify.report import determined
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, from_records

KINDS = ("cord", "point", "curve", "inertia", "damping")  # every kind, as identify fit takes them


def planned_chain(seed: int, tmp_path_factory):
    """(true arm, geometry-fit arm, its prior, the plan, the lab's data) of seeded true arm ``seed``."""
    truth = true_arm(load_arm(), seed)
    step = calibrate_geometry(truth, tmp_path_factory.mktemp("geometry"), seed=seed)
    arm = step.arm
    prior = from_records(arm, step.records, ParameterSpace.of(arm, KINDS))
    flight, lab = (design(arm, gesture(arm, "reach"), g).instructions for g in (0.0, 9.81))
    plan, _ = plan_runs(arm, prior, [Target("reach", flight, 0.0, lab)])
    manifest = write_plan(tmp_path_factory.mktemp("lab"), arm, plan, "test")
    data = read_lab(read_manifest(run_lab(manifest, truth, seed=seed).manifest), arm)
    return truth, arm, prior, plan, data


def determined_z(result, truth):
    """(|posterior mean - truth| / posterior sigma of each parameter, those the report calls determined)."""
    post = result.posterior
    return np.abs(post.mean - truth.theta_of(post.space.names)) / post.sigma, determined(result)


def basin_costs(result, arm, truth) -> tuple[float, float]:
    """The holds' robust cost refitted from ``result``'s optimum and from the truth, on the same data.

    Both fits are the search's own (:func:`pantomime.identify.fit._start_fit`: least squares, then
    the robust loss) on the holds (and force rows) ``result`` kept, from its nuisances; ``arm``: the
    one ``identify`` was given. A fit that ended in a shallower basin than the truth's is left
    there by the first and not by the second (seeded arm 1 on one machine: 98.6 apart).
    """
    from pantomime.identify.fit import _start_fit

    prior, r = result.prior, result.r
    at_truth = result.x.copy()
    at_truth[:r] = np.linalg.lstsq(prior.factor(), truth.theta_of(prior.space.names) - prior.mean, rcond=None)[0]
    statics = dataclasses.replace(result.data, motions=())
    own, true = (float(_start_fit(arm, (prior, statics), (x, None)).cost) for x in (result.x, at_truth))
    return own, true
