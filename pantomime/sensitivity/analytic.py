"""Forward sensitivities d(markers)/d(theta) of a motion from the variational equations, in one integration.

Instead of one prediction per direction (:mod:`.finite_differences`), the sensitivity
``S = dx/dxi`` of the state x = (q, v, lambda) along r directions in theta (the columns of
a belief's factor L, as there) is integrated beside the motion itself:
``S' = (df/dx) S + (df/dtheta) L`` (:mod:`pantomime.numerics.kernels.variational`: the
equations, their terms and which are analytical). The augmented state (x, S) goes through
one Dormand-Prince integration at the motion's tolerance (the simultaneous corrector
method), whose error norm is the motion's own and S's together (:func:`error_weights`):
its steps are never longer than the prediction's (:func:`~.motion.simulate_motion`), and
S is converged to ~5e-7 of its largest entry, where S riding on the motion's own steps was
2e-4 off (:data:`SENSITIVITY_WEIGHT`). The markers' derivatives are the point Jacobians
times the configuration's rows of S (tangent space, Pinocchio's LOCAL_WORLD_ALIGNED).

Derivation, per right-hand-side evaluation at the stage state:

1. the force pass at x, then the cords' tensions and generalised forces along the r
   directions, analytically (:mod:`pantomime.numerics.kernels.cord_directions`), from the
   inputs' directions (:mod:`pantomime.parameters.kernel_directions`);
2. the force pass at x + h e_k for every state coordinate (and x - h e_k in q and
   lambda): ``tau_x``, and the servo model's horn rates ``rho_x``;
3. Pinocchio's ``computeABADerivatives`` (ABA_q, ABA_v, M^-1 and the acceleration) and,
   when a direction moves an inertia, ``computeJointTorqueRegressor`` at that acceleration;
4. the rates of S (:func:`~pantomime.numerics.kernels.variational.variational_rates`).

A motion that starts from the rest pose of the arm it runs on (``Motion.start``) starts
with ``dq/dxi = K^-1 dQ/dxi`` (the implicit function theorem on the restoring force of
statics, :mod:`.holds`), at rest.

A cord going taut while it stretches is a state event where the right-hand side jumps:
its damper pulls at once with c sd. The variational equations alone miss it; S jumps there
by the saltation matrix of the event surface s_j = 0 (s_j the stretch; Aizerman and
Gantmacher, 1958): ``S+ = S- + (f+ - f-) (ds_j/dxi) / s_j'`` with ``f+ - f- = -M^-1 G_j^T c_j s_j'``
in the velocity's rows, so ``dS_v = -c_j M^-1 G_j^T (G_j S_q + ds_j/dxi at the state)``,
finite however slowly the cord goes taut. It is applied after the step in which the
stretch changed sign (:meth:`VariationalRightHandSide.jump`, the integrator's ``jump``
hook), the configuration's rows moved on by dS_v times the time since the crossing (the
stretch taken linear over the step). A cord going slack, or its damper clipped, changes no
force at once (the tension reaches 0 first): no jump. Within a step the finite differences
of the force pass keep every cord on the branch of the law the state is on
(:func:`~pantomime.numerics.kernels.variational.hold_cord_branches`), so no difference
straddles the jump. ``tests/sensitivity/test_analytic_jacobian.py`` checks a motion whose
cords go slack and taut against central differences (1.7e-5 of each column, converging as
the step squared).

A command that steps at a breakpoint ('previous' interpolation) and takes a cord taut does
so at a fixed time: no event of theta, and no jump (the stretch before a step is the one
evaluated at its start, after the breakpoint).

What it does not handle: a bone stop entered at speed (its damper jumps the same way); for
the servo model, a cord going taut (its horn rate follows the tension too); a cord that goes
taut and slack again between the ends of one step (seen only by the stages). A motion with
any of them reports it in :attr:`SensitivityRun.unhandled` and
:attr:`~.finite_differences.MotionJacobian.events`; :func:`jacobians` then computes it by
finite differences instead. Every state event, the handled ones too, is in
:attr:`SensitivityRun.events`: a cord that only grazes taut bends the markers as a kink in
theta, which the identification tests for (:func:`pantomime.identify.fit._kinked_motions`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .finite_differences import MotionJacobian
from .markers import marker_positions

if TYPE_CHECKING:  # the arm's type only; the module stays light
    from ..physics.arm import Arm
    from .motion import Motion

#: [rad] central-difference steps of the force pass in the configuration and the horn angles, and
#: [rad/s] forward-difference steps in the velocity, where the forces are piecewise affine (module
#: docstring of kernels.variational: truncation and rounding ~1e-10 relative)
STATE_STEP, VELOCITY_STEP = 1e-6, 1e-4
#: [-] the sensitivity's share of the step control (:func:`error_weights`). At 0 (S riding on the
#: motion's own steps, the staggered direct method) S was 2.3e-4 of its largest entry off the
#: converged S at the motion's tolerance 1e-8 on the 6 s reach (the stiff cord modes it excites
#: unwatched); at 1, 5e-7, for 1.09 x the evaluations (4669 against 4279)
SENSITIVITY_WEIGHT = 1.0


def _compiled(dispatcher, *args):
    """``dispatcher``'s compiled function for these arguments' types, called without typing them again.

    As :func:`pantomime.numerics.integrator._entry`: the dispatcher types every argument at
    every call, microseconds for these many; every later call passes the same types.
    """
    import numba

    return dispatcher.compile(tuple(numba.typeof(a) for a in args))


@dataclass
class _Buffers:
    """Everything one motion's right-hand side writes, allocated once."""

    F: np.ndarray  # (nv + ms, nx) d(tau, horn rates)/dx
    dtension: np.ndarray  # (m, r) [N]
    dtau: np.ndarray  # (nv, r) [N m]
    dlam_rate: np.ndarray  # (m, r) [rad/s]
    A: np.ndarray  # (nv, nx) scratch
    flags: np.ndarray  # (m + 1,) event bits
    branches: tuple  # (base (2, m): stretch [m] and tension [N] at the state; J, G scratch)


