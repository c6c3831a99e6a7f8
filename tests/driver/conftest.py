"""Shared helpers: fast test rigs (derived from the bundled ones) and small sets."""

import csv
from pathlib import Path

import numpy as np
import pytest

from pantomime.driver.rig import RIGS_DIR, load_rig
from pantomime.instructions import InstructionSet

NAMES = "DELT1 DELT2 DELT3 SUPSP INFSP SUBSC PECM1 LAT2 BIClong TRIlong BRA TRIlat".split()


def write_rig(tmp_path: Path, backend: str, **replace: str) -> Path:
    """The bundled rig with a quick approach (and quick BrainStem heartbeats, fast baud)."""
    text = (RIGS_DIR / f"default_{backend}.toml").read_text()
    edits = {"approach_speed = 0.5": "approach_speed = 5.0"}
    if backend == "brainstem":
        edits.update(
            {
                "baud = 9600": "baud = 115200",
                "heartbeat_timeout = 1.0": "heartbeat_timeout = 0.3",
                "heartbeat_period = 0.25": "heartbeat_period = 0.05",
            }
        )
    edits.update(replace)
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"rig_{backend}.toml"
    path.write_text(text)
    return path


@pytest.fixture
def maestro_rig(tmp_path):
    return load_rig(write_rig(tmp_path, "maestro"))


@pytest.fixture
def brainstem_rig(tmp_path):
    return load_rig(write_rig(tmp_path, "brainstem"))


def ramp_set(path: Path, duration: float = 0.4, top: float = 0.2, bump=None) -> Path:
    """All muscles from the safe pose 0 rad up to ``top`` [rad] over ``duration`` [s]."""
    t = np.linspace(0.0, duration, 9)
    values = np.outer(t / duration, np.full(12, top))
    if bump:
        row, col, value = bump
        values[row, col] = value
    InstructionSet(t, NAMES, values).to_csv(path)
    return path


def read_log(path: Path):
    """(comment lines, header, rows) of a drive log."""
    lines = path.read_text().splitlines()
    comments = [x for x in lines if x.startswith("#")]
    table = list(csv.reader(x for x in lines if not x.startswith("#")))
    header = table[0]
    rows = [dict(zip(header, x, strict=True)) for x in table[1:]]
    return comments, header, rows
