"""VmcSender over real UDP sockets on 127.0.0.1, read back by python-osc."""

from __future__ import annotations

import socket
import threading
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_bundle import OscBundle
from pythonosc.osc_server import ThreadingOSCUDPServer

from armcap.protocol.bones import ARM_BONES, STANDARD_OFFSETS
from armcap.protocol.encoding import VmcError, encode_frame
from armcap.protocol.sender import VmcSender, parse_destination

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
