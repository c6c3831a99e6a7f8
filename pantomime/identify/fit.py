"""The maximum a posteriori fit: lab data over their noise plus the prior, and the posterior.

``scipy.optimize.least_squares`` (trust-region reflective) minimises
``sum rho(r_data^2) + |x|^2`` in the whitened coordinates of :mod:`.problem`. The holds
first, alone: their rest poses with a robust loss from the prior's mean (enough when a
geometry fit's record puts it near the truth); if that stalls, their one-step
(equation-error) model, defined far from the truth, with a continuation on the data's
weight and then rounds with the stiffness held fixed (:func:`_one_step_rounds`), and the
rest poses again from there; a hold that has no rest pose near the one seen, or whose cord
rests at the slack kink, is dropped (:func:`_statics`). A local fit does not leave the basin
it starts in, so the holds kept are fitted again from ``STARTS - 1`` seeded draws of the
prior (:func:`_searched`), and a basin deeper by more than ``DEEPER_BY`` replaces the
statics' own (every hold seen screened again there). Then everything (the motions too):
plain least squares (Gauss-Newton steps in a trust region), then a robust loss on the data
rows (``soft_l1`` of scale ``ROBUST_SCALE`` sigma: an outlier frame or a hold that slipped
counts like an absolute, not a squared, error); in these stages the motions enter by their
tangent at the stage's start (:mod:`.tangent`: one Jacobian of the motions a stage,
analytical by default), re-linearized where it ended. The prior's rows keep
their squares: the loss is a callable that treats only the data rows robustly. From the
default prior (path points 3 mm) the statics stall in a local minimum (14-21 sigma on
seeded true arms); seeded with the geometry fit's record (or with the points known to
1 mm) they converge (docs/identify.md).

The posterior is the Laplace approximation at the optimum: covariance
``P = (J^T W J)^-1`` in x (W the robust weights of the data rows, the prior's rows
included as they are), scaled by the Birge ratio ``s^2 = chi2 / dof`` when the data
scatter more than their stated noise (never scaled down); theta's covariance is
``L P L^T``. The data's information ``J_d^T W J_d`` (x units: 1 = as much as the prior)
is kept for the identifiability report.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
from scipy.optimize import least_squares

from ..parameters.gaussian import Gaussian
from ..sensitivity.holds import Hold
from .errors import IdentifyError
from .problem import Problem

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

ROBUST_SCALE = 3.0  # [sigma] soft_l1 scale: residuals beyond count like an absolute error
MAX_ITERATIONS = 40  # least-squares evaluations per stage (each one a Jacobian of every run)
#: least-squares evaluations per stage of a fit of holds alone (the statics, the one-step rounds, the search's
#: starts): the first one sets which holds are screened out and where the search starts. Stopped at 40 it
#: ended where rounding led it (seeded arm 0 on an AMD EPYC: robust cost 156.2 or 604.6 as the rest poses'
#: solver changed in the last digits, 15 or 26 holds dropped)
STATICS_ITERATIONS = 100
TOLERANCE = 1e-8  # relative change of the cost / of x at which a stage stops
ONE_STEP_ROUNDS = 6  # re-linearisations of the one-step statics (the stiffness moved to the new theta)
CONTINUATION = (100.0, 30.0, 10.0, 3.0)  # [-] data-sigma inflations of the one-step stage, in order
ONE_STEP_GAIN = 0.05  # [-] stop the rounds when one lowers the cost by less than this share
#: [m] a hold with a cord whose stretch at the statics' optimum is within this of zero (taut or
#: slack) is dropped: its likelihood has the slack kink within reach. The fit sat on it (LAT2
#: at 0.00 N against 0.23 N true) and the Laplace posterior put that cord 6 sigma from the
#: truth. 0.1 mm is about 5 posterior sigmas of a cord (20 um) and 0.25 N at the toe's
#: 2-2.4 N/mm; a cord slack by more (past the kink) or tauter is described by the Gaussian
KINK_STRETCH = 1e-4
#: [m] a hold whose modelled marker rests farther than this from the one observed at the statics' optimum
#: rests in another basin of the model (seen on a seeded arm: 0.6 m off): it is dropped as having no rest
#: pose near the one seen (the fit's misfits there are < 1 mm)
FAR_REST = 0.01
#: [sigma] data RMS (the residuals themselves, not their loss) above which the direct fit of the rest
#: poses from the prior's mean counts as stalled: stalled fits end at 14-21, converged ones at 0.5-1.0
#: (docs/identify.md)
DIRECT_RMS = 3.0
#: chi^2/dof above which an identification has not converged (its posterior is no band to trust, even
#: widened by the Birge ratio): converged fits of seeded arms end at 0.74-1.67, the stalled ones at 14-53,
#: where the truth's holds left too few rest poses (docs/identify.md, "Coverage")
STALLED_CHI2_DOF = 3.0
#: [sigma] norm over the motions' values of their predicted markers against the tangent a stage fitted them by
#: (each over the camera's sigma; :mod:`.tangent`) above which the stage runs again from a tangent where it
#: ended: below it, to first order, the surrogate's optimum is within 0.1 posterior sigma of the exact fit's
#: (the data's rows have norm <= 1 in the posterior's metric)
TANGENT_MISFIT = 0.1
#: [-] a motion whose cords go slack and taut (or that touches a stop) at the optimum is kept when the central
#: differences of its markers at the two KINK_STEPS agree to this (relative norm) along KINK_DIRECTIONS seeded
#: directions: its Jacobian's error, and so the posterior's, then stays well below the ~18 % sampling error of
#: a band's sd from 16 draws. Seeded arm 0's planned excitation: 9 % along these directions, up to 12 % along
#: others (when it was kept, its draws stalled after 15 evaluations and their band covered 28 % of the truth);
#: arm 7's, whose four cords go slack and taut too: 0.1-0.7 %; no events (arm 3): 0.0-0.1 %
KINK_TOLERANCE = 0.05
KINK_STEPS = (0.02, 0.005)  # [prior sigma] the whitened steps of the two central differences
KINK_DIRECTIONS = 4
#: fits of the holds' rest poses: the statics' own (from the prior's mean) and STARTS - 1 from seeded draws of
#: the prior, on the holds the first kept; the deepest kept (DEEPER_BY; :func:`_searched`). Seeded
#: arm 1's statics stopped in a basin 174 in chi^2 above the one a fit from the truth finds (PECM1's cord
#: 18.8 mm off), and each of 6 fits from prior draws found the deeper one (docs/identify.md, "With the excitation").
STARTS = 4
START_SEED = 0  # the draws' seed: an identification is deterministic
#: [prior sigma] the spread of the search's prior draws (whitened theta ~ DRAW_SPREAD N(0, I)). At 1, the
#: prior's own, another machine's chain of seeded arm 0 (67 holds) had its 3 draws end 20 above the truth's
#: basin (refitted on the same holds) and 8 of 15 above 700; at 0.5 two of 3 end at 80.8-83.2, 1.3 above
#: the truth's refit, and seeds 1 and 3 end where they did (docs/identify.md, "Where the search misses")
DRAW_SPREAD = 0.5
#: a draw's basin replaces the statics' own when its robust cost is lower by more than this (half a chi^2:
#: a likelihood ratio of e^2): less is the same valley's floor, where fits stopped by their evaluations
#: differ (seeded arm 3's 14 holds: 19.6 against 20.1), and a switch only moved the estimate along it;
#: seeded arm 1's deeper basin is 98.6 lower
DEEPER_BY = 2.0
TANGENT_ROUNDS = 4  # [-] at most this many re-linearized reruns of the last stage
TANGENT_ITERATIONS = 40  # least-squares evaluations of a stage on the motions' tangent (each costs a hold fit's)


@dataclass(frozen=True)
class Identification:
    """What an identification found.

    Attributes:
        prior, posterior: theta's belief before and after (:class:`~pantomime.parameters.gaussian.Gaussian`).
        x: the optimum (whitened theta, then the nuisances). covariance: P, (n, n), in x.
        information: the data's information in x (n, n) (the prior's is the identity).
        residual: normalized data residuals at the optimum. weights: their robust weights.
        chi2, dof, birge: the fit's chi^2 (of the data rows), degrees of freedom, Birge scale (>= 1).
        nuisance: ({set-up: (omega [rad], tau [m])}, motions' sync lateness [s]).
        evaluations: model evaluations. wall_time: seconds. message: the solver's.
        r: size of theta's whitened coordinates (x[:r]).
        dropped: runs left out, each ``"label (why)"``: a hold with no rest pose near the one seen at the
            statics' optimum, or with a cord within KINK_STRETCH of slack there; a motion whose markers
            kink at the fit's optimum (KINK_TOLERANCE). Either is a kink the posterior cannot describe.
        data: the :class:`~.observations.LabData` fitted (the 'fit' runs, the dropped ones left out).
        motion_jacobians: Jacobians of the motions computed (analytical or finite differences: ``motion_jacobian``).
        tangent_misfit: norm [sigma] over the motions' values of their predicted markers at the optimum against
            the tangent the last stage fitted them by (:mod:`.tangent`); 0 without motions or ``exact_jacobian``.
        start_costs: the holds' robust cost where their fit from each start ended (the statics' optimum first,
            then the seeded prior draws; :func:`_searched`); () without holds or with ``starts=1``. start_kept:
            the index of the one the fit went on from (0 unless a draw's is lower by more than DEEPER_BY).
    """

    prior: Gaussian
    posterior: Gaussian
    x: np.ndarray
    covariance: np.ndarray
    information: np.ndarray
    residual: np.ndarray
    weights: np.ndarray
    chi2: float
    dof: float
    birge: float
    nuisance: tuple
    evaluations: int
    wall_time: float
    message: str
    r: int
    dropped: tuple[str, ...] = ()
    data: object = None
    motion_jacobians: int = 0
    tangent_misfit: float = 0.0
    start_costs: tuple[float, ...] = ()
    start_kept: int = 0

    @property
    def converged(self) -> bool:
        """Whether the data fit within a few times their noise (chi^2/dof <= :data:`STALLED_CHI2_DOF`)."""
        return self.chi2 / self.dof <= STALLED_CHI2_DOF


def _robust_loss(n_data: int, scale: float):
    """A least_squares loss: soft_l1 of ``scale`` on the first ``n_data`` residuals, squares on the rest."""

    def loss(z):
        out = np.empty((3, z.size))
        out[0], out[1], out[2] = z, 1.0, 0.0
        d = z[:n_data] / scale**2
        root = np.sqrt(1.0 + d)
        out[0, :n_data] = 2.0 * scale**2 * (root - 1.0)
        out[1, :n_data] = 1.0 / root
        out[2, :n_data] = -0.5 / (scale**2 * root**3)
        return out

    return loss


def identify(arm: Arm, prior: Gaussian, data, *, workers: int | None = None, robust: bool = True, progress=None,
             motion_jacobian: str = "analytic", exact_jacobian: bool = False, starts: int = STARTS,
             start: np.ndarray | None = None):  # fmt: skip
    """Fit ``data`` (:class:`~.observations.LabData`, the runs to fit) on ``arm`` with ``prior``.

    The fit's linear algebra runs on one BLAS thread (``threadpoolctl``): its matrices are
    small (hundreds of rows), and OpenBLAS's threads, spinning on a busy machine, made the
    same fit 14 x slower (140 s against 9.6 s, seeded arm 3's planned holds at load 3).

    Args:
        arm: the nominal arm (the prior's mean is its files' values).
        prior: theta's prior (:func:`pantomime.parameters.prior.from_records`).
        data: the lab's data; only the 'fit' runs are used.
        workers: processes for the motions' predictions.
        robust: add the robust stage.
        progress: ``progress(text)`` after each evaluation.
        motion_jacobian: how the motions' Jacobians are computed (:data:`.problem.MOTION_JACOBIANS`).
        exact_jacobian: the motions' exact Jacobian (``motion_jacobian``) at every iteration instead of their
            tangent a stage (:func:`_solve`): the reference the tangent is tested against (30-70 x slower
            with finite differences).
        starts: fits of the holds' rest poses: the statics' own and ``starts - 1`` from seeded draws (of the
            prior; of the statics' Laplace Gaussian when ``data.forces`` are fitted, :func:`_search_spread`);
            a draw's is kept when its robust cost is lower by more than DEEPER_BY (:data:`STARTS`). 1: the
            statics' own only.
        start: theta [SI] the statics start from (default the prior's mean): a model that is better than the
            prior's mean but not its source, e.g. the geometry fit's when the force sensors' rows are fitted
            as data (``data.forces``, :mod:`.force_rows`) under the documented defaults.

    Raises:
        IdentifyError: no data, or the solver could not evaluate the model at the prior's mean.
        ValueError: ``starts`` below 1.
    """
    from threadpoolctl import threadpool_limits

    if starts < 1:
        raise ValueError(f"starts must be at least 1 (the statics' own fit), not {starts}")
    with threadpool_limits(limits=1, user_api="blas"):
        how = (motion_jacobian, not exact_jacobian, starts, start)
        return _identify(arm, prior, data, workers, robust, progress, how)


def _identify(arm: Arm, prior: Gaussian, data, workers, robust: bool, progress, how) -> Identification:
    """:func:`identify`'s body: the statics, then every run; a motion with a kink at the optimum is dropped.

    A motion whose cords go slack and taut (or that touches a stop) where the fit ends can bend
    there with a kink in theta (a cord that grazes taut: the sensitivity's jump there switches on and
    off with theta): its slopes then do not converge as the step shrinks (seeded arm 0's planned
    excitation: central differences 9-12 % apart between steps of 0.02 and 0.005 sigma), and neither
    the tangent nor the Gaussian posterior can describe it (the randomize-then-optimize draws
    stalled after 15 evaluations, their band covering 28 % of the truth). Such a motion
    (:func:`_kinked_motions`, KINK_TOLERANCE) is dropped, named in ``dropped``, and the rest fitted
    again, as a hold near slack is (:func:`_statics`); a motion that goes slack smoothly is kept.
    ``how``: (motion_jacobian, tangent, starts, start theta or None).
    """
    motion_jacobian, tangent, starts, start = how
    data = data.of_role("fit")
    started = time.perf_counter()
    L = prior.factor()
    x = np.zeros(L.shape[1] + 6 * len(data.registrations))
    if start is not None:  # its whitened coordinates (least squares: the prior may not span every direction)
        x[: L.shape[1]] = np.linalg.lstsq(L, np.asarray(start, dtype=float) - prior.mean, rcond=None)[0]
    dropped: tuple[str, ...] = ()
    statics_result, rests, searched = None, None, {}
    if data.holds:  # statics first: cheap, and they pin the cords, points and curves the motions need
        x, data, dropped, statics_result, rests, searched = _statics(arm, prior, data, x, workers, progress, starts)
    evaluations = jacobians = 0  # over every round
    while True:
        found, kinked = _fit_runs(arm, prior, data, x, rests, statics_result, robust, progress,
                                  (workers, motion_jacobian, tangent))  # fmt: skip
        evaluations += found.evaluations + searched.pop("evaluations", 0)  # the search's once
        jacobians += found.motion_jacobians
        if not kinked:
            return dataclasses.replace(found, dropped=dropped, data=data, wall_time=time.perf_counter() - started,
                                       evaluations=evaluations, motion_jacobians=jacobians, **searched)  # fmt: skip
        data = dataclasses.replace(data, motions=tuple(m for m in data.motions if m.label not in kinked))
        dropped += tuple(f"{label} ({why} at the fit's optimum: a kink the posterior cannot describe)"
                         for label, why in kinked.items())  # fmt: skip
        if not data.holds and not data.motions:
            raise IdentifyError(f"nothing left to fit: {'; '.join(dropped)}; drive motions that keep every cord "
                                "taut, or add holds")  # fmt: skip


def _fit_runs(arm: Arm, prior: Gaussian, data, x, rests, statics_result, robust: bool, progress, how):
    """The fit of ``data``'s holds and motions from the statics' ``x``: (identification, {motion: why it kinks}).

    ``how``: (workers, motion_jacobian, tangent). The kinks are :func:`_kinked_motions`' at the
    optimum (empty when no motion kinks there).
    """
    workers, motion_jacobian, tangent = how
    started = time.perf_counter()
    x = np.concatenate([x[: prior.factor().shape[1] + 6 * len(data.registrations)], np.zeros(len(data.motions))])
    with Problem(arm, prior, data, workers, motion_jacobian=motion_jacobian) as problem:
        if rests is not None:
            _start_holds_at(problem, rests)
        if problem.data_size == 0:
            raise IdentifyError("no observed values to fit (every run empty or lost)")
        lost = problem.unpredicted(x)
        if lost:
            raise IdentifyError(
                f"the model cannot predict the runs {lost} at the start of the fit (no rest pose near a hold, or a "
                "prediction that fails); check the holds' windows and the model files"
            )
        if data.motions or statics_result is None:
            robust_loss = _robust_loss(problem.data_size, ROBUST_SCALE)
            stages = [("linear", "linear")] + ([("robust", robust_loss)] if robust else [])
            result = _solve(problem, x, stages, progress, tangent)
        else:  # holds only: the statics' robust stage was this same problem's fit
            result = statics_result
        found = _posterior(problem, prior, result.x, result, robust or statics_result is result, started)
        kinked = _kinked_motions(problem, result.x)
        return dataclasses.replace(found, motion_jacobians=problem.jacobians, tangent_misfit=problem.misfit), kinked


def _kinked_motions(problem: Problem, x: np.ndarray) -> dict[str, str]:
    """{label: why} of the motions with state events at ``x`` whose markers are not differentiable there.

    Differentiable enough: central differences at the two KINK_STEPS agree to KINK_TOLERANCE along
    KINK_DIRECTIONS seeded directions in the prior's whitened coordinates (a cord slack for a while
    bends the markers little; seeded arm 0's slack cords: 9 %). Checked only where the events are.
    """
    from ..sensitivity.finite_differences import predict_many

    events = problem.state_events(x)
    kinked = [j for j, e in enumerate(events) if e]
    if not kinked:
        return {}
    directions = np.random.default_rng(0).standard_normal((KINK_DIRECTIONS, problem.r))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    thetas = [problem.theta(np.concatenate([x[: problem.r] + sign * h * d, x[problem.r :]]))
              for d in directions for h in KINK_STEPS for sign in (1.0, -1.0)]  # fmt: skip
    gap = dict.fromkeys(kinked, 0.0)
    for j in kinked:
        m = predict_many(problem.batch, problem.space, [(j, theta) for theta in thetas])
        if any(isinstance(v, str) for v in m):
            gap[j] = np.inf  # a step the model cannot predict: no derivative to trust
            continue
        for k in range(KINK_DIRECTIONS):
            at = 2 * len(KINK_STEPS) * k  # (direction, step, sign) order of thetas
            coarse, fine = ((m[at + 2 * i] - m[at + 2 * i + 1]) / (2 * h) for i, h in enumerate(KINK_STEPS))
            gap[j] = max(gap[j], float(np.linalg.norm(coarse - fine) / max(np.linalg.norm(fine), 1e-300)))
    return {problem.data.motions[j].label: f"{'; '.join(events[j])}, its markers' slopes {gap[j]:.0%} apart "
            f"between steps of {KINK_STEPS[0]:g} and {KINK_STEPS[1]:g} prior sigma"
            for j in kinked if gap[j] > KINK_TOLERANCE}  # fmt: skip


def _statics(arm: Arm, prior: Gaussian, data, x: np.ndarray, workers, progress, starts: int):
    """The holds alone: their rest poses (robust loss) from ``x``, after the one-step rounds if that stalls.

    Then, with ``starts`` > 1, a search over starts on the holds kept (:func:`_searched`),
    and every hold seen screened again at the deepest basin found. Returns (x, data, dropped,
    result, rests, searched), ``rests`` the rest poses found of the holds kept, ``searched``
    the starts' fields of :class:`Identification`. A hold with no rest pose near the one
    seen at the statics' optimum (the true arm rests elsewhere: past a stop, or it swung), or
    with a cord near slack there, is dropped from ``data`` and named in ``dropped``
    (:func:`_screened`); ``result`` is None when it was not fitted on the holds kept (the
    caller fits again).
    """
    statics = dataclasses.replace(data, motions=())
    result, held, found = _rest_poses(arm, prior, statics, x, workers, progress, direct=True)
    if result is None:  # stalled from the prior's mean: the one-step continuation first
        with Problem(arm, prior, statics, workers, one_step=True) as problem:  # defined far from the truth
            x = _one_step_rounds(problem, x, progress)
        result, held, found = _rest_poses(arm, prior, statics, x, workers, progress, direct=False)
    kept, dropped, rests = _screened(arm, prior, data, result, held, found)
    if starts == 1:
        return result.x, kept, dropped, None if dropped else result, rests, {}
    spread = _search_spread(result, data)
    result, searched = _searched(arm, prior, kept, (result.x, rests, spread), workers, progress, starts)
    if searched["start_kept"] == 0:  # the statics' basin, fitted on the holds kept (as _fit_runs would)
        return result.x, kept, dropped, result, rests, searched
    with Problem(arm, prior, statics, workers) as problem:  # every hold seen, at the draw's deeper basin
        held, _ = problem.predict(result.x)
        found = [h.q_start for h in problem.holds]
    screened, dropped, rests = _screened(arm, prior, data, result, held, found)
    fitted = [h.label for h in screened.holds] == [h.label for h in kept.holds]
    return result.x, screened, dropped, result if fitted else None, rests, searched


def _screened(arm: Arm, prior: Gaussian, data, result, held, found):
    """(data with the holds kept, why each other was dropped, the rest poses of those kept) at ``result.x``."""
    L = prior.factor()
    at = cast("Arm", prior.space.apply(arm, prior.space.clip(prior.mean + L @ result.x[: L.shape[1]])))
    far = [m is not None and bool(np.nanmax(np.abs(m - h.markers)) > FAR_REST) for h, m in zip(data.holds, held)]
    slack = [m is not None and not f and _near_kink(at, h, q) for h, m, f, q in zip(data.holds, held, far, found)]
    lost = [m is None or f or s for m, f, s in zip(held, far, slack)]
    kink = f"a cord within {KINK_STRETCH * 1e3:g} mm of slack"
    dropped = tuple(
        f"{h.label} ({'no rest pose near it' if m is None or f else kink})"
        for h, m, f, gone in zip(data.holds, held, far, lost) if gone
    )  # fmt: skip
    rests = [q for q, gone in zip(found, lost) if not gone]
    kept = tuple(h for h, gone in zip(data.holds, lost) if not gone)
    return (dataclasses.replace(data, holds=kept) if dropped else data), dropped, rests


def _searched(arm: Arm, prior: Gaussian, data, first, workers, progress, starts: int):
    """The holds fitted from the statics' optimum and from ``starts - 1`` seeded draws: the deepest.

    ``first``: (x, the holds' rest poses there, the draws' factor of :func:`_search_spread` or None: the
    prior's). Each start is fitted as :func:`_fit_runs`
    fits holds (plain least squares, then the robust loss; a far start's robust stage alone
    crawled: seeded arm 1, data RMS 5.8-17 sigma after its evaluations, where the same starts
    end at 0.77); a draw of the prior replaces theta's whitened part of x by DRAW_SPREAD N(0, I), the
    nuisances kept; with ``spread`` (the force sensors' rows as data) a draw is x + spread N(0, I), everything moved.
    The starts are jobs of a :class:`~pantomime.batch.Batch` of ``workers`` (one fit each).
    Returns (the result of the lowest robust cost, the statics' own unless a draw's is lower
    by more than DEEPER_BY; {start_costs, start_kept} for :class:`Identification`, with
    the search's least-squares evaluations).
    """
    from ..batch import Batch

    x, rests, spread = first
    rng = np.random.default_rng(START_SEED)
    if spread is None:  # draws of the prior, narrowed: theta's whitened part replaced, the nuisances kept
        draws = DRAW_SPREAD * rng.standard_normal((starts - 1, prior.factor().shape[1]))
        items = [(x, rests)] + [(np.concatenate([draw, x[draw.size :]]), None) for draw in draws]
    else:  # draws of the statics' Laplace Gaussian about their optimum
        items = [(x, rests)] + [(x + spread @ rng.standard_normal(x.size), None) for _ in range(starts - 1)]

    def done(count: int, total: int) -> None:
        if progress is not None:
            progress(f"holds fitted from {count} of {total} starts")

    statics = dataclasses.replace(data, motions=())
    with Batch(arm, min(workers or os.cpu_count() or 1, starts), context=(prior, statics)) as batch:
        ended = batch.map(_start_fit, items, done)
    costs = [float(result.cost) for result in ended]
    kept = int(np.argmin(costs)) if costs[0] - min(costs) > DEEPER_BY else 0
    evaluations = sum(int(result.nfev) for result in ended)
    return ended[kept], {"start_costs": tuple(costs), "start_kept": kept, "evaluations": evaluations}


def _search_spread(result, data) -> np.ndarray | None:
    """The factor of the search's draws about the statics' optimum, or None: the prior's own draws.

    With the force sensors' rows as data (``data.forces``) the prior is the documented defaults,
    whose draws are 3 mm per point off the lengths the rows pin: on seeded arm 9 every fit from
    one ended at a robust cost of 36 700-45 200 against the statics' 410. The draws are then the
    statics' Laplace Gaussian, (J^T J)^-1 at their optimum (the robust loss's Jacobian): wide
    where only the prior holds, as the geometry record's draws were, and narrow along the lengths.
    """
    if data.forces is None:
        return None
    return np.linalg.cholesky(np.linalg.inv(result.jac.T @ result.jac))


def _start_fit(arm: Arm, context, item):
    """A :class:`~pantomime.batch.Batch` job of :func:`_searched`: the holds' fit from one start ``item``.

    ``context``: (prior, the holds' data); ``item``: (x, rest poses to start Newton from, or
    None: from the poses seen).
    """
    from threadpoolctl import threadpool_limits

    prior, statics = context
    x, rests = item
    with threadpool_limits(limits=1, user_api="blas"), Problem(arm, prior, statics, 1) as problem:
        if rests is not None:
            _start_holds_at(problem, rests)
        loss = _robust_loss(problem.data_size, ROBUST_SCALE)
        return _solve(problem, x, [("linear", "linear"), ("robust", loss)], None)


def _start_holds_at(problem: Problem, rests) -> None:
    """Each hold's Newton from the rest pose the statics found (``rests``), not from the pose seen."""
    problem.holds = [Hold(h.lam, h.gravity, q, h.label) for h, q in zip(problem.holds, rests)]


def _near_kink(arm: Arm, hold, q) -> bool:
    """True when a cord of ``hold`` resting at ``q`` on ``arm`` is within KINK_STRETCH of slack."""
    from ..physics.statics import resting_cords

    return bool(np.any(np.abs(resting_cords(arm, q, hold.lam).stretch) < KINK_STRETCH))


def _rest_poses(arm: Arm, prior: Gaussian, statics, x: np.ndarray, workers, progress, direct: bool):
    """The holds' rest poses fitted from ``x`` with the robust loss: (result, markers held, rest poses).

    ``direct``: a first try from the prior's mean (a geometry fit's record puts it near the
    truth); (None, None, None) when some hold has no rest pose there or the fit ends above
    ``DIRECT_RMS`` sigma (stalled in a local minimum: the caller takes the one-step path).
    """
    with Problem(arm, prior, statics, workers) as problem:  # robust: a slipped hold is an outlier
        if direct and problem.unpredicted(x):
            return None, None, None
        result = _solve(problem, x, [("robust", _robust_loss(problem.data_size, ROBUST_SCALE))], progress)
        if direct and np.sqrt(np.mean(result.fun[: problem.data_size] ** 2)) > DIRECT_RMS:
            return None, None, None
        held, _ = problem.predict(result.x)
        return result, held, [h.q_start for h in problem.holds]


def _one_step_rounds(problem: Problem, x: np.ndarray, progress) -> np.ndarray:
    """The one-step statics (equation error) fitted with the stiffness held at the last round's theta.

    First a continuation: the data's sigmas inflated by each of ``CONTINUATION`` in turn (a
    nearly quadratic problem near the prior, whose optimum starts the next), then rounds at
    the stated noise. Each round's residual and Jacobian agree exactly (K fixed), so the
    solver converges; the rounds move K to the new theta until a round's final cost stops
    falling by ``ONE_STEP_GAIN``. Far from the truth moving K can make the next round worse (the seen
    poses are then far from any rest pose): the best round's x is returned.
    """
    for scale in CONTINUATION:  # the data's weight raised in steps: each optimum starts the next
        problem.noise_scale, problem.stiffness_theta = scale, problem.theta(x)
        x = _solve(problem, x, [("linear", "linear")], progress).x
    problem.noise_scale = 1.0
    best_cost, best_x = np.inf, x
    for _ in range(ONE_STEP_ROUNDS):
        problem.stiffness_theta = problem.theta(x)
        result = _solve(problem, x, [("linear", "linear")], progress)
        x = result.x
        if result.cost >= (1.0 - ONE_STEP_GAIN) * best_cost:
            break
        best_cost, best_x = result.cost, result.x
    return best_x


def _solve(problem: Problem, x: np.ndarray, stages, progress, tangent: bool = True):
    """``least_squares`` through the stages [(name, loss)] from ``x``; the last result.

    With motions (``tangent``), each stage fits them by their tangent at its start
    (:mod:`.tangent`: one Jacobian a stage, not one an iteration; a stage that ends where a
    motion cannot be predicted, or where the exact cost is higher than where it started, is
    fitted again with the exact Jacobian) and the holds exactly; where the last stage ends
    the motions are predicted, and while they left that tangent by more than
    ``TANGENT_MISFIT`` the stage runs again from a tangent there
    (:func:`_relinearized`). The posterior then takes the exact Jacobian at the optimum
    (:func:`_posterior`). Without ``tangent``: the exact Jacobian at every iteration.
    Each stage takes at most MAX_ITERATIONS evaluations, STATICS_ITERATIONS without motions.
    """
    cache: dict = {}
    evaluations = MAX_ITERATIONS if problem.motions else STATICS_ITERATIONS

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.residual(x)
        if progress is not None:
            r = cache[key][: problem.data_size]
            progress(f"evaluation {problem.evaluations}: data RMS {np.sqrt(np.mean(r**2)):.3g} sigma")
        return cache[key]

    def stage(x, loss, linear: bool = True):
        problem.linear = False
        if problem.motions and tangent and linear:
            problem.linearize(x)
        cache.clear()  # the model may have changed
        return least_squares(
            fun, x, jac=problem.jacobian, method="trf", loss=loss, x_scale=1.0, ftol=TOLERANCE, xtol=TOLERANCE,
            gtol=TOLERANCE, max_nfev=TANGENT_ITERATIONS if problem.linear else evaluations,
        )  # fmt: skip

    result = None
    try:
        for _, loss in stages:
            result = stage(x, loss)
            if problem.motions and tangent and _tangent_misled(problem, x, result.x, loss):
                result = stage(x, loss, linear=False)
            x = result.x
        if problem.motions and tangent:
            result = _relinearized(problem, result, lambda x: stage(x, stages[-1][1]), stages[-1][1])
    finally:
        problem.linear = False
    return result


def _tangent_misled(problem: Problem, start: np.ndarray, end: np.ndarray, loss) -> bool:
    """Whether a stage on the motions' tangent ended where a motion fails, or uphill of its start.

    Uphill in the exact cost (the motions predicted): the tangent held nowhere near where the
    stage went. Seeded arm 1's planned excitation, whose cords go slack and taut: its tangent
    stage ended at chi^2/dof 37.5, 2799 sigma off its tangent, where the exact fit from the
    same start ends at 1.5.
    """
    start_cost = _exact_cost(problem, start, loss)  # first: usually cached, the stage's tangent taken there
    if _motion_lost(problem, end):  # then end, whose prediction stays cached for what follows
        return True
    return _exact_cost(problem, end, loss) > (1.0 + TOLERANCE) * start_cost  # (not rounding)


def _motion_lost(problem: Problem, x: np.ndarray) -> bool:
    """Whether a motion cannot be predicted at ``x`` (its tangent cannot see that)."""
    problem.linear = False
    return any(m is None for m in problem.predict_motions(x))


def _relinearized(problem: Problem, result, rerun, loss):
    """The last stage run again from a tangent where it ended while the motions left it (TANGENT_MISFIT).

    A rerun is kept only when it lowers the exact cost: along the path points' slide (the
    full 3 mm problem) the stages stop by their evaluations, not converged, and a rerun then
    only moves along it (seeded arm 3: exact costs within 0.1 of each other, the tangent's
    error about as large); where the optimum is a point, the reruns converge on it.
    """
    problem.linear = False
    best = _exact_cost(problem, result.x, loss)
    for _ in range(TANGENT_ROUNDS):
        if problem.tangent_misfit(result.x) <= TANGENT_MISFIT:
            break
        misfit = problem.misfit
        candidate = rerun(result.x)  # linearized at result.x
        problem.linear = False
        if _motion_lost(problem, candidate.x):
            break  # the rerun ended where a motion fails: keep what was predicted
        cost = _exact_cost(problem, candidate.x, loss)
        if cost >= best:
            problem.misfit = misfit
            break
        best, result = cost, candidate
    else:  # every round kept its rerun: the misfit of the last, against the tangent it was fitted by
        problem.tangent_misfit(result.x)
    return result


def _identified_from(data) -> str:
    """The posterior's source line: the runs fitted, their manifest, the force sensors' rows."""
    runs = f"{len(data.holds)} holds, {len(data.motions)} motions"
    if data.manifest is not None:
        runs += f" of {data.manifest.path.name}"
    if data.forces is not None:
        runs += f", {data.forces.size} force-sensor rows of {data.forces.path.name}"
    return f"identified: {runs}"


def _exact_cost(problem: Problem, x: np.ndarray, loss) -> float:
    """The stage's cost at ``x`` with the motions predicted, not their tangent."""
    r = problem.residual(x)
    return 0.5 * float(r @ r) if loss == "linear" else 0.5 * float(np.sum(loss(r**2)[0]))


def _posterior(problem: Problem, prior: Gaussian, x, result, robust: bool, started: float) -> Identification:
    """The Laplace approximation at ``x`` (module docstring)."""
    nd = problem.data_size
    r_all = problem.residual(x)
    J = problem.jacobian(x)
    r = r_all[:nd]
    w = 1.0 / np.sqrt(1.0 + r**2 / ROBUST_SCALE**2) if robust else np.ones(nd)
    Jd = J[:nd]
    information = Jd.T @ (w[:, None] * Jd)
    P0 = np.linalg.inv(information + np.eye(problem.n))
    chi2 = float(np.sum(w * r**2))
    dof = max(1.0, nd - (problem.n - float(np.trace(P0))))  # data minus what the data determined
    birge = max(1.0, float(np.sqrt(chi2 / dof)))
    P = np.linalg.inv(information / birge**2 + np.eye(problem.n))
    L = problem.L
    cov = L @ P[: problem.r, : problem.r] @ L.T
    theta = problem.theta(x)
    sources = (*prior.sources, _identified_from(problem.data))
    posterior = Gaussian(prior.space, theta, 0.5 * (cov + cov.T), sources, "posterior of identify")
    return Identification(
        prior, posterior, x, P, information / birge**2, r, w, chi2, dof, birge, problem.nuisance(x),
        problem.evaluations, time.perf_counter() - started, str(getattr(result, "message", "")), problem.r,
    )  # fmt: skip
