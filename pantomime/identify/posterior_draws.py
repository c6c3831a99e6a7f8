"""Posterior draws that honour the data: randomize-then-optimize (randomized maximum likelihood).

The Laplace posterior of :mod:`.fit` is a Gaussian in theta, exact for a model linear in
theta. The holds are not: a path point slides along its cord with the cord's length held
(the data pin the length, the point only its prior), and the length moves with the square
of that slide, so a Gaussian draw a few of its sigmas along such a direction misses the
holds by millimetres (seeded arms: chi^2 up by 10^5-10^7 for draws at 1 sigma, against
~100 for a linear model; the 0 g reach's band 2-17 x wider than its error). Each draw
here is instead the optimum of the fit with its data and its prior perturbed by their
own noise::

    x_k = argmin |(r_d(x) - e_k)|^2 + |x - xi_k|^2,   e_k ~ N(0, I), xi_k ~ N(0, I)

(whitened coordinates of :mod:`.problem`; the data's sigmas times the fit's Birge ratio;
plain squares, without the MAP's robust loss: the holds kept fit within their noise),
from the MAP. For a linear model the x_k are exact posterior draws; for this one they
follow the curved valley of the data (Oliver, He and Reynolds 1996; Bardsley et al. 2014,
"randomize-then-optimize"). Each costs a short fit: on the full 3 mm problem's planned
holds 3-22 s (docs/identify.md, "Coverage"). :func:`with_posterior_draws` stores them in
the posterior (``identify fit --draws N``): the result's record then carries them, and the
ensembles of ``compare``, ``design --ensemble`` and ``contraction-compare`` take them in
place of Gaussian draws (:meth:`pantomime.parameters.gaussian.Gaussian.member`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import least_squares

from ..parameters.gaussian import Gaussian
from .errors import IdentifyError
from .problem import Problem

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

MAX_EVALUATIONS = 100  # least-squares evaluations per draw (from the MAP on the full 3 mm problem: 36-100 seen)
TOLERANCE = 1e-6  # relative change of the cost / of x at which a draw's fit stops


@dataclass(frozen=True)
class PosteriorDraws:
    """Draws of :func:`posterior_draws`.

    Attributes:
        theta: (k, n) the parameters of each draw (SI, theta's order).
        x: (k, n_x) each draw's whitened coordinates, nuisances included (:mod:`.problem`).
        failed: draws left out (a hold the model could not predict at their optimum).
    """

    theta: np.ndarray
    x: np.ndarray
    failed: int


def posterior_draws(
    arm: Arm,
    identification,
    members: int,
    seed: int = 0,
    progress=None,
    workers: int | None = None,
    motion_jacobian: str = "analytic",
) -> PosteriorDraws:
    """``members`` draws by randomize-then-optimize (module docstring).

    Args:
        arm: the nominal arm the identification was made on.
        identification: an :class:`~.fit.Identification` (its data, prior, optimum and Birge ratio).
        members: number of draws; member k uses ``SeedSequence(seed).spawn(members)[k]``.
        progress: ``progress(done, members)`` after each draw, or None.
        workers: processes for the motions' predictions (default every core; holds need none).
        motion_jacobian: how the motions' Jacobians are computed (:data:`.problem.MOTION_JACOBIANS`).

    A draw whose fit ends with a hold it cannot predict is left out (counted).
    """
    from threadpoolctl import threadpool_limits

    fit = identification
    xs, failed = [], 0
    with (
        threadpool_limits(limits=1, user_api="blas"),
        Problem(arm, fit.prior, fit.data, workers, motion_jacobian=motion_jacobian) as problem,
    ):
        problem.noise_scale = fit.birge
        starts = list(problem.holds)
        nd = problem.data_size
        for k, s in enumerate(np.random.SeedSequence(seed).spawn(members)):
            rng = np.random.default_rng(s)
            e, xi = rng.standard_normal(nd), rng.standard_normal(problem.n)
            problem.holds = list(starts)  # each draw's Newton starts from the poses seen
            x = _draw(problem, fit.x, e, xi)
            if x is None:
                failed += 1
            else:
                xs.append(x)
            if progress is not None:
                progress(k + 1, members)
        x = np.array(xs).reshape(-1, fit.x.size)
        theta = np.array([problem.theta(v) for v in x]).reshape(-1, fit.prior.space.size)
    return PosteriorDraws(theta, x, failed)


def _draw(problem: Problem, x0: np.ndarray, e: np.ndarray, xi: np.ndarray) -> np.ndarray | None:
    """The optimum of the perturbed fit from ``x0``, or None when some hold cannot be predicted there."""
    nd = problem.data_size

    def fun(x):
        r = problem.residual(x)
        return np.concatenate([r[:nd] - e, r[nd:] - xi])

    # the perturbations are constants: the Jacobian is the fit's own
    bounds = problem.bounds()  # a floor is a bound here, not a kink to stop at (the optimum is the same)
    result = least_squares(fun, np.clip(x0, *bounds), jac=problem.jacobian, bounds=bounds, method="trf", x_scale=1.0,
                           ftol=TOLERANCE, xtol=TOLERANCE, gtol=TOLERANCE, max_nfev=MAX_EVALUATIONS)  # fmt: skip
    return None if problem.unpredicted(result.x) else result.x


def with_posterior_draws(
    arm: Arm, identification, members: int, seed: int = 0, progress=None, workers=None, motion_jacobian="analytic"
):
    """(``identification`` with ``members`` draws stored in its posterior, the number left out).

    The draws are kept as deviations from the posterior's mean (``Gaussian.samples``), so
    they follow it onto the identified model files; the label says how many there are.

    Raises:
        IdentifyError: fewer than 2 draws could be predicted (no spread to give).
    """
    drawn = posterior_draws(arm, identification, members, seed, progress, workers, motion_jacobian)
    post = identification.posterior
    k = drawn.theta.shape[0]
    if k < 2:
        raise IdentifyError(
            f"only {k} of {members} posterior draws could be predicted (a hold the model cannot predict at "
            "their optimum): use the Gaussian posterior (identify fit --draws 0) or re-plan the holds"
        )
    label = f"{post.label}, {k} randomize-then-optimize draws"
    sampled = Gaussian(post.space, post.mean, post.covariance, post.sources, label, drawn.theta - post.mean)
    return dataclasses.replace(identification, posterior=sampled), drawn.failed
