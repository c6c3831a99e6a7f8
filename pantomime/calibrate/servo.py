"""Servo maps: commanded pulse width versus horn angle, and the horn radius.

Per channel the pulse width is a straight line in the horn angle lambda [rad]::

    pulse [us] = pulse_at_zero [us] + us_per_rad [us/rad] * lambda

fitted as angle = (pulse - pulse_at_zero) / us_per_rad with the angle errors (the
commanded pulse is exact). The horn radius r [m] comes from the cord paid out per turn:
paid_out = c + 2 pi r turns. Output: a result file (``servo.horn_radius`` per muscle
for ``apply``) and, from the command line, a rig TOML ``[channels.NAME]`` table with
``channel``, ``pulse_at_zero`` [us] and ``us_per_rad`` [us/rad] for the driver.
"""

from __future__ import annotations

import math

import numpy as np

from . import limits
from .errors import CalibrationDataError
from .estimate import Estimate
from .results import CalibrationResult, utc_now
from .stats import line_fit, propagate
from .table import Table, read_table

MIN_POINTS = 3  # per channel: a line plus one point to see the scatter


def _per_muscle(table, min_points):
    names = list(dict.fromkeys(table.columns["muscle"]))
    for name in names:
        sub = table.subset(table.columns["muscle"] == name)
        sub.at_least(min_points, f"points for '{name}'", f"measure at least {min_points} (7 recommended)")
        yield name, sub


def _check_varies(table, sub, name: str, column: str, fix: str) -> None:
    """Refuse a channel whose ``column`` takes fewer than 2 values: no line through it."""
    if np.unique(sub.columns[column]).size < 2:
        raise CalibrationDataError(
            f"'{name}': every row has the same {column} ({sub.columns[column][0]:g}): a line needs two or more",
            table.path,
            int(sub.lines[-1]),
            fix=fix,
        )


def _check_slope(table, sub, name: str, fit, what: str, fix: str) -> None:
    """Refuse a fit whose slope is not distinguishable from zero (within 3 sigma)."""
    sigma = float(np.sqrt(fit.cov[1, 1]))
    if not abs(fit.slope) > 3 * sigma:
        raise CalibrationDataError(
            f"'{name}': {what} (slope {fit.slope:.3g} +/- {sigma:.2g}, not different from zero)",
            table.path,
            int(sub.lines[0]),
            fix=fix,
        )


def fit_servo(path, horn: str | None = None, plot: str | None = None) -> CalibrationResult:
    """Fit pulse-angle maps (and horn radii from a second CSV).

    Args:
        path: CSV with ``muscle``, ``channel``, ``pulse [us]``, ``angle [rad]``,
            ``angle_sigma [rad]``.
        horn: optional CSV with ``muscle``, ``turns [turn]``, ``paid_out [m]``,
            ``paid_out_sigma [m]``.
        plot: PNG path or None.

    Returns:
        The result: per muscle pulse_at_zero [us], us_per_rad [us/rad], horn_radius [m].
    """
    table = read_table(
        path,
        {"muscle": None, "channel": None, "pulse": "us", "angle": "rad", "angle_sigma": "rad"},
        min_rows=MIN_POINTS,
    )
    table.check_range("pulse", *limits.PULSE, "give microseconds [us] (1500 us = 1.5 ms)")
    table.check_range("angle", *limits.ANGLE, limits.DEG_HINT, low_inclusive=True)
    table.check_range("angle_sigma", 0.0, 1.0, "give a 1-sigma angle error > 0 rad")
    estimates, rig, residuals, fits = _pulse_maps(table)
    updates, data_files = [], str(table.path)
    if horn:
        htable = _read_horn(horn)
        updates = _horn_radii(htable, estimates, rig, residuals)
        data_files += f",{htable.path}"
    worst = max(v.get("rms_normalized", 0.0) for v in residuals.values())
    result = CalibrationResult(
        "servo",
        data_files,
        utc_now(),
        estimates,
        tuple(updates),
        {"rms_normalized_worst": worst, "per_muscle": residuals},
        (),
        {"rig_channels": rig},
    )
    if plot:
        _plot(fits, plot)
    return result


def _pulse_maps(table: Table):
    """Per muscle: the line angle(pulse) inverted to pulse_at_zero [us] and us_per_rad [us/rad]."""
    estimates, rig, residuals, fits = {}, {}, {}, {}
    for name, sub in _per_muscle(table, MIN_POINTS):
        _check_varies(table, sub, name, "pulse", "command at least 3 different pulse widths (7 recommended)")
        fit = line_fit(sub.columns["pulse"], sub.columns["angle"], sub.columns["angle_sigma"])
        what, fix = "the angle does not change with the pulse", "check the servo is powered and the channel is right"
        _check_slope(table, sub, name, fit, what, fix)
        y, ycov = propagate(
            lambda v: np.array([-v[0] / v[1], 1.0 / v[1]]),
            np.array([fit.intercept, fit.slope]),
            fit.cov,
        )
        p0 = Estimate(float(y[0]), math.sqrt(ycov[0, 0]), "us")
        spr = Estimate(float(y[1]), math.sqrt(ycov[1, 1]), "us/rad")
        estimates[f"{name}.pulse_at_zero"] = p0
        estimates[f"{name}.us_per_rad"] = spr
        channel = str(sub.columns["channel"][0])
        rig[name] = {
            "channel": int(channel) if channel.isdigit() else channel,
            "pulse_at_zero": p0.value,
            "pulse_at_zero_sigma": p0.sigma,
            "us_per_rad": spr.value,
            "us_per_rad_sigma": spr.sigma,
        }
        residuals[name] = {
            "rms_normalized": float(np.sqrt(np.mean(fit.normalized**2))),
            "angle_residuals_rad": fit.residuals.tolist(),
            "lines": sub.lines.tolist(),
        }
        fits[name] = (sub, fit)
    return estimates, rig, residuals, fits


