"""The tracking scenarios do what they say, checked on the truth and a few rendered frames."""

from __future__ import annotations

import numpy as np
import pytest

import cv2

from armcap.markers import INDEX, parse_colour
from armcap.sim import SCENARIOS, Session
from armcap.sim.stress import CUSHION, MUG
from armcap.sim.script import POSES_END

TRACKING = ("crossing", "hide", "clap", "punch", "distractor", "lighting")


def _luma(img: np.ndarray) -> float:
    return float(img.astype(float).mean())


@pytest.mark.parametrize("name", TRACKING)
def test_registered_long_by_default_and_usable_short(name: str) -> None:
    spec = SCENARIOS[name]
    assert spec.seconds >= 40.0 and spec.description
    s = Session(name, seconds=12, seed=3)
    assert s.n_frames == 360 and s.motion_range == (270, 360)
    # the calibration poses are the same as every other scenario's: torso still, light unchanged
    p = s.truth.points3d[: s.motion_range[0]]
    np.testing.assert_allclose(p[:, INDEX["right_shoulder"]], np.tile([-50.0, 0, 0], (len(p), 1)), atol=1e-9)
    if s.gains is not None:
        np.testing.assert_allclose(s.gains[: s.motion_range[0]], 1.0)


def test_lighting_drifts_dims_and_steps() -> None:
    s = Session("lighting", seconds=16, seed=0)
    g = s.gains
    assert g is not None and g.shape == (s.n_frames, 3)
    start = s.motion_range[0]
    brightness = g.mean(axis=1)
    assert brightness[start:].min() <= 0.75 and brightness[start:].max() >= 1.1
    jump = np.abs(np.diff(brightness))
    lamp = int(np.argmax(jump)) + 1
    assert jump[lamp - 1] > 0.3 and np.sort(jump)[-2] < 0.02  # one sudden step, the rest a slow drift
    assert g[lamp, 2] > g[lamp, 0] and g[lamp - 1, 2] < g[lamp - 1, 0]  # from cold to warm
    before, dim, after = (s.render(i) for i in (start - 5, lamp - 1, lamp))
    for c in range(2):
        assert _luma(dim[c]) < 0.8 * _luma(before[c])
        assert _luma(after[c]) > 1.05 * _luma(before[c]) and _luma(after[c]) > 1.35 * _luma(dim[c])
        red, blue = after[c][..., 2].astype(float).mean(), after[c][..., 0].astype(float).mean()
        red0, blue0 = before[c][..., 2].astype(float).mean(), before[c][..., 0].astype(float).mean()
        assert red / blue > 1.15 * red0 / blue0  # warmer


def _hue_mask(img: np.ndarray, rgb: tuple[int, int, int]) -> np.ndarray:
    """Pixels (h, w) bool of a marker colour's hue (within 12 degrees), saturated and not dark."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV_FULL).astype(float)
    want = cv2.cvtColor(np.array([[rgb[::-1]]], np.uint8), cv2.COLOR_BGR2HSV_FULL)[0, 0, 0] * 360.0 / 256.0
    hue = hsv[..., 0] * 360.0 / 256.0
    return (np.abs((hue - want + 180.0) % 360.0 - 180.0) < 12.0) & (hsv[..., 1] > 0.3 * 255) & (hsv[..., 2] > 50)


def _away_from_markers(mask: np.ndarray, markers: np.ndarray, radius: float = 40.0) -> int:
    """How many pixels of ``mask`` are farther than ``radius`` from every marker point (6, 2)."""
    v, u = np.nonzero(mask)
    d = np.hypot(u[:, None] + 0.5 - markers[None, :, 0], v[:, None] + 0.5 - markers[None, :, 1])
    return int(np.count_nonzero(d.min(axis=1) > radius))


def test_distractors_marker_coloured_away_from_markers() -> None:
    s = Session("distractor", seconds=12, seed=1)
    x, z, r, h = MUG
    mug = np.array([x, -0.42 + h / 2.0, z])
    centre, _ = CUSHION
    frames = (0, s.motion_range[0] + 30, s.n_frames - 1)
    images = [s.render(i) for i in frames]
    for c, cam in enumerate(s.cameras):
        for point, marker in ((mug, "right_hand"), (np.array(centre), "left_elbow")):
            gap = np.linalg.norm(s.truth.image[0, c] - cam.project(point), axis=1).min()
            assert gap > 45.0, (c, marker, gap)  # nowhere near a marker in the T-pose
            for f, img in zip(frames, images):
                mask = _hue_mask(img[c], parse_colour(s.colours[marker]))
                assert _away_from_markers(mask, s.truth.image[f, c]) > 150, (c, marker, f)
    # the slow scenario's room has no such region
    plain = Session("slow", seconds=12, seed=1)
    for c, img in enumerate(plain.render(0)):
        for marker in ("right_hand", "left_elbow"):
            mask = _hue_mask(img, parse_colour(s.colours[marker]))
            assert _away_from_markers(mask, plain.truth.image[0, c]) < 50
