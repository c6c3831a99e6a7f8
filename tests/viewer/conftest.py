"""Helpers of the viewer tests: build pages without a terminal, render them in headless Chromium."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    # WebGL in headless Chromium here runs on SwiftShader (CPU); since Chromium 139 it
    # must be allowed explicitly (--use-gl=swiftshader alone renders a blank page).
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # the screenshot waits this much of the page's virtual time [ms] (skipped while it idles), not
    # only for the load event: meshcat decodes and draws the scene after it. Once (2026-12-25, a
    # fresh clone) a render of the same page differed from the other by 24 394 pixels
    "--virtual-time-budget=5000",
)
INSTALL_HINT = "install it with: apt-get update && apt-get install -y chromium"


def chromium_path() -> str:
    """Path of the Chromium binary; fails in CI (CI=true) and skips locally when it is missing."""
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"Chromium is missing and CI=true: the browser tests cannot run; {INSTALL_HINT}")
        pytest.skip(f"Chromium not found; {INSTALL_HINT}")
    return path


def screenshot(html: Path, out: Path, size=(800, 600)) -> np.ndarray:
    """Render ``html`` in headless Chromium; returns the screenshot as an (H, W, 3) uint8 array."""
    from PIL import Image

    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            chromium_path(),
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={out}",
            f"--window-size={size[0]},{size[1]}",
            html.resolve().as_uri(),
        ]
        done = subprocess.run(cmd, capture_output=True, timeout=60)
    if not out.is_file():
        raise AssertionError(f"Chromium wrote no screenshot (exit {done.returncode}): {done.stderr[-2000:]!r}")
    return np.asarray(Image.open(out).convert("RGB"))


def page_commands(html: str) -> list[dict]:
    """The meshcat commands embedded in a static page, decoded (what the browser will draw)."""
    import umsgpack

    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def page_transforms(html: str, prefix: str) -> dict[str, np.ndarray]:
    """Node path -> 4x4 transform of every set_transform command whose path starts with ``prefix``."""
    out = {}
    for cmd in page_commands(html):
        if cmd.get("type") == "set_transform" and cmd["path"].startswith(prefix):
            out[cmd["path"][len(prefix) :]] = np.array(cmd["matrix"], dtype=float).reshape(4, 4).T
    return out


def write_page(tmp_path: Path, name: str, *argv: str) -> Path:
    """Run ``pantomime view ... --html`` in-process; returns the page."""
    from pantomime.cli import main

    page = tmp_path / f"{name}.html"
    assert main(["view", *argv, "--html", str(page)]) == 0
    return page


@pytest.fixture(scope="session")
def pages(tmp_path_factory):
    """Pages shared by the tests: the rest pose and a raised-arm pose."""
    tmp = tmp_path_factory.mktemp("pages")
    return {
        "rest": write_page(tmp, "rest"),
        "raised": write_page(tmp, "raised", "--pose=-90,120,180,30"),
    }


def make_trajectory(arm, path: Path, theta1_end: float, duration: float = 1.0) -> Path:
    """A small synthetic trajectory file: the arm raised from rest by ``theta1_end`` [rad], tensions ramp."""
    from pantomime.trajectory import Trajectory

    t = np.linspace(0.0, duration, 21)  # [s]
    s = t / duration
    euler = np.tile(arm.rest_euler, (len(t), 1))
    euler[:, 1] += theta1_end * s
    q = np.array([arm.q_from_euler(e) for e in euler])
    hand = np.array([arm.hand_position(qi) for qi in q])
    m = len(arm.muscle_names)
    tension = np.outer(s, np.linspace(0.0, 30.0, m))  # [N]; the first muscle stays slack
    zeros = np.zeros((len(t), m))
    traj = Trajectory(
        t=t,
        q=q,
        v=np.zeros((len(t), arm.nv)),
        euler=euler,
        hand=hand,
        muscle_names=arm.muscle_names,
        lam=zeros,
        tension=tension,
        stretch=zeros,
        length=zeros,
        servo_torque=zeros,
        energy={
            n: np.zeros(len(t)) for n in ("kinetic", "gravitational", "elastic", "stops", "servo_work", "dissipated")
        },
        stop_penetration=np.zeros((len(t), 3)),
        servo_stalled=zeros > 0,
        metadata={"shoulder": "spherical"},
    )
    return traj.to_csv(path)


@pytest.fixture(scope="session")
def traj_pair(tmp_path_factory):
    """Two synthetic motions (solid and ghost) written as trajectory CSVs."""
    from pantomime import load_arm

    arm = load_arm()
    tmp = tmp_path_factory.mktemp("traj")
    return make_trajectory(arm, tmp / "a.csv", 0.6), make_trajectory(arm, tmp / "b.csv", 0.3)
