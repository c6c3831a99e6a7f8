"""The two Runge-Kutta pairs of the compiled method, and kinks stepped over (issue 24).

Bogacki-Shampine 3(2) beside Dormand-Prince 5(4): its tableau is SciPy's, its observed order
on a known problem is 3 (Dormand-Prince's 5), it conserves the arm's energy where nothing
dissipates, and its first-same-as-last costs 3 evaluations per step. ``kinks="step-over"``
crosses a linear set's samples under the error control and stays near the exact prediction.
``step_control="pi"`` rejects fewer steps where stability bounds them, for no larger an error.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pantomime import InstructionSet, holding_angles, load_arm
from pantomime.errors import OptionError
from pantomime.numerics import dopri5
from pantomime.simulation import integration_method, simulate
from tests.test_integrator import OMEGA, oscillator, oscillator_exact, run

SMOOTH20 = Path(__file__).resolve().parents[1] / "benchmarks" / "sets" / "smooth20_linear_k.csv"

#: an observed order (log2 of the error ratio when the step halves) within this of the method's order
ORDER_SLACK = 0.25
#: relative energy drift over 3 s of an undamped swing, Bogacki-Shampine at tol 1e-9: a third-order
#: method's drift follows its global error (measured 1.3e-9; the bound leaves a margin of ~15)
BS3_ENERGY_DRIFT = 2e-8
#: [m] hand-path difference over 4 s, kinks stepped over vs restarted at every sample, wave (20 Hz key-pose
#: blends) read linear at tol 1e-6: the error control answers for the slope jumps only roughly (measured
#: 5.4e-5 m; 1e-4 m bounds it with a margin of 2, and is the loose tolerances' accuracy step-over is for)
STEP_OVER_HAND = 1e-4


def test_the_bs3_tableau_is_scipys_bogacki_shampine():
    from scipy.integrate import RK23

    for name in ("A", "B", "E", "P"):
        np.testing.assert_array_equal(getattr(dopri5, f"BS_{name}"), np.asarray(getattr(RK23, name), dtype=float))
    np.testing.assert_array_equal(dopri5.BS_C, np.append(np.asarray(RK23.C, dtype=float), 1.0))


@pytest.mark.parametrize(("method", "order"), [("bs3", 3), ("dopri5", 5)])
def test_observed_order_on_the_oscillator(euler_arm, method, order):
    """Equal steps forced by breakpoints (one step per interval, none rejected): error ~ h^order."""
    duration = 2.0  # [s]
    errors = []
    steps = (0.04, 0.02, 0.01) if method == "bs3" else (0.16, 0.08, 0.04)  # [s]: above rounding, below ~1/omega
    for h in steps:
        cuts = np.arange(1, round(duration / h)) * h
        t_eval = np.linspace(0.0, duration, 5)
        q0 = oscillator_exact(np.zeros(1))[0]
        # tol 1: no step is rejected, so the steps are the intervals
        t, q, _, stats = run(
            euler_arm.model, oscillator, q0, np.zeros(4), t_eval, 1.0, cuts, method=method, first_step=h
        )
        assert stats.rejected == 0 and stats.accepted == cuts.size + 1, "the steps must be the forced ones"
        errors.append(float(np.abs(q - oscillator_exact(t)).max()))
    observed = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert all(abs(p - order) <= ORDER_SLACK for p in observed), (errors, observed)


def test_bs3_error_follows_the_tolerance(euler_arm):
    """Adaptive: 100 times tighter gives a smaller error on the oscillator (dense output off the steps)."""
    t_eval = np.linspace(0.0, 5.0, 173)
    q0 = oscillator_exact(np.zeros(1))[0]
    errors = {}
    for tol in (1e-5, 1e-7):
        t, q, _, stats = run(euler_arm.model, oscillator, q0, np.zeros(4), t_eval, tol, method="bs3")
        errors[tol] = float(np.abs(q - oscillator_exact(t)).max())
        # first-same-as-last: three new stages per step, one fresh stage at the start
        assert stats.evaluations == 3 * (stats.accepted + stats.rejected) + 1
    assert errors[1e-7] < errors[1e-5] / 20, errors
    assert errors[1e-5] < 20 * 1e-5 * OMEGA.max(), errors


@pytest.mark.slow
def test_bs3_conserves_energy_without_damping(undamped_linear_files):
    """Damping off, servos still, gravity on, Hooke's-law tubing: T + U_g + U_e constant over 3 s with bs3."""
    arm = load_arm(*undamped_linear_files)
    hold = holding_angles(arm, arm.rest_q(), 9.81)
    q0 = arm.q_from_euler(arm.rest_euler + np.array([0.05, -0.05, 0.05, 0.1]))  # a swing, no stop touched
    instructions = InstructionSet.constant(arm.muscle_names, hold.lam, 3.0)
    traj = simulate(arm, instructions, 9.81, q0=q0, tol=1e-9, sample_rate=20, method="bs3")
    assert traj.metadata["method"] == "bs3"
    energy = traj.total_energy
    drift = np.max(np.abs(energy - energy[0])) / abs(energy[0])
    print(f"\nbs3: relative energy drift over 3 s: {drift:.2e}")
    assert traj.energy["kinetic"].max() > 1e-3, "the test must actually move the arm"
    assert traj.tension.min() > 0 and not traj.stop_events(), "keep the swing smooth (taut cords, no stops)"
    assert drift < BS3_ENERGY_DRIFT


