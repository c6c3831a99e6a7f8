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

A suspension light enough to neglect (threads tied to the segment itself, or a bar far
lighter than the segment) needs no tare: a file without ``tare`` rows and without
``tare_mass`` gives I_xx = (4) for the segment alone, and the result says the suspension
was neglected (its inertia, if any, is then counted in I_xx).

Why bifilar and not a torsion wire: it needs no reference body of known inertia and no
wire constant, only a ruler, a scale and a stopwatch; d and L are measured directly.
Keep the twist below about 10 deg (the equation is the small-angle limit) and
the long axis on the midline between the threads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import limits
from .errors import CalibrationDataError, CalibrationFitError
from .estimate import Estimate
from .pendulum import MIN_TRIALS
from .results import CalibrationResult, urdf_update, utc_now
from .stats import propagate, weighted_mean
from .table import Param, Table, check_param_range, local_gravity, mass_param, read_table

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
    table = _read(path)
    configs = _configs(table)
    setup = _setup(table, tared="tare" in configs)
    subs, means = _mean_periods(table, configs)
    inertia = _fit(table, setup, means)
    estimates = {"I_xx": inertia, "T_segment": Estimate(means["segment"].mean, means["segment"].sigma, "s")}
    notes: tuple[str, ...] = ("no tare measured: the suspension's own inertia is neglected (counted in I_xx if any)",)
    if setup.tare is not None:
        estimates["T_tare"] = Estimate(means["tare"].mean, means["tare"].sigma, "s")
        notes = ()
    result = CalibrationResult(
        "torsion",
        str(table.path),
        utc_now(),
        estimates,
        (urdf_update(setup.link, "ixx", inertia),),
        _residuals(subs, means),
        notes,
        {"link": setup.link, "method": "bifilar suspension, equation " + ("(4')" if setup.tare is not None else "(4)")},
    )
    if plot:
        _plot(subs, means, inertia, plot)
    return result


@dataclass(frozen=True)
class _Setup:
    """The measured parameters of one bifilar file, checked."""

    link: str
    mass: Param  # the segment alone [kg]
    tare: Param | None  # bar and clamp [kg]; None: a negligible suspension, no tare
    separation: Param  # thread separation d [m]
    length: Param  # thread length L [m]
    g: Param  # [m/s^2]
    g_sigma: float  # [m/s^2]


def _read(path) -> Table:
    """The period rows, each checked; the configs are 'segment' and 'tare'."""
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
    return table


def _configs(table: Table) -> tuple[str, ...]:
    """('segment', 'tare'), or ('segment',) for a negligible suspension (no tare rows, no tare_mass)."""
    has_rows = bool(np.any(table.columns["config"] == "tare"))
    has_mass = "tare_mass" in table.params
    if has_rows != has_mass:
        missing = "'tare' rows (the bar's periods)" if has_mass else "# param: tare_mass [kg]"
        raise CalibrationDataError(
            f"the tare is half given: {missing} missing",
            table.path,
            None,
            fix="time the bar alone and give its mass, or leave both out for a negligible suspension",
        )
    return CONFIGS if has_rows else ("segment",)


def _setup(table: Table, tared: bool = True) -> _Setup:
    """The ``# param:`` lines, each checked against its plausible range."""
    link = str(table.param("link").value)
    masses: list = []
    for name in ("mass", "tare_mass") if tared else ("mass",):
        p = mass_param(table, name, "it")
        check_param_range(table, p, *limits.MASS, "give kilograms [kg]")
        masses.append(p)
    d = table.param("thread_separation", "m")
    check_param_range(table, d, *limits.LENGTH, limits.CM_HINT)
    length = table.param("thread_length", "m")
    check_param_range(table, length, *limits.THREAD_LENGTH, limits.CM_HINT)
    g, g_sigma = local_gravity(table)
    return _Setup(link, masses[0], masses[1] if tared else None, d, length, g, g_sigma)


def _mean_periods(table: Table, configs=CONFIGS) -> tuple[dict[str, Table], dict]:
    """The rows and the weighted mean period of each config; refuses too few trials."""
    means, subs = {}, {}
    for config in configs:
        sub = table.subset(table.columns["config"] == config)
        sub.at_least(MIN_TRIALS, f"'{config}' trials", f"time at least {MIN_TRIALS} (10 recommended)")
        means[config] = weighted_mean(sub.columns["period"], sub.columns["period_sigma"])
        subs[config] = sub
    return subs, means


def _fit(table: Table, setup: _Setup, means) -> Estimate:
    """I_xx [kg m^2] by (4'), every uncertainty propagated; refuses a non-positive inertia."""
    tare = (float(setup.tare.value), setup.tare.sigma) if setup.tare is not None else (0.0, 0.0)
    T0 = (means["tare"].mean, means["tare"].sigma) if "tare" in means else (0.0, 0.0)  # no tare: no bar term
    params = (setup.mass, setup.separation, setup.length, setup.g)
    x = np.array(
        [float(setup.mass.value), tare[0]] + [float(p.value) for p in params[1:]] + [means["segment"].mean, T0[0]]
    )
    sigmas = [setup.mass.sigma, tare[1], setup.separation.sigma, setup.length.sigma]
    sigmas += [setup.g_sigma, means["segment"].sigma, T0[1]]
    cov = np.diag(sigmas) ** 2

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
    return Estimate(inertia, sigma, "kg m^2")


def _residuals(subs: dict[str, Table], means) -> dict:
    """Each trial against its config's mean, normalized by its sigma; Birge ratios."""
    normalized = np.concatenate(
        [(subs[c].columns["period"] - means[c].mean) / subs[c].columns["period_sigma"] for c in subs]
    )
    return {
        "rms_normalized": float(np.sqrt(np.mean(normalized**2))),
        "max_abs_normalized": float(np.max(np.abs(normalized))),
        "birge_scale": {c: means[c].scale for c in subs},
    }


def _plot(subs: dict[str, Table], means, inertia: Estimate, path) -> None:
    from .plotting import new_figure, save_figure, trials_with_mean

    fig, axes = new_figure(size=(6, 4))
    ax = axes[0, 0]
    for i, c in enumerate(subs):
        s = subs[c]
        trials_with_mean(ax, np.arange(len(s)), s.columns["period"], s.columns["period_sigma"], means[c], c, f"C{i}")
    ax.set_xlabel("trial")
    ax.set_ylabel("bifilar period [s]")
    ax.set_title(f"bifilar: I_xx = {inertia}", fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_figure(fig, path)
