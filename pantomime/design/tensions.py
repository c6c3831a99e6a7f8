"""Tension distribution: cord tensions that produce the required joint torques along a path.

At each sample k the twelve tensions f_k [N] must satisfy the torque balance
``A(q_k) f_k = tau_k`` (moment arms from the muscle layer's length Jacobians, four
equations), a floor ``f >= pretension`` (cords stay taut) and a ceiling (what each servo
can hold, stall torque over horn radius, and the tubing's safe elongation). The muscles
are redundant (12 tensions, 4 torques); the objective picks one solution:

- ``"min-tension"``: minimum sum of squared tensions, sample by sample;
- ``"min-tension-rate"``: Uno, Kawato and Suzuki's (1989) minimum torque change, applied
  to the tensions: minimum integral of the squared tension rate over the whole horizon
  (one sparse QP), plus ``RATE_REGULARISATION`` x the integral of the squared tensions
  (1 s^-2: a rate of 1 N/s weighs like 1 N, so a still hold takes the least tensions and
  a gesture does not carry more co-contraction than its smooth change needs).

Both are quadratic programmes over all samples at once (sparse), solved by Clarabel, an
interior-point solver, through qpsolvers. (ProxQP, tried first, needed minutes on the
horizon problem at the tolerance the torque balance needs; Clarabel 0.2 s.)

Stability: a cord tension through via points adds a *negative* geometric stiffness, so
the least tensions can hold a pose that is unstable open loop. With a stiffness margin mu
[N m/rad], each sample also requires ``K(f_k) >= mu I`` (:mod:`.stiffness`; K is affine in
f for a fixed tubing stiffness): a linear matrix inequality, so the problem becomes a
semidefinite programme over all samples, solved by Clarabel. Where no tensions reach the
margin (:func:`best_margin` per sample), the sample asks for the most it can reach and is
reported (:attr:`TensionPlan.unstable`). With a nonlinear tubing law the tubing stiffness k_j is
taken at the current tensions and the programme re-solved until the tensions settle
(at most ``MAX_LAW_ITERATIONS``): a documented fixed-point approximation.

Every solution is polished so the torque balance holds to rounding (the tests ask 1e-9 N m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from ..errors import DesignError
from .timeline import time_ranges

OBJECTIVES = ("min-tension", "min-tension-rate")
RATE_REGULARISATION = 1.0  # [1/s^2] a tension rate of 1 N/s weighs like 1 N of tension (gestures take ~1 s)
SOLVER_TOLERANCE = 1e-11  # [N, N m] primal and dual tolerance given to the solvers
BALANCE_TOLERANCE = 1e-9  # [N m] torque balance an accepted solution must meet after polishing
BOUND_SLACK = 1e-9  # [N] a tension this close to a bound counts as on it
MAX_LAW_ITERATIONS = 6  # fixed-point passes for a nonlinear tubing law
LAW_TOLERANCE = 1e-6  # [N] tensions that move less than this between passes have settled
#: [N m/rad, relative] an unreachable margin is asked this far inside what the sample can reach
#: (numerical room; the best margin is a single point of the feasible set): tried in turn until
#: the whole path's programme solves
MARGIN_BACKOFFS = (1e-3, 1e-2, 1e-1)
SQRT2 = np.sqrt(2.0)


@dataclass(frozen=True)
class TensionPlan:
    """Tensions along a path.

    Attributes:
        t: sample times [s], (N,).
        tension: f [N], (N, m).
        balance: largest |A f - tau| over the samples [N m].
        min_eigenvalue: smallest eigenvalue of the stiffness K(f) [N m/rad] per sample
            (NaN when stiffness was not part of the problem), (N,).
        unstable: samples where no tensions met the stiffness margin, (N,) bool.
        objective: the objective used.
    """

    t: np.ndarray
    tension: np.ndarray
    balance: float
    min_eigenvalue: np.ndarray
    unstable: np.ndarray
    objective: str


def _svec(M: np.ndarray) -> np.ndarray:
    """Clarabel's vectorisation of a symmetric matrix: upper triangle by columns, off-diagonals x sqrt 2."""
    n = M.shape[-1]
    rows, cols = np.triu_indices(n)
    order = np.lexsort((rows, cols))  # column-major over the upper triangle
    rows, cols = rows[order], cols[order]
    scale = np.where(rows == cols, 1.0, SQRT2)
    return M[..., rows, cols] * scale


