"""``pantomime identify plan|lab|fit``: plan lab runs, run them on a synthetic arm, identify the arm.

- ``plan TARGET``: the runs (holds and 1 g excitations, <= 15 min of lab time) that most
  shrink the predicted spread of TARGET's hand (a bundled gesture's set for ``--gravity``);
  writes ``OUT/sets/*.csv`` and ``OUT/runs.toml`` to fill in.
- ``lab MANIFEST``: SYNTHETIC. Drives the manifest on a seeded true arm and records it
  with the camera model (no hardware; a real arm needs real runs).
- ``fit MANIFEST``: the maximum a posteriori fit; writes ``OUT/identify.result.json``
  (for ``calibrate apply``, with the full posterior covariance, and with ``--draws N`` N
  randomize-then-optimize posterior draws), ``OUT/report.json`` and ``OUT/residuals.png``;
  with ``--apply`` it applies the result (backups and record under ``--records``), so
  compare, design --ensemble and contraction-compare draw from the posterior (its draws
  when it has them).
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from ..cli.options import ensemble_size, number, output_dir, seed
from ..cli.outputs import overwrite_option, plan_outputs

COMMANDS = {"identify": "plan lab runs and identify the arm's parameters from what they observe"}
DEFAULT_RECORDS = "calibration/records"


def target_set(arm, gesture_name: str, gravity: float, designed: bool):
    """The set of a bundled gesture for ``gravity`` [m/s^2]: the bundled one, or (``designed``) designed on ``arm``.

    The bundled sets are designed on the bundled arm; on a calibrated arm their first pose
    can rest past a stop, and a plan for them is refused (docs/identify.md).
    """
    from ..instructions import InstructionSet
    from ..sets import set_path

    if not designed:
        return InstructionSet.from_csv(set_path(gesture_name, "_0g" if gravity == 0 else ""))
    from ..design.designer import design
    from ..design.gestures import gesture

    return design(arm, gesture(arm, gesture_name), gravity).instructions


def _run_plan(args) -> int:
    from ..parameters.prior import from_records
    from ..physics.arm import load_arm
    from .plan import Target, plan_runs
    from .plan_files import write_plan

    arm = load_arm(args.urdf, args.muscles)
    target = Target(args.target, target_set(arm, args.target, args.gravity, args.design), args.gravity,
                    target_set(arm, args.target, 9.81, args.design))  # fmt: skip
    others = [n for n in ("wave", "salute", "reach") if n != args.target]
    validation = (others[0], target_set(arm, others[0], 9.81, args.design))
    plan, _ = plan_runs(arm, from_records(arm, args.records), [target], validation=validation,
                        budget=args.budget)  # fmt: skip
    manifest = write_plan(args.out, arm, plan, f"{args.target}, {args.gravity:g} m/s^2", overwrite=args.overwrite)
    holds = sum(c.kind == "hold" for c in plan.chosen)
    print(f"plan: {holds} holds, {len(plan.chosen) - holds} excitation(s), 1 validation run; "
          f"lab time {plan.lab_time / 60:.1f} min")  # fmt: skip
    print(f"planned spread of the target hand (RMS 1 sigma, linearised): {plan.spread_prior * 1e3:.1f} mm -> "
          f"{plan.spread_planned * 1e3:.2f} mm")  # fmt: skip
    print(f"manifest {manifest}")
    return 0


#: [s] a plan's lab time at most (pantomime.identify.plan.BUDGET; not imported: --help stays light)
PLAN_BUDGET_S = 900.0


def _target_gravity(text: str) -> float:
    """--gravity of a plan: the bundled gestures exist for 0 g (the flight) and 1 g (the lab)."""
    try:
        value = float(text)
    except ValueError:
        value = None
    if value not in (0.0, 9.81):
        raise argparse.ArgumentTypeError(f"{text!r}: give 0 (a flight's 0 g) or 9.81 (the lab's 1 g) [m/s^2]")
    return value


def _lab_outputs(args) -> list[Path]:
    """What ``identify lab`` writes beside the manifest (the filled-in manifest gets a fresh name)."""
    folder = Path(args.manifest).parent
    return [folder / "landmarks.csv", folder / "geometry.csv", folder / "observed", folder / "truth.json"]


#: what ``identify fit`` writes in --out: the result (with the posterior), the report, the residual plot
FIT_FILES = ("identify.result.json", "report.json", "residuals.png")


def _run_lab(args) -> int:
    from ..physics.arm import load_arm
    from .camera import Camera
    from .lab import run_lab
    from .truth import true_arm

    arm = load_arm(args.urdf, args.muscles)
    session = run_lab(args.manifest, true_arm(arm, args.seed), Camera(noise=args.noise * 1e-3), seed=args.seed)
    print(f"SYNTHETIC lab (true arm seed {args.seed}): {len(session.observed)} runs recorded")
    if session.unstill:
        print(f"  recorded swinging (no rest pose on the true arm): {', '.join(session.unstill)}")
    print(f"manifest {session.manifest}\ntruth    {session.truth}")
    print(f"geometry {session.geometry} (force sensors: pantomime calibrate geometry, then calibrate apply)")
    return 0


def fit_inputs(args, manifest):
    """(arm, prior, data, start theta or None) of ``identify fit``: the records' prior, or with ``--forces`` the rows.

    With ``--forces CSV`` the sensors' rows are data and the prior leaves their geometry fit's
    records out (:mod:`pantomime.identify.force_prior`); the arm is the one the prior is
    centred on, and the fit starts from the model files' values.
    """
    import dataclasses

    from ..parameters.prior import from_records
    from ..physics.arm import load_arm
    from .force_prior import force_prior
    from .observations import read_lab

    arm = load_arm(args.urdf, args.muscles)
    data = read_lab(manifest, arm)
    if not args.forces:
        return arm, from_records(arm, args.records), data, None
    given = force_prior(arm, args.records, args.forces)
    print(f"force sensors: {given.rows.size} taut rows of {args.forces} fitted as data; {given.line()}")
    for note in given.rows.notes:
        print(f"  {note}")
    return given.arm, given.prior, dataclasses.replace(data, forces=given.rows), given.start


def _run_fit(args) -> int:
    from ..table import write_text_atomic
    from .camera_registration import registration_record
    from .fit import identify
    from .manifest import read_manifest
    from .report import report, residual_plot
    from .result import identification_result, write_result

    out = Path(args.out)
    target = out / FIT_FILES[0]  # refused before any work if it exists, unless --overwrite (cli.outputs)
    manifest = read_manifest(args.manifest)
    arm, prior, data, start = fit_inputs(args, manifest)
    result = identify(arm, prior, data, motion_jacobian=args.motion_jacobian, starts=args.starts, start=start)
    print(f"identified in {result.wall_time:.1f} s ({result.evaluations} evaluations): chi2/dof "
          f"{result.chi2:.0f}/{result.dof:.0f}, Birge {result.birge:.2f}")  # fmt: skip
    if result.start_costs:
        print(f"  holds fitted from {len(result.start_costs)} starts, robust costs "
              f"{', '.join(f'{c:.1f}' for c in result.start_costs)}: kept "
              f"{'the statics' if result.start_kept == 0 else f'prior draw {result.start_kept}'}")  # fmt: skip
    fitted = {m.label for m in result.data.motions}
    gone = {m.label for m in data.of_role("fit").motions} - fitted
    for why in (d for d in result.dropped if any(d.startswith(f"{label} (") for label in gone)):
        logging.getLogger("pantomime").warning(
            "the motion %s is left out of the fit%s: drive an excitation that keeps every cord taut and clear of "
            "the stops on the identified arm (identify plan --design --urdf the identified files), or give the run "
            "role 'validate' in the manifest", why,
            "" if fitted else ", so what only a motion informs (the inertias and damping) keeps its prior")  # fmt: skip
    if not result.converged:
        logging.getLogger("pantomime").warning(
            "the fit has not converged: chi2/dof %.1f (the data scatter %.1f x their noise about it; %d holds "
            "dropped): its posterior is no band to trust; see %s, and plan the holds again on the identified "
            "arm (identify plan --design --urdf the identified files)", result.chi2 / result.dof, result.birge,
            len(data.of_role("fit").holds) - len(result.data.holds), out / FIT_FILES[2])  # fmt: skip
    if args.draws:
        result = _with_draws(arm, result, args.draws, args.seed, args.motion_jacobian)
    summary = report(arm, result, data)
    summary["registration"] = registration_record(result, data)  # the camera, for correct --registration
    files = [str(e.observed) for e in manifest.runs if e.observed]
    # the plot and the report first, the result (what calibrate apply takes) last: a failure leaves no result
    residual_plot(out / FIT_FILES[2], result, data)
    write_text_atomic(out / FIT_FILES[1], json.dumps(summary, indent=1) + "\n")
    write_result(target, identification_result(result, arm, files, summary))
    print(f"  data-determined directions: {sum(d['determined'] for d in summary['directions'])} of "
          f"{len(summary['directions'])}; parameters determined: {len(summary['determined'])}")  # fmt: skip
    for row in summary["held_out"]:
        print(f"  held-out {row['run']}: hand RMS {row['prior_rms_m'] * 1e3:.1f} mm (prior) -> "
              f"{row['posterior_rms_m'] * 1e3:.1f} mm (identified)")  # fmt: skip
    print(f"result {target}")
    if args.apply:
        from ..calibrate.apply import apply_results

        applied = apply_results([target], urdf=args.urdf, muscles=args.muscles, records_dir=args.records)
        print(f"record {applied.record}")
    return 0


#: posterior draws at most (each a short fit)
MAX_DRAWS = 200
MAX_STARTS = 32  # fits of the holds at most (each as long as the statics' own)
FIT_STARTS = 4  # fit.STARTS, stated without importing it (--help stays light)


def _with_draws(arm, result, members: int, seed: int, motion_jacobian: str):
    """``result`` with ``members`` posterior draws, their progress shown and their count printed."""
    import time

    from ..cli.progress import Progress
    from .posterior_draws import with_posterior_draws

    started = time.perf_counter()
    shown = Progress("identify fit", "{done:.0f} / {total:.0f} posterior draws")
    result, failed = with_posterior_draws(arm, result, members, seed, progress=shown, motion_jacobian=motion_jacobian)
    shown.done()
    left_out = f" ({failed} left out: a hold the model could not predict at their optimum)" if failed else ""
    wall = time.perf_counter() - started
    print(f"posterior draws: {result.posterior.sample_count} of {members} in {wall:.0f} s{left_out}")
    return result


def _model_options(p) -> None:
    p.add_argument("--urdf", help="URDF (default: the bundled arm)")
    p.add_argument("--muscles", help="muscle file (default: muscles.toml beside the URDF)")


def add_parser(subparsers) -> None:
    """Register ``identify`` and its subcommands."""
    parser = subparsers.add_parser("identify", help=COMMANDS["identify"], description=__doc__,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = parser.add_subparsers(dest="identify_command", metavar="STEP", required=True)
    raw = argparse.RawDescriptionHelpFormatter
    p = sub.add_parser(
        "plan", help="propose lab runs that shrink the target's predicted spread", formatter_class=raw,
        description="Propose static holds and 1 g excitations (inside the servo limits, clear of the stops, "
        "<= 15 min of lab time) that most shrink the predicted spread of the target's hand; write the sets "
        "and a manifest to fill in (docs/identify.md).",
        epilog="example:\n  pantomime identify plan reach --gravity 0 --out lab/plan",
    )  # fmt: skip
    p.add_argument("target", choices=("reach", "wave", "salute"), help="bundled gesture the plan is for")
    p.add_argument(
        "--gravity",
        type=_target_gravity,
        default=0.0,
        help="[m/s^2] the target's gravity: 0 (the flight's 0 g, the default) or 9.81 (the lab's 1 g)",
    )
    p.add_argument(
        "--budget",
        type=number(0.0, PLAN_BUDGET_S, "s"),
        default=PLAN_BUDGET_S,
        help="[s] lab time, in (0, 900] (default %(default)g: 15 min)",
    )
    p.add_argument(
        "--design",
        action="store_true",
        help="design the target (and the validation gesture) on --urdf/--muscles first, instead of the bundled "
        "sets (designed on the bundled arm): for a calibrated arm, whose rest may lie past a stop in those",
    )
    p.add_argument("--records", default=DEFAULT_RECORDS, help="calibration records: the prior (default %(default)s)")
    output_dir(
        p,
        "--out",
        required=True,
        help="directory for the sets and runs.toml (an existing plan is refused unless --overwrite)",
    )
    plan_outputs(p, lambda args: [Path(args.out) / "runs.toml", Path(args.out) / "sets"])
    _model_options(p)
    p.set_defaults(func=_run_plan)
    lab = sub.add_parser(
        "lab", help="SYNTHETIC: drive a manifest on a seeded true arm, record with a camera model", formatter_class=raw,
        description="SYNTHETIC: drive every run of a manifest on a true arm drawn from the documented "
        "uncertainties (seeded) and record it with the camera model (noise, rate, registration, dropouts); "
        "also writes geometry.csv, the true arm's force-sensor data for calibrate geometry (0.3 N, 40 poses). "
        "For tests and the demo: a real arm needs real runs.",
        epilog="example:\n  pantomime identify lab lab/plan/runs.toml --seed 3",
    )  # fmt: skip
    lab.add_argument("manifest", help="runs.toml from identify plan")
    lab.add_argument("--seed", type=seed, default=0, help="true arm and camera seed, >= 0 (default %(default)s)")
    lab.add_argument(
        "--noise",
        type=number(0.0, 100.0, "mm"),
        default=1.0,
        help="[mm] camera noise per axis per frame, in (0, 100] (default %(default)g)",
    )
    overwrite_option(lab)
    plan_outputs(lab, _lab_outputs)
    _model_options(lab)
    lab.set_defaults(func=_run_lab)
    _fit_parser(sub)


def _fit_parser(sub) -> None:
    """``identify fit``'s options."""
    f = sub.add_parser(
        "fit", help="identify the arm from a filled-in manifest", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Maximum a posteriori fit of the arm's parameters to the manifest's runs (holds and "
        "motions over their noise, plus the prior of the calibration records); writes the result with the "
        "full posterior covariance, the identifiability report and the residual plot.",
        epilog="example:\n  pantomime identify fit lab/plan/runs.observed.toml --out lab/fit "
        "--urdf my-arm/pantomime_arm.urdf --apply",
    )  # fmt: skip
    f.add_argument("manifest", help="runs.toml with observed files and syncs filled in")
    f.add_argument("--records", default=DEFAULT_RECORDS, help="calibration records: the prior (default %(default)s)")
    f.add_argument("--apply", action="store_true", help="write the result into --urdf/--muscles (calibrate apply)")
    f.add_argument(
        "--forces",
        metavar="CSV",
        help="the force sensors' geometry CSV (calibrate geometry's input): its taut rows [N] are fitted as data, "
        "and its geometry fit's record is left out of the prior, which is centred on the muscle file before that "
        "fit (the apply's backup); the fit starts from the files' values. Narrows the band where the record's "
        "Gaussian misses the rows' curved valley (docs/identify.md, The geometry record's tangent)",
    )
    f.add_argument(
        "--draws",
        type=ensemble_size(MAX_DRAWS),
        default=0,
        help=f"posterior draws by randomize-then-optimize, 0 or 2 to {MAX_DRAWS}, stored with the posterior: the "
        "band of compare and design --ensemble then follows the data's curved valley, not the Laplace Gaussian "
        "(wider by 2-70x on the full problem; docs/identify.md, Coverage). Each draw is a short fit: 3-22 s on "
        "planned holds, far more with motions (default %(default)s: the Gaussian)",
    )
    f.add_argument("--seed", type=seed, default=0, help="seed of the posterior draws, >= 0 (default %(default)s)")
    f.add_argument(
        "--starts",
        type=number(0, MAX_STARTS, integer=True),
        default=FIT_STARTS,
        help=f"fits of the holds, 1 to {MAX_STARTS}: the statics' own and the rest from seeded prior draws, a "
        "draw's kept when its robust cost is lower by more than 2 (a local fit does not leave the basin it starts "
        "in; docs/identify.md, After the search). 1: the statics' only (default %(default)s)",
    )
    f.add_argument(
        "--motion-jacobian",
        choices=("analytic", "finite-differences"),
        default="analytic",
        help="the motions' Jacobian: their variational equations (default), or finite differences of whole "
        "predictions (slower; docs/identify.md, Speed)",
    )
    output_dir(f, "--out", required=True, help="directory for the result, report and residual plot")
    plan_outputs(f, lambda args: [Path(args.out) / name for name in FIT_FILES])
    _model_options(f)
    f.set_defaults(func=_run_fit)
