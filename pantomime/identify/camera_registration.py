"""The camera registration an identification found, carried to the lab iteration (``correct --registration``).

``identify fit`` fits the error of the landmarks' registration of each camera set-up with
the arm (:class:`pantomime.identify.fit.Identification` ``nuisance``); ``report.json``
carries it (:func:`registration_record`) and ``pantomime correct --registration`` reads it
back (:func:`read_registration`) as the prior of the camera's errors for the same camera and
landmarks (:mod:`pantomime.design.camera_errors`). Frames and units: ``omega`` [rad] and
``tau`` [m] in the inertial frame, observed = true + omega x true + tau.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def identified_camera(identification, data, name: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(mean (6,), covariance (6, 6)) of a camera's registration error (omega [rad], tau [m]) an identification found.

    The error of the landmarks' registration of ``data``'s set-up ``name`` (default: its only
    one), fitted with the arm from holds in many poses (:class:`pantomime.identify.fit.Identification`
    ``nuisance``, its covariance mapped from the whitened ``x``): the lab iteration's prior for
    the same camera and landmarks (:mod:`pantomime.design.camera_errors`).
    """
    from .errors import IdentifyError

    names = list(data.registrations)
    if name is None and len(names) != 1:
        raise IdentifyError(f"the identification has {len(names)} camera set-ups ({', '.join(names)}); name one")
    name = names[0] if name is None else name
    omega, tau = identification.nuisance[0][name]
    F = np.linalg.cholesky(data.registrations[name].covariance)  # x's registration block is whitened by it
    k = identification.r + 6 * names.index(name)
    P = identification.covariance[k : k + 6, k : k + 6]
    return np.concatenate([omega, tau]), F @ P @ F.T


def registration_record(identification, data) -> dict:
    """{set-up: its registration error's mean and covariance} for ``identify fit``'s report.json (SI units)."""
    out = {}
    for name in data.registrations:
        mean, cov = identified_camera(identification, data, name)
        out[name] = {"omega_rad": mean[:3].tolist(), "tau_m": mean[3:].tolist(), "covariance": cov.tolist()}
    return out


def read_registration(path, name: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(mean, covariance) of a set-up's registration error from ``identify fit``'s report.json (module docstring)."""
    import json

    from .errors import IdentifyError

    try:
        regs = json.loads(Path(path).read_text(encoding="utf-8"))["registration"]
        name = name or (next(iter(regs)) if len(regs) == 1 else None)
        if name is None:
            raise ValueError(f"{len(regs)} camera set-ups ({', '.join(regs)}); one is needed")
        entry = regs[name]
        mean = np.array(entry["omega_rad"] + entry["tau_m"], dtype=float)
        cov = np.array(entry["covariance"], dtype=float)
        if mean.shape != (6,) or cov.shape != (6, 6) or not np.all(np.isfinite(cov)):
            raise ValueError("omega_rad and tau_m must have 3 numbers each, covariance 6 x 6")
    except (OSError, ValueError, KeyError, TypeError, StopIteration) as e:
        raise IdentifyError(
            f"--registration {path}: not an identify fit report.json with a registration ({e})"
        ) from None
    return mean, cov


__all__ = ["identified_camera", "read_registration", "registration_record"]
