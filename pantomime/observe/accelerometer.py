"""Gravity for the flight case from the aircraft's accelerometer log.

An accelerometer measures the **specific force** f = a - g [m/s^2] (its acceleration
relative to free fall): at rest on the ground it reads +9.81 m/s^2 *upwards*, in free
fall 0. In the cabin-fixed frame of the arm, the apparent gravity that moves the arm
is g - a = **-f**, so::

    g_i(t) = -R_i_s f_s(t)

with ``f_s`` the log's (ax, ay, az) in the sensor's axes and ``R_i_s`` the sensor's
mounting rotation (sensor axes as columns in the arm's frame i: x up, y right, z
forward). Default: the sensor mounted with its axes along the arm's (R = identity).
The cabin's rotation (pitch rate of a few deg/s during a parabola) is neglected: its
centrifugal and Euler terms at the hand (0.7 m from the shoulder) are below 1e-3 g.

Log layout (units in the header, m/s^2 or g)::

    # sensor: ...
    Time (s),ax (g),ay (g),az (g)

The converted file is the gravity CSV the core reads: ``t [s],gx [m/s^2],gy [m/s^2],gz [m/s^2]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..physics import gravity as gravity_file
from .errors import ObservationError
from .registration import RigidTransform
from .table import read_table


def read_accelerometer(path: str | Path, units: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] (N,) and specific force [m/s^2] (N, 3) in the sensor's axes."""
    table = read_table(path)
    t = table.time()
    cols = [table.need(f"a{a}", f"a{a}", f"f{a}", a) for a in "xyz"]
    return t, np.column_stack([table.si(c, "acceleration", units) for c in cols])


def gravity_from_specific_force(f_s: np.ndarray, rotation_i_s: np.ndarray | None = None) -> np.ndarray:
    """Apparent gravity [m/s^2] in the inertial frame i: ``-R_i_s f_s`` (see the module docstring)."""
    r = np.eye(3) if rotation_i_s is None else RigidTransform(rotation_i_s, np.zeros(3), "sensor mounting").rotation
    return -np.asarray(f_s, dtype=float) @ r.T


def write_gravity_csv(t: np.ndarray, g_i: np.ndarray, path: str | Path, source: str = "") -> Path:
    """Write the core's gravity CSV (``pantomime.physics.gravity.from_csv`` reads it back); returns the path."""
    comment = f"gravity in the inertial frame i, = -(specific force) of {source or 'an accelerometer log'}"
    return gravity_file.to_csv(path, t, g_i, [comment])


def convert(log: str | Path, out: str | Path, units: str | None = None, rotation_i_s=None) -> Path:
    """Accelerometer log -> gravity CSV for ``--gravity``; refuses a log whose magnitude is absurd."""
    t, f_s = read_accelerometer(log, units)
    big = np.flatnonzero(np.linalg.norm(f_s, axis=1) > 5 * 9.80665)
    if big.size:
        raise ObservationError(
            f"|a| = {np.linalg.norm(f_s[big[0]]):.3g} m/s^2 (> 5 g) at t = {t[big[0]]:g} s",
            log,
            fix="check the unit (--accel-units g if the log is in g) or remove the spike",
        )
    return write_gravity_csv(t, gravity_from_specific_force(f_s, rotation_i_s), out, Path(log).name)
