"""Provenance records and backups written by ``pantomime calibrate apply``.

Each apply writes ``<records>/<stamp>-apply.json`` listing every changed value (model
file, where, old and new value, 1-sigma, unit, result file, raw data file, fit date,
residual) and copies the previous model files to ``<records>/backups/<stamp>/``, from
which they can be restored by copying them back.
"""

from __future__ import annotations

import datetime as _dt
import json
import shutil
from pathlib import Path

RECORD_FORMAT = "pantomime-calibration-record/1"


def stamp(now: _dt.datetime | None = None) -> str:
    """A UTC timestamp usable in file names, e.g. 20250101T120000Z."""
    now = now or _dt.datetime.now(_dt.timezone.utc)
    return now.strftime("%Y%m%dT%H%M%SZ")


def unique_stamp(records_dir: Path) -> str:
    """A timestamp not used yet in ``records_dir`` (suffix -2, -3, ... within one second)."""
    base = stamp()
    candidate, n = base, 1
    while (records_dir / f"{candidate}-apply.json").exists() or (records_dir / "backups" / candidate).exists():
        n += 1
        candidate = f"{base}-{n}"
    return candidate


def backup(files: list[Path], records_dir: Path, tag: str) -> list[Path]:
    """Copy ``files`` to ``records_dir/backups/tag/``; returns the copies."""
    target = records_dir / "backups" / tag
    target.mkdir(parents=True, exist_ok=True)
    out = []
    for f in files:
        dest = target / f.name
        shutil.copy2(f, dest)
        out.append(dest)
    return out


def write_record(records_dir: Path, tag: str, record: dict) -> Path:
    """Write the provenance record JSON; returns its path."""
    records_dir.mkdir(parents=True, exist_ok=True)
    path = records_dir / f"{tag}-apply.json"
    path.write_text(json.dumps({"format": RECORD_FORMAT, **record}, indent=2) + "\n", encoding="utf-8")
    return path
