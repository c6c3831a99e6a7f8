"""The rig report: per muscle before and after, the spread per set on both rigs, the gain and what limits it."""

from __future__ import annotations

from .candidate import CORD_BOUNDS, RADIUS_BOUNDS, REST_LENGTH_BOUNDS
from .search import objective


def _muscle_rows(arm, base, suggested, base_use, use) -> list[str]:
    rows = [
        "| muscle | tubing | rest length [mm] | cord [mm] | spool radius [mm] | horn angles used [rad] "
        "| peak slew / torque [% of the servo's] | closest limit |",
        "|---|---|---:|---:|---:|---|---:|---|",
    ]
    for name, b, s, ub, us in zip(arm.muscle_names, base, suggested, base_use, use):
        limit = us["binding"]
        if abs(s.rest_length - REST_LENGTH_BOUNDS[0]) < 1e-9:
            limit += f"; tubing at its {1e3 * REST_LENGTH_BOUNDS[0]:g} mm bound"
        rows.append(
            f"| {name} | {b.colour} -> **{s.colour}** | {1e3 * b.rest_length:.0f} -> **{1e3 * s.rest_length:.0f}** "
            f"| {1e3 * b.cord_length:.1f} -> **{1e3 * s.cord_length:.1f}** "
            f"| {1e3 * b.horn_radius:.1f} -> **{1e3 * s.horn_radius:.1f}** "
            f"| {ub['lam'][0]:.2f}-{ub['lam'][1]:.2f} -> {us['lam'][0]:.2f}-{us['lam'][1]:.2f} "
            f"| {100 * ub['slew']:.0f} / {100 * ub['torque']:.0f} -> {100 * us['slew']:.0f} / {100 * us['torque']:.0f} "
            f"| {limit} ({100 * us[us['binding']]:.0f} %) |"
        )
    return rows


def _spread_rows(base_checks, checks) -> list[str]:
    rows = [
        "| set | bundled rig [mm] | suggested [mm] | gain | suggested: tension term / geometry term / "
        "cord-positioned [mm] | points / cords / curves [mm] | tracking on the model, RMS [um] |",
        "|---|---:|---:|---:|---|---|---:|",
    ]
    for b, c in zip(base_checks, checks):
        s = c.spread
        kinds = " / ".join(f"{1e3 * s.by_kind.get(k, 0.0):.1f}" for k in ("point", "cord", "curve"))
        tracking = f"{1e6 * c.design.tracking.rms:.2f}" if c.design.tracking is not None else "not verified"
        rows.append(
            f"| {c.label} | {1e3 * b.spread.spread:.1f} | {1e3 * s.spread:.1f} | {b.spread.spread / s.spread:.2f} x "
            f"| {1e3 * s.tension_term:.1f} / {1e3 * s.geometry_term:.1f} / {1e3 * s.positioned:.1f} | {kinds} "
            f"| {tracking} |"
        )
    before = objective([b.spread.spread for b in base_checks])
    after = objective([c.spread.spread for c in checks])
    rows.append(f"| **all (RMS over the sets)** | **{1e3 * before:.1f}** | **{1e3 * after:.1f}** "
                f"| **{before / after:.2f} x** | | | |")  # fmt: skip
    return rows


def limiting_term(checks) -> str:
    """The sentence naming what limits the suggested rig's spread."""
    tension = objective([c.spread.tension_term for c in checks])
    geometry = objective([c.spread.geometry_term for c in checks])
    positioned = objective([c.spread.positioned for c in checks])
    total = objective([c.spread.spread for c in checks])
    return (
        f"What limits it: the tension term, {1e3 * tension:.1f} of {1e3 * total:.1f} mm RMS over the sets (the "
        f"geometry term {1e3 * geometry:.1f} mm). With K the tubing's part alone the arm is positioned by its "
        f"cords' lengths, dq ~ (A k A^T)^-1 A k dl ({1e3 * positioned:.1f} mm): a weighted least-squares fit of "
        "the path and cord errors dl that does not change when every k is scaled together, so the tubing can only "
        "re-weight the muscles (relative stiffness) and shrink the curve and geometry terms (stiffer, shorter "
        "pieces); the rest is the path points' and cords' uncertainty, which identification narrows "
        "(`pantomime identify`), not the rig."
    )


