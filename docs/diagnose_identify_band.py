"""Why a draws' band misses the truth on one seeded arm (docs/identify.md, "The geometry record's tangent").

SYNTHETIC. The chain of ``measure_identify_coverage.py SEED --excitation --forces`` (every
planned run and the force sensors' rows fitted, as ``identify fit --forces``), the MAP,
and MEMBERS randomize-then-optimize draws predicting the 0 g reach. Prints:

- the band's coverage (identified prediction +/- 2 sd of the members) per axis of the
  inertial frame (x_i up, y_i to the right, z_i forward), and with the members' RMS about
  the identified prediction in place of their sd (what a bias of the draws would cost);
- the members' principal components of the 0 g hand path (share of their variance), the
  truth's deviation from the identified prediction in each one's sd, and the share of that
  deviation inside the members' span;
- the profile of the fit's objective (chi^2 of the data and the prior) along the truth's
  deviation u: the MAP refitted with the 0 g hand's projection on u held at FRACTIONS of the
  truth's (a penalty row), its rise split into the markers' rows, the force rows and the
  prior, with the parameters that moved most (in posterior sigmas); and the rise at the
  truth itself (its nuisances fitted). A Gaussian posterior rises by (s / sd)^2 along u,
  so the rise says where the truth's output lies in the posterior, whatever the draws.

    python docs/diagnose_identify_band.py SEED [--members 16] [--fractions 0.5,1]

Runtime on 2 shared cores: the fit 2-5 min, the draws about 1 min each, a profile point 1 min.
"""

from __future__ import annotations

import argparse

import numpy as np
from diagnose_identify_seed import truth_coordinates  # beside this script: the truth's x, its nuisances fitted
from measure_identify_coverage import fitting  # beside this script: the chain with the rows as data
from scipy.optimize import least_squares

from pantomime import simulate
from pantomime.identify.fit import identify
from pantomime.identify.posterior_draws import with_posterior_draws
from pantomime.identify.problem import Problem
from pantomime.parameters.ensemble import BAND_SIGMAS, run_ensemble

PENALTY = 0.01  # [-] the profile's penalty row: the projection held to this fraction of the truth's
PROFILE_EVALUATIONS = 30  # least-squares evaluations per profile point (each a Jacobian of the problem)
DIFFERENCE = 1e-3  # [whitened units] central-difference step of the projection's gradient
RANK = 1e-12  # [-] a component below this share of the first's is the members' round-off, not a direction


def band_lines(members: np.ndarray, centre: np.ndarray, true: np.ndarray) -> list[str]:
    """Coverage per axis, with the RMS about the centre, and the principal components (module docstring)."""
    sd = members.std(axis=0, ddof=1)
    rms = np.sqrt(np.mean((members - centre[None]) ** 2, axis=0))
    error = true - centre
    covered = np.abs(error) <= BAND_SIGMAS * sd
    axes = ", ".join(f"{v:.0%}" for v in covered.mean(axis=0))
    offset = 1e3 * np.sqrt(np.mean((members.mean(axis=0) - centre) ** 2))
    lines = [f"band: covers {covered.mean():.1%} (x_i, y_i, z_i: {axes}); with the members' RMS about the "
             f"identified prediction {np.mean(np.abs(error) <= BAND_SIGMAS * rms):.1%}; members' mean sd "
             f"{1e3 * sd.mean():.2f} mm, their mean's offset {offset:.2f} mm RMS"]  # fmt: skip
    D = (members - centre[None]).reshape(members.shape[0], -1)
    d = error.ravel()
    _, S, Vt = np.linalg.svd(D - D.mean(axis=0), full_matrices=False)
    var = S**2 / (D.shape[0] - 1)
    kept = var > RANK * var[0]  # k members span k - 1 directions about their mean
    var, Vt = var[kept], Vt[kept]
    z = Vt @ d / np.sqrt(var)
    inside = np.linalg.norm(Vt.T @ (Vt @ d)) / np.linalg.norm(d)
    lines.append(f"members' components, share of their variance: {np.round(var / var.sum(), 3)[:6].tolist()}; "
                 f"the truth in their sd: {np.round(z[:6], 2).tolist()}; its deviation {inside:.0%} inside their "
                 "span")  # fmt: skip
    return lines


