"""The real UDP stream against the VMC protocol, decoded by python-osc's own parser.

Every datagram is checked: one bundle, timetag Immediate, under 1500 bytes,
flat; only the addresses armcap sends; each message's type tags, argument
count and types (float32, int32, strings; never a double); Unity
``HumanBodyBones`` names; unit quaternions; the offsets of the avatar (never
zeros); ``/VMC/Ext/OK`` in the chosen form with the tracking status of the
pose it carries; exactly one ``/VMC/Ext/T``, last, increasing. For the
``armcap demo`` command (a subprocess, two receivers at once) and for every
preset and OK form through the sender in-process.
"""

from __future__ import annotations

import math
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pythonosc.parsing import osc_types
from pythonosc.osc_bundle import OscBundle
from pythonosc.osc_message import OscMessage
from pythonosc.osc_packet import OscPacket

from armcap.protocol.avatar import load_avatar
from armcap.protocol.bones import HUMAN_BODY_BONES, STANDARD_OFFSETS, mirror_pose
from armcap.protocol.encoding import MAX_BUNDLE_BYTES, OK_FORMS
from armcap.protocol.presets import PRESETS
from armcap.protocol.sender import open_stream
from test_avatar import write_avatar

ARM = ("LeftUpperArm", "LeftLowerArm", "RightUpperArm", "RightLowerArm")
TAGS = {"/VMC/Ext/Root/Pos": ",sfffffff", "/VMC/Ext/Bone/Pos": ",sfffffff", "/VMC/Ext/T": ",f"}
NEVER_SENT = {"Hips", "Spine", "Chest", "UpperChest", "Neck", "Head"}  # receivers would take them over


def type_tags(msg: OscMessage) -> str:
    """The message's type-tag string, read with python-osc's own OSC string reader."""
    _, index = osc_types.get_string(msg.dgram, 0)
    tags, _ = osc_types.get_string(msg.dgram, index)
    return tags


def check_datagram(data: bytes, *, ok_form: int, root: bool, offsets: dict) -> dict:
    """Assert every VMC rule on one datagram; return its T, OK and bones."""
    assert len(data) < MAX_BUNDLE_BYTES, len(data)
    assert OscBundle.dgram_is_bundle(data)
    assert struct.unpack(">Q", data[8:16])[0] == 1  # timetag Immediate
    packet = OscPacket(data)  # python-osc's parser: raises on anything malformed
    bundle = OscBundle(data)
    assert len(packet.messages) == bundle.num_contents
    messages = []
    for item in bundle:
        assert isinstance(item, OscMessage), "nested bundle"
        messages.append(item)
    addresses = [m.address for m in messages]
    assert addresses.count("/VMC/Ext/T") == 1 and addresses[-1] == "/VMC/Ext/T"
    assert addresses.count("/VMC/Ext/OK") == 1 and addresses[-2] == "/VMC/Ext/OK"
    assert addresses.count("/VMC/Ext/Root/Pos") == int(root)
    if root:
        assert addresses[0] == "/VMC/Ext/Root/Pos"
    bones: dict[str, np.ndarray] = {}
    for msg in messages:
        tags = type_tags(msg)
        assert set(tags[1:]) <= set("sfi"), tags  # never d, h, t ...
        assert len(tags) - 1 == len(msg.params)
        if msg.address == "/VMC/Ext/OK":
            assert tags == "," + "i" * ok_form
            assert all(type(v) is int for v in msg.params)
            ok = msg.params
            assert ok[0] == 1 and (ok_form == 1 or ok[1:3] == [3, 0]) and (ok_form < 4 or ok[3] in (0, 1))
            continue
        assert msg.address in TAGS, msg.address
        assert tags == TAGS[msg.address]
        if msg.address == "/VMC/Ext/T":
            assert type(msg.params[0]) is float and math.isfinite(msg.params[0])
            continue
        name, *values = msg.params
        assert all(type(v) is float for v in values)
        q = np.array(values[3:])
        assert abs(np.linalg.norm(q) - 1.0) < 1e-6
        if msg.address == "/VMC/Ext/Root/Pos":
            assert name == "root" and values == [0.0] * 6 + [1.0]
            continue
        assert name in HUMAN_BODY_BONES and name not in NEVER_SENT and name not in bones
        np.testing.assert_allclose(values[:3], offsets[name], atol=1e-6)
        assert np.linalg.norm(values[:3]) > 0.01  # never zeros
        bones[name] = q
    assert set(ARM) <= set(bones)
    return {"t": messages[-1].params[0], "ok": messages[-2].params, "bones": bones}


def receiver() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    return sock


def drain(sock: socket.socket, quiet: float = 0.3) -> list[tuple[bytes, tuple[str, int]]]:
    out = []
    sock.settimeout(quiet)
    try:
        while True:
            out.append(sock.recvfrom(65536))
    except socket.timeout:
        pass
    return out


