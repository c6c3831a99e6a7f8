"""Exceptions of PANTOMIME: one base class, one subclass per kind of bad input or failure.

Every message names the file (and line, row, column or field where one exists) and
says how to fix the problem.
"""

from __future__ import annotations


class PantomimeError(Exception):
    """Base class of every error PANTOMIME raises on purpose."""


class ModelFileError(PantomimeError, ValueError):
    """A URDF or muscle file is malformed or describes something unphysical."""


class InstructionSetError(PantomimeError, ValueError):
    """An instruction set (servo angles versus time) is malformed or out of range."""


class TrajectoryFileError(PantomimeError, ValueError):
    """A trajectory CSV cannot be read back."""


class GravityError(PantomimeError, ValueError):
    """A gravity setting (number, vector or time-series file) is invalid."""


class SimulationError(PantomimeError, RuntimeError):
    """The integration stopped on a non-physical state; ``trajectory`` holds what was computed.

    Attributes:
        trajectory: the :class:`~pantomime.trajectory.Trajectory` up to the failure.
        time: simulation time of the failure [s].
    """

    def __init__(self, message: str, trajectory=None, time: float | None = None):
        super().__init__(message)
        self.trajectory = trajectory
        self.time = time


class StaticsError(PantomimeError, ValueError):
    """No servo angles hold the requested pose within the muscles' constraints."""


class DesignError(PantomimeError, ValueError):
    """No instruction set can make the arm follow the target (unreachable, past a stop, beyond the servos).

    The message names the times [s] and the reason; ``problems`` lists them one per line.
    """

    def __init__(self, message: str, problems: tuple[str, ...] = ()):
        super().__init__(message)
        self.problems = problems
