"""The bone names and the standard rest skeleton."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.protocol import unity
from armcap.protocol.bones import (
    ARM_BONES,
    BONE_INDEX,
    HUMAN_BODY_BONES,
    PARENTS,
    STANDARD_OFFSETS,
    mirror_name,
    mirror_pose,
    rest_position,
)


def test_human_body_bones_is_unity_enum_order() -> None:
    assert len(HUMAN_BODY_BONES) == 55 and len(set(HUMAN_BODY_BONES)) == 55
    # Spot checks against UnityEngine.HumanBodyBones values.
    expected = {"Hips": 0, "RightFoot": 6, "Spine": 7, "Head": 10, "LeftShoulder": 11,
                "LeftUpperArm": 13, "RightUpperArm": 14, "LeftLowerArm": 15, "RightLowerArm": 16,
                "LeftHand": 17, "RightHand": 18, "Jaw": 23, "LeftThumbProximal": 24,
                "LeftLittleDistal": 38, "RightThumbProximal": 39, "RightLittleDistal": 53,
                "UpperChest": 54}
    for name, value in expected.items():
        assert BONE_INDEX[name] == value, name
    assert "LastBone" not in HUMAN_BODY_BONES


def test_arm_bones() -> None:
    assert ARM_BONES == ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm")
    assert set(ARM_BONES) <= set(HUMAN_BODY_BONES)


@pytest.mark.parametrize("side,sign", [("Left", -1.0), ("Right", 1.0)])
def test_standard_arm_offsets_are_a_plausible_adult(side: str, sign: float) -> None:
    for bone, (lo, hi) in {"UpperArm": (0.09, 0.10), "LowerArm": (0.25, 0.28), "Hand": (0.24, 0.26)}.items():
        off = STANDARD_OFFSETS[side + bone]
        assert off.shape == (3,)
        assert lo <= sign * off[0] <= hi, bone
        assert off[1] == 0.0 and off[2] == 0.0, bone  # T-pose: the arm lies along X
    shoulder = STANDARD_OFFSETS[side + "Shoulder"]
    assert 0.02 <= sign * shoulder[0] <= 0.04
    assert 0.01 <= shoulder[1] <= 0.10
    assert PARENTS[side + "Shoulder"] == "UpperChest"


def test_left_and_right_mirror_and_nothing_is_zero() -> None:
    for name, off in STANDARD_OFFSETS.items():
        assert np.all(np.isfinite(off))
        assert np.linalg.norm(off) > 0.01, name  # zeros collapse EVMC4U/Godot arms
        if name.startswith("Left"):
            mirror = STANDARD_OFFSETS["Right" + name[4:]]
            np.testing.assert_array_equal(off * [-1, 1, 1], mirror)


def test_offsets_are_read_only() -> None:
    with pytest.raises(ValueError):
        STANDARD_OFFSETS["LeftUpperArm"][0] = 0.0


def test_rest_positions_form_a_t_pose() -> None:
    left_hand, right_hand = rest_position("LeftHand"), rest_position("RightHand")
    assert left_hand[0] < -0.6 and right_hand[0] > 0.6  # left on -X in Unity
    np.testing.assert_allclose(left_hand[1:], right_hand[1:])
    assert 1.2 < left_hand[1] < 1.6  # shoulder height of an adult standing
    # The body frame's +X is the performer's left: Unity -X.
    assert unity.vector_to_unity([1.0, 0.0, 0.0])[0] < 0
    with pytest.raises(KeyError):
        rest_position("LeftIndexProximal")


def test_mirror_name() -> None:
    assert mirror_name("LeftUpperArm") == "RightUpperArm" and mirror_name("RightHand") == "LeftHand"
    assert mirror_name("Spine") == "Spine" and mirror_name("LeftLittleDistal") == "RightLittleDistal"
    for name in HUMAN_BODY_BONES:
        assert mirror_name(name) in HUMAN_BODY_BONES and mirror_name(mirror_name(name)) == name


def test_mirror_pose_reflects_directions() -> None:
    rng = np.random.default_rng(3)
    q = rng.normal(size=(4, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    pose = dict(zip(ARM_BONES, q))
    mirrored = mirror_pose(pose)
    assert list(mirrored) == ["RightUpperArm", "RightLowerArm", "LeftUpperArm", "LeftLowerArm"]
    flip = np.array([-1.0, 1.0, 1.0])
    for name, quat in pose.items():
        rest = STANDARD_OFFSETS[name] / np.linalg.norm(STANDARD_OFFSETS[name])
        other_rest = STANDARD_OFFSETS[mirror_name(name)] / np.linalg.norm(STANDARD_OFFSETS[mirror_name(name)])
        np.testing.assert_allclose(other_rest, rest * flip)
        # The mirrored bone points where the mirror image of the original points.
        np.testing.assert_allclose(unity.rotate(mirrored[mirror_name(name)], other_rest),
                                   unity.rotate(quat, rest) * flip, atol=1e-12)
    down_left = {"LeftUpperArm": np.array([0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)])}  # +90 deg about Z: left arm down
    np.testing.assert_allclose(unity.rotate(mirror_pose(down_left)["RightUpperArm"], [1.0, 0.0, 0.0]), [0.0, -1.0, 0.0],
                               atol=1e-12)
