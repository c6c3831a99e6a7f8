"""The arm and its files: URDF and muscle-file loading, frames, poses, MJCF export.

- :mod:`.arm`: :class:`~.arm.Arm` and :func:`~.arm.load_arm` (Pinocchio model + muscles).
- :mod:`.urdf`: URDF -> Pinocchio (the seed's Euler form, or one spherical shoulder).
- :mod:`.muscle_file`: the muscle file (TOML): muscles, tubing, servos, stops, rest pose.
- :mod:`.frames`: the seed's rotations (A1-A4, A6) and Euler-angle conversions.
- :mod:`.poses`: anatomical poses (elevation, plane, twist) to the seed's angles.
- :mod:`.mjcf`: the arm written as MuJoCo MJCF.
"""
