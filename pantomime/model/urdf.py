"""URDF -> Pinocchio models of the arm, in the seed's Euler form or with a spherical shoulder.

The URDF writes the shoulder as three revolute joints ``shoulder_phi`` (about z),
``shoulder_theta1`` (about x) and ``shoulder_psi`` (about z) with one common origin and
massless links between them, then the ``elbow``. Pinocchio and yourdfpy know no
spherical joint, so this module parses the URDF with Pinocchio (the Euler form, q =
(phi, theta1, psi, theta2) exactly as in the seed) and, for the spherical form, rebuilds
the tree with one ``JointModelSpherical`` in place of the three revolute joints
(q = (quaternion x, y, z, w, theta2), v = (upper-arm angular velocity in the t frame,
theta2_dot)).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelFileError

SHOULDER_JOINTS = ("shoulder_phi", "shoulder_theta1", "shoulder_psi")
SHOULDER_AXES = ("JointModelRZ", "JointModelRX", "JointModelRZ")
ELBOW_JOINT = "elbow"
HAND_FRAME = "hand"
UPPER_ARM_LINK = "upper_arm"
FOREARM_LINK = "forearm"
INERTIA_TOLERANCE = 1e-12  # [kg m^2] slack on the triangle inequalities for rounding


def load_euler_model(urdf: Path) -> pin.Model:
    """Parse ``urdf`` and check it has the structure the seed's equations assume."""
    urdf = Path(urdf)
    if not urdf.is_file():
        raise ModelFileError(f"{urdf}: URDF file not found; pass the path of an existing .urdf")
    tree = _parse_xml(urdf)
    with _captured_stderr() as complaints:
        try:
            model = pin.buildModelFromUrdf(str(urdf))
        except (RuntimeError, ValueError):
            model = None
    problems = _urdfdom_errors(complaints.text)
    if model is None or problems:
        # urdfdom prints its reasons on stderr (and may go on with a default for a bad number): name them
        raise ModelFileError(_urdf_problem(urdf, tree, problems))
    names = list(model.names)[1:]
    expected = [*SHOULDER_JOINTS, ELBOW_JOINT]
    if names != expected:
        raise ModelFileError(
            f"{urdf}: movable joints are {names}; PANTOMIME expects exactly {expected} "
            "in that order (three shoulder revolutes about z, x, z, then the elbow)"
        )
    for joint_id, (name, axis) in enumerate(zip(SHOULDER_JOINTS, SHOULDER_AXES), start=1):
        shortname = model.joints[joint_id].shortname()
        if shortname != axis:
            raise ModelFileError(
                f"{urdf}: joint '{name}' is {shortname}; its <axis> must be "
                f"{'0 0 1' if axis.endswith('Z') else '1 0 0'}"
            )
        if joint_id > 1 and not model.jointPlacements[joint_id].isIdentity(1e-12):
            raise ModelFileError(
                f"{urdf}: joint '{name}' has a non-zero <origin>; the three shoulder joints "
                'must share one origin (xyz="0 0 0" rpy="0 0 0" after the first)'
            )
        if joint_id < 3 and model.inertias[joint_id].mass > 0:
            raise ModelFileError(
                f"{urdf}: the link after joint '{name}' has mass; the links between the "
                "shoulder joints must be massless (remove their <inertial>)"
            )
    check_damping(urdf, tree, model)
    if model.joints[4].shortname() not in ("JointModelRZ", "JointModelRevoluteUnaligned"):
        raise ModelFileError(f"{urdf}: joint 'elbow' must be revolute")
    for name in (UPPER_ARM_LINK, FOREARM_LINK, HAND_FRAME):
        if not model.existFrame(name):
            raise ModelFileError(f"{urdf}: no link named '{name}'; the arm needs it")
    for link in (UPPER_ARM_LINK, FOREARM_LINK):
        check_inertia(model.inertias[model.frames[model.getFrameId(link)].parentJoint], f"{urdf}: link '{link}'")
    model.gravity = pin.Motion(np.array([-9.81, 0.0, 0.0, 0.0, 0.0, 0.0]))  # -x_i is down
    return model


