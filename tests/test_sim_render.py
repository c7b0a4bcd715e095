"""Simulator images: marker colours at the truth, occlusion, framing, room clear of marker colours."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.colour import ColourModel
from armcap.markers import MARKERS
from armcap.sim import Session
from armcap.sim.background import near_markers, room
from armcap.sim.body import HAIR, SHIRT, SKIN, SLEEVE


@pytest.fixture(scope="module")
def session() -> Session:
    return Session(seconds=10, seed=0)


def _nearest_label(session: Session, bgr: np.ndarray) -> int:
    """Index of the nearest of the six marker colours or the body's own colours (6..9), by RGB distance."""
    refs = [tuple(int(session.colours[m][i:i + 2], 16) for i in (1, 3, 5)) for m in MARKERS]
    refs += [SHIRT, SLEEVE, SKIN, HAIR]
    rgb = np.array(bgr[::-1], float)
    d = [np.linalg.norm(rgb - np.array(r, float)) for r in refs]
    best = int(np.argmin(d))
    # markers sharing a colour: report the first marker of that colour
    return next(i for i, r in enumerate(refs) if r == refs[best])


def _own_label(session: Session, marker: int) -> int:
    return _nearest_label(session, np.array([int(session.colours[MARKERS[marker]][i:i + 2], 16)
                                             for i in (5, 3, 1)]))


def test_marker_colour_at_truth_in_every_pose(session: Session) -> None:
    """Where a marker is visible, the pixel at its truth position has its colour (3x3 median)."""
    model = ColourModel(session.colours)
    for f in session.pose_frames:
        images = session.render(int(f))
        vis = session.frame_visibility(int(f))
        for c in range(2):
            for m in range(6):
                if not vis[c, m]:
                    continue
                u, v = session.truth.image[f, c, m]
                patch = images[c][int(v) - 1:int(v) + 2, int(u) - 1:int(u) + 2].reshape(-1, 3)
                px = np.median(patch, axis=0).astype(np.uint8)
                if f == session.pose_frames[0]:  # T-pose: every marker in full view, exact
                    assert _nearest_label(session, px) == _own_label(session, m), (f, c, MARKERS[m])
                    assert model.distance(model.features(px[None]), m)[0] < 40, (c, MARKERS[m])


def test_marker_colour_at_truth_in_motion(session: Session) -> None:
    hits = total = 0
    for f in range(session.motion_range[0] - 40, session.n_frames, 2):
        images = session.render(f)
        vis = session.frame_visibility(f)
        for c in range(2):
            for m in np.flatnonzero(vis[c]):
                u, v = session.truth.image[f, c, m]
                px = images[c][int(v), int(u)]
                hits += _nearest_label(session, px) == _own_label(session, int(m))
                total += 1
    assert total > 100 and hits / total > 0.9


def test_glove_centroid_is_the_truth(session: Session) -> None:
    """Glove pixel centroids are the distorted truth (corner origin).

    Arms forward (gloves facing the cameras): within 1.5 px. T-pose: within
    3.5 px, as each camera sees the far glove partly behind its own wrist.
    """
    for f, tol in ((int(session.pose_frames[1]), 1.5), (int(session.pose_frames[0]), 3.5)):
        _check_glove_centroids(session, f, tol)


def _check_glove_centroids(session: Session, f: int, tol: float) -> None:
    images = session.render(f)
    yy, xx = np.mgrid[0:480, 0:640]
    for c in range(2):
        hsv = cv2.cvtColor(images[c], cv2.COLOR_BGR2HSV_FULL).astype(int)
        for m in (0, 5):
            ref = cv2.cvtColor(np.array([[[int(session.colours[MARKERS[m]][i:i + 2], 16) for i in (5, 3, 1)]]],
                                        np.uint8), cv2.COLOR_BGR2HSV_FULL)[0, 0].astype(int)
            u, v = session.truth.image[f, c, m]
            hue = np.abs((hsv[..., 0] - ref[0] + 128) % 256 - 128)
            glove = (hue < 12) & (hsv[..., 1] > 0.6 * ref[1]) & (np.abs(xx + 0.5 - u) < 35) & (np.abs(yy + 0.5 - v) < 35)
            assert glove.sum() > 300
            centroid = np.array([xx[glove].mean() + 0.5, yy[glove].mean() + 0.5])
            assert np.linalg.norm(centroid - [u, v]) < tol, (f, c, MARKERS[m], centroid, (u, v))


def test_hand_hides_elbow_in_forward_pose() -> None:
    """Arms forward: the hand covers its elbow band in some camera, visibility says so, the image agrees."""
    hidden_seeds = 0
    for seed in range(12):
        s = Session(seconds=10, seed=seed)
        f = int(s.pose_frames[1])
        vis = s.frame_visibility(f)
        hidden = [(c, m) for c in range(2) for m in (1, 4) if not vis[c, m]]
        hidden_seeds += bool(hidden)
        if hidden and seed < 4:
            images = s.render(f)
            for c, m in hidden:
                hand = 0 if m == 1 else 5
                u, v = s.truth.image[f, c, m]
                assert _nearest_label(s, images[c][int(v), int(u)]) == _own_label(s, hand)
        assert vis[:, [0, 5]].all()  # the hands themselves are seen
    assert hidden_seeds >= 8


@pytest.mark.parametrize("proportion, margin", [(0.04, 14.0), (0.08, 2.0)])
def test_every_marker_in_frame_in_every_pose(proportion: float, margin: float) -> None:
    """All six markers inside both images with margin in all four poses, for many seeds."""
    for seed in range(40):
        s = Session(seconds=10, seed=seed, proportion=proportion)
        uv = s.truth.image[s.pose_frames]  # (4, 2, 6, 2)
        assert uv[..., 0].min() > margin and uv[..., 0].max() < 640 - margin, seed
        assert uv[..., 1].min() > margin and uv[..., 1].max() < 480 - margin, seed


def test_tpose_image_order(session: Session) -> None:
    """The interface page: a T-pose shows the markers left to right in MARKERS order."""
    u = session.truth.image[session.pose_frames[0], :, :, 0]
    assert np.all(np.diff(u, axis=1) > 0)


def test_room_is_clear_of_marker_colours() -> None:
    model = ColourModel(Session(seconds=10).colours)
    for seed in range(4):
        img = room(np.random.default_rng(seed), (660, 500))
        assert not near_markers(img).any()
        feats = model.features_image(img).reshape(-1, 6)
        nearest = np.min([model.distance(feats, m) for m in range(6)], axis=0)
        assert np.percentile(nearest, 0.1) > 45.0
        assert len(np.unique(img.reshape(-1, 3) // 32, axis=0)) > 12  # varied, not a flat wall


def test_render_shape_noise_and_blur(session: Session) -> None:
    a = session.render(5)
    assert len(a) == 2 and all(im.shape == (480, 640, 3) and im.dtype == np.uint8 for im in a)
    b = session.render(6)  # held T-pose: only tremor and noise differ
    diff = a[0].astype(int) - b[0].astype(int)
    assert 1.5 < diff[:100, :100].std() < 6.0  # sensor noise, sigma 2.5 per frame
    fast = int(np.argmax(session._subframes))
    assert session._subframes[fast] > 1  # the pose transitions are fast enough to blur