def _point_segments(layer) -> tuple[np.ndarray, np.ndarray]:
    """((P, 2) the segment ending and the one starting at each path point, -1: none; (P,) each point's muscle)."""
    n_points = len(layer.point_joint)
    ends = np.full((n_points, 2), -1, dtype=np.int64)
    ends[layer.seg_b, 0] = np.arange(len(layer.seg_b))
    ends[layer.seg_a, 1] = np.arange(len(layer.seg_a))
    muscle_of = np.zeros(n_points, dtype=np.int64)
    muscle_of[layer.seg_b] = layer.seg_muscle
    muscle_of[layer.seg_a] = layer.seg_muscle
    return ends, muscle_of


class VariationalRightHandSide:
    """``rhs(t, q, y, segment_time) -> (v, ydot)`` of the motion and its sensitivity (module docstring).

    ``y`` = (the dynamics' own extra state, S flattened (nx, r)). Built for one arm (the arm
    of theta), one motion and the kernel directions of theta's r directions.

    Args:
        dynamics: the :class:`~pantomime.physics.dynamics.ArmDynamics` of the motion on the arm of theta.
        directions: :class:`~pantomime.parameters.kernel_directions.KernelDirections` at theta.
    """

    def __init__(self, dynamics, directions):
        from ..numerics import manifold_chart
        from ..numerics.kernels import variational

        self.dynamics, self.directions = dynamics, directions
        self.forces = dynamics.compiled_forces()  # the kernel, its tau and gravity buffers, the data ABA works in
        model, layer = dynamics.model, dynamics.layer
        nv, m = model.nv, dynamics.m
        ms = m if dynamics.servo == "servo" else 0
        self.nv, self.nx, self.r = nv, 2 * nv + ms, directions.muscle.shape[2]
        self.jumps_carried = ms == 0  # ideal servos; the servo model's cords' events go to finite differences
        self.y_size = dynamics.y_size
        self.layout = manifold_chart.chart_layout(model)
        r, nx = self.r, self.nx
        n_points = len(layer.point_joint)
        self.buffers = _Buffers(
            np.zeros((nv + ms, nx)), np.zeros((m, r)), np.zeros((nv, r)), np.zeros((m, r)), np.zeros((nv, nx)),
            np.zeros(m + 1, dtype=np.int64), (np.zeros((2, m)), np.zeros((n_points, 3, nv)), np.zeros((m, nv))),
        )  # fmt: skip
        ends, muscle_of = _point_segments(layer)
        scratch = (np.zeros((n_points, 3, nv)), np.zeros((n_points, nv + 2, 3)), np.zeros((m, nv)), np.zeros((m, r)),
                   np.zeros((m, r)), muscle_of)  # fmt: skip
        b = self.buffers
        work = (np.zeros(model.nq), np.zeros(self.y_size), np.zeros(self.y_size), np.zeros(m), np.zeros(nv),
                np.zeros(nv))  # fmt: skip
        steps = np.full(nx, STATE_STEP)
        steps[nv : 2 * nv] = VELOCITY_STEP
        self._jacobian_args = (self.layout, steps, work, b.F, b.branches)
        self._direction_args = ((directions.muscle, directions.points, directions.moving_points), ends, scratch)
        self._outputs = (b.dtension, b.dtau, b.dlam_rate)
        self._pi_xi = directions.inertia if directions.moves_inertia else np.zeros((0, r))
        self.ydot = np.zeros(self.y_size + nx * r)
        self._gravity_set = False
        self._regressor_data = model.createData()  # the regressor's own: ABA's derivatives stay in forces.data
        self._forces, self._rates = variational.variational_forces, variational.variational_rates
        self._typed = False
        self._accepted = None  # (time [s], stretches [m]) of the last state accepted; set by the first evaluation
        self._stages: list = []  # (time [s], cords taut) of the evaluations since
        self._within: set[int] = set()  # cords that changed branch and back within one step (:meth:`jump`)
        self._aba = ()  # (ABA_q, ABA_v, M^-1) of the last evaluation
        self.jumps = 0  # cords gone taut so far, each a jump of the sensitivity (:meth:`jump`)

    def _type(self, t, q, y):
        """Look the compiled functions up once, for these argument types."""
        seg = math.nan
        kernel = self.forces.kernel
        own, own_rate = y[: self.y_size], self.ydot[: self.y_size]
        self._forces = _compiled(self._forces, t, seg, q, own, own_rate, kernel, self._jacobian_args,
                                 self._direction_args, self._outputs, self.buffers.flags)  # fmt: skip
        nv = self.nv
        square = np.zeros((nv, nv))
        inertia = (np.zeros((nv, max(1, self._pi_xi.shape[0]))), self._pi_xi)
        S = y[self.y_size :].reshape(self.nx, self.r)
        self._rates = _compiled(self._rates, self.layout, y[:nv], self.buffers.F, (square, square, square),
                                self.buffers.dtau, self.buffers.dlam_rate, inertia, S, self.buffers.A,
                                self.ydot[self.y_size :].reshape(self.nx, self.r))  # fmt: skip
        self._typed = True

    def __call__(self, t: float, q: np.ndarray, y: np.ndarray, segment_time: float | None):
        """(v [rad/s], d(y)/dt) at time t [s]."""
        import pinocchio as pin

        y = np.asarray(y, dtype=float)
        if not self._typed:
            self._type(float(t), q, y)
        dyn, nv, n = self.dynamics, self.nv, self.y_size
        own, ydot = y[:n], self.ydot
        seg = math.nan if segment_time is None else float(segment_time)
        forces = self.forces
        self._forces(float(t), seg, q, own, ydot[:n], forces.kernel, self._jacobian_args, self._direction_args,
                     self._outputs, self.buffers.flags)  # fmt: skip
        model, data = dyn.model, forces.data
        if not self._gravity_set:  # the kernel filled it for this time
            model.gravity.linear = forces.gravity
            self._gravity_set = forces.constant_gravity
        v = own[:nv]
        aba = pin.computeABADerivatives(model, data, q, v, forces.tau)
        self._aba = aba
        if self.jumps_carried:  # what jump() reads (the servo model's cord events go to differences)
            self._track_branches(float(t))
        ydot[:nv] = data.ddq
        if self._pi_xi.shape[0]:
            regressor = pin.computeJointTorqueRegressor(model, self._regressor_data, q, v, ydot[:nv])
            inertia = (regressor, self._pi_xi)
        else:
            inertia = (aba[0], self._pi_xi)  # (unused: no inertia moves)
        S = y[n:].reshape(self.nx, self.r)
        self._rates(self.layout, v, self.buffers.F, aba, self.buffers.dtau, self.buffers.dlam_rate, inertia, S,
                    self.buffers.A, ydot[n:].reshape(self.nx, self.r))  # fmt: skip
        return v, ydot

    def _track_branches(self, t: float) -> None:
        """Keep the stretches of the step's start and each cord's branch at the stages since (:meth:`jump`)."""
        stretch = self.buffers.branches[0][0]
        if self._accepted is None or t == self._accepted[0]:
            # the run's first state, or a step's start evaluated again (after a breakpoint, a jump): a
            # command that steps at a breakpoint moves the stretch at a fixed time, no event of theta
            self._accepted = (t, stretch.copy())
        else:
            self._stages.append((t, stretch > 0.0))

    def jump(self, t: float, q: np.ndarray, y: np.ndarray) -> bool:
        """After an accepted step to time t [s]: S's jump where a cord went taut in it (module docstring).

        The integrator's hook (:func:`~pantomime.numerics.integrator.integrate`'s ``jump``): the
        last evaluation was at this state, so the buffers hold its stretches, moment arms G,
        fixed-state stretch derivatives and M^-1. Changes S in ``y`` in place; True if it did.
        """
        if not self.jumps_carried:
            return False
        assert self._accepted is not None  # (the first evaluation set it)
        t_before, before = self._accepted
        now = self.buffers.branches[0][0]
        self._accepted = (float(t), now.copy())
        inside = [taut for ts, taut in self._stages if t_before < ts < t]  # (a rejected try's stages too)
        self._stages.clear()
        ends = now > 0.0
        for taut in inside:  # a stage on the other branch than both ends: a crossing and back, no jump seen
            self._within.update(np.flatnonzero((ends == (before > 0.0)) & (taut != ends)).tolist())
        gone_taut = np.flatnonzero((before <= 0.0) & (now > 0.0))
        if gone_taut.size == 0:
            return False
        nv, S = self.nv, y[self.y_size :].reshape(self.nx, self.r)
        G, dl = self._direction_args[2][2], self._direction_args[2][3]
        damping, Minv = self.dynamics.layer.damping, self._aba[2]  # [N s/m] the arm of theta's, the kernel's c
        for j in gone_taut:
            # d(stretch)/dxi along the motion: through the state, and at a fixed state (dslack/dxi in muscle[0])
            dstretch = G[j] @ S[:nv] + dl[j] - self.directions.muscle[0, j]
            dS_v = -damping[j] * np.outer(Minv @ G[j], dstretch)
            since = (t - t_before) * now[j] / (now[j] - before[j])  # [s] since the crossing (stretch linear)
            S[nv : 2 * nv] += dS_v
            S[:nv] += since * dS_v  # dq' = dv: the configuration's rows have moved since
        self.jumps += gone_taut.size
        return True

    def events(self, names) -> tuple[str, ...]:
        """The state events of this run, from the evaluations so far: cords slack and taut, a stop touched."""
        return self._cord_events(names) + self._stop_events()

    def _cord_events(self, names) -> tuple[str, ...]:
        from ..numerics.kernels.variational import SLACK, TAUT

        flags = self.buffers.flags
        return tuple(f"cord {name} went slack and taut" for name, f in zip(names, flags[:-1]) if f & TAUT and f & SLACK)

    def _stop_events(self) -> tuple[str, ...]:
        from ..numerics.kernels.variational import STOP

        return ("a bone stop was touched",) if self.buffers.flags[-1] & STOP else ()

    def unhandled(self, names) -> tuple[str, ...]:
        """The events S's jumps do not carry (module docstring), from the evaluations so far.

        A stop touched; for the servo model, any cord's; a cord whose branch changed and
        changed back within one step (no jump seen: the step control keeps such steps short,
        and none was seen on the motions tried).
        """
        if not self.jumps_carried:
            return self.events(names)
        within = tuple(f"cord {names[j]} went slack and taut within one step" for j in sorted(self._within))
        return self._stop_events() + within


