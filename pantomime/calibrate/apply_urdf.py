"""URDF side of ``calibrate apply``: link masses, centres of mass and inertias, edited as text.

Only the attribute values inside each link's ``<inertial>`` change, so every comment and
the layout survive (yourdfpy would rewrite the file without its comments). Values are
written to 6 significant digits; a set of moments that the rounding would push across the
triangle inequality (I1 + I2 >= I3, which ``load_arm`` enforces) is written with the
largest moment rounded down instead, so a file apply writes always loads.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from decimal import ROUND_FLOOR, Decimal

import numpy as np

from .errors import CalibrationError

URDF_FIELDS = ("mass", "com_x", "ixx", "iyy", "izz")
TRIANGLE_SIGMAS = 2.0  # a triangle violation within this many sigma is measurement error
DIGITS = 6  # significant digits written
DIAGONAL = ("ixx", "iyy", "izz")


def fmt(v: float) -> str:
    """``v`` to :data:`DIGITS` significant digits."""
    return f"{v:.{DIGITS}g}"


def round_down(v: float) -> float:
    """The largest number of :data:`DIGITS` significant digits that is <= ``v`` (v > 0)."""
    exponent = Decimal(repr(v)).adjusted() - DIGITS + 1
    return float(Decimal(repr(v)).quantize(Decimal(1).scaleb(exponent), rounding=ROUND_FLOOR))


def _link_span(text: str, link: str, where: str) -> tuple[int, int]:
    m = re.search(rf'<link\s+name="{re.escape(link)}"\s*>(.*?)</link>', text, re.S)
    if not m:
        raise CalibrationError(f'{where}: the URDF has no <link name="{link}"> with a body')
    inner = re.search(r"<inertial>(.*?)</inertial>", m.group(1), re.S)
    if not inner:
        raise CalibrationError(f"{where}: link '{link}' has no <inertial>; add one first")
    return m.start(1) + inner.start(1), m.start(1) + inner.end(1)


def _set_attr(block: str, tag: str, attr: str, fn, where: str) -> str:
    pattern = re.compile(rf'(<{tag}\b[^>]*?\b{attr}=")([^"]*)(")', re.S)
    m = pattern.search(block)
    if not m:
        raise CalibrationError(f"{where}: no <{tag} {attr}=...> inside the <inertial>")
    return block[: m.start(2)] + fn(m.group(2)) + block[m.end(2) :]


def _element(parent, tag: str, where: str):
    """``parent``'s child ``tag``, or a CalibrationError naming what is missing."""
    child = parent.find(tag)
    if child is None:
        raise CalibrationError(f"{where}: no <{tag}> inside it; add one first")
    return child


def current_inertial(urdf_text: str, link: str) -> dict:
    """Mass [kg], com_x [m] and the six inertia entries [kg m^2] of ``link`` as written."""
    root = ET.fromstring(urdf_text)
    for el in root.findall("link"):
        inertial = el.find("inertial")
        if el.get("name") != link or inertial is None:
            continue
        where = f"link '{link}' <inertial>"
        inertia = _element(inertial, "inertia", where)
        origin = inertial.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        out = {"mass": float(_element(inertial, "mass", where).get("value", "nan")), "com_x": xyz[0]}
        for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
            out[key] = float(inertia.get(key, "0"))
        return out
    raise CalibrationError(f"URDF has no link '{link}' with an <inertial>")