def profile_lines(arm, result, truth, flight, fractions) -> list[str]:
    """The objective's profile along the truth's 0 g deviation (module docstring)."""
    true = simulate(truth.arm, flight, 0.0, check_start=False).hand
    n = len(true)
    post = result.posterior

    def hand(theta):
        h = simulate(post.space.apply(arm, theta), flight, 0.0, check_start=False).hand
        return h[:n] if len(h) >= n else np.vstack([h, np.repeat(h[-1:], n - len(h), axis=0)])

    lines = []
    with Problem(arm, result.prior, result.data, 1) as problem:
        problem.noise_scale = result.birge
        holds, forces = list(problem.holds), result.data.forces.size if result.data.forces is not None else 0
        markers = problem.data_size - forces

        def residual(x):
            problem.holds = list(holds)  # each evaluation from the same Newton starts
            return problem.residual(x)

        def split(x) -> str:
            r = residual(x)
            m, f, p = r[:markers], r[markers : problem.data_size], r[problem.data_size :]
            return f"markers {m @ m:.1f}, force rows {f @ f:.1f}, prior {p @ p:.1f}"

        start = hand(problem.theta(result.x))
        delta = (true - start).ravel()
        u = delta / np.linalg.norm(delta)

        def s(x) -> float:
            return float(u @ (hand(problem.theta(x)) - start).ravel())

        base = float(residual(result.x) @ residual(result.x))
        mm = 1e3 / np.sqrt(n)  # a projection in mm RMS over the samples
        lines.append(f"profile along the truth's 0 g deviation ({np.linalg.norm(delta) * mm:.2f} mm RMS); "
                     f"at the MAP: {split(result.x)}")  # fmt: skip
        problem.holds = list(holds)
        x_true = truth_coordinates(problem, result, truth)
        lines.append(f"  the truth: objective +{float(residual(x_true) @ residual(x_true)) - base:.1f} over "
                     f"{problem.r} parameters; {split(x_true)}")  # fmt: skip
        x = result.x.copy()
        for fraction in fractions:
            target, tol = fraction * np.linalg.norm(delta), PENALTY * np.linalg.norm(delta)

            def fun(x, target=target, tol=tol):
                return np.append(residual(x), (s(x) - target) / tol)

            def jac(x, tol=tol):
                problem.holds = list(holds)
                row = np.zeros(x.size)
                for i in range(problem.r):
                    e = np.zeros(x.size)
                    e[i] = DIFFERENCE
                    row[i] = (s(x + e) - s(x - e)) / (2 * DIFFERENCE) / tol
                return np.vstack([problem.jacobian(x), row])

            x = least_squares(fun, x, jac=jac, method="trf", max_nfev=PROFILE_EVALUATIONS).x
            moved = (problem.theta(x) - post.mean) / post.sigma
            top = np.argsort(-np.abs(moved))[:5]
            rise = float(residual(x) @ residual(x)) - base
            lines.append(f"  held at {fraction:g} x the truth's: objective +{rise:.1f} (a Gaussian posterior: "
                         f"(s / sd)^2), s {s(x) * mm:.2f} mm; {split(x)}; moved most: "
                         f"{', '.join(f'{post.space.names[i]} {moved[i]:+.1f}' for i in top)} sigma")  # fmt: skip
    return lines


def main() -> None:
    """Print the lines of one seed."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("seed", type=int)
    p.add_argument("--members", type=int, default=16, help="posterior draws (default %(default)s)")
    p.add_argument("--fractions", default="0.5,1", help="profile points: fractions of the truth's (default 0.5,1)")
    args = p.parse_args()
    truth, flight, given = fitting(args.seed, excitation=True, forces=True)
    result = identify(given.arm, given.prior, given.data, workers=1, start=given.start)
    sampled, failed = with_posterior_draws(given.arm, result, args.members, args.seed, workers=1)
    post = result.posterior
    centre = simulate(post.space.apply(given.arm, post.mean), flight, 0.0, check_start=False).hand
    true = simulate(truth.arm, flight, 0.0, check_start=False).hand
    ensemble = run_ensemble(given.arm, flight, 0.0, sampled.posterior, sampled.posterior.sample_count, args.seed,
                            workers=2)  # fmt: skip
    n = min(len(centre), len(true), ensemble.hand.shape[1])
    print(f"seed {args.seed}: 0 g error {1e3 * np.sqrt(np.mean(np.sum((true[:n] - centre[:n]) ** 2, axis=1))):.2f} mm "
          f"RMS; {sampled.posterior.sample_count} draws ({failed} failed)")  # fmt: skip
    for line in band_lines(ensemble.hand[:, :n], centre[:n], true[:n]):
        print(line, flush=True)
    for line in profile_lines(given.arm, result, truth, flight, [float(v) for v in args.fractions.split(",")]):
        print(line, flush=True)


if __name__ == "__main__":
    main()