def start_sensitivity(arm: Arm, space, theta, motion: Motion, q0: np.ndarray, directions, shape) -> np.ndarray:
    """S at the start, ``shape`` (nx, r): zero, or the rest pose's dq/dxi = K^-1 dQ/dxi for a motion with ``start``.

    Q is the restoring force of statics (:func:`.holds.force_derivatives`, the function
    :func:`~.motion.start_pose` solves): at rest, the servos held, no damper acts. (The
    dynamics' force at rest differs from it by the dampers of the commands' own rate.)
    """
    from ..physics.gravity import as_gravity
    from .holds import Hold, equilibrium, force_derivatives

    S0 = np.zeros(shape)
    if motion.start is None:
        return S0
    t0 = float(motion.instructions.t[0])
    at = space.apply(arm, theta)
    hold = Hold(np.asarray(motion.instructions.reorder(at.muscle_names)(t0), dtype=float),
                np.asarray(as_gravity(motion.gravity)(t0), dtype=float), q0, motion.label)  # fmt: skip
    _, K = equilibrium(at, hold)  # q0 is its rest pose already: K there
    dQ = force_derivatives(arm, space, theta, [hold], q0[None], directions, np.ones(shape[1]))[0]
    S0[: at.nv] = np.linalg.solve(K, dQ)
    return S0


