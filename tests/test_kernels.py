"""The compiled fast path equals the plain numpy/Pinocchio reference (issue 8).

Equality is checked at many seeded random states, both shoulder forms, both servo
models, constant and time-varying gravity, with and without a segment time. The
tolerance is absolute with a stated scale: ``|fast - reference| <= EQUAL * scale`` where
``scale`` is the largest magnitude of that quantity over the states tested (floored at
1 in its SI unit), so a component near zero is not held to a relative bound it cannot
have after cancellation.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pantomime import InstructionSet
from pantomime.numerics.kernels import body_observables, joint_kinematics, kinematic_tree
from pantomime.numerics.manifold_chart import chart_layout, chart_point, chart_points, chart_rate
from pantomime.physics.dynamics import ArmDynamics
from pantomime.sets import set_path
from pantomime.simulation import build_trajectory, simulate

EQUAL = 1e-12  # the bound, relative to the scale above
N_STATES = 150  # random states per combination
GRAVITIES = {"1 g": 9.81, "parabola": "parabola"}


def random_states(arm, dynamics, rng, n):
    """(t, q, y, segment_time) around the bundled motions: every stop and slack cord occurs."""
    for k in range(n):
        euler = arm.rest_euler + rng.normal(0.0, 0.8, 4)
        q = arm.q_from_euler(euler)
        lam = dynamics.instructions(1.0) + rng.normal(0.0, 0.05, dynamics.m)
        y = dynamics.initial_y(rng.normal(0.0, 2.0, arm.nv), lam)
        y[-2:] = rng.normal(0.0, 1.0, 2)
        t = rng.uniform(-1.0, 9.0)  # before, inside and after the command samples
        segment_time = None if k % 2 else t + rng.uniform(0.0, 0.04)
        yield t, q, y, segment_time


def assert_equal_scaled(fast, reference, what):
    fast, reference = np.asarray(fast, dtype=float), np.asarray(reference, dtype=float)
    scale = np.maximum(1.0, np.abs(reference).max(axis=0))
    worst = float(np.max(np.abs(fast - reference) / scale))
    assert worst <= EQUAL, f"{what}: fast path differs from the reference by {worst:.2e} of scale"


@pytest.fixture(scope="module", params=["spherical", "euler", "hooke"])
def some_arm(request, arm, euler_arm, linear_arm):
    """Both shoulder forms (toe tubing law), and Hooke's-law tubing (a k-only muscle file)."""
    return {"spherical": arm, "euler": euler_arm, "hooke": linear_arm}[request.param]


@pytest.mark.parametrize("servo", ["ideal", "servo"])
@pytest.mark.parametrize("gravity", list(GRAVITIES))
def test_derivative_fast_equals_reference(some_arm, servo, gravity):
    arm = some_arm
    instructions = InstructionSet.from_csv(set_path("wave"))
    fast = ArmDynamics(arm, instructions, GRAVITIES[gravity], servo)
    reference = ArmDynamics(arm, instructions, GRAVITIES[gravity], servo, reference=True)
    rng = np.random.default_rng(2024)
    rows = {"fast": [], "reference": []}
    stretch = {"fast": [], "reference": []}
    for t, q, y, segment_time in random_states(arm, fast, rng, N_STATES):
        for name, dyn in (("fast", fast), ("reference", reference)):
            v, ydot = dyn.derivative(t, q, y, segment_time)
            rows[name].append(np.concatenate([v, ydot]))
            stretch[name].append(dyn.last_stretch.copy())
    assert np.mean(np.array(stretch["reference"]) > 0) > 0.3, "most cords taut: the tubing law is exercised"
    assert_equal_scaled(rows["fast"], rows["reference"], f"derivative ({servo}, {gravity})")
    assert_equal_scaled(stretch["fast"], stretch["reference"], "last_stretch")


@pytest.mark.parametrize("interpolation", ["previous", "pchip", "cubic"])
@pytest.mark.parametrize("servo", ["ideal", "servo"])
def test_other_interpolations_fast_equals_reference(arm, servo, interpolation):
    wave = InstructionSet.from_csv(set_path("wave"))
    instructions = InstructionSet(wave.t, wave.names, wave.values, interpolation)
    fast = ArmDynamics(arm, instructions, 9.81, servo)
    reference = ArmDynamics(arm, instructions, 9.81, servo, reference=True)
    rng = np.random.default_rng(99)
    states = list(random_states(arm, fast, rng, 60))
    rows = [[np.concatenate(d.derivative(*s)) for s in states] for d in (fast, reference)]
    assert_equal_scaled(rows[0], rows[1], f"derivative ({interpolation}, {servo})")
    t, q, y = (np.array([s[k] for s in states]) for k in range(3))
    many = fast.observe_many(t, q, y)
    assert_equal_scaled(many.tension, [reference.observe(*s[:3]).tension for s in states], "tension")


