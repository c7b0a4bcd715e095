"""Sending VMC bundles over UDP from one socket to one or more receivers.

One socket for every destination and the whole session: the Godot XR VMC
tracker follows the latest new source address:port, so a sender that
changes source port would make it drop the stream (vmc-protocol-notes
sec. 3). The socket is non-blocking and errors are counted, never raised:
a receiver that is not running (ICMP port unreachable), a full send buffer
or an unreachable network must not stop the capture.

:class:`VmcSender` sends one bundle when told; :class:`VmcStream` wraps it
with a steady rate (the latest pose re-sent at ``rate`` per second, whatever
the camera's rate) or a keep-alive (the latest pose re-sent after
``keepalive`` seconds without a new one): VMagicMirror counts a source as
gone after 0.5 s of silence (vmc-protocol-notes sec. 5).
"""

from __future__ import annotations

import socket
import threading
import time as _time
from types import TracebackType
from typing import TYPE_CHECKING, Callable, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from .bones import STANDARD_OFFSETS, mirror_pose
from .encoding import VmcError, encode_frame, ok_values

if TYPE_CHECKING:
    from .presets import Preset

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
        ok_form: int = 1,
        mirror: bool = False,
    ) -> None:
        """Open the socket.

        Args:
            destinations: ``(host, port)`` pairs; host names are resolved here, once.
            offsets: rest position offsets sent with each bone (see :func:`encode_frame`).
            root: also send an identity ``/VMC/Ext/Root/Pos`` in every bundle.
            ok_form: ``/VMC/Ext/OK`` with 1, 3 or 4 arguments (:func:`ok_values`).
            mirror: send the mirror image of each pose (:func:`~armcap.protocol.bones.mirror_pose`).

        Raises:
            VmcError: on no destination, a bad port, a host that does not
                resolve, or a bad ``ok_form``.
        """
        ok_values(ok_form)  # raises on a bad form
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
        self.ok_form = ok_form
        self.mirror = mirror
        self.packets_sent = 0
        self.errors = 0
        self.last_error: str | None = None
        self._sock: socket.socket | None = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)  # never wait on a full buffer; we never receive

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._sock is None

    def send(
        self,
        bones: Mapping[str, npt.ArrayLike],
        time: float,
        *,
        tracking: bool = True,
        ok: int | tuple[int, ...] | None = None,
    ) -> int:
        """Encode one frame and send it to every destination.

        Args:
            bones: bone name -> local rotation ``(4,) float`` ``(x, y, z, w)``, Unity convention.
            time: the stream's time in seconds (``/VMC/Ext/T``).
            tracking: whether tracking is good now: the 4-argument OK's
                ``tracking_status`` (the 1- and 3-argument forms have none).
            ok: explicit ``/VMC/Ext/OK`` arguments instead of the ``ok_form``
                ones (an int is the 1-argument form's loaded value).

        Returns:
            The datagram's size in bytes (what each destination is sent).

        Raises:
            VmcError: on bad bones or time (see :func:`encode_frame`) or a closed sender.
        """
        if self.mirror:
            bones = mirror_pose(bones)
        if ok is None:
            ok = ok_values(self.ok_form, tracking=tracking)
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


