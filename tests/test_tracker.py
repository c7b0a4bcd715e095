"""The tracker on synthetic moving discs: following, occlusion, recovery."""

from __future__ import annotations

from typing import Callable

import cv2
import numpy as np
import pytest

from armcap.markers import MARKERS, REFERENCE_COLOURS, parse_colour
from armcap.detect import find_blobs
from armcap.tracker import Tracker, TrackingError

COLOURS = {name: parse_colour(REFERENCE_COLOURS[name]) for name in MARKERS}
BASE = np.array([(80, 250), (180, 246), (270, 240), (370, 238), (460, 233), (560, 228)], float)
RADII = [19, 14, 12, 12, 14, 20]  # gloves ~40 px, bands ~25 px wide


def truth(i: int, cam: int) -> np.ndarray:
    """(6, 2) disc centres (corner-origin pixels) at frame i: slow Lissajous, <= ~8 px/frame."""
    t = i / 30.0
    k = np.arange(6)
    off = np.stack([50 * np.sin(2 * np.pi * 0.5 * t + k), 60 * np.sin(2 * np.pi * 0.5 * t + 2 * k)], axis=1)
    return BASE + off + cam * np.array([5.0, 10.0])


def disc(img: np.ndarray, centre: np.ndarray, radius: int, bgr: tuple[int, int, int]) -> None:
    """Draw an anti-aliased disc at a sub-pixel corner-origin centre."""
    # cv2 coordinates put pixel centres at integers: subtract 0.5.
    at = tuple(int(round((v - 0.5) * 16)) for v in centre)
    cv2.circle(img, at, radius * 16, bgr, -1, lineType=cv2.LINE_AA, shift=4)


def hue_turned(marker: str, turn: int) -> tuple[int, int, int]:
    """BGR of a marker's colour with its hue turned by ``turn`` (OpenCV units): close for eq. 2, not the marker."""
    r, g, b = COLOURS[marker]
    h, s, v = cv2.cvtColor(np.uint8([[[b, g, r]]]), cv2.COLOR_BGR2HSV)[0, 0]
    return tuple(int(c) for c in cv2.cvtColor(np.uint8([[[(int(h) + turn) % 180, s, v]]]), cv2.COLOR_HSV2BGR)[0, 0])


