"""Export the arm as MJCF (MuJoCo): ball shoulder, hinge elbow, spatial tendons, actuators.

Bodies (``docs/mujoco.md``): the world body is the inertial frame i (x_i up). ``humerus``
carries the ball joint; its body frame is the seed's t frame (z_t along the humerus), so
the ball joint's qpos is the quaternion of R_i_t, which Pinocchio stores (x, y, z, w) and
MuJoCo (w, x, y, z), and its qvel is the angular velocity in the t frame, exactly the
core's spherical v[:3]. ``forearm`` carries the hinge (theta2 about its z). Inertias are
the core's, servo masses included. Each muscle is a spatial tendon through sites at its
path points and drives a position actuator, ``force = kp (ctrl - L) - kv dL/dt`` with
kp = k, kv = c, clamped to pulling (force <= 0 shortens the tendon). The control is the
effective rest length :func:`control`. Stops are not exported (no joint limits).
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

MAX_PULL = 1e6  # [N] magnitude of the (pulling-only) actuator force range: no real limit


def _vec(x) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(x))


def _quat_wxyz(R: np.ndarray) -> str:
    from .frames import quaternion_from_rotation

    x, y, z, w = quaternion_from_rotation(R)
    return _vec([w, x, y, z])


def _inertial(inertia) -> str:
    inertia_com = inertia.inertia  # about the centre of mass, body axes [kg m^2]
    full = [inertia_com[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]
    return f'<inertial pos="{_vec(inertia.lever)}" mass="{inertia.mass:.17g}" fullinertia="{_vec(full)}"/>'


def to_mjcf(arm, gravity: float = 9.81, timestep: float = 1e-4) -> str:
    """MJCF text of a spherical-shoulder arm (``load_arm()``); gravity [m/s^2] along -x_i."""
    if arm.shoulder != "spherical":
        raise ValueError("export the spherical-shoulder arm: load_arm(..., shoulder='spherical')")
    if not (np.isfinite(timestep) and timestep > 0) or not np.isfinite(gravity):
        from ..errors import OptionError

        raise OptionError(f"timestep {timestep} s must be > 0 and gravity {gravity} m/s^2 finite")
    from ..physics.dynamics import joint_damping

    model, layer = arm.model, arm.muscles
    shoulder, elbow = arm.shoulder_joint, arm.elbow_joint
    if model.joints[elbow].shortname() != "JointModelRZ":
        raise ValueError("the elbow must turn about z of its frame to be exported")
    sites: dict[int, list] = {0: [], shoulder: [], elbow: []}
    for j, name in enumerate(layer.names):
        start = layer.seg_start[j]
        end = layer.seg_start[j + 1] if j + 1 < len(layer.names) else len(layer.seg_a)
        points = list(layer.seg_a[start:end]) + [layer.seg_b[end - 1]]
        for k, pidx in enumerate(points):
            sites[int(layer.point_joint[pidx])].append(
                f'<site name="{name}_{k}" pos="{_vec(layer.point_local[pidx])}" size="0.004"/>'
            )
    hand = model.frames[arm.hand_frame]
    sites[hand.parentJoint].append(f'<site name="hand" pos="{_vec(hand.placement.translation)}" size="0.01"/>')
    elbow_placement = model.jointPlacements[elbow]
    d_shoulder, d_elbow = joint_damping(arm)  # the one reader of the URDF's damping
    tendons, actuators = [], []
    for j, name in enumerate(layer.names):
        n_points = len(arm.muscle_file.muscles[j].path)
        refs = "".join(f'<site site="{name}_{k}"/>' for k in range(n_points))
        tendons.append(f'<spatial name={quoteattr(name)} width="0.002">{refs}</spatial>')
        actuators.append(
            f"<position name={quoteattr(name)} tendon={quoteattr(name)} "
            f'kp="{layer.tubing.stiffness[j]:.17g}" '
            f'kv="{layer.damping[j]:.17g}" ctrllimited="false" forcelimited="true" '
            f'forcerange="{-MAX_PULL:g} 0"/>'
        )
    nl = "\n        "
    visual = 'contype="0" conaffinity="0"'  # drawing only: contacts are disabled anyway
    humerus_geom = (
        f'<geom type="capsule" fromto="0 0 0 0 0 {elbow_placement.translation[2]:.6g}" size="0.014" {visual}/>'
    )
    forearm_geom = (
        f'<geom type="capsule" fromto="0 0 0 {hand.placement.translation[0]:.6g} 0 0" size="0.012" {visual}/>'
    )
    forearm_open = (
        f'<body name="forearm" pos="{_vec(elbow_placement.translation)}" quat="{_quat_wxyz(elbow_placement.rotation)}">'
    )
    return f"""<mujoco model={quoteattr(model.name or "pantomime_arm")}>
  <!-- PANTOMIME arm exported by `pantomime export-mjcf` (docs/mujoco.md). SI units.
       World = inertial frame i: x up, y to the skeleton's right, z forward.
       Ball qpos (w, x, y, z) = R_i_t; Pinocchio stores the same quaternion (x, y, z, w).
       Actuator control = effective rest length [m], pantomime.model.mjcf.control(). -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{timestep:g}" integrator="RK4" gravity="{-gravity:.17g} 0 0">
    <flag contact="disable"/>
  </option>
  <worldbody>
    {nl.join(sites[0])}
    <body name="humerus" pos="0 0 0">
      <joint name="shoulder" type="ball" damping="{d_shoulder:.17g}"/>
      {_inertial(model.inertias[shoulder])}
      {humerus_geom}
      {nl.join(sites[shoulder])}
      {forearm_open}
        <joint name="elbow" type="hinge" axis="0 0 1" damping="{d_elbow:.17g}"/>
        {_inertial(model.inertias[elbow])}
        {forearm_geom}
        {nl.join(sites[elbow])}
      </body>
    </body>
  </worldbody>
  <tendon>
    {nl.join(tendons)}
  </tendon>
  <actuator>
    {nl.join(actuators)}
  </actuator>
</mujoco>
"""


def control(arm, lam: np.ndarray, lam_rate: np.ndarray) -> np.ndarray:
    """Actuator controls [m] that reproduce the core's tension law for horn angles [rad].

    The core's damping acts on stretch_rate = dL/dt + r dlambda/dt, MuJoCo's kv on dL/dt
    only; the control is the effective rest length cord + tubing - r lambda, less
    (c / k) r dlambda/dt, which makes ``kp (ctrl - L) - kv dL/dt`` equal to minus the core's
    tension whenever the muscle is taut (with c = 0 the plain rest length).
    """
    layer = arm.muscles
    lam, lam_rate = np.asarray(lam, dtype=float), np.asarray(lam_rate, dtype=float)
    rest = layer.slack_length - layer.horn_radius * lam
    return rest - layer.damping / layer.tubing.stiffness * layer.horn_radius * lam_rate
