"""Calibration: raw measurements (CSV) -> fitted parameters with 1-sigma -> model files.

One module per measurement (``pendulum``, ``torsion``, ``hooke``, ``geometry``,
``servo``), ``apply`` and ``records`` for writing the results into the URDF and the
muscle file; the command line is ``pantomime calibrate ...`` (``cli``). Workflow:
``docs/calibration.md``; how to measure: ``calibration/PROTOCOL.md``.
"""

from .apply import ApplyReport, apply_results
from .errors import CalibrationDataError, CalibrationError, CalibrationFitError
from .estimate import Estimate
from .geometry import fit_geometry
from .hooke import fit_hooke
from .pendulum import amplitude_factor, fit_pendulum
from .results import CalibrationResult, load_result, save_result
from .servo import fit_servo
from .torsion import bifilar_inertia, fit_torsion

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
