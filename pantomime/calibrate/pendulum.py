"""Transverse inertias (and centre of mass) of a segment swung as a physical pendulum.

Seed equation (3): P = 2 pi sqrt(I_p / (m g h)), with I_p about the pivot. With the
parallel-axis theorem I_p = I_c + m h^2 the inertia about the centre of mass is::

    I_c = m (g T0^2 h / (4 pi^2) - h^2)

T0 is the small-amplitude period; a period timed at amplitude theta0 [rad] is corrected
with the series T = T0 (1 + theta0^2/16 + 11 theta0^4/3072 + 173 theta0^6/737280).

Two pivots A and B a known distance d apart on the long axis, with the centre of mass
between them (a reversible pendulum), give the centre of mass as well. With
a = g T_A^2 / (4 pi^2) and b = g T_B^2 / (4 pi^2) (both equal I_c / (m h) + h)::

    h_A = d (d - b) / (2 d - a - b),    I_c = m (a h_A - h_A^2)

Swings about the link's y and z axes give I_yy and I_zz. Input: a CSV of timed periods
or of raw angle-versus-time records (``calibration/PROTOCOL.md``); every uncertainty
(periods, mass, distances, g) is propagated linearly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from . import limits
from .errors import CalibrationDataError, CalibrationFitError
from .estimate import Estimate
from .results import CalibrationResult, urdf_update, utc_now
from .stats import birge, propagate, weighted_mean
from .table import Param, Table, check_param_range, local_gravity, mass_param, read_table

MIN_TRIALS = 3  # per axis and pivot: fewer cannot show the scatter
MIN_SAMPLES = 20  # per raw record
MIN_CYCLES = 2.0  # a raw record must span at least this many periods
AXES = ("y", "z")
PIVOTS = ("A", "B")


def amplitude_factor(theta0: np.ndarray | float) -> np.ndarray | float:
    """T / T0 of a simple or physical pendulum at amplitude ``theta0`` [rad]."""
    t2 = np.asarray(theta0, dtype=float) ** 2
    return 1.0 + t2 / 16.0 + 11.0 * t2**2 / 3072.0 + 173.0 * t2**3 / 737280.0


@dataclass(frozen=True)
class SineFit:
    """Damped-sine fit of one angle record.

    Attributes:
        period: small-amplitude, undamped period T0 [s] (both corrections applied).
        sigma: its 1-sigma uncertainty [s].
        amplitude: effective amplitude over the record [rad].
        damping: decay rate gamma [1/s].
        params: (A [rad], gamma [1/s], omega [rad/s], phase [rad], offset [rad]).
        residuals: data - fit [rad].
    """

    period: float
    sigma: float
    amplitude: float
    damping: float
    params: np.ndarray
    residuals: np.ndarray


def _sine(p, t):
    return p[0] * np.exp(-p[1] * t) * np.sin(p[2] * t + p[3]) + p[4]


def fit_sine_period(t: np.ndarray, theta: np.ndarray, angle_sigma: float | None, where: str = "record") -> SineFit:
    """Least-squares fit of theta(t) = A exp(-gamma t) sin(omega t + phi) + c.

    Args:
        t: sample times [s].
        theta: angles [rad].
        angle_sigma: stated 1-sigma angle noise [rad]; None: from the residuals.
        where: file and lines, for error messages.

    Raises:
        CalibrationFitError: the fit did not converge or is not a swing.
    """
    t = np.asarray(t, float) - float(t[0])
    theta = np.asarray(theta, float)
    n = len(t)
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        raise CalibrationFitError(f"{where}: times are not increasing; sort the record by time")
    centred = theta - theta.mean()
    nfft = 16 * n
    spectrum = np.abs(np.fft.rfft(centred * np.hanning(n), nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    f0 = float(freqs[1 + np.argmax(spectrum[1:])])
    amp0 = float(np.sqrt(2) * centred.std())
    omega0 = 2 * np.pi * f0
    phase0 = math.atan2(float(np.sum(centred * np.cos(omega0 * t))), float(np.sum(centred * np.sin(omega0 * t))))
    p0 = np.array([amp0, 0.01, omega0, phase0, float(theta.mean())])
    scale = np.array([max(amp0, 1e-3), 0.1, omega0, 1.0, max(amp0, 1e-3)])
    w = 1.0 / (angle_sigma if angle_sigma else 1.0)
    try:
        fit = least_squares(lambda p: (_sine(p, t) - theta) * w, p0, x_scale=scale, method="lm", max_nfev=2000)
    except (ValueError, np.linalg.LinAlgError) as e:
        raise CalibrationFitError(f"{where}: the sine fit failed ({e})") from e
    p = fit.x
    res = theta - _sine(p, t)
    if (
        not fit.success
        or not np.all(np.isfinite(p))
        or abs(p[0]) < 1e-4
        or not 0.5 * omega0 < p[2] < 2 * omega0
        or res.std() > 0.3 * abs(p[0])
    ):
        raise CalibrationFitError(
            f"{where}: the sine fit did not converge to a swing (status {fit.status}, "
            f"residual rms {res.std():.3g} rad vs amplitude {abs(p[0]):.3g} rad); check that "
            "the record is one free swing of at least two periods, sampled at >= 20 Hz"
        )
    dof = n - 5
    jac = fit.jac / w
    if angle_sigma:
        cov = np.linalg.pinv(jac.T @ jac) * angle_sigma**2 * birge(float(np.sum((res / angle_sigma) ** 2)), dof) ** 2
    else:
        cov = np.linalg.pinv(jac.T @ jac) * float(np.sum(res**2)) / dof
    amp, gamma, omega = abs(p[0]), p[1], p[2]
    omega_undamped = math.sqrt(omega**2 + gamma**2)
    amp_eff = amp * math.sqrt(float(np.mean(np.exp(-2 * gamma * t))))
    factor = float(amplitude_factor(amp_eff))
    period = 2 * np.pi / omega_undamped / factor
    sigma = 2 * np.pi * math.sqrt(cov[2, 2]) / omega_undamped**2 / factor
    return SineFit(period, sigma, amp_eff, gamma, p, res)


@dataclass(frozen=True)
class _Group:
    axis: str
    pivot: str
    periods: np.ndarray  # small-amplitude periods per trial [s]
    sigmas: np.ndarray  # [s]
    lines: np.ndarray  # first file line of each trial
    records: tuple = ()  # (t, theta, SineFit) per trial, raw mode only


def _axis_pivot_groups(table: Table):
    """(axis, pivot, row mask) of every axis and pivot pair the table has rows for, in a fixed order."""
    for axis in AXES:
        for pivot in PIVOTS:
            mask = (table.columns["axis"] == axis) & (table.columns["pivot"] == pivot)
            if np.any(mask):
                yield axis, pivot, mask


def _groups_from_periods(table: Table) -> list[_Group]:
    table.check_range(
        "period",
        *limits.PERIOD,
        "a period must be a positive time in seconds (check the sign and unit)",
    )
    table.check_range(
        "period_sigma",
        0.0,
        limits.PERIOD[1],
        "give each period's 1-sigma timing uncertainty in seconds (> 0)",
    )
    amp = table.columns.get("amplitude")
    if amp is not None:
        table.check_range("amplitude", *limits.AMPLITUDE, limits.DEG_HINT, low_inclusive=True)
    groups = []
    for axis, pivot, mask in _axis_pivot_groups(table):
        sub = table.subset(mask)
        sub.at_least(
            MIN_TRIALS, f"trials for axis {axis}, pivot {pivot}", f"time at least {MIN_TRIALS} swings (10 recommended)"
        )
        factor = amplitude_factor(sub.columns["amplitude"]) if amp is not None else 1.0
        groups.append(
            _Group(
                axis,
                pivot,
                sub.columns["period"] / factor,
                sub.columns["period_sigma"] / factor,
                sub.lines,
            )
        )
    return groups


def _groups_from_records(table: Table) -> list[_Group]:
    sigma_p = table.params.get("angle_sigma")
    angle_sigma = float(table.param("angle_sigma", "rad").value) if sigma_p else None
    table.check_range("angle", -limits.AMPLITUDE[1], limits.AMPLITUDE[1], limits.DEG_HINT, low_inclusive=True)
    trial = table.columns.get("trial", np.array(["1"] * len(table), dtype=object))
    groups = []
    for axis, pivot, mask in _axis_pivot_groups(table):
        periods, sigmas, lines, records = [], [], [], []
        for name in dict.fromkeys(trial[mask]):
            sub = table.subset(mask & (trial == name))
            where = f"{table.path}, lines {sub.lines[0]}-{sub.lines[-1]}"
            sub.at_least(
                MIN_SAMPLES,
                f"samples in record {axis}/{pivot}/{name}",
                f"record at least {MIN_SAMPLES} samples over >= {MIN_CYCLES:g} periods",
            )
            t, theta = sub.columns["time"], sub.columns["angle"]
            fit = fit_sine_period(t, theta, angle_sigma, where)
            if t[-1] - t[0] < MIN_CYCLES * fit.period:
                raise CalibrationDataError(
                    f"record {axis}/{pivot}/{name} spans {t[-1] - t[0]:.3g} s, "
                    f"less than {MIN_CYCLES:g} periods of {fit.period:.3g} s",
                    table.path,
                    int(sub.lines[-1]),
                    fix="record longer",
                )
            periods.append(fit.period)
            sigmas.append(fit.sigma)
            lines.append(int(sub.lines[0]))
            records.append((t, theta, fit))
        groups.append(
            _Group(
                axis,
                pivot,
                np.array(periods),
                np.array(sigmas),
                np.array(lines),
                tuple(records),
            )
        )
    return groups


def fit_pendulum(path, plot: str | None = None) -> CalibrationResult:
    """Fit a pendulum CSV (periods or raw records); optionally write a PNG plot.

    Args:
        path: the CSV (``calibration/PROTOCOL.md``, section Pendulum).
        plot: PNG path, or None for no plot.

    Returns:
        The result: I_yy, I_zz about the centre of mass [kg m^2] (the axes swung),
        mass [kg], centre of mass x [m] (two pivots, or one pivot with pivot_A_x).
    """
    table, raw = _read(path)
    setup = _setup(table)
    groups = _groups_from_records(table) if raw else _groups_from_periods(table)
    means, axes = _mean_periods(table, groups, setup.two)
    keys = [(a, p) for a in axes for p in (PIVOTS if setup.two else ("A",))]
    y, ycov = _fit(table, setup, means, axes, keys)
    estimates, updates, notes = _inertia_results(table, setup, axes, y, ycov)
    notes += _outlier_notes(groups, means)
    estimates.update({f"T0_{k[0]}_{k[1]}": Estimate(means[k].mean, means[k].sigma, "s") for k in keys})
    result = CalibrationResult(
        "pendulum",
        str(table.path),
        utc_now(),
        estimates,
        tuple(updates),
        _residuals(groups, means),
        tuple(notes),
        {"link": setup.link, "mode": "raw records" if raw else "periods", "two_pivots": setup.two},
    )
    if plot:
        _plot(groups, means, result, plot)
    return result


# ---------------------------------------------------------------------- parse
def _read(path) -> tuple[Table, bool]:
    """The table (periods, or raw records when it has a time column) and whether it is raw."""
    text_cols = {"axis": None, "pivot": None}
    probe = read_table(
        path,
        text_cols,
        optional={
            "time": "s",
            "angle": "rad",
            "trial": None,
            "period": "s",
            "period_sigma": "s",
            "amplitude": "rad",
        },
    )
    raw = probe.has("time")
    if raw:
        table = read_table(
            path,
            {**text_cols, "time": "s", "angle": "rad"},
            optional={"trial": None},
            min_rows=MIN_SAMPLES,
        )
    else:
        table = read_table(
            path,
            {**text_cols, "period": "s", "period_sigma": "s"},
            optional={"trial": None, "amplitude": "rad"},
            min_rows=MIN_TRIALS,
        )
    table.check_choices("axis", AXES)
    table.check_choices("pivot", PIVOTS)
    return table, raw


# ---------------------------------------------------------------------- validate
@dataclass(frozen=True)
class _Setup:
    """The measured parameters of one pendulum file, checked."""

    link: str
    mass: Param  # [kg]
    segment: Param  # segment_length [m]
    g: Param  # [m/s^2]
    g_sigma: float  # [m/s^2]
    distance: Param  # pivot_separation (two pivots) or com_distance [m]
    two: bool  # two pivots (a reversible pendulum)


def _setup(table: Table) -> _Setup:
    """The ``# param:`` lines, each checked against its plausible range."""
    link = str(table.param("link").value)
    mass = mass_param(table, "mass", "the segment")
    check_param_range(table, mass, *limits.MASS, "give kilograms [kg] (grams are 1000x larger)")
    seg = table.param("segment_length", "m")
    check_param_range(table, seg, *limits.LENGTH, limits.CM_HINT)
    g, g_sigma = local_gravity(table)
    two = "pivot_separation" in table.params
    dist = table.param("pivot_separation" if two else "com_distance", "m")
    check_param_range(table, dist, *limits.LENGTH, limits.CM_HINT)
    if float(dist.value) > float(seg.value):
        raise CalibrationDataError(
            f"{dist.name} = {dist.value:g} m is larger than the segment ({seg.value:g} m)",
            table.path,
            dist.line,
            fix="measure the pivot distance on the segment itself, in metres",
        )
    return _Setup(link, mass, seg, g, g_sigma, dist, two)


