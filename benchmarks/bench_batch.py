"""Batched predictions (issue 15): ``python benchmarks/bench_batch.py``.

- a batch of 64 predictions of the 20 s ``flight20`` set (1 g), each from its own slightly
  perturbed start, on every core through :class:`pantomime.batch.Batch`, against the same
  64 run one after the other in this process, timed alternately (best of ``repeat``):
  predictions per second, parallel efficiency ``serial / (workers x batch)``, and the
  overhead per run the batch adds, ``(workers x batch - serial) / 64``;
- the designer's refinement (:func:`pantomime.design.refinement.refine`) of the salute
  gesture read ``linear`` (tolerance 1e-7 m, 2 iterations: about 100 predictions; the
  cubic default tracks it to ~0.03 um open loop, leaving nothing to refine) with the
  Jacobian's predictions in this process (``workers=1``, as before issue 15) and on every core.

The pool is started (and its workers warmed) outside the timed region: a user pays that
once per batch, about a second. The machine is shared: ``os.getloadavg`` is printed.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from pantomime import Batch, InstructionSet, load_arm, simulate  # noqa: E402
from pantomime.batch import Job  # noqa: E402

SET20 = HERE / "sets" / "flight20.csv"
MEMBERS = 64
EFFICIENCY_GOAL = 0.90
OVERHEAD_GOAL_S = 5e-3  # [s] per run


def jobs(arm, instructions, n: int) -> list[Job]:
    """n predictions of the set from starts perturbed by 0.02 rad (seeded)."""
    rng = np.random.default_rng(0)
    return [
        Job(instructions, 9.81, q0=arm.q_from_euler(arm.rest_euler + rng.normal(0.0, 0.02, 4)), check_start=False)
        for _ in range(n)
    ]


def batch_figures(repeat: int) -> dict[str, float]:
    """Serial and batched walls [s] of the 64 predictions, best of ``repeat``, timed alternately."""
    arm, instructions = load_arm(), InstructionSet.from_csv(SET20)
    work = jobs(arm, instructions, MEMBERS)
    workers = os.cpu_count() or 1
    serial, batched = math.inf, math.inf
    with Batch(arm, workers, warm_up=instructions) as batch:
        batch.predict(work[:workers])  # the workers are up and warm
        for _ in range(repeat):
            start = time.perf_counter()
            for job in work:
                simulate(arm, job.instructions, job.gravity, q0=job.q0, check_start=False)
            serial = min(serial, time.perf_counter() - start)
            start = time.perf_counter()
            outcomes = batch.predict(work)
            batched = min(batched, time.perf_counter() - start)
    assert all(o.ok for o in outcomes)
    return {"workers": workers, "serial": serial, "batched": batched}


def refinement_figures() -> dict[str, float]:
    """Wall [s] of the salute's refinement with the Jacobian serial (workers=1) and on every core."""
    from pantomime.design import design, gesture
    from pantomime.design.refinement import refine

    arm = load_arm()
    salute = gesture(arm, "salute")
    unrefined = design(arm, salute, 9.81, interpolation="linear", tolerance=1e-7, max_iterations=2, refine=False)
    out = {}
    for label, workers in (("serial", 1), ("batched", os.cpu_count() or 1)):
        start = time.perf_counter()
        refined = refine(unrefined, workers=workers)
        out[label] = time.perf_counter() - start
        out[f"{label}_predictions"] = refined.refinement.predictions
        out[f"{label}_rms"] = refined.refinement.rms_after
    return out


def rows(table, repeat: int = 2) -> None:
    """Add this benchmark's rows to a ``run.Table``."""
    load = os.getloadavg()[0]
    b = batch_figures(repeat)
    w, serial, batched = b["workers"], b["serial"], b["batched"]
    efficiency = serial / (w * batched)
    overhead = (w * batched - serial) / MEMBERS
    table.section(f"5. batched predictions (load average {load:.2f} at the start, {w} cores)")
    table.add(f"batch of {MEMBERS} x 20 s flight20 on {w} processes", f"{MEMBERS / batched:.1f} predictions/s")
    table.add(
        "  parallel efficiency: serial in this process / (workers x batch)",
        f"{serial:.2f} s / ({w} x {batched:.2f} s) = {efficiency:.0%}",
        f">= {EFFICIENCY_GOAL:.0%}",
        efficiency >= EFFICIENCY_GOAL,
    )
    table.add(
        "  overhead per run the batch adds",
        f"{1e3 * overhead:.1f} ms",
        f"<= {1e3 * OVERHEAD_GOAL_S:g} ms",
        overhead <= OVERHEAD_GOAL_S,
    )
    r = refinement_figures()
    table.add(
        f"designer's refinement, salute read linear, 2 iterations ({r['serial_predictions']} predictions): "
        "serial / batched",
        f"{r['serial']:.1f} s / {r['batched']:.1f} s = x{r['serial'] / r['batched']:.2f}",
        f"(same result: {1e3 * r['serial_rms']:.4f} / {1e3 * r['batched_rms']:.4f} mm)",
    )


def main() -> int:
    """Print the rows."""
    sys.path.insert(0, str(HERE))
    from run import Table

    table = Table()
    rows(table, 3)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")
    table.print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
