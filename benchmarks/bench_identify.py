"""Identification (issue 24): ``python benchmarks/bench_identify.py [--seed N] [--excitation] [--forces] [--reduced]``.

- **identification time for the planned runs** (the issue's goal: <= 60 s on 2 cores), in
  the lab's order on seeded true arm ``--seed`` (default 3; SYNTHETIC, docs/identify.md):
  the force-sensor geometry fit of the true arm, its record as the prior (cords, path
  points, curves: 111 parameters); ``identify plan`` for the bundled reach in 0 g designed
  on that arm (its 1 g version the excitation candidate, the wave the validation run);
  the planned runs driven on the true arm and recorded by the camera model (1 mm, 100 Hz);
  then the fit. Printed: the plan's time and runs, the fit's wall time and evaluations,
  the data RMS, the share of parameters within 3 posterior sigma of the truth. The fit is
  of the planned holds, first from the statics alone (``starts=1``, the baseline in this
  process) and then with the search over ``fit.STARTS`` starts, their ratio printed;
  ``--excitation`` fits the planned 1 g excitation too and prints
  that time with its finite-difference Jacobians of the motion (each a Batch of a
  prediction along every direction: one a stage, on the motion's tangent,
  ``pantomime.identify.tangent``) and the tangent's misfit at the optimum.
  ``--exact-jacobian`` (with ``--excitation``; minutes) fits it again with a Jacobian at
  every iteration, as before the tangent, and prints how the two agree: the exact cost
  at each optimum, max |difference of the means| / sigma, the ratio of the sigmas.
  ``--forces``: the same runs fitted again with the force sensors' rows as data
  (``identify fit --forces``: the geometry record left out of the prior), its time
  against the fit with the record in this process.
  ``--reduced``: the cords and curves of ``tests/identify/test_loop.py`` (27 parameters,
  16 holds, the nominal arm's prior) instead.
- **rest poses**: the candidate holds' on the true arm, all at once (``sensitivity.holds.equilibria``,
  what a fit's evaluation takes) against one at a time, in this process.
- **Jacobian**: the 6 s 1 g reach's hand and elbow (100 Hz) along every whitened direction
  of the default prior, by finite differences in a :class:`~pantomime.batch.Batch` (one
  prediction per column) and analytically (its variational equations beside one
  prediction, :mod:`pantomime.sensitivity.analytic`, what the fit uses);
  ``bench_sensitivity.py`` compares the two in detail. The holds' Jacobian needs no
  integration: the implicit function theorem on the compiled restoring force
  (``sensitivity.holds``).

The machine is shared: ``os.getloadavg`` is printed with every figure.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from pantomime import InstructionSet, load_arm  # noqa: E402
from pantomime.identify.truth import true_arm  # noqa: E402
from pantomime.parameters import ParameterSpace, default_prior  # noqa: E402

IDENTIFY_GOAL_S = 60.0  # [s] the goal for the planned runs on 2 cores


def load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def reduced_identification(workers: int) -> None:
    """test_loop's set-up on true arm 3 (cords and curves, 16 holds, the nominal prior): wall [s], evaluations."""
    from pantomime.identify.candidates import candidate_holds
    from pantomime.identify.plan import Plan, hold_candidates

    arm = load_arm()
    kinds = ("cord", "curve")
    prior = default_prior(arm, ParameterSpace.of(arm, kinds))
    plan = Plan(tuple(hold_candidates(arm, prior, candidate_holds(arm, poses=12)[:16])), None, 0.0, 0.0, (), 0.0)
    fit(arm, prior, plan, true_arm(arm, 3, kinds), 3, workers, excitation=False, label="reduced")


