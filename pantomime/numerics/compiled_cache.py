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

Compiling is announced and timed (:class:`CompileClock`, a listener on numba's
``numba:compile`` event, which numba raises only for a real compile, never for a cache
load): the first compile of a process logs "compiling the force kernels, once per
installation: ~N s", and :func:`compile_seconds` lets a caller keep compile time out of
what it reports as prediction time.
"""

from __future__ import annotations

import hashlib
import logging
import os
import threading
import time
from pathlib import Path

from numba.core import event

PACKAGE = Path(__file__).resolve().parent
#: the modules with compiled functions (they call each other across files)
COMPILED_SOURCES = ("manifold_chart.py", "dopri5.py", "kernels/*.py")
STAMP = "compiled-sources.sha256"

#: [s] what compiling the hot path takes on the 2-core development machine, idle
#: (benchmarks/run.py, "first prediction"); the message quotes it
COMPILE_ESTIMATE_S = 5

#: the first compiles of the fast path: when one starts, so does the stepper's helper process
#: (:mod:`pantomime.numerics.compile_helper`)
HELPER_TRIGGERS = {
    ("pantomime.numerics.kernels.arm_pass", "new_kernel_data"),
    ("pantomime.numerics.kernels.arm_pass", "arm_forces"),
}

log = logging.getLogger(__name__)


class CompileClock(event.Listener):
    """Wall time spent in numba compiles (outermost ones only), and the first-compile message."""

    def __init__(self):
        self.seconds = 0.0
        self._depth = 0
        self._started = 0.0
        self._announced = False
        self._lock = threading.Lock()

    def on_start(self, ev):
        """A compile starts (a nested one, of a callee, is inside its caller's time)."""
        with self._lock:
            self._depth += 1
            if self._depth > 1:
                return
            self._started = time.perf_counter()
            announce = not self._announced
            self._announced = True
        if announce:
            log.info("compiling the force kernels, once per installation: ~%d s", COMPILE_ESTIMATE_S)
        function = ev.data["dispatcher"].py_func
        if (function.__module__, function.__name__) in HELPER_TRIGGERS:
            from . import compile_helper

            compile_helper.start()  # the stepper in a second process (once per process)

    def add(self, seconds: float) -> None:
        """Count ``seconds`` [s] spent waiting for compiles elsewhere (:func:`.compile_helper.wait`)."""
        with self._lock:
            self.seconds += seconds

    def on_end(self, ev):
        """A compile ends."""
        with self._lock:
            self._depth -= 1
            if self._depth == 0:
                self.seconds += time.perf_counter() - self._started


CLOCK = CompileClock()
event.register("numba:compile", CLOCK)


def compile_seconds() -> float:
    """Wall time [s] this process has spent compiling so far (subtract two readings around a call)."""
    return CLOCK.seconds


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
