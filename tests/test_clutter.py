"""Marker-coloured things in the room are greyed out, the markers in front of them are not."""

from __future__ import annotations

import cv2
import numpy as np

from armcap.clutter import GREY, StaticClutter
from armcap.colour import ColourModel
from armcap.markers import MARKERS
from armcap.tracker import Tracker

from test_tracker import BASE, COLOURS, RADII, Scene, truth

LE = MARKERS.index("left_elbow")
#: A pink cushion just below where the left elbow's disc wanders, (x, y, half-width, half-height).
CUSHION = (460, 336, 48, 22)


def _with_cushion(img: np.ndarray) -> np.ndarray:
    r, g, b = COLOURS["left_elbow"]
    x, y, a, h = CUSHION
    cv2.ellipse(img, (x, y), (a, h), 0, 0, 360, (b, g, r), -1)
    return img


def test_clutter_is_found_beside_the_markers_and_greyed_out() -> None:
    scene = Scene()
    frame = [_with_cushion(img) for img in scene.frame(0)]
    found = np.stack([truth(0, 0), truth(0, 1)])
    clutter = StaticClutter(ColourModel(COLOURS), frame, found)
    assert [len(b) for b in clutter.boxes] == [1, 1]
    x0, y0, x1, y1 = clutter.boxes[0][0]
    assert x0 <= CUSHION[0] - CUSHION[2] and x1 >= CUSHION[0] + CUSHION[2]
    clean = clutter.remove(frame)
    assert tuple(clean[0][CUSHION[1], CUSHION[0]]) == GREY
    # The markers themselves are untouched.
    x, y = truth(0, 0)[LE].astype(int)
    np.testing.assert_array_equal(clean[0][y, x], frame[0][y, x])


def test_a_disc_passing_in_front_of_the_clutter_is_still_there() -> None:
    scene = Scene()
    frame = [_with_cushion(img) for img in scene.frame(0)]
    clutter = StaticClutter(ColourModel(COLOURS), frame, np.stack([truth(0, 0), truth(0, 1)]))
    later = [_with_cushion(img) for img in scene.frame(0)]
    r, g, b = COLOURS["right_hand"]
    cv2.circle(later[0], (460, 336), 15, (b, g, r), -1)  # a red glove in front of the cushion
    clean = clutter.remove(later)
    assert tuple(clean[0][336, 460]) == (b, g, r)


def _tpose_scene(i: int) -> list[np.ndarray]:
    """A T-pose whose left elbow dips toward the cushion below it and back (2 s period)."""
    rng = np.random.default_rng(i)
    out = []
    for cam in range(2):
        img = np.clip(np.array([95, 105, 115]) + rng.normal(0, 8, (480, 640, 3)), 0, 255).astype(np.uint8)
        _with_cushion(img)
        for m, (x, y) in enumerate(BASE):
            if m == LE:
                x, y = 460.0, 270.0 + 10.0 * (1 - np.cos(np.pi * i / 30.0))
            r_, g, b = COLOURS[MARKERS[m]]
            cv2.circle(img, (int(x) + 5 * cam, int(y)), RADII[m], (b, g, r_), -1)
        out.append(img)
    return out


def _elbow_error(tracker: Tracker, frames: int) -> float:
    worst = 0.0
    for i in range(1, frames):
        state = tracker.update(_tpose_scene(i))
        y = 270.0 + 10.0 * (1 - np.cos(np.pi * i / 30.0))
        want = np.array([[460.5, y + 0.5], [465.5, y + 0.5]])
        worst = max(worst, float(np.nan_to_num(np.hypot(*(state.points[:, LE] - want).T), nan=0.0).max()))
    return worst


def test_the_left_elbow_is_not_captured_by_a_cushion_below_it() -> None:
    tracker = Tracker(COLOURS, n_cameras=2, seed=4)
    tracker.start(_tpose_scene(0))
    assert _elbow_error(tracker, 90) < 4.0
    # The same with the clutter left in the image: the filter slides onto the cushion.
    blind = Tracker(COLOURS, n_cameras=2, seed=4)
    blind.start(_tpose_scene(0))
    blind.clutter.boxes = [[], []]
    assert _elbow_error(blind, 90) > 15.0