def chain_identification(seed: int, workers: int, excitation: bool, exact: bool = False, forces: bool = False) -> None:
    """The lab's order on true arm ``seed`` (module docstring): plan and fit times."""
    from pantomime.identify.cli import target_set
    from pantomime.identify.lab_geometry import calibrate_geometry
    from pantomime.identify.plan import Target, plan_runs
    from pantomime.parameters import from_records

    truth = true_arm(load_arm(), seed)
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        step = calibrate_geometry(truth, Path(folder), seed=seed)
        arm = step.arm
        prior = from_records(arm, step.records, ParameterSpace.of(arm, ("cord", "point", "curve")))
        geometry = time.perf_counter() - started
        started = time.perf_counter()
        target = Target("reach", target_set(arm, "reach", 0.0, True), 0.0, target_set(arm, "reach", 9.81, True))
        plan, _ = plan_runs(arm, prior, [target], validation=("wave", target_set(arm, "wave", 9.81, True)),
                            workers=workers)  # fmt: skip
        holds = sum(c.kind == "hold" for c in plan.chosen)
        print(f"seed {seed}: geometry fit {geometry:.1f} s; plan {time.perf_counter() - started:.1f} s "
              f"(targets designed on the calibrated arm): {holds} holds, {len(plan.chosen) - holds} excitation(s), "
              f"{plan.lab_time / 60:.1f} min of lab time; {load()}")  # fmt: skip
        one = fit(arm, prior, plan, truth, seed, workers, excitation=False, label="planned holds, 1 start", starts=1)
        searched = fit(arm, prior, plan, truth, seed, workers, excitation=False, label="planned holds")
        print(f"  the search over {len(searched.start_costs)} starts: {searched.wall_time / one.wall_time:.2f} x the "
              f"fit from the statics alone; robust costs {np.round(searched.start_costs, 2).tolist()}, kept start "
              f"{searched.start_kept}")  # fmt: skip
        if excitation:
            tangent = fit(arm, prior, plan, truth, seed, workers, excitation=True, label="planned holds + excitation")
        if forces:
            forces_fit(step, plan, truth, seed, workers, excitation, tangent if excitation else searched)
        if excitation and exact:
            reference = fit(arm, prior, plan, truth, seed, workers, excitation=True, exact=True,
                            label="planned holds + excitation, a Jacobian an iteration")  # fmt: skip
            agreement(tangent, reference)


def forces_fit(step, plan, truth, seed: int, workers: int, excitation: bool, baseline) -> None:
    """The same runs fitted with the force sensors' rows as data (``identify fit --forces``); time / ``baseline``'s."""
    from pantomime.identify.force_prior import force_prior

    csv = step.records.parent / "geometry.csv"
    given = force_prior(step.arm, step.records, csv, ParameterSpace.of(step.arm, ("cord", "point", "curve")))
    label = f"planned holds{' + excitation' if excitation else ''} + {given.rows.size} force rows (--forces)"
    result = fit(given.arm, given.prior, plan, truth, seed, workers, excitation=excitation, label=label,
                 forces=given.rows, start=given.start)  # fmt: skip
    print(f"  with the rows: {result.wall_time / baseline.wall_time:.2f} x the fit with the geometry record")


def fit(arm, prior, plan, truth, seed: int, workers: int, *, excitation: bool, label: str, exact: bool = False,
        starts: int | None = None, forces=None, start=None):  # fmt: skip
    """Drive ``plan`` on ``truth``, record it, identify: prints the fit's wall time against the goal; the fit.

    ``starts``: the fit's (``identify(..., starts=)``; default its own, ``fit.STARTS``).
    ``forces``, ``start``: the force sensors' rows as data and the theta the fit starts from.
    """
    import dataclasses

    from pantomime.identify.fit import identify
    from pantomime.identify.lab import run_lab
    from pantomime.identify.manifest import read_manifest
    from pantomime.identify.observations import read_lab
    from pantomime.identify.plan_files import write_plan

    with tempfile.TemporaryDirectory() as out:
        manifest = write_plan(Path(out), arm, plan, "benchmark")
        data = read_lab(read_manifest(run_lab(manifest, truth, seed=seed).manifest), arm)
        if not excitation:
            data = dataclasses.replace(data, motions=())
        data = dataclasses.replace(data, forces=forces)
        started = time.perf_counter()
        how = {} if starts is None else {"starts": starts}
        result = identify(arm, prior, data, workers=workers, exact_jacobian=exact, start=start, **how)
    wall = time.perf_counter() - started
    true = truth.theta_of(prior.space.names)
    z = (result.posterior.mean - true) / result.posterior.sigma
    rms = float(np.sqrt(np.mean(result.residual**2)))
    print(f"identify, {label} ({prior.space.size} parameters, {len(data.holds)} holds and "
          f"{len(data.of_role('fit').motions)} motions to fit, {len(result.dropped)} dropped): "
          f"fit {wall:.1f} s (goal {IDENTIFY_GOAL_S:g} s), "
          f"{result.evaluations} evaluations, data RMS {rms:.2f} sigma, chi2/dof {result.chi2 / result.dof:.2f}, "
          f"|z| < 3: {np.mean(np.abs(z) < 3):.0%} of the parameters; {load()}")  # fmt: skip
    if result.data.motions:
        print(f"  the motion's Jacobians: {result.motion_jacobians}; "
              f"the tangent's misfit at the optimum {result.tangent_misfit:.2f} sigma (norm)")  # fmt: skip
    return result


