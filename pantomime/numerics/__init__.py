"""Numerical machinery: the integrator and the compiled hot path.

- :mod:`.integrator`: drives the adaptive Runge-Kutta method and the per-step checks.
- :mod:`.dopri5`: Dormand-Prince 5(4), compiled as a state machine.
- :mod:`.manifold_chart`: local charts of the configuration manifold (quaternion shoulder).
- :mod:`.kernels`: the compiled force pass (kinematics, cords, bone stops, schedules).
- :mod:`.compiled_cache`: keeps numba's on-disk cache consistent across those files.
"""

import os

# numba colours its typing errors through colorama, which wraps the terminal's streams each
# time one is formatted; typing tries ~28,000 overload templates that fail, and their
# messages took ~4 % of a first run's compile (docs/performance.md). numba's own switch,
# read when numba is first imported; a user's setting stands.
os.environ.setdefault("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "1")
