"""Helpers of the calibration tests (import as ``calib_helpers``)."""

from __future__ import annotations

from pathlib import Path


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def replace_line(text: str, start: str, new: str) -> str:
    """Replace the first line starting with ``start`` by ``new``."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith(start):
            lines[i] = new
            return "\n".join(lines) + "\n"
    raise KeyError(start)


REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "calibration" / "data"
