"""The numba options of the compiled kernels, in one place (why each: docs/performance.md, "Compiling").

- ``cache=True``: compiled once per installation, then loaded from numba's on-disk cache.
- ``error_model="numpy"``: a division by zero gives inf or NaN (which the state check
  reports as "not finite") instead of a compiled ``ZeroDivisionError`` branch at every
  division.
- :func:`internal` functions, called only from other compiled functions, also run without
  numba's reference counting (``_nrt=False``, see :mod:`pantomime.numerics.kernels`) and
  get no Python or C wrapper (``no_cpython_wrapper``, ``no_cfunc_wrapper``): unboxing a
  dozen array arguments from Python objects is a sizeable piece of compiled code, lowered
  and optimised for nothing.
"""

from __future__ import annotations

from numba import njit

#: options of every compiled function of the package
ENTRY = {"cache": True, "error_model": "numpy"}
#: options of the functions only compiled code calls, but which need numba's runtime (to read a structref)
WITHOUT_WRAPPERS = {**ENTRY, "no_cpython_wrapper": True, "no_cfunc_wrapper": True}
#: options of the functions only compiled code calls
INTERNAL = {**WITHOUT_WRAPPERS, "_nrt": False}


def internal(function):
    """Compile ``function`` with the :data:`INTERNAL` options (a decorator)."""
    return njit(**INTERNAL)(function)
