"""Arm rotations (eqs. 14-19): known poses, forward kinematics, torso frame, degenerate input."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.poses import POSE_TARGETS
from armcap.markers import LEFT_ELBOW, LEFT_HAND, LEFT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND, RIGHT_SHOULDER
from armcap.protocol.unity import quaternion_to_matrix, rotate
from armcap.solve import (
    ARM_BONES,
    REST_DIRECTIONS,
    bone_directions,
    elbow_angle,
    quaternion_multiply,
    rotation_between,
    segment_directions,
    solve_arms,
    solve_arms_batch,
    torso_frame,
)

H = np.sqrt(0.5)
I = [0.0, 0.0, 0.0, 1.0]


def _body(left_elbow: list[float], left_hand: list[float], right_elbow: list[float], right_hand: list[float]) -> np.ndarray:
    p = np.zeros((6, 3))
    p[LEFT_SHOULDER] = [50, 0, 0]
    p[RIGHT_SHOULDER] = [-50, 0, 0]
    p[LEFT_ELBOW], p[LEFT_HAND] = left_elbow, left_hand
    p[RIGHT_ELBOW], p[RIGHT_HAND] = right_elbow, right_hand
    return p


def _rot(axis: list[float], deg: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    half = np.radians(deg) / 2
    return quaternion_to_matrix(np.append(a * np.sin(half), np.cos(half)))


@pytest.mark.parametrize(
    "pose, expected",
    [
        (0, {"LeftUpperArm": I, "LeftLowerArm": I, "RightUpperArm": I, "RightLowerArm": I}),
        # Arms forward: 90 degrees about Unity +Y takes -X (left arm) to +Z.
        (1, {"LeftUpperArm": [0, H, 0, H], "LeftLowerArm": I, "RightUpperArm": [0, -H, 0, H], "RightLowerArm": I}),
        # Arms up: the left arm turns about -Z, the right about +Z.
        (2, {"LeftUpperArm": [0, 0, -H, H], "LeftLowerArm": I, "RightUpperArm": [0, 0, H, H], "RightLowerArm": I}),
        # Elbows in: upper arms down (left +90 about Z, right -90), forearms
        # bent forward: 90 degrees about the upper arm's own up axis.
        (3, {"LeftUpperArm": [0, 0, H, H], "LeftLowerArm": [0, H, 0, H],
             "RightUpperArm": [0, 0, -H, H], "RightLowerArm": [0, -H, 0, H]}),
    ],
)
def test_calibration_poses_give_known_quaternions(pose: int, expected: dict[str, list[float]]) -> None:
    bones = solve_arms(POSE_TARGETS[pose])
    assert list(bones) == list(ARM_BONES)
    for name in ARM_BONES:
        np.testing.assert_allclose(bones[name], expected[name], atol=1e-12, err_msg=name)


def test_arm_forward_elbow_bent_up_and_t_pose_forearm_forward() -> None:
    # Upper arms forward, forearms up: the forearm turns 90 degrees about the
    # upper arm's local -Z (left) / +Z (right), as an arm raised from the T-pose.
    p = _body([50, 0, 75], [50, 75, 75], [-50, 0, 75], [-50, 75, 75])
    bones = solve_arms(p)
    np.testing.assert_allclose(bones["LeftLowerArm"], [0, 0, -H, H], atol=1e-12)
    np.testing.assert_allclose(bones["RightLowerArm"], [0, 0, H, H], atol=1e-12)
    # T-pose upper arms, forearms bent forward: about local +Y (left) / -Y (right).
    p = _body([125, 0, 0], [125, 0, 75], [-125, 0, 0], [-125, 0, 75])
    bones = solve_arms(p)
    np.testing.assert_allclose(bones["LeftUpperArm"], I, atol=1e-12)
    np.testing.assert_allclose(bones["LeftLowerArm"], [0, H, 0, H], atol=1e-12)
    np.testing.assert_allclose(bones["RightLowerArm"], [0, -H, 0, H], atol=1e-12)


def test_lower_arm_is_local_to_upper_arm() -> None:
    p = _body([50, -60, 45], [120, -60, 45], [-80, 20, 60], [-30, 80, 70])
    q = solve_arms_batch(p[None])[0]
    d = segment_directions(p)
    for u, lo in ((0, 1), (2, 3)):
        r_u = quaternion_to_matrix(q[u])
        r_l = quaternion_to_matrix(q[lo])
        # The forearm's global rotation is upper * lower; its rest direction is the arm's.
        np.testing.assert_allclose(r_u @ r_l @ REST_DIRECTIONS[lo], d[lo], atol=1e-12)
        # Local rotation axis is perpendicular to the rest direction (the
        # forearm turns away from the upper arm's line, eqs. 18-19 mapped back).
        assert abs(np.dot(q[lo][:3], REST_DIRECTIONS[lo])) < 1e-12


def _random_bodies(rng: np.random.Generator, n: int) -> np.ndarray:
    dirs = rng.normal(size=(n, 4, 3))
    dirs /= np.linalg.norm(dirs, axis=2, keepdims=True)
    p = np.zeros((n, 6, 3))
    p[:, LEFT_SHOULDER] = [50, 0, 0]
    p[:, RIGHT_SHOULDER] = [-50, 0, 0]
    p[:, LEFT_ELBOW] = p[:, LEFT_SHOULDER] + 75 * dirs[:, 0]
    p[:, LEFT_HAND] = p[:, LEFT_ELBOW] + 70 * dirs[:, 1]
    p[:, RIGHT_ELBOW] = p[:, RIGHT_SHOULDER] + 80 * dirs[:, 2]
    p[:, RIGHT_HAND] = p[:, RIGHT_ELBOW] + 75 * dirs[:, 3]
    return p


def test_rotations_reproduce_marker_directions() -> None:
    rng = np.random.default_rng(0)
    p = _random_bodies(rng, 500)
    # A torso turned and leaning arbitrarily, moved off the origin.
    r = _rot([0.3, 1.0, -0.4], 50.0)
    p = p @ r.T + np.array([5.0, -12.0, 30.0])
    q = solve_arms_batch(p)
    assert q.shape == (500, 4, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    assert (q[..., 3] >= 0).all()
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-9)
    # segment_directions is R_torso^T d, X negated for Unity.
    frame = torso_frame(p)
    seg = p[:, LEFT_HAND] - p[:, LEFT_ELBOW]
    manual = np.einsum("nji,nj->ni", frame, seg) / np.linalg.norm(seg, axis=1, keepdims=True)
    np.testing.assert_allclose(segment_directions(p)[:, 1], manual * [-1, 1, 1], atol=1e-12)


def test_torso_frame_definition() -> None:
    p = POSE_TARGETS[0].copy()
    np.testing.assert_allclose(torso_frame(p), np.eye(3), atol=1e-15)
    # Shoulders turned 30 degrees about up and tilted: X follows the shoulders,
    # Y is up made perpendicular, Z = X x Y, a proper rotation.
    p[LEFT_SHOULDER] = [40, 10, -25]
    p[RIGHT_SHOULDER] = [-45, -5, 20]
    f = torso_frame(p)
    x = p[LEFT_SHOULDER] - p[RIGHT_SHOULDER]
    np.testing.assert_allclose(f[:, 0], x / np.linalg.norm(x), atol=1e-15)
    assert abs(f[:, 1] @ x) < 1e-12 and f[1, 1] > 0 and f[0, 1] * x[0] <= 0
    np.testing.assert_allclose(f.T @ f, np.eye(3), atol=1e-15)
    assert np.linalg.det(f) == pytest.approx(1.0)
    np.testing.assert_allclose(f[:, 2], np.cross(f[:, 0], f[:, 1]), atol=1e-15)


def test_turned_or_side_leaning_performer_gives_same_rotations() -> None:
    # For a turn about up followed by a lean about forward, the torso frame
    # turns with the body, so the local rotations do not change.
    rng = np.random.default_rng(1)
    p = _random_bodies(rng, 50)
    r = _rot([0, 1, 0], 35.0) @ _rot([0, 0, 1], -20.0)
    moved = p @ r.T + np.array([0.0, 40.0, -10.0])
    np.testing.assert_allclose(solve_arms_batch(moved), solve_arms_batch(p), atol=1e-9)


def test_rotation_between_is_eqs_15_16() -> None:
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(2, 200, 3))
    q = rotation_between(a, b)
    axis = np.cross(a, b)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    alpha = np.arccos(np.sum(a * b, 1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1))
    expected = np.column_stack([axis * np.sin(alpha / 2)[:, None], np.cos(alpha / 2)])
    np.testing.assert_allclose(q, expected, atol=1e-12)
    # Tiny angles stay accurate where arccos would lose half the digits.
    tiny = rotation_between([1.0, 0, 0], [1.0, 1e-9, 0])
    np.testing.assert_allclose(tiny, [0, 0, 5e-10, 1.0], rtol=1e-6, atol=1e-15)


def test_opposite_directions() -> None:
    # Left upper arm across the chest to the right, forearm folded back to the shoulder.
    p = _body([-25, 0, 0], [50, 0, 0], [-125, 0, 0], [-200, 0, 0])
    bones = solve_arms(p)
    np.testing.assert_allclose(bones["LeftUpperArm"], [0, 1, 0, 0], atol=1e-12)  # 180 about up
    np.testing.assert_allclose(abs(bones["LeftLowerArm"]), [0, 1, 0, 0], atol=1e-12)
    q = np.stack([bones[n] for n in ARM_BONES])
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-12)
    # Almost opposite: still the right direction.
    p2 = _body([-25, 1e-10, 0], [50, 0, 1e-10], [-125, 0, 0], [-200, 0, 0])
    q2 = solve_arms_batch(p2[None])[0]
    np.testing.assert_allclose(bone_directions(q2), segment_directions(p2), atol=1e-9)
    assert np.isfinite(q2).all()


def test_missing_markers_give_nan_bones() -> None:
    p = POSE_TARGETS[3].copy()
    p[LEFT_HAND] = np.nan
    bones = solve_arms(p)
    assert np.isnan(bones["LeftLowerArm"]).all()
    np.testing.assert_allclose(bones["LeftUpperArm"], [0, 0, H, H], atol=1e-12)
    np.testing.assert_allclose(bones["RightLowerArm"], [0, -H, 0, H], atol=1e-12)
    p = POSE_TARGETS[3].copy()
    p[RIGHT_ELBOW] = np.nan
    bones = solve_arms(p)
    assert np.isnan(bones["RightUpperArm"]).all() and np.isnan(bones["RightLowerArm"]).all()
    assert np.isfinite(bones["LeftLowerArm"]).all()
    p = POSE_TARGETS[3].copy()
    p[LEFT_SHOULDER] = np.nan  # no torso frame, nothing can be solved
    assert all(np.isnan(q).all() for q in solve_arms(p).values())
    p = POSE_TARGETS[3].copy()
    p[LEFT_ELBOW] = p[LEFT_SHOULDER]  # zero-length upper arm
    assert np.isnan(solve_arms(p)["LeftUpperArm"]).all()
    p = POSE_TARGETS[0].copy()
    p[LEFT_SHOULDER] = p[RIGHT_SHOULDER] + [0, 100, 0]  # vertical shoulder line
    assert np.isnan(torso_frame(p)).all()


def test_batch_matches_single_frames() -> None:
    p = _random_bodies(np.random.default_rng(3), 20)
    p[4, RIGHT_HAND] = np.nan
    q = solve_arms_batch(p)
    for i in range(len(p)):
        single = solve_arms(p[i])
        np.testing.assert_array_equal(np.stack([single[n] for n in ARM_BONES]), q[i])
    assert solve_arms_batch(p.reshape(4, 5, 6, 3)).shape == (4, 5, 4, 4)


def test_elbow_angle() -> None:
    np.testing.assert_allclose(elbow_angle(POSE_TARGETS[0]), [180, 180], atol=1e-12)
    np.testing.assert_allclose(elbow_angle(POSE_TARGETS[3]), [90, 90], atol=1e-12)
    p = _body([125, 0, 0], [125 + 75 * np.cos(np.radians(60)), 75 * np.sin(np.radians(60)), 0],
              [-125, 0, 0], [-125, 0, 0])
    a = elbow_angle(p)
    assert a[1] == pytest.approx(120.0)  # forearm raised 60 degrees from straight
    assert np.isnan(a[0])  # right hand on the elbow: no forearm
    assert elbow_angle(np.stack([POSE_TARGETS[0], POSE_TARGETS[3]])).shape == (2, 2)


def test_quaternion_multiply_composes_rotations() -> None:
    rng = np.random.default_rng(4)
    q1, q2 = rng.normal(size=(2, 10, 4))
    q1 /= np.linalg.norm(q1, axis=1, keepdims=True)
    q2 /= np.linalg.norm(q2, axis=1, keepdims=True)
    v = rng.normal(size=(10, 3))
    np.testing.assert_allclose(rotate(quaternion_multiply(q1, q2), v), rotate(q1, rotate(q2, v)), atol=1e-12)


def test_shapes() -> None:
    with pytest.raises(ValueError):
        solve_arms(np.zeros((5, 3)))
    with pytest.raises(ValueError):
        solve_arms(np.zeros((2, 6, 3)))
    with pytest.raises(ValueError):
        solve_arms_batch(np.zeros((3, 6, 2)))
    with pytest.raises(ValueError):
        bone_directions(np.zeros((3, 4)))
