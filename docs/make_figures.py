"""Draw docs/frames.png from the bundled model: ``python docs/make_figures.py``.

Two poses of the arm (the rest pose, and the seed's Euler angles zero: arm forward,
theta1 = 0), each seen from the skeleton's right (z_i forward to the right, x_i up) and
from above (y_i right to the right, z_i forward up the page). Both views are
right-handed with the third axis towards the reader. Arrows: inertial axes at the
shoulder, u at the shoulder, f at the elbow; orange: muscle paths.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from pantomime import load_arm  # noqa: E402

VIEWS = {  # name -> (horizontal axis index, vertical axis index, labels)
    "seen from the right": (2, 0, ("z_i forward [m]", "x_i up [m]")),
    "seen from above": (1, 2, ("y_i right [m]", "z_i forward [m]")),
}
COLOURS = ("tab:red", "tab:green", "tab:blue")


def draw(ax, arm, euler, view):
    """Draw the arm at seed angles ``euler`` [rad] in one 2-D view."""
    h, v, labels = VIEWS[view]
    q = arm.q_from_euler(np.asarray(euler, dtype=float))
    pin.forwardKinematics(arm.model, arm.data, q)
    pin.updateFramePlacements(arm.model, arm.data)
    placement = lambda name: arm.data.oMf[arm.model.getFrameId(name)]  # noqa: E731
    shoulder, elbow, hand = (placement(n).translation for n in ("upper_arm", "forearm", "hand"))
    points = arm.muscles.points_world(arm.data)
    for a, b in zip(arm.muscles.seg_a, arm.muscles.seg_b):
        ax.plot(points[[a, b], h], points[[a, b], v], color="darkorange", lw=0.7)
    bones = np.array([shoulder, elbow, hand])
    ax.plot(bones[:, h], bones[:, v], "k-", lw=6, alpha=0.3, solid_capstyle="round")
    for origin, R, length, names in (
        (np.zeros(3), np.eye(3), 0.2, ("x_i", "y_i", "z_i")),
        (shoulder, placement("upper_arm").rotation, 0.1, ("x_u", "y_u", "z_u")),
        (elbow, placement("forearm").rotation, 0.1, ("x_f", "y_f", "z_f")),
    ):
        for k in range(3):
            d = length * R[:, k]
            if np.hypot(d[h], d[v]) < 0.02 * length:  # axis pointing at the reader
                ax.plot(origin[h], origin[v], "o", mfc="none", color=COLOURS[k], ms=7)
                ax.annotate(
                    names[k],
                    (origin[h], origin[v]),
                    color=COLOURS[k],
                    xytext=(4, -10),
                    textcoords="offset points",
                    fontsize=8,
                )
                continue
            ax.annotate(
                "",
                (origin[h] + d[h], origin[v] + d[v]),
                (origin[h], origin[v]),
                arrowprops={"arrowstyle": "->", "color": COLOURS[k], "lw": 1.5},
            )
            ax.text(origin[h] + 1.1 * d[h], origin[v] + 1.1 * d[v], names[k], color=COLOURS[k], fontsize=8)
    ax.plot(hand[h], hand[v], "o", color="m")
    ax.text(hand[h], hand[v], "  hand", color="m", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-0.55, 0.8)
    ax.set_ylim(-0.85, 0.35) if view == "seen from the right" else ax.set_ylim(-0.35, 0.8)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(alpha=0.3)


def main():
    """Write docs/frames.png."""
    arm = load_arm()
    poses = (
        (arm.rest_euler, "rest: phi -90, theta1 90, psi 180, theta2 17 deg"),
        (np.array([0.0, 0.0, 0.0, 0.6]), "phi = theta1 = psi = 0 (arm forward), theta2 34 deg"),
    )
    fig, axes = plt.subplots(2, 2, figsize=(11, 10))
    for row, (euler, title) in enumerate(poses):
        for col, view in enumerate(VIEWS):
            draw(axes[row, col], arm, euler, view)
            axes[row, col].set_title(f"{title}\n{view}", fontsize=9)
    fig.suptitle("PANTOMIME frames, drawn from urdf/ by docs/make_figures.py")
    fig.tight_layout()
    out = Path(__file__).resolve().parent / "frames.png"
    fig.savefig(out, dpi=90)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
