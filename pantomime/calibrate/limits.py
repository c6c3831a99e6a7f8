"""Plausibility bounds of raw measurements (SI units).

Values outside these ranges are almost always a unit slip (centimetres for metres,
degrees for radians, grams for kilograms) or a typing error, so the readers refuse
them with the file and line and say which unit is expected.
"""

MASS = (0.0, 20.0)  # [kg] a bone, a servo, a whole arm
LENGTH = (0.0, 1.5)  # [m] any length on the arm or its rigs
PERIOD = (0.0, 20.0)  # [s] pendulum and torsion periods
AMPLITUDE = (0.0, 1.0)  # [rad] swing amplitude (57 deg); more is likely degrees
GRAVITY = (9.7, 9.9)  # [m/s^2] local g on the ground
THREAD_LENGTH = (0.0, 5.0)  # [m] bifilar threads
FORCE = (0.0, 500.0)  # [N] tubing and cord forces
PULSE = (400.0, 2600.0)  # [us] RC servo pulse widths (hardware.md: 0.5-2.5 ms)
ANGLE = (-7.0, 7.0)  # [rad] horn or joint angle; beyond 2 pi is likely degrees
TURNS = (0.0, 50.0)  # horn turns

CM_HINT = "give metres [m] (a value this large is likely centimetres or millimetres)"
DEG_HINT = "give radians [rad] (a value this large is likely degrees)"
