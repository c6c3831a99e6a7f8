"""Muscle-file side of ``calibrate apply``: tubing curves, horn radii, path points (through tomlkit).

tomlkit keeps the file's comments and layout. A ``tubing_curve`` update (``calibrate
hooke``) writes the colour's ``[tubing_curve.COLOUR]`` table (law, k, toe_force,
toe_strain, covariance, source) and removes the old per-muscle Hooke's-law fields
(``tubing.k``, ``tubing.k_measured_at``, ``tubing.curve``) of the muscles of that colour,
so each of them has one force law; every removal is recorded.
"""

from __future__ import annotations

import re

from .apply_urdf import fmt
from .errors import CalibrationError

MUSCLE_FIELDS = ("tubing.k", "tubing.k_measured_at", "servo.horn_radius", "tubing.damping", "cord_length")
CURVE_FIELD = "tubing_curve"
CURVE_KEYS = ("law", "k", "toe_force", "toe_strain")
OLD_LAW_KEYS = ("k", "k_measured_at", "curve")  # per-muscle laws the colour's curve replaces
_PATH_FIELD = re.compile(r"^path\[(\d+)\]\.xyz$")


def _change(muscles, target, field, old, new, u, provenance, **extra) -> dict:
    return {
        "file": str(muscles),
        "target": target,
        "field": field,
        "old": old,
        "new": new,
        "sigma": u.get("sigma"),
        "unit": u.get("unit"),
        **provenance,
        **extra,
    }


def _set_curve(doc, colour: str, u: dict, source: str) -> dict | None:
    """Write ``[tubing_curve.colour]``; returns the old table's values (None if new)."""
    import tomlkit

    value = u.get("value") or {}
    if value.get("law") not in ("toe", "linear") or any(k not in value for k in CURVE_KEYS):
        raise CalibrationError(f"{source}: the tubing_curve update needs {CURVE_KEYS}; re-run calibrate hooke")
    if not doc.get(CURVE_FIELD):
        doc[CURVE_FIELD] = tomlkit.table(is_super_table=True)
    curves = doc[CURVE_FIELD]
    old = {k: curves[colour].get(k) for k in CURVE_KEYS} if colour in curves else None
    table = tomlkit.table()
    table.add(tomlkit.comment("F(e) = k e + toe_force (1 - exp(-e / toe_strain)) [N], e = strain"))
    table["law"] = value["law"]
    table["k"] = float(fmt(float(value["k"])))
    table["k"].comment("[N] per unit strain")
    table["toe_force"] = float(fmt(float(value["toe_force"])))
    table["toe_force"].comment("[N]")
    table["toe_strain"] = float(fmt(float(value["toe_strain"])))
    table["toe_strain"].comment("[-]")
    if u.get("covariance") is not None:  # full precision: rounding could break positive definiteness
        table["covariance"] = [[float(x) for x in row] for row in u["covariance"]]
    table["source"] = f"measured: {source}"
    curves[colour] = table
    return old


def _apply_curve(doc, by_name, u, muscles, rpath, provenance) -> list[dict]:
    colour = str(u.get("colour", ""))
    targets = [m for m in by_name.values() if str(m.get("tubing", {}).get("colour", "")) == colour]
    if not targets:
        return [
            _change(
                muscles,
                f"colour {colour}",
                CURVE_FIELD,
                None,
                None,
                u,
                provenance,
                note="no muscle uses this tubing colour: nothing changed",
            )
        ]
    source = f"{provenance['data_file']}, fitted {provenance['fit_date']} (calibrate {provenance['kind']})"
    old = _set_curve(doc, colour, u, source)
    new = {k: doc[CURVE_FIELD][colour][k] for k in CURVE_KEYS}
    changes = [_change(muscles, f"colour {colour}", CURVE_FIELD, old, dict(new), u, provenance)]
    for m in targets:
        tubing = m.get("tubing", {})
        for key in OLD_LAW_KEYS:
            if key in tubing:
                removed = tubing[key]
                del tubing[key]
                old_value = removed if not hasattr(removed, "unwrap") else removed.unwrap()
                changes.append(
                    _change(
                        muscles,
                        f"muscle {m['name']}",
                        f"tubing.{key}",
                        old_value,
                        None,
                        {},
                        provenance,
                        note=f"removed: the muscle now uses [tubing_curve.{colour}]",
                    )
                )
    return changes


def _apply_field(doc, m, field, u, muscles, rpath, provenance) -> dict:
    import tomlkit

    name = m["name"]
    match = _PATH_FIELD.match(field)
    if match:
        i = int(match.group(1))
        if i >= len(m["path"]):
            raise CalibrationError(f"{rpath}: {name}.path[{i}] does not exist in {muscles}")
        point = m["path"][i]
        if u.get("link") and point["link"] != u["link"]:
            raise CalibrationError(
                f"{rpath}: {name}.path[{i}] is on link '{point['link']}' in {muscles}, "
                f"the fit used '{u['link']}'; re-run the geometry fit on this file"
            )
        xyz = [float(fmt(v)) for v in u["value"]]
        old_xyz = [float(v) for v in point["xyz"]]
        point["xyz"] = xyz
        return _change(muscles, f"muscle {name}", field, old_xyz, xyz, u, provenance)
    if field not in MUSCLE_FIELDS:
        raise CalibrationError(
            f"{rpath}: unknown muscle-file field {field!r}; expected one of "
            f"{MUSCLE_FIELDS + (CURVE_FIELD,)} or path[i].xyz"
        )
    value = float(u["value"])
    if not value > 0:
        raise CalibrationError(f"{rpath}: {name}.{field} = {value:.4g} is not positive; refused (unphysical)")
    if "." not in field:  # a top-level field of the [[muscle]] table (cord_length)
        old = m.get(field, doc.get("defaults", {}).get(field))
        old = None if old is None else float(old)
        m[field] = float(fmt(value))
        return _change(muscles, f"muscle {name}", field, old, float(fmt(value)), u, provenance)
    table, key = field.split(".")
    if table not in m:
        m[table] = tomlkit.inline_table()
    old = m[table].get(key, doc.get("defaults", {}).get(table, {}).get(key))
    old = None if old is None else float(old)
    value = float(fmt(value))
    m[table][key] = value
    return _change(muscles, f"muscle {name}", field, old, value, u, provenance)


def edit_muscles(doc, muscles, loaded, provenance) -> list[dict]:
    """Apply every muscle-file update of ``loaded`` [(result path, result)] to ``doc``; returns the changes."""
    by_name = {m["name"]: m for m in doc.get("muscle", [])}
    changes = []
    for rpath, res in loaded:
        prov = provenance(res, rpath)
        for u in res.updates:
            if u.get("file") != "muscles":
                continue
            field = u.get("field", "")
            if field == CURVE_FIELD:
                changes += _apply_curve(doc, by_name, u, muscles, rpath, prov)
                continue
            if "muscle" in u:
                if u["muscle"] not in by_name:
                    raise CalibrationError(
                        f"{rpath}: muscle {u['muscle']!r} is not in {muscles}; muscles are {sorted(by_name)}"
                    )
                targets = [by_name[u["muscle"]]]
            else:
                targets = [m for m in by_name.values() if str(m.get("tubing", {}).get("colour", "")) == u.get("colour")]
                if not targets:
                    note = "no muscle uses this tubing colour: nothing changed"
                    changes.append(_change(muscles, f"colour {u.get('colour')}", field, None, None, u, prov, note=note))
                    continue
            changes += [_apply_field(doc, m, field, u, muscles, rpath, prov) for m in targets]
    return changes