def _infeasible(t, A, tau, lower, upper, names, bad: np.ndarray) -> DesignError:
    """The error for samples where no tensions within the bounds balance the torque."""
    from scipy.optimize import lsq_linear

    lines = []
    for k in np.flatnonzero(bad)[:4]:
        fit = lsq_linear(A[k], tau[k], bounds=(lower, upper))
        short = tau[k] - A[k] @ fit.x
        joint = int(np.argmax(np.abs(short)))
        axis = f"shoulder, about the t frame's {'xyz'[joint]} axis" if joint < 3 else "elbow"
        saturated = [names[j] for j in range(len(names)) if fit.x[j] >= upper[j] - 1e-6]
        at_floor = [names[j] for j in range(len(names)) if fit.x[j] <= lower[j] + 1e-6]
        lines.append(
            f"t = {t[k]:.2f} s: torque {joint} ({axis}) short by {short[joint]:+.3f} N m; "
            f"at their limit: {', '.join(saturated) or 'none'}; at the floor: {', '.join(at_floor) or 'none'}"
        )
    return DesignError(
        f"no tensions within [pretension, servo limit] produce the torques this motion needs at "
        f"t = {time_ranges(t, bad)} s (fix: a slower motion, a lower --pretension, or stronger servos):\n  "
        + "\n  ".join(lines),
        tuple(lines),
    )


def _feasible(A, tau, lower, upper) -> np.ndarray:
    """Per sample, whether some bounded tensions balance the torque (bounded least squares)."""
    from scipy.optimize import lsq_linear

    ok = np.empty(len(tau), dtype=bool)
    for k in range(len(tau)):
        fit = lsq_linear(A[k], tau[k], bounds=(lower, upper), tol=1e-12)
        ok[k] = np.max(np.abs(A[k] @ fit.x - tau[k])) < 1e-7
    return ok