def _mean_periods(table: Table, groups: list[_Group], two: bool):
    """Weighted mean period of each axis and pivot, and the axes swung; refuses a missing pivot."""
    by_key = {(gr.axis, gr.pivot): gr for gr in groups}
    axes = [a for a in AXES if (a, "A") in by_key]
    if not axes:
        raise CalibrationDataError(
            "no swings about pivot A", table.path, None, fix="swing from pivot A about axis y and/or z"
        )
    if two:
        missing = [a for a in axes if (a, "B") not in by_key]
        if missing:
            raise CalibrationDataError(
                f"pivot_separation given but no pivot-B swings about {missing}",
                table.path,
                None,
                fix="swing from both pivots about each axis, or give com_distance instead",
            )
    return {key: weighted_mean(gr.periods, gr.sigmas) for key, gr in by_key.items()}, axes


# ---------------------------------------------------------------------- fit
def _fit(table: Table, setup: _Setup, means, axes: list[str], keys: list[tuple[str, str]]):
    """(I_c, h_A) per axis and their covariance, propagated from mass, distance, g and the mean periods."""
    x = np.array([float(setup.mass.value), float(setup.distance.value), float(setup.g.value)])
    x = np.concatenate([x, [means[k].mean for k in keys]])
    cov = np.diag([setup.mass.sigma, setup.distance.sigma, setup.g_sigma] + [means[k].sigma for k in keys]) ** 2
    four_pi2 = 4 * np.pi**2

    def model(v):
        m, d, gg = v[:3]
        periods = dict(zip(keys, v[3:], strict=True))
        out = []
        for a in axes:
            A = gg * periods[(a, "A")] ** 2 / four_pi2
            if setup.two:
                B = gg * periods[(a, "B")] ** 2 / four_pi2
                h = d * (d - B) / (2 * d - A - B)
            else:
                h = d
            out += [m * (A * h - h * h), h]
        return np.array(out)

    if setup.two:
        for a in axes:
            A = x[2] * means[(a, "A")].mean ** 2 / four_pi2
            B = x[2] * means[(a, "B")].mean ** 2 / four_pi2
            denom = 2 * x[1] - A - B
            if abs(denom) < 1e-3 * x[1]:
                raise CalibrationFitError(
                    f"{table.path}: axis {a}: pivots A and B give the same period, so the centre "
                    "of mass is not determined; move one pivot closer to the centre of mass"
                )
    return propagate(model, x, cov)


