"""Segment lengths measured online, and single-view markers placed on their ray."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.triangulate import project_all
from armcap.chains import (NOMINAL, SEGMENTS, SegmentLengths, implausible, misfit, misfits, on_sphere,
                           place_single_view, rays)

#: A performer bending both arms: right_hand .. left_hand, body units.
BODY = np.array([[-60.0, -40.0, 90.0], [-70.0, -50.0, 20.0], [-50.0, 0.0, 0.0],
                 [50.0, 0.0, 0.0], [110.0, 30.0, 30.0], [150.0, 60.0, 80.0]])


def _lengths(x: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.norm(x[a] - x[b]) for a, b in SEGMENTS])


def test_rays_pass_through_the_points_they_see(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = project_all(params, BODY)
    centres, dirs = rays(params, image)
    for c in range(2):
        to_points = BODY - centres[c]
        along = np.einsum("ij,ij->i", to_points, dirs[c])
        assert np.all(along > 0)  # in front of the camera
        np.testing.assert_allclose(centres[c] + along[:, None] * dirs[c], BODY, atol=1e-6)


def test_a_marker_one_camera_sees_is_placed_exactly(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = project_all(params, BODY)
    image[1, 0] = np.nan  # right hand hidden from camera 1
    image[0, 4] = np.nan  # left elbow hidden from camera 0
    position = BODY.copy()
    position[[0, 4]] = np.nan
    out, placed = place_single_view(params, image, position, _lengths(BODY), BODY + 5.0)
    assert placed.tolist() == [True, False, False, False, True, False]
    np.testing.assert_allclose(out, BODY, atol=1e-6)


def test_a_hand_hangs_on_an_elbow_placed_before_it(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = project_all(params, BODY)
    image[0, [4, 5]] = np.nan
    position = BODY.copy()
    position[[4, 5]] = np.nan
    out, placed = place_single_view(params, image, position, _lengths(BODY), BODY)
    assert placed[4] and placed[5]
    np.testing.assert_allclose(out[4:], BODY[4:], atol=1e-6)


def test_unseen_markers_and_missing_anchors_stay_missing(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = project_all(params, BODY)
    image[:, 0] = np.nan  # the right hand: seen by neither camera
    image[0, 1] = np.nan  # the right elbow: one camera, but its shoulder is missing too
    position = BODY.copy()
    position[[0, 1, 2]] = np.nan
    image[:, 2] = np.nan
    out, placed = place_single_view(params, image, position, NOMINAL, np.full((6, 3), np.nan))
    assert not placed[:3].any() and np.isnan(out[:3]).all()


def test_the_crossing_nearer_the_previous_position_is_taken() -> None:
    origin, direction = np.zeros(3), np.array([0.0, 0.0, 1.0])
    centre = np.array([0.0, 3.0, 10.0])
    near = on_sphere(origin, direction, centre, 5.0, np.array([0.0, 0.0, 5.0]))
    far = on_sphere(origin, direction, centre, 5.0, np.array([0.0, 0.0, 15.0]))
    np.testing.assert_allclose(near, [0.0, 0.0, 6.0])
    np.testing.assert_allclose(far, [0.0, 0.0, 14.0])
    # A ray that misses the sphere gives its point nearest the centre.
    np.testing.assert_allclose(on_sphere(origin, direction, centre, 2.0, near), [0.0, 0.0, 10.0])


def test_lengths_follow_the_measurements_not_outliers() -> None:
    lengths = SegmentLengths()
    np.testing.assert_array_equal(lengths.lengths, NOMINAL)
    rng = np.random.default_rng(1)
    frames = np.repeat(BODY[None], 50, axis=0) + rng.normal(0.0, 0.5, (50, 6, 3))
    frames[::10, 0] += 60.0  # a mistracked hand now and then
    error = np.ones((50, 6))
    error[5, :] = 10.0  # a badly triangulated frame
    lengths.update(frames, error)
    np.testing.assert_allclose(lengths.lengths, _lengths(BODY), atol=0.6)


def test_shapes_are_checked(stereo_dlt: np.ndarray) -> None:
    with pytest.raises(ValueError):
        SegmentLengths().update(np.zeros((3, 5, 3)), np.zeros((3, 5)))
    with pytest.raises(ValueError):
        place_single_view(stereo_dlt, np.zeros((2, 6, 3)), np.zeros((6, 3)), NOMINAL, np.zeros((6, 3)))


def test_a_marker_that_breaks_both_its_segments_is_implausible() -> None:
    x = BODY.copy()
    lengths = _lengths(BODY)
    assert not implausible(x, lengths).any()
    x[4] += (0.0, 150.0, 0.0)  # left elbow on something else: both its segments broken
    assert implausible(x, lengths).tolist() == [False, False, False, False, True, False]
    x = BODY.copy()
    x[0] += (0.0, 0.0, 120.0)  # a hand alone cannot be told from its elbow: left to the other checks
    assert not implausible(x, lengths).any()
    x[1] = np.nan  # the right elbow unknown: its shoulder keeps one known segment, its hand none
    assert not implausible(x, lengths).any()


def test_misfits_are_each_markers_misfit_where_it_is() -> None:
    pos = BODY.copy()
    pos[4] = np.nan  # the left elbow unknown
    got = misfits(pos, NOMINAL)
    want = [misfit(m, pos[m][None], pos, NOMINAL)[0] for m in range(6)]
    np.testing.assert_array_equal(got, want)  # the same sums, to the last bit
    assert np.isnan(got[4]) and np.isnan(got[5])  # unknown; its one neighbour unknown
    assert got[0] == abs(np.linalg.norm(pos[0] - pos[1]) - 75.0)  # a hand: its forearm
    assert got[3] == abs(np.linalg.norm(pos[3] - pos[2]) - 100.0)  # the shoulders, the elbow unknown
    with pytest.raises(ValueError, match="position"):
        misfits(pos[:5], NOMINAL)