def error_weights(dynamics, n_sensitivity: int) -> np.ndarray:
    """Error weights of the chart, y and S: the squared error norm is the motion's plus the sensitivity's.

    The integrator's norm is the RMS over every weighted entry; these weights make it
    ``sqrt(e_motion^2 + (SENSITIVITY_WEIGHT e_S)^2)``, e_motion the norm a prediction alone
    takes (its own entries and weights) and e_S the RMS of S's errors relative to 1 + |S|:
    no step is accepted that the prediction alone would reject.
    """
    own = np.concatenate([np.ones(dynamics.nv), dynamics.error_weights()])
    n_own = np.count_nonzero(own)
    total = n_own + (n_sensitivity if SENSITIVITY_WEIGHT > 0 else 0)
    return np.concatenate(
        [own * np.sqrt(total / n_own), np.full(n_sensitivity, SENSITIVITY_WEIGHT * np.sqrt(total / n_sensitivity))]
    )


@dataclass(frozen=True)
class SensitivityRun:
    """One integration of a motion and its sensitivity, at the motion's times.

    Attributes:
        arm: the arm of theta it ran on. q: (N, nq) configurations.
        S: (N, nx, r) the state's sensitivity (configuration rows in the tangent space).
        events: the state events seen (cords going slack and taut, a stop touched).
        unhandled: those S's jumps do not carry, so S does not hold
            (:attr:`~.finite_differences.MotionJacobian.events`).
        evaluations: of the right-hand side (each one of the motion and of S).
        jumps: cords gone taut, each a jump of S.
    """

    arm: Arm
    q: np.ndarray
    S: np.ndarray
    events: tuple[str, ...]
    unhandled: tuple[str, ...]
    evaluations: int
    jumps: int = 0


