"""The lab-runs manifest: what to drive, and (once filled in) what was observed.

``pantomime identify plan`` writes one with the sets to drive; the lab fills in each run's
``observed`` file and ``sync``; ``pantomime identify`` reads it. TOML, paths relative to
the manifest, SI units::

    format = "pantomime-lab-runs/1"
    target = "reach, 0 g"            # what the runs were chosen for (a comment for people)

    [registration.camera]            # one per camera set-up: landmarks or a given transform
    landmarks = "landmarks.csv"      # or: transform = "camera.json"
    pose_sigma = 0.003               # [rad] the goniometer's 1-sigma per angle (default 0.003)
    landmark_sigma = 0.001           # [m] a digitised landmark's 1-sigma per axis (default 0.001)

    [[run]]
    name = "holds1"
    kind = "holds"                   # still windows of a driven set (each a static hold)
    set = "sets/holds1.csv"          # or drive_log = "logs/holds1.csv" (the commands as sent)
    gravity = 9.81                   # [m/s^2] down, or a gravity CSV
    windows = [[6.0, 8.0], [14.0, 16.0]]   # [s] set time: the arm held still and recorded
    poses = [[-90, 60, 180, 45], ...]      # [deg] the poses planned (a start for the fit), optional
    observed = "observed/holds1.trc" # FILL IN: hand and elbow markers (.trc, .c3d)
    registration = "camera"
    sync = 1.23                      # FILL IN: camera time [s] of the stream's first frame
    noise = 0.001                    # [m] per axis per frame (default: from the frames' scatter)

    [[run]]
    name = "reach_1g"
    kind = "motion"                  # the whole driven motion
    role = "validate"                # "fit" (default) or "validate": predicted, not fitted
    ...
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

from ..table import write_text_atomic
from .errors import ManifestError

FORMAT = "pantomime-lab-runs/1"
KINDS = ("holds", "motion")
ROLES = ("fit", "validate")
#: a registration's optional 1-sigmas: key -> (largest accepted, unit)
SIGMAS = {"pose_sigma": (0.2, "rad"), "landmark_sigma": (0.05, "m")}


@dataclass(frozen=True)
class RunEntry:
    """One run of the manifest (paths resolved against the manifest's folder).

    Attributes:
        name: unique name. kind: 'holds' or 'motion'. role: 'fit' or 'validate'.
        set: the instruction set driven (or None with a drive log). drive_log: its log.
        gravity: gravity setting. windows: [(start, end)] [s] set time of the still holds.
        poses: planned seed angles [rad] per window (Newton's start), or ().
        observed: the observation file (None until the lab fills it in).
        registration: the camera set-up's name. sync: camera time of the first frame [s].
        offset: set time minus camera time [s], instead of sync. noise: [m] per axis or None.
        servo: the servo model ('ideal' or 'servo').
    """

    name: str
    kind: str
    set: Path | None
    gravity: object = 9.81
    role: str = "fit"
    drive_log: Path | None = None
    windows: tuple[tuple[float, float], ...] = ()
    poses: tuple[tuple[float, ...], ...] = ()
    observed: Path | None = None
    registration: str = "camera"
    sync: float | None = None
    offset: float | None = None
    noise: float | None = None
    servo: str = "ideal"


@dataclass(frozen=True)
class Manifest:
    """A lab-runs manifest.

    Attributes:
        path: the file. runs: its runs. registrations: name -> {"landmarks": Path} or {"transform": Path}.
        target: what the runs were planned for. lab_time: planned lab time [s].
    """

    path: Path
    runs: tuple[RunEntry, ...]
    registrations: dict = field(default_factory=dict)
    target: str = ""
    lab_time: float = 0.0


def _number(value, where: str, path: Path, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ManifestError(f"{where} = {value!r} is not a number", path)
    if positive and not value > 0:
        raise ManifestError(f"{where} = {value} must be > 0", path)
    return float(value)


def _sigma(value, where: str, high: float, unit: str, path: Path) -> float:
    """A stated 1-sigma: a number in (0, high] [unit], or a ManifestError naming the field."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value <= high:
        raise ManifestError(f"{where} = {value!r}: give a 1-sigma in (0, {high:g}] {unit}", path)
    return float(value)


def _run(table: dict, k: int, path: Path) -> RunEntry:
    where = f"[[run]] #{k + 1}" + (f" ({table['name']})" if "name" in table else "")
    base = path.parent
    name = table.get("name")
    if not isinstance(name, str) or not name:
        raise ManifestError(f'{where}: needs name = "..."', path)
    kind = table.get("kind")
    if kind not in KINDS:
        raise ManifestError(f"{where}: kind = {kind!r}; choose one of {KINDS}", path)
    role = table.get("role", "fit")
    if role not in ROLES:
        raise ManifestError(f"{where}: role = {role!r}; choose one of {ROLES}", path)
    if "set" not in table and "drive_log" not in table:
        raise ManifestError(f'{where}: give set = "SET.csv" or drive_log = "LOG.csv" (what was driven)', path)
    windows = tuple(tuple(_number(v, f"{where}.windows", path) for v in w) for w in table.get("windows", []))
    if kind == "holds" and (not windows or any(len(w) != 2 or not w[0] < w[1] for w in windows)):
        raise ManifestError(f"{where}: a holds run needs windows = [[start, end], ...] [s], start < end", path)
    poses = tuple(tuple(_number(v, f"{where}.poses", path) for v in p) for p in table.get("poses", []))
    if poses and (len(poses) != len(windows) or any(len(p) != 4 for p in poses)):
        raise ManifestError(f"{where}: poses must give 4 angles [deg] for each window", path)
    import math

    return RunEntry(
        name=name,
        kind=kind,
        role=role,
        set=base / table["set"] if "set" in table else None,
        drive_log=base / table["drive_log"] if "drive_log" in table else None,
        gravity=table.get("gravity", 9.81) if not isinstance(table.get("gravity"), str) else _gravity(table, base),
        windows=cast("tuple[tuple[float, float], ...]", windows),
        poses=tuple(tuple(math.radians(v) for v in p) for p in poses),
        observed=base / table["observed"] if table.get("observed") else None,
        registration=str(table.get("registration", "camera")),
        sync=_number(table["sync"], f"{where}.sync", path) if "sync" in table else None,
        offset=_number(table["offset"], f"{where}.offset", path) if "offset" in table else None,
        noise=_number(table["noise"], f"{where}.noise", path, positive=True) if "noise" in table else None,
        servo=str(table.get("servo", "ideal")),
    )


def _gravity(table: dict, base: Path) -> str:
    """A gravity setting given as text: 'parabola', or a CSV relative to the manifest."""
    text = str(table["gravity"])
    return text if text == "parabola" or Path(text).is_absolute() else str(base / text)


def read_manifest(path: str | Path) -> Manifest:
    """Read and check a manifest; errors name the file and the run."""
    import tomlkit
    from tomlkit.exceptions import ParseError

    path = Path(path)
    try:
        doc = tomlkit.parse(path.read_text(encoding="utf-8")).unwrap()
    except OSError as e:
        raise ManifestError(f"cannot read it ({e.strerror})", path) from e
    except ParseError as e:
        raise ManifestError(f"TOML syntax error at line {e.line}: {e}", path) from e
    if doc.get("format") != FORMAT:
        raise ManifestError(f"format = {doc.get('format')!r}; expected {FORMAT!r}", path)
    runs = tuple(_run(t, k, path) for k, t in enumerate(doc.get("run", [])))
    if not runs:
        raise ManifestError("no [[run]] tables", path, fix="pantomime identify plan writes a manifest to fill in")
    names = [r.name for r in runs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ManifestError(f"run name {twice[0]!r} is used twice", path)
    registrations = {}
    for name, reg in doc.get("registration", {}).items():
        if "landmarks" in reg:
            registrations[name] = {"landmarks": path.parent / reg["landmarks"]}
            for key, (high, unit) in SIGMAS.items():
                if key in reg:
                    registrations[name][key] = _sigma(reg[key], f"[registration.{name}] {key}", high, unit, path)
        elif "transform" in reg:
            registrations[name] = {"transform": path.parent / reg["transform"]}
        else:
            raise ManifestError(f'[registration.{name}] needs landmarks = "FILE" or transform = "FILE"', path)
    for r in runs:
        if r.registration not in registrations:
            raise ManifestError(
                f"run {r.name}: registration {r.registration!r} is not defined; add [registration.{r.registration}]",
                path,
            )
    return Manifest(path, runs, registrations, str(doc.get("target", "")), float(doc.get("lab_time_s", 0.0)))


def write_manifest(path: str | Path, manifest_text: str) -> Path:
    """Write a manifest's text (atomically)."""
    return write_text_atomic(Path(path), manifest_text)
