"""Shared fixtures of the issue-7 tests: the bundled arm, the reach set and short predictions."""

from pathlib import Path

import numpy as np
import pytest

from pantomime import InstructionSet, load_arm
from pantomime.simulation import simulate

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "pantomime" / "observe" / "examples"
REACH = ROOT / "pantomime" / "sets" / "reach.csv"
DURATION = 3.0  # [s] of the reach set: rest, then the arm rises (the motion the tests need)
RATE = 100.0  # [Hz] prediction samples


@pytest.fixture(scope="session")
def arm():
    return load_arm()


@pytest.fixture(scope="session")
def reach():
    return InstructionSet.from_csv(REACH)


@pytest.fixture(scope="session")
def nominal(arm, reach):
    return simulate(arm, reach, 9.81, duration=DURATION, sample_rate=RATE)


@pytest.fixture()
def rng():
    return np.random.default_rng(20261213)