def _polish(A: np.ndarray, tau: np.ndarray, f: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Remove the solver's residual in A f = tau with the least change of the tensions off their bounds."""
    f = np.clip(f, lower, upper)
    free = (f > lower + BOUND_SLACK) & (f < upper - BOUND_SLACK)
    if free.any():
        f = f.copy()
        f[free] += np.linalg.lstsq(A[:, free], tau - A @ f, rcond=None)[0]
    return f


def _objective(t: np.ndarray, m: int, objective: str) -> sparse.csc_matrix:
    """P of ``1/2 F' P F`` over the stacked tensions F = (f_0, ..., f_{N-1})."""
    n = t.size
    if objective == "min-tension" or n < 2:
        return sparse.identity(n * m, format="csc")
    dt = np.diff(t)
    D = sparse.diags([-1.0, 1.0], [0, 1], shape=(n - 1, n))  # f_{k+1} - f_k
    rate = D.T @ sparse.diags(1.0 / dt) @ D  # integral of (df/dt)^2 ~ sum (delta f)^2 / dt
    weights = np.concatenate([[dt[0] / 2], 0.5 * (dt[1:] + dt[:-1]), [dt[-1] / 2]])
    return sparse.kron(rate + RATE_REGULARISATION * sparse.diags(weights), sparse.identity(m), format="csc")


def _clarabel_settings():
    import clarabel

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = SOLVER_TOLERANCE
    settings.max_iter = 400
    return settings


def _solve_qp(P, A_blocks, tau, lower, upper) -> np.ndarray | None:
    """The tension QP over all samples (Clarabel through qpsolvers): F (N, m), None if infeasible."""
    import warnings

    from qpsolvers import solve_qp

    n, m = len(A_blocks), A_blocks[0].shape[1]
    with warnings.catch_warnings():  # an infeasible sample is diagnosed by the caller, not warned about
        warnings.simplefilter("ignore", UserWarning)
        x = solve_qp(
            P,
            np.zeros(n * m),
            A=sparse.block_diag(A_blocks, format="csc"),
            b=tau.reshape(-1),
            lb=np.tile(lower, n),
            ub=np.tile(upper, n),
            solver="clarabel",
            tol_gap_abs=SOLVER_TOLERANCE,
            tol_gap_rel=SOLVER_TOLERANCE,
            tol_feas=SOLVER_TOLERANCE,
        )
    return None if x is None else x.reshape(n, m)


def _conic(P, q, blocks, cones):
    """Clarabel on ``min 1/2 x'Px + q'x`` s.t. ``A x + s = b, s in cones``, blocks = [(A_i, b_i)].

    Returns (x, or None when unsolved; Clarabel's status).
    """
    import clarabel

    A = sparse.vstack([blk for blk, _ in blocks], format="csc")
    b = np.concatenate([rhs for _, rhs in blocks])
    solution = clarabel.DefaultSolver(sparse.csc_matrix(P), q, A, b, cones, _clarabel_settings()).solve()
    status = str(solution.status)  # Solved, AlmostSolved (to a looser tolerance; polished after), ...
    return (np.array(solution.x) if "Solved" in status else None), status


def _stiffness_rows(K0: np.ndarray, Kj: np.ndarray, margin: float):
    """PSD-cone rows of ``K0 + sum_j f_j Kj[j] - margin I >= 0``: (-svec(Kj) columns, svec(K0 - margin I))."""
    nv = K0.shape[0]
    return -np.column_stack([_svec(K) for K in Kj]), _svec(K0 - margin * np.eye(nv))


def best_margin(A, tau, lower, upper, K0, Kj) -> float:
    """Largest mu [N m/rad] such that bounded tensions with A f = tau have K(f) >= mu I (one sample)."""
    import clarabel

    nv, m = A.shape
    G, h = _stiffness_rows(K0, Kj, 0.0)
    mu_column = sparse.csc_matrix(_svec(np.eye(nv))[:, None])
    blocks = [
        (sparse.hstack([sparse.csc_matrix(A), sparse.csc_matrix((nv, 1))]), tau),
        (
            sparse.hstack([sparse.csc_matrix(np.vstack([-np.eye(m), np.eye(m)])), sparse.csc_matrix((2 * m, 1))]),
            np.concatenate([-lower, upper]),
        ),
        (sparse.hstack([sparse.csc_matrix(G), mu_column]), h),
    ]
    cones = [clarabel.ZeroConeT(nv), clarabel.NonnegativeConeT(2 * m), clarabel.PSDTriangleConeT(nv)]
    P = sparse.block_diag([1e-9 * sparse.identity(m), sparse.csc_matrix((1, 1))], format="csc")
    x, status = _conic(P, np.concatenate([np.zeros(m), [-1.0]]), blocks, cones)
    if x is None:
        raise DesignError(f"the stiffness programme failed at a sample the torque balance allows (Clarabel: {status})")
    return float(x[-1])


def _solve_stable(P, A_blocks, tau, lower, upper, K0s, Kjs, margins):
    """The tension programme with ``K_k(f_k) >= margins[k] I`` at every sample (Clarabel): (F (N, m) | None, status)."""
    import clarabel

    n, (nv, m) = len(A_blocks), A_blocks[0].shape
    eye = sparse.identity(m, format="csc")
    bounds = sparse.vstack([-eye, eye], format="csc")
    rows = [_stiffness_rows(K0s[k], Kjs[k], margins[k]) for k in range(n)]
    blocks = [
        (sparse.block_diag(A_blocks, format="csc"), tau.reshape(-1)),
        (sparse.block_diag([bounds] * n, format="csc"), np.tile(np.concatenate([-lower, upper]), n)),
        (
            sparse.block_diag([sparse.csc_matrix(G) for G, _ in rows], format="csc"),
            np.concatenate([h for _, h in rows]),
        ),
    ]
    cones = [clarabel.ZeroConeT(n * nv), clarabel.NonnegativeConeT(2 * m * n)] + [clarabel.PSDTriangleConeT(nv)] * n
    x, status = _conic(P, np.zeros(n * m), blocks, cones)
    return (None if x is None else x.reshape(n, m)), status


def distribute_tensions(
    t: np.ndarray,
    moment_arms: np.ndarray,
    torque: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    names: tuple[str, ...],
    objective: str = "min-tension",
    stiffness=None,
    margin: float | None = None,
    elastic_stiffness=None,
) -> TensionPlan:
    """Tensions [N] along a path (see the module docstring).

    Args:
        t: sample times [s] (N,); moment_arms: A (N, nv, m) [m]; torque: tau (N, nv) [N m].
        lower, upper: tension bounds [N] per muscle (m,).
        names: muscle names (for messages).
        objective: one of :data:`OBJECTIVES`.
        stiffness: per sample :class:`~.stiffness.StiffnessTerms` (needed with a margin).
        margin: stiffness margin mu [N m/rad]; None = no stability requirement.
        elastic_stiffness: ``f -> k`` [N] -> [N/m], per muscle (the tubing law's slope at the
            stretch that carries f); needed with a margin.

    Raises:
        DesignError: samples where no bounded tensions balance the torque (times, joint, muscles).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r} unknown: choose from {OBJECTIVES}")
    t, A, tau = np.asarray(t, dtype=float), np.asarray(moment_arms, dtype=float), np.asarray(torque, dtype=float)
    n, nv, m = A.shape
    P = _objective(t, m, objective)
    blocks = [A[k] for k in range(n)]
    f = _solve_qp(P, blocks, tau, lower, upper)
    if f is None:  # some sample has no bounded tensions: find which, and why
        ok = _feasible(A, tau, lower, upper)
        if not ok.all():
            raise _infeasible(t, A, tau, lower, upper, names, ~ok)
        raise DesignError("the tension QP found no solution although every sample is feasible (solver failure)")
    unstable = np.zeros(n, dtype=bool)
    if margin is not None:
        if stiffness is None or elastic_stiffness is None:
            raise ValueError("a stiffness margin needs the stiffness terms and the tubing law")
        f, unstable = _stabilise(P, A, tau, lower, upper, f, stiffness, margin, elastic_stiffness)
    f = np.array([_polish(A[k], tau[k], f[k], lower, upper) for k in range(n)])
    eig = np.full(n, np.nan)
    if stiffness is not None and elastic_stiffness is not None:
        eig = np.array([np.linalg.eigvalsh(s.matrix(fk, elastic_stiffness(fk))).min() for s, fk in zip(stiffness, f)])
    balance = float(np.max(np.abs(np.einsum("kij,kj->ki", A, f) - tau)))
    if balance > BALANCE_TOLERANCE:
        raise DesignError(f"the tension solution misses the torque balance by {balance:.2e} N m (solver tolerance)")
    return TensionPlan(t, f, balance, eig, unstable, objective)


def _stabilise(P, A, tau, lower, upper, f, stiffness, margin, elastic_stiffness):
    """Tensions with K(f) >= margin I where reachable (else the most stable), fixed point over the tubing slope."""
    n = len(A)
    blocks = [A[k] for k in range(n)]
    margins = np.full(n, float(margin))
    unstable = np.zeros(n, dtype=bool)
    for _ in range(MAX_LAW_ITERATIONS):
        k_el = np.array([elastic_stiffness(fk) for fk in f])
        # the tubing's part sum k_j a_j a_j^T does not grow with the tension (taut cords): it joins
        # gravity's in the constant term; only the geometric part is linear in f
        K0s = [s.gravity + s.elastic(k).sum(axis=0) for s, k in zip(stiffness, k_el)]
        Kjs = [s.geometric for s in stiffness]
        meets = np.array([np.linalg.eigvalsh(s.matrix(fk, k)).min() >= margin for s, fk, k in zip(stiffness, f, k_el)])
        # where the least tensions fall short: what can be reached there?
        reachable = {k: best_margin(A[k], tau[k], lower, upper, K0s[k], Kjs[k]) for k in np.flatnonzero(~meets)}
        for k, best in reachable.items():
            unstable[k] = best < margin
        for backoff in MARGIN_BACKOFFS:
            for k, best in reachable.items():
                margins[k] = min(margin, best - backoff * max(1.0, abs(best)))
            new, status = _solve_stable(P, blocks, tau, lower, upper, K0s, Kjs, margins)
            if new is not None:
                break
        if new is None:
            raise DesignError(
                f"the stiffness programme failed although every sample's margin is reachable (Clarabel: {status}, "
                f"margins backed off by up to {MARGIN_BACKOFFS[-1]:g} of the reachable): ask a smaller "
                "--stiffness-margin"
            )
        settled = np.max(np.abs(new - f)) < LAW_TOLERANCE
        f = new
        k_new = np.array([elastic_stiffness(fk) for fk in f])
        if settled or np.allclose(k_new, k_el, rtol=0.0, atol=1e-12):
            break
    return f, unstable


__all__ = ["OBJECTIVES", "TensionPlan", "best_margin", "distribute_tensions"]