def check_inertial(values: dict, sigmas: dict, link: str, sources: str) -> str | None:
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
    if p[0] + p[1] >= p[2]:
        return None
    excess = p[2] - p[0] - p[1]
    sigma = math.sqrt(sum(sigmas.get(k, 0.0) ** 2 for k in DIAGONAL))
    if any(values[k] != 0 for k in ("ixy", "ixz", "iyz")) or excess > TRIANGLE_SIGMAS * sigma:
        raise CalibrationError(
            f"{sources}: link '{link}' moments (ixx, iyy, izz) = ({values['ixx']:.4g}, "
            f"{values['iyy']:.4g}, {values['izz']:.4g}) kg m^2 violate the triangle inequality "
            f"I1 + I2 >= I3 ({p[0] + p[1]:.4g} < {p[2]:.4g}), by more than {TRIANGLE_SIGMAS:g} "
            "sigma; no rigid body has them: refused"
        )
    big = max(DIAGONAL, key=lambda k: values[k])
    others = sum(values[k] for k in DIAGONAL if k != big)
    note = (
        f"link '{link}': {big} {values[big]:.5g} exceeded the sum of the other two "
        f"moments by {excess:.2g} kg m^2 ({excess / sigma:.1f} sigma); set to {others:.5g} "
        "(triangle inequality, within the measurement error)"
    )
    values[big] = others
    return note


def written_values(values: dict) -> dict:
    """The values as they will be written (6 digits).

    The largest diagonal moment is rounded down where rounding to nearest would break
    the triangle inequality that the unrounded values meet.
    """
    out = {k: float(fmt(v)) for k, v in values.items()}
    if all(values[k] == 0 for k in ("ixy", "ixz", "iyz")):
        big = max(DIAGONAL, key=lambda k: out[k])
        others = sum(out[k] for k in DIAGONAL if k != big)
        if out[big] > others and values[big] <= sum(values[k] for k in DIAGONAL if k != big) * (1 + 1e-12):
            out[big] = round_down(others)
    return out


def _edit_block(block: str, written: dict, fields, where: str) -> str:
    for field in fields:
        value = written[field]
        if field == "mass":
            block = _set_attr(block, "mass", "value", lambda _s, v=value: fmt(v), where)
        elif field == "com_x":

            def com(s, v=value):
                parts = s.split()
                return " ".join([fmt(v), *parts[1:]]) if len(parts) == 3 else f"{fmt(v)} 0 0"

            block = _set_attr(block, "origin", "xyz", com, where)
        else:
            block = _set_attr(block, "inertia", field, lambda _s, v=value: fmt(v), where)
    return block


def edit_urdf(urdf, urdf_text: str, per_link: dict, provenance) -> tuple[str, list, list]:
    """Apply ``per_link``: link -> field -> (update, result path, result); returns (text, changes, notes)."""
    changes, notes = [], []
    for link, fields in per_link.items():
        try:
            old = current_inertial(urdf_text, link)
        except CalibrationError as e:
            raise CalibrationError(f"{urdf}: {e}") from e
        new = dict(old)
        for field, (u, rpath, _) in fields.items():
            if not math.isfinite(float(u["value"])):
                raise CalibrationError(f"{rpath}: {link}.{field} is not finite")
            new[field] = float(u["value"])
        sources = ", ".join(sorted({str(r) for _, r, _ in fields.values()}))
        sigmas = {f: float(u.get("sigma") or 0.0) for f, (u, _, _) in fields.items()}
        note = check_inertial(new, sigmas, link, sources)
        if note:
            notes.append(note)
        written = written_values(new)
        touched = [f for f in URDF_FIELDS if f in fields or written[f] != float(fmt(old[f]))]
        start, end = _link_span(urdf_text, link, str(urdf))
        block = _edit_block(urdf_text[start:end], written, touched, f"{urdf}: link '{link}'")
        urdf_text = urdf_text[:start] + block + urdf_text[end:]
        u0, r0, res0 = next(iter(fields.values()))
        for field in touched:
            u, rpath, res = fields.get(field, (dict(u0, sigma=None, unit="kg m^2"), r0, res0))
            if written[field] != old[field]:
                changes.append(
                    {
                        "file": str(urdf),
                        "target": f"link {link}",
                        "field": field,
                        "old": old[field],
                        "new": written[field],
                        "sigma": u.get("sigma"),
                        "unit": u.get("unit"),
                        **provenance(res, rpath),
                    }
                )
    return urdf_text, changes, notes