def _read_horn(horn) -> Table:
    """The horn CSV: cord paid out [m] versus horn turns, checked."""
    htable = read_table(
        horn,
        {"muscle": None, "turns": "turn", "paid_out": "m", "paid_out_sigma": "m"},
        min_rows=MIN_POINTS,
    )
    htable.check_range("turns", *limits.TURNS, "give horn turns (1 turn = 2 pi rad)", low_inclusive=True)
    htable.check_range("paid_out", -limits.LENGTH[1], limits.LENGTH[1], limits.CM_HINT)
    htable.check_range("paid_out_sigma", 0.0, 0.1, "give a 1-sigma length error > 0 m")
    return htable


def _horn_radii(htable: Table, estimates: dict, rig: dict, residuals: dict) -> list[dict]:
    """Per muscle the horn radius r [m] from paid_out = c + 2 pi r turns; adds to the other outputs."""
    updates = []
    for name, sub in _per_muscle(htable, MIN_POINTS):
        _check_varies(htable, sub, name, "turns", "wind the cord over 1, 2, ... 5 turns of the horn")
        fit = line_fit(sub.columns["turns"], sub.columns["paid_out"], sub.columns["paid_out_sigma"])
        _check_slope(htable, sub, name, fit, "the cord paid out does not change with the turns", "check the turns")
        r = Estimate(fit.slope / (2 * math.pi), math.sqrt(fit.cov[1, 1]) / (2 * math.pi), "m")
        if not 0 < r.value < 0.1:
            raise CalibrationDataError(
                f"'{name}': horn radius comes out {r.value:.3g} m",
                htable.path,
                int(sub.lines[0]),
                fix="give paid_out in metres",
            )
        estimates[f"{name}.horn_radius"] = r
        updates.append(
            {
                "file": "muscles",
                "muscle": name,
                "field": "servo.horn_radius",
                "value": r.value,
                "sigma": r.sigma,
                "unit": "m",
            }
        )
        rig.setdefault(name, {})["horn_radius"] = r.value
        residuals.setdefault(name, {})["horn_rms_normalized"] = float(np.sqrt(np.mean(fit.normalized**2)))
    return updates


def _plot(fits: dict, path) -> None:
    from ..plots import muscle_colour
    from .plotting import new_figure, save_figure

    fig, axes = new_figure(2, 1, size=(8.5, 7))
    ax, axr = axes[0, 0], axes[1, 0]
    for i, (name, (sub, fit)) in enumerate(fits.items()):
        colour = muscle_colour(i)
        pulse = sub.columns["pulse"]
        ax.errorbar(pulse, sub.columns["angle"], sub.columns["angle_sigma"], fmt="o", ms=3, color=colour, label=name)
        xs = np.array([pulse.min(), pulse.max()])
        ax.plot(xs, fit.intercept + fit.slope * xs, "-", color=colour, lw=0.8)
        axr.plot(pulse, fit.normalized, "o", ms=3, color=colour)
    ax.set_xlabel("pulse [us]")
    ax.set_ylabel("horn angle [rad]")
    ax.set_title("servo maps: horn angle versus commanded pulse, per channel", fontsize=9)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=7, title="muscle")
    axr.axhline(0, color="k", lw=0.5)
    axr.set_xlabel("pulse [us]")
    axr.set_ylabel("residual / sigma")
    save_figure(fig, path)


def rig_toml(result: CalibrationResult) -> str:
    """The per-channel pulse maps as TOML for the driver's rig file."""
    import tomlkit

    doc = tomlkit.document()
    doc.add(tomlkit.comment(f"Servo maps fitted by 'pantomime calibrate servo' from {result.data_file}"))
    doc.add(
        tomlkit.comment(
            f"on {result.date}: pulse [us] = pulse_at_zero [us] + us_per_rad "
            "[us/rad] * lambda [rad]; horn_radius [m]; *_sigma are 1-sigma."
        )
    )
    channels = tomlkit.table()
    for name, entry in result.extra["rig_channels"].items():
        t = tomlkit.table()
        for k, v in entry.items():
            t.add(k, round(v, 6) if isinstance(v, float) else v)
        channels.add(name, t)
    doc.add("channels", channels)
    return tomlkit.dumps(doc)