@pytest.mark.parametrize("servo", ["ideal", "servo"])
def test_observe_fast_equals_reference(some_arm, servo):
    arm = some_arm
    instructions = InstructionSet.from_csv(set_path("reach"))
    fast = ArmDynamics(arm, instructions, "parabola", servo)
    reference = ArmDynamics(arm, instructions, "parabola", servo, reference=True)
    rng = np.random.default_rng(7)
    states = list(random_states(arm, fast, rng, 60))
    t = np.array([s[0] for s in states])
    q = np.array([s[1] for s in states])
    y = np.array([s[2] for s in states])
    many = fast.observe_many(t, q, y)
    for field in (
        "hand",
        "lam",
        "tension",
        "stretch",
        "length",
        "kinetic",
        "gravitational",
        "elastic",
        "stop_energy",
        "stop_penetration",
    ):
        ref = [getattr(reference.observe(*s[:3]), field) for s in states]
        one = [getattr(fast.observe(*s[:3]), field) for s in states]
        assert_equal_scaled(getattr(many, field), ref, f"observe_many {field}")
        assert_equal_scaled(one, ref, f"observe {field}")
    stalled = np.array([reference.observe(*s[:3]).servo_stalled for s in states])
    assert np.array_equal(many.servo_stalled, stalled)


def test_muscle_layer_evaluate_equals_reference(some_arm):
    arm = some_arm
    layer, data = arm.muscles, arm.model.createData()
    rng = np.random.default_rng(11)
    fast_rows, ref_rows = [], []
    for _ in range(N_STATES):
        q = arm.q_from_euler(arm.rest_euler + rng.normal(0.0, 0.8, 4))
        pin.forwardKinematics(arm.model, data, q, rng.normal(0.0, 2.0, arm.nv))
        lam, lam_rate = rng.uniform(2.5, 3.8, layer.damping.size), rng.normal(0.0, 1.0, layer.damping.size)
        muscle, wrench = layer.evaluate(data, lam, lam_rate)
        state, _, unit = layer.state(data, lam, lam_rate)
        wrenches = layer.joint_wrenches(data, layer.point_forces(state.tension, unit))
        fast_rows.append(np.concatenate([muscle.ravel(), wrench.ravel()]))
        ref = [state.length, state.length_rate, state.stretch, state.stretch_rate, state.tension]
        ref_rows.append(np.concatenate([np.ravel(ref)] + [wrenches[j] for j in layer.joints]))
    assert_equal_scaled(fast_rows, ref_rows, "MuscleLayer.evaluate")


def test_forward_kinematics_and_energies_equal_pinocchio(some_arm):
    arm = some_arm
    model, data = arm.model, arm.model.createData()
    tree = kinematic_tree(model)
    nj = model.njoints
    frame = model.frames[arm.hand_frame]
    inertias = [model.inertias[j] for j in range(nj)]
    mass = np.array([i.mass for i in inertias])
    com = np.array([i.lever for i in inertias])
    inertia = np.array([i.inertia for i in inertias])
    gravity = np.array([-9.81, 0.3, -0.2])
    rng = np.random.default_rng(5)
    fast, ref = [], []
    for _ in range(N_STATES):
        q = arm.q_from_euler(rng.uniform(-3.0, 3.0, 4))
        v = rng.normal(0.0, 3.0, arm.nv)
        R, p, w, vl = joint_kinematics(q, v, *tree)  # forward_kinematics into fresh buffers
        out = np.empty(5)
        body_observables(
            q, v, *tree, mass, com, inertia, gravity, int(frame.parentJoint), np.array(frame.placement.translation), out
        )
        pin.forwardKinematics(model, data, q, v)
        pin.updateFramePlacements(model, data)
        fast.append(np.concatenate([R.ravel(), p.ravel(), w.ravel(), vl.ravel(), out]))
        kinetic = pin.computeKineticEnergy(model, data, q, v)
        potential = -mass[1:].sum() * gravity @ pin.centerOfMass(model, data, q)
        ref.append(
            np.concatenate(
                [
                    np.ravel([data.oMi[j].rotation for j in range(nj)]),
                    np.ravel([data.oMi[j].translation for j in range(nj)]),
                    np.ravel([data.v[j].angular for j in range(nj)]),
                    np.ravel([data.v[j].linear for j in range(nj)]),
                    data.oMf[arm.hand_frame].translation,
                    [kinetic, potential],
                ]
            )
        )
    assert_equal_scaled(fast, ref, "kinematics and energies")


