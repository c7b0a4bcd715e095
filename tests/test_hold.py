"""Hold then ease to rest: timing, no snaps, ease back in, state across calls, the rest pose."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.hold import REST_POSE, HoldError, PoseHold, slerp, smoothstep
from armcap.solve import ARM_BONES, HINGE_AXES, bone_directions

DT = 1.0 / 30.0


def _angle(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """Angle (degrees) between unit quaternions (..., 4)."""
    return np.degrees(2 * np.arccos(np.clip(np.abs(np.sum(q0 * q1, axis=-1)), 0, 1)))


def _about_z(deg: float) -> np.ndarray:
    return np.array([0, 0, np.sin(np.radians(deg) / 2), np.cos(np.radians(deg) / 2)])


def _session(n: int, lost: slice) -> tuple[np.ndarray, np.ndarray]:
    """One bone turning slowly about Z, lost over ``lost``; times at 30 fps."""
    t = np.arange(n) * DT
    q = np.stack([_about_z(-40 + 10 * ti) for ti in t])[:, None, :]
    q[lost] = np.nan
    return t, q


def test_good_frames_pass_through() -> None:
    t, q = _session(40, slice(0, 0))
    hold = PoseHold(["LeftUpperArm"], back=0.0)
    np.testing.assert_allclose(hold.apply(t, q), q, atol=1e-15)


def test_hold_then_ease_to_rest() -> None:
    t, q = _session(200, slice(30, 200))
    hold = PoseHold(["LeftUpperArm"], hold=1.0, ease=2.0, back=0.0)
    out = hold.apply(t, q)[:, 0]
    last = q[29, 0]
    rest = REST_POSE["LeftUpperArm"]
    since = t - t[29]
    held = (since > 0) & (since <= 1.0 + 1e-9)
    np.testing.assert_allclose(out[held], np.broadcast_to(last, out[held].shape), atol=1e-12)
    # Halfway through the ease (1 s after the hold), half the way round (smoothstep(0.5) = 0.5).
    mid = int(np.argmin(np.abs(since - 2.0)))
    assert _angle(out[mid], last) == pytest.approx(_angle(last, rest) / 2, abs=1e-6)
    done = since >= 3.0 - 1e-9
    np.testing.assert_allclose(np.abs(np.sum(out[done] * rest, axis=1)), 1.0, atol=1e-12)
    # Never a snap: the largest step is the smoothstep's peak speed (1.5x the mean) and no more.
    step = _angle(out[1:], out[:-1])
    assert step.max() <= 1.5 * _angle(last, rest) * DT / 2.0 + 1e-6
    assert np.all(np.diff(_angle(out[held.argmax():], rest)) <= 1e-9)  # monotone toward rest


def test_ease_back_in_when_found_again() -> None:
    t, q = _session(150, slice(30, 90))  # lost 2 s: held 1 s, then half eased
    hold = PoseHold(["LeftUpperArm"], hold=1.0, ease=2.0, back=0.5)
    out = hold.apply(t, q)[:, 0]
    # The first frame back is the smoothstep's zero-speed start: almost what was shown.
    assert _angle(out[90], out[89]) < 0.5
    assert _angle(out[89], q[90, 0]) > 10.0  # the live pose was far
    # After 0.5 s it shows the live pose exactly.
    np.testing.assert_allclose(out[90 + 15:], q[90 + 15:, 0], atol=1e-12)
    step = _angle(out[1:], out[:-1])
    live_step = 10.0 * DT
    assert step.max() < 1.5 * (_angle(out[89], q[90, 0]) * DT / 0.5) + live_step + 1e-6


def test_lost_again_while_easing_in_holds_what_it_showed() -> None:
    t, q = _session(100, slice(30, 60))
    q[65:] = np.nan  # found for 5 frames, lost again
    hold = PoseHold(["LeftUpperArm"], hold=1.0, ease=1.0, back=0.5)
    out = hold.apply(t, q)[:, 0]
    np.testing.assert_allclose(out[65:65 + 30], np.broadcast_to(out[64], (30, 4)), atol=1e-12)
    assert _angle(out[1:], out[:-1]).max() < 3.0


def test_never_solved_shows_rest_and_bones_are_independent() -> None:
    t = np.arange(10) * DT
    q = np.full((10, 2, 4), np.nan)
    q[:, 1] = _about_z(30)
    hold = PoseHold(["LeftLowerArm", "RightUpperArm"], back=0.0)
    out = hold.apply(t, q)
    np.testing.assert_allclose(out[:, 0], np.broadcast_to(REST_POSE["LeftLowerArm"], (10, 4)))
    np.testing.assert_allclose(out[:, 1], q[:, 1])
    # A bone's first solve shows at once (the session's T-pose), also with back > 0.
    out = PoseHold(["RightUpperArm"]).apply(t, q[:, 1:])
    np.testing.assert_allclose(out[:, 0], q[:, 1], atol=1e-12)


def test_chunks_equal_one_call() -> None:
    t, q = _session(120, slice(20, 70))
    whole = PoseHold(["LeftUpperArm"]).apply(t, q)
    hold = PoseHold(["LeftUpperArm"])
    parts = np.concatenate([hold.apply(t[i:i + 32], q[i:i + 32]) for i in range(0, 120, 32)])
    np.testing.assert_allclose(parts, whole, atol=1e-15)
    with pytest.raises(ValueError):
        hold.apply(t[:3], q[:3])  # time went back
    hold.reset()
    np.testing.assert_allclose(hold.apply(t, q), whole, atol=1e-15)


def test_rest_pose_is_arms_hanging() -> None:
    q = np.stack([REST_POSE[name] for name in ARM_BONES])
    d = bone_directions(q)  # left upper, left fore, right upper, right fore (Unity)
    assert d[0, 1] < -0.98 and d[2, 1] < -0.98  # upper arms hang 80 degrees down
    assert d[0, 0] < 0 < d[2, 0]  # a little out to each side
    assert d[1, 2] > 0.2 and d[3, 2] > 0.2  # forearms bent forward
    for side, name in enumerate(("LeftLowerArm", "RightLowerArm")):  # about the hinge
        np.testing.assert_allclose(np.cross(REST_POSE[name][:3], HINGE_AXES[side]), 0.0, atol=1e-15)


def test_slerp_and_smoothstep() -> None:
    a, b = _about_z(0), _about_z(90)
    np.testing.assert_allclose(slerp(a, b, 0.5), _about_z(45), atol=1e-12)
    np.testing.assert_allclose(slerp(a, -b, 0.25), _about_z(22.5), atol=1e-12)  # the shorter way round
    np.testing.assert_allclose(slerp(a, a, 0.3), a)
    np.testing.assert_allclose(smoothstep([-1, 0, 0.5, 1, 2]), [0, 0, 0.5, 1, 1])


def test_bad_settings_and_shapes() -> None:
    with pytest.raises(HoldError):
        PoseHold(["LeftUpperArm"], hold=-1)
    with pytest.raises(HoldError):
        PoseHold(["LeftUpperArm"], ease=float("nan"))
    with pytest.raises(HoldError):
        PoseHold(["LeftFoot"])
    hold = PoseHold(["LeftUpperArm"])
    with pytest.raises(ValueError):
        hold.apply(np.zeros(3), np.zeros((3, 2, 4)))
    with pytest.raises(ValueError):
        hold.apply(np.array([0.0, 0.0]), np.zeros((2, 1, 4)))