def integrate_sensitivity(arm: Arm, space, theta: np.ndarray, motion: Motion, directions: np.ndarray) -> SensitivityRun:
    """The motion and its sensitivity along ``directions`` (n, r) at ``theta`` (module docstring).

    ``arm`` the nominal arm (``space`` made of it). Raises
    :class:`~pantomime.errors.SimulationError` (or StaticsError) when the prediction fails.
    """
    from ..errors import SimulationError, StepFailure
    from ..numerics.integrator import integrate
    from ..parameters.kernel_directions import kernel_directions
    from ..physics.dynamics import ArmDynamics
    from .motion import start_pose

    at = space.apply(arm, theta)
    dynamics = ArmDynamics(at, motion.instructions, motion.gravity, motion.servo)
    rhs = VariationalRightHandSide(dynamics, kernel_directions(space, arm, theta, directions))
    t0 = float(dynamics.instructions.t[0])
    q0 = start_pose(at, motion) if motion.start is not None else (at.rest_q() if motion.q0 is None else motion.q0)
    y0 = dynamics.initial_y(np.zeros(at.nv), dynamics.instructions(t0))
    S0 = start_sensitivity(arm, space, theta, motion, q0, directions, (rhs.nx, rhs.r))
    t_eval = np.unique(np.concatenate([[t0], motion.t]))
    size = rhs.y_size + rhs.nx * rhs.r
    out_q, out_y = np.zeros((t_eval.size, at.nq)), np.zeros((t_eval.size, size))
    weights = error_weights(dynamics, rhs.nx * rhs.r)
    breakpoints = np.concatenate([dynamics.instructions.breakpoints, dynamics.gravity.breakpoints])
    try:
        stats = integrate(dynamics.model, rhs, q0, np.concatenate([y0, S0.ravel()]), t_eval, tol=motion.tol,
                          breakpoints=breakpoints, weights=weights, check=dynamics.check,
                          samples=(out_q, out_y), jump=rhs.jump)  # fmt: skip
    except StepFailure as failure:
        raise SimulationError(f"the sensitivity of {motion.label or 'a motion'} stopped: {failure}") from None
    rows = np.searchsorted(t_eval, motion.t)
    S = out_y[rows, rhs.y_size :].reshape(len(rows), rhs.nx, rhs.r)
    names = at.muscle_names
    return SensitivityRun(at, out_q[rows], S, rhs.events(names), rhs.unhandled(names), stats.evaluations, rhs.jumps)


