"""The VMC bundle, parsed back with python-osc's own parser."""

from __future__ import annotations

import math
import struct
import timeit

import numpy as np
import pytest
from pythonosc.osc_bundle import OscBundle
from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message import OscMessage
from pythonosc.osc_message_builder import OscMessageBuilder

from armcap.errors import ArmcapError
from armcap.protocol import unity
from armcap.protocol.bones import ARM_BONES, HUMAN_BODY_BONES, STANDARD_OFFSETS
from armcap.protocol.encoding import MAX_BUNDLE_BYTES, OK_FORMS, VmcError, encode_frame, ok_element, ok_values, osc_message

EIGHT = ("LeftShoulder", "LeftUpperArm", "LeftLowerArm", "LeftHand",
         "RightShoulder", "RightUpperArm", "RightLowerArm", "RightHand")


def random_bones(names: tuple[str, ...] = EIGHT, seed: int = 0) -> dict[str, np.ndarray]:
    q = np.random.default_rng(seed).normal(size=(len(names), 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return {n: q[i] for i, n in enumerate(names)}


def messages(dgram: bytes) -> list[OscMessage]:
    bundle = OscBundle(dgram)
    out = []
    for item in bundle:
        assert isinstance(item, OscMessage)  # flat: no nested bundles
        out.append(item)
    return out


def type_tags(msg: OscMessage) -> bytes:
    """The raw type-tag string of a message, read from its datagram."""
    dgram = msg.dgram
    start = dgram.index(b",")
    return dgram[start:dgram.index(b"\x00", start)]


def test_bundle_layout_and_types() -> None:
    bones = random_bones()
    dgram = encode_frame(bones, 12.5, root=True)
    assert dgram[:8] == b"#bundle\x00"
    assert dgram[8:16] == b"\x00" * 7 + b"\x01"  # timetag Immediate
    assert OscBundle(dgram).timestamp == IMMEDIATELY
    assert len(dgram) < MAX_BUNDLE_BYTES == 1500
    msgs = messages(dgram)
    addresses = [m.address for m in msgs]
    assert addresses == ["/VMC/Ext/Root/Pos"] + ["/VMC/Ext/Bone/Pos"] * 8 + ["/VMC/Ext/OK", "/VMC/Ext/T"]
    root, *bone_msgs, ok, t = msgs
    assert type_tags(root) == b",sfffffff" and root.params == ["root", 0, 0, 0, 0, 0, 0, 1]
    assert type_tags(ok) == b",i" and ok.params == [1]
    assert type_tags(t) == b",f" and t.params == [12.5]
    for msg, name in zip(bone_msgs, EIGHT):
        assert type_tags(msg) == b",sfffffff"
        assert len(msg.params) == 8
        assert isinstance(msg.params[0], str) and all(isinstance(v, float) for v in msg.params[1:])
        assert msg.params[0] == name and msg.params[0] in HUMAN_BODY_BONES
        np.testing.assert_allclose(msg.params[1:4], STANDARD_OFFSETS[name], atol=1e-7)
        q = np.array(msg.params[4:])
        np.testing.assert_allclose(q, bones[name], atol=1e-7)
        assert abs(np.linalg.norm(q) - 1.0) < 1e-6


def test_no_root_by_default_and_exactly_one_time() -> None:
    msgs = messages(encode_frame(random_bones(ARM_BONES), 0.0))
    addresses = [m.address for m in msgs]
    assert "/VMC/Ext/Root/Pos" not in addresses
    assert addresses.count("/VMC/Ext/T") == 1 and addresses[-1] == "/VMC/Ext/T"
    assert addresses.count("/VMC/Ext/OK") == 1
    assert [m.params[0] for m in msgs if m.address == "/VMC/Ext/Bone/Pos"] == list(ARM_BONES)


def test_same_bytes_as_python_osc_builders() -> None:
    bones = {"LeftUpperArm": [0.0, 0.0, 0.0, 1.0], "RightUpperArm": [0.5, -0.5, 0.5, 0.5],
             "LeftLowerArm": np.array([0.0, -1.0, 0.0, 0.0]), "RightHand": [0.0, 0.0, -1.0, 0.0]}
    builder = OscBundleBuilder(IMMEDIATELY)
    root = OscMessageBuilder("/VMC/Ext/Root/Pos")
    for v in ["root", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]:
        root.add_arg(v)
    builder.add_content(root.build())
    for name, q in bones.items():
        msg = OscMessageBuilder("/VMC/Ext/Bone/Pos")
        msg.add_arg(name)
        for v in [*STANDARD_OFFSETS[name], *q]:
            msg.add_arg(float(v))  # python-osc types a Python float as 'f'
        builder.add_content(msg.build())
    for address, value in (("/VMC/Ext/OK", 0), ("/VMC/Ext/T", 3.25)):
        msg = OscMessageBuilder(address)
        msg.add_arg(value)
        builder.add_content(msg.build())
    assert encode_frame(bones, 3.25, ok=0, root=True) == builder.build().dgram


def test_osc_message_strings_padding() -> None:
    for text in ["", "a", "ab", "abc", "abcd", "Hüfte"]:
        raw = osc_message("/x", "s", text)
        assert len(raw) % 4 == 0
        assert OscMessage(raw).params == [text]


def test_near_unit_quaternion_is_normalised() -> None:
    q = np.array([0.0, 0.0, 0.7071, 0.7071]) * 1.005
    (msg,) = [m for m in messages(encode_frame({"LeftUpperArm": q}, 0.0)) if m.params[0] == "LeftUpperArm"]
    out = np.array(msg.params[4:])
    assert abs(np.linalg.norm(out) - 1.0) < 1e-6
    np.testing.assert_allclose(out, q / np.linalg.norm(q), atol=1e-7)


@pytest.mark.parametrize("q", [[0, 0, 0, 2.0], [0, 0, 0, 0], [0, 0, math.nan, 1], [math.inf, 0, 0, 1],
                               [0, 0, 1], [0, 0, 0, 1, 0], "abcd", 5.0])
def test_bad_quaternions_raise(q: object) -> None:
    with pytest.raises(VmcError, match="LeftLowerArm"):
        encode_frame({"LeftLowerArm": q}, 0.0)  # type: ignore[dict-item]


def test_unknown_bone_names_raise() -> None:
    with pytest.raises(VmcError, match="case-sensitive"):
        encode_frame({"leftupperarm": [0, 0, 0, 1]}, 0.0)
    with pytest.raises(VmcError, match="Elbow"):
        encode_frame({"Elbow": [0, 0, 0, 1]}, 0.0)
    with pytest.raises(VmcError):
        encode_frame({13: [0, 0, 0, 1]}, 0.0)  # type: ignore[dict-item]
    assert issubclass(VmcError, ArmcapError) and issubclass(VmcError, ValueError)


def test_offsets_are_checked_and_used() -> None:
    with pytest.raises(VmcError, match="no rest position"):
        encode_frame({"LeftIndexProximal": [0, 0, 0, 1]}, 0.0)
    with pytest.raises(VmcError, match="not finite"):
        encode_frame({"LeftHand": [0, 0, 0, 1]}, 0.0, offsets={"LeftHand": [math.nan, 0, 0]})
    with pytest.raises(VmcError, match="3 numbers"):
        encode_frame({"LeftHand": [0, 0, 0, 1]}, 0.0, offsets={"LeftHand": [1, 2]})
    msgs = messages(encode_frame({"LeftHand": [0, 0, 0, 1]}, 0.0, offsets={"LeftHand": (-0.125, 0.5, 0.25)}))
    assert msgs[0].params[1:4] == [-0.125, 0.5, 0.25]


def test_time_and_ok_are_checked() -> None:
    bones = random_bones(ARM_BONES)
    for bad in (math.nan, math.inf, "soon", None):
        with pytest.raises(VmcError, match="time"):
            encode_frame(bones, bad)  # type: ignore[arg-type]
    for bad_ok in (2, -1, 1.0, True, "1"):
        with pytest.raises(VmcError, match="OK"):
            encode_frame(bones, 0.0, ok=bad_ok)  # type: ignore[arg-type]
    assert messages(encode_frame(bones, 0.0, ok=np.int64(0)))[-2].params == [0]  # type: ignore[arg-type]


def test_ok_element_longer_forms() -> None:
    for values in ((1,), (1, 3, 0), (1, 3, 2, 1)):
        raw = ok_element(*values)
        size = struct.unpack(">i", raw[:4])[0]
        assert size == len(raw) - 4
        msg = OscMessage(raw[4:])
        assert msg.address == "/VMC/Ext/OK" and msg.params == list(values)
        assert type_tags(msg) == b"," + b"i" * len(values)
    for bad in ((), (1, 3), (1, 4, 0), (1, 3, 0, 1, 1)):
        with pytest.raises(VmcError):
            ok_element(*bad)


def test_too_many_bones_raise() -> None:
    everything = {name: [0.0, 0.0, 0.0, 1.0] for name in HUMAN_BODY_BONES}
    offsets = {name: (0.0, 0.1, 0.0) for name in HUMAN_BODY_BONES}
    with pytest.raises(VmcError, match="1500"):
        encode_frame(everything, 0.0, offsets=offsets)
    sixteen = dict(list(everything.items())[:16])
    assert len(encode_frame(sixteen, 0.0, offsets=offsets, root=True)) < MAX_BUNDLE_BYTES


def test_solver_style_rotation_round_trips() -> None:
    """A +90 deg Unity-Z rotation (left arm down, notes sec. 4) survives the wire."""
    q = unity.matrix_to_quaternion([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    msg = messages(encode_frame({"LeftUpperArm": q}, 0.0))[0]
    np.testing.assert_allclose(unity.rotate(msg.params[4:], [-1.0, 0.0, 0.0]), [0.0, -1.0, 0.0], atol=1e-6)


def test_encode_is_fast() -> None:
    bones = random_bones()
    n = 2000
    per_call = min(timeit.repeat(lambda: encode_frame(bones, 1.0), number=n, repeat=5)) / n
    assert per_call < 200e-6, f"{per_call * 1e6:.1f} us per 8-bone frame"


def test_ok_values_forms() -> None:
    assert OK_FORMS == (1, 3, 4)
    assert ok_values(1) == (1,) and ok_values(1, tracking=False) == (1,)
    assert ok_values(3) == (1, 3, 0)  # loaded, Calibrated, normal mode
    assert ok_values(4) == (1, 3, 0, 1) and ok_values(4, tracking=False) == (1, 3, 0, 0)
    assert ok_values(4, loaded=False, tracking=False) == (0, 3, 0, 0)
    for bad in (0, 2, 5, True, "4", None):
        with pytest.raises(VmcError, match="form"):
            ok_values(bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("form", OK_FORMS)
@pytest.mark.parametrize("tracking", [True, False])
def test_every_ok_form_encodes_as_int32(form: int, tracking: bool) -> None:
    values = ok_values(form, tracking=tracking)
    dgram = encode_frame(random_bones(ARM_BONES), 1.5, ok=values)
    ok = messages(dgram)[-2]
    assert ok.address == "/VMC/Ext/OK" and ok.params == list(values)
    assert type_tags(ok) == b"," + b"i" * form
    assert dgram == encode_frame(random_bones(ARM_BONES), 1.5, ok=tuple(int(v) for v in values))
    for bad in ((1, 1), (1, 3, 0, 1, 1)):
        with pytest.raises(VmcError, match="OK"):
            encode_frame(random_bones(ARM_BONES), 1.5, ok=bad)
