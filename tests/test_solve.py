"""Arm rotations (eqs. 14-19): known poses (both solutions), checked by forward kinematics, the
elbow hinge, twist continuity through straight arms, shoulder parenting, degenerate input."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.calibration.poses import POSE_TARGETS
from armcap.markers import LEFT_ELBOW, LEFT_HAND, LEFT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND, RIGHT_SHOULDER
from armcap.protocol.unity import quaternion_to_matrix, rotate, vector_to_unity
from armcap.solve import (
    ARM_BONES,
    HINGE_AXES,
    REST_DIRECTIONS,
    SHOULDER_BONES,
    SHOULDER_LIMITS,
    SHOULDER_REACH,
    STRAIGHT,
    ArmSolver,
    SolveError,
    bone_directions,
    elbow_angle,
    hinge_rotation,
    quaternion_conjugate,
    quaternion_multiply,
    segment_directions,
    shoulder_rotations,
    solve_arms,
    solve_arms_batch,
    torso_frame,
)

METHODS = ["twist", "minimal"]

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
@pytest.mark.parametrize("method", METHODS)
def test_calibration_poses_give_known_quaternions(pose: int, expected: dict[str, list[float]], method: str) -> None:
    # In the four poses the minimal rotation's twist is the right one, so both solutions agree.
    bones = solve_arms(POSE_TARGETS[pose], method)
    assert list(bones) == list(ARM_BONES)
    for name in ARM_BONES:
        np.testing.assert_allclose(bones[name], expected[name], atol=1e-12, err_msg=name)


def test_arm_forward_elbow_bent_up_and_t_pose_forearm_forward() -> None:
    # Upper arms forward, forearms up. Minimal: the upper arm only swings
    # forward (about up), so the forearm turns about the upper arm's local -Z
    # (left) / +Z (right): not the elbow's hinge.
    p = _body([50, 0, 75], [50, 75, 75], [-50, 0, 75], [-50, 75, 75])
    bones = solve_arms(p, "minimal")
    np.testing.assert_allclose(bones["LeftUpperArm"], [0, H, 0, H], atol=1e-12)
    np.testing.assert_allclose(bones["LeftLowerArm"], [0, 0, -H, H], atol=1e-12)
    np.testing.assert_allclose(bones["RightLowerArm"], [0, 0, H, H], atol=1e-12)
    # Twist: the upper arm also turns about itself so that its hinge (rest +Y
    # left) lies along b x c = Z x Y = -X (Unity), i.e. -X -> Z, Y -> -X, Z -> Y:
    # 120 degrees about (-1, 1, 1); the forearm is 90 degrees about the hinge.
    bones = solve_arms(p, "twist")
    np.testing.assert_allclose(bones["LeftUpperArm"], [-0.5, 0.5, 0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(bones["LeftLowerArm"], [0, H, 0, H], atol=1e-12)
    np.testing.assert_allclose(bones["RightUpperArm"], [-0.5, -0.5, -0.5, 0.5], atol=1e-12)  # the mirror image
    np.testing.assert_allclose(bones["RightLowerArm"], [0, -H, 0, H], atol=1e-12)
    np.testing.assert_allclose(rotate(bones["LeftUpperArm"], HINGE_AXES[0]), [-1, 0, 0], atol=1e-12)
    # T-pose upper arms, forearms bent forward: about local +Y (left) / -Y (right), both solutions.
    p = _body([125, 0, 0], [125, 0, 75], [-125, 0, 0], [-125, 0, 75])
    for method in METHODS:
        bones = solve_arms(p, method)
        np.testing.assert_allclose(bones["LeftUpperArm"], I, atol=1e-12)
        np.testing.assert_allclose(bones["LeftLowerArm"], [0, H, 0, H], atol=1e-12)
        np.testing.assert_allclose(bones["RightLowerArm"], [0, -H, 0, H], atol=1e-12)
    # Upper arms down, forearms across the belly (inward): the upper arm is
    # turned 90 degrees about itself from the minimal solution, the forearm
    # again 90 degrees about the hinge.
    p = _body([50, -75, 0], [-25, -75, 0], [-50, -75, 0], [25, -75, 0])
    bones = solve_arms(p, "twist")
    np.testing.assert_allclose(bones["LeftLowerArm"], [0, H, 0, H], atol=1e-12)
    np.testing.assert_allclose(rotate(bones["LeftUpperArm"], REST_DIRECTIONS[0]), [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(rotate(bones["LeftUpperArm"], HINGE_AXES[0]), [0, 0, 1], atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_lower_arm_is_local_to_upper_arm(method: str) -> None:
    p = _body([50, -60, 45], [120, -60, 45], [-80, 20, 60], [-30, 80, 70])
    q = solve_arms_batch(p[None], method)[0]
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


@pytest.mark.parametrize("method", METHODS)
def test_rotations_reproduce_marker_directions(method: str) -> None:
    # The fixed interface: applied to a T-pose humanoid the bones put each
    # segment along the markers' direction in the torso frame, near-straight
    # arms (hinge carried over) included.
    rng = np.random.default_rng(0)
    p = _random_bodies(rng, 500)
    # A torso turned and leaning arbitrarily, moved off the origin.
    r = _rot([0.3, 1.0, -0.4], 50.0)
    p = p @ r.T + np.array([5.0, -12.0, 30.0])
    q = solve_arms_batch(p, method)
    assert q.shape == (500, 4, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    assert (q[..., 3] >= 0).all()
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-9)
    # segment_directions is R_torso^T d, X negated for Unity.
    frame = torso_frame(p)
    seg = p[:, LEFT_HAND] - p[:, LEFT_ELBOW]
    manual = np.einsum("nji,nj->ni", frame, seg) / np.linalg.norm(seg, axis=1, keepdims=True)
    np.testing.assert_allclose(segment_directions(p)[:, 1], manual * [-1, 1, 1], atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_turned_or_side_leaning_performer_gives_same_rotations(method: str) -> None:
    # For a turn about up followed by a lean about forward, the torso frame
    # turns with the body, so the local rotations do not change.
    rng = np.random.default_rng(1)
    p = _random_bodies(rng, 50)
    r = _rot([0, 1, 0], 35.0) @ _rot([0, 0, 1], -20.0)
    moved = p @ r.T + np.array([0.0, 40.0, -10.0])
    np.testing.assert_allclose(solve_arms_batch(moved, method), solve_arms_batch(p, method), atol=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_opposite_directions(method: str) -> None:
    # Left upper arm across the chest to the right, forearm folded back to the shoulder.
    p = _body([-25, 0, 0], [50, 0, 0], [-125, 0, 0], [-200, 0, 0])
    bones = solve_arms(p, method)
    np.testing.assert_allclose(bones["LeftUpperArm"], [0, 1, 0, 0], atol=1e-12)  # 180 about up
    np.testing.assert_allclose(abs(bones["LeftLowerArm"]), [0, 1, 0, 0], atol=1e-12)
    q = np.stack([bones[n] for n in ARM_BONES])
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-12)
    # Almost opposite: still the right direction.
    p2 = _body([-25, 1e-10, 0], [50, 0, 1e-10], [-125, 0, 0], [-200, 0, 0])
    q2 = solve_arms_batch(p2[None], method)[0]
    np.testing.assert_allclose(bone_directions(q2), segment_directions(p2), atol=1e-9)
    assert np.isfinite(q2).all()


@pytest.mark.parametrize("method", METHODS)
def test_missing_markers_give_nan_bones(method: str) -> None:
    p = POSE_TARGETS[3].copy()
    p[LEFT_HAND] = np.nan
    bones = solve_arms(p, method)
    assert np.isnan(bones["LeftLowerArm"]).all()
    np.testing.assert_allclose(bones["LeftUpperArm"], [0, 0, H, H], atol=1e-12)
    np.testing.assert_allclose(bones["RightLowerArm"], [0, -H, 0, H], atol=1e-12)
    p = POSE_TARGETS[3].copy()
    p[RIGHT_ELBOW] = np.nan
    bones = solve_arms(p, method)
    assert np.isnan(bones["RightUpperArm"]).all() and np.isnan(bones["RightLowerArm"]).all()
    assert np.isfinite(bones["LeftLowerArm"]).all()
    p = POSE_TARGETS[3].copy()
    p[LEFT_SHOULDER] = np.nan  # no torso frame, nothing can be solved
    assert all(np.isnan(q).all() for q in solve_arms(p, method, shoulders=True).values())
    p = POSE_TARGETS[3].copy()
    p[LEFT_ELBOW] = p[LEFT_SHOULDER]  # zero-length upper arm
    assert np.isnan(solve_arms(p, method)["LeftUpperArm"]).all()
    p = POSE_TARGETS[0].copy()
    p[LEFT_SHOULDER] = p[RIGHT_SHOULDER] + [0, 100, 0]  # vertical shoulder line
    assert np.isnan(torso_frame(p)).all()
    p = POSE_TARGETS[0].copy()
    p[RIGHT_SHOULDER] = [316, -232, -6548]  # a shoulder triangulated from a wrong blob (seen in a session)
    assert np.isnan(torso_frame(p)).all() and all(np.isnan(q).all() for q in solve_arms(p, method).values())
    p[RIGHT_SHOULDER] = [-10, 0, 0]  # 60 apart: still a torso
    assert np.isfinite(torso_frame(p)).all()


def test_batch_matches_single_frames() -> None:
    p = _random_bodies(np.random.default_rng(3), 20)
    p[4, RIGHT_HAND] = np.nan
    q = solve_arms_batch(p, "minimal")
    for i in range(len(p)):
        single = solve_arms(p[i], "minimal")
        np.testing.assert_array_equal(np.stack([single[n] for n in ARM_BONES]), q[i])
    assert solve_arms_batch(p.reshape(4, 5, 6, 3)).shape == (4, 5, 4, 4)
    # Twist: a bent arm needs no history, so it solves the same alone.
    q = solve_arms_batch(p, "twist")
    bent = np.sin(np.radians(180.0 - elbow_angle(p)))[:, ::-1] >= STRAIGHT  # (n, 2): left, right
    for i in range(len(p)):
        single = solve_arms(p[i], "twist")
        for arm, (u, lo) in enumerate(((0, 1), (2, 3))):
            if bent[i, arm]:
                np.testing.assert_allclose(single[ARM_BONES[u]], q[i, u], atol=1e-12)
                np.testing.assert_allclose(single[ARM_BONES[lo]], q[i, lo], atol=1e-12)


def test_solver_state_carries_across_calls() -> None:
    p = _straightening(np.random.default_rng(5))
    whole = ArmSolver().solve(p)
    solver = ArmSolver()
    parts = np.concatenate([solver.solve(p[i:i + 7]) for i in range(0, len(p), 7)])
    np.testing.assert_allclose(parts, whole, atol=1e-12)
    solver.reset()
    np.testing.assert_allclose(solver.solve(p), whole, atol=1e-12)


def _hinge_angle(q_lower: np.ndarray, side: int) -> np.ndarray:
    return 2.0 * np.degrees(np.arctan2(q_lower[..., :3] @ HINGE_AXES[side], q_lower[..., 3]))


def test_forearm_turns_about_the_hinge_only() -> None:
    rng = np.random.default_rng(6)
    p = _random_bodies(rng, 400)
    angle = elbow_angle(p)[:, ::-1]  # left, right
    bent = np.sin(np.radians(180.0 - angle)) >= STRAIGHT
    q = solve_arms_batch(p, "twist")
    qm = solve_arms_batch(p, "minimal")
    off_minimal = []
    for side, lo in ((0, 1), (1, 3)):
        h = HINGE_AXES[side]
        sel = bent[:, side]
        # The forearm's local rotation axis is the hinge axis, and the turn is
        # the flexion, positive: the elbow bends the one way it can.
        ql = q[sel, lo]
        np.testing.assert_allclose(np.cross(ql[:, :3], h), 0.0, atol=1e-12)
        np.testing.assert_allclose(_hinge_angle(ql, side), 180.0 - angle[sel, side], atol=1e-9)
        np.testing.assert_allclose(hinge_rotation(ql, h), ql, atol=1e-12)
        # The upper arm carries the hinge onto the arm's plane normal b x c.
        d = segment_directions(p[sel])
        n = np.cross(d[:, 2 * side], d[:, 2 * side + 1])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        np.testing.assert_allclose(rotate(q[sel, 2 * side], h), n, atol=1e-12)
        # The minimal rotation's forearm turns about other axes: a hinge rig loses the bend.
        kept = hinge_rotation(qm[sel, lo], h)
        off_minimal.append(np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(kept * qm[sel, lo], axis=1)), 0, 1))))
    assert np.median(np.concatenate(off_minimal)) > 30.0


def _straightening(rng: np.random.Generator, n: int = 60, noise: float = 0.3) -> np.ndarray:
    """A left arm that bends forward, straightens, swings 40 degrees while straight, then bends forward again."""
    p = np.zeros((n, 6, 3))
    p[:, LEFT_SHOULDER], p[:, RIGHT_SHOULDER] = [50, 0, 0], [-50, 0, 0]
    s = np.linspace(0, 1, n)
    flex = np.radians(np.interp(s, [0, 0.3, 0.7, 1.0], [60, 0, 0, 60]))
    el = np.radians(np.interp(s, [0, 0.3, 0.7, 1.0], [0, 0, 40, 40]))
    u = np.stack([np.cos(el), np.sin(el), np.zeros(n)], 1)         # body frame, left arm out and raised
    fwd = np.array([0.0, 0.0, 1.0])
    p[:, LEFT_ELBOW] = p[:, LEFT_SHOULDER] + 75 * u
    p[:, LEFT_HAND] = p[:, LEFT_ELBOW] + 75 * (np.cos(flex)[:, None] * u + np.sin(flex)[:, None] * fwd)
    p[:, RIGHT_ELBOW], p[:, RIGHT_HAND] = [-125, 0, 0], [-125, 0, 75]
    p[:, [LEFT_ELBOW, LEFT_HAND]] += rng.normal(0, noise, (n, 2, 3))
    return p


def _step_degrees(q: np.ndarray) -> np.ndarray:
    """Angle between consecutive rotations (n, 4) -> (n - 1,) degrees."""
    dots = np.abs(np.sum(q[1:] * q[:-1], axis=1))
    return np.degrees(2 * np.arccos(np.clip(dots, 0, 1)))


def test_straight_arm_keeps_its_twist() -> None:
    # Through a straight arm with marker noise the upper arm's twist neither
    # flips nor jitters: each frame's upper-arm rotation is near the last.
    p = _straightening(np.random.default_rng(7))
    q = ArmSolver().solve(p)
    step = _step_degrees(q[:, 0])
    assert step.max() < 4.0, step.max()  # the swing itself is ~2 degrees a frame
    # The hinge stays forward-facing (the bend direction the arm had), and
    # the arm bends forward again about it at the end.
    hinge = rotate(q[:, 0], HINGE_AXES[0])
    clean = segment_directions(_straightening(np.random.default_rng(7), noise=0.0))[:, 0]
    want = np.cross(clean, [0, 0, 1])  # b x forward, Unity: the forward bend's hinge
    assert np.min(np.sum(hinge * want / np.linalg.norm(want, axis=1, keepdims=True), axis=1)) > 0.95
    assert _hinge_angle(q[-1, 1], 0) == pytest.approx(60.0, abs=2.0)
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-9)


def test_hinge_comes_round_gradually() -> None:
    # The arm straightens bent forward and bends again bent up (the twist
    # turned unseen while straight): the hinge comes round over frames, not
    # in one flip, and ends on the new plane.
    n = 40
    p = np.zeros((n, 6, 3))
    p[:, LEFT_SHOULDER], p[:, RIGHT_SHOULDER] = [50, 0, 0], [-50, 0, 0]
    flex = np.radians(np.concatenate([np.linspace(60, 0, n // 2), np.linspace(0, 60, n // 2)]))
    bend = np.where(np.arange(n)[:, None] < n // 2, [0.0, 0.0, 1.0], [0.0, 1.0, 0.0])
    p[:, LEFT_ELBOW] = [125, 0, 0]
    p[:, LEFT_HAND] = p[:, LEFT_ELBOW] + 75 * (np.cos(flex)[:, None] * [1, 0, 0] + np.sin(flex)[:, None] * bend)
    p[:, RIGHT_ELBOW], p[:, RIGHT_HAND] = [-125, 0, 0], [-200, 0, 0]
    q = ArmSolver().solve(p)
    step = _step_degrees(q[:, 0])
    assert step.max() < 45.0, step.max()
    assert abs(_hinge_angle(q[0, 1], 0) - 60.0) < 1e-9 and abs(_hinge_angle(q[-1, 1], 0) - 60.0) < 1e-9
    np.testing.assert_allclose(rotate(q[-1, 0], HINGE_AXES[0]), [0, 0, -1], atol=1e-9)  # up-bend hinge: Z x Y... (Unity)
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-9)


def test_shoulders_parenting() -> None:
    rng = np.random.default_rng(8)
    p = _random_bodies(rng, 50)
    rise = rng.uniform(-15, 30, (50, 2))
    p[:, LEFT_SHOULDER, 1] += rise[:, 0]
    p[:, RIGHT_SHOULDER, 1] += rise[:, 1]
    plain = solve_arms_batch(p)
    solver = ArmSolver(shoulders=True)
    assert solver.bones == ARM_BONES + SHOULDER_BONES
    q = solver.solve(p)
    s = q[:, 4:6]
    # Each shoulder raises about the torso's forward axis by atan2(rise, reach), outer end up.
    theta = np.clip(np.arctan2(rise, SHOULDER_REACH), *np.radians(SHOULDER_LIMITS))
    np.testing.assert_allclose(s[:, 0], np.column_stack([0 * theta[:, 0], 0 * theta[:, 0], -np.sin(theta[:, 0] / 2),
                                                         np.cos(theta[:, 0] / 2)]), atol=1e-12)
    np.testing.assert_allclose(s[:, 1, 2], np.sin(theta[:, 1] / 2), atol=1e-12)
    assert rotate(s[:, 0], [-1, 0, 0])[rise[:, 0] > 1, 1].min() > 0  # left outer end (-X) up
    assert rotate(s[:, 1], [1, 0, 0])[rise[:, 1] > 1, 1].min() > 0
    # UpperArm is local to its Shoulder: Shoulder * UpperArm is the unparented upper arm.
    for side, u in ((0, 0), (1, 2)):
        np.testing.assert_allclose(np.abs(np.sum(quaternion_multiply(s[:, side], q[:, u]) * plain[:, u], axis=1)),
                                   1.0, atol=1e-12)
        np.testing.assert_allclose(q[:, u + 1], plain[:, u + 1], atol=1e-12)  # LowerArm unchanged
    np.testing.assert_allclose(bone_directions(q), segment_directions(p), atol=1e-9)
    np.testing.assert_allclose(shoulder_rotations(POSE_TARGETS[0]), [[0, 0, 0, 1], [0, 0, 0, 1]], atol=1e-15)
    big = POSE_TARGETS[0].copy()
    big[LEFT_SHOULDER, 1] = 60.0  # atan2(60, 50) = 50 degrees: limited
    assert shoulder_rotations(big)[0, 2] == pytest.approx(-np.sin(np.radians(SHOULDER_LIMITS[1]) / 2))
    assert np.allclose(quaternion_conjugate(s[:, 0])[:, :3], -s[:, 0, :3])


def test_elbows_scenario_hands() -> None:
    # The simulator's elbows session, truth 3D: a hinge-only avatar with the
    # performer's lengths puts its hand where the performer's is with the
    # twist-correct bones, and misses with the minimal ones.
    from armcap.sim import Session
    s = Session("elbows", seed=0)
    start, end = s.motion_range
    p = s.truth.points3d[start:end]
    frame = torso_frame(p)
    errors = {}
    for method in METHODS:
        q = solve_arms_batch(p, method)
        e = []
        for side, (sh, el, ha), (u, lo) in ((0, (LEFT_SHOULDER, LEFT_ELBOW, LEFT_HAND), (0, 1)),
                                            (1, (RIGHT_SHOULDER, RIGHT_ELBOW, RIGHT_HAND), (2, 3))):
            lu = np.linalg.norm(p[:, el] - p[:, sh], axis=1).mean()
            lf = np.linalg.norm(p[:, ha] - p[:, el], axis=1).mean()
            want = vector_to_unity(np.einsum("nji,nj->ni", frame, p[:, ha] - p[:, sh]))
            lower = hinge_rotation(q[:, lo], HINGE_AXES[side])
            hand = lu * rotate(q[:, u], REST_DIRECTIONS[u]) + lf * rotate(quaternion_multiply(q[:, u], lower),
                                                                          REST_DIRECTIONS[u])
            e.append(np.linalg.norm(hand - want, axis=1) / (lu + lf))
        errors[method] = np.concatenate(e)
    assert np.median(errors["twist"]) < 0.01  # the issue asks <= 3%
    assert np.percentile(errors["twist"], 95) < 0.05
    assert np.percentile(errors["minimal"], 90) > 0.3


def test_unknown_method() -> None:
    with pytest.raises(SolveError):
        ArmSolver("shortest")
    with pytest.raises(SolveError):
        solve_arms_batch(np.zeros((1, 6, 3)), "nope")
    with pytest.raises(ValueError):
        ArmSolver().solve(np.zeros((2, 2, 6, 3)))


def test_shapes() -> None:
    with pytest.raises(ValueError):
        solve_arms(np.zeros((5, 3)))
    with pytest.raises(ValueError):
        solve_arms(np.zeros((2, 6, 3)))
    with pytest.raises(ValueError):
        solve_arms_batch(np.zeros((3, 6, 2)))
