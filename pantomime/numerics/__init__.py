"""Numerical machinery: the integrator and the compiled hot path.

- :mod:`.integrator`: drives the adaptive Runge-Kutta method and the per-step checks.
- :mod:`.dopri5`: Dormand-Prince 5(4), compiled as a state machine.
- :mod:`.manifold_chart`: local charts of the configuration manifold (quaternion shoulder).
- :mod:`.kernels`: the compiled force pass (kinematics, cords, bone stops, schedules).
- :mod:`.compiled_cache`: keeps numba's on-disk cache consistent across those files.
"""
