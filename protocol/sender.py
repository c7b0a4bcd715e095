"""Sending VMC bundles over UDP from one socket to one or more receivers.

One socket for every destination and the whole session: the Godot XR VMC
tracker follows the latest new source address:port, so a sender that
changes source port would make it drop the stream (vmc-protocol-notes
sec. 3). The socket is non-blocking and errors are counted, never raised:
a receiver that is not running (ICMP port unreachable), a full send buffer
or an unreachable network must not stop the capture.
"""

from __future__ import annotations

import socket
from types import TracebackType
from typing import Mapping, Sequence

import numpy.typing as npt

from .bones import STANDARD_OFFSETS
from .encoding import VmcError, encode_frame

#: The marionette port most receivers listen on (EVMC4U, Warudo).
DEFAULT_PORT = 39539
DEFAULT_DESTINATION: tuple[str, int] = ("127.0.0.1", DEFAULT_PORT)


def _check_port(port: object, where: str) -> int:
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise VmcError(f"bad VMC destination {where}: port must be an integer 1-65535, got {port!r}")
    return port


def parse_destination(text: str) -> tuple[str, int]:
    """Parse ``"host:port"`` into ``(host, port)``.

    Args:
        text: an IPv4 address or host name, a colon, a port 1-65535
            (e.g. ``"127.0.0.1:39539"``, ``"localhost:39540"``).

    Raises:
        VmcError: when the text is not of that form.
    """
    raw = str(text).strip()
    host, sep, port_text = raw.rpartition(":")
    if not sep or not host or not port_text:
        raise VmcError(f"bad VMC destination {text!r}: expected HOST:PORT, e.g. 127.0.0.1:{DEFAULT_PORT}")
    if ":" in host or host.startswith("["):
        raise VmcError(f"bad VMC destination {text!r}: IPv6 is not supported, give an IPv4 address or host name")
    if not port_text.isdigit():
        raise VmcError(f"bad VMC destination {text!r}: port {port_text!r} is not a number")
    return host, _check_port(int(port_text), repr(text))


def _resolve(host: str, port: int) -> tuple[str, int]:
    """The IPv4 ``(address, port)`` of a destination, resolved once."""
    if not isinstance(host, str) or not host.strip():
        raise VmcError(f"bad VMC destination {host!r}:{port}: host must be a non-empty string")
    _check_port(port, f"{host}:{port!r}")
    try:
        info = socket.getaddrinfo(host.strip(), port, socket.AF_INET, socket.SOCK_DGRAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise VmcError(f"bad VMC destination {host}:{port}: cannot resolve host ({exc})") from None
    address = info[0][4]
    return str(address[0]), int(address[1])


class VmcSender:
    """A VMC stream to one or more UDP receivers, sent from one socket.

    Not thread-safe: call it from one thread. Counters: :attr:`packets_sent`
    (datagrams handed to the OS, per destination), :attr:`errors` (sends that
    failed), :attr:`last_error` (the last failure's message, or None).
    """

    def __init__(
        self,
        destinations: Sequence[tuple[str, int]] = (DEFAULT_DESTINATION,),
        *,
        offsets: Mapping[str, npt.ArrayLike] = STANDARD_OFFSETS,
        root: bool = False,
    ) -> None:
        """Open the socket.

        Args:
            destinations: ``(host, port)`` pairs; host names are resolved here, once.
            offsets: rest position offsets sent with each bone (see :func:`encode_frame`).
            root: also send an identity ``/VMC/Ext/Root/Pos`` in every bundle.

        Raises:
            VmcError: on no destination, a bad port, or a host that does not resolve.
        """
        if isinstance(destinations, (str, bytes)) or len(destinations) == 0:
            raise VmcError(f"VMC sender needs at least one (host, port) destination, got {destinations!r}")
        resolved = []
        for dest in destinations:
            try:
                host, port = dest
            except (TypeError, ValueError):
                raise VmcError(f"bad VMC destination {dest!r}: expected a (host, port) pair") from None
            resolved.append(_resolve(host, port))
        self.destinations: tuple[tuple[str, int], ...] = tuple(resolved)
        self.offsets = offsets
        self.root = root
        self.packets_sent = 0
        self.errors = 0
        self.last_error: str | None = None
        self._sock: socket.socket | None = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)  # never wait on a full buffer; we never receive

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._sock is None

    def send(self, bones: Mapping[str, npt.ArrayLike], time: float, *, ok: int = 1) -> int:
        """Encode one frame and send it to every destination.

        Args:
            bones: bone name -> local rotation ``(4,) float`` ``(x, y, z, w)``, Unity convention.
            time: the stream's time in seconds (``/VMC/Ext/T``).
            ok: the ``/VMC/Ext/OK`` loaded value (1 or 0).

        Returns:
            The datagram's size in bytes (what each destination is sent).

        Raises:
            VmcError: on bad bones or time (see :func:`encode_frame`) or a closed sender.
        """
        data = encode_frame(bones, time, offsets=self.offsets, ok=ok, root=self.root)
        self.send_bytes(data)
        return len(data)

    def send_bytes(self, data: bytes) -> int:
        """Send an already encoded datagram to every destination.

        Args:
            data: one OSC packet.

        Returns:
            How many destinations took it (failures are counted in :attr:`errors`).

        Raises:
            VmcError: when the sender is closed.
        """
        sock = self._sock
        if sock is None:
            raise VmcError("VMC sender is closed")
        delivered = 0
        for dest in self.destinations:
            try:
                sock.sendto(data, dest)
            except OSError as exc:  # ConnectionRefusedError, BlockingIOError, unreachable ...
                self.errors += 1
                self.last_error = f"{dest[0]}:{dest[1]}: {exc}"
            else:
                self.packets_sent += 1
                delivered += 1
        return delivered

    def close(self) -> None:
        """Close the socket; calling it again does nothing."""
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def __enter__(self) -> VmcSender:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        dests = ", ".join(f"{h}:{p}" for h, p in self.destinations)
        return f"VmcSender([{dests}], packets_sent={self.packets_sent}, errors={self.errors})"
