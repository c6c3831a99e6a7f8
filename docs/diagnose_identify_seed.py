"""Why a seeded arm's band misses its truth: the objective at the truth, and on the straight line to it.

SYNTHETIC. For one seeded true arm with every planned run (the chain of
``measure_identify_coverage.py SEED --excitation``): the MAP fit; the truth in the fit's
whitened coordinates (its registration and sync nuisances fitted, the arm's held); the
data and prior chi^2 at both. A truth above the MAP by about the number of coordinates is
a typical point of the posterior; far above, the model or the noise is wrong. Then chi^2
(holds, motions) and the 0 g reach's deviation from the MAP's [mm] at fractions of the
straight line MAP -> truth: a barrier on the line means the truth lies in another basin or
along a valley that curves away from the line, where draws around the MAP do not reach.
Then the geometry record against the force sensors' own rows (:func:`record_line`). Last, the
parameters furthest from the truth in posterior sigmas. docs/identify.md, "With
the excitation", gives seeds 9 and 1.

    python docs/diagnose_identify_seed.py 9
"""

from __future__ import annotations

import argparse

import numpy as np
from measure_identify_coverage import lab_chain  # beside this script
from scipy.optimize import least_squares

from pantomime import simulate
from pantomime.identify.fit import identify
from pantomime.identify.force_rows import ForceRows
from pantomime.identify.problem import Problem

FRACTIONS = (0.1, 0.25, 0.5, 0.75, 1.0)  # of the straight line MAP -> truth
NUISANCE_EVALUATIONS = 50  # least-squares evaluations for the truth's nuisances (a few coordinates)


def truth_coordinates(problem: Problem, result, truth) -> np.ndarray:
    """The truth's x: its theta whitened by the prior, the nuisances fitted to the data with theta held."""
    names = result.prior.space.names
    theta = truth.theta_of(names)
    x = result.x.copy()
    x[: problem.r] = np.linalg.lstsq(problem.L, theta - result.prior.mean, rcond=None)[0]

    def residual(nuisances):
        return problem.residual(np.concatenate([x[: problem.r], nuisances]))

    x[problem.r :] = least_squares(residual, result.x[problem.r :], max_nfev=NUISANCE_EVALUATIONS).x
    return x


def chi2_split(problem: Problem, x: np.ndarray, hold_rows: int) -> tuple[float, float, float]:
    """(chi^2 of the holds, of the motions, of the prior) at ``x``."""
    r = problem.residual(x)
    nd = problem.data_size
    return float(r[:hold_rows] @ r[:hold_rows]), float(r[hold_rows:nd] @ r[hold_rows:nd]), float(r[nd:] @ r[nd:])


def record_line(problem: Problem, result, x_true: np.ndarray, truth, folder) -> str:
    """The geometry record (the prior) against the force sensors' own rows, at the truth.

    The truth's largest whitened coordinate of the record (a Gaussian puts 125 of them
    within ~3) with the parameters that direction moves most (over their prior sigma), and
    the sensors' chi^2 at the truth, the geometry fit's optimum and the MAP: a truth the
    rows fit about as well as the optimum (within the ~110 coordinates fitted) but far out
    in the record is a point of the rows' curved valley that their Gaussian (its tangent)
    misses.
    """
    z = x_true[: problem.r]
    i = int(np.argmax(np.abs(z)))
    prior = result.prior
    weight = np.abs(problem.L[:, i]) / prior.sigma
    along = ", ".join(prior.space.names[j] for j in np.argsort(-weight)[:4])
    rows = ForceRows.read(folder / "geometry.csv", problem.arm)
    arms = (("truth", truth.arm), ("geometry fit", problem.arm),
            ("MAP", prior.space.apply(problem.arm, problem.theta(result.x))))  # fmt: skip
    chi2 = ", ".join(f"{name} {float(np.sum(rows.residual(a) ** 2)):.1f}" for name, a in arms)
    return (f"  the record: the truth's |z|^2 {z @ z:.0f} over {problem.r} whitened coordinates, the largest "
            f"{z[i]:+.2f} (along {along}); the force sensors' {rows.size} rows, chi2: {chi2}")  # fmt: skip


def main() -> None:
    """Print the diagnosis of the seed given (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("seed", type=int)
    seed = p.parse_args().seed
    truth, arm, prior, flight, data, folder = lab_chain(seed, excitation=True)
    result = identify(arm, prior, data, workers=1)
    print(f"seed {seed}: chi2/dof {result.chi2 / result.dof:.2f}, {len(result.data.holds)} holds, "
          f"{len(result.data.motions)} motion(s) fitted", flush=True)  # fmt: skip
    with Problem(arm, result.prior, result.data, 2) as problem:
        problem.noise_scale = result.birge
        hold_rows = int(problem.seen[: sum(h.markers.size for h in result.data.holds)].sum())
        x_true = truth_coordinates(problem, result, truth)
        at_map = chi2_split(problem, result.x, hold_rows)
        at_truth = chi2_split(problem, x_true, hold_rows)
        above = sum(at_truth) - sum(at_map)
        print(f"  chi2 (holds, motions, prior): MAP {np.round(at_map, 1).tolist()}, "
              f"truth {np.round(at_truth, 1).tolist()}; the truth above the MAP by {above:.1f} over {problem.n} "
              "coordinates")  # fmt: skip
        print(record_line(problem, result, x_true, truth, folder), flush=True)

        def reach(x):
            return simulate(result.prior.space.apply(arm, problem.theta(x)), flight, 0.0, check_start=False).hand

        centre = reach(result.x)
        for f in FRACTIONS:
            x = result.x + f * (x_true - result.x)
            holds, motions, priors = np.subtract(chi2_split(problem, x, hold_rows), at_map)
            hand = reach(x)
            n = min(len(hand), len(centre))
            deviation = 1e3 * np.sqrt(np.mean(np.sum((hand[:n] - centre[:n]) ** 2, axis=1)))
            print(f"  {f:4.2f} of the way: chi2 +{holds:.0f} holds, +{motions:.0f} motions, +{priors:.0f} prior; "
                  f"0 g reach {deviation:.2f} mm from the MAP's", flush=True)  # fmt: skip
    post = result.posterior
    names = np.array(post.space.names)
    theta = truth.theta_of(names)
    z = (theta - post.mean) / post.sigma
    for i in np.argsort(-np.abs(z))[:8]:
        print(f"  {names[i]}: truth - MAP {theta[i] - post.mean[i]:+.2e}, {z[i]:+.1f} posterior sigma "
              f"(sigma {post.sigma[i]:.1e}, prior {prior.sigma_of(names[i]):.1e})")  # fmt: skip


if __name__ == "__main__":
    main()
