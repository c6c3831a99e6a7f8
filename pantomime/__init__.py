"""PANTOMIME: predict, drive and check the motion of a muscle-driven mechanical human arm.

Frames: the seed's inertial frame i is the world frame (x_i up, y_i to the skeleton's
right, z_i forward, origin at the shoulder centre). SI units throughout.
"""

from .arm import Arm, bundled_model_dir, load_arm
from .errors import (
    GravityError,
    InstructionSetError,
    ModelFileError,
    PantomimeError,
    SimulationError,
    StaticsError,
    TrajectoryFileError,
)
from .gravity import GravityProfile, parabolic_flight
from .instructions import InstructionSet
from .statics import holding_angles, moment_arms

__version__ = "0.1.0"

__all__ = [
    "Arm",
    "GravityError",
    "GravityProfile",
    "InstructionSet",
    "InstructionSetError",
    "ModelFileError",
    "PantomimeError",
    "SimulationError",
    "StaticsError",
    "TrajectoryFileError",
    "bundled_model_dir",
    "holding_angles",
    "load_arm",
    "moment_arms",
    "parabolic_flight",
]
