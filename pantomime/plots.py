"""PNG plots of predictions (matplotlib, no screen needed).

3-D views draw the inertial frame right-handed as (y_i right, z_i forward, x_i up), so
"up" is up on the page.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .trajectory import EULER_NAMES, Trajectory


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _hand_3d(ax, hand, label, style="-"):
    ax.plot(hand[:, 1], hand[:, 2], hand[:, 0], style, label=label)
    ax.scatter([hand[0, 1]], [hand[0, 2]], [hand[0, 0]], marker="o", s=20)
    ax.set_xlabel("y_i right [m]")
    ax.set_ylabel("z_i forward [m]")
    ax.set_zlabel("x_i up [m]")


def _equal_3d(ax, points):
    centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
    radius = max(0.5 * np.ptp(points, axis=0).max(), 0.02)
    ax.set_xlim(centre[1] - radius, centre[1] + radius)
    ax.set_ylim(centre[2] - radius, centre[2] + radius)
    ax.set_zlim(centre[0] - radius, centre[0] + radius)


def plot_trajectory(traj: Trajectory, out_dir: str | Path, stem: str = "prediction") -> list[Path]:
    """Hand path (3-D and x/y/z vs time), joint angles and tensions; returns the PNG paths."""
    plt = _pyplot()
    out_dir = Path(out_dir)
    paths = []
    title = traj.metadata.get("instructions", "")
    gravity = traj.metadata.get("gravity", "")

    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    _hand_3d(ax, traj.hand, "hand")
    _equal_3d(ax, np.vstack([traj.hand, np.zeros((1, 3))]))
    ax.scatter([0], [0], [0], marker="x", color="k", label="shoulder (origin)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("hand path, inertial frame")
    ax2 = fig.add_subplot(1, 2, 2)
    for k, axis in enumerate("xyz"):
        ax2.plot(traj.t, traj.hand[:, k], label=f"{axis}_i")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("hand position [m]")
    ax2.legend()
    ax2.grid(alpha=0.3)
    fig.subplots_adjust(wspace=0.3)
    fig.suptitle(f"{Path(title).name}  ({gravity})", fontsize=10)
    fig.tight_layout()
    paths.append(out_dir / f"{stem}_hand.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, name in enumerate(EULER_NAMES):
        ax.plot(traj.t, np.degrees(traj.euler[:, k]), label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("seed Euler angle [deg]")
    ax.legend()
    ax.grid(alpha=0.3)
    ax.set_title("joint angles (phi, theta1, psi: shoulder; theta2: elbow)")
    fig.tight_layout()
    paths.append(out_dir / f"{stem}_angles.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, (ax, axl) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for j, name in enumerate(traj.muscle_names):
        ax.plot(traj.t, traj.tension[:, j], label=name)
        axl.plot(traj.t, traj.lam[:, j], label=name)
    ax.set_ylabel("tension [N]")
    ax.legend(ncol=4, fontsize=7)
    ax.grid(alpha=0.3)
    axl.set_ylabel("servo horn angle lambda [rad]")
    axl.set_xlabel("t [s]")
    axl.grid(alpha=0.3)
    fig.tight_layout()
    paths.append(out_dir / f"{stem}_muscles.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def plot_comparison(a: Trajectory, b: Trajectory, labels: tuple[str, str], out_path: str | Path) -> Path:
    """Two predictions of the same set: hand paths overlaid and their distance over time."""
    plt = _pyplot()
    fig = plt.figure(figsize=(12, 5))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    _hand_3d(ax, a.hand, labels[0])
    _hand_3d(ax, b.hand, labels[1], "--")
    _equal_3d(ax, np.vstack([a.hand, b.hand]))
    ax.legend(fontsize=8)
    ax.set_title("hand paths")
    ax2 = fig.add_subplot(1, 3, 2)
    for k, axis in enumerate("xyz"):
        line = ax2.plot(a.t, a.hand[:, k], label=f"{axis}_i {labels[0]}")[0]
        ax2.plot(b.t, b.hand[:, k], "--", color=line.get_color(), label=f"{axis}_i {labels[1]}")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("hand position [m]")
    ax2.legend(fontsize=7)
    ax2.grid(alpha=0.3)
    ax3 = fig.add_subplot(1, 3, 3)
    n = min(len(a.t), len(b.t))
    ax3.plot(a.t[:n], 1000 * np.linalg.norm(a.hand[:n] - b.hand[:n], axis=1))
    ax3.set_xlabel("t [s]")
    ax3.set_ylabel("hand distance [mm]")
    ax3.set_title(f"|{labels[0]} - {labels[1]}|")
    ax3.grid(alpha=0.3)
    fig.tight_layout()
    fig.subplots_adjust(wspace=0.35)
    fig.savefig(out_path, dpi=110)
    plt.close(fig)
    return Path(out_path)
