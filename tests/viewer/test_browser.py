"""The saved page drawn by a real browser (headless Chromium, WebGL on SwiftShader)."""

from __future__ import annotations

import numpy as np

from .conftest import screenshot, write_page

# The skeleton's bone colour (0.93, 0.90, 0.82) lit by meshcat's lights: pixels close to it
# and unlike the grey background gradient.
MIN_DRAWN_FRACTION = 0.01  # of the image covered by the scene's objects
MIN_MOVED_PIXELS = 2000  # pixels that change between two poses of the same arm (of 480 000)
PIXEL_DIFF = 40  # [0-255] summed over RGB: a pixel counts as changed above this


def _not_background(img: np.ndarray) -> np.ndarray:
    """Pixels that differ from the background gradient of that row (the gradient is vertical)."""
    background = np.median(img, axis=1, keepdims=True)
    return np.abs(img.astype(int) - background).sum(axis=2) > PIXEL_DIFF


def test_page_is_drawn(pages, tmp_path):
    img = screenshot(pages["rest"], tmp_path / "rest.png")
    assert img.shape == (600, 800, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50, "blank page: WebGL did not draw"
    assert _not_background(img).mean() > MIN_DRAWN_FRACTION


def test_arm_pixels_move_with_the_pose(pages, tmp_path):
    rest = screenshot(pages["rest"], tmp_path / "rest.png")
    raised = screenshot(pages["raised"], tmp_path / "raised.png")
    moved = np.abs(rest.astype(int) - raised.astype(int)).sum(axis=2) > PIXEL_DIFF
    assert moved.sum() > MIN_MOVED_PIXELS
    # the change is the arm, not the whole frame (camera, background and axes stay put)
    assert moved.mean() < 0.25
    # and not only the pose's text panel (top left): the hanging forearm (lower half) left
    assert moved[300:].sum() > MIN_MOVED_PIXELS / 2


def test_same_page_renders_the_same(pages, tmp_path):
    a = screenshot(pages["rest"], tmp_path / "a.png")
    b = screenshot(pages["rest"], tmp_path / "b.png")
    assert (np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > PIXEL_DIFF).sum() < 50


def test_animation_page_is_drawn(traj_pair, tmp_path):
    solid, ghost = traj_pair
    page = write_page(tmp_path, "anim", "--trajectory", str(solid), "--ghost", str(ghost))
    img = screenshot(page, tmp_path / "anim.png")
    assert _not_background(img).mean() > MIN_DRAWN_FRACTION
