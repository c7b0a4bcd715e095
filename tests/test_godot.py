"""The Godot 3 receiver (examples/godot) headless: a streamed session ends in the right arm directions.

A simulated session's true 3D markers are solved by armcap and streamed over
UDP, one bundle per frame whose ``/VMC/Ext/T`` is the frame's time, into
``godot3-server`` running ``examples/godot/headless.gd``. Godot parses the
OSC itself, applies the local rotations to its T-pose Skeleton (Unity ->
Godot conversion) and logs the arm segments' global directions per T. Those
must match armcap's own forward kinematics of what it sent, frame by frame.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder

from armcap.protocol.presets import PRESETS
from armcap.protocol.sender import VmcSender
from armcap.solve import ARM_BONES, bone_directions, segment_directions, solve_arms_batch

GODOT = shutil.which("godot3-server")
PROJECT = Path(__file__).resolve().parents[1] / "examples" / "godot"
FRAMES = 300  # 10 s of free motion at 30 fps, streamed in about 1.5 s

pytestmark = pytest.mark.skipif(GODOT is None, reason="godot3-server is not installed (apt-get install godot3-server; .ci/run does)")


def free_port() -> int:
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    return port


def junk_bundle() -> bytes:
    """A bone sent with doubles (must be ignored), an unknown address, then T = -1."""
    bundle = OscBundleBuilder(IMMEDIATELY)
    bone = OscMessageBuilder("/VMC/Ext/Bone/Pos")
    bone.add_arg("LeftUpperArm")
    for value in (0.0, 0.0, 0.0, 0.0, 0.0, 0.7071, 0.7071):
        bone.add_arg(value, "d")
    other = OscMessageBuilder("/VMC/Ext/Blend/Val")
    other.add_arg("Joy")
    other.add_arg(1.0, "f")
    stamp = OscMessageBuilder("/VMC/Ext/T")
    stamp.add_arg(-1.0, "f")
    for message in (bone, other, stamp):
        bundle.add_content(message.build())
    return bundle.build().dgram


def parse_log(text: str) -> dict[float, dict[str, np.ndarray]]:
    frames: dict[float, dict[str, np.ndarray]] = {}
    for line in text.splitlines():
        if not line.startswith("FRAME "):
            continue
        fields = line.split()
        t = float(fields[1])
        frames[t] = {fields[i]: np.array([float(v) for v in fields[i + 1:i + 4]]) for i in range(2, len(fields), 4)}
    return frames


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def test_godot_skeleton_follows_the_stream(tmp_path: Path) -> None:
    from armcap.sim import Session

    session = Session("slow", seed=2)
    start = session.motion_range[0]
    points = session.truth.points3d[start:start + FRAMES]
    quats = solve_arms_batch(points)  # (n, 4, 4): what armcap streams
    expected = bone_directions(quats)  # (n, 4, 3): where armcap says each segment points
    assert np.isfinite(quats).all()
    assert np.percentile(angle_deg(expected[:, 0::2], np.array([[-1.0, 0, 0], [1.0, 0, 0]])), 90) > 30  # arms move

    port = free_port()
    env = dict(os.environ, HOME=str(tmp_path))  # Godot writes its user data under HOME
    godot = subprocess.Popen(
        [GODOT, "--no-window", "--path", str(PROJECT), "-s", "res://headless.gd", "--",
         "--port", str(port), "--frames", str(FRAMES + 1), "--timeout", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    log: list[str] = []
    try:
        assert godot.stdout is not None
        for line in godot.stdout:
            log.append(line)
            if line.startswith("READY"):
                break
        else:
            pytest.fail("Godot exited before listening:\n" + "".join(log))
        preset = PRESETS["godot"]
        with VmcSender([("127.0.0.1", port)], root=preset.root, ok_form=preset.ok_form) as sender:
            sender.send_bytes(junk_bundle())
            for i in range(FRAMES):
                time.sleep(0.004)
                sender.send({name: quats[i, k] for k, name in enumerate(ARM_BONES)}, i / session.fps)
        rest, _ = godot.communicate(timeout=90)
        log.append(rest)
    finally:
        if godot.poll() is None:
            godot.kill()
            godot.wait()
    text = "".join(log)
    assert godot.returncode == 0, text
    assert f"DONE {FRAMES + 1}" in text, text[-2000:]
    frames = parse_log(text)

    # The junk bundle: doubles and unknown addresses ignored, so the arms are still at rest.
    junk = frames.pop(-1.0)
    np.testing.assert_allclose(junk["LeftUpperArm"], [-1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(junk["RightLowerArm"], [1.0, 0.0, 0.0], atol=1e-6)

    # Every frame arrived, each identified by its T.
    index = {int(round(t * session.fps)): dirs for t, dirs in frames.items()}
    assert all(abs(t * session.fps - round(t * session.fps)) < 1e-3 for t in frames)
    assert sorted(index) == list(range(FRAMES))
    got = np.array([[index[i][name] for name in ARM_BONES] for i in range(FRAMES)])  # (n, 4, 3)
    errors = angle_deg(got, expected)
    print(f"Godot vs armcap arm directions over {FRAMES} frames: median {np.median(errors):.5f} deg, "
          f"max {errors.max():.5f} deg")
    assert np.median(errors) <= 0.5
    assert errors.max() <= 0.5  # nothing flipped: float32 on the wire is all that differs
    # And the performer's own arm (the markers' segments in the torso frame) is where Godot's points.
    to_markers = angle_deg(got, segment_directions(points))
    print(f"Godot vs marker segment directions: median {np.median(to_markers):.5f} deg, max {to_markers.max():.5f} deg")
    assert np.median(to_markers) <= 0.5
