"""Exposure and white-balance drift measured on the background, and followed by the tracker."""

from __future__ import annotations

import numpy as np
from armcap.lighting import LightingGain
from armcap.tracker import Tracker

from test_tracker import COLOURS, Scene, errors

#: The light halved and warmer (evening, a desk lamp): BGR gains.
LAMP = np.array([0.5, 0.55, 0.65])


def _light(img: np.ndarray, gain: np.ndarray) -> np.ndarray:
    return np.clip(img * gain, 0, 255).astype(np.uint8)


def test_the_gain_is_measured_with_the_performer_in_front() -> None:
    rng = np.random.default_rng(0)
    room = rng.integers(40, 200, (480, 640, 3)).astype(np.uint8)
    light = LightingGain([room])
    now = _light(room, LAMP)
    now[100:480, 150:450] = rng.integers(0, 255, (380, 300, 3))  # the performer, 37 % of the view
    for _ in range(12):
        gain = light.measure([now])
    np.testing.assert_allclose(gain[0], LAMP, rtol=0.03)


def test_a_marker_coloured_patch_does_not_move_the_gain() -> None:
    room = np.full((480, 640, 3), 120, np.uint8)
    light = LightingGain([room])
    now = room.copy()
    now[200:300, 250:350] = (40, 40, 220)  # a red mug
    gain = light.measure([now])
    np.testing.assert_allclose(gain[0], 1.0)


def test_the_tracker_follows_a_light_change() -> None:
    scene = Scene()
    tracker = Tracker(COLOURS, n_cameras=2, seed=1)
    tracker.start(scene.frame(0))
    worst = []
    for i in range(80):
        gain = LAMP if i >= 20 else np.ones(3)
        state = tracker.update([_light(img, gain) for img in scene.frame(i)])
        assert not state.lost.any(), f"a marker was lost at frame {i}"
        worst.append(errors(state.points, i).max())
    assert max(worst) < 6.0
    np.testing.assert_allclose(tracker.light.gain, [LAMP, LAMP], rtol=0.03)


def test_a_fixed_colour_model_loses_markers_in_that_light() -> None:
    """The light change above is one the paper's fixed colour model does not survive."""
    scene = Scene()
    tracker = Tracker(COLOURS, n_cameras=2, seed=1, follow_light=False)
    tracker.start(scene.frame(0))
    lost = False
    for i in range(1, 30):
        lost |= bool(tracker.update([_light(img, LAMP) for img in scene.frame(i)]).lost.any())
    assert lost