def armcap(*args: object, timeout: float = 600.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "armcap", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def solved_poses() -> list[dict[str, np.ndarray]]:
    """Arm rotations solved from a simulated session's true 3D markers (free motion, every 10th frame)."""
    from armcap.sim import Session
    from armcap.solve import solve_arms_batch

    session = Session("slow", seed=1)
    q = solve_arms_batch(session.truth.points3d[session.motion_range[0]::10])
    return [{name: q[i, k] for k, name in enumerate(ARM)} for i in range(len(q))]


def test_demo_stream_to_two_receivers(tmp_path: Path) -> None:
    avatar = write_avatar(tmp_path / "me.vrm", "vrm0")
    a, b = receiver(), receiver()
    try:
        result = armcap("demo", "--no-gui", "--seconds", "2", "--preset", "evmc4u", "--ok-form", "4", "--root",
                        "--avatar", avatar, "--vmc", f"127.0.0.1:{a.getsockname()[1]}",
                        "--vmc", f"localhost:{b.getsockname()[1]}")
        assert result.returncode == 0, result.stderr
        got_a, got_b = drain(a), drain(b)
    finally:
        a.close(), b.close()
    assert [d for d, _ in got_a] == [d for d, _ in got_b]  # both receivers, the same stream
    assert len({src for _, src in got_a + got_b}) == 1  # one socket, one source port
    assert len(got_a) >= 60, len(got_a)  # 60 bundles/s for 2 s; allow a loaded machine
    offsets = load_avatar(avatar).offsets
    frames = [check_datagram(d, ok_form=4, root=True, offsets=offsets) for d, _ in got_a]
    times = [f["t"] for f in frames]
    assert all(t2 > t1 for t1, t2 in zip(times, times[1:]))
    assert np.median(np.diff(times)) == pytest.approx(1 / 60, abs=0.01)
    assert max(np.diff(times)) < 0.5  # VMagicMirror's disconnect time


@pytest.mark.parametrize("form", OK_FORMS)
@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_and_ok_form(name: str, form: int, solved_poses: list[dict[str, np.ndarray]]) -> None:
    preset = PRESETS[name].with_options(ok_form=form)
    sock = receiver()
    poses = solved_poses[:6]
    try:
        with open_stream([sock.getsockname()], preset) as stream:
            for i, pose in enumerate(poses):
                stream.send(pose, i / 30.0, tracking=i % 2 == 0)
                time.sleep(0.04)
        got = drain(sock, quiet=0.2)
    finally:
        sock.close()
    assert len(got) >= 3
    frames = [check_datagram(d, ok_form=form, root=preset.root, offsets=STANDARD_OFFSETS) for d, _ in got]
    times = [f["t"] for f in frames]
    assert all(t2 > t1 for t1, t2 in zip(times, times[1:]))
    seen = set()
    for frame in frames:  # which pose each bundle carries, and its tracking status
        index = next(i for i, p in enumerate(poses)
                     if all(np.allclose(frame["bones"][n], p[n], atol=1e-6) for n in ARM))
        seen.add(index)
        if form == 4:
            assert frame["ok"][3] == int(index % 2 == 0)
    assert 0 in seen and len(poses) - 1 in seen


def test_mirrored_stream_conforms(solved_poses: list[dict[str, np.ndarray]]) -> None:
    sock = receiver()
    preset = PRESETS["vseeface"].with_options(mirror=True, root=True, rate=None)
    try:
        with open_stream([sock.getsockname()], preset) as stream:
            for i, pose in enumerate(solved_poses[:5]):
                stream.send(pose, i / 30.0)
        got = drain(sock, quiet=0.2)
    finally:
        sock.close()
    frames = [check_datagram(d, ok_form=1, root=True, offsets=STANDARD_OFFSETS) for d, _ in got[:5]]
    for frame, pose in zip(frames, solved_poses):
        for name, q in mirror_pose(pose).items():
            np.testing.assert_allclose(frame["bones"][name], q, atol=1e-6)


@pytest.mark.parametrize("args,message", [
    (("--preset", "vsf"), "unknown VMC preset 'vsf'"),
    (("--ok-form", "2"), "1, 3 or 4"),
    (("--avatar", "/nonexistent/me.vrm"), "cannot read avatar"),
    (("--rate", "-3"), "not a positive number"),
    (("--vmc", "127.0.0.1:99999"), "bad VMC destination"),
])
def test_bad_sender_options_give_one_line(args: tuple[str, ...], message: str) -> None:
    result = armcap("demo", "--no-gui", "--seconds", "1", *args, timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armcap") and message in lines[0], result.stderr
