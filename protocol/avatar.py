"""The rest bone offsets of the user's own avatar, read from a VRM or glTF file.

Receivers that apply ``Bone/Pos`` positions (EVMC4U and so VSeeFace by
default, the Godot XR VMC tracker) put the arm where those offsets say; the
avatar's own offsets keep its proportions (vmc-protocol-notes sec. 5, 6.3a;
SlimeVR reads them the same way, ``VRMReader.kt``).

What is read: the glTF JSON (the first chunk of a ``.glb``/``.vrm``, or a
``.gltf`` file), its humanoid bone map, and each humanoid node's local
``translation`` (or the translation column of its ``matrix``):

- VRM 0.x: ``extensions.VRM.humanoid.humanBones``, a list of
  ``{"bone": "leftUpperArm", "node": 12}``. The model faces -Z; UniVRM
  converts to Unity by negating z: ``(x, y, z) -> (x, y, -z)`` (notes sec. 4).
- VRM 1.0: ``extensions.VRMC_vrm.humanoid.humanBones``, a dict
  ``{"leftUpperArm": {"node": 12}}``. The model faces +Z (glTF's own
  convention), its left hand on +X; to Unity by negating x.
- A plain glTF: nodes named after the ``HumanBodyBones`` (any case). It is
  treated as facing +Z (glTF) unless its left hand sits on -X, which means it
  faces -Z like VRM 0.x.

In Unity's frame the avatar faces +Z with its right hand on +X, like
:data:`~armcap.protocol.bones.STANDARD_OFFSETS`.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armcap.errors import ArmcapError
from armcap.types import FloatArray

from .bones import HUMAN_BODY_BONES, PARENTS, STANDARD_OFFSETS

_GLB_MAGIC = b"glTF"
_JSON_CHUNK = 0x4E4F534A
#: An offset shorter than this (metres) counts as missing: never send zeros.
MIN_OFFSET = 1e-4

_BY_LOWER = {name.lower(): name for name in HUMAN_BODY_BONES}
#: VRM 1.0 names that differ from Unity's (thumbs; notes sec. 4).
_VRM1_NAMES = {
    f"{side}thumb{vrm}": f"{side.title()}Thumb{unity}"
    for side in ("left", "right")
    for vrm, unity in (("metacarpal", "Proximal"), ("proximal", "Intermediate"), ("distal", "Distal"))
}


class AvatarError(ArmcapError):
    """An avatar file that cannot be read or has no humanoid arm bones."""


@dataclass
class Avatar:
    """Rest offsets of a humanoid avatar in Unity's frame.

    Attributes:
        offsets: bone name -> local rest position ``(3,) float`` (Unity metres),
            for every bone of :data:`~armcap.protocol.bones.PARENTS`.
        source: where they came from (a file name or ``"standard"``).
        convention: ``"vrm0"``, ``"vrm1"``, ``"gltf+z"``, ``"gltf-z"`` or ``"standard"``.
        fallback: bones the file lacked (or had at zero), given the standard offsets.
    """

    offsets: dict[str, FloatArray]
    source: str = "standard"
    convention: str = "standard"
    fallback: list[str] = field(default_factory=list)


def standard_avatar() -> Avatar:
    """The standard adult humanoid (:data:`~armcap.protocol.bones.STANDARD_OFFSETS`)."""
    return Avatar({k: v.copy() for k, v in STANDARD_OFFSETS.items()})


def read_gltf_json(path: str | Path) -> dict[str, Any]:
    """The glTF JSON of a ``.glb``/``.vrm`` (binary glTF 2.0) or ``.gltf`` file.

    Raises:
        AvatarError: when the file is missing, truncated or not glTF.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise AvatarError(f"cannot read avatar {str(p)!r}: {exc.strerror or exc}") from None
    try:
        if data[:4] == _GLB_MAGIC:
            if len(data) < 20:
                raise AvatarError(f"avatar {str(p)!r} is truncated (a {len(data)}-byte GLB)")
            version, length = struct.unpack_from("<II", data, 4)
            chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
            if version != 2:
                raise AvatarError(f"avatar {str(p)!r} is glTF version {version}; only 2 is read")
            if chunk_type != _JSON_CHUNK or 20 + chunk_length > min(length, len(data)):
                raise AvatarError(f"avatar {str(p)!r} is not a valid GLB: no JSON chunk first")
            doc = json.loads(data[20:20 + chunk_length].decode("utf-8"))
        else:
            doc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise AvatarError(f"avatar {str(p)!r} is neither a GLB/VRM file nor glTF JSON") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("nodes"), list):
        raise AvatarError(f"avatar {str(p)!r} has no glTF nodes")
    return doc


def _unity_name(vrm_name: str) -> str | None:
    low = vrm_name.lower()
    return _VRM1_NAMES.get(low, _BY_LOWER.get(low))