def motion_jacobian(arm: Arm, space, theta: np.ndarray, motion: Motion, directions: np.ndarray) -> MotionJacobian:
    """The :class:`~.finite_differences.MotionJacobian` of ``motion`` at ``theta`` along ``directions`` (n, r).

    The markers' point Jacobians times :func:`integrate_sensitivity`'s configuration rows.
    """
    from .holds import marker_jacobian_at

    run = integrate_sensitivity(arm, space, theta, motion, directions)
    nv = run.arm.nv
    J = np.stack([np.einsum("mav,vr->mar", marker_jacobian_at(run.arm, qk), Sk[:nv]) for qk, Sk in zip(run.q, run.S)])
    return MotionJacobian(motion, marker_positions(run.arm, run.q), J, events=run.unhandled)


def _jacobian_job(arm: Arm, context, item):
    """A worker's job: the analytical :class:`MotionJacobian` of motion ``item[0]`` at ``item[1]`` along ``item[2]``."""
    from ..errors import PantomimeError

    space, motions = context
    index, theta, directions = item
    try:
        return motion_jacobian(arm, space, theta, motions[index], directions)
    except PantomimeError as e:
        return f"{type(e).__name__}: {e}"


def jacobians(batch, space, theta, motions, steps, *, directions=None, progress=None) -> list[MotionJacobian]:
    """The motions' Jacobians at ``theta``, analytical: each motion one job of ``batch``.

    Same arguments and result as :func:`.finite_differences.jacobians` (``batch`` from its
    ``open_batch``). A motion with :attr:`~.finite_differences.MotionJacobian.events` is done
    by its finite differences instead (forward, ``steps``), its events kept in the result.
    """
    from . import finite_differences

    theta = np.asarray(theta, dtype=float)
    D = np.eye(space.size) if directions is None else np.asarray(directions, dtype=float)
    results = batch.map(_jacobian_job, [(i, theta, D) for i in range(len(motions))], progress)
    out: list[MotionJacobian | None] = []
    redo = []
    for i, result in enumerate(results):
        if isinstance(result, str):
            raise finite_differences._failure(motions[i], result)
        out.append(None if result.events else result)
        if result.events:
            redo.append(i)
    if redo:  # state events: finite differences of the whole predictions (one Batch for them all)
        fd = finite_differences.jacobians(batch, space, theta, [motions[i] for i in redo], steps, directions=D,
                                          indices=redo)  # fmt: skip
        for i, mj in zip(redo, fd):
            out[i] = replace(mj, events=results[i].events)
    return [mj for mj in out if mj is not None]