# ---------------------------------------------------------------------- result
def _inertia_results(table: Table, setup: _Setup, axes: list[str], y: np.ndarray, ycov: np.ndarray):
    """Estimates, URDF updates and notes: the mass, each axis' inertia, the centre of mass if located."""
    mass = Estimate(float(setup.mass.value), setup.mass.sigma, "kg")
    estimates, updates = {"mass": mass}, [urdf_update(setup.link, "mass", mass)]
    hs, hcov_idx = [], []
    for i, a in enumerate(axes):
        inertia, h = y[2 * i], y[2 * i + 1]
        si, sh = math.sqrt(ycov[2 * i, 2 * i]), math.sqrt(ycov[2 * i + 1, 2 * i + 1])
        if not inertia > 0:
            raise CalibrationFitError(
                f"{table.path}: axis {a}: the inertia about the centre of mass comes out "
                f"{inertia:.3g} kg m^2 (not positive): the period is too short for this mass "
                "and pivot distance; check the distance (metres) and the periods (seconds)"
            )
        if not 0 < h <= float(setup.segment.value):
            raise CalibrationFitError(
                f"{table.path}: axis {a}: the centre of mass comes out {h:.3g} m from pivot A, "
                f"outside the segment (0, {setup.segment.value:g}] m; check which pivot is A and the periods"
            )
        estimates[f"I_{a}{a}"] = Estimate(float(inertia), si, "kg m^2")
        estimates[f"h_A_{a}"] = Estimate(float(h), sh, "m")
        updates.append(urdf_update(setup.link, f"i{a}{a}", estimates[f"I_{a}{a}"]))
        hs.append(h)
        hcov_idx.append(2 * i + 1)
    if "pivot_A_x" not in table.params:
        return estimates, updates, ["no pivot_A_x parameter: the centre of mass is not written to the URDF"]
    com = _centre_of_mass(table, setup.two, np.array(hs), ycov[np.ix_(hcov_idx, hcov_idx)])
    estimates["com_x"] = com
    updates.append(urdf_update(setup.link, "com_x", com))
    return estimates, updates, []