def test_auto_picks_bs3_only_where_restarts_bound_the_steps():
    assert integration_method(1e-4, "auto", restart_bound=True) == "bs3"
    assert integration_method(1e-7, "auto", restart_bound=True) == "dopri5"  # the default tolerance: unchanged
    assert integration_method(1e-4, "auto", restart_bound=False) == "dopri5"  # smooth sets
    assert integration_method(1e-7, "bs3") == "bs3"
    with pytest.raises(OptionError, match="rk4"):
        integration_method(1e-6, "rk4")


def test_kinks_stepped_over_stay_near_the_restarted_prediction(linear_arm):
    """wave read linear (a kink at every sample): far fewer evaluations, the hand within STEP_OVER_HAND."""
    from pantomime.sets import set_path

    instructions = InstructionSet.from_csv(set_path("wave"), "linear")
    restarted = simulate(linear_arm, instructions, 9.81, tol=1e-6, duration=4.0, method="dopri5")
    stepped = simulate(linear_arm, instructions, 9.81, tol=1e-6, duration=4.0, method="dopri5", kinks="step-over")
    assert (restarted.metadata["kinks"], stepped.metadata["kinks"]) == ("restart", "step-over")
    gap = float(np.max(np.linalg.norm(stepped.hand - restarted.hand, axis=1)))
    assert gap < STEP_OVER_HAND, gap
    assert int(stepped.metadata["evaluations"]) < int(restarted.metadata["evaluations"])
    with pytest.raises(OptionError, match="kinks"):
        simulate(linear_arm, instructions, 9.81, kinks="smooth")


def test_pi_control_rejects_fewer_steps_for_no_larger_an_error(linear_arm):
    """The benchmark's 20 s smooth set on the Hooke's-law arm at tol 1e-4, where stability bounds the steps.

    Measured: I control 1699 evaluations, 56 of 283 steps rejected, hand 7.4e-5 m from tol 1e-8;
    PI 1609 evaluations, 18 of 268 rejected, 5.2e-5 m.
    """
    instructions = InstructionSet.from_csv(SMOOTH20, "cubic")
    reference = simulate(linear_arm, instructions, 9.81, tol=1e-8).hand
    runs = {c: simulate(linear_arm, instructions, 9.81, tol=1e-4, step_control=c) for c in ("i", "pi")}
    rejected = {c: int(t.metadata["steps"].split()[2]) for c, t in runs.items()}
    error = {c: float(np.max(np.linalg.norm(t.hand - reference, axis=1))) for c, t in runs.items()}
    assert runs["pi"].metadata["step_control"] == "pi"
    assert rejected["pi"] < rejected["i"] / 2, rejected
    assert int(runs["pi"].metadata["evaluations"]) < int(runs["i"].metadata["evaluations"])
    assert error["pi"] <= error["i"], error
    with pytest.raises(OptionError, match="step control"):
        simulate(linear_arm, instructions, 9.81, step_control="pid")