class Scene:
    """Noisy backgrounds and anti-aliased discs at sub-pixel centres."""

    def __init__(self, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.bg = [
            np.clip(np.array([95, 105, 115]) + rng.normal(0, 8, (480, 640, 3)), 0, 255).astype(np.uint8)
            for _ in range(3)
        ]

    def render(self, i: int, cam: int, hide: tuple[int, ...] = ()) -> np.ndarray:
        img = self.bg[(i + cam) % 3].copy()
        for m, (p, r) in enumerate(zip(truth(i, cam), RADII)):
            if m not in hide:
                disc(img, p, r, COLOURS[MARKERS[m]][::-1])
        return img

    def frame(self, i: int, hide: tuple[int, ...] = ()) -> list[np.ndarray]:
        return [self.render(i, 0, hide), self.render(i, 1, hide)]


def errors(points: np.ndarray, i: int) -> np.ndarray:
    """(2, 6) distance of the estimates to the truth."""
    return np.hypot(*(points - np.stack([truth(i, 0), truth(i, 1)])).transpose(2, 0, 1))


def test_follows_moving_discs_for_100_frames() -> None:
    scene = Scene()
    tracker = Tracker(COLOURS, n_cameras=2, seed=1)
    tracker.start(scene.frame(0))
    errs = []
    for i in range(100):
        state = tracker.update(scene.frame(i))
        assert state.points.shape == (2, 6, 2) and state.confidence.shape == (2, 6)
        errs.append(errors(state.points, i))
        assert not state.lost.any()
        assert np.all(state.confidence > 0.3) and np.all(state.confidence <= 1.0)
    errs = np.array(errs)
    assert np.all(np.isfinite(errs))
    assert errs[5:].max() < 4.0  # after the velocity has settled
    assert errs.max() < 6.0
    assert errs.mean() < 1.5
    parts = tracker.particles
    assert parts.shape == (2, 6, 1500, 2)
    # The particles are drawn round the estimate.
    np.testing.assert_allclose(parts.mean(axis=2), state.points, atol=4.0)


def test_start_on_the_first_frame_then_update_it_again() -> None:
    scene = Scene(1)
    tracker = Tracker(COLOURS, n_cameras=2, seed=0)
    tracker.start(scene.frame(0))
    state = tracker.update(scene.frame(0))
    assert np.all(errors(state.points, 0) < 1.5)


def test_hidden_marker_is_lost_then_reacquired() -> None:
    scene = Scene(2)
    tracker = Tracker(COLOURS, n_cameras=2, seed=2)
    tracker.start(scene.frame(0))
    hidden = (2, 5)  # a shared-colour band and a glove
    for i in range(120):
        hide = hidden if 40 <= i < 50 else ()
        state = tracker.update(scene.frame(i, hide))
        err = errors(state.points, i)
        others = [m for m in range(6) if m not in hidden]
        assert np.all(err[:, others] < 6.0), (i, err)
        if 40 <= i < 50:
            assert np.all(np.isnan(state.points[:, hidden])), i
            assert np.all(state.confidence[:, hidden] == 0.0)
            assert np.all(state.lost[:, hidden])
            assert np.all(np.isnan(state.shown[:, hidden]))
        elif i >= 53:  # re-acquired within a few frames of reappearing
            assert np.all(err < 6.0), (i, err)
            assert np.all(state.confidence[:, hidden] > 0.3)


def band_comes_back(seed: int, draw, check=None) -> None:
    """Hide the right elbow band at frame 40 and draw it back from 45 with ``draw(img, centre)``:
    lost in between, and found within 3 px two frames after it is back. ``check(tracker, imgs)``
    sees frame 45's images before they are tracked."""
    scene = Scene(seed)
    tracker = Tracker(COLOURS, n_cameras=2, seed=seed)
    tracker.start(scene.frame(0))
    band = 1  # right_elbow
    for i in range(60):
        imgs = scene.frame(i, (band,) if i >= 40 else ())
        if i >= 45:
            for cam, img in enumerate(imgs):
                draw(img, truth(i, cam)[band])
        if i == 45 and check is not None:
            check(tracker, imgs)
        state = tracker.update(imgs)
        if 40 <= i < 45:
            assert np.all(state.lost[:, band]), i
        elif i >= 47:
            assert not state.lost[:, band].any(), i
            assert np.all(errors(state.points, i)[:, band] < 3.0), (i, errors(state.points, i)[:, band])


def test_a_band_that_comes_back_end_on_is_reacquired_on_its_ring() -> None:
    """A forearm pointing at the camera shows its band as a ring round the dark sleeve."""
    bgr = COLOURS[MARKERS[1]][::-1]

    def ring(img: np.ndarray, centre: np.ndarray) -> None:  # 14 px out, 9 px in, the sleeve inside
        disc(img, centre, 14, bgr)
        disc(img, centre, 9, (40, 40, 40))

    band_comes_back(3, ring)


def test_shown_says_how_much_of_each_marker_its_blob_shows() -> None:
    scene = Scene(3)
    tracker = Tracker(COLOURS, n_cameras=2, seed=3)
    tracker.start(scene.frame(0))
    for i in range(1, 30):
        images = scene.frame(i)
        covered = i >= 20
        if covered:  # an arm in front of the right glove: only a cap of 20% of it is left
            for cam, img in enumerate(images):
                x, y = truth(i, cam)[5]
                cv2.rectangle(img, (int(x) - 30, int(y) - 30), (int(x) + 10, int(y) + 30), (95, 105, 115), -1)
        state = tracker.update(images)
        assert np.all((state.shown[:, :5] > 0.8) & (state.shown[:, :5] < 1.25)), (i, state.shown)
        if covered:
            assert np.all(state.shown[:, 5] < 0.35), (i, state.shown)
        else:
            assert np.all(state.shown[:, 5] > 0.8), (i, state.shown)


def test_of_two_filters_on_one_blob_the_one_that_came_from_farther_leaves() -> None:
    """A filter that slid onto one end of its twin's band, seen side-on: the band is the twin's."""
    rs, le = 2, 4  # both pink
    scene = Scene(4)

    def frame() -> list[np.ndarray]:
        imgs = scene.frame(0, hide=(rs,))
        for cam, img in enumerate(imgs):
            x, y = truth(0, cam)[rs]
            cv2.rectangle(img, (int(x) - 22, int(y) - 6), (int(x) + 21, int(y) + 5), COLOURS[MARKERS[rs]][::-1], -1)
        return imgs

    tracker = Tracker(COLOURS, n_cameras=2, seed=4)
    tracker.start(frame())
    for _ in range(5):
        tracker.update(frame())
    band = truth(0, 0)[rs]
    tracker.reseed(0, le, band + [16.0, 0.0], spread=2.0)  # on the band's end, far from the band's filter
    state = tracker.update(frame())
    assert np.hypot(*(state.points[0, rs] - band)) < 1.5  # the shoulder keeps its band
    assert state.lost[0, le] and np.isnan(state.points[0, le]).all()
    for _ in range(3):  # and the elbow's filter finds its own disc
        state = tracker.update(frame())
    assert np.hypot(*(state.points[0, le] - truth(0, 0)[le])) < 1.5


def test_two_same_coloured_bands_joined_by_shading_keep_their_filters() -> None:
    """The left elbow's band under the right shoulder's, both half hidden, a shaded rim between them.

    The rim is the refining colours' but not recovery's: the two bands make one blob for
    the one and two blobs for the other. Each filter takes the centre of its own band's blob
    of recovery's colours, and its particles follow; neither view claims to show its marker
    (the 3D gives them no weight). (The particles, free to roam both bands, drift toward the
    rim again: a few frames later one filter is dropped as on one blob.)
    """
    rs, le = 2, 4  # both pink
    pink = COLOURS[MARKERS[rs]][::-1]
    shade = tuple(int(0.45 * c) for c in pink)  # inside the refining HSV box, eq. 2 distance ~80
    scene = Scene(5)
    shoulder = [BASE[rs] + cam * np.array([5.0, 10.0]) for cam in range(2)]
    elbow = [s + (0.0, 26.0) for s in shoulder]

    def joined() -> list[np.ndarray]:
        imgs = scene.frame(0, hide=(rs, le))
        for cam, img in enumerate(imgs):
            top, low = shoulder[cam], elbow[cam]
            cv2.rectangle(img, (int(top[0]) - 4, int(top[1]) + 6), (int(low[0]) + 4, int(low[1]) - 7), shade, -1)
            disc(img, top, 8, pink)
            disc(img, low, 9, pink)
        return imgs

    tracker = Tracker(COLOURS, n_cameras=2, seed=5)
    tracker.start(scene.frame(0))
    for cam in range(2):
        tracker.reseed(cam, rs, shoulder[cam], spread=3.0)
        tracker.reseed(cam, le, elbow[cam], spread=3.0)
    state = tracker.update(joined())
    assert not state.lost[:, [rs, le]].any()
    for cam in range(2):  # each on its own band, not where its particles drifted toward the rim
        assert np.hypot(*(state.points[cam, rs] - shoulder[cam])) < 1.0, state.points[cam]
        assert np.hypot(*(state.points[cam, le] - elbow[cam])) < 1.0, state.points[cam]
    assert np.all(state.shown[:, [rs, le]] == 0.0), state.shown


def test_shared_colour_is_not_reseeded_onto_its_twin() -> None:
    # right_shoulder (pink) hidden for good: its filter must not jump onto
    # left_elbow, the other pink marker, which another filter tracks.
    scene = Scene(3)
    tracker = Tracker(COLOURS, n_cameras=2, seed=3)
    tracker.start(scene.frame(0))
    for i in range(40):
        state = tracker.update(scene.frame(i, hide=(2,) if i >= 5 else ()))
        if i >= 5:
            assert np.all(np.isnan(state.points[:, 2]))
            assert np.all(errors(state.points, i)[:, 4] < 6.0)


def test_reseed_hook_places_a_filter() -> None:
    scene = Scene(4)
    tracker = Tracker(COLOURS, n_cameras=2, seed=4)
    tracker.start(scene.frame(0))
    tracker.update(scene.frame(0))
    tracker.mark_lost(1, 3)
    state = tracker.update(scene.frame(1, hide=(3,)))
    assert np.isnan(state.points[1, 3, 0])
    tracker.reseed(1, 3, truth(2, 1)[3])
    state = tracker.update(scene.frame(2))
    assert errors(state.points, 2)[1, 3] < 3.0


def test_start_errors() -> None:
    scene = Scene(5)
    tracker = Tracker(COLOURS, n_cameras=2)
    with pytest.raises(RuntimeError):
        tracker.update(scene.frame(0))
    with pytest.raises(TrackingError, match="camera 1: left_elbow not seen"):
        tracker.start([scene.render(0, 0), scene.render(0, 1, hide=(4,))])
    with pytest.raises(ValueError):
        tracker.start([scene.render(0, 0)])


def test_lost_filter_is_not_reseeded_onto_tpose_clutter() -> None:
    # A small static pink patch in the background, there from the T-pose on:
    # the hidden right_shoulder must not be "recovered" onto it.
    scene = Scene(6)
    r_, g, b = COLOURS["right_shoulder"]
    for bg in scene.bg:
        cv2.circle(bg, (300, 120), 8, (b, g, r_), -1)
    tracker = Tracker(COLOURS, n_cameras=2, seed=6)
    tracker.start(scene.frame(0))
    for i in range(30):
        state = tracker.update(scene.frame(i, hide=(2,) if i >= 3 else ()))
        if i >= 3:
            assert np.all(np.isnan(state.points[:, 2])), (i, state.points[:, 2])
    # Shown again, it is found again.
    for i in range(30, 34):
        state = tracker.update(scene.frame(i))
    assert np.all(errors(state.points, 33)[:, 2] < 6.0)


def test_swap_hook_exchanges_two_filters() -> None:
    """Swapping the two pink filters of camera 0 makes each follow the other's disc."""
    scene = Scene(5)
    tracker = Tracker(COLOURS, n_cameras=2, seed=5)
    tracker.start(scene.frame(0))
    tracker.update(scene.frame(0))
    rs, le = MARKERS.index("right_shoulder"), MARKERS.index("left_elbow")
    tracker.swap(0, rs, le)
    state = tracker.update(scene.frame(1))
    t = truth(1, 0)
    assert np.hypot(*(state.points[0, rs] - t[le])) < 3.0
    assert np.hypot(*(state.points[0, le] - t[rs])) < 3.0
    assert errors(state.points, 1)[1].max() < 3.0  # camera 1 untouched


def test_a_lost_filter_comes_back_where_the_hint_puts_it() -> None:
    """A hidden disc reappears far from where it was lost; the hint brings its filter straight back."""
    scene = Scene(3)
    tracker = Tracker(COLOURS, n_cameras=2, seed=2)
    tracker.start(scene.frame(0))
    for i in range(1, 8):
        tracker.update(scene.frame(i, hide=(0,)))
    assert tracker.update(scene.frame(8, hide=(0,))).lost[:, 0].all()
    hints = np.full((2, 6, 2), np.nan)
    hints[:, 0] = [truth(40, 0)[0] + 5.0, truth(40, 1)[0] - 5.0]
    tracker.hint(hints)
    state = tracker.update(scene.frame(40))
    assert not state.lost[:, 0].any()
    assert errors(state.points, 40)[:, 0].max() < 3.0


def test_a_hint_that_finds_nothing_gives_way_to_a_search() -> None:
    """The other views keep pointing at an empty spot: the filter still finds its disc itself, in
    the first frame it is back (the search follows the failed hint in the same frame)."""
    scene = Scene(5)
    tracker = Tracker(COLOURS, n_cameras=2, seed=5)
    tracker.start(scene.frame(0))
    for i in range(1, 5):  # lost, but not long enough to search every other frame only
        tracker.update(scene.frame(i, hide=(5,)))
    wrong = np.full((2, 6, 2), np.nan)
    wrong[:, 5] = (40.0, 40.0)  # nothing there
    back = None
    for i in range(5, 20):
        tracker.hint(wrong)
        state = tracker.update(scene.frame(i))
        if not state.lost[:, 5].any() and errors(state.points, i)[:, 5].max() < 3.0:
            back = i
            break
    assert back == 5, back


def test_a_long_lost_filter_takes_its_own_disc_even_nearer_its_twin() -> None:
    """A shared-colour filter lost long ago, far away: where it was says nothing of its disc now."""
    scene = Scene(6)
    tracker = Tracker(COLOURS, n_cameras=2, seed=6)
    tracker.start(scene.frame(0))
    tracker.update(scene.frame(0))
    for cam in range(2):  # left_elbow's filter last saw its marker in the far corner, then lost it
        tracker.reseed(cam, 4, (630.0, 470.0))
        tracker.mark_lost(cam, 4)
    for i in range(1, 10):
        state = tracker.update(scene.frame(i, hide=(4,)))
        assert state.lost[:, 4].all()
    for i in range(10, 16):  # its disc is nearer the right shoulder's (same pink) than that corner
        state = tracker.update(scene.frame(i))
    assert not state.lost[:, 4].any()
    assert errors(state.points, 15)[:, [2, 4]].max() < 3.0


def test_two_same_coloured_discs_that_touch_keep_their_own_sides() -> None:
    """Pink right shoulder and pink left elbow side by side make one blob: its centroid is neither's.

    The elbow has come nearer the camera than in the T-pose, and the blob is
    over twice the shoulder's T-pose area: each filter takes its own side of
    it, frame after frame, and neither is dropped as the other's duplicate.
    (Once they part, the filters' particles may have spread over both discs:
    the 3D checks have to sort them.)"""
    scene = Scene(7)
    tracker = Tracker(COLOURS, n_cameras=2, seed=7)
    tracker.start(scene.frame(0))
    pink = COLOURS["right_shoulder"][::-1]
    spots = {2: (300.0, 300.0), 4: (326.0, 300.0)}  # radii 12 and 14 + 3: the discs overlap
    for cam in range(2):
        for m, xy in spots.items():
            tracker.reseed(cam, m, xy)
    for i in range(1, 21):
        frames = [scene.render(i, cam, hide=(2, 4)) for cam in range(2)]
        for img in frames:
            for m, xy in spots.items():
                disc(img, xy, RADII[m] + 3 * (m == 4), pink)
        state = tracker.update(frames)
        for m, xy in spots.items():
            assert not state.lost[:, m].any(), (i, m)
            assert np.hypot(*(state.points[:, m] - xy).T).max() < 3.0, (i, m, state.points[:, m])  # the blob: 13 off


def test_a_filter_on_something_not_quite_its_colour_is_dropped() -> None:
    """The left glove gone, its filter kept on a disc whose hue is 20 off (close for eq. 2, not a glove)."""
    scene = Scene(8)
    tracker = Tracker(COLOURS, n_cameras=2, seed=8)
    tracker.start(scene.frame(0))
    other = hue_turned("left_hand", 20)
    lost_at = None
    for i in range(1, 12):
        frames = [scene.render(i, cam, hide=(5,)) for cam in range(2)]
        for cam, img in enumerate(frames):
            disc(img, truth(i, cam)[5], RADII[5], other)
        state = tracker.update(frames)
        if state.lost[:, 5].all() and lost_at is None:
            lost_at = i
        assert np.all(errors(state.points, i)[:, :5] < 6.0)
    assert lost_at is not None and lost_at <= 4, lost_at


def test_a_filter_that_hints_keep_on_a_wrong_spot_finds_its_own_disc() -> None:
    """Both cameras' filters on a static spot nearly the glove's colour (a wall under a changed light)
    agree in 3D, so each camera's hint points at the spot: once off its blob, the filter searches."""
    scene = Scene(9)
    tracker = Tracker(COLOURS, n_cameras=2, seed=9)
    tracker.start(scene.frame(0))
    other = hue_turned("left_hand", 20)
    spot = np.array([[600.0, 60.0], [605.0, 70.0]])  # per camera, > 100 px from the glove's disc
    for cam in range(2):
        tracker.reseed(cam, 5, spot[cam])
    hints = np.full((2, 6, 2), np.nan)
    hints[:, 5] = spot
    back = None
    for i in range(1, 25):
        frames = scene.frame(i)
        for cam, img in enumerate(frames):
            disc(img, spot[cam], RADII[5], other)
        tracker.hint(hints)
        state = tracker.update(frames)
        on = not state.lost[:, 5].any() and errors(state.points, i)[:, 5].max() < 3.0
        back = i if on and back is None else (back if on else None)
    assert back is not None and back <= 12, back


def test_a_cloud_that_slid_off_its_band_is_brought_back_at_rest() -> None:
    """A filter's particles sit on a purple patch beside its pink band, moving away: eq. 2 takes
    the patch (distance 32), the refining hues do not, so the estimate refines onto the band, and
    the particles go back over it, their velocity gone."""
    scene = Scene(12)
    tracker = Tracker(COLOURS, n_cameras=2, seed=12, pos_noise=2.0, vel_noise=0.5)
    tracker.start(scene.frame(0))
    k = MARKERS.index("left_elbow")
    band = truth(0, 0)[k]
    frames = scene.frame(0)
    spot = band + (26.0, 0.0)
    x, y = int(spot[0]), int(spot[1])
    cv2.rectangle(frames[0], (x - 8, y - 20), (x + 40, y + 20), hue_turned("left_elbow", -16), -1)
    tracker.reseed(0, k, spot, spread=4.0)
    tracker.bank.state[k, :, 2] = 3.0  # and moving off
    state = tracker.update(frames)
    assert not state.lost[0, k] and np.hypot(*(state.points[0, k] - band)) < 1.0
    cloud = tracker.particles[0, k]
    assert np.hypot(*(cloud.mean(axis=0) - band)) < 2.0
    assert np.abs(tracker.bank.state[k, :, 2:]).max() == 0.0


def test_a_band_that_comes_back_shaded_is_reacquired() -> None:
    """Back at 0.7 of its colour's brightness (its shaded side): too dark for recovery's colours."""
    shaded = tuple(int(0.7 * c) for c in COLOURS[MARKERS[1]][::-1])

    def unseen_by_recovery(tracker: Tracker, imgs: list[np.ndarray]) -> None:  # only its twin, far off
        centres = find_blobs(imgs[0], tracker.models[0], 1, threshold=tracker.recover_distance)[0]
        assert np.all(np.hypot(*(centres - truth(45, 0)[1]).T) > 60)

    band_comes_back(4, lambda img, centre: disc(img, centre, RADII[1], shaded), unseen_by_recovery)


@pytest.mark.parametrize("hidden_until", [12, 13])  # both parities of the every-other-frame search
def test_a_long_lost_band_is_found_shaded_while_the_hint_points_elsewhere(hidden_until: int) -> None:
    """Lost for longer than PATIENT_AFTER, back shaded (only the refining colours see it) near where
    it was lost, while the other views point at an empty spot: the search the failed hint gives way
    to finds it, whatever the frame's parity."""
    scene = Scene(4)
    tracker = Tracker(COLOURS, n_cameras=2, seed=4)
    tracker.start(scene.frame(0))
    band, shaded = 1, tuple(int(0.7 * c) for c in COLOURS[MARKERS[1]][::-1])
    wrong = np.full((2, 6, 2), np.nan)
    wrong[:, band] = (600.0, 60.0)  # nothing there
    back = None
    for i in range(1, hidden_until + 8):
        imgs = scene.frame(min(i, 8), (band,))  # the scene stands still from frame 8 on
        if i >= hidden_until:
            for cam, img in enumerate(imgs):
                disc(img, truth(8, cam)[band], RADII[band], shaded)
        if i > 8:
            tracker.hint(wrong)
        state = tracker.update(imgs)
        if i < hidden_until:
            assert state.lost[:, band].all(), i
        elif not state.lost[:, band].any() and np.all(errors(state.points, 8)[:, band] < 3.0):
            back = i
            break
    assert back is not None and back <= hidden_until + 2, back


def _crossing(tracker: Tracker, scene: Scene, steps: int) -> list:
    """The pink left elbow's disc slides over the pink right shoulder's, nearer the camera, and
    covers it; returns each frame's state. The shoulder's filter was there first."""
    rs, le = 2, 4
    pink = COLOURS[MARKERS[rs]][::-1]
    spot = np.array([300.0, 300.0])
    start = spot + (48.0, 0.0)
    for cam in range(2):
        tracker.reseed(cam, rs, spot, spread=2.0)
        tracker.reseed(cam, le, start, spread=2.0)
    states = []
    for i in range(1, steps + 1):
        elbow = spot + (max(48.0 - 8.0 * i, 0.0), 0.0)
        frames = [scene.render(i, cam, hide=(rs, le)) for cam in range(2)]
        for img in frames:
            disc(img, spot, RADII[rs], pink)
            disc(img, elbow, RADII[le] + 2, pink)  # in front, and hiding the shoulder at the end
        states.append(tracker.update(frames))
    return states


def test_a_band_passing_in_front_of_its_twin_keeps_its_filter() -> None:
    """With the 3D's depths (:meth:`Tracker.depth`), the marker behind is the one lost.

    The elbow's filter came from farther, so by motion alone it would be the one to go
    (:meth:`Tracker._newcomer`); but the elbow is nearer the camera: the shoulder's
    particles on the elbow's band count as off its colour (:meth:`Tracker._exclude`), and
    once its band is covered its filter is lost while the elbow's keeps its disc."""
    rs, le = 2, 4
    scene = Scene(8)
    tracker = Tracker(COLOURS, n_cameras=2, seed=8)
    tracker.start(scene.frame(0))
    depth = np.ones((2, 6))
    tracker.depth(depth)  # the T-pose's
    depth[:, le] = 0.875  # the elbow comes nearer, and looks larger: radius 16 against 14
    tracker.depth(depth)
    states = _crossing(tracker, scene, 10)
    for state in states[-3:]:
        assert not state.lost[:, le].any()
        assert np.hypot(*(state.points[:, le] - (300.0, 300.0)).T).max() < 3.0, state.points[:, le]
        assert state.lost[:, rs].all() and np.isnan(state.points[:, rs]).all()


def test_without_depths_the_filter_that_came_from_farther_goes() -> None:
    """The same crossing with no 3D (before a calibration): the elbow's filter, the newcomer, is lost."""
    rs, le = 2, 4
    scene = Scene(8)
    tracker = Tracker(COLOURS, n_cameras=2, seed=8)
    tracker.start(scene.frame(0))
    state = _crossing(tracker, scene, 10)[-1]
    assert state.lost[:, le].all()
    assert np.hypot(*(state.points[:, rs] - (300.0, 300.0)).T).max() < 3.0


def test_a_band_beside_a_nearer_twin_keeps_its_particles_off_the_twin() -> None:
    """A pink shoulder band 2 px from the larger pink elbow band, which is nearer the camera.

    The shoulder's particles spread over both discs, and their mean slides toward the larger
    one until the filter refines onto the elbow's disc. Those on the elbow's band count as off
    the shoulder's colour (:meth:`Tracker._exclude`): the filter stays on its own disc."""
    rs, le = 2, 4
    scene = Scene(9)
    pink = COLOURS[MARKERS[rs]][::-1]
    shoulder = np.array([300.0, 300.0])
    elbow = shoulder + (RADII[rs] + 16 + 2, 0.0)
    tracker = Tracker(COLOURS, n_cameras=2, seed=9)
    tracker.start(scene.frame(0))
    depth = np.ones((2, 6))
    depth[:, le] = 0.8
    tracker.depth(depth)
    for cam in range(2):
        tracker.reseed(cam, rs, shoulder, spread=2.0)
        tracker.reseed(cam, le, elbow, spread=2.0)
    for i in range(1, 30):
        frames = [scene.render(i, cam, hide=(rs, le)) for cam in range(2)]
        for img in frames:
            disc(img, shoulder, RADII[rs], pink)
            disc(img, elbow, 16, pink)
        state = tracker.update(frames)
        assert np.hypot(*(state.points[:, rs] - shoulder).T).max() < 3.0, (i, state.points[:, rs])
        assert np.hypot(*(state.points[:, le] - elbow).T).max() < 3.0, (i, state.points[:, le])


def test_particles_that_strayed_onto_a_twin_apart_from_its_own_band_count_for_nothing() -> None:
    """A third of the pink elbow's particles land on the pink shoulder's disc, 60 px away (they
    spread that far at speed). With no depths at all, the twin's band is still not the elbow's
    (:meth:`Tracker._exclude`): the filter stays on its own disc, and its strays die out."""
    rs, le = 2, 4
    scene = Scene(10)
    pink = COLOURS[MARKERS[rs]][::-1]
    shoulder = np.array([300.0, 300.0])
    elbow = shoulder + (60.0, 0.0)
    tracker = Tracker(COLOURS, n_cameras=2, seed=10)
    tracker.start(scene.frame(0))
    for cam in range(2):
        tracker.reseed(cam, rs, shoulder, spread=2.0)
        tracker.reseed(cam, le, elbow, spread=2.0)
    strays = tracker.particles.shape[2] // 3
    for i in range(1, 12):
        if i == 2:
            tracker.bank.state.reshape(2, 6, -1, 4)[:, le, :strays, :2] = shoulder.astype(np.float32)
        frames = [scene.render(i, cam, hide=(rs, le)) for cam in range(2)]
        for img in frames:
            disc(img, shoulder, 16, pink)  # the larger band
            disc(img, elbow, RADII[le], pink)
        state = tracker.update(frames)
        assert np.hypot(*(state.points[:, le] - elbow).T).max() < 3.0, (i, state.points[:, le])
        assert np.hypot(*(state.points[:, rs] - shoulder).T).max() < 3.0, (i, state.points[:, rs])
    on_twin = np.hypot(*(tracker.particles[:, le] - shoulder).transpose(2, 0, 1)) < 16
    assert on_twin.mean() < 0.02, on_twin.mean(axis=1)


SHOULDER, ELBOW, FAR = np.array([300.0, 300.0]), np.array([316.0, 300.0]), np.array([390.0, 300.0])


def _pair_behind(seed: int, shoulder_radius: int | None = RADII[2], alone: int = 15,
                 told: list[tuple[np.ndarray, ...]] | None = None) -> tuple[Tracker, Callable[..., list[np.ndarray]]]:
    """A pink shoulder band (``shoulder_radius`` at :data:`SHOULDER`; None: hidden) and the pink
    elbow band in front of it, nearer the camera: a tracker that has seen three frames of the elbow
    band alone at :data:`FAR`, drawn ``alone`` (its size measured), and ``frames(at, radius, i)``,
    frame ``i`` with the elbow band at ``at``. ``told``: the :meth:`Tracker.depth` calls (default:
    all at 1 for the T-pose, then the elbow at 0.95)."""
    rs, le = 2, 4
    scene = Scene(seed)
    pink = COLOURS[MARKERS[rs]][::-1]

    def frames(at: np.ndarray, radius: int, i: int) -> list[np.ndarray]:
        out = [scene.render(i, cam, hide=(rs, le)) for cam in range(2)]
        for img in out:
            if shoulder_radius is not None:
                disc(img, SHOULDER, shoulder_radius, pink)
            disc(img, at, radius, pink)  # drawn after: in front
        return out

    if told is None:
        now = np.ones((2, 6))
        now[:, le] = 0.95
        told = [(np.ones((2, 6)),), (now,)]
    tracker = Tracker(COLOURS, n_cameras=2, seed=seed)
    tracker.start(scene.frame(0))
    for args in told:
        tracker.depth(*args)
    for cam in range(2):
        tracker.reseed(cam, rs, SHOULDER, spread=2.0)
        tracker.reseed(cam, le, FAR, spread=2.0)
    for i in range(1, 4):
        tracker.update(frames(FAR, alone, i))
    return tracker, frames


def test_a_lost_band_behind_a_nearer_twin_is_reseeded_on_what_shows_of_it() -> None:
    """The pink shoulder band (radius 12) half behind the nearer pink elbow band (radius 15), one blob.

    Recovery's search leaves the blob to the elbow's filter; the shoulder's is reseeded on the
    blob less the elbow's disc (:meth:`Tracker._seed_behind`). That disc is the elbow band's
    size as last seen alone (15 px, where its T-pose radius at its depth says 14.7)."""
    rs, le = 2, 4
    tracker, frames = _pair_behind(11)
    images = frames(ELBOW, 15, 4)
    tracker.last[le], tracker.lost[rs], tracker.last[rs] = ELBOW, True, SHOULDER
    tracker.points[le] = ELBOW - (4.0, 0.0)  # its particles pulled toward the shoulder's crescent
    assert tracker._seed_behind(images, rs)
    # The elbow's estimate goes to its disc's centre, as the pair's refinement puts it.
    np.testing.assert_allclose(tracker.points[le], ELBOW, atol=1.0)
    ys, xs = np.mgrid[0:480, 0:640] + 0.5
    shows = (np.hypot(xs - SHOULDER[0], ys - SHOULDER[1]) < RADII[rs]) & (np.hypot(xs - ELBOW[0], ys - ELBOW[1]) > 15.0)
    crescent = np.array([xs[shows].mean(), ys[shows].mean()])  # about (294.4, 300)
    np.testing.assert_allclose(tracker.particles[0, rs].mean(axis=0), crescent, atol=1.0)
    # All but a sliver of the shoulder band covered: not brought back.
    images = frames(SHOULDER + (6.0, 0.0), 15, 5)
    tracker.points[le] = tracker.last[le] = SHOULDER + (6.0, 0.0)
    assert not tracker._seed_behind(images, rs)


def test_a_band_behind_is_looked_for_where_it_was_last_seen_clearly() -> None:
    """The shoulder band's filter drifted 14 px up along the last sliver of its band as an arm hid
    it, and was lost there. The band shows again beside the elbow band in front: it is looked for
    where it was last seen whole (in the three frames the elbow band was away), not where the
    filter drifted to, farther than the band's radius from what shows."""
    rs, le = 2, 4
    tracker, frames = _pair_behind(11)
    np.testing.assert_allclose(tracker._clear[[rs, 6 + rs]], [SHOULDER] * 2, atol=1.0)
    images = frames(ELBOW, 15, 4)
    tracker.last[le], tracker.points[le] = ELBOW, ELBOW
    tracker.lost[rs], tracker.last[rs] = True, SHOULDER - (0.0, 14.0)
    assert tracker._seed_behind(images, rs)
    assert np.hypot(*(tracker.particles[0, rs].mean(axis=0) - SHOULDER)) < 7.0


def test_a_shoulder_put_behind_its_twin_for_order_keeps_the_size_of_its_depth() -> None:
    """The pink shoulder band (radius 12) behind the nearer pink elbow band (radius 15), 16 px apart:
    0.63 of its disc shows.

    In the T-pose the 3D puts the shoulder behind the other arm's elbow for order (30% farther,
    :func:`armcap.identity.shoulders_behind`), where its depth is the elbow's. Told that as the
    shoulder's depth, the tracker takes its T-pose depth 30% too far, expects the band 1.3 times
    the size it is, and finds too little of it beside the elbow's (0.45 of a disc 1.69 times
    its own). Told apart (:meth:`Tracker.depth`), the band is reseeded on what shows of it."""
    rs, le = 2, 4
    tpose, now = np.ones((2, 6)), np.ones((2, 6))
    now[:, le] = 0.95
    tpose_order = tpose.copy()
    tpose_order[:, rs] = 1.3
    found = []
    for told in ([(tpose, tpose_order), (now, now)], [(tpose_order,), (now,)]):
        tracker, frames = _pair_behind(11, told=told)
        images = frames(ELBOW, 15, 4)
        tracker.last[le], tracker.lost[rs], tracker.last[rs] = ELBOW, True, SHOULDER
        tracker.points[le] = ELBOW
        found.append(tracker._seed_behind(images, rs))
    assert found == [True, False]


def test_a_depth_unknown_now_is_the_last_one_known() -> None:
    """The band's size follows its depths (T-pose, then 0.8: 1.25 times larger); told nothing of
    it (nan: no camera pair places it), it keeps that size, not its T-pose one."""
    tracker = Tracker(COLOURS, n_cameras=2)
    tpose, near, unknown = np.ones((2, 6)), np.ones((2, 6)), np.ones((2, 6))
    near[:, 2] = 0.8
    unknown[:, 2] = np.nan
    for told in (tpose, near, unknown):
        tracker.depth(told)
    np.testing.assert_allclose(tracker._depth_scale.reshape(2, 6), np.where(np.arange(6) == 2, 1.25, 1.0)[None].repeat(2, 0))
    assert np.isnan(tracker._order.reshape(2, 6)[:, 2]).all()  # which is in front: unknown


def test_depths_of_the_wrong_shape_are_refused() -> None:
    tracker = Tracker(COLOURS, n_cameras=2)
    with pytest.raises(ValueError, match="order"):
        tracker.depth(np.ones((2, 6)), np.ones((1, 6)))
    with pytest.raises(ValueError, match="depth"):
        tracker.depth(np.ones(6))


def test_the_front_band_and_its_particles_go_to_its_disc_while_the_band_behind_shows() -> None:
    """The shoulder band 0.72 shown beside the elbow band (radius 13; one blob, too small to split
    in two): the shoulder's estimate is what shows, flagged behind; the elbow's particles, pulled
    toward the shoulder's crescent, go with the elbow's estimate to its disc's centre."""
    rs, le = 2, 4
    tracker, frames = _pair_behind(12, alone=13)
    tracker.last[le] = ELBOW
    for cam in range(2):
        tracker.reseed(cam, rs, (295.0, 300.0), spread=2.0)
        tracker.reseed(cam, le, (309.0, 300.0), spread=2.0)  # pulled 7 px toward the shoulder
    state = tracker.update(frames(ELBOW, 13, 4))
    assert state.behind[:, rs].all() and not state.lost[:, le].any()
    np.testing.assert_allclose(state.points[:, le], [ELBOW] * 2, atol=3.0)
    np.testing.assert_allclose(tracker.particles[:, le].mean(axis=1), state.points[:, le], atol=0.5)


def test_a_rim_round_a_front_band_larger_than_its_disc_is_no_band_behind() -> None:
    """The shoulder band hidden, the elbow band turned toward the camera: drawn 19 px where its
    disc is 15. What lies outside the disc is a rim all round it, nearly the shoulder band's area,
    centred on the elbow band: the shoulder's filter is not reseeded there."""
    rs, le = 2, 4
    for shoulder_radius, elbow_radius, last, found in ((None, 19, (306.0, 300.0), False),
                                                      (RADII[rs], 15, SHOULDER, True)):  # the band there: it is
        tracker, frames = _pair_behind(13, shoulder_radius)
        tracker.last[le], tracker.lost[rs], tracker.last[rs] = ELBOW, True, last
        assert tracker._seed_behind(frames(ELBOW, elbow_radius, 4), rs) is found


def test_a_band_seen_end_on_in_two_pieces_is_centred_between_them() -> None:
    """The pink elbow band end on (18 px out, 11 in), the forearm's skin across it top to bottom:
    two pieces 10 px apart. The filter on the right one is centred on the band's outline
    (:data:`armcap.tracker.OUTLINE`), not on the piece under it (8 px off)."""
    le = 4
    scene = Scene(14)
    pink = COLOURS[MARKERS[le]][::-1]
    centre = np.array([560.0, 420.0])  # clear of the other discs
    tracker = Tracker(COLOURS, n_cameras=2, seed=14)
    tracker.start(scene.frame(0))
    for cam in range(2):
        tracker.reseed(cam, le, centre + (12.0, 0.0), spread=2.0)
    for i in range(1, 6):
        frames = [scene.render(i, cam, hide=(le,)) for cam in range(2)]
        for img in frames:
            disc(img, centre, 18, pink)
            disc(img, centre, 11, (120, 160, 210))
            cv2.rectangle(img, (555, 400), (564, 440), (120, 160, 210), -1)
        state = tracker.update(frames)
    assert not state.lost[:, le].any()
    assert np.hypot(*(state.points[:, le] - centre).T).max() < 2.0, state.points[:, le]
