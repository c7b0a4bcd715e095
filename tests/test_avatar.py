"""Avatar bone offsets from real GLB/VRM files written here (JSON + BIN chunks)."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh

from armcap.errors import ArmcapError
from armcap.protocol.avatar import AvatarError, load_avatar, read_gltf_json, standard_avatar, write_glb
from armcap.protocol.bones import PARENTS, STANDARD_OFFSETS, rest_position

# A small avatar in *its own* terms: side = +1 toward its left, front = +1 toward
# where it faces; metres. Each entry: (bone, parent bone, (side, up, front)).
BODY = [
    ("Hips", None, (0.0, 0.90, 0.0)),
    ("Spine", "Hips", (0.0, 0.07, 0.0)),
    ("Chest", "Spine", (0.0, 0.10, 0.0)),
    ("UpperChest", "Chest", (0.0, 0.12, 0.0)),
    ("Neck", "UpperChest", (0.0, 0.12, 0.0)),
    ("Head", "Neck", (0.0, 0.08, 0.0)),
    ("LeftShoulder", "UpperChest", (0.04, 0.05, 0.01)),
    ("LeftUpperArm", "LeftShoulder", (0.08, 0.0, -0.005)),
    ("LeftLowerArm", "LeftUpperArm", (0.23, 0.0, 0.02)),
    ("LeftHand", "LeftLowerArm", (0.21, 0.0, 0.0)),
    ("RightShoulder", "UpperChest", (-0.04, 0.05, 0.01)),
    ("RightUpperArm", "RightShoulder", (-0.08, 0.0, -0.005)),
    ("RightLowerArm", "RightUpperArm", (-0.23, 0.0, 0.02)),
    ("RightHand", "RightLowerArm", (-0.21, 0.0, 0.0)),
]


def expected_unity(bone: str) -> np.ndarray:
    """Unity: +X = the avatar's right, +Z = its front."""
    side, up, front = next(v for b, _, v in BODY if b == bone)
    return np.array([-side, up, front])


def gltf_translation(side: float, up: float, front: float, faces: str) -> list[float]:
    """glTF is right-handed, +Y up. Facing -Z (VRM0) the avatar's left is -X; facing +Z (VRM1, glTF) it is +X."""
    if faces == "-z":
        return [-side, up, -front]
    return [side, up, front]


def triangle_buffer() -> tuple[bytes, dict]:
    """A BIN chunk with one triangle and the glTF entries that use it."""
    vertices = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype="<f4")
    blob = vertices.tobytes()
    parts = {
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(blob)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [0.1, 0.1, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
    }
    return blob, parts


def write_avatar(path: Path, kind: str, *, matrix_for: str | None = None, drop: tuple[str, ...] = ()) -> Path:
    """Write a humanoid GLB: kind 'vrm0', 'vrm1', 'gltf' (+Z facing, named nodes) or 'gltf-z'."""
    faces = "-z" if kind in ("vrm0", "gltf-z") else "+z"
    body = [b for b in BODY if b[0] not in drop]
    index = {name: i + 1 for i, (name, _, _) in enumerate(body)}  # node 0: the model root
    nodes: list[dict] = [{"name": "Root", "children": [index["Hips"]]}]
    for name, parent, value in body:
        node: dict = {"name": name if kind.startswith("gltf") else f"J_Bip_{name}"}
        t = gltf_translation(*value, faces=faces)
        if name == matrix_for:
            node["matrix"] = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1]
        else:
            node["translation"] = t
        children = [index[b] for b, p, _ in body if p == name]
        if children:
            node["children"] = children
        nodes.append(node)
    blob, parts = triangle_buffer()
    nodes[index["Hips"]]["mesh"] = 0
    doc: dict = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": nodes, **parts}
    camel = {name: name[0].lower() + name[1:] for name in index}
    if kind == "vrm0":
        doc["extensionsUsed"] = ["VRM"]
        doc["extensions"] = {"VRM": {"specVersion": "0.0", "humanoid": {"humanBones": [
            {"bone": camel[name], "node": i, "useDefaultValues": True} for name, i in index.items()]}}}
    elif kind == "vrm1":
        doc["extensionsUsed"] = ["VRMC_vrm"]
        doc["extensions"] = {"VRMC_vrm": {"specVersion": "1.0", "humanoid": {"humanBones": {
            camel[name]: {"node": i} for name, i in index.items()}}}}
    return write_glb(path, doc, blob)


@pytest.mark.parametrize("kind,convention", [("vrm0", "vrm0"), ("vrm1", "vrm1"), ("gltf", "gltf+z"), ("gltf-z", "gltf-z")])
def test_offsets_in_unity_frame(tmp_path: Path, kind: str, convention: str) -> None:
    path = write_avatar(tmp_path / f"avatar.{'vrm' if kind.startswith('vrm') else 'glb'}", kind)
    scene = trimesh.load(path, file_type="glb", force="scene")  # a real GLB: trimesh reads it
    assert len(scene.geometry) == 1
    avatar = load_avatar(path)
    assert avatar.convention == convention and avatar.fallback == []
    assert set(avatar.offsets) == set(PARENTS)
    for bone in PARENTS:
        np.testing.assert_allclose(avatar.offsets[bone], expected_unity(bone), atol=1e-12, err_msg=bone)
    # In Unity the avatar faces +Z with its left hand on -X, like the standard offsets.
    left, right = rest_position("LeftHand", avatar.offsets), rest_position("RightHand", avatar.offsets)
    assert left[0] < -0.5 < 0.5 < right[0]
    assert avatar.offsets["LeftLowerArm"][2] == pytest.approx(0.02)  # toward the avatar's front
    assert np.sign(left[0]) == np.sign(rest_position("LeftHand")[0])


