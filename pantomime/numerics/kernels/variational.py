"""Compiled right-hand side of the arm's variational (forward sensitivity) equations.

The state x = (q, v, lambda) (lambda the horn angles, for the servo model only) moves as
``q' = v`` (on the manifold), ``v' = ABA(q, v, tau(t, x; theta); inertias)``, ``lambda' =
rho(t, x; theta)``. Its sensitivity along r directions in theta, ``S = dx/dxi`` (nx, r)
with the configuration's rows in the tangent space (a perturbed configuration is
``q (+) dq``, Pinocchio's ``integrate``: ``q exp(dq)`` for a quaternion joint, the chart
of :mod:`pantomime.numerics.manifold_chart`), obeys::

    dq'  = dv - v x dq                     (quaternion joints; dv for vector joints)
    dv'  = (ABA_q + M^-1 tau_q) dq + (ABA_v + M^-1 tau_v) dv + M^-1 tau_lambda dlambda
           + M^-1 tau_xi - M^-1 Y(q, v, v') pi_xi
    dlambda' = rho_x S + rho_xi

The ``- v x dq`` term: with q' = q v (body velocity) and q_p = q exp(dq), d(dq)/dt =
dv + dq x v. ABA_q, ABA_v and M^-1 are Pinocchio's ``computeABADerivatives`` (torque held);
``Y`` its joint-torque regressor (``RNEA = Y pi``, linear in each body's ten dynamic
parameters pi), so a change of inertia at fixed tau accelerates by ``-M^-1 Y dpi``.
tau_xi and rho_xi are analytical (:mod:`.cord_directions`). tau_x and rho_x are finite
differences of the compiled force pass (:func:`state_jacobian`): their analytical form
would need the second derivatives of every path length in q and the swing-twist bone
stops', while the pass costs ~2 us. Central in q and lambda (steps of 1e-6 rad: truncation
and rounding both ~1e-10 relative); forward in v, where the forces are piecewise affine
(dampers c sd, bursae -d omega, the stops' k pen + c rate, the servo's load factor linear
in the tension), so a step of 1e-4 rad/s is exact to rounding (~1e-11 relative) but
within a step of a kink. With the state itself, 1 + 3 nv + 2 ms passes: 13 for ideal servos.
For ideal servos, a perturbed pass keeps every cord on the law's branch of the state
(:func:`hold_cord_branches`): taut cords on the taut branch, slack or clipped ones at 0.
The jump of a cord's damper where it goes taut is then no difference quotient (c sd / 2h)
but the sensitivity's jump, :mod:`pantomime.sensitivity.analytic`'s.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..manifold_chart import QUATERNION, chart_point
from .arm_pass import arm_forces
from .cord_directions import cord_directions, current_moment_arms
from .cords import elastic_extension
from .jit_options import ENTRY, WITHOUT_WRAPPERS

TAUT, SLACK, STOP = 1, 2, 4  # bits of the event flags: a cord seen taut, seen slack; a bone stop touched


@njit(**WITHOUT_WRAPPERS)  # reads the kernel's structref: numba's runtime
def hold_cord_branches(k, base_tension, J, G, tau):
    """Adds to ``tau`` [N m], a perturbed pass's, what puts every cord back on the law's branch of the base state.

    A cord taut at the base state (``base_tension`` (m,) [N] > 0) pulls with the taut branch's
    tension (elastic extension plus damper, unclipped) at the perturbed state, one slack or
    clipped there pulls nothing: the differences are then the one-sided derivatives of the
    branch the state is on, not a difference across a cord's jump (its damper, c sd, at
    stretch 0), which the caller's jumps carry instead (:mod:`pantomime.sensitivity.analytic`).
    ``J`` (P, 3, nv), ``G`` (m, nv) scratch; used only where a cord changed branch.
    """
    params, out_muscle = k.muscle_params, k.out_muscle
    arms_known = False
    for j in range(base_tension.shape[0]):
        tension = out_muscle[4, j]
        if (base_tension[j] > 0.0) == (tension > 0.0):
            continue
        held = 0.0
        if base_tension[j] > 0.0:
            held = elastic_extension(out_muscle[2, j], params[2, j], params[7, j], params[8, j])
            held += params[3, j] * out_muscle[3, j]
        if not arms_known:
            current_moment_arms(k, J, G)
            arms_known = True
        for r in range(tau.shape[0]):  # tau = -sum_j T_j G_j
            tau[r] -= (held - tension) * G[j, r]


@njit(**ENTRY)
def state_jacobian(time, segment_time, q, y, k, layout, steps, work, out_F, branches):
    """``out_F`` (nv + ms, nx): d(tau [N m], horn rates [rad/s])/d(dq, v, lambda), finite differences.

    ms = m for the servo model (horn rates in y), else 0; nx = 2 nv + ms. ``steps`` (nx,)
    [rad, rad/s, rad]: central differences in dq and lambda, forward in v (module docstring)
    from the state's own forces, which the caller has just evaluated (``k.out_tau``, and
    its horn rates in ``work[3]``). ``work`` = (q (nq,), y (y size,), ydot (y size,), horn
    rates (m,), delta (nv,), tau (nv,)) scratch. ``branches`` = (base (2, m): stretch [m]
    and tension [N] at the state, then J (P, 3, nv), G (m, nv) scratch): for
    ideal servos each cord stays on its branch of the law (:func:`hold_cord_branches`).
    Leaves ``k.out_tau`` as it found it, the kernel's other outputs at the last perturbed state.
    """
    q_work, y_work, ydot_work, rates0, delta, tau0 = work
    base, J, G = branches
    tau = k.out_tau
    nv, nx, ms = tau.shape[0], out_F.shape[1], out_F.shape[0] - tau.shape[0]
    for r in range(nv):
        tau0[r] = tau[r]
    for c in range(nx):
        h = steps[c]
        forward = nv <= c < 2 * nv
        for r in range(nv):
            out_F[r, c] = -tau0[r] / h if forward else 0.0
        for r in range(ms):
            out_F[nv + r, c] = -rates0[r] / h if forward else 0.0
        for sign in (1.0, -1.0):
            if forward and sign < 0.0:
                continue
            for i in range(y.shape[0]):
                y_work[i] = y[i]
            if c < nv:  # q (+) sign h e_c, the integrator's chart
                delta[c] = sign * h
                chart_point(q, delta, layout, q_work)
                delta[c] = 0.0
            else:  # v, then lambda: y = (v, lambda, ...)
                for i in range(q.shape[0]):
                    q_work[i] = q[i]
                y_work[c - nv] += sign * h
            arm_forces(time, segment_time, q_work, y_work, ydot_work, k)
            if ms == 0:  # (the servo model's horn rates follow the tension too: its events go to differences)
                hold_cord_branches(k, base[1], J, G, tau)
            scale = sign / h if forward else sign / (2.0 * h)
            for r in range(nv):
                out_F[r, c] += scale * tau[r]
            for r in range(ms):
                out_F[nv + r, c] += scale * ydot_work[nv + r]
    for r in range(nv):
        tau[r] = tau0[r]


@njit(**ENTRY)
def variational_forces(time, segment_time, q, y, ydot, k, jacobian_args, direction_args, outputs, flags):
    """One evaluation's forces and their derivatives: the pass, :func:`.cord_directions`, :func:`state_jacobian`.

    Args:
        time, segment_time, q, y: as :func:`.arm_pass.arm_forces` (``y`` the state's own extra variables).
        ydot: (y size,) filled from nv on (ABA gives the first nv), ``k.out_tau`` and ``k.out_g`` too.
        jacobian_args: (layout, steps, work, out_F, branches) of :func:`state_jacobian`; its
            ``branches[0]`` (2, m) is filled here: stretch [m] and tension [N] of every cord.
        direction_args: (directions, point_segments, scratch) of :func:`.cord_directions.cord_directions`.
        outputs: (out_dtension, out_dtau, out_dlam_rate) of it.
        flags: (m + 1,) int64 event bits, or-ed: per cord :data:`TAUT` or :data:`SLACK`, last :data:`STOP`.
    """
    arm_forces(time, segment_time, q, y, ydot, k)
    layout, steps, work, out_F, branches = jacobian_args
    base = branches[0]
    for j in range(base.shape[1]):
        base[0, j] = k.out_muscle[2, j]  # stretch: the jumps' (pantomime.sensitivity.analytic)
        base[1, j] = k.out_muscle[4, j]  # tension: the branches held in state_jacobian
    directions, point_segments, scratch = direction_args
    out_dtension, out_dtau, out_dlam_rate = outputs
    # first, while the kernel's scratch holds this state's kinematics
    cord_directions(k, y, directions, point_segments, scratch, out_dtension, out_dtau, out_dlam_rate)
    m = flags.shape[0] - 1
    for j in range(m):
        flags[j] |= TAUT if k.out_muscle[4, j] > 0.0 else SLACK
    if k.out_stops[4] > 0.0 or k.out_stops[5] > 0.0 or k.out_stops[6] > 0.0:
        flags[m] |= STOP
    rates0, nv = work[3], k.out_tau.shape[0]
    for j in range(out_F.shape[0] - nv):
        rates0[j] = ydot[nv + j]
    state_jacobian(time, segment_time, q, y, k, layout, steps, work, out_F, branches)


@njit(**ENTRY)
def variational_rates(layout, v, F, aba, dtau, dlam_rate, inertia, S, out_A, out_Sdot):
    """``out_Sdot`` (nx, r): the variational equations' rates (module docstring) at one state.

    Args:
        layout: the chart's joint layout (:func:`~pantomime.numerics.manifold_chart.chart_layout`).
        v: (nv,) [rad/s]. F: :func:`state_jacobian`'s (nv + ms, nx).
        aba: (ABA_q, ABA_v, M^-1), each (nv, nv), Pinocchio's, at this state and gravity.
        dtau: (nv, r) [N m]; dlam_rate: (m, r) [rad/s] (used only for the servo model's rows).
        inertia: (Y (nv, 10 nb), pi_xi (10 nb, r)); pi_xi with no rows: no inertia moves.
        S: (nx, r) the sensitivity; out_A (nv, nx) scratch.
    """
    ddq_dq, ddq_dv, Minv = aba
    Y, pi_xi = inertia
    nv, nx, r = v.shape[0], S.shape[0], S.shape[1]
    for i in range(nv):  # A = [ABA_q + M^-1 tau_q, ABA_v + M^-1 tau_v, M^-1 tau_lambda]
        for c in range(nx):
            a = ddq_dq[i, c] if c < nv else (ddq_dv[i, c - nv] if c < 2 * nv else 0.0)
            for kk in range(nv):
                a += Minv[i, kk] * F[kk, c]
            out_A[i, c] = a
    for i in range(nv):
        for c in range(r):
            out_Sdot[i, c] = S[nv + i, c]
    for j in range(layout.shape[0]):  # - v x dq on each quaternion joint's three rows
        if layout[j, 0] != QUATERNION:
            continue
        iv = layout[j, 2]
        w0, w1, w2 = v[iv], v[iv + 1], v[iv + 2]
        for c in range(r):
            d0, d1, d2 = S[iv, c], S[iv + 1, c], S[iv + 2, c]
            out_Sdot[iv, c] -= w1 * d2 - w2 * d1
            out_Sdot[iv + 1, c] -= w2 * d0 - w0 * d2
            out_Sdot[iv + 2, c] -= w0 * d1 - w1 * d0
    for i in range(nv):
        for c in range(r):
            total = 0.0
            for kk in range(nv):
                total += Minv[i, kk] * dtau[kk, c]
            out_Sdot[nv + i, c] = total
        for kk in range(nx):
            a = out_A[i, kk]
            if a != 0.0:
                for c in range(r):
                    out_Sdot[nv + i, c] += a * S[kk, c]
    if pi_xi.shape[0] > 0:  # - M^-1 (Y pi_xi)
        Y_pi = np.zeros((nv, r))
        for kk in range(nv):
            for p in range(pi_xi.shape[0]):
                y_kp = Y[kk, p]
                if y_kp != 0.0:
                    for c in range(r):
                        Y_pi[kk, c] += y_kp * pi_xi[p, c]
        for i in range(nv):
            for kk in range(nv):
                coefficient = Minv[i, kk]
                for c in range(r):
                    out_Sdot[nv + i, c] -= coefficient * Y_pi[kk, c]
    for i in range(nx - 2 * nv):  # the servo model's horn angles
        for c in range(r):
            total = dlam_rate[i, c]
            for kk in range(nx):
                total += F[nv + i, kk] * S[kk, c]
            out_Sdot[2 * nv + i, c] = total
