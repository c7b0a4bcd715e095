"""VmcSender over real UDP sockets on 127.0.0.1, read back by python-osc."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_bundle import OscBundle
from pythonosc.osc_server import ThreadingOSCUDPServer

from armcap.protocol.bones import ARM_BONES, STANDARD_OFFSETS
from armcap.protocol.encoding import VmcError, encode_frame
from armcap.protocol.bones import mirror_pose
from armcap.protocol.presets import get_preset
from armcap.protocol.sender import VmcSender, VmcStream, open_stream, parse_destination

TIMEOUT = 5.0


def arm_bones(seed: int = 1) -> dict[str, np.ndarray]:
    q = np.random.default_rng(seed).normal(size=(4, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return {name: q[i] for i, name in enumerate(ARM_BONES)}


@pytest.fixture
def receiver() -> Iterator[socket.socket]:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(TIMEOUT)
    yield sock
    sock.close()


def test_raw_receiver_gets_the_bundle(receiver: socket.socket) -> None:
    bones = arm_bones()
    port = receiver.getsockname()[1]
    with VmcSender([("127.0.0.1", port)]) as sender:
        size = sender.send(bones, 2.0)
        data, source = receiver.recvfrom(65536)
        assert size == len(data) and data == encode_frame(bones, 2.0)
        sender.send(bones, 2.5)
        _, source2 = receiver.recvfrom(65536)
        assert source2 == source  # one socket, one source port for the whole stream
        assert sender.packets_sent == 2 and sender.errors == 0
    assert sender.closed
    with pytest.raises(VmcError, match="closed"):
        sender.send(bones, 3.0)
    sender.close()  # twice is fine


def test_python_osc_dispatcher_handles_bone_messages() -> None:
    received: list[tuple[str, list[Any]]] = []
    times: list[float] = []
    done = threading.Event()

    def on_bone(address: str, *args: Any) -> None:
        received.append((address, list(args)))

    def on_time(address: str, *args: Any) -> None:
        times.extend(args)
        done.set()  # T is the last message of the bundle

    dispatcher = Dispatcher()
    dispatcher.map("/VMC/Ext/Bone/Pos", on_bone)
    dispatcher.map("/VMC/Ext/T", on_time)
    server = ThreadingOSCUDPServer(("127.0.0.1", 0), dispatcher)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    bones = arm_bones(7)
    try:
        with VmcSender([server.server_address]) as sender:
            sender.send(bones, 4.75)
            assert done.wait(TIMEOUT), "python-osc server got no /VMC/Ext/T"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(TIMEOUT)
    assert times == [4.75]
    assert [args[0] for _, args in received] == list(ARM_BONES)
    for address, args in received:
        assert address == "/VMC/Ext/Bone/Pos" and len(args) == 8
        name = args[0]
        np.testing.assert_allclose(args[1:4], STANDARD_OFFSETS[name], atol=1e-7)
        np.testing.assert_allclose(args[4:], bones[name], atol=1e-7)


def test_two_destinations_both_receive(receiver: socket.socket) -> None:
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other.bind(("127.0.0.1", 0))
    other.settimeout(TIMEOUT)
    try:
        dests = [receiver.getsockname(), ("localhost", other.getsockname()[1])]
        with VmcSender(dests) as sender:
            assert sender.destinations[1] == ("127.0.0.1", other.getsockname()[1])
            sender.send(arm_bones(), 1.0)
            a, b = receiver.recv(65536), other.recv(65536)
            assert a == b
            assert [m.address for m in OscBundle(a)][-1] == "/VMC/Ext/T"
            assert sender.packets_sent == 2
    finally:
        other.close()


def test_nobody_listening_does_not_raise() -> None:
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()  # now nobody listens on port: ICMP port unreachable comes back
    with VmcSender([("127.0.0.1", port)]) as sender:
        for i in range(20):
            assert sender.send(arm_bones(), i / 30.0) > 0
    assert sender.packets_sent + sender.errors == 20


def test_send_failures_are_counted_not_raised() -> None:
    # Broadcast without SO_BROADCAST: the kernel refuses every send with an OSError.
    with VmcSender([("255.255.255.255", 39539)]) as sender:
        sender.send(arm_bones(), 0.0)
        assert sender.send_bytes(b"#bundle\x00" + b"\x00" * 7 + b"\x01") == 0
    assert sender.errors == 2 and sender.packets_sent == 0
    assert sender.last_error is not None and "255.255.255.255:39539" in sender.last_error


def test_bad_bones_raise_before_sending(receiver: socket.socket) -> None:
    with VmcSender([receiver.getsockname()]) as sender:
        with pytest.raises(VmcError):
            sender.send({"LeftElbow": [0, 0, 0, 1]}, 0.0)
        assert sender.packets_sent == 0


@pytest.mark.parametrize("text,expected", [
    ("127.0.0.1:39539", ("127.0.0.1", 39539)),
    (" localhost:39540 ", ("localhost", 39540)),
    ("192.168.1.20:9000", ("192.168.1.20", 9000)),
])
def test_parse_destination(text: str, expected: tuple[str, int]) -> None:
    assert parse_destination(text) == expected


@pytest.mark.parametrize("text", ["127.0.0.1:70000", "nohost", "127.0.0.1:0", "127.0.0.1:", ":39539",
                                  "host:port", "127.0.0.1:-5", "[::1]:39539", ""])
def test_parse_destination_rejects(text: str) -> None:
    with pytest.raises(VmcError, match="bad VMC destination"):
        parse_destination(text)


@pytest.mark.parametrize("dests", [[], [("127.0.0.1", 0)], [("127.0.0.1", 70000)], [("", 39539)],
                                   [("127.0.0.1", "39539")], [("127.0.0.1",)], "127.0.0.1:39539",
                                   [("no such host.invalid", 39539)]])
def test_bad_destinations_raise(dests: Any) -> None:
    with pytest.raises(VmcError):
        VmcSender(dests)


def drain(sock: socket.socket, quiet: float = 0.3) -> list[tuple[float, bytes]]:
    """Every datagram until ``quiet`` seconds pass without one: (arrival time, bytes)."""
    out = []
    sock.settimeout(quiet)
    try:
        while True:
            data = sock.recv(65536)
            out.append((time.perf_counter(), data))
    except socket.timeout:
        pass
    return out


def ok_params(data: bytes) -> list[int]:
    return next(m.params for m in OscBundle(data) if m.address == "/VMC/Ext/OK")


@pytest.mark.parametrize("form", [1, 3, 4])
def test_ok_form_and_tracking_status(receiver: socket.socket, form: int) -> None:
    with VmcSender([receiver.getsockname()], ok_form=form, root=True) as sender:
        sender.send(arm_bones(), 0.0, tracking=True)
        sender.send(arm_bones(), 0.1, tracking=False)
        sender.send(arm_bones(), 0.2, ok=0)  # an explicit OK still wins
        good, bad, explicit = (receiver.recv(65536) for _ in range(3))
    expected = {1: ([1], [1]), 3: ([1, 3, 0], [1, 3, 0]), 4: ([1, 3, 0, 1], [1, 3, 0, 0])}[form]
    assert (ok_params(good), ok_params(bad)) == expected
    assert ok_params(explicit) == [0]
    assert [m.address for m in OscBundle(good)][0] == "/VMC/Ext/Root/Pos"
    with pytest.raises(VmcError, match="form"):
        VmcSender([receiver.getsockname()], ok_form=2)


def test_mirror_sends_the_mirror_image(receiver: socket.socket) -> None:
    bones = arm_bones(4)
    with VmcSender([receiver.getsockname()], mirror=True) as sender:
        sender.send(bones, 0.0)
        data = receiver.recv(65536)
    assert data == encode_frame(mirror_pose(bones), 0.0)
    got = {m.params[0]: m.params for m in OscBundle(data) if m.address == "/VMC/Ext/Bone/Pos"}
    np.testing.assert_allclose(got["RightUpperArm"][4:], bones["LeftUpperArm"] * [1, -1, -1, 1], atol=1e-7)
    np.testing.assert_allclose(got["RightUpperArm"][1:4], STANDARD_OFFSETS["RightUpperArm"], atol=1e-7)


def test_stream_at_a_steady_rate_resends_the_latest_pose(receiver: socket.socket) -> None:
    first, second = arm_bones(1), arm_bones(2)
    with VmcStream(VmcSender([receiver.getsockname()], ok_form=4), rate=50.0) as stream:
        time.sleep(0.1)
        assert stream.packets_sent == 0  # nothing until a pose is given
        assert stream.send(first, 123.0, tracking=True) == 0  # stored, sent by the thread
        time.sleep(0.4)
        stream.send(second, 124.0, tracking=False)
        time.sleep(0.4)
    got = drain(receiver)
    assert stream.closed and 20 <= len(got) <= 60, len(got)  # about 40 at 50 Hz over 0.8 s
    times = [next(m.params[0] for m in OscBundle(d) if m.address == "/VMC/Ext/T") for _, d in got]
    assert all(b > a for a, b in zip(times, times[1:]))  # the stream's own clock, not the caller's
    assert times[-1] < 2.0
    poses = [encode_frame(first, 0.0), encode_frame(second, 0.0)]
    kinds = []
    for _, data in got:
        end = data.index(b"/VMC/Ext/OK") - 4  # the bone messages, before OK's size prefix
        assert data[:end] in (poses[0][:end], poses[1][:end])
        kinds.append(0 if data[:end] == poses[0][:end] else 1)
        assert ok_params(data) == [1, 3, 0, 1 - kinds[-1]]  # tracking status of the pose it carries
    assert kinds == sorted(kinds) and kinds[0] == 0 and kinds[-1] == 1
    assert np.median(np.diff(times)) == pytest.approx(0.02, abs=0.01)  # T is the send time


def test_keepalive_while_the_pose_holds_still(receiver: socket.socket) -> None:
    with VmcStream(VmcSender([receiver.getsockname()]), keepalive=0.1) as stream:
        assert stream.send(arm_bones(), 10.0) > 0  # per frame: sent at once
        time.sleep(0.55)
    got = drain(receiver)
    assert 4 <= len(got) <= 7, len(got)  # the frame, then about every 0.1 s
    times = [next(m.params[0] for m in OscBundle(d) if m.address == "/VMC/Ext/T") for _, d in got]
    assert times[0] == 10.0 and all(b > a for a, b in zip(times, times[1:]))
    assert times[1] == pytest.approx(10.1, abs=0.05)
    assert max(np.diff(times)) < 0.3  # VMagicMirror drops a source after 0.5 s
    assert stream.resent == len(got) - 1


def test_keepalive_waits_quietly_before_the_first_pose(receiver: socket.socket) -> None:
    """Before anything was sent there is nothing to keep alive: no datagram, no busy loop."""
    with VmcStream(VmcSender([receiver.getsockname()]), keepalive=0.1):
        cpu = time.process_time()
        time.sleep(0.5)
        cpu = time.process_time() - cpu
    assert drain(receiver) == []
    assert cpu < 0.2, cpu  # a spinning thread takes the whole 0.5 s (and the GIL)


def test_stream_refuses_bad_input(receiver: socket.socket) -> None:
    for kwargs in ({"rate": 0.0}, {"rate": 5000.0}, {"keepalive": -1.0}):
        with pytest.raises(VmcError):
            VmcStream(VmcSender([receiver.getsockname()]), **kwargs)  # type: ignore[arg-type]
    with VmcStream(VmcSender([receiver.getsockname()]), rate=30.0) as stream:
        with pytest.raises(VmcError, match="unknown bone"):
            stream.send({"LeftElbow": [0, 0, 0, 1]}, 0.0)  # refused in the caller's thread
    with pytest.raises(VmcError, match="closed"):
        stream.send(arm_bones(), 0.0)
    stream.close()


def test_open_stream_from_a_preset(receiver: socket.socket) -> None:
    preset = get_preset("evmc4u").with_options(root=True, rate=100.0, mirror=True)
    offsets = {k: v * 2 for k, v in STANDARD_OFFSETS.items()}
    with open_stream([receiver.getsockname()], preset, offsets) as stream:
        stream.send(arm_bones(), 0.0)
        time.sleep(0.1)
    data = drain(receiver)[-1][1]
    msgs = list(OscBundle(data))
    assert msgs[0].address == "/VMC/Ext/Root/Pos" and ok_params(data) == [1, 3, 0, 1]
    bone = next(m for m in msgs if m.address == "/VMC/Ext/Bone/Pos")
    assert bone.params[0] == "RightUpperArm"  # mirrored: the left arm goes first as the right
    np.testing.assert_allclose(bone.params[1:4], 2 * STANDARD_OFFSETS["RightUpperArm"], atol=1e-6)
