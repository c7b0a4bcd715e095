"""The tracking scenarios do what they say, checked on the truth and a few rendered frames."""

from __future__ import annotations

import numpy as np
import pytest

import cv2

from armcap.markers import INDEX, MARKERS, parse_colour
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


def _hue_mask(img: np.ndarray, rgb: tuple[int, int, int], sat: float = 0.3) -> np.ndarray:
    """Pixels (h, w) bool of a marker colour's hue (within 12 degrees), saturated (above ``sat``) and not dark."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV_FULL).astype(float)
    want = cv2.cvtColor(np.array([[rgb[::-1]]], np.uint8), cv2.COLOR_BGR2HSV_FULL)[0, 0, 0] * 360.0 / 256.0
    hue = hsv[..., 0] * 360.0 / 256.0
    return (np.abs((hue - want + 180.0) % 360.0 - 180.0) < 12.0) & (hsv[..., 1] > sat * 255) & (hsv[..., 2] > 50)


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
        # nor the mug near the red glove in any calibration pose
        hand = s.truth.image[s.pose_frames, c, INDEX["right_hand"]]
        assert np.linalg.norm(hand - cam.project(mug), axis=1).min() > 50.0
    # the slow scenario's room has no such region
    plain = Session("slow", seconds=12, seed=1)
    for c, img in enumerate(plain.render(0)):
        for marker in ("right_hand", "left_elbow"):
            mask = _hue_mask(img, parse_colour(s.colours[marker]))
            assert _away_from_markers(mask, plain.truth.image[0, c]) < 50


#: Same-colour pairs: (marker, its twin) as named in issue 3.
PINK, YELLOW_GREEN = (INDEX["left_elbow"], INDEX["right_shoulder"]), (INDEX["right_elbow"], INDEX["left_shoulder"])


@pytest.mark.parametrize("seed", [0, 1])
def test_crossing_same_colour_markers_pass_each_other(seed: int) -> None:
    s = Session("crossing", seconds=24, seed=seed)  # truth only: four rounds, one of each kind
    start = s.motion_range[0]
    img = s.truth.image[start:]
    for elbow, shoulder in (PINK, YELLOW_GREEN):
        dx = img[:, :, elbow, 0] - img[:, :, shoulder, 0]  # (n, 2)
        flips = np.count_nonzero(np.diff(np.sign(dx), axis=0) != 0, axis=0)
        cam = int(np.argmax(flips))
        assert flips[cam] >= 2, (elbow, flips)  # there and back: the image x order swaps
        gap = np.linalg.norm(img[:, cam, elbow] - img[:, cam, shoulder], axis=-1)
        closest = int(np.argmin(gap))
        assert gap[closest] < 10.0
        # the elbow passes in front: it is the one seen where they meet
        assert s.frame_visibility(start + closest)[cam, elbow]
        # and the pair is far apart at other times (the tracker has to tell them apart again)
        assert gap.max() > 150.0
    # the torso is back to facing the cameras between rounds and the poses were unaffected
    assert np.abs(s.script.sway_at(np.array([0.0, POSES_END - 0.01]))).max() == 0.0


def test_hide_hand_hidden_in_both_cameras_then_back() -> None:
    s = Session("hide", seconds=14, seed=0)
    frames = np.arange(s.motion_range[0], s.n_frames, 3)  # every third frame: runs of 25+ frames still show
    found = []
    for hand in (INDEX["right_hand"], INDEX["left_hand"]):
        hidden = np.array([not s.frame_visibility(int(i))[:, hand].any() for i in frames])
        edges = np.diff(np.concatenate([[0], hidden.astype(int), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            if b - a >= 9 and a > 0 and b < len(frames):  # 25+ frames, seen before and after
                found.append((hand, int(frames[a]), int(frames[b - 1])))
    assert found, "no hand was hidden from both cameras for 25+ frames and seen again"
    hand, first, last = found[0]
    assert all(not s.frame_visibility(i)[:, hand].any() for i in range(first, last + 1))
    # the truth's marker point stays where the hand is (behind the body)
    assert np.all(np.isfinite(s.truth.image[first:last + 1, :, hand]))


def test_clap_gloves_meet() -> None:
    s = Session("clap", seconds=14, seed=0)
    p = s.truth.points3d * s.unit
    start = s.motion_range[0]
    gap = np.linalg.norm(p[start:, INDEX["right_hand"]] - p[start:, INDEX["left_hand"]], axis=1)
    touching = gap < 2 * 0.045 + 0.002  # two glove radii
    starts = np.flatnonzero(np.diff(touching.astype(int)) == 1)
    assert len(starts) >= 3  # several claps
    assert gap.max() > 0.2  # and the hands open between them
    f = start + int(np.argmin(gap))
    vis = s.frame_visibility(f)
    assert vis[:, INDEX["right_hand"]].all() and vis[:, INDEX["left_hand"]].all()
    image_gap = np.linalg.norm(s.truth.image[f, :, INDEX["right_hand"]] - s.truth.image[f, :, INDEX["left_hand"]], axis=-1)
    assert np.all(image_gap < 40.0)  # the blobs touch in both images


def _spread_along(img: np.ndarray, colour: tuple[int, int, int], centre: np.ndarray, direction: np.ndarray) -> float:
    """The variance (px^2) along ``direction`` of a colour's pixels within 60 px of ``centre``."""
    mask = _hue_mask(img, colour, 0.15)
    v, u = np.nonzero(mask)
    near = np.hypot(u - centre[0], v - centre[1]) < 60
    along = (np.stack([u[near], v[near]], 1) - centre) @ direction
    return float(along.var())


def test_punch_speed_and_blur_in_proportion() -> None:
    s = Session("punch", seconds=14, seed=0)
    p = s.truth.points3d * s.unit
    speed = np.linalg.norm(np.diff(p[:, [INDEX["right_hand"], INDEX["left_hand"]]], axis=0), axis=-1) * s.fps
    assert 3.0 <= speed.max() <= 4.5  # m/s
    # sub-frames grow with the image speed: one per 5 px of streak (half a frame's travel)
    img = s.truth.image
    step = np.linalg.norm(np.diff(img, axis=0), axis=-1).max(axis=(1, 2))
    sub = s._subframes[1:-1]
    fast = np.maximum(step[:-1], step[1:])
    assert np.all(np.diff(sub[np.argsort(fast)]) >= 0)  # monotone in speed
    assert sub.max() >= 4 and (sub == 1).mean() > 0.5
    sharp = Session("punch", seconds=14, seed=0, blur=False)
    # a still frame is rendered sharp
    still = 1 + int(np.argmin(fast[s.motion_range[0]:])) + s.motion_range[0]
    assert all(np.array_equal(a, b) for a, b in zip(s.render(still), sharp.render(still)))
    # the fastest glove is smeared along its motion by about its streak (a box of that length adds length^2 / 12)
    f = 1 + int(np.argmax(fast))
    c, m = np.unravel_index(int(np.argmax(np.linalg.norm(img[f + 1] - img[f - 1], axis=-1))), img.shape[1:3])
    direction = (img[f + 1, c, m] - img[f - 1, c, m]) / 2.0
    streak = 0.5 * float(np.linalg.norm(direction))  # px: half a frame's travel
    direction /= np.linalg.norm(direction)
    colour = parse_colour(s.colours[MARKERS[m]])
    grown = _spread_along(s.render(f)[c], colour, img[f, c, m], direction) - \
        _spread_along(sharp.render(f)[c], colour, img[f, c, m], direction)
    assert grown > 0.4 * streak ** 2 / 12.0, (grown, streak)