def agreement(tangent, reference) -> None:
    """How the tangent's fit agrees with the reference's (a Jacobian an iteration): cost, means, sigmas."""
    from pantomime.identify.fit import ROBUST_SCALE, _robust_loss

    def cost(result):  # the robust cost at the optimum, the data's residuals exact
        return 0.5 * float(np.sum(_robust_loss(result.residual.size, ROBUST_SCALE)(result.residual**2)[0])
                           + result.x @ result.x)  # fmt: skip

    shift = np.abs(tangent.posterior.mean - reference.posterior.mean) / reference.posterior.sigma
    ratio = tangent.posterior.sigma / reference.posterior.sigma
    print(f"tangent against a Jacobian an iteration: cost {cost(tangent):.3f} against {cost(reference):.3f}; "
          f"max |mean difference| {shift.max():.3f} sigma (RMS {np.sqrt(np.mean(shift**2)):.3f}); "
          f"sigma ratio {ratio.min():.3f}-{ratio.max():.3f}")  # fmt: skip


def jacobian(workers: int) -> None:
    """The Jacobian of the 1 g reach by finite differences in a Batch and analytically (module docstring)."""
    from pantomime.identify.plan import excitation
    from pantomime.sensitivity.analytic import motion_jacobian
    from pantomime.sensitivity.finite_differences import STEP_SIGMAS, jacobians, open_batch
    from pantomime.sets import set_path

    arm = load_arm()
    prior = default_prior(arm, ParameterSpace.of(arm))
    L = prior.factor()
    reach = InstructionSet.from_csv(set_path("reach", ""))
    motion = excitation(arm, "reach", reach, "reach_1g")
    with open_batch(arm, prior.space, [motion], workers) as batch:
        started = time.perf_counter()
        jacobians(batch, prior.space, prior.mean, [motion], np.full(L.shape[1], STEP_SIGMAS), directions=L)
        fd = time.perf_counter() - started
    motion_jacobian(arm, prior.space, prior.mean, motion, L)  # compiled (once per installation) and warm
    started = time.perf_counter()
    motion_jacobian(arm, prior.space, prior.mean, motion, L)
    analytic = time.perf_counter() - started
    print(f"Jacobian, reach 1 g ({reach.duration:g} s, {L.shape[1]} directions): finite differences on {workers} "
          f"workers {fd:.2f} s ({fd / (L.shape[1] + 1) * 1e3:.1f} ms a column), analytical in one process "
          f"{analytic:.2f} s ({fd / analytic:.1f} x faster); {load()}")  # fmt: skip


def rest_poses(seed: int, repeats: int = 7) -> None:
    """The rest poses of the candidate holds on true arm ``seed``: all at once against one at a time.

    ``equilibria`` over every hold (what a fit's evaluation takes) against ``equilibrium`` called
    once a hold, interleaved in this process, best of ``repeats``; from the poses the holds were
    made for (a fit's first evaluation) and from their rest poses (every later one).
    """
    from pantomime.errors import StaticsError
    from pantomime.identify.candidates import candidate_holds
    from pantomime.sensitivity.holds import Hold, equilibria, equilibrium

    truth = true_arm(load_arm(), seed).arm
    holds = [Hold(h.lam, np.array([-9.81, 0.0, 0.0]), h.q, h.label) for h in candidate_holds(truth, poses=24)]
    found = equilibria(truth, holds)
    rested = [Hold(h.lam, h.gravity, f[0], h.label) for h, f in zip(holds, found) if isinstance(f, tuple)]

    def one_at_a_time(holds):
        for h in holds:
            try:
                equilibrium(truth, h)
            except StaticsError:  # a hold without a rest pose costs its Newton all the same
                pass

    for label, batch in (("from the poses planned", holds), ("from their rest poses", rested)):
        together, alone = [], []
        for _ in range(repeats):
            started = time.perf_counter()
            equilibria(truth, batch)
            together.append(time.perf_counter() - started)
            started = time.perf_counter()
            one_at_a_time(batch)
            alone.append(time.perf_counter() - started)
        fast, slow = min(together), min(alone)
        print(f"rest poses of {len(batch)} holds on true arm {seed}, {label}: all at once {fast * 1e3:.1f} ms, "
              f"one at a time {slow * 1e3:.1f} ms ({slow / fast:.1f} x); {load()}")  # fmt: skip


