"""Numerical machinery: the integrator and the compiled hot path.

- :mod:`.integrator`: drives the adaptive Runge-Kutta method and the per-step checks.
- :mod:`.dopri5`: Dormand-Prince 5(4), compiled as a state machine.
- :mod:`.manifold_chart`: local charts of the configuration manifold (quaternion shoulder).
- :mod:`.kernels`: the compiled force pass (kinematics, cords, bone stops, schedules).
- :mod:`.compiled_cache`: keeps numba's on-disk cache consistent across those files.

Importing this package switches numba's error colouring off (below), unless the
environment says otherwise.
"""

import os

# Where colorama is installed numba colours its typing errors through it, wrapping the
# terminal's streams for each message; a first run's typing tries ~29,000 overload templates
# that fail, and colouring their messages took 3-4 % of its compile (docs/performance.md).
# numba's own switch, read at numba's first import, so set here, before any of this package's
# modules imports numba; it is inherited by child processes. A user's value is kept: any
# non-empty one disables the colours, an empty one keeps them.
os.environ.setdefault("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "1")
