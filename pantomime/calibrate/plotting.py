"""Figures of the calibration fits: the package's PNG helpers (:mod:`pantomime.plots`) in calibration's shape."""

from __future__ import annotations

from pathlib import Path


def new_figure(nrows: int = 1, ncols: int = 1, size=(7.0, 5.0)):
    """A (figure, axes) pair drawn off-screen (constrained layout, no pyplot)."""
    from ..plots import new_figure as figure

    fig = figure(*size)
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def save_figure(fig, path: str | Path) -> Path:
    """Save ``fig`` as PNG at ``path`` (parents created); returns the path."""
    from ..plots import save_png

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_png(fig, path)


def trials_with_mean(ax, x, values, sigmas, mean, label: str, colour: str) -> None:
    """Repeated measurements with error bars and their weighted mean +/- 1 sigma as a band."""
    ax.errorbar(x, values, sigmas, fmt="o", color=colour, label=label)
    ax.axhspan(mean.mean - mean.sigma, mean.mean + mean.sigma, alpha=0.2, color=colour)
