"""Long-axis inertia by bifilar suspension (the seed's missing equation (4)).

Method (``calibration/PROTOCOL.md``): the segment hangs with its long axis vertical
from a light horizontal cross-bar, the bar from two parallel vertical threads of length
L, a distance d apart, symmetric about the long axis. Twisted a few degrees and
released it oscillates about the long axis with period T. For a body of mass M hanging
from two threads (small twist, threads carrying M g / 2 each)::

    I = M g d^2 T^2 / (16 pi^2 L)                                          (4)

The bar (and clamp) is measured alone (mass m_0, period T_0, same threads), and the
segment's inertia about its own long axis is what remains::

    I_xx = g d^2 / (16 pi^2 L) ((m + m_0) T^2 - m_0 T_0^2)                 (4')

Why bifilar and not a torsion wire: it needs no reference body of known inertia and no
wire constant, only a ruler, a scale and a stopwatch; d and L are measured directly.
Keep the twist below about 10 deg (the equation is the small-angle limit) and
the long axis on the midline between the threads.
"""

from __future__ import annotations

import math

import numpy as np

from . import limits
from .errors import CalibrationDataError, CalibrationFitError
from .estimate import Estimate
from .pendulum import G_DEFAULT, G_SIGMA_DEFAULT, MIN_TRIALS
from .results import CalibrationResult, utc_now
from .stats import propagate, weighted_mean
from .table import check_param_range, read_table

CONFIGS = ("segment", "tare")


def bifilar_inertia(mass: float, g: float, d: float, period: float, length: float) -> float:
    """Equation (4): inertia [kg m^2] of mass [kg] on threads d [m] apart, L [m] long."""
    return mass * g * d**2 * period**2 / (16 * math.pi**2 * length)


def fit_torsion(path, plot: str | None = None) -> CalibrationResult:
    """Fit a bifilar CSV: rows ``config`` (segment|tare), ``period [s]``, ``period_sigma [s]``.

    Parameters in the file: link, mass [kg] (segment alone), tare_mass [kg] (bar and
    clamp), thread_separation [m], thread_length [m], optionally g [m/s^2].

    Returns:
        The result: I_xx (long axis, about the centre of mass) [kg m^2].
    """
    table = read_table(
        path,
        {"config": None, "period": "s", "period_sigma": "s"},
        optional={"trial": None},
        min_rows=2,
    )
    table.check_range(
        "period",
        *limits.PERIOD,
        "a period must be a positive time in seconds (check the sign and unit)",
    )
    table.check_range("period_sigma", 0.0, limits.PERIOD[1], "give a 1-sigma timing error > 0 s")
    table.check_choices("config", CONFIGS)
    link = str(table.param("link").value)
    mass = table.param("mass", "kg")
    tare = table.param("tare_mass", "kg")
    for p in (mass, tare):
        if float(p.value) <= 0:
            raise CalibrationDataError(
                f"{p.name} = {p.value:g} kg is not positive", table.path, p.line, fix="weigh it; give kilograms"
            )
        check_param_range(table, p, *limits.MASS, "give kilograms [kg]")
    d = table.param("thread_separation", "m")
    check_param_range(table, d, *limits.LENGTH, limits.CM_HINT)
    length = table.param("thread_length", "m")
    check_param_range(table, length, *limits.THREAD_LENGTH, limits.CM_HINT)
    g = table.param("g", "m/s^2", default=G_DEFAULT)
    check_param_range(table, g, *limits.GRAVITY, "give local g in [m/s^2]")
    g_sigma = g.sigma if g.line else G_SIGMA_DEFAULT

    means, subs = {}, {}
    for config in CONFIGS:
        sub = table.subset(table.columns["config"] == config)
        if len(sub) < MIN_TRIALS:
            raise CalibrationDataError(
                f"too few '{config}' trials: {len(sub)}",
                table.path,
                int(sub.lines[-1]) if len(sub) else None,
                fix=f"time at least {MIN_TRIALS} (10 recommended)",
            )
        means[config] = weighted_mean(sub.columns["period"], sub.columns["period_sigma"])
        subs[config] = sub
    x = np.array(
        [
            float(mass.value),
            float(tare.value),
            float(d.value),
            float(length.value),
            float(g.value),
            means["segment"].mean,
            means["tare"].mean,
        ]
    )
    cov = (
        np.diag(
            [
                mass.sigma,
                tare.sigma,
                d.sigma,
                length.sigma,
                g_sigma,
                means["segment"].sigma,
                means["tare"].sigma,
            ]
        )
        ** 2
    )

    def model(v):
        m, m0, dd, L, gg, T, T0 = v
        return np.array([bifilar_inertia(m + m0, gg, dd, T, L) - bifilar_inertia(m0, gg, dd, T0, L)])

    y, ycov = propagate(model, x, cov)
    inertia, sigma = float(y[0]), math.sqrt(float(ycov[0, 0]))
    if not inertia > 0:
        raise CalibrationFitError(
            f"{table.path}: the segment's long-axis inertia comes out {inertia:.3g} kg m^2: the "
            "loaded period is too short compared with the tare; check the masses and which rows "
            "are 'segment' and which 'tare'"
        )
    normalized = np.concatenate(
        [(subs[c].columns["period"] - means[c].mean) / subs[c].columns["period_sigma"] for c in CONFIGS]
    )
    estimates = {
        "I_xx": Estimate(inertia, sigma, "kg m^2"),
        "T_segment": Estimate(means["segment"].mean, means["segment"].sigma, "s"),
        "T_tare": Estimate(means["tare"].mean, means["tare"].sigma, "s"),
    }
    result = CalibrationResult(
        "torsion",
        str(table.path),
        utc_now(),
        estimates,
        (
            {
                "file": "urdf",
                "link": link,
                "field": "ixx",
                "value": inertia,
                "sigma": sigma,
                "unit": "kg m^2",
            },
        ),
        {
            "rms_normalized": float(np.sqrt(np.mean(normalized**2))),
            "max_abs_normalized": float(np.max(np.abs(normalized))),
            "birge_scale": {c: means[c].scale for c in CONFIGS},
        },
        (),
        {"link": link, "method": "bifilar suspension, equation (4')"},
    )
    if plot:
        from .plotting import new_figure, save_figure

        fig, axes = new_figure(size=(6, 4))
        ax = axes[0, 0]
        for i, c in enumerate(CONFIGS):
            s = subs[c]
            ax.errorbar(np.arange(len(s)), s.columns["period"], s.columns["period_sigma"], fmt="o", label=c)
            ax.axhspan(
                means[c].mean - means[c].sigma,
                means[c].mean + means[c].sigma,
                alpha=0.2,
                color=f"C{i}",
            )
        ax.set_xlabel("trial")
        ax.set_ylabel("bifilar period [s]")
        ax.set_title(f"bifilar: I_xx = {estimates['I_xx']}", fontsize=9)
        ax.legend()
        save_figure(fig, plot)
    return result
