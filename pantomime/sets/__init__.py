"""Bundled instruction sets for the default arm: reach, wave and salute, each in three versions.

Every set is designed for the bundled arm by :mod:`pantomime.design` (``pantomime design``)
from the gesture of the same name (:mod:`pantomime.design.gestures`), starts from the
arm's rest pose at equilibrium, and says in its header what it was designed for:

- ``NAME.csv``: the laboratory, 1 g (9.81 m/s^2 along -x_i);
- ``NAME_0g.csv``: weightlessness;
- ``NAME_flight.csv``: the built-in parabola (``--gravity parabola``): the start pose held
  through the 1.8 g pull-up, the gesture in the 0 g window, held through the pull-out.

Rebuild them for the bundled arm with ``python -m pantomime.sets.build``; for a
calibrated arm, ``pantomime design bundled --urdf ... --muscles ... --out DIR``.
"""

from pathlib import Path

SET_NAMES = ("reach", "wave", "salute")
#: version suffix -> the gravity setting it is designed for
VERSIONS = {"": "9.81", "_0g": "0", "_flight": "parabola"}


def set_path(name: str, version: str = "") -> Path:
    """Path of a bundled set: ``name`` in SET_NAMES, ``version`` a key of VERSIONS ('' = 1 g)."""
    if name not in SET_NAMES:
        raise ValueError(f"no bundled set '{name}'; choose from {SET_NAMES}")
    if version not in VERSIONS:
        raise ValueError(f"no version '{version}' of the bundled sets; choose from {tuple(VERSIONS)}")
    return Path(__file__).resolve().parent / f"{name}{version}.csv"
