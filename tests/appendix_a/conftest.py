"""Shared fixtures of the Appendix A tests (this directory is on sys.path for its helpers)."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / "data"
SEED_URDF = DATA / "seed_arm.urdf"
SEED_MUSCLES = DATA / "seed_muscles.toml"


@pytest.fixture(scope="session")
def seed_arm():
    """The seed-idealised test arm, Euler shoulder (q = the seed's phi, theta1, psi, theta2)."""
    from pantomime import load_arm

    return load_arm(SEED_URDF, SEED_MUSCLES, shoulder="euler")
