"""Keep numba's on-disk cache of the hot path consistent across its source files.

Numba (``cache=True``) reuses a compiled function for as long as its own source file is
unchanged, even when a compiled function it calls from another file was edited: after a
``git pull`` that changed only ``kernels/cords.py``, ``dopri5.advance_arm`` would go on
running the old cords. :func:`refresh` drops the cached code of every compiled module
of the package when any of their sources changed (a digest kept beside the cache). It
runs when this module is imported, first thing in :mod:`pantomime.numerics.kernels`, before
anything compiled is loaded.

A read-only install caches elsewhere and is rewritten whole by a reinstall, which numba
notices by itself. With ``NUMBA_CACHE_DIR`` set, clear that directory after editing.
"""

from __future__ import annotations

import hashlib
import logging
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
#: the modules with compiled functions (they call each other across files)
COMPILED_SOURCES = ("manifold_chart.py", "dopri5.py", "kernels/*.py")
STAMP = "compiled-sources.sha256"

log = logging.getLogger(__name__)


def compiled_files(package: Path = PACKAGE) -> list[Path]:
    """The source files :data:`COMPILED_SOURCES` names, sorted."""
    return sorted(f for pattern in COMPILED_SOURCES for f in package.glob(pattern))


def refresh(package: Path = PACKAGE) -> bool:
    """Delete the cached compiled code of :data:`COMPILED_SOURCES` if any of them changed.

    Returns True when it deleted (the next call of each function compiles afresh, once).
    """
    files = compiled_files(package)
    digest = hashlib.sha256()
    for f in files:
        digest.update(str(f.relative_to(package)).encode() + b"\0" + f.read_bytes() + b"\0")
    stamp = package / "__pycache__" / STAMP
    try:
        if stamp.read_text(encoding="ascii") == digest.hexdigest():
            return False
    except OSError:
        pass  # no stamp yet
    try:
        for f in files:
            for cached in (f.parent / "__pycache__").glob(f"{f.stem}.*.nb[ic]"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        partial = stamp.with_name(f"{STAMP}.{os.getpid()}")  # written whole, then renamed: processes race here
        partial.write_text(digest.hexdigest(), encoding="ascii")
        os.replace(partial, stamp)
    except OSError:
        return False  # not writable: numba caches elsewhere (see the module docstring)
    log.info("the compiled hot path is new or changed: numba compiles it on first use (tens of seconds, once)")
    return True


refresh()  # on import, before any compiled function of the package loads from the cache