def _centre_of_mass(table: Table, two: bool, hs: np.ndarray, C: np.ndarray) -> Estimate:
    """The centre of mass' x [m]: pivot A's x plus h_A (the axes' h_A combined by their covariance)."""
    xa = table.param("pivot_A_x", "m")
    if abs(float(xa.value)) > limits.LENGTH[1]:
        raise CalibrationDataError(
            f"pivot_A_x = {xa.value:g} m is implausible", table.path, xa.line, fix=limits.CM_HINT
        )
    ones = np.ones(len(hs))
    if two and len(hs) > 1:
        Ci = np.linalg.pinv(C)
        var = 1.0 / float(ones @ Ci @ ones)
        h_best = var * float(ones @ Ci @ hs)
    else:
        h_best, var = float(hs[0]), float(C[0, 0])
    return Estimate(float(xa.value) + h_best, math.sqrt(var + xa.sigma**2), "m")


def _residuals(groups: list[_Group], means) -> dict:
    """Each trial's period against its axis and pivot's mean (normalized by its sigma), Birge ratios."""
    normalized = np.concatenate([(gr.periods - means[(gr.axis, gr.pivot)].mean) / gr.sigmas for gr in groups])
    return {
        "rms_normalized": float(np.sqrt(np.mean(normalized**2))),
        "max_abs_normalized": float(np.max(np.abs(normalized))),
        "birge_scale": {f"{k[0]}/{k[1]}": m.scale for k, m in means.items()},
        "period_residuals_s": {
            f"{gr.axis}/{gr.pivot}": (gr.periods - means[(gr.axis, gr.pivot)].mean).tolist() for gr in groups
        },
    }