def test_vrm0_negates_z_and_vrm1_negates_x(tmp_path: Path) -> None:
    raw0 = read_gltf_json(write_avatar(tmp_path / "a.vrm", "vrm0"))
    raw1 = read_gltf_json(write_avatar(tmp_path / "b.vrm", "vrm1"))
    i0 = next(h["node"] for h in raw0["extensions"]["VRM"]["humanoid"]["humanBones"] if h["bone"] == "leftLowerArm")
    i1 = raw1["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]["leftLowerArm"]["node"]
    t0, t1 = np.array(raw0["nodes"][i0]["translation"]), np.array(raw1["nodes"][i1]["translation"])
    np.testing.assert_allclose(load_avatar(tmp_path / "a.vrm").offsets["LeftLowerArm"], t0 * [1, 1, -1])
    np.testing.assert_allclose(load_avatar(tmp_path / "b.vrm").offsets["LeftLowerArm"], t1 * [-1, 1, 1])


def test_matrix_nodes_and_missing_bones_fall_back(tmp_path: Path) -> None:
    path = write_avatar(tmp_path / "m.vrm", "vrm0", matrix_for="LeftUpperArm", drop=("UpperChest", "LeftShoulder"))
    # Offsets are local translations: the orphaned children of the dropped bones still read right.
    avatar = load_avatar(path)
    np.testing.assert_allclose(avatar.offsets["LeftUpperArm"], expected_unity("LeftUpperArm"))
    assert sorted(avatar.fallback) == ["LeftShoulder", "UpperChest"]
    np.testing.assert_array_equal(avatar.offsets["UpperChest"], STANDARD_OFFSETS["UpperChest"])


def test_zero_offsets_are_never_sent(tmp_path: Path) -> None:
    path = write_avatar(tmp_path / "z.vrm", "vrm1")
    doc = read_gltf_json(path)
    node = doc["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]["rightLowerArm"]["node"]
    del doc["nodes"][node]["translation"]  # glTF default: (0, 0, 0)
    write_glb(path, doc)
    avatar = load_avatar(path)
    assert avatar.fallback == ["RightLowerArm"]
    assert all(np.linalg.norm(v) > 0.01 for k, v in avatar.offsets.items())


def test_gltf_json_file(tmp_path: Path) -> None:
    glb = write_avatar(tmp_path / "a.glb", "gltf")
    doc = read_gltf_json(glb)
    doc.pop("buffers"), doc.pop("bufferViews"), doc.pop("accessors"), doc.pop("meshes")
    for node in doc["nodes"]:
        node.pop("mesh", None)
    (tmp_path / "a.gltf").write_text(json.dumps(doc))
    a, b = load_avatar(glb), load_avatar(tmp_path / "a.gltf")
    for bone in PARENTS:
        np.testing.assert_array_equal(a.offsets[bone], b.offsets[bone])


def test_standard_avatar_is_a_copy() -> None:
    avatar = standard_avatar()
    avatar.offsets["LeftHand"][0] = 5.0
    assert STANDARD_OFFSETS["LeftHand"][0] == -0.25


def test_bad_files(tmp_path: Path) -> None:
    with pytest.raises(AvatarError, match="cannot read"):
        load_avatar(tmp_path / "missing.vrm")
    (tmp_path / "junk.vrm").write_bytes(b"\x00\x01junk")
    with pytest.raises(AvatarError, match="neither"):
        load_avatar(tmp_path / "junk.vrm")
    (tmp_path / "short.glb").write_bytes(b"glTF" + struct.pack("<I", 2))
    with pytest.raises(AvatarError, match="truncated"):
        load_avatar(tmp_path / "short.glb")
    v1 = write_glb(tmp_path / "v1.glb", {"asset": {"version": "1.0"}, "nodes": []})
    v1.write_bytes(v1.read_bytes()[:4] + struct.pack("<I", 1) + v1.read_bytes()[8:])
    with pytest.raises(AvatarError, match="version 1"):
        load_avatar(v1)
    with pytest.raises(AvatarError, match="no humanoid LeftUpperArm"):
        load_avatar(write_glb(tmp_path / "cube.glb", {"asset": {"version": "2.0"}, "nodes": [{"name": "Cube"}]}))
    bad = {"asset": {"version": "2.0"}, "nodes": [{}], "extensions": {"VRM": {"humanoid": {"humanBones": [{"bone": "hips"}]}}}}
    with pytest.raises(AvatarError, match="malformed VRM"):
        load_avatar(write_glb(tmp_path / "bad.vrm", bad))
    path = write_avatar(tmp_path / "t.vrm", "vrm1")
    doc = read_gltf_json(path)
    doc["nodes"][5]["translation"] = [1, 2]
    with pytest.raises(AvatarError, match="bad node transform"):
        load_avatar(write_glb(path, doc))
    assert issubclass(AvatarError, ArmcapError)
