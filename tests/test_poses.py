"""Pose calibration: targets, robust averaging, DLT per camera from the four poses."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armcap.calibration.dlt import CalibrationError, decompose
from armcap.calibration.poses import POSE_TARGETS, average_pose_points, calibrate_poses, pose_residuals
from armcap.calibration.triangulate import triangulate
from armcap.markers import INDEX, MARKERS

K = np.array([[450.0, 0.0, 320.0], [0.0, 450.0, 240.0], [0.0, 0.0, 1.0]])


def _look_at(centre: np.ndarray, target: np.ndarray = np.zeros(3)) -> tuple[np.ndarray, np.ndarray]:
    """rvec, tvec of an OpenCV camera at ``centre`` looking at ``target``, body +Y up."""
    z = target - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    r = np.stack([x, np.cross(z, x), z])
    return cv2.Rodrigues(r)[0].ravel(), -r @ centre


#: The left camera on the performer's left (+X), the right one on the right.
CAMERAS = [_look_at(np.array([120.0, 30.0, 420.0])), _look_at(np.array([-140.0, 10.0, 400.0]))]


def _images(points: np.ndarray) -> np.ndarray:
    """(..., 3) body-frame points -> (c, ..., 2) corner-origin pixels."""
    flat = points.reshape(-1, 3)
    out = []
    for rvec, tvec in CAMERAS:
        uv, _ = cv2.projectPoints(flat.reshape(-1, 1, 3), rvec, tvec, K, np.zeros(5))
        out.append(uv.reshape(points.shape[:-1] + (2,)) + 0.5)
    return np.stack(out)


def _pose_images() -> np.ndarray:
    return np.moveaxis(_images(POSE_TARGETS), 0, 1)  # (4, c, 6, 2)


def test_pose_targets_follow_the_interface_table() -> None:
    assert POSE_TARGETS.shape == (4, 6, 3)
    t = {name: POSE_TARGETS[:, INDEX[name]] for name in MARKERS}
    np.testing.assert_array_equal(t["left_shoulder"], [[50, 0, 0]] * 4)
    np.testing.assert_array_equal(t["right_shoulder"], [[-50, 0, 0]] * 4)
    np.testing.assert_array_equal(t["left_elbow"], [[125, 0, 0], [50, 0, 75], [50, 75, 0], [50, -75, 0]])
    np.testing.assert_array_equal(t["left_hand"], [[200, 0, 0], [50, 0, 150], [50, 150, 0], [50, -75, 75]])
    np.testing.assert_array_equal(t["right_hand"], [[-200, 0, 0], [-50, 0, 150], [-50, 150, 0], [-50, -75, 75]])
    np.testing.assert_array_equal(t["right_elbow"][3], [-50, -75, 0])
    # In the T-pose the markers run along +X in MARKERS order (image order).
    assert np.all(np.diff(POSE_TARGETS[0, :, 0]) > 0)
    with pytest.raises(ValueError):
        POSE_TARGETS[0, 0, 0] = 1.0


def test_exact_projections_recover_the_cameras() -> None:
    calib = calibrate_poses(_pose_images(), (640, 480))
    assert len(calib.cameras) == 2 and calib.method == "poses-dlt"
    for cam, (rvec, tvec) in zip(calib.cameras, CAMERAS):
        assert cam.n_points == 18  # 2 shoulders once each + 4 poses x 4 elbows/hands
        assert cam.rms_px < 1e-9
        assert cam.size == (640, 480)
        k, r, t = decompose(cam.dlt)
        np.testing.assert_allclose(k[:2, :2], K[:2, :2], atol=1e-6)
        np.testing.assert_allclose(r, cv2.Rodrigues(rvec)[0], atol=1e-9)
        np.testing.assert_allclose(t, tvec, atol=1e-6)
    x, err, views = triangulate(calib.params, _pose_images().transpose(1, 0, 2, 3).reshape(2, -1, 2))
    np.testing.assert_allclose(x, POSE_TARGETS.reshape(-1, 3), atol=1e-6)
    fresh = np.random.default_rng(0).uniform(-150, 150, size=(30, 3))
    x2, _, _ = triangulate(calib.params, _images(fresh))
    np.testing.assert_allclose(x2, fresh, atol=1e-6)
    assert np.nanmax(pose_residuals(calib, _pose_images())) < 1e-9


def test_hands_alone_suffice_as_in_the_paper() -> None:
    img = _pose_images()
    keep = [INDEX["left_hand"], INDEX["right_hand"]]
    drop = [i for i in range(6) if i not in keep]
    img[:, :, drop] = np.nan
    calib = calibrate_poses(img, [(640, 480), (800, 600)])
    assert [c.n_points for c in calib.cameras] == [8, 8]
    assert calib.cameras[1].size == (800, 600)
    assert max(c.rms_px for c in calib.cameras) < 1e-9


def test_repeated_shoulders_are_merged_by_median() -> None:
    img = _pose_images()
    ls = INDEX["left_shoulder"]
    img[1, 0, ls] += 40.0  # one bad shoulder observation out of four
    calib = calibrate_poses(img, (640, 480))
    assert calib.cameras[0].n_points == 18
    assert calib.cameras[0].rms_px < 1e-6  # the median of 3 exact + 1 bad is exact


def test_noise_gives_a_usable_calibration() -> None:
    rng = np.random.default_rng(3)
    img = _pose_images() + rng.normal(0.0, 0.7, size=(4, 2, 6, 2))
    calib = calibrate_poses(img, (640, 480))
    assert all(0.3 < c.rms_px < 1.2 for c in calib.cameras)
    x, _, _ = triangulate(calib.params, _pose_images().transpose(1, 0, 2, 3).reshape(2, -1, 2))
    assert np.abs(x - POSE_TARGETS.reshape(-1, 3)).max() < 8.0


def test_too_few_points_names_the_camera() -> None:
    img = _pose_images()
    img[:, 0] = np.nan
    for i, name in enumerate(("left_hand", "right_hand", "left_elbow", "right_elbow", "left_shoulder")):
        img[i % 4, 0, INDEX[name]] = _pose_images()[i % 4, 0, INDEX[name]]
    with pytest.raises(CalibrationError, match=r"^camera 1 \(left\): only 5 calibration points seen, 6 or more are needed$"):
        calibrate_poses(img, (640, 480))


def test_coplanar_points_name_the_camera() -> None:
    img = _pose_images()
    img[[1, 3], 1] = np.nan  # right camera saw only the T-pose and arms up: all Z = 0
    with pytest.raises(CalibrationError, match=r"^camera 2 \(right\): .*coplanar.*poses 1-4: 6, 0, 6, 0\)$"):
        calibrate_poses(img, (640, 480))


def test_calibrate_shapes() -> None:
    with pytest.raises(ValueError):
        calibrate_poses(np.zeros((3, 2, 6, 2)), (640, 480))
    with pytest.raises(ValueError):
        calibrate_poses(_pose_images(), [(640, 480)] * 3)


def _track(n: int = 120) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    frames = np.array([0, 30, 60, 90])
    track = np.full((n, 2, 6, 2), np.nan)
    truth = _pose_images()
    for k, f in enumerate(frames):
        track[max(f - 8, 0) : f + 9] = truth[k]
    return track, np.ones((n, 2, 6)), frames


def test_average_pose_points_median_and_reliability() -> None:
    track, conf, frames = _track()
    rng = np.random.default_rng(4)
    track += rng.normal(0.0, 0.2, size=track.shape)
    track[31, 0, 5] = [1000.0, 1000.0]  # a mis-tracked frame: the median ignores it
    conf[28:33, 1, 2] = 0.1  # right camera, right shoulder unreliable for 5 of 11 frames
    conf[85:96, 0, 4] = 0.2  # left camera, left elbow unreliable through pose 4
    track[60:66, 1, 0] = np.nan  # right camera lost the right hand for 6 of 11 frames of pose 3
    out = average_pose_points(track, conf, frames, window=5)
    assert out.shape == (4, 2, 6, 2)
    truth = _pose_images()
    finite = np.isfinite(out).all(axis=-1)
    assert not finite[3, 0, 4] and not finite[2, 1, 0]
    assert finite.sum() == 4 * 2 * 6 - 2
    assert np.abs(out[finite] - truth[finite]).max() < 0.5
    # Pose 1 at frame 0: the window is clipped to frames 0..5, all of which count.
    assert np.isfinite(out[0]).all()
    # No confidence: every finite position counts, the elbow of pose 4 comes back.
    assert np.isfinite(average_pose_points(track, None, frames)[3, 0, 4]).all()


def test_average_pose_points_errors() -> None:
    track, conf, frames = _track()
    with pytest.raises(CalibrationError, match="pose 4 frame 500 is outside the video's 120 frames"):
        average_pose_points(track, conf, [0, 30, 60, 500])
    with pytest.raises(ValueError):
        average_pose_points(track[:, :, :5], None, frames)
    with pytest.raises(ValueError):
        average_pose_points(track, conf[:, :1], frames)
    with pytest.raises(ValueError):
        average_pose_points(track, conf, [0, 30, 60])


def test_a_mistracked_point_is_dropped() -> None:
    """A marker tracked onto another one at a pose must not spoil the DLT."""
    img = _pose_images()
    rng = np.random.default_rng(4)
    img = img + rng.normal(0.0, 1.5, img.shape)
    img[3, 1, INDEX["left_elbow"]] += (-150.0, 40.0)  # pose 4, right camera: on the wrong blob
    calib = calibrate_poses(img, (640, 480))
    assert calib.cameras[0].rejected == 0
    assert calib.cameras[1].rejected == 1
    assert calib.cameras[1].rms_px < 3.0
    res = pose_residuals(calib, img)
    assert res[3, 1, INDEX["left_elbow"]] > 100.0


def test_noisy_but_honest_points_are_all_kept() -> None:
    rng = np.random.default_rng(5)
    img = _pose_images() + rng.normal(0.0, 4.0, (4, 2, 6, 2))
    calib = calibrate_poses(img, (640, 480))
    assert [cam.rejected for cam in calib.cameras] == [0, 0]
    assert [cam.n_points for cam in calib.cameras] == [18, 18]


def test_same_colour_swaps_are_undone() -> None:
    """Pink right_shoulder/left_elbow swapped in pose 3 and 4 of one camera: found and undone."""
    img = _pose_images() + np.random.default_rng(6).normal(0.0, 1.0, (4, 2, 6, 2))
    swapped = img.copy()
    rs, le = INDEX["right_shoulder"], INDEX["left_elbow"]
    for k in (2, 3):
        swapped[k, 0, [rs, le]] = swapped[k, 0, [le, rs]]
    swapped[1, 0, rs] = np.nan  # and one of the pair hidden in pose 2
    pairs = [(rs, le), (INDEX["right_elbow"], INDEX["left_shoulder"])]
    calib = calibrate_poses(swapped, (640, 480), shared=pairs)
    clean = calibrate_poses(img, (640, 480), shared=pairs)
    assert calib.cameras[0].rms_px == pytest.approx(clean.cameras[0].rms_px, rel=0.2)
    assert calib.cameras[0].rms_px < 2.0
    assert calibrate_poses(swapped, (640, 480)).cameras[0].rms_px > 2.0
