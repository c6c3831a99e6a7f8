"""Design instruction sets: from a desired motion to servo commands, for any arm and any gravity.

Python: :func:`design` (arm, target, gravity -> :class:`Design`), targets from
:func:`gesture` or :func:`read_target`. Command line: ``pantomime design``.
Pipeline and modules: :mod:`.designer`.
"""

from .designer import Design, DesignOptions, design
from .gestures import GESTURES, gesture
from .targets import HandTarget, JointTarget, hand_key_poses, joint_key_poses, read_target

__all__ = [
    "GESTURES",
    "Design",
    "DesignOptions",
    "HandTarget",
    "JointTarget",
    "design",
    "gesture",
    "hand_key_poses",
    "joint_key_poses",
    "read_target",
]
