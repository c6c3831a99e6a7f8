"""The compiled Dormand-Prince method (pantomime.numerics.dopri5, driven by pantomime.numerics.integrator).

Checked against closed-form solutions (an oscillator, a rigid spin, a kink at a
breakpoint), its own invariants (first-same-as-last evaluation count), and the arm's
two right-hand sides: the compiled forces and the Python derivative must give the same
steps and the same motion.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pantomime import InstructionSet
from pantomime.numerics import kernels
from pantomime.numerics.integrator import StepFailure, integrate
from pantomime.numerics.manifold_chart import chart_layout
from pantomime.physics.arm import bundled_model_dir
from pantomime.physics.dynamics import ArmDynamics
from pantomime.sets import set_path
from pantomime.simulation import simulate
from tests.conftest import data_file

OMEGA = np.array([1.0, 2.0, 3.0, 5.0])  # [rad/s] oscillator frequencies, one per coordinate
ROUNDING = 1e-12  # what an exact method leaves: 20 s of rounding on O(1) numbers


def oscillator(t, q, y, segment_time):
    """q'' = -omega^2 q on R^4 (the Euler arm's coordinates)."""
    return y, -(OMEGA**2) * q


def oscillator_exact(t):
    """Solution from q = (1, 0, 0.5, -0.3), v = 0."""
    q0 = np.array([1.0, 0.0, 0.5, -0.3])
    return q0 * np.cos(OMEGA * t[:, None])


def run(model, rhs, q0, y0, t_eval, tol, breakpoints=None, **kw):
    samples = []
    breakpoints = np.empty(0) if breakpoints is None else breakpoints
    stats = integrate(
        model,
        rhs,
        q0,
        y0,
        t_eval,
        tol=tol,
        breakpoints=breakpoints,
        on_sample=lambda t, q, y: samples.append((t, q, y)),
        **kw,
    )
    t = np.array([s[0] for s in samples])
    return t, np.array([s[1] for s in samples]), np.array([s[2] for s in samples]), stats


def test_oscillator_error_follows_the_tolerance(euler_arm):
    t_eval = np.linspace(0.0, 5.0, 173)  # output times off the step grid: dense output
    q0 = oscillator_exact(np.zeros(1))[0]
    errors = {}
    for tol in (1e-6, 1e-8, 1e-10):
        t, q, _, stats = run(euler_arm.model, oscillator, q0, np.zeros(4), t_eval, tol)
        assert np.array_equal(t, t_eval)
        errors[tol] = float(np.abs(q - oscillator_exact(t)).max())
    # global error of a tolerance-controlled 5th-order method: about tol times the number
    # of oscillations (here <= 4); 20 tol bounds it, and 100x tighter must be >= 20x better
    for tol, err in errors.items():
        assert err < 20 * tol, (tol, err)
    assert errors[1e-8] < errors[1e-6] / 20 and errors[1e-10] < errors[1e-8] / 20, errors


def test_time_dependent_rate_is_integrated_to_the_tolerance(euler_arm):
    """y' = cos(3 t): every stage must be evaluated at its own time (t + c_s h)."""

    def rhs(t, q, y, segment_time):
        return np.zeros(4), np.array([np.cos(3.0 * t)])

    for tol in (1e-6, 1e-10):
        t, _, y, _ = run(euler_arm.model, rhs, np.zeros(4), np.zeros(1), np.linspace(0.0, 5.0, 101), tol)
        # a quadrature: each step may add its local error, ~16 tol over these ~20-100 steps
        assert np.abs(y[:, 0] - np.sin(3.0 * t) / 3.0).max() < 20 * tol


def test_a_jump_after_an_accepted_step_is_integrated_from_there(euler_arm):
    """``jump`` kicks the first oscillator's velocity by 1 rad/s after the first step past 1 s.

    The solution is the kicked oscillator's from the step's end: the method must take the
    derivative there again (first-same-as-last would carry the velocity from before the kick:
    an error of ~0.1 h, 1e-3 rad at these steps, against 20 tol).
    """
    kicks = []

    def kick(t, q, y):
        if kicks or t < 1.0:
            return False
        kicks.append(t)
        y[0] += 1.0  # [rad/s]
        return True

    t_eval = np.linspace(0.0, 3.0, 121)
    q0 = oscillator_exact(np.zeros(1))[0]
    tol = 1e-8
    t, q, _, _ = run(euler_arm.model, oscillator, q0, np.zeros(4), t_eval, tol, jump=kick)
    (t_kick,) = kicks
    exact = oscillator_exact(t)
    after = t > t_kick
    exact[after, 0] += np.sin(OMEGA[0] * (t[after] - t_kick)) / OMEGA[0]
    assert np.abs(q - exact).max() < 20 * tol


# Work of the established step sequence may drift by this share when only rounding changes
# (a reordered sum flips a few borderline accept/reject decisions: a handful of 1252 steps);
# a change of the method or its controller moves it by more: the safety factor 0.9 -> 0.85
# alone gives +2.7 % evaluations and +5.2 % accepted steps (measured).
STEP_COUNT_SHARE = 0.01


def test_step_sequence_is_the_established_one():
    """The controller's step sequence on wave in 1 g, as the Python integrator it replaced took it (55f9e16).

    On the arm of that commit: Hooke's-law tubing (tests/data/muscles_linear_k.toml):
    7672 evaluations, 1069 accepted and 183 rejected steps, within :data:`STEP_COUNT_SHARE`.
    """
    from pantomime import load_arm
    from pantomime.physics.arm import bundled_model_dir

    arm = load_arm(bundled_model_dir() / "pantomime_arm.urdf", data_file("muscles_linear_k.toml"))
    instructions = InstructionSet.from_csv(data_file("wave_keypose_blend.csv"))
    traj = simulate(arm, instructions, 9.81)
    evaluations = int(traj.metadata["evaluations"])
    accepted, rejected = (int(word) for word in traj.metadata["steps"].split()[::2])
    assert evaluations == pytest.approx(7672, rel=STEP_COUNT_SHARE)
    assert accepted == pytest.approx(1069, rel=STEP_COUNT_SHARE)
    # exactly: six new stages per step (first same as last) and one fresh stage per interval
    intervals = len(instructions.breakpoints) - 1
    assert evaluations == 6 * (accepted + rejected) + intervals


def test_first_same_as_last_costs_six_evaluations_per_step(euler_arm):
    cuts = np.array([0.7, 1.3, 2.0])  # three breakpoints inside: four intervals
    _, _, _, stats = run(euler_arm.model, oscillator, np.ones(4), np.zeros(4), np.linspace(0, 3, 7), 1e-8, cuts)
    assert stats.evaluations == 6 * (stats.accepted + stats.rejected) + 4


def test_kink_at_a_breakpoint_is_integrated_exactly(euler_arm):
    """y' = sign(t - 0.5) gives y = |t - 0.5| - 0.5: exact when the interval ends at the kink."""
    seen = []

    def rhs(t, q, y, segment_time):
        seen.append((t, segment_time))
        return np.zeros(4), np.array([np.sign(segment_time - 0.5)])

    t_eval = np.linspace(0.0, 1.0, 11)
    t, _, y, _ = run(euler_arm.model, rhs, np.zeros(4), np.zeros(1), t_eval, 1e-6, np.array([0.5]))
    np.testing.assert_allclose(y[:, 0], np.abs(t - 0.5) - 0.5, rtol=0, atol=ROUNDING)
    # every evaluation is told the interval it belongs to (its midpoint), ends included
    for time, segment_time in seen:
        assert segment_time in (0.25, 0.75)
        assert abs(time - segment_time) <= 0.25 + 1e-15


def test_spin_at_constant_angular_velocity_is_exact_in_the_chart(arm):
    """With a constant angular velocity the chart coordinate grows linearly: the method is exact."""
    omega = np.array([0.3, -1.2, 2.0, 0.7])  # shoulder (spherical, LOCAL frame) [rad/s], elbow [rad/s]
    q0 = arm.q_from_euler([0.3, 1.1, -0.4, 0.2])

    def rhs(t, q, y, segment_time):
        return y, np.zeros(arm.nv)

    t_eval = np.linspace(0.0, 20.0, 41)
    t, q, _, _ = run(arm.model, rhs, q0, omega, t_eval, 1e-6)
    exact = np.array([pin.integrate(arm.model, q0, omega * ti) for ti in t])
    np.testing.assert_allclose(q, exact, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(np.linalg.norm(q[:, :4], axis=1), 1.0, rtol=0, atol=ROUNDING)


@pytest.mark.parametrize("gravity", [0.0, "parabola"])  # constant (set once), and changing at every evaluation
def test_compiled_forces_and_python_derivative_take_the_same_steps(arm, gravity):
    instructions = InstructionSet.from_csv(data_file("wave_keypose_blend.csv"))
    t_eval = np.linspace(0.0, 3.0, 301)
    results = []
    for compiled in (True, False):
        dynamics = ArmDynamics(arm, instructions, gravity)
        rhs = dynamics.compiled_forces() if compiled else dynamics.derivative
        y0 = dynamics.initial_y(np.zeros(arm.nv), instructions(0.0))
        results.append(
            run(
                arm.model,
                rhs,
                arm.rest_q(),
                y0,
                t_eval,
                1e-7,
                instructions.breakpoints,
                weights=dynamics.error_weights(),
                check=dynamics.check,
            )
        )
    (_, q_fast, y_fast, s_fast), (_, q_py, y_py, s_py) = results
    # ABA ran on the dynamics' own model: the shared arm's keeps its gravity (it once kept the run's last)
    np.testing.assert_array_equal(arm.model.gravity.linear, [-9.81, 0.0, 0.0])
    assert (s_fast.evaluations, s_fast.accepted, s_fast.rejected) == (s_py.evaluations, s_py.accepted, s_py.rejected)
    np.testing.assert_allclose(q_fast, q_py, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(y_fast, y_py, rtol=0, atol=ROUNDING * 10)  # energies reach ~10 J


@pytest.mark.parametrize(
    ("other_joints", "check", "refusal"),
    [
        (False, lambda t, q, y: None, "state check is compiled"),
        # ABA runs on the forces' own model: a manifold of other joints would integrate another arm's q
        (True, None, "nq, nv = 4, 4 and the forces' 5, 4: pass the model of the same arm"),
    ],
    ids=["a check they would not run", "a model of other joints"],
)
def test_compiled_forces_refuse_what_they_would_not_run(arm, euler_arm, other_joints, check, refusal):
    dynamics = ArmDynamics(arm, InstructionSet.from_csv(data_file("wave_keypose_blend.csv")), 9.81)
    given = euler_arm if other_joints else arm
    with pytest.raises(ValueError, match=refusal):
        integrate(
            given.model,
            dynamics.compiled_forces(),
            given.rest_q(),
            dynamics.initial_y(np.zeros(arm.nv), None),
            np.linspace(0, 1, 11),
            tol=1e-7,
            check=check,
        )


def test_a_check_message_stops_the_run_after_its_samples(euler_arm):
    def check(t, q, y):
        return f"t = {t:.3f} s: stop here" if t > 0.3 else None

    samples = []
    with pytest.raises(StepFailure, match="stop here") as info:
        integrate(
            euler_arm.model,
            oscillator,
            np.ones(4),
            np.zeros(4),
            np.linspace(0, 1, 101),
            tol=1e-8,
            check=check,
            on_sample=lambda t, q, y: samples.append(t),
        )
    assert 0.3 < info.value.time < 0.4
    assert samples and max(samples) <= 0.3 + 1e-12  # the failing step's samples are not handed on


def test_a_blow_up_ends_in_a_step_size_underflow(euler_arm):
    def rhs(t, q, y, segment_time):  # y = 1 / (1 - t): infinite at t = 1 s
        return np.zeros(4), y**2

    with pytest.raises(StepFailure, match="step size underflow") as info:
        integrate(euler_arm.model, rhs, np.zeros(4), np.ones(1), np.linspace(0, 1.5, 16), tol=1e-8)
    assert abs(info.value.time - 1.0) < 1e-3  # where the solution leaves every float behind


def test_a_free_flyer_model_is_refused_with_the_joint_named():
    model = pin.buildModelFromUrdf(str(bundled_model_dir() / "pantomime_arm.urdf"), pin.JointModelFreeFlyer())
    with pytest.raises(NotImplementedError, match="JointModelFreeFlyer"):
        chart_layout(model)


@pytest.mark.parametrize(
    ("change", "code", "message"),
    [
        (lambda q, y, s: y.__setitem__(5, np.nan), kernels.NOT_FINITE, "not finite"),
        (lambda q, y, s: y.__setitem__(2, -250.0), kernels.TOO_FAST, "velocity component 2 is -250 rad/s"),
        (lambda q, y, s: s.__setitem__(4, 1.0), kernels.OVERSTRETCHED, "muscle 'INFSP' is stretched"),
    ],
)
def test_state_check_names_the_broken_limit(arm, change, code, message):
    dynamics = ArmDynamics(arm, InstructionSet.from_csv(set_path("reach")), 9.81)
    q, y = arm.rest_q(), dynamics.initial_y(np.zeros(arm.nv), np.zeros(12))
    stretch = dynamics.last_stretch
    stretch[:] = 0.0
    assert dynamics.check(0.0, q, y) is None
    change(q, y, stretch)
    assert kernels.state_check(q, y, arm.nv, stretch, dynamics._inv_tubing, dynamics._limits) == code
    assert message in dynamics.check(1.25, q, y)


def test_the_tableau_is_scipys_dormand_prince():
    # written out in dopri5.py so that a start does not import scipy.integrate; the same numbers
    from scipy.integrate import RK45

    from pantomime.numerics import dopri5

    for name in ("A", "B", "E", "P"):
        np.testing.assert_array_equal(getattr(dopri5, name), np.asarray(getattr(RK45, name), dtype=float), name)
    np.testing.assert_array_equal(dopri5.C, np.append(np.asarray(RK45.C, dtype=float), 1.0))
