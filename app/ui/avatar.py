"""The avatar the preview moves: a built-in trimesh humanoid, or the user's GLB/VRM.

Qt-free. Everything is in Unity coordinates (metres, +X the avatar's right,
+Y up, +Z the way it faces), the T-pose rest of :mod:`armcap.protocol.bones`.
The solved bones are local rotations relative to the torso (interface page);
:meth:`Avatar.pose` applies them rigidly: the upper arm about the shoulder,
the forearm and hand about the elbow, which the upper arm has moved.

A loaded model is split into those rigid parts by where its vertices lie in
its T-pose (no skinning: trimesh does not read skins), so it must be a
humanoid standing in a T-pose.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import trimesh

from ..errors import ArmcapError
from ..protocol.bones import ARM_BONES, rest_position
from ..protocol.unity import quaternion_to_matrix
from ..types import FloatArray

#: Height of the standard humanoid (metres): loaded models are scaled to it.
STANDARD_HEIGHT = 1.65
#: Parts: name, the bone that moves it (None: the torso), colour (r, g, b).
SKIN, SHIRT, SLEEVE, HAIR = (236, 200, 170), (70, 110, 170), (95, 140, 200), (60, 45, 40)


class AvatarError(ArmcapError):
    """A model file that cannot be loaded as an avatar."""


@dataclass
class Part:
    """One rigid piece of the avatar.

    Attributes:
        name: e.g. ``"left_forearm"``.
        bone: the ARM_BONES name that moves it, or None for the torso and head.
        vertices : (n, 3) float, rest pose, Unity metres.
        faces : (m, 3) int.
        colour: sRGB.
    """

    name: str
    bone: str | None
    vertices: FloatArray
    faces: np.ndarray
    colour: tuple[int, int, int]


def _joint(bone: str) -> FloatArray:
    return rest_position(bone)


def _capsule(a: FloatArray, b: FloatArray, radius: float) -> trimesh.Trimesh:
    """A capsule from point a to point b (metres)."""
    d = b - a
    length = float(np.linalg.norm(d))
    mesh = trimesh.creation.capsule(height=max(length, 1e-3), radius=radius, count=[10, 6])
    mesh.apply_translation([0.0, 0.0, length / 2.0])  # the capsule runs along +Z from the origin
    z = d / max(length, 1e-9)
    mesh.apply_transform(trimesh.geometry.align_vectors([0.0, 0.0, 1.0], z))
    mesh.apply_translation(a)
    return mesh


def _part(name: str, bone: str | None, mesh: trimesh.Trimesh, colour: tuple[int, int, int]) -> Part:
    return Part(name, bone, np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64), colour)


class Avatar:
    """Rigid parts posed by the four arm bones.

    Args:
        parts: the pieces; arm pieces name their bone.
        source: where the model came from ("built-in" or a path).
    """

    def __init__(self, parts: list[Part], source: str = "built-in") -> None:
        if not parts:
            raise AvatarError("an avatar needs at least one part")
        self.parts = parts
        self.source = source
        self.pivots = {
            "LeftUpperArm": _joint("LeftUpperArm"), "LeftLowerArm": _joint("LeftLowerArm"),
            "RightUpperArm": _joint("RightUpperArm"), "RightLowerArm": _joint("RightLowerArm"),
        }

    @classmethod
    def builtin(cls) -> "Avatar":
        """The built-in humanoid: capsules for the bones, a sphere for the head."""
        hips, chest, neck, head = (rest_position(b) for b in ("Hips", "UpperChest", "Neck", "Head"))
        parts = [
            _part("torso", None, _capsule(hips + [0, 0.05, 0], neck - [0, 0.06, 0], 0.13), SHIRT),
            _part("neck", None, _capsule(neck - [0, 0.04, 0], head, 0.045), SKIN),
            _part("head", None, trimesh.creation.icosphere(subdivisions=1, radius=0.11).apply_translation(head + [0, 0.08, 0]), SKIN),
            _part("hair", None, trimesh.creation.icosphere(subdivisions=1, radius=0.115).apply_translation(head + [0, 0.11, -0.02]), HAIR),
        ]
        for side in ("Left", "Right"):
            shoulder, elbow, hand = (rest_position(f"{side}{b}") for b in ("UpperArm", "LowerArm", "Hand"))
            fingertip = hand + (hand - elbow) / np.linalg.norm(hand - elbow) * 0.12
            s = side.lower()
            parts.append(_part(f"{s}_shoulder", None, _capsule(chest + [0, 0.12, 0], shoulder, 0.07), SHIRT))
            parts.append(_part(f"{s}_upper_arm", f"{side}UpperArm", _capsule(shoulder, elbow, 0.055), SLEEVE))
            parts.append(_part(f"{s}_forearm", f"{side}LowerArm", _capsule(elbow, hand, 0.045), SKIN))
            parts.append(_part(f"{s}_hand", f"{side}LowerArm", _capsule(hand, fingertip, 0.05), SKIN))
        return cls(parts)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "Avatar":
        """A GLB, glTF or VRM humanoid in T-pose, split into rigid parts.

        A ``.vrm`` is taken as VRM 0 (facing glTF -Z), anything else as glTF
        facing +Z; it is scaled to :data:`STANDARD_HEIGHT`, feet at y = 0.

        Raises:
            AvatarError: a missing or unreadable file, or no triangles in it.
        """
        path = os.fspath(path)
        if not os.path.isfile(path):
            raise AvatarError(f"avatar model {path!r} does not exist")
        kind = "glb" if path.lower().endswith(".vrm") else None
        try:
            loaded = trimesh.load(path, file_type=kind, force="scene")
            mesh = loaded.to_geometry() if isinstance(loaded, trimesh.Scene) else loaded
        except Exception as exc:  # trimesh raises many kinds
            raise AvatarError(f"avatar model {path!r} cannot be read: {exc}") from None
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise AvatarError(f"avatar model {path!r} has no triangles")
        v = np.asarray(mesh.vertices, float)
        # glTF is right-handed: to Unity flip X (a model facing +Z), or Z (VRM 0 faces -Z).
        v = v * (np.array([1.0, 1.0, -1.0]) if kind == "glb" else np.array([-1.0, 1.0, 1.0]))
        lo, hi = v.min(axis=0), v.max(axis=0)
        scale = STANDARD_HEIGHT / max(hi[1] - lo[1], 1e-9)
        v = (v - [(lo[0] + hi[0]) / 2.0, lo[1], (lo[2] + hi[2]) / 2.0]) * scale
        colour = SHIRT
        try:
            colour = tuple(int(c) for c in np.asarray(mesh.visual.main_color)[:3])  # type: ignore[union-attr]
        except Exception:
            pass
        return cls(split_parts(v, np.asarray(mesh.faces, np.int64), colour), source=path)  # type: ignore[arg-type]

    def pose(self, bones: Mapping[str, FloatArray]) -> list[tuple[FloatArray, np.ndarray, tuple[int, int, int]]]:
        """Every part's vertices with the bones applied.

        Args:
            bones: ARM_BONES name -> (4,) quaternion ``(x, y, z, w)``, Unity
                convention, local (as streamed); missing or nan bones rest.

        Returns:
            one ``(vertices (n, 3), faces (m, 3), colour)`` per part.
        """
        rot = {}
        for name in ARM_BONES:
            q = np.asarray(bones.get(name, (0.0, 0.0, 0.0, 1.0)), float)
            rot[name] = quaternion_to_matrix(q) if q.shape == (4,) and np.isfinite(q).all() and np.linalg.norm(q) > 0 \
                else np.eye(3)
        out = []
        for part in self.parts:
            v = part.vertices
            if part.bone is not None:
                side = "Left" if part.bone.startswith("Left") else "Right"
                upper, lower = f"{side}UpperArm", f"{side}LowerArm"
                shoulder, elbow = self.pivots[upper], self.pivots[lower]
                r_u = rot[upper]
                if part.bone == upper:
                    v = (v - shoulder) @ r_u.T + shoulder
                else:
                    r_g = r_u @ rot[lower]
                    moved_elbow = r_u @ (elbow - shoulder) + shoulder
                    v = (v - elbow) @ r_g.T + moved_elbow
            out.append((v, part.faces, part.colour))
        return out


def split_parts(vertices: FloatArray, faces: np.ndarray, colour: tuple[int, int, int]) -> list[Part]:
    """Split a T-pose humanoid mesh into torso, upper arms and forearms by face centre.

    Args:
        vertices : (n, 3) float, Unity metres, the standard height, feet at 0.
        faces : (m, 3) int.
        colour: the colour of every part.
    """
    centre = vertices[faces].mean(axis=1)
    x, y = centre[:, 0], centre[:, 1]
    band = np.abs(y - rest_position("LeftUpperArm")[1]) < 0.15
    parts = []
    labels = np.zeros(len(faces), int)
    for sign, side in ((-1.0, "Left"), (1.0, "Right")):
        sx, ex = abs(rest_position(f"{side}UpperArm")[0]), abs(rest_position(f"{side}LowerArm")[0])
        out = sign * x
        labels[band & (out > sx + 0.02) & (out <= ex)] = 1 if side == "Left" else 3
        labels[band & (out > ex)] = 2 if side == "Left" else 4
    names = [("body", None), ("left_upper_arm", "LeftUpperArm"), ("left_forearm", "LeftLowerArm"),
             ("right_upper_arm", "RightUpperArm"), ("right_forearm", "RightLowerArm")]
    for k, (name, bone) in enumerate(names):
        sel = faces[labels == k]
        if len(sel):
            parts.append(Part(name, bone, vertices, sel, colour))
    return parts