def _outlier_notes(groups: list[_Group], means) -> list[str]:
    """A note per trial more than 3 sigma from its mean."""
    notes = []
    for gr in groups:
        bad = np.abs((gr.periods - means[(gr.axis, gr.pivot)].mean) / gr.sigmas) > 3
        for line in gr.lines[bad]:
            notes.append(f"line {line}: trial more than 3 sigma from the mean of {gr.axis}/{gr.pivot}")
    return notes


# ---------------------------------------------------------------------- plot
def _plot(groups, means, result, path):
    from .plotting import new_figure, save_figure, trials_with_mean

    raw = any(gr.records for gr in groups)
    fig, axes = new_figure(2 if raw else 1, 1, size=(7, 7 if raw else 4.5))
    ax = axes[0, 0]
    for i, gr in enumerate(groups):
        xs = np.arange(len(gr.periods)) + 0.1 * i
        label = f"axis {gr.axis}, pivot {gr.pivot}"
        trials_with_mean(ax, xs, gr.periods, gr.sigmas, means[(gr.axis, gr.pivot)], label, f"C{i}")
    ax.set_xlabel("trial")
    ax.set_ylabel("small-amplitude period T0 [s]")
    ax.set_title(
        "pendulum: " + ", ".join(f"{k} = {v}" for k, v in result.estimates.items() if k.startswith("I_")),
        fontsize=8,
    )
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if raw:
        t, theta, fit = groups[0].records[0]
        ax2 = axes[1, 0]
        ax2.plot(t, theta, ".", ms=2, label="record")
        ax2.plot(t, _sine(fit.params, t - t[0]), "-", lw=1, label="damped-sine fit")
        ax2.set_xlabel("time [s]")
        ax2.set_ylabel("angle [rad]")
        ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_figure(fig, path)
