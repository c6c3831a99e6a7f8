"""Measure the posterior band's coverage on the full 3 mm chain (docs/identify.md, "Coverage").

SYNTHETIC. For each seeded true arm (every default uncertainty, path points 3 mm): the
force-sensor geometry fit and its record as the prior (all 129 parameters); the 0 g reach
designed on that arm; ``identify plan`` for it (its 1 g version the excitation candidate);
the planned runs driven on the true arm and seen by the camera model (1 mm, 100 Hz); the
holds identified; MEMBERS arms drawn from the posterior predicting the 0 g set. Prints per
arm: holds seen and dropped, chi^2/dof, the identified arm's 0 g prediction against the
true arm's (RMS [mm]; and with the inertias and damping, which the holds do not inform, set
to the truth's: what the identification itself left), the band's mean sd [mm] and the
share of samples and axes it covers (identified prediction +/- 2 sd), the members' RMS
deviations from the identified prediction [mm], and the times [s]. ``--rml``: also the band of as many draws by
randomize-then-optimize (:mod:`pantomime.identify.posterior_draws`). Every kind is
fitted, as ``identify fit`` does: the holds inform the cords, points and curves; the
inertias and damping keep their prior, and the draws carry it. ``--excitation``: the
plan's 1 g excitation is fitted too (every run ``identify plan`` proposed; it informs the
inertias and damping). Also printed: the share of the parameters the report calls
determined (:func:`pantomime.identify.report.determined`) within 3 posterior sigma of the
truth, and the bundled reach designed on the identified arm and driven on the true arm
from its rest, hand against the designed target, RMS (max) [mm] in 1 g and 0 g.
``--forces``: the force sensors' rows are fitted as data (:mod:`pantomime.identify.force_rows`)
as ``identify fit --forces`` fits them (:mod:`pantomime.identify.force_prior`): the geometry
record left out of the prior, which is then the documented defaults on the bundled files,
and the fit started from the geometry fit's values (the plan and the designed sets are the
same: made before the identification, on the geometry-fit arm).

    python docs/measure_identify_coverage.py 0 1 2 3 4 5 6 7 8 9 --rml [--excitation] [--forces]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
from measure_identify_chain import row  # beside this script: the reach designed on an arm, driven on the truth

from pantomime import load_arm, simulate
from pantomime.design.designer import design
from pantomime.design.gestures import gesture
from pantomime.errors import PantomimeError
from pantomime.identify.fit import identify
from pantomime.identify.force_prior import force_prior
from pantomime.identify.lab import run_lab
from pantomime.identify.lab_geometry import calibrate_geometry
from pantomime.identify.manifest import read_manifest
from pantomime.identify.observations import read_lab
from pantomime.identify.plan import Target, plan_runs
from pantomime.identify.plan_files import write_plan
from pantomime.identify.report import determined
from pantomime.identify.truth import true_arm
from pantomime.parameters import ParameterSpace, from_records
from pantomime.parameters.ensemble import BAND_SIGMAS, run_ensemble

KINDS = (
    "cord",
    "point",
    "curve",
    "inertia",
    "damping",
)  # every kind, as identify fit takes them: the holds inform the first three
MEMBERS = 16  # posterior draws per arm


@dataclasses.dataclass(frozen=True)
class Fitting:
    """What the identification of one arm starts from: its base arm, prior and data, and its start theta."""

    arm: object
    prior: object
    data: object
    start: np.ndarray | None = None


def lab_chain(seed: int, excitation: bool):
    """(true arm, geometry-fit arm, its prior, the 0 g reach designed on it, the lab's data, folder) of one seed.

    The geometry fit, the plan for the 0 g reach, its runs on the true arm seen by the
    camera model (module docstring); without ``excitation`` only the holds are kept.
    ``folder`` holds the geometry fit's files (its force-sensor ``geometry.csv``).
    """
    truth = true_arm(load_arm(), seed)
    folder = Path(tempfile.mkdtemp(prefix=f"coverage{seed}-"))
    step = calibrate_geometry(truth, folder, seed=seed)
    arm = step.arm
    prior = from_records(arm, step.records, ParameterSpace.of(arm, KINDS))
    flight, lab = (design(arm, gesture(arm, "reach"), g).instructions for g in (0.0, 9.81))
    plan, _ = plan_runs(arm, prior, [Target("reach", flight, 0.0, lab)])
    manifest = write_plan(folder / "lab", arm, plan, "coverage")
    data = read_lab(read_manifest(run_lab(manifest, truth, seed=seed).manifest), arm)
    if not excitation:
        data = dataclasses.replace(data, motions=())  # holds only
    return truth, arm, prior, flight, data, folder


def fitting(seed: int, excitation: bool, forces: bool):
    """(true arm, the 0 g reach, :class:`Fitting`) of one seed: the record as the prior, or the sensors as data."""
    truth, arm, prior, flight, data, folder = lab_chain(seed, excitation)
    if not forces:
        return truth, flight, Fitting(arm, prior, data)
    csv = folder / "geometry.csv"  # as identify fit --forces takes it: the record left out, the backup the centre
    given = force_prior(arm, folder / "records", csv, ParameterSpace.of(arm, KINDS))
    return truth, flight, Fitting(given.arm, given.prior, dataclasses.replace(data, forces=given.rows), given.start)


def one_arm(seed: int, members: int, rml_draws: bool, excitation: bool, forces: bool = False) -> str:
    """The line of one seeded true arm (module docstring)."""
    times = {}
    started = time.perf_counter()
    truth, flight, given = fitting(seed, excitation, forces)
    arm, data = given.arm, given.data
    times["chain"] = time.perf_counter() - started
    started = time.perf_counter()
    result = identify(arm, given.prior, data, workers=1, start=given.start)
    times["fit"] = time.perf_counter() - started
    post = result.posterior
    centre = simulate(post.space.apply(arm, post.mean), flight, 0.0, check_start=False).hand
    true = simulate(truth.arm, flight, 0.0, check_start=False).hand
    ensemble = run_ensemble(arm, flight, 0.0, post, members, seed, workers=2)
    n, sd, covered = _band(ensemble, centre, true)
    error = 1e3 * np.sqrt(np.mean(np.sum((true[:n] - centre[:n]) ** 2, axis=1)))
    spread = 1e3 * np.sqrt(np.mean(np.sum((ensemble.hand[:, :n] - centre[None, :n]) ** 2, axis=2), axis=1))
    rml = _rml_line(arm, result, flight, members, seed, centre, true) if rml_draws else ""
    prior_only = _prior_only_error(arm, post, truth, flight, true)
    identified = post.space.apply(arm, post.mean)
    checks = f"\n  {_determined_line(result, truth)}; {row('tracking on the true arm', identified, truth)}"
    return (f"seed {seed}: {len(data.holds)} holds seen ({len(data.holds) - len(result.data.holds)} dropped), "
            f"{len(data.motions)} motion(s) ({len(data.motions) - len(result.data.motions)} dropped), chi2/dof "
            f"{result.chi2 / result.dof:.2f}; 0 g: identified vs true {error:.2f} mm RMS ({prior_only}), band sd "
            f"{1e3 * sd.mean():.2f} mm, covers {covered.mean():.1%} ({len(ensemble.failed)} draws failed); "
            f"members' RMS from the identified prediction {np.round(np.sort(spread), 1).tolist()} mm; "
            f"chain {times['chain']:.0f} s, fit {times['fit']:.0f} s" + checks + rml)  # fmt: skip


def _determined_line(result, truth) -> str:
    """How many of the parameters the report calls determined lie within 3 posterior sigma of the truth."""
    post = result.posterior
    true = truth.theta_of(post.space.names)
    z = np.abs(post.mean - true) / post.sigma
    det = determined(result)
    worst = f", worst {z[det].max():.1f}" if det.any() else ""
    return f"determined: {int(np.sum(z[det] < 3))} of {int(det.sum())} within 3 sigma{worst}"


def _prior_only_error(arm, post, truth, flight, true: np.ndarray) -> str:
    """The 0 g error left with the inertias and damping (which the holds do not inform) set to the truth's."""
    theta = post.mean.copy()
    known = np.isin(post.space.kinds, ("inertia", "damping"))
    theta[known] = truth.theta_of(np.asarray(post.space.names)[known])
    hand = simulate(post.space.apply(arm, theta), flight, 0.0, check_start=False).hand
    n = min(hand.shape[0], true.shape[0])
    rms = 1e3 * np.sqrt(np.mean(np.sum((true[:n] - hand[:n]) ** 2, axis=1)))
    return f"{rms:.2f} mm with the inertias and damping true"


def _band(ensemble, centre: np.ndarray, true: np.ndarray):
    """(samples compared, the members' sd [m] (n, 3), whether the truth is within centre +/- BAND_SIGMAS sd)."""
    n = min(centre.shape[0], true.shape[0], ensemble.hand.shape[1])
    sd = ensemble.hand_sigma()[:n]
    return n, sd, np.abs(true[:n] - centre[:n]) <= BAND_SIGMAS * sd


def _rml_line(arm, result, flight, members: int, seed: int, centre: np.ndarray, true: np.ndarray) -> str:
    """The band of randomize-then-optimize draws of the same fit, as ``identify fit --draws`` gives the ensembles."""
    from pantomime.identify.posterior_draws import with_posterior_draws

    started = time.perf_counter()
    sampled, failed = with_posterior_draws(arm, result, members, seed, workers=1)
    took = time.perf_counter() - started
    kept = sampled.posterior.sample_count
    ensemble = run_ensemble(arm, flight, 0.0, sampled.posterior, kept, seed, workers=2)
    _, sd, covered = _band(ensemble, centre, true)
    return (
        f"\n  RML: {kept} draws ({failed} failed) in {took:.0f} s: band sd "
        f"{1e3 * sd.mean():.2f} mm, covers {covered.mean():.1%}"
    )


def main() -> None:
    """Print the line of each seed given."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("seeds", type=int, nargs="+")
    p.add_argument("--members", type=int, default=MEMBERS)
    p.add_argument("--rml", action="store_true", help="also the band of randomize-then-optimize draws")
    p.add_argument("--excitation", action="store_true", help="fit the plan's 1 g excitation too (every planned run)")
    p.add_argument("--forces", action="store_true", help="the force sensors' rows as data, not the geometry record")
    args = p.parse_args()
    for seed in args.seeds:
        try:
            print(one_arm(seed, args.members, args.rml, args.excitation, args.forces), flush=True)
        except PantomimeError as error:
            print(f"seed {seed}: {error}", flush=True)


if __name__ == "__main__":
    main()
