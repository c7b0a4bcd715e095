"""The avatar: the built-in humanoid posed by the arm bones, a GLB loaded back, the software view (offscreen)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

pytest.importorskip("pytestqt")

from armcap.calibration.poses import POSE_TARGETS  # noqa: E402
from armcap.protocol.bones import rest_position  # noqa: E402
from armcap.solve import solve_arms  # noqa: E402
from armcap.ui.avatar import Avatar, AvatarError  # noqa: E402
from armcap.ui.avatar_view import AvatarView  # noqa: E402


def _quat(axis, degrees):
    a = np.radians(degrees) / 2.0
    return np.append(np.asarray(axis, float) * np.sin(a), np.cos(a))


def _part(avatar, posed, name):
    return next(v for part, (v, _, _) in zip(avatar.parts, posed) if part.name == name)


def test_bones_move_the_arms_about_their_joints() -> None:
    avatar = Avatar.builtin()
    rest = avatar.pose({})
    hand = _part(avatar, rest, "left_hand").mean(axis=0)
    assert hand[0] < rest_position("LeftLowerArm")[0] < 0  # the left arm along Unity -X
    # LeftUpperArm turned 90 degrees about +Z: the left arm points straight up (the interface's pose 3).
    up = avatar.pose({"LeftUpperArm": _quat([0, 0, 1], -90)})
    shoulder = rest_position("LeftUpperArm")
    hand_up = _part(avatar, up, "left_hand").mean(axis=0)
    assert hand_up[1] > shoulder[1] + 0.4 and abs(hand_up[0] - shoulder[0]) < 0.05
    # The solved bones of pose 4 (elbows in): upper arms hang down, forearms point forward (Unity +Z).
    bones = solve_arms(POSE_TARGETS[3])
    posed = avatar.pose(bones)
    for side in ("left", "right"):
        elbow = _part(avatar, posed, f"{side}_upper_arm")
        hand = _part(avatar, posed, f"{side}_hand").mean(axis=0)
        lowest = elbow[np.argmin(elbow[:, 1])]
        assert lowest[1] < rest_position("LeftUpperArm")[1] - 0.3  # the upper arm hangs
        assert hand[2] > 0.25 and hand[1] < rest_position("LeftUpperArm")[1] - 0.2  # the hand is forward, low
    torso = _part(avatar, up, "torso")
    assert np.allclose(torso, _part(avatar, rest, "torso"))  # other parts stay put
    nan = avatar.pose({"LeftUpperArm": np.full(4, np.nan)})
    assert np.allclose(_part(avatar, nan, "left_hand"), _part(avatar, rest, "left_hand"))


def test_a_glb_humanoid_loads_and_splits_into_arm_parts(tmp_path) -> None:
    pieces = [trimesh.Trimesh(p.vertices, p.faces) for p in Avatar.builtin().parts]
    for x in (-0.1, 0.1):  # legs, so that it stands on the floor as a whole humanoid does
        leg = trimesh.creation.capsule(height=0.8, radius=0.06)
        leg.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
        pieces.append(leg.apply_translation([x, 0.46, 0.0]))
    glb = tmp_path / "me.glb"
    mesh = trimesh.util.concatenate(pieces)
    mesh.vertices[:, 0] *= -1  # Unity -> glTF (a model facing +Z)
    mesh.export(glb)
    avatar = Avatar.load(glb)
    assert {p.bone for p in avatar.parts} >= {None, "LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm"}
    left = next(p for p in avatar.parts if p.name == "left_forearm")
    assert left.vertices[left.faces].mean(axis=(0, 1))[0] < 0  # left is -X after loading
    with pytest.raises(AvatarError, match="does not exist"):
        Avatar.load(tmp_path / "missing.vrm")
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"not a model")
    with pytest.raises(AvatarError):
        Avatar.load(bad)


def test_view_draws_the_avatar_where_it_projects(qtbot) -> None:
    view = AvatarView()
    qtbot.addWidget(view)
    view.resize(400, 400)
    view.show()
    image = view.render(400, 400)
    background = view._draw_background(400, 400)
    for name in ("head", "torso", "left_hand", "right_forearm"):
        v = _part(view.avatar, view.avatar.pose({}), name)
        xy, _ = view.project(v.mean(axis=0, keepdims=True))
        x, y = int(xy[0, 0]), int(xy[0, 1])
        assert np.abs(image[y, x].astype(int) - background[y, x]).sum() > 60, name
    # the avatar faces the viewer: its right hand is drawn on the viewer's left
    r = view.project(_part(view.avatar, view.avatar.pose({}), "right_hand").mean(axis=0, keepdims=True))[0]
    l = view.project(_part(view.avatar, view.avatar.pose({}), "left_hand").mean(axis=0, keepdims=True))[0]
    assert r[0, 0] < l[0, 0]
    grabbed = view.grab().toImage()
    assert grabbed.width() == 400
