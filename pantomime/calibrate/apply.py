"""Write fitted values into the model files, keeping comments, provenance and backups.

The URDF is edited as text (only the attribute values inside each link's
``<inertial>`` change, so every comment and the layout survive; yourdfpy would rewrite
the file without its comments); the muscle file through tomlkit (comments survive).
Before anything is written the new files are loaded with :func:`pantomime.load_arm`;
a result that would make the model unphysical (negative mass, inertias that break the
triangle inequality, non-positive stiffness or radius) is refused and nothing changes.
"""

from __future__ import annotations

import math
import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from .errors import CalibrationError
from .records import backup, unique_stamp, write_record
from .results import CalibrationResult, load_result, utc_now

URDF_FIELDS = ("mass", "com_x", "ixx", "iyy", "izz")
MUSCLE_FIELDS = ("tubing.k", "tubing.k_measured_at", "servo.horn_radius")
TRIANGLE_SIGMAS = 2.0  # a triangle violation within this many sigma is measurement error
_PATH_FIELD = re.compile(r"^path\[(\d+)\]\.xyz$")


@dataclass(frozen=True)
class ApplyReport:
    """What an apply did.

    Attributes:
        urdf, muscles: the model files written.
        record: the provenance record file.
        backups: copies of the previous model files.
        changes: one dict per changed value (as in the record).
        notes: adjustments made (a moment moved onto the triangle boundary).
    """

    urdf: Path
    muscles: Path
    record: Path
    backups: tuple[Path, ...]
    changes: tuple[dict, ...]
    notes: tuple[str, ...] = ()


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _provenance(result: CalibrationResult, result_path: Path) -> dict:
    rms = result.residuals.get("rms_normalized", result.residuals.get("rms_normalized_worst"))
    return {
        "result_file": str(result_path),
        "data_file": result.data_file,
        "fit_date": result.date,
        "kind": result.kind,
        "residual_rms_normalized": rms,
    }


def _link_span(text: str, link: str, where: str) -> tuple[int, int]:
    m = re.search(rf'<link\s+name="{re.escape(link)}"\s*>(.*?)</link>', text, re.S)
    if not m:
        raise CalibrationError(f'{where}: the URDF has no <link name="{link}"> with a body')
    inner = re.search(r"<inertial>(.*?)</inertial>", m.group(1), re.S)
    if not inner:
        raise CalibrationError(f"{where}: link '{link}' has no <inertial>; add one first")
    start = m.start(1) + inner.start(1)
    return start, m.start(1) + inner.end(1)


def _set_attr(block: str, tag: str, attr: str, fn, where: str) -> str:
    pattern = re.compile(rf'(<{tag}\b[^>]*?\b{attr}=")([^"]*)(")', re.S)
    m = pattern.search(block)
    if not m:
        raise CalibrationError(f"{where}: no <{tag} {attr}=...> inside the <inertial>")
    return block[: m.start(2)] + fn(m.group(2)) + block[m.end(2) :]


def _current_inertial(urdf_text: str, link: str) -> dict:
    root = ET.fromstring(urdf_text)
    for el in root.findall("link"):
        if el.get("name") == link and el.find("inertial") is not None:
            inertial = el.find("inertial")
            inertia = inertial.find("inertia")
            origin = inertial.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
            out = {"mass": float(inertial.find("mass").get("value")), "com_x": xyz[0]}
            for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
                out[key] = float(inertia.get(key, "0"))
            return out
    raise CalibrationError(f"URDF has no link '{link}' with an <inertial>")


def _check_inertial(values: dict, sigmas: dict, link: str, sources: str) -> str | None:
    """Raise on unphysical values; returns a note if a moment was moved within its error.

    Measured moments of a long thin bone sit close to the triangle boundary
    (I_yy - I_zz <= I_xx); a violation smaller than ``TRIANGLE_SIGMAS`` combined sigma is
    measurement error, so the largest moment is set to the sum of the other two (and the
    record says so); a larger violation is refused.
    """
    if not values["mass"] > 0:
        raise CalibrationError(
            f"{sources}: link '{link}' mass {values['mass']:.4g} kg is not positive; refused (re-weigh the segment)"
        )
    inertia = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    p = np.sort(np.linalg.eigvalsh(inertia))
    if not p[0] > 0:
        raise CalibrationError(
            f"{sources}: link '{link}' inertia has a non-positive principal "
            f"moment {p} kg m^2; refused (check the pendulum and torsion fits)"
        )
    if p[0] + p[1] < p[2]:
        diag = ("ixx", "iyy", "izz")
        excess = p[2] - p[0] - p[1]
        sigma = math.sqrt(sum(sigmas.get(k, 0.0) ** 2 for k in diag))
        off = any(values[k] != 0 for k in ("ixy", "ixz", "iyz"))
        if not off and excess <= TRIANGLE_SIGMAS * sigma:
            big = max(diag, key=lambda k: values[k])
            others = sum(values[k] for k in diag if k != big)
            note = (
                f"link '{link}': {big} {values[big]:.5g} exceeded the sum of the other two "
                f"moments by {excess:.2g} kg m^2 ({excess / sigma:.1f} sigma); set to {others:.5g} "
                "(triangle inequality, within the measurement error)"
            )
            values[big] = others
            return note
        raise CalibrationError(
            f"{sources}: link '{link}' moments (ixx, iyy, izz) = ({values['ixx']:.4g}, "
            f"{values['iyy']:.4g}, {values['izz']:.4g}) kg m^2 violate the triangle inequality "
            f"I1 + I2 >= I3 ({p[0] + p[1]:.4g} < {p[2]:.4g}), by more than {TRIANGLE_SIGMAS:g} "
            "sigma; no rigid body has them: refused"
        )
    return None


