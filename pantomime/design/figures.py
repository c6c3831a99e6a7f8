"""Plots of a design: target against predicted hand, tensions, horn angles with the servo limits.

Every plot names the target and the gravity setting in its title; times in s, lengths in
mm, tensions in N, angles in rad; vectors in the inertial frame (x up, y right, z forward).
Drawn in the style of :mod:`pantomime.plots` (its figures, PNG writer and muscle colours).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plots import muscle_colour, new_figure, save_png


def _title(design) -> str:
    """The target, and the gravity unless the target's name already says it (a flight)."""
    label, gravity = design.target.label, design.gravity.label
    return label if gravity in label else f"{label}, gravity {gravity}"


def plot_hand(design, path: Path, spread=None) -> Path:
    """Target and predicted hand coordinates [mm] versus time, their distance, and the ensemble's spread.

    ``spread``: a :class:`~.report.Sensitivity` with its curves, drawn as the band predicted
    +/- one standard deviation per axis and as the 3-D spread in the bottom panel; None draws neither.
    """
    fig = new_figure(8, 9)
    axes = fig.subplots(4, 1, sharex=True)
    band = spread is not None and len(spread.t) > 0
    t = design.t
    target = design.target_hand * 1e3
    prediction = design.prediction
    for k, axis in enumerate("xyz"):
        ax = axes[k]
        ax.plot(t, target[:, k], color="0.2", lw=2.5, alpha=0.5, label="target")
        if prediction is not None:
            ax.plot(prediction.t, prediction.hand[:, k] * 1e3, color="C3", lw=1.0, label="predicted")
            if band:
                centre = np.interp(spread.t, prediction.t, prediction.hand[:, k]) * 1e3
                sigma = spread.sigma[:, k] * 1e3
                ax.fill_between(spread.t, centre - sigma, centre + sigma, color="C3",
                                alpha=0.15, lw=0, label=f"+/- 1 sigma over {spread.members} drawn arms")  # fmt: skip
        ax.set_ylabel(f"{axis}_i [mm]")
    axes[0].legend(loc="best", fontsize="small")
    if prediction is not None:
        distance = np.linalg.norm(prediction.hand - design.hand_at(prediction.t), axis=1) * 1e3
        axes[3].plot(prediction.t, distance, color="C3", label="predicted - target")
    if band:
        axes[3].plot(
            spread.t, np.linalg.norm(spread.sigma, axis=1) * 1e3, color="C0", label="ensemble spread (1 sigma, 3-D)"
        )
        axes[3].set_yscale("log")  # tracking errors of micrometres beside spreads of centimetres
        axes[3].legend(loc="best", fontsize="small")
    axes[3].set_ylabel("distance [mm]")
    axes[3].set_xlabel("t [s]")
    fig.suptitle(f"Hand, target vs predicted\n{_title(design)}", fontsize="medium")
    return save_png(fig, path)


def plot_tensions(design, path: Path) -> Path:
    """Planned cord tensions [N] versus time, with the floor."""
    fig = new_figure(9, 5)
    ax = fig.subplots()
    for j, name in enumerate(design.arm.muscle_names):
        ax.plot(design.t, design.tensions.tension[:, j], color=muscle_colour(j), label=name)
    ax.axhline(design.options.pretension, color="0.4", ls="--", lw=0.8, label="floor")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tension [N]")
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
    ax.set_title(f"Planned tensions ({design.options.objective})\n{_title(design)}", fontsize="medium")
    return save_png(fig, path)


def plot_servos(design, path: Path) -> Path:
    """Horn angles lambda_j(t) [rad] (commands dashed when they differ), each with its servo range."""
    names = design.arm.muscle_names
    fig = new_figure(11, 9)
    axes = fig.subplots(4, 3, sharex=True)
    for j, (ax, name) in enumerate(zip(axes.ravel(), names)):
        lo, hi = design.arm.muscle_file.muscles[j].servo.range
        ax.axhspan(lo, hi, color="0.92", zorder=0)
        ax.plot(design.t, design.servo.lam[:, j], color=muscle_colour(j))
        if not np.allclose(design.servo.command[:, j], design.servo.lam[:, j]):
            ax.plot(design.t, design.servo.command[:, j], color=muscle_colour(j), ls="--", lw=0.8)
        ax.set_title(name, fontsize="small")
        pad = 0.05 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("lambda [rad]")
    fig.suptitle(f"Servo horn angles (grey: servo range)\n{_title(design)}", fontsize="medium")
    return save_png(fig, path)


def plot_contractions(comparison, path: Path) -> Path:
    """1 g / 0 g degree-of-contraction ratio against speed: overall (thick) and per muscle, per floor."""
    from matplotlib.ticker import NullLocator

    floors = sorted({row.floor for row in comparison.rows}, reverse=True)
    fig = new_figure(4.2 * len(floors) + 1.2, 4.5)
    axes = fig.subplots(1, len(floors), sharey=True, squeeze=False)
    for ax, floor in zip(axes[0], floors):
        index = [i for i, row in enumerate(comparison.rows) if row.floor == floor]
        rows = [comparison.rows[i] for i in index]
        speeds = np.array([row.speed for row in rows])
        ratios = np.array([row.ratio for row in rows])
        for j, name in enumerate(comparison.muscle_names):
            ax.plot(speeds, ratios[:, j], color=muscle_colour(j), lw=0.8, marker=".", label=name)
        ax.plot(speeds, [row.overall for row in rows], color="0.35", ls="--", lw=2.5, marker="o", label="overall")
        if comparison.band is not None:  # the drawn arms' range of the overall ratio
            summary = comparison.band.summary()[index]
            ax.fill_between(speeds, summary[:, 3], summary[:, 4], color="0.35", alpha=0.15, lw=0,
                            label=f"overall, {comparison.band.members} drawn arms (min-max)")  # fmt: skip
        ax.axhline(10.0, color="0.5", ls=":", lw=1.0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        all_speeds = sorted({row.speed for row in comparison.rows})
        ax.set_xticks(all_speeds, [f"{v:g}" for v in all_speeds])  # plain labels: log ones overlap
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xlabel("speed [x nominal]")
        ax.set_title(f"floor {floor:g} N", fontsize="medium")
    axes[0, 0].set_ylabel("contraction 1 g / 0 g [-]")
    axes[0, -1].legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="small")
    fig.suptitle(
        f"Degree of contraction (RMS stretch), 1 g over 0 g: gesture '{comparison.gesture}' "
        f"({comparison.objective}); dotted: 10x",
        fontsize="medium",
    )
    return save_png(fig, path)


__all__ = ["plot_contractions", "plot_hand", "plot_servos", "plot_tensions"]
