"""Simulator truth: API, calibration poses against the interface's table, scenarios, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.errors import ArmcapError
from armcap.evaluate import elbow_angles
from armcap.markers import CHAINS, REFERENCE_COLOURS
from armcap.sim import SCENARIOS, Session, SimError

#: Interface page, calibration poses: (elbow, hand) of the left arm; the right is mirrored.
POSE_TABLE = [((125, 0, 0), (200, 0, 0)), ((50, 0, 75), (50, 0, 150)), ((50, 75, 0), (50, 150, 0)),
              ((50, -75, 0), (50, -75, 75))]


@pytest.fixture(scope="module")
def slow() -> Session:
    return Session("slow", seed=0)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


def test_api_shapes(slow: Session) -> None:
    s = slow
    assert s.fps == 30.0 and s.size == (640, 480)
    assert s.n_frames == 600  # the default 20 s
    assert s.colours == REFERENCE_COLOURS
    assert s.pose_frames.shape == (4,) and s.pose_frames[0] > 0
    assert np.all(np.diff(s.pose_frames) > 30)
    assert s.motion_range == (270, 600)
    assert s.truth.points3d.shape == (600, 6, 3)
    assert s.truth.image.shape == (600, 2, 6, 2)
    assert "slow" in SCENARIOS and "angle-check" in SCENARIOS


def test_tpose_held_from_frame_zero(slow: Session) -> None:
    p = slow.truth.points3d
    assert np.abs(p[0] - p[slow.pose_frames[0]]).max() < 2.0  # the same pose, give or take tremor


def test_shoulder_width_is_exactly_100_at_calibration(slow: Session) -> None:
    p = slow.truth.points3d[: slow.motion_range[0]]
    np.testing.assert_allclose(p[:, 2], np.tile([-50.0, 0, 0], (len(p), 1)), atol=1e-9)
    np.testing.assert_allclose(p[:, 3], np.tile([50.0, 0, 0], (len(p), 1)), atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_poses_match_interface_table(seed: int) -> None:
    """Each held pose is the table's within the proportion (4%) and pose-offset (3 deg) tolerances."""
    s = Session(seconds=10, seed=seed)
    for k, (elbow, hand) in enumerate(POSE_TABLE):
        p = s.truth.points3d[s.pose_frames[k]]
        for side, (sh, el, ha) in enumerate(CHAINS):
            mirror = np.array([-1.0 if side == 0 else 1.0, 1, 1])
            want_upper = np.array(elbow) * mirror - p[sh]
            want_fore = (np.array(hand) - np.array(elbow)) * mirror
            upper, fore = p[el] - p[sh], p[ha] - p[el]
            assert _angle(upper, want_upper) < 3 * np.sqrt(2) + 0.8, (k, side)
            assert _angle(fore, want_fore) < 3 * np.sqrt(2) + 3 + 0.8, (k, side)
            for seg in (upper, fore):
                assert 75 * 0.96 / 1.04 <= np.linalg.norm(seg) <= 75 * 1.04 / 0.96
        angles = elbow_angles(p[None])[0]
        if k == 3:
            assert np.all(np.abs(angles - 90) <= 3 + 1e-9)
        else:
            assert np.all(angles >= 177 - 1e-9)


def test_options_change_tolerances() -> None:
    exact = Session(seconds=10, seed=5, pose_jitter=0.0, proportion=0.0, sway=0.0)
    p = exact.truth.points3d[exact.pose_frames[0]]
    # no offsets and nominal proportions: the T-pose is the table's up to the tremor (< 1 degree)
    np.testing.assert_allclose(p[5], [200, 0, 0], atol=150 * np.radians(1.0))
    np.testing.assert_allclose(np.linalg.norm(p[4] - p[3]), 75.0, atol=1e-9)


def test_slow_workspace(slow: Session) -> None:
    """Free motion: arms never cross, hands stay in front of the torso, the elbow bends 0..130."""
    p = slow.truth.points3d[slow.motion_range[0]:]
    assert np.all(p[:, 0, 0] < -10) and np.all(p[:, 5, 0] > 10)  # each hand on its own side
    assert np.all(p[:, 1, 0] < 0) and np.all(p[:, 4, 0] > 0)
    for hand in (0, 5):
        over_torso = np.abs(p[:, hand, 0]) < 80
        assert np.all(p[over_torso, hand, 2] > 20)  # in front of the chest, never behind the body
    angles = elbow_angles(p)
    assert angles.min() < 90 and angles.max() > 170 and angles.min() >= 180 - 130 - 1e-6
    assert np.ptp(p[:, [0, 5], 1]) > 100  # hands travel up and down
    step = np.linalg.norm(np.diff(p, axis=0), axis=-1)
    assert step.max() < 12.0  # smooth: under 12 units (about 4.5 cm) per frame


def test_angle_check_holds_exact_angles() -> None:
    s = Session("angle-check", seed=1)
    held = s.truth.held_angle
    assert set(np.unique(held[np.isfinite(held)])) == {90.0, 180.0}
    angles = elbow_angles(s.truth.points3d)
    arms = s.truth.held_arms
    for arm in (0, 1):
        sel = np.isfinite(held) & arms[:, arm]
        assert sel.sum() > 4 * 55
        np.testing.assert_allclose(angles[sel, arm], held[sel], atol=1e-4)
    # each hold lasts about 2 s and the arm is still (only tremor) during it
    edges = np.flatnonzero(np.diff(np.isfinite(held).astype(int)))
    lengths = np.diff(edges)[::2]
    assert np.all(np.abs(lengths - 60) <= 2)
    sel = np.isfinite(held) & arms[:, 1]
    assert np.all(~np.isfinite(held[: s.motion_range[0]]))
    frames = np.flatnonzero(sel)[::6]
    vis = np.array([s.frame_visibility(int(i)) for i in frames])
    assert vis[:, :, 3:].mean() > 0.9  # the held left arm is seen in both cameras


def test_determinism_per_seed() -> None:
    a, b, c = Session(seconds=10, seed=7), Session(seconds=10, seed=7), Session(seconds=10, seed=8)
    np.testing.assert_array_equal(a.truth.points3d, b.truth.points3d)
    np.testing.assert_array_equal(a.truth.image, b.truth.image)
    assert not np.allclose(a.truth.points3d, c.truth.points3d)
    for i in (0, 290):
        for x, y in zip(a.render(i), b.render(i)):
            np.testing.assert_array_equal(x, y)
    assert np.abs(a.render(0)[0].astype(int) - c.render(0)[0].astype(int)).mean() > 5


def test_errors() -> None:
    with pytest.raises(SimError, match="too short"):
        Session(seconds=5)
    with pytest.raises(SimError, match="unknown scenario"):
        Session("no-such-thing")
    with pytest.raises(SimError):
        Session(seconds=10, pose_jitter=6.0)
    assert issubclass(SimError, ArmcapError)
    s = Session(seconds=10)
    with pytest.raises(IndexError):
        s.render(s.n_frames)