class VmcStream:
    """A :class:`VmcSender` at a steady rate or with a keep-alive, from a thread.

    :meth:`send` has the sender's signature, so the pipeline can use either.
    With ``rate`` set, :meth:`send` only stores the pose; the thread sends
    the latest one every ``1/rate`` s with ``T`` = seconds since the stream
    started. With ``rate`` None, :meth:`send` sends at once with the caller's
    time, and the thread re-sends the latest pose when ``keepalive`` seconds
    pass without one (``T`` advanced by the time since).

    Args:
        sender: the socket and encoding options; closed with the stream.
        rate: bundles per second (0-1000), or None.
        keepalive: seconds, or None (no keep-alive; only with ``rate`` None).

    Raises:
        VmcError: on a bad rate or keep-alive.
    """

    def __init__(self, sender: VmcSender, *, rate: float | None = None, keepalive: float | None = 0.2,
                 clock: Callable[[], float] = _time.perf_counter) -> None:
        if rate is not None and not 0 < rate <= 1000:
            raise VmcError(f"VMC rate must be 0-1000 bundles per second, got {rate!r}")
        if keepalive is not None and not 0 < keepalive <= 10:
            raise VmcError(f"VMC keep-alive must be 0-10 s, got {keepalive!r}")
        self.sender = sender
        self.rate = rate
        self.keepalive = keepalive
        self.clock = clock
        self.resent = 0  # bundles the thread sent (rate ticks or keep-alives)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._pose: dict[str, np.ndarray] | None = None
        self._tracking = False
        self._start = clock()
        self._last_send = self._start  # clock() of the last datagram
        self._last_time = 0.0  # its T
        self._thread: threading.Thread | None = None
        if rate is not None or keepalive is not None:
            self._thread = threading.Thread(target=self._run, name="armcap-vmc", daemon=True)
            self._thread.start()

    @property
    def destinations(self) -> tuple[tuple[str, int], ...]:
        return self.sender.destinations

    @property
    def packets_sent(self) -> int:
        return self.sender.packets_sent

    @property
    def closed(self) -> bool:
        return self.sender.closed

    def send(self, bones: Mapping[str, npt.ArrayLike], time: float, *, tracking: bool = True) -> int:
        """Hand over the latest pose (and send it now unless a rate is set).

        Args:
            bones: bone name -> ``(4,) float`` quaternion, Unity convention.
            time: the caller's time in seconds (``T`` when sent now).
            tracking: whether tracking is good now (the 4-argument OK).

        Returns:
            The datagram's size in bytes, or 0 when only stored.

        Raises:
            VmcError: on bad bones or time, or a closed stream.
        """
        pose = {name: np.array(q, dtype=np.float64) for name, q in bones.items()}
        with self._lock:
            if self.sender.closed:
                raise VmcError("VMC sender is closed")
            if self.rate is not None:
                encode_frame(pose, 0.0, offsets=self.sender.offsets)  # refuse bad input in the caller's thread
                self._pose, self._tracking = pose, bool(tracking)
                return 0
            size = self.sender.send(pose, time, tracking=tracking)
            self._pose, self._tracking = pose, bool(tracking)
            self._last_send, self._last_time = self.clock(), float(time)
            return size

    def _run(self) -> None:
        period = 1.0 / self.rate if self.rate is not None else None
        next_tick = self._start
        while not self._stop.is_set():
            now = self.clock()
            if period is not None:
                next_tick += period
                if next_tick < now - period:  # fell behind (a stalled machine): do not burst
                    next_tick = now + period
            else:
                assert self.keepalive is not None
                # Nothing sent yet: nothing to keep alive (and no busy loop until the first pose).
                next_tick = (now if self._pose is None else self._last_send) + self.keepalive
            if self._stop.wait(max(next_tick - now, 0.0)):
                return
            with self._lock:
                if self._pose is None or self.sender.closed:
                    continue
                now = self.clock()
                if period is not None:
                    t = now - self._start
                elif now - self._last_send >= self.keepalive - 1e-4:  # type: ignore[operator]
                    t = self._last_time + (now - self._last_send)
                else:
                    continue  # a fresh pose came in meanwhile
                self.sender.send(self._pose, t, tracking=self._tracking)
                self._last_send, self._last_time = now, t
                self.resent += 1

    def close(self) -> None:
        """Stop the thread and close the socket; calling it again does nothing."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        with self._lock:
            self.sender.close()

    def __enter__(self) -> VmcStream:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def open_stream(
    destinations: Sequence[tuple[str, int]],
    preset: "Preset",
    offsets: Mapping[str, npt.ArrayLike] = STANDARD_OFFSETS,
) -> VmcStream:
    """A :class:`VmcStream` with a preset's settings.

    Args:
        destinations: ``(host, port)`` pairs.
        preset: root, OK form, mirror, rate and keep-alive.
        offsets: the avatar's rest offsets (:func:`~armcap.protocol.avatar.load_avatar`).

    Raises:
        VmcError: on a bad destination or setting.
    """
    sender = VmcSender(destinations, offsets=offsets, root=preset.root, ok_form=preset.ok_form, mirror=preset.mirror)
    try:
        return VmcStream(sender, rate=preset.rate, keepalive=preset.keepalive)
    except Exception:
        sender.close()
        raise
