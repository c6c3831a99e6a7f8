"""Calibration: raw measurements (CSV) -> fitted parameters with 1-sigma -> model files.

One module per measurement (``pendulum``, ``torsion``, ``hooke``, ``geometry``,
``servo``), ``apply`` and ``records`` for writing the results into the URDF and the
muscle file; the command line is ``pantomime calibrate ...`` (``cli``). Workflow:
``docs/calibration.md``; how to measure: ``calibration/PROTOCOL.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_attributes
from .errors import CalibrationDataError, CalibrationError, CalibrationFitError

#: public name -> module that defines it (imported on first access)
_LAZY = {
    "ApplyReport": ".apply",
    "CalibrationResult": ".results",
    "Estimate": ".estimate",
    "amplitude_factor": ".pendulum",
    "apply_results": ".apply",
    "bifilar_inertia": ".torsion",
    "fit_geometry": ".geometry",
    "fit_hooke": ".hooke",
    "fit_pendulum": ".pendulum",
    "fit_servo": ".servo",
    "fit_torsion": ".torsion",
    "load_result": ".results",
    "save_result": ".results",
}

__all__ = [
    "ApplyReport",
    "CalibrationDataError",
    "CalibrationError",
    "CalibrationFitError",
    "CalibrationResult",
    "Estimate",
    "amplitude_factor",
    "apply_results",
    "bifilar_inertia",
    "fit_geometry",
    "fit_hooke",
    "fit_pendulum",
    "fit_servo",
    "fit_torsion",
    "load_result",
    "save_result",
]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

if TYPE_CHECKING:  # for type checkers and IDEs: the same names, eagerly
    from .apply import ApplyReport, apply_results
    from .estimate import Estimate
    from .geometry import fit_geometry
    from .hooke import fit_hooke
    from .pendulum import amplitude_factor, fit_pendulum
    from .results import CalibrationResult, load_result, save_result
    from .servo import fit_servo
    from .torsion import bifilar_inertia, fit_torsion
