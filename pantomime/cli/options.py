"""Options and argument checks shared by the subcommands.

The one place for the command line's checks of numbers and their physical ranges: the
subcommands use these ``type=`` functions, so argparse refuses a bad value, naming its
unit and range, before any work starts (or any byte reaches a servo).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path


def number(
    low: float | None = None,
    high: float | None = None,
    unit: str = "",
    *,
    low_inclusive: bool = False,
    integer: bool = False,
) -> Callable[[str], float]:
    """An argparse ``type=``: a finite number in (low, high] (``[low`` with ``low_inclusive``), in ``unit``."""
    unit_text = f" [{unit}]" if unit else ""
    bounds = f"{'[' if low_inclusive else '('}{'-inf' if low is None else f'{low:g}'}, "
    bounds += f"{'inf' if high is None else f'{high:g}'}{']' if high is not None else ')'}"

    def check(text: str):
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not {'a whole' if integer else 'a'} number{unit_text}"
            ) from None
        too_low = low is not None and (value < low if low_inclusive else value <= low)
        if not math.isfinite(value) or too_low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{text}{unit_text} must be in {bounds}")
        return value

    check.__name__ = "integer" if integer else "number"
    return check


positive = number(0.0)
non_negative_int = number(0, low_inclusive=True, integer=True)


def model_options(parser: argparse.ArgumentParser) -> None:
    """The arm, integrator and output-rate options of every command that predicts a motion."""
    parser.add_argument("--urdf", type=Path, help="arm URDF (default: the bundled arm, urdf/pantomime_arm.urdf)")
    parser.add_argument("--muscles", type=Path, help="muscle file (default: muscles.toml beside the URDF)")
    parser.add_argument(
        "--tol", type=number(0.0, 1.0), default=None, help="integrator tolerance, relative (default 1e-7)"
    )
    parser.add_argument(
        "--servo",
        choices=("ideal", "servo"),
        default="ideal",
        help="servo model: ideal (lambda = command) or servo (speed and stall limited)",
    )
    parser.add_argument(
        "--rate", type=number(0.0, unit="Hz"), default=100.0, help="output samples per second [Hz] (default 100)"
    )
    parser.add_argument(
        "--shoulder",
        choices=("spherical", "euler"),
        default="spherical",
        help="shoulder form of the model (default spherical: no gimbal lock)",
    )
