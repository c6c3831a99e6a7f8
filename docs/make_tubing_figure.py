"""Draw docs/tubing.png, the bundled tubing force laws against the published points.

``python docs/make_tubing_figure.py``. Top: force [N] versus strain (elongation / rest
length) of every [tubing_curve.COLOUR] of urdf/muscles.toml with its 1-sigma band (its
covariance [E]), the manufacturer's F(100 %) and F(200 %) [S] (theraband.md, read back
from each curve's source; error bars: rounding to 0.1 lbf), and the secant law the arm
used before issue 12 (F = F(100 %) strain, dashed). Bottom: the slope dF/de of each
curve divided by that secant: the toe is about 4x stiffer at small strain, and the
linear range (beyond ~50 %) softer.
"""

import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this source tree's package and urdf/
from pantomime import load_arm  # noqa: E402

ROUNDING_SIGMA = 0.1 * 4.448 / np.sqrt(12)  # [N] chart values rounded to 0.1 lbf (uniform)
#: line colours of the tubing colours (the tubing's own, readable on white)
DRAW = {"tan": "tan", "yellow": "gold", "red": "tab:red", "green": "tab:green", "blue": "tab:blue"}
DRAW |= {"black": "black", "silver": "0.6", "gold": "darkgoldenrod"}
POINTS = re.compile(r"F\(100 %\) = ([0-9.]+) N, F\(200 %\) = ([0-9.]+) N")


def main():
    """Write docs/tubing.png."""
    curves = load_arm().muscle_file.curves
    e = np.linspace(0.0, 2.5, 400)
    fig, (ax, axs) = plt.subplots(2, 1, figsize=(7.5, 8.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for i, (colour, curve) in enumerate(curves.items()):
        c = DRAW.get(colour, f"C{i}")
        force, sigma = curve.force(e), curve.force_sigma(e)
        ax.fill_between(e, force - sigma, force + sigma, color=c, alpha=0.15, lw=0)
        ax.plot(e, force, color=c, lw=1.5, label=f"{colour}: toe law")
        f100, f200 = (float(x) for x in POINTS.search(curve.source).groups())
        ax.errorbar([1.0, 2.0], [f100, f200], ROUNDING_SIGMA, fmt="o", color=c, ms=5, mec="k")
        ax.plot(e, f100 * e, "--", color=c, lw=0.8)
        axs.plot(e[1:], curve.stiffness(e[1:]) / f100, color=c, lw=1.5, label=colour)
    ax.plot([], [], "ko", ms=5, label="published F(100 %), F(200 %) [S]")
    ax.plot([], [], "k--", lw=0.8, label="before issue 12: F = F(100 %) e")
    ax.axvline(0.5, color="0.5", lw=0.6, ls=":")
    ax.set_ylabel("force [N]")
    ax.set_title("Bundled Thera-Band tubing laws (urdf/muscles.toml), 1-sigma bands [E]", fontsize=10)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    axs.axhline(1.0, color="k", lw=0.6)
    axs.axvline(0.5, color="0.5", lw=0.6, ls=":")
    axs.set_yscale("log")
    axs.set_ylabel("slope / secant to 100 % [-]")
    axs.set_xlabel("strain = elongation / rest length [-]   (dotted: 50 %, linear beyond, Patterson 2001)")
    axs.legend(fontsize=7, ncol=5)
    fig.tight_layout()
    out = Path(__file__).resolve().parent / "tubing.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
