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


def test_the_callers_frame_is_greyed_only_when_it_is_given_up() -> None:
    scene = Scene()
    frame = [_with_cushion(img) for img in scene.frame(0)]
    clutter = StaticClutter(ColourModel(COLOURS), frame, np.stack([truth(0, 0), truth(0, 1)]))
    kept = [img.copy() for img in frame]
    copied = [img.copy() for img in clutter.remove(frame)]
    for img, was in zip(frame, kept):
        np.testing.assert_array_equal(img, was)
    given = clutter.remove(frame, in_place=True)
    assert all(a is b for a, b in zip(given, frame))
    assert tuple(frame[0][CUSHION[1], CUSHION[0]]) == GREY
    for img, same in zip(frame, copied):
        np.testing.assert_array_equal(img, same)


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


def test_a_thing_that_a_new_light_makes_marker_coloured_is_found_then() -> None:
    """Violet (pink's hue turned by -36): 70 from pink in the T-pose light, 54 under a dim, cold one."""
    violet = (230, 120, 149)  # BGR
    gain = np.array([0.55, 0.6, 0.65])

    def with_book(img: np.ndarray) -> np.ndarray:
        cv2.rectangle(img, (440, 320), (500, 380), violet, -1)
        return img

    scene = Scene()
    model = ColourModel(COLOURS)
    clutter = StaticClutter(model, [with_book(img) for img in scene.frame(0)], np.stack([truth(0, 0), truth(0, 1)]))
    assert [len(b) for b in clutter.boxes] == [0, 0]
    clutter.relight([model.lit(g) for g in (gain * 0.96 + 0.04, gain * 0.96 + 0.04)], np.ones((2, 3)) * 0.97)
    assert [len(b) for b in clutter.boxes] == [0, 0]  # hardly moved: not looked at again
    gains = np.stack([gain, gain])
    clutter.relight([model.lit(g) for g in gains], gains)
    assert [len(b) for b in clutter.boxes] == [1, 1]
    x0, y0, x1, y1 = clutter.boxes[0][0]
    assert x0 <= 440 and y0 <= 320 and x1 >= 501 and y1 >= 381
    dim = [cv2.multiply(with_book(img), tuple(gain) + (0.0,)) for img in scene.frame(0)]
    clean = clutter.remove(dim, gains)
    assert tuple(clean[0][350, 470]) == GREY
    x, y = truth(0, 0)[LE].astype(int)
    np.testing.assert_array_equal(clean[0][y, x], dim[0][y, x])  # the markers untouched
