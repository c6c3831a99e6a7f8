"""Files of ``pantomime contraction-compare``: a printed table, CSV, Markdown and a plot."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def table_text(comparison) -> str:
    """The comparison as a fixed-width table: per row, the overall ratio and each muscle's."""
    names = comparison.muscle_names
    head = f"{'speed':>6} {'floor N':>8} {'overall':>8} " + " ".join(f"{n:>8}" for n in names)
    lines = [
        f"Degree of contraction (RMS tubing stretch), 1 g / 0 g, gesture '{comparison.gesture}', "
        f"objective {comparison.objective}, stiffness margin {comparison.stiffness_margin or 'none'}",
        head,
    ]
    for row in comparison.rows:
        if row.note:
            lines.append(f"{row.speed:6.2f} {row.floor:8.2f}  impossible: {row.note}")
            continue
        lines.append(
            f"{row.speed:6.2f} {row.floor:8.2f} {row.overall:8.2f} " + " ".join(f"{r:8.2f}" for r in row.ratio)
        )
    return "\n".join(lines + _band_lines(comparison))


BAND_COLUMNS = ("members_designed [-]", "overall_mean [-]", "overall_sd [-]", "overall_min [-]", "overall_max [-]")


def _band_lines(comparison) -> list[str]:
    """The overall ratio's spread over the drawn arms, a line per row (none without a band)."""
    band = comparison.band
    if band is None:
        return []
    lines = [
        "",
        f"Overall ratio on {band.members} arms drawn from the {band.label} (seed {band.seed}), "
        "each designed as the designer would: mean, sd, min-max",
    ]
    for row, (n, mean, sd, lo, hi) in zip(comparison.rows, band.summary(), strict=True):
        head = f"{row.speed:6.2f} {row.floor:8.2f}"
        if n == 0:
            lines.append(f"{head}  no drawn arm could be designed")
            continue
        spread = f"sd {sd:6.2f}" if n > 1 else "sd    n/a"
        lines.append(f"{head} {mean:8.2f} {spread}  range {lo:.2f}-{hi:.2f}  ({int(n)} of {band.members} designed)")
    return lines


def write_comparison(comparison, out_dir: Path) -> tuple[list[Path], str]:
    """Write ``contraction_compare.{csv,md,png}``; returns the files and the printed table."""
    from ..table import write_csv, write_text_atomic
    from .figures import plot_contractions

    out_dir.mkdir(parents=True, exist_ok=True)
    names = comparison.muscle_names
    header = ["speed [-]", "floor [N]", "overall_ratio [-]"]
    header += [f"{n}_rms_1g [m]" for n in names] + [f"{n}_rms_0g [m]" for n in names]
    header += [f"{n}_ratio [-]" for n in names]
    rows = [
        [
            f"{r.speed:g}",
            f"{r.floor:g}",
            f"{r.overall:.6g}",
            *(f"{x:.6g}" for x in np.concatenate([r.rms_1g, r.rms_0g, r.ratio])),
        ]
        for r in comparison.rows
    ]
    if comparison.band is not None:
        header += list(BAND_COLUMNS)
        for row, values in zip(rows, comparison.band.summary(), strict=True):
            row += [f"{v:.6g}" for v in values]
    comments = [
        "PANTOMIME contraction-compare: the seed's degree of contraction (muscle length minus its servo-set "
        "resting length = tubing stretch), RMS over the gesture, designed in 1 g (9.81 m/s^2) and 0 g",
        f"gesture: {comparison.gesture}; objective: {comparison.objective}; "
        f"stiffness margin: {comparison.stiffness_margin or 'none'}; NaN = that design was impossible",
    ]
    if comparison.band is not None:
        comments.append(
            f"band: the overall ratio on {comparison.band.members} arms drawn from the {comparison.band.label} "
            f"(seed {comparison.band.seed}), each designed: members designed, mean, sd, min, max"
        )
    csv_path = write_csv(out_dir / "contraction_compare.csv", header, rows, comments)
    png = plot_contractions(comparison, out_dir / "contraction_compare.png")
    table = table_text(comparison)
    md = write_text_atomic(
        out_dir / "contraction_compare.md",
        "# Muscle contractions in 1 g and 0 g\n\n```\n" + table + "\n```\n\n![ratio](contraction_compare.png)\n",
    )
    return [csv_path, md, png], table


__all__ = ["table_text", "write_comparison"]
