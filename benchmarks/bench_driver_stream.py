"""Stream a 25 s, 12-channel set at 50 Hz to the Maestro emulator over a pty.

Prints deadline-error percentiles and dropped frames beside the targets
(p99 <= 2 ms, no frame dropped). Run: ``python benchmarks/bench_driver_stream.py``.
Not collected by pytest (the file name does not start with test_).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pantomime.driver.backends import make_bus, make_emulator  # noqa: E402
from pantomime.driver.checks import check_limits, check_link_budget  # noqa: E402
from pantomime.driver.rig import load_rig  # noqa: E402
from pantomime.driver.stream import Streamer  # noqa: E402
from pantomime.instructions import InstructionSet  # noqa: E402

DURATION, RATE = 25.0, 50.0  # [s], [Hz]
P99_TARGET = 2e-3  # [s]


def main() -> int:
    rig = load_rig("default_maestro")
    t = np.linspace(0.0, DURATION, 251)  # [s]
    phase = np.arange(12) * 0.5
    values = 1.5 + 0.5 * np.sin(2 * np.pi * 0.4 * t[:, None] + phase)  # [rad], 1.26 rad/s peak
    values = values - values[0] + rig.safe_pose + 0.0  # start at the safe pose: no long approach
    values = np.clip(values, 0.0, 3.14159)
    instructions = InstructionSet(t, rig.names, values)
    check_limits(rig, instructions, RATE)
    check_link_budget(rig, RATE)
    emulator = make_emulator(rig).start()
    try:
        with make_bus(rig, emulator.port) as bus:
            report = Streamer(bus, rig, instructions, RATE).run()
    finally:
        emulator.stop()
    e = report.deadline_errors * 1e3  # [ms]
    p50, p90, p99 = np.percentile(e, [50, 90, 99])
    expected = int(DURATION * RATE) + 1
    print(
        f"Maestro emulator over a pty, {DURATION:g} s x 12 channels at {RATE:g} Hz: "
        f"{report.frames_sent}/{expected} frames sent; {report.outcome}"
    )
    print(
        f"deadline error  p50 {p50:7.3f} ms   p90 {p90:7.3f} ms   p99 {p99:7.3f} ms "
        f"(target <= {P99_TARGET * 1e3:g} ms)   max {e.max():7.3f} ms"
    )
    print(f"dropped frames  {report.frames_dropped} (target 0)")
    ok = p99 <= P99_TARGET * 1e3 and report.frames_dropped == 0 and report.frames_sent == expected
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
