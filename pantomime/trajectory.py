"""Predicted motions: the :class:`Trajectory` record, its CSV file format and its plots.

CSV (``docs/trajectory-file.md``): ``#`` header lines with the format name, model files,
gravity, servo model, tolerance and status; then one column per quantity, unit in
brackets, inertial frame for every vector.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import TrajectoryFileError
from .physics.bone_stops import STOP_NAMES
from .table import CsvTable, write_csv

FORMAT = "pantomime-trajectory/1"
EULER_NAMES = ("phi", "theta1", "psi", "theta2")
FRAME = "inertial i (x up, y to the skeleton's right, z forward, origin at the shoulder)"
ENERGY_NAMES = ("kinetic", "gravitational", "elastic", "stops", "servo_work", "dissipated")


@dataclass
class Trajectory:
    """A predicted (or re-read) motion, sampled at times ``t``.

    Attributes:
        t: sample times [s], shape (N,).
        q: configurations (Pinocchio form of the arm that made it), (N, nq).
        v: velocities, (N, nv) [rad/s].
        euler: the seed's (phi, theta1, psi, theta2) [rad], unwrapped in time, (N, 4).
        hand: hand point [m], inertial frame, (N, 3).
        muscle_names: muscle order of the per-muscle arrays.
        lam: horn angles [rad], (N, m). tension: [N]. stretch: path length minus
            unstretched length = the seed's degree of contraction [m]. length: path
            length [m]. servo_torque: tension x horn radius [N m].
        energy: name -> (N,) [J]: kinetic, gravitational, elastic, stops, servo_work
            (work done by the servos since t0), dissipated (by dampers since t0).
        stop_penetration: (N, 3) [rad] for STOP_NAMES (0 = not touching).
        servo_stalled: (N, m) bool, load torque at or above stall.
        metadata: header fields (model files, gravity, servo model, tolerance, status).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    euler: np.ndarray
    hand: np.ndarray
    muscle_names: tuple[str, ...]
    lam: np.ndarray
    tension: np.ndarray
    stretch: np.ndarray
    length: np.ndarray
    servo_torque: np.ndarray
    energy: dict[str, np.ndarray]
    stop_penetration: np.ndarray
    servo_stalled: np.ndarray
    metadata: dict[str, str] = field(default_factory=dict)

    @property
    def degree_of_contraction(self) -> np.ndarray:
        """The seed's degree of contraction: muscle length minus resting length [m] (= stretch)."""
        return self.stretch

    @property
    def total_energy(self) -> np.ndarray:
        """Mechanical energy T + U_gravity + U_elastic + U_stops [J]."""
        e = self.energy
        return e["kinetic"] + e["gravitational"] + e["elastic"] + e["stops"]

    def stop_events(self) -> list[tuple[float, str, float]]:
        """(time [s], stop name, largest penetration [rad]) for each contact with a bone stop."""
        events = []
        for k, name in enumerate(STOP_NAMES):
            touching = self.stop_penetration[:, k] > 0
            edges = np.flatnonzero(np.diff(np.concatenate([[0], touching.astype(int), [0]])))
            for start, end in zip(edges[::2], edges[1::2]):
                events.append((float(self.t[start]), name, float(self.stop_penetration[start:end, k].max())))
        return sorted(events)

    # ------------------------------------------------------------------ CSV
    def columns(self) -> list[tuple[str, np.ndarray]]:
        """(header, column) pairs in file order."""
        cols = [("t [s]", self.t)]
        cols += [(f"q{k} [-]", self.q[:, k]) for k in range(self.q.shape[1])]
        cols += [(f"v{k} [rad/s]", self.v[:, k]) for k in range(self.v.shape[1])]
        cols += [(f"{name} [rad]", self.euler[:, k]) for k, name in enumerate(EULER_NAMES)]
        cols += [(f"hand_{axis} [m]", self.hand[:, k]) for k, axis in enumerate("xyz")]
        per_muscle = (
            ("lambda", "rad", self.lam),
            ("tension", "N", self.tension),
            ("stretch", "m", self.stretch),
            ("length", "m", self.length),
            ("servo_torque", "N m", self.servo_torque),
            ("stalled", "-", self.servo_stalled.astype(float)),
        )
        for label, unit, array in per_muscle:
            cols += [(f"{label}_{name} [{unit}]", array[:, j]) for j, name in enumerate(self.muscle_names)]
        cols += [(f"energy_{name} [J]", self.energy[name]) for name in ENERGY_NAMES]
        cols += [(f"stop_{name} [rad]", self.stop_penetration[:, k]) for k, name in enumerate(STOP_NAMES)]
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Write the trajectory atomically (a crash never leaves half a file); returns the path."""
        cols = self.columns()
        data = np.column_stack([c for _, c in cols])
        meta = {"format": FORMAT, "frame": FRAME, **self.metadata}
        return write_csv(path, [name for name, _ in cols], ([f"{x:.12g}" for x in row] for row in data), meta=meta)

    @classmethod
    def from_csv(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`to_csv`."""
        table = CsvTable.read(path, TrajectoryFileError)
        metadata = {key: value for key, (value, _line) in table.meta.items()}
        if metadata.get("format") != FORMAT:
            table.fail(f"not a PANTOMIME trajectory (expected '# format: {FORMAT}')", fix="pass a file simulate wrote")
        table.need_rows(1, "the run wrote no sample; run it again")
        header = [c.label for c in table.columns]
        data = table.numbers()
        col = {name: data[:, k] for k, name in enumerate(header)}
        names = tuple(h[len("tension_") :].split(" [")[0] for h in header if h.startswith("tension_"))
        del metadata["format"]
        metadata.pop("frame", None)
        try:
            return cls._from_columns(col, header, names, metadata)
        except KeyError as e:
            table.fail(f"missing column {e}", table.header_line, fix="pass a file simulate wrote, unedited")

    @classmethod
    def _from_columns(
        cls, col: dict[str, np.ndarray], header: list[str], names: tuple[str, ...], metadata
    ) -> Trajectory:
        return cls(
            t=col["t [s]"],
            q=np.column_stack([col[h] for h in header if h.startswith("q") and h.endswith("[-]")]),
            v=np.column_stack(
                [col[h] for h in header if h.startswith("v") and h.endswith("[rad/s]") and h[1].isdigit()]
            ),
            euler=np.column_stack([col[f"{n} [rad]"] for n in EULER_NAMES]),
            hand=np.column_stack([col[f"hand_{a} [m]"] for a in "xyz"]),
            muscle_names=names,
            lam=np.column_stack([col[f"lambda_{n} [rad]"] for n in names]),
            tension=np.column_stack([col[f"tension_{n} [N]"] for n in names]),
            stretch=np.column_stack([col[f"stretch_{n} [m]"] for n in names]),
            length=np.column_stack([col[f"length_{n} [m]"] for n in names]),
            servo_torque=np.column_stack([col[f"servo_torque_{n} [N m]"] for n in names]),
            energy={n: col[f"energy_{n} [J]"] for n in ENERGY_NAMES},
            stop_penetration=np.column_stack([col[f"stop_{n} [rad]"] for n in STOP_NAMES]),
            servo_stalled=np.column_stack([col[f"stalled_{n} [-]"] for n in names]) > 0.5,
            metadata=metadata,
        )