def humanoid_nodes(doc: dict[str, Any]) -> tuple[dict[str, int], str]:
    """Unity bone name -> glTF node index, and the file's convention.

    Raises:
        AvatarError: on a malformed humanoid map.
    """
    ext = doc.get("extensions") or {}
    mapping: dict[str, int] = {}
    try:
        if "VRMC_vrm" in ext:
            for name, entry in ext["VRMC_vrm"]["humanoid"]["humanBones"].items():
                if (unity := _unity_name(name)) is not None:
                    mapping[unity] = int(entry["node"])
            return mapping, "vrm1"
        if "VRM" in ext:
            for entry in ext["VRM"]["humanoid"]["humanBones"]:
                if (unity := _BY_LOWER.get(str(entry["bone"]).lower())) is not None and int(entry["node"]) >= 0:
                    mapping[unity] = int(entry["node"])
            return mapping, "vrm0"
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise AvatarError(f"malformed VRM humanoid bone map ({type(exc).__name__}: {exc})") from None
    for i, node in enumerate(doc["nodes"]):
        unity = _BY_LOWER.get(str(node.get("name", "")).lower()) if isinstance(node, dict) else None
        if unity is not None and unity not in mapping:
            mapping[unity] = i
    return mapping, "gltf"


def _translation(node: dict[str, Any]) -> FloatArray:
    if "matrix" in node:
        m = np.asarray(node["matrix"], dtype=np.float64)
        if m.shape != (16,):
            raise ValueError(f"matrix has {m.size} numbers, not 16")
        return m[12:15].copy()  # column-major: the last column is the translation
    t = np.asarray(node.get("translation", (0.0, 0.0, 0.0)), dtype=np.float64)
    if t.shape != (3,):
        raise ValueError(f"translation has {t.size} numbers, not 3")
    return t


def _parents(doc: dict[str, Any]) -> dict[int, int]:
    parent: dict[int, int] = {}
    for i, node in enumerate(doc["nodes"]):
        for child in (node.get("children") or []) if isinstance(node, dict) else []:
            parent[int(child)] = i
    return parent


def _global_translation(doc: dict[str, Any], index: int, parent: dict[int, int]) -> FloatArray:
    total = np.zeros(3)
    seen = set()
    while index is not None and index not in seen:  # translations only: VRM bones have no rest rotation
        seen.add(index)
        total += _translation(doc["nodes"][index])
        index = parent.get(index)  # type: ignore[assignment]
    return total


def load_avatar(path: str | Path) -> Avatar:
    """The local rest offsets of a VRM 0.x, VRM 1.0 or humanoid glTF avatar.

    Bones of :data:`~armcap.protocol.bones.PARENTS` the file lacks, or that
    sit at their parent (offset under :data:`MIN_OFFSET`; Hips excepted), get
    the standard offset and are listed in :attr:`Avatar.fallback`.

    Raises:
        AvatarError: on an unreadable file or one without both upper and lower arms.
    """
    doc = read_gltf_json(path)
    mapping, convention = humanoid_nodes(doc)
    nodes = doc["nodes"]
    needed = ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm")
    missing = [b for b in needed if b not in mapping or not 0 <= mapping[b] < len(nodes)]
    if missing:
        raise AvatarError(f"avatar {str(path)!r} has no humanoid {', '.join(missing)} "
                          "(a VRM humanoid map or nodes named after Unity's HumanBodyBones)")
    try:
        raw = {b: _translation(nodes[i]) for b, i in mapping.items() if b in PARENTS and 0 <= i < len(nodes)}
        if convention == "gltf":
            left_x = _global_translation(doc, mapping["LeftLowerArm"], _parents(doc))[0]
            right_x = _global_translation(doc, mapping["RightLowerArm"], _parents(doc))[0]
            convention = "gltf+z" if left_x > right_x else "gltf-z"
    except (TypeError, ValueError) as exc:
        raise AvatarError(f"avatar {str(path)!r} has a bad node transform ({exc})") from None
    flip = np.array([1.0, 1.0, -1.0]) if convention in ("vrm0", "gltf-z") else np.array([-1.0, 1.0, 1.0])
    offsets: dict[str, FloatArray] = {}
    fallback: list[str] = []
    for bone in PARENTS:
        value = raw.get(bone)
        if value is None or not np.isfinite(value).all() or (bone != "Hips" and np.linalg.norm(value) < MIN_OFFSET):
            offsets[bone] = STANDARD_OFFSETS[bone].copy()
            fallback.append(bone)
        else:
            offsets[bone] = value * flip
    return Avatar(offsets, source=str(path), convention=convention, fallback=fallback)


def write_glb(path: str | Path, doc: dict[str, Any], binary: bytes = b"") -> Path:
    """Write a binary glTF 2.0 container: the JSON chunk, then a BIN chunk if any.

    Each chunk is padded to 4 bytes (JSON with spaces, BIN with zeros), as
    the glTF 2.0 GLB layout requires.

    Args:
        path: the ``.glb`` or ``.vrm`` to write.
        doc: the glTF JSON document.
        binary: the BIN chunk's bytes (the buffer 0 of a GLB), or none.
    """
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), _JSON_CHUNK) + text
    if binary:
        padded = binary + b"\x00" * (-len(binary) % 4)
        chunks += struct.pack("<II", len(padded), 0x004E4942) + padded  # "BIN\0"
    out = Path(path)
    out.write_bytes(_GLB_MAGIC + struct.pack("<II", 2, 12 + len(chunks)) + chunks)
    return out