def _ensemble_rows(label, base_ens, ens) -> list[str]:
    if not ens:
        return []
    rows = [
        f"Forward ensemble check ({label}; each member from the rest pose, few members: a rough check):",
        "",
        "| rig | sigmas | members (failed) | ensemble RMS [mm] | quasi-static linear [mm] | ratio |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for rig, checks in (("bundled", base_ens), ("suggested", ens)):
        for e in checks:
            rows.append(f"| {rig} | {e.scale:g} x | {e.members} ({e.failed}) | {1e3 * e.ensemble:.1f} "
                        f"| {1e3 * e.linear:.1f} | {e.ensemble / e.linear:.2f} |")  # fmt: skip
    return rows + [""]


def markdown(arm, search, base_checks, checks, base_use, use, ens=(), base_ens=(), command="", timing="",
             colours=()) -> str:  # fmt: skip
    """The whole report (module docstring); ``colours`` the ones the search chose from."""
    base, suggested = search.base.rig, search.suggested.rig
    lines = [
        "# Rig advice (`pantomime rig-design`)",
        "",
        f"`{command}`" if command else "",
        "",
        f"Sets: {', '.join(search.labels)}. Objective: the RMS over the sets of each set's quasi-static linear hand "
        "spread (docs/design.md, Robust design) on the designer's own plan for it, over the documented "
        "uncertainties of each rig's muscle file. Builder's bounds: tubing "
        f"{1e3 * REST_LENGTH_BOUNDS[0]:g}-{1e3 * REST_LENGTH_BOUNDS[1]:g} mm (to the mm), cords "
        f"{1e3 * CORD_BOUNDS[0]:g}-{1e3 * CORD_BOUNDS[1]:g} mm, spools {1e3 * RADIUS_BOUNDS[0]:g}-"
        f"{1e3 * RADIUS_BOUNDS[1]:g} mm radius (0.5 mm steps); Thera-Band colours {', '.join(colours)} "
        f"(theraband.md). {timing}",
        "",
        "## Per muscle (bundled -> suggested)",
        "",
        *_muscle_rows(arm, base, suggested, base_use, use),
        "",
        "Horn angles, slew and torque are the designer's own plans for every set on each rig (the suggested rig "
        "read back from the written file); the closest limit is the suggested rig's, as a share of it (the horn "
        "range's: 1 - 2 x the nearer end's distance / the travel, 100 % at an end; slew: the peak horn rate / "
        "the servo's; torque: the peak tension x the spool radius / the stall torque).",
        "",
        "## Spread per set (quasi-static linear, re-scored on each rig's designs)",
        "",
        *_spread_rows(base_checks, checks),
        "",
        limiting_term(checks),
        "",
        "## Search",
        "",
        "| round | objective [mm] | note |",
        "|---:|---:|---|",
        *(
            f"| {k} | {1e3 * r.objective:.2f} | {r.note or ('suggested' if k == search.best else '')} |"
            for k, r in enumerate(search.rounds)
        ),  # fmt: skip
        "",
        *_ensemble_rows(checks[0].label if checks else "", base_ens, ens),
    ]
    return "\n".join(lines) + "\n"


def summary(search, base_checks, checks) -> str:
    """Lines for stdout: spread per set before and after, and the gain."""
    out = [f"{'set':<14} {'bundled [mm]':>13} {'suggested [mm]':>15} {'gain':>6}"]
    for b, c in zip(base_checks, checks):
        out.append(f"{c.label:<14} {1e3 * b.spread.spread:13.1f} {1e3 * c.spread.spread:15.1f} "
                   f"{b.spread.spread / c.spread.spread:5.2f}x")  # fmt: skip
    before = objective([b.spread.spread for b in base_checks])
    after = objective([c.spread.spread for c in checks])
    out.append(f"{'all (RMS)':<14} {1e3 * before:13.1f} {1e3 * after:15.1f} {before / after:5.2f}x")
    return "\n".join(out)


__all__ = ["limiting_term", "markdown", "summary"]
