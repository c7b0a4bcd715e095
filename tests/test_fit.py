"""Both arms fitted as near-rigid two-segment chains to their markers' views."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.bands import seen_points
from armcap.calibration.dlt import camera_centre
from armcap.calibration.triangulate import project_all, triangulate
from armcap.fit import LENGTH_SIGMA, SHOWN_FLOOR, SHOWN_FULL, fit_chains, view_confidence, view_weight
from armcap.markers import CHAINS

#: right_hand .. left_hand, body units; the left arm hangs straight down.
BODY = np.array([[-60.0, -40.0, 90.0], [-70.0, -50.0, 20.0], [-50.0, 0.0, 0.0],
                 [50.0, 0.0, 0.0], [50.0, -75.0, 0.0], [50.0, -150.0, 0.0]])


def _lengths(x: np.ndarray) -> np.ndarray:
    return np.array([[np.linalg.norm(x[s] - x[e]), np.linalg.norm(x[e] - x[h])] for s, e, h in CHAINS])


def _views(params: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(1, c, 6, 2): each camera's view of joints ``x``, the bands where that camera sees them."""
    seen = seen_points(x[None], np.stack([camera_centre(p) for p in params]))[0]  # (c, 6, 3)
    return np.stack([project_all(p[None], at)[0] for p, at in zip(params, seen)])[None]


def test_exact_views_and_lengths_fit_the_truth_from_a_poor_start(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    start = BODY + np.random.default_rng(1).normal(0.0, 4.0, BODY.shape)
    at_joints = project_all(params, BODY)[None]  # the solver alone: every view at its joint
    fitted = fit_chains(params, at_joints, start[None], _lengths(BODY), bands=False)
    np.testing.assert_allclose(fitted[0], BODY, atol=1e-3)
    fitted = fit_chains(params, _views(params, BODY), start[None], _lengths(BODY))
    np.testing.assert_allclose(fitted[0], BODY, atol=0.05)  # the bands' shifts are held within each step


def test_a_view_off_the_joint_moves_the_joint_less_than_triangulation_does(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = _views(params, BODY)
    image[0, 1, 1] += (6.0, 0.0)  # the right elbow's band seen 6 px off in the right camera
    alone, _, _ = triangulate(params, image[0])
    fitted = fit_chains(params, image, alone[None], _lengths(BODY))[0]
    assert np.linalg.norm(fitted[1] - BODY[1]) < 0.75 * np.linalg.norm(alone[1] - BODY[1])
    np.testing.assert_allclose(_lengths(fitted), _lengths(BODY), atol=1.5 * LENGTH_SIGMA)  # held, softly


def test_a_view_that_shows_little_of_its_marker_counts_for_less(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = _views(params, BODY)
    image[0, 0, 1] += (8.0, 0.0)  # the right elbow mostly hidden in the left camera: the sliver left is 8 px off
    start, _, _ = triangulate(params, image[0])
    shown = np.ones((1, 2, 6))
    full = fit_chains(params, image, start[None], _lengths(BODY), shown=shown)[0]
    shown[0, 0, 1] = 0.2
    sliver = fit_chains(params, image, start[None], _lengths(BODY), shown=shown)[0]
    assert np.linalg.norm(sliver[1] - BODY[1]) < 0.25 * np.linalg.norm(full[1] - BODY[1])
    unknown = fit_chains(params, image, start[None], _lengths(BODY), shown=np.full((1, 2, 6), np.nan))[0]
    np.testing.assert_allclose(unknown, full)  # not measured: in full


def test_view_weight_is_full_from_the_threshold_and_floored_below() -> None:
    w = view_weight([np.nan, 2.0, SHOWN_FULL, SHOWN_FULL / 2, 0.0])
    np.testing.assert_allclose(w, [1.0, 1.0, 1.0, 0.25, SHOWN_FLOOR])


def test_view_confidence_lowers_a_sliver_view_only() -> None:
    conf = np.array([[0.9, 0.8, 0.0], [0.6, 1.0, 0.7]])
    shown = np.array([[1.0, SHOWN_FULL / 2, np.nan], [np.nan, 0.0, SHOWN_FULL]])
    np.testing.assert_allclose(view_confidence(conf, shown), [[0.9, 0.2, 0.0], [0.6, SHOWN_FLOOR, 0.7]])


def test_a_straight_arm_stays_straight_when_its_lengths_are_measured_long(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = _views(params, BODY)  # the left arm hangs straight
    long = _lengths(BODY) * 1.015  # 1.5% long: a hard constraint would bend the elbow by ~15 degrees
    fitted = fit_chains(params, image, BODY[None], long)[0]
    upper, fore = fitted[4] - fitted[3], fitted[5] - fitted[4]
    bend = np.degrees(np.arccos(np.dot(upper, fore) / np.linalg.norm(upper) / np.linalg.norm(fore)))
    assert bend < 3.0


def test_one_view_of_a_marker_is_enough_and_no_view_leaves_the_arm_alone(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = _views(params, BODY)
    image[0, 0, 5] = np.nan  # left hand: the right camera only
    image[0, :, 0] = np.nan  # right hand: no camera
    start = BODY + 2.0
    start[0] = np.nan
    fitted = fit_chains(params, image, start[None], _lengths(BODY))[0]
    np.testing.assert_allclose(fitted[[3, 4, 5]], BODY[[3, 4, 5]], atol=1e-3)
    np.testing.assert_array_equal(fitted[[1, 2]], start[[1, 2]])  # the right arm: unchanged
    assert np.isnan(fitted[0]).all()


def test_bands_seen_off_their_joints_are_fitted_back_onto_them(stereo_dlt: np.ndarray) -> None:
    params = stereo_dlt
    image = _views(params, BODY)
    assert np.abs(image - project_all(params, BODY)[None]).max() > 1.0  # the bands are seen a pixel or more away
    start, _, _ = triangulate(params, image[0])
    fitted = fit_chains(params, image, start[None], _lengths(BODY))[0]
    np.testing.assert_allclose(fitted, BODY, atol=0.05)
    joint_blind = fit_chains(params, image, start[None], _lengths(BODY), bands=False)[0]
    assert np.abs(joint_blind - BODY).max() > 0.5


def test_bad_shapes_raise(stereo_dlt: np.ndarray) -> None:
    with pytest.raises(ValueError, match="shown"):
        fit_chains(stereo_dlt, _views(stereo_dlt, BODY), BODY[None], _lengths(BODY), shown=np.ones((1, 2, 5)))
    params = stereo_dlt
    with pytest.raises(ValueError, match="image"):
        fit_chains(params, np.zeros((1, 3, 6, 2)), BODY[None], _lengths(BODY))
    with pytest.raises(ValueError, match="lengths"):
        fit_chains(params, _views(params, BODY), BODY[None], np.ones(4))
