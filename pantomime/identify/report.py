"""The identifiability report: what the data determined, what only the prior did, and a held-out check.

In the whitened coordinates xi of the fit (the prior is xi ~ N(0, I)), the data's
information H (:class:`~.fit.Identification`) has eigenvalues s_k^2 (the singular
values squared of the data's whitened Jacobian): a direction with ``s_k^2 >
DETERMINED`` is known better from the data than from the prior (its posterior variance
``1 / (1 + s_k^2)`` below half the prior's), one below it only from the prior. Each
direction is named by the parameters that load on it most (in prior sigmas). A
parameter is called determined when its posterior sigma is below
``DETERMINED_SHRINK`` x its prior sigma. Held-out runs (role 'validate') are predicted
on the prior's mean and on the posterior's, and their hand error against the
observation is reported: validation, not fit.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm

DETERMINED = 1.0  # [-] information eigenvalue (in prior units) above which the data dominate the prior
DETERMINED_SHRINK = 0.5  # [-] posterior / prior sigma below which a parameter counts as determined
TOP = 3  # parameters named per direction


def directions(identification) -> list[dict]:
    """Each eigen-direction of the data's information on theta: singular value, determined, top parameters."""
    r = identification.r
    H = identification.information[:r, :r]
    w, V = np.linalg.eigh(0.5 * (H + H.T))
    L = identification.prior.factor()
    sigma = np.where(identification.prior.sigma > 0, identification.prior.sigma, 1.0)
    names = identification.prior.space.names
    out = []
    for k in np.argsort(w)[::-1]:
        loading = (L @ V[:, k]) / sigma  # the direction in theta, in prior sigmas of each parameter
        top = np.argsort(np.abs(loading))[::-1][:TOP]
        out.append({"singular_value": float(np.sqrt(max(w[k], 0.0))), "determined": bool(w[k] > DETERMINED),
                    "parameters": [f"{loading[i]:+.2f} {names[i]}" for i in top]})  # fmt: skip
    return out


def determined(identification) -> np.ndarray:
    """(n,) True where the posterior sigma is below DETERMINED_SHRINK x the prior's."""
    prior, post = identification.prior.sigma, identification.posterior.sigma
    return (prior > 0) & (post < DETERMINED_SHRINK * prior)


def held_out(arm: Arm, identification, data) -> list[dict]:
    """Hand RMS error [m] of each validation motion against its observation, on the prior's and posterior's arm."""
    from ..sensitivity.motion import Motion, predict_markers

    out = []
    for m in data.of_role("validate").motions:
        motion = Motion(m.instructions, m.gravity, m.t, m.servo, start=m.q_start, label=m.label)
        row = {"run": m.label}
        for label, belief in (("prior", identification.prior), ("posterior", identification.posterior)):
            hand = predict_markers(belief.space.apply(arm, belief.mean), motion)[:, 0]
            err = np.linalg.norm(hand - m.markers[:, 0], axis=1)
            row[f"{label}_rms_m"] = float(np.sqrt(np.nanmean(err**2)))
        out.append(row)
    return out


def report(arm: Arm, identification, data) -> dict:
    """The report as JSON-ready numbers (module docstring)."""
    det = determined(identification)
    names = identification.prior.space.names
    return {
        "chi2": identification.chi2, "dof": identification.dof, "birge": identification.birge,
        "converged": identification.converged,
        "evaluations": identification.evaluations, "wall_time_s": identification.wall_time,
        "directions": directions(identification),
        "determined": [n for n, d in zip(names, det) if d],
        "prior_only": [n for n, d in zip(names, det) if not d],
        "held_out": held_out(arm, identification, data),
        "holds_fitted": len(identification.data.holds) if identification.data is not None else None,
        "dropped": list(identification.dropped),  # runs the fit left out, each with why
        "starts": {  # the holds' fits from each start (the statics' own first), the lowest kept
            "robust_costs": list(identification.start_costs), "kept": identification.start_kept,
        },
        "band": identification.posterior.label,  # the Laplace Gaussian, or its randomize-then-optimize draws
        "posterior_draws": identification.posterior.sample_count,
        "notes": list(data.notes),
    }  # fmt: skip


def residual_plot(path: str | Path, identification, data) -> Path:
    """Normalized data residuals [sigma] per run at the optimum (one panel), the robust weights' scale marked.

    The runs are those fitted (``identification.data``: the holds the fit dropped left out,
    their residuals are not in it); ``data``'s 'fit' runs if it has none.
    """
    from ..plots import new_figure, save_png

    fig = new_figure(9.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    r = identification.residual
    fitted = identification.data if identification.data is not None else data.of_role("fit")
    start = 0
    for label, size in _run_sizes(fitted):
        ax.plot(np.arange(start, start + size), r[start : start + size], ".", ms=2, label=label)
        start += size
    ax.axhline(3.0, color="grey", lw=0.5)
    ax.axhline(-3.0, color="grey", lw=0.5)
    ax.set_xlabel("data value (runs in manifest order)")
    ax.set_ylabel("residual [sigma]")
    ax.legend(fontsize=6, ncol=4)
    return save_png(fig, path)


def _run_sizes(data) -> list[tuple[str, int]]:
    """(run name, number of values seen) in the fit's order: holds grouped by run, then motions."""
    sizes: dict[str, int] = {}
    for h in data.holds:
        run = h.label.split("[")[0]
        sizes[run] = sizes.get(run, 0) + int(np.isfinite(h.markers).sum())
    for m in data.motions:
        sizes[m.label] = int(np.isfinite(m.markers).sum())
    if data.forces is not None:  # the force sensors' rows come after the markers'
        sizes[f"force sensors ({data.forces.path.name})"] = data.forces.size
    return list(sizes.items())
