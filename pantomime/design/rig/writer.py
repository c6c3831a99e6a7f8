"""The suggested rig as a muscle file: the input file edited in place (tomlkit keeps its comments and layout).

Per muscle: ``tubing.colour``, ``tubing.rest_length``, ``tubing.damping`` (kept where the
tubing is unchanged, else the bundled rule, :func:`.candidate.damping_of`),
``cord_length`` and ``servo.horn_radius``; a muscle's own force law (``tubing.k``,
``tubing.curve``) is removed where its colour changes, so the colour's table governs;
each colour used that the file has no ``[tubing_curve.COLOUR]`` table for gets the chart's
(:func:`.colours.chart_curve`). The file is written beside its final name and moved there
whole (nothing half-written), then read back by the model's reader, which must give the rig.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ...errors import DesignError
from .candidate import damping_of

DIGITS = 6  # decimals written for lengths [m] (a micrometre; the rig is on 0.1-1 mm grids)


def _curve_table(curve):
    import tomlkit

    table = tomlkit.table()
    table.add(tomlkit.comment("F(e) = k e + toe_force (1 - exp(-e / toe_strain)) [N], e = strain (rig-design)"))
    table["law"] = curve.law
    table["k"] = float(curve.k)
    table["toe_force"] = float(curve.toe_force)
    table["toe_strain"] = float(curve.toe_strain)
    if curve.covariance is not None:
        table["covariance"] = [[float(x) for x in row] for row in curve.covariance]
    table["source"] = curve.source
    return table


def muscle_text(arm, rig, curves, header: str) -> str:
    """The text of ``arm``'s muscle file with ``rig`` (``curves``: colour -> curve), ``header`` comment lines first."""
    import tomlkit

    doc = tomlkit.parse(Path(arm.muscles_path).read_text(encoding="utf-8"))
    by_name = {str(t["name"]): t for t in doc["muscle"]}
    for m, r in zip(arm.muscle_file.muscles, rig):
        table = by_name[m.name]
        tubing = table.setdefault("tubing", tomlkit.inline_table())
        if r.colour != m.colour:
            for key in ("k", "k_measured_at", "curve"):
                tubing.pop(key, None)
        same = r.colour == m.colour and r.rest_length == m.tubing_rest_length
        curve = m.curve if r.colour == m.colour else (arm.muscle_file.curves.get(r.colour) or curves[r.colour])
        tubing["colour"] = r.colour
        tubing["rest_length"] = round(float(r.rest_length), DIGITS)
        tubing["damping"] = round(float(m.damping if same else damping_of(curve, r.rest_length)), 4)
        table["cord_length"] = round(float(r.cord_length), DIGITS)
        table["cord_length"].comment("[m] rig-design: centres the horn's travel over the gestures")
        servo = table.setdefault("servo", tomlkit.inline_table())
        servo["horn_radius"] = round(float(r.horn_radius), DIGITS)
    used = dict.fromkeys(r.colour for r in rig)
    if "tubing_curve" not in doc:
        doc["tubing_curve"] = tomlkit.table(is_super_table=True)
    for colour in used:
        if colour not in doc["tubing_curve"]:
            doc["tubing_curve"][colour] = _curve_table(curves[colour])
    return header + tomlkit.dumps(doc)


def write_whole(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole (a scratch file beside it, then a rename)."""
    path = Path(path)
    scratch = path.with_name(f".{path.name}.rig-design")
    scratch.write_text(text, encoding="utf-8")
    os.replace(scratch, path)
    return path


def check_read_back(arm, rig) -> None:
    """Refuse (a bug) a written file that does not read back as ``rig`` (``arm`` loaded from it)."""
    from .candidate import rig_of

    back = rig_of(arm)
    for m, want, got in zip(arm.muscle_names, rig, back):
        values = np.array([want.rest_length, want.cord_length, want.horn_radius])
        if want.colour != got.colour or not np.allclose(values, [got.rest_length, got.cord_length,
                                                                 got.horn_radius], atol=10 ** -DIGITS):  # fmt: skip
            raise DesignError(f"{arm.muscles_path}: {m} reads back as {got}, not {want}")


__all__ = ["check_read_back", "muscle_text", "write_whole"]