def apply_results(results, urdf=None, muscles=None, records_dir="calibration/records") -> ApplyReport:
    """Apply result files to the model files (in place), with backup and record.

    Args:
        results: result JSON files (from the fit subcommands), applied in order
            (a later value of the same field replaces an earlier one).
        urdf: URDF to update (default: the bundled arm's).
        muscles: muscle file to update (default: ``muscles.toml`` beside the URDF).
        records_dir: where the record and the backups go.

    Returns:
        An :class:`ApplyReport`.

    Raises:
        CalibrationError: unreadable result, unknown target, unphysical value.
    """
    import tomlkit

    from ..model.arm import bundled_model_dir, load_arm

    urdf = Path(urdf) if urdf else bundled_model_dir() / "pantomime_arm.urdf"
    muscles = Path(muscles) if muscles else urdf.parent / "muscles.toml"
    records_dir = Path(records_dir)
    loaded = [(Path(p), load_result(p)) for p in results]
    if not loaded:
        raise CalibrationError("no result files given; pass the *.result.json files of the fits")
    urdf_text = urdf.read_text(encoding="utf-8")
    doc = tomlkit.parse(muscles.read_text(encoding="utf-8"))
    by_name = {m["name"]: m for m in doc.get("muscle", [])}
    changes: list[dict] = []
    notes: list[str] = []

    # ---- URDF: gather per link, check physics on the combined values, then edit text.
    per_link: dict[str, dict] = {}
    for rpath, res in loaded:
        for u in res.updates:
            if u.get("file") != "urdf":
                continue
            if u.get("field") not in URDF_FIELDS:
                raise CalibrationError(f"{rpath}: unknown URDF field {u.get('field')!r}; expected one of {URDF_FIELDS}")
            per_link.setdefault(u["link"], {})[u["field"]] = (u, rpath, res)
    for link, fields in per_link.items():
        try:
            old = _current_inertial(urdf_text, link)
        except CalibrationError as e:
            raise CalibrationError(f"{urdf}: {e}") from e
        new = dict(old)
        for field, (u, _, _) in fields.items():
            if not math.isfinite(float(u["value"])):
                raise CalibrationError(f"{fields[field][1]}: {link}.{field} is not finite")
            new[field] = float(u["value"])
        sources = ", ".join(sorted({str(r) for _, r, _ in fields.values()}))
        sigmas = {f: float(u.get("sigma") or 0.0) for f, (u, _, _) in fields.items()}
        note = _check_inertial(new, sigmas, link, sources)
        if note:
            notes.append(note)
            for f in ("ixx", "iyy", "izz"):
                if f in fields and new[f] != float(fields[f][0]["value"]):
                    fields[f][0]["value"] = new[f]
                elif f not in fields and new[f] != old[f]:
                    u0 = dict(next(iter(fields.values()))[0], field=f, value=new[f], sigma=None)
                    fields[f] = (u0, *next(iter(fields.values()))[1:])
        start, end = _link_span(urdf_text, link, str(urdf))
        block = urdf_text[start:end]
        where = f"{urdf}: link '{link}'"
        for field, (u, rpath, res) in fields.items():
            value = float(u["value"])
            if field == "mass":
                block = _set_attr(block, "mass", "value", lambda _s, v=value: _fmt(v), where)
            elif field == "com_x":

                def com(s, v=value):
                    parts = s.split()
                    return " ".join([_fmt(v), *parts[1:]]) if len(parts) == 3 else f"{_fmt(v)} 0 0"

                block = _set_attr(block, "origin", "xyz", com, where)
            else:
                block = _set_attr(block, "inertia", field, lambda _s, v=value: _fmt(v), where)
            changes.append(
                {
                    "file": str(urdf),
                    "target": f"link {link}",
                    "field": field,
                    "old": old[field],
                    "new": float(_fmt(value)),
                    "sigma": u.get("sigma"),
                    "unit": u.get("unit"),
                    **_provenance(res, rpath),
                }
            )
        urdf_text = urdf_text[:start] + block + urdf_text[end:]

    # ---- muscle file
    for rpath, res in loaded:
        for u in res.updates:
            if u.get("file") != "muscles":
                continue
            field = u.get("field", "")
            if "muscle" in u:
                if u["muscle"] not in by_name:
                    raise CalibrationError(
                        f"{rpath}: muscle {u['muscle']!r} is not in {muscles}; muscles are {sorted(by_name)}"
                    )
                targets = [by_name[u["muscle"]]]
            else:
                targets = [m for m in by_name.values() if str(m.get("tubing", {}).get("colour", "")) == u.get("colour")]
                if not targets:
                    changes.append(
                        {
                            "file": str(muscles),
                            "target": f"colour {u.get('colour')}",
                            "field": field,
                            "old": None,
                            "new": None,
                            "note": "no muscle uses this tubing colour: nothing changed",
                            **_provenance(res, rpath),
                        }
                    )
                    continue
            match = _PATH_FIELD.match(field)
            for m in targets:
                name = m["name"]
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
                    value = [float(_fmt(v)) for v in u["value"]]
                    old = [float(v) for v in point["xyz"]]
                    point["xyz"] = value
                elif field in MUSCLE_FIELDS:
                    value = float(u["value"])
                    if not value > 0:
                        raise CalibrationError(
                            f"{rpath}: {name}.{field} = {value:.4g} is not positive; refused (unphysical)"
                        )
                    table, key = field.split(".")
                    if table not in m:
                        m[table] = tomlkit.inline_table()
                    old = m[table].get(key, doc.get("defaults", {}).get(table, {}).get(key))
                    old = None if old is None else float(old)
                    value = float(_fmt(value))
                    m[table][key] = value
                else:
                    raise CalibrationError(
                        f"{rpath}: unknown muscle-file field {field!r}; expected one of {MUSCLE_FIELDS} or path[i].xyz"
                    )
                changes.append(
                    {
                        "file": str(muscles),
                        "target": f"muscle {name}",
                        "field": field,
                        "old": old,
                        "new": value,
                        "sigma": u.get("sigma"),
                        "unit": u.get("unit"),
                        **_provenance(res, rpath),
                    }
                )

    # ---- check the new files load, then back up and write.
    muscle_text = tomlkit.dumps(doc)
    with tempfile.TemporaryDirectory() as tmp:
        tu, tm = Path(tmp) / urdf.name, Path(tmp) / muscles.name
        tu.write_text(urdf_text, encoding="utf-8")
        tm.write_text(muscle_text, encoding="utf-8")
        try:
            checked = load_arm(tu, tm)
        except ModelFileError as e:  # name the user's files, not the scratch copies checked here
            told = str(e).replace(str(tu), f"{urdf} (as calibrated)").replace(str(tm), f"{muscles} (as calibrated)")
            raise CalibrationError(f"the calibrated model would not load ({told}); nothing written") from None
    # Stiffness is stored per measured piece; say what each muscle's tubing length makes of it.
    stiffened = {c["target"][7:] for c in changes if c["field"] == "tubing.k" and c.get("new")}
    for m in checked.muscle_file.muscles:
        if m.name in stiffened:
            notes.append(
                f"{m.name}: k = {m.curve.k:.4g} N per unit strain -> "
                f"{m.curve.k / m.tubing_rest_length:.4g} N/m for its {m.tubing_rest_length:g} m of tubing"
            )
    records_dir.mkdir(parents=True, exist_ok=True)
    tag = unique_stamp(records_dir)
    backups = backup([urdf, muscles], records_dir, tag)
    urdf.write_text(urdf_text, encoding="utf-8")
    muscles.write_text(muscle_text, encoding="utf-8")
    record = write_record(
        records_dir,
        tag,
        {
            "applied": utc_now(),
            "urdf": str(urdf),
            "muscles": str(muscles),
            "results": [str(p) for p, _ in loaded],
            "backups": [str(b) for b in backups],
            "restore": f"copy {records_dir / 'backups' / tag}/* back over the model files",
            "notes": notes,
            "changes": changes,
        },
    )
    return ApplyReport(urdf, muscles, record, tuple(backups), tuple(changes), tuple(notes))
