"""Humanoid bone names and the rest skeleton armcap sends positions from.

The VMC protocol names bones by Unity's ``HumanBodyBones`` enum, case
sensitive (EVMC4U parses them with ``Enum.TryParse``; unknown names are
ignored). ``Bone/Pos`` carries each bone's *local* pose: the position
relative to its parent humanoid bone and the rotation, identity at rest,
the rest pose being a T-pose (VRM0 rules).

Receivers that apply the positions (EVMC4U and so VSeeFace by default, the
Godot XR VMC tracker) collapse an arm sent with zero positions, so armcap
sends the rest offsets of a standard adult humanoid, :data:`STANDARD_OFFSETS`
(vmc-protocol-notes sec. 5 and 6.3). Receivers that ignore them
(VMagicMirror, VMC4B) use their own model's offsets anyway.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import numpy.typing as npt

from armcap.types import FloatArray

#: The 55 Unity ``HumanBodyBones`` names in enum order (``LastBone`` excluded).
HUMAN_BODY_BONES: tuple[str, ...] = (
    "Hips",
    "LeftUpperLeg", "RightUpperLeg",
    "LeftLowerLeg", "RightLowerLeg",
    "LeftFoot", "RightFoot",
    "Spine", "Chest", "Neck", "Head",
    "LeftShoulder", "RightShoulder",
    "LeftUpperArm", "RightUpperArm",
    "LeftLowerArm", "RightLowerArm",
    "LeftHand", "RightHand",
    "LeftToes", "RightToes",
    "LeftEye", "RightEye", "Jaw",
    "LeftThumbProximal", "LeftThumbIntermediate", "LeftThumbDistal",
    "LeftIndexProximal", "LeftIndexIntermediate", "LeftIndexDistal",
    "LeftMiddleProximal", "LeftMiddleIntermediate", "LeftMiddleDistal",
    "LeftRingProximal", "LeftRingIntermediate", "LeftRingDistal",
    "LeftLittleProximal", "LeftLittleIntermediate", "LeftLittleDistal",
    "RightThumbProximal", "RightThumbIntermediate", "RightThumbDistal",
    "RightIndexProximal", "RightIndexIntermediate", "RightIndexDistal",
    "RightMiddleProximal", "RightMiddleIntermediate", "RightMiddleDistal",
    "RightRingProximal", "RightRingIntermediate", "RightRingDistal",
    "RightLittleProximal", "RightLittleIntermediate", "RightLittleDistal",
    "UpperChest",
)

#: Enum value of each bone name.
BONE_INDEX: dict[str, int] = {name: i for i, name in enumerate(HUMAN_BODY_BONES)}

#: The bones armcap solves (interface page, motion file ``bones``).
ARM_BONES: tuple[str, ...] = ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm")

#: Parent humanoid bone of each upper-body bone (``None``: the model root).
#: Shoulder and UpperChest are optional in VRM0; a receiver whose model lacks
#: them parents the arm to the next bone up.
PARENTS: dict[str, str | None] = {
    "Hips": None,
    "Spine": "Hips",
    "Chest": "Spine",
    "UpperChest": "Chest",
    "Neck": "UpperChest",
    "Head": "Neck",
    "LeftShoulder": "UpperChest",
    "LeftUpperArm": "LeftShoulder",
    "LeftLowerArm": "LeftUpperArm",
    "LeftHand": "LeftLowerArm",
    "RightShoulder": "UpperChest",
    "RightUpperArm": "RightShoulder",
    "RightLowerArm": "RightUpperArm",
    "RightHand": "RightLowerArm",
}


def _offset(x: float, y: float, z: float) -> FloatArray:
    v = np.array([x, y, z], dtype=np.float64)
    v.setflags(write=False)  # shared by every caller: keep it constant
    return v


#: Local rest offsets ``(3,) float`` in Unity metres (+X right, +Y up, +Z
#: forward), each relative to its parent in :data:`PARENTS`, of a standard
#: adult humanoid (about 1.65 m, proportions of a typical VRoid/VRM0 model)
#: standing in T-pose. The left side is on -X, the right side on +X.
STANDARD_OFFSETS: dict[str, FloatArray] = {
    "Hips": _offset(0.0, 0.95, 0.0),
    "Spine": _offset(0.0, 0.06, 0.0),
    "Chest": _offset(0.0, 0.11, 0.0),
    "UpperChest": _offset(0.0, 0.11, 0.0),
    "Neck": _offset(0.0, 0.14, -0.01),
    "Head": _offset(0.0, 0.09, 0.0),
    "LeftShoulder": _offset(-0.03, 0.06, 0.0),
    "LeftUpperArm": _offset(-0.095, 0.0, 0.0),
    "LeftLowerArm": _offset(-0.26, 0.0, 0.0),
    "LeftHand": _offset(-0.25, 0.0, 0.0),
    "RightShoulder": _offset(0.03, 0.06, 0.0),
    "RightUpperArm": _offset(0.095, 0.0, 0.0),
    "RightLowerArm": _offset(0.26, 0.0, 0.0),
    "RightHand": _offset(0.25, 0.0, 0.0),
}

assert set(STANDARD_OFFSETS) == set(PARENTS) <= set(HUMAN_BODY_BONES)


def rest_position(name: str, offsets: dict[str, FloatArray] | None = None) -> FloatArray:
    """Model-space T-pose position ``(3,) float`` of a bone, summing offsets up to the root.

    Args:
        name: a bone of :data:`PARENTS`.
        offsets: local offsets per bone; :data:`STANDARD_OFFSETS` when None.

    Raises:
        KeyError: when ``name`` or one of its ancestors has no parent or offset entry.
    """
    table = STANDARD_OFFSETS if offsets is None else offsets
    total = np.zeros(3)
    bone: str | None = name
    while bone is not None:
        total = total + np.asarray(table[bone], dtype=np.float64)
        bone = PARENTS[bone]
    return total


def mirror_name(name: str) -> str:
    """The bone on the other side: ``LeftUpperArm`` <-> ``RightUpperArm``; others unchanged."""
    if name.startswith("Left"):
        return "Right" + name[4:]
    if name.startswith("Right"):
        return "Left" + name[5:]
    return name


def mirror_pose(bones: Mapping[str, npt.ArrayLike]) -> dict[str, FloatArray]:
    """A pose seen in a mirror: left and right bones swapped, each rotation reflected.

    The reflection is through the avatar's median plane (Unity ``x = 0``):
    a rotation ``R`` becomes ``M R M`` with ``M = diag(-1, 1, 1)``, i.e. the
    quaternion ``(x, y, z, w)`` becomes ``(x, -y, -z, w)``. The protocol has
    no mirror flag, so mirroring is the sender's job (notes sec. 4).

    Args:
        bones: bone name -> ``(4,) float`` quaternion ``(x, y, z, w)``.

    Returns:
        The mirrored pose, a new dict in the same order of (swapped) names.
    """
    flip = np.array([1.0, -1.0, -1.0, 1.0])
    return {mirror_name(name): np.asarray(q, dtype=np.float64) * flip for name, q in bones.items()}