@pytest.mark.parametrize("arm_fixture", ["arm", "euler_arm"])  # a quaternion joint, and vector joints only
def test_compiled_chart_equals_pinocchio(arm_fixture, request):
    arm = request.getfixturevalue(arm_fixture)
    model = arm.model
    layout = chart_layout(model)
    rng = np.random.default_rng(3)
    points, rates, ref_points, ref_rates = [], [], [], []
    for _ in range(N_STATES):
        q = arm.q_from_euler(rng.uniform(-3.0, 3.0, 4))
        delta = rng.normal(0.0, 10.0 ** rng.uniform(-7.0, 0.3), arm.nv)  # small-angle branch too
        v = rng.normal(0.0, 1.0, arm.nv)
        point, rate = np.empty(arm.nq), np.empty(arm.nv)
        chart_point(q, delta, layout, point)
        chart_rate(delta, v, layout, rate)
        points.append(point)
        rates.append(rate)
        ref_points.append(pin.integrate(model, q, delta))
        J = pin.dIntegrate(model, q, delta, pin.ArgumentPosition.ARG1)
        ref_rates.append(np.linalg.solve(J, v))
    assert_equal_scaled(points, ref_points, "chart point")
    assert_equal_scaled(rates, ref_rates, "chart rate")
    bases = np.array([arm.q_from_euler(rng.uniform(-3.0, 3.0, 4)) for _ in range(N_STATES)])
    deltas = rng.normal(0.0, 0.5, (N_STATES, arm.nv))
    many = np.empty_like(bases)
    chart_points(bases, deltas, layout, many)  # the rows at once, as the statics' Newton takes them
    assert_equal_scaled(many, [pin.integrate(model, q, d) for q, d in zip(bases, deltas)], "chart points")


def test_build_trajectory_fast_equals_reference(arm):
    instructions = InstructionSet.from_csv(set_path("salute"))
    traj = simulate(arm, instructions, "parabola", duration=1.0)
    y = np.column_stack([traj.v, traj.energy["servo_work"], traj.energy["dissipated"]])
    samples = list(zip(traj.t, traj.q, y, strict=True))
    fast = build_trajectory(ArmDynamics(arm, instructions, "parabola"), samples, {})
    ref = build_trajectory(ArmDynamics(arm, instructions, "parabola", reference=True), samples, {})
    for field in ("euler", "hand", "lam", "tension", "stretch", "length", "servo_torque", "stop_penetration"):
        assert_equal_scaled(getattr(fast, field), getattr(ref, field), f"trajectory {field}")
    for name in fast.energy:
        assert_equal_scaled(fast.energy[name], ref.energy[name], f"energy {name}")
    euler = np.unwrap(np.array([arm.euler_from_q(q) for q in traj.q]), axis=0)
    assert_equal_scaled(fast.euler, euler, "vectorised euler_from_q")


@pytest.mark.parametrize("gravity", [9.81, 0.0, np.array([-3.0, 1.0, 2.0])])
def test_restoring_force_fast_equals_reference(some_arm, gravity):
    """The compiled Q = A f - g of a held arm (one call and many) equals the muscle layer's and Pinocchio's."""
    from pantomime.physics.statics import restoring_force, restoring_force_reference, restoring_forces

    arm = some_arm
    rng = np.random.default_rng(5)
    m = len(arm.muscle_names)
    # horn angles around the rest pose's: taut and slack cords both occur at these poses
    qs = np.array([arm.q_from_euler(arm.rest_euler + rng.normal(0.0, 0.8, 4)) for _ in range(N_STATES)])
    lams = rng.uniform(2.5, 3.8, (N_STATES, m))
    reference = [restoring_force_reference(arm, q, lam, gravity) for q, lam in zip(qs, lams)]
    fast = [restoring_force(arm, q, lam, gravity) for q, lam in zip(qs, lams)]
    assert_equal_scaled(fast, reference, "restoring_force")
    g = np.broadcast_to(np.asarray(restoring_gravity(gravity), dtype=float), (N_STATES, 3))
    assert_equal_scaled(restoring_forces(arm, qs, lams, g), reference, "restoring_forces")


def restoring_gravity(gravity):
    """The gravity vector [m/s^2] of a setting (a magnitude points along -x_i)."""
    from pantomime.physics.gravity import as_gravity

    return as_gravity(gravity)(0.0)