def _parse_xml(urdf: Path):
    """The URDF's XML tree (lxml keeps each element's line); not well-formed XML names its line and column."""
    from lxml import etree

    try:
        return etree.parse(str(urdf), etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as e:
        line, column = e.position
        reason = " ".join(str(e.msg).split())  # lxml quotes the text around the fault, newlines included
        raise ModelFileError(
            f"{urdf}, line {line}, column {column}: not well-formed XML ({reason}); fix the tags there"
        ) from None
    except OSError as e:
        raise ModelFileError(f"{urdf}: cannot read the URDF ({e})") from None


class _Captured:
    text = ""


@contextlib.contextmanager
def _captured_stderr():
    """Collect what C++ code writes to file descriptor 2 inside the block (urdfdom's console messages)."""
    captured = _Captured()
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", "replace")


def _urdfdom_errors(text: str) -> list[str]:
    """Urdfdom's ``Error:`` messages, without its own source locations (``at line N in model.cpp``)."""
    return [" ".join(m.split()) for m in re.findall(r"Error:\s*(.+)", text) if m.strip()]


def _urdf_problem(urdf: Path, tree, problems: list[str]) -> str:
    """The first of urdfdom's complaints, located at the line of the element it names."""
    if not problems:
        return f"{urdf}: not a valid URDF (urdfdom gave no reason); check it against the URDF spec"
    where = str(urdf)
    named = (m for p in problems for m in re.findall(r"(joint|link)\s*\[([^\]]+)\]", p, flags=re.IGNORECASE))
    for kind, name in named:
        found = tree.xpath(f"//{kind.lower()}[@name=$name]", name=name)
        if found:
            where += f", line {found[0].sourceline} ({kind.lower()} '{name}')"
            break
    more = f" ({'; '.join(problems[1:])})" if len(problems) > 1 else ""
    return f"{where}: not a valid URDF: {problems[0]}{more}; fix it against the URDF spec"


def check_damping(urdf: Path, tree, model: pin.Model) -> None:
    """Refuse ``<dynamics>`` values the model would ignore, rather than let them change nothing silently.

    The shoulder is a ball: its bursa friction is one isotropic damping, read from
    ``shoulder_psi`` only (:func:`pantomime.physics.dynamics.joint_damping`); the elbow's
    from ``elbow``. A damping on ``shoulder_phi`` or ``shoulder_theta1`` other than 0 (or
    psi's own value) would be ignored, and so would any ``friction`` (not modelled).
    """
    psi_index = SHOULDER_JOINTS.index("shoulder_psi")

    def line(name: str) -> str:
        found = tree.xpath("//joint[@name=$name]/dynamics", name=name)
        return f", line {found[0].sourceline}" if found else ""

    for k, name in enumerate(SHOULDER_JOINTS[:psi_index]):
        value, used = float(model.damping[k]), float(model.damping[psi_index])
        if value != 0.0 and value != used:
            raise ModelFileError(
                f"{urdf}{line(name)}: joint '{name}' has damping {value:g} N m s/rad, which is ignored: the shoulder's "
                f"bursa friction is one isotropic damping, read from shoulder_psi ({used:g} N m s/rad); put the value "
                f"on shoulder_psi and 0 on {name}"
            )
    for k, name in enumerate([*SHOULDER_JOINTS, ELBOW_JOINT]):
        if float(model.friction[k]) != 0.0:
            raise ModelFileError(
                f"{urdf}{line(name)}: joint '{name}' has friction {float(model.friction[k]):g} N m, which PANTOMIME "
                'does not model (only viscous damping); set friction="0.0" and use damping'
            )


def check_inertia(inertia: pin.Inertia, where: str) -> None:
    """Raise unless mass > 0 and the rotational inertia is positive with triangle inequalities."""
    if not inertia.mass > 0:
        raise ModelFileError(f"{where}: mass {inertia.mass} kg must be > 0")
    principal = np.linalg.eigvalsh(inertia.inertia)
    if principal[0] < -INERTIA_TOLERANCE:
        raise ModelFileError(
            f"{where}: inertia about the centre of mass is not positive (principal moments "
            f"{principal} kg m^2); check the signs of ixy, ixz, iyz"
        )
    a, b, c = principal
    if a + b < c - INERTIA_TOLERANCE:
        raise ModelFileError(
            f"{where}: principal moments {principal} kg m^2 violate the triangle inequality "
            f"I1 + I2 >= I3 ({a + b:.3g} < {c:.3g}); no rigid body has them"
        )


def spherical_from_euler(euler: pin.Model) -> pin.Model:
    """The same arm with one spherical shoulder joint in place of the three revolutes."""
    model = pin.Model()
    model.name = euler.name
    phi, _, psi, elbow = 1, 2, 3, 4
    shoulder = model.addJoint(0, pin.JointModelSpherical(), euler.jointPlacements[phi], "shoulder")
    model.addJointFrame(shoulder, 0)
    model.appendBodyToJoint(shoulder, euler.inertias[psi], pin.SE3.Identity())
    elbow_id = model.addJoint(shoulder, euler.joints[elbow], euler.jointPlacements[elbow], ELBOW_JOINT)
    model.addJointFrame(elbow_id, 0)
    model.appendBodyToJoint(elbow_id, euler.inertias[elbow], pin.SE3.Identity())
    model.lowerPositionLimit[-1] = euler.lowerPositionLimit[-1]
    model.upperPositionLimit[-1] = euler.upperPositionLimit[-1]
    model.damping[:3] = euler.damping[psi - 1]
    model.damping[3] = euler.damping[elbow - 1]
    joint_map = {0: 0, psi: shoulder, elbow: elbow_id}
    for frame in list(euler.frames)[1:]:
        if frame.parentJoint not in joint_map:
            continue  # the massless links between the shoulder revolutes
        if frame.type == pin.FrameType.JOINT:
            continue  # addJoint made its own joint frames
        new_frame = pin.Frame(frame)
        new_frame.parentJoint = joint_map[frame.parentJoint]
        new_frame.parentFrame = 0
        model.addFrame(new_frame, False)
    model.gravity = euler.gravity
    return model