def force_differences(seed: int, repeats: int = 7) -> None:
    """A holds Jacobian's dQ/dtheta on true arm ``seed``: the muscles each direction moves against whole forces.

    ``force_derivatives`` (one compiled call evaluating only the muscles a column moves) against
    the whole restoring force of every hold on both sides of every column (one call each, as
    before 2026-12-25), along the default prior's factor at the holds' rest poses, interleaved
    in this process, best of ``repeats``; and their largest difference.
    """
    from pantomime.identify.candidates import candidate_holds
    from pantomime.parameters import ParameterSpace, default_prior
    from pantomime.parameters.static_inputs import StaticInputs
    from pantomime.physics.statics import restoring_forces
    from pantomime.sensitivity.holds import STATIC_STEP, Hold, equilibria, force_derivatives

    truth = true_arm(load_arm(), seed).arm
    holds = [Hold(h.lam, np.array([-9.81, 0.0, 0.0]), h.q, h.label) for h in candidate_holds(truth, poses=24)]
    found = [(h, f[0]) for h, f in zip(holds, equilibria(truth, holds)) if isinstance(f, tuple)]
    holds, q = [h for h, _ in found], np.array([x for _, x in found])
    space = ParameterSpace.of(truth)
    prior = default_prior(truth, space)
    L, theta = prior.factor(), prior.mean
    lam, g = np.array([h.lam for h in holds]), np.array([h.gravity for h in holds])

    def whole_forces():
        moves = STATIC_STEP * L.T
        inputs = StaticInputs(space, truth).many(np.concatenate([theta + moves, theta - moves]))
        r = L.shape[1]
        sides = [restoring_forces(truth, q, lam, g, one) for one in inputs]
        return np.stack([(sides[c] - sides[r + c]) / (2 * STATIC_STEP) for c in range(r)], axis=2)

    ones = np.ones(L.shape[1])
    muscles, whole = [], []
    for _ in range(repeats):
        started = time.perf_counter()
        moved = force_derivatives(truth, space, theta, holds, q, L, ones)
        muscles.append(time.perf_counter() - started)
        started = time.perf_counter()
        reference = whole_forces()
        whole.append(time.perf_counter() - started)
    fast, slow = min(muscles), min(whole)
    print(f"force differences of {len(holds)} holds x {L.shape[1]} directions on true arm {seed}: the muscles moved "
          f"{fast * 1e3:.1f} ms, whole forces {slow * 1e3:.1f} ms ({slow / fast:.1f} x), largest difference "
          f"{np.abs(moved - reference).max():.1e} N m of {np.abs(reference).max():.2f}; {load()}")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=3, help="the seeded true arm (default 3)")
    p.add_argument("--excitation", action="store_true", help="also fit the planned 1 g excitation (about a minute)")
    p.add_argument(
        "--exact-jacobian",
        action="store_true",
        help="with --excitation: fit it again with a Jacobian every iteration and compare (5-15 min)",
    )
    p.add_argument("--reduced", action="store_true", help="test_loop's cords-and-curves problem instead")
    p.add_argument("--forces", action="store_true", help="also fit the force sensors' rows as data (identify fit "
                   "--forces), its time against the fit with the geometry record")  # fmt: skip
    p.add_argument("--workers", type=int, default=2, help="processes for the Batch (default 2)")
    p.add_argument("--skip-identify", action="store_true", help="only the Jacobian figures")
    args = p.parse_args()
    jacobian(args.workers)
    rest_poses(args.seed)
    force_differences(args.seed)
    if args.skip_identify:
        return
    if args.reduced:
        reduced_identification(args.workers)
    else:
        chain_identification(args.seed, args.workers, args.excitation, args.exact_jacobian, args.forces)


if __name__ == "__main__":
    main()
