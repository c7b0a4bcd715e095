"""Live capture from two webcams: one reader thread per camera, frames paired by capture time.

Each camera (or a video file standing in for one, paced at its frame rate)
is read by its own thread: ``grab()``, a ``time.monotonic()`` stamp, then
``retrieve()``. A :class:`FramePairer` matches the two streams: two frames
pair when their stamps are within half a frame period of each other; a frame
left with no partner is counted *unpaired* and dropped; a pair overwritten
before :meth:`LivePair.read` took it is counted *dropped* (both its frames).

A camera whose read fails is reported in :meth:`LivePair.status` and opened
again in the background (after 0.25 s, then 0.5 s, then every ``retry`` s)
until it comes back; nothing has to be restarted. While a camera is gone,
:meth:`LivePair.read` waits up to its timeout for it and then raises
:class:`CameraLost`, which a caller catches to show the state and retry.

:class:`LivePair` is a :class:`armcap.sources.FrameSource`.
"""

from __future__ import annotations

import contextlib
import enum
import os
import signal
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Iterator, Sequence

import cv2

from .sources import SourceError
from .types import Image

#: What a profile or the command line names a camera by: an index, a video file, or "sim".
CameraSpec = int | str


class LiveError(SourceError):
    """No frame pair came within :meth:`LivePair.read`'s timeout; capture goes on, read again."""


class CameraLost(LiveError):
    """A camera stopped delivering; it is being reopened in the background.

    Attributes:
        camera: the slot of the lost camera (0 = left, 1 = right).
        status: its :class:`CameraStatus` when the error was raised.
    """

    def __init__(self, message: str, camera: int, status: "CameraStatus") -> None:
        super().__init__(message)
        self.camera = camera
        self.status = status


@dataclass(frozen=True)
class CameraConfig:
    """How to open one camera.

    Attributes:
        source: a camera index (``0``), a video file path, or ``"sim"`` (the
            simulator; not opened by this module: use
            :class:`armcap.sources.SimulatorSource`).
        width, height: the resolution to ask for (None: the camera's own).
        fps: the frame rate to ask for (None: the camera's own). A video file
            is paced at this rate, or at its own when None.
        mjpg: ask for MJPG (lets USB 2 cameras give 30 fps at 720p and more).
        backend: an OpenCV ``cv2.CAP_*`` backend for camera indices.
    """

    source: CameraSpec = 0
    width: int | None = 640
    height: int | None = 480
    fps: float | None = 30.0
    mjpg: bool = True
    backend: int = cv2.CAP_ANY

    def __post_init__(self) -> None:
        if isinstance(self.source, bool) or not isinstance(self.source, (int, str)):
            raise ValueError(f"camera source must be an index, a path or 'sim', got {self.source!r}")
        if isinstance(self.source, int) and self.source < 0:
            raise ValueError(f"camera index must be 0 or more, got {self.source}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value <= 0):
                raise ValueError(f"camera {name} must be a positive whole number or None, got {value!r}")
        if self.fps is not None and not (0 < float(self.fps) < 1000):
            raise ValueError(f"camera fps must be a positive number or None, got {self.fps!r}")

    @property
    def is_file(self) -> bool:
        """True for a video file standing in for a camera."""
        return isinstance(self.source, str) and self.source != "sim"

    @property
    def is_simulator(self) -> bool:
        return self.source == "sim"

    def describe(self) -> str:
        """``"camera 0"`` or ``"video 'left.mp4'"``, as messages name it."""
        return f"camera {self.source}" if isinstance(self.source, int) else f"video {os.fspath(self.source)!r}"


class CameraState(str, enum.Enum):
    """Where a camera is: being opened, delivering, lost (waiting to retry), or closed."""

    OPENING = "opening"
    OPEN = "open"
    FAILED = "failed"
    REOPENING = "reopening"
    CLOSED = "closed"


@dataclass(frozen=True)
class CameraStatus:
    """A snapshot of one camera.

    Attributes:
        slot: 0 (left) or 1 (right).
        name: as messages name it (``"camera 0"``).
        state: see :class:`CameraState`; ``FAILED`` waits for the next retry,
            ``REOPENING`` is trying now.
        width, height, fps, fourcc: what the camera actually gives (read
            back after asking), or 0 / ``""`` before it first opened.
        fps_measured: frames per second over the last ~second of grabs.
        frames: frames grabbed since the start.
        paired: frames that went into a pair.
        dropped: frames of pairs overwritten before being read.
        unpaired: frames with no partner within the tolerance.
        reopens: how many times the camera was opened again after a loss.
        last_error: the last failure, or None.
        last_frame: ``time.monotonic()`` of the last grab, or None.
    """

    slot: int
    name: str
    state: CameraState
    width: int = 0
    height: int = 0
    fps: float = 0.0
    fourcc: str = ""
    fps_measured: float = 0.0
    frames: int = 0
    paired: int = 0
    dropped: int = 0
    unpaired: int = 0
    reopens: int = 0
    last_error: str | None = None
    last_frame: float | None = None

    @property
    def ok(self) -> bool:
        return self.state is CameraState.OPEN


@dataclass(frozen=True)
class LiveStatus:
    """A snapshot of both cameras and the pairing.

    Attributes:
        cameras: one :class:`CameraStatus` per camera, left first.
        pairs: frame pairs delivered by :meth:`LivePair.read`.
        tolerance: the pairing tolerance in seconds.
        last_skew: capture-time difference of the last pair made, seconds.
    """

    cameras: tuple[CameraStatus, ...]
    pairs: int
    tolerance: float
    last_skew: float | None = None

    @property
    def all_open(self) -> bool:
        return all(cam.ok for cam in self.cameras)

    def summary(self) -> str:
        """One line for a tooltip or a log: state, fps, dropped and unpaired per camera."""
        parts = [
            f"{c.name} {c.state.value} {c.fps_measured:.0f} fps, {c.dropped} dropped, {c.unpaired} unpaired"
            for c in self.cameras
        ]
        return "; ".join(parts)

    def __str__(self) -> str:
        return self.summary()


@dataclass
class FramePair:
    """Two frames that were captured together.

    Attributes:
        images: one BGR ``(h, w, 3) uint8`` image per camera, left first.
        times: each frame's ``time.monotonic()`` at grab.
        index: the pair's number since the start (0, 1, ...; gaps where pairs were dropped).
    """

    images: list[Image]
    times: tuple[float, ...]
    index: int

    @property
    def time(self) -> float:
        """The later of the two capture times (when the pair was complete)."""
        return max(self.times)

    @property
    def skew(self) -> float:
        return max(self.times) - min(self.times)


@dataclass
class _Counts:
    frames: int = 0
    paired: int = 0
    dropped: int = 0
    unpaired: int = 0


class FramePairer:
    """Pairs two streams of time-stamped frames (not thread-safe; :class:`LivePair` locks it).

    A frame pairs with the other stream's frame nearest in time if that is
    within ``tolerance``; frames are paired as soon as both are in, which is
    the nearest pairing when ``tolerance`` is at most half of each stream's
    frame period. A frame that no later frame of the other stream can come
    within ``tolerance`` of is unpaired. Pairs wait in a queue of ``depth``;
    a pair pushed out of a full queue counts as dropped for both cameras.

    Args:
        tolerance: the largest capture-time difference of a pair, seconds.
        depth: pairs kept for the reader (1: always the newest).
        backlog: frames one stream may hold while waiting for the other.
    """

    def __init__(self, tolerance: float, depth: int = 2, backlog: int = 8) -> None:
        if not tolerance > 0:
            raise ValueError(f"tolerance must be positive, got {tolerance!r}")
        if depth < 1 or backlog < 1:
            raise ValueError("depth and backlog must be at least 1")
        self.tolerance = float(tolerance)
        self.backlog = backlog
        self.pending: tuple[deque[tuple[float, Image]], ...] = (deque(), deque())
        self.pairs: deque[FramePair] = deque(maxlen=depth)
        self.counts = (_Counts(), _Counts())
        self.made = 0
        self.last_skew: float | None = None

    def push(self, camera: int, t: float, image: Image) -> None:
        """Add camera ``camera``'s frame grabbed at ``t`` and pair what can be paired."""
        self.counts[camera].frames += 1
        queue = self.pending[camera]
        if queue and t < queue[-1][0]:
            raise ValueError(f"camera {camera}: time stamps must increase")
        queue.append((t, image))
        while len(queue) > self.backlog:
            queue.popleft()
            self.counts[camera].unpaired += 1
        self._match()

    def _drop_unpaired(self, camera: int) -> None:
        self.pending[camera].popleft()
        self.counts[camera].unpaired += 1

    def _match(self) -> None:
        a, b = self.pending
        tol = self.tolerance
        while a and b:
            ta, tb = a[0][0], b[0][0]
            if ta < tb - tol:
                self._drop_unpaired(0)  # every later frame of b is later still
            elif tb < ta - tol:
                self._drop_unpaired(1)
            elif len(a) > 1 and abs(a[1][0] - tb) < abs(ta - tb):
                self._drop_unpaired(0)  # a's next frame is nearer to b's
            elif len(b) > 1 and abs(b[1][0] - ta) < abs(tb - ta):
                self._drop_unpaired(1)
            else:
                (ta, ia), (tb, ib) = a.popleft(), b.popleft()
                if len(self.pairs) == self.pairs.maxlen:
                    for c in self.counts:
                        c.dropped += 1
                        c.paired -= 1
                self.pairs.append(FramePair([ia, ib], (ta, tb), self.made))
                self.made += 1
                self.last_skew = abs(ta - tb)
                for c in self.counts:
                    c.paired += 1

    def pop(self) -> FramePair | None:
        """The oldest pair waiting, or None."""
        return self.pairs.popleft() if self.pairs else None

    def flush(self, camera: int) -> None:
        """Count every frame ``camera`` holds as unpaired (its partner's camera was lost)."""
        while self.pending[camera]:
            self._drop_unpaired(camera)


def _fourcc_text(value: float) -> str:
    code = int(value)
    text = "".join(chr((code >> (8 * i)) & 0xFF) for i in range(4))
    return text if text.isprintable() and text.strip() else ""


def open_camera(config: CameraConfig) -> cv2.VideoCapture:
    """The default opener: ``cv2.VideoCapture`` of an index (with its settings) or of a file.

    For a camera index it asks for MJPG first (where ``config.mjpg``), then
    the resolution and frame rate; the camera may give something else, which
    :class:`LivePair` reads back.

    Raises:
        SourceError: the camera or file cannot be opened, or ``source`` is "sim".
    """
    if config.is_simulator:
        raise SourceError("the simulator is not a camera: use armcap.sources.SimulatorSource")
    if config.is_file:
        path = os.fspath(config.source)
        if not os.path.isfile(path):
            raise SourceError(f"video {path!r} does not exist")
        cap = cv2.VideoCapture(path)
        if not cap.isOpened():
            raise SourceError(f"video {path!r} could not be opened")
        return cap
    index = int(config.source)
    if sys.platform.startswith("linux") and config.backend in (cv2.CAP_ANY, cv2.CAP_V4L2) \
            and not os.path.exists(f"/dev/video{index}"):
        raise SourceError(f"{config.describe()} could not be opened")  # no device: say so at once, quietly
    cap = cv2.VideoCapture(index, config.backend)
    if not cap.isOpened():
        cap.release()
        raise SourceError(f"{config.describe()} could not be opened")
    if config.mjpg:
        cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*"MJPG"))
    if config.width:
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, config.width)
    if config.height:
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, config.height)
    if config.fps:
        cap.set(cv2.CAP_PROP_FPS, float(config.fps))
    cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # where supported: the newest frame, not a stale one
    return cap


Opener = Callable[[CameraConfig], cv2.VideoCapture]


@dataclass
class _Camera:
    slot: int
    config: CameraConfig
    state: CameraState = CameraState.OPENING
    capture: cv2.VideoCapture | None = None
    width: int = 0
    height: int = 0
    fps: float = 0.0
    fourcc: str = ""
    reopens: int = 0
    opened_once: bool = False
    last_error: str | None = None
    last_frame: float | None = None
    grabs: deque[float] = field(default_factory=lambda: deque(maxlen=32))


class LivePair:
    """Two cameras (or paced video files) read live, frames paired by capture time.

    A :class:`armcap.sources.FrameSource`: ``read()`` blocks until a pair is
    ready and returns its two images; it returns None only once
    :meth:`close` was called (from any thread). While a camera is lost,
    ``read()`` waits up to ``timeout`` for it to come back and then raises
    :class:`CameraLost`; when both are open but nothing pairs within
    ``timeout`` it raises :class:`LiveError`. Both are recoverable: call
    ``read()`` again.

    Args:
        cameras: the left and the right :class:`CameraConfig`.
        opener: opens a camera; :func:`open_camera` by default. Raises (any
            exception) or returns a capture that is not opened when it cannot.
        timeout: how long ``read()`` waits, seconds.
        tolerance: the largest capture-time difference of a pair (default
            half the frame period of the faster camera).
        depth: pairs kept for ``read()`` (default 2; 1 gives always the newest).
        retry: the longest wait between attempts to reopen a lost camera, s.

    Raises:
        SourceError: a camera cannot be opened at the start ("camera 0 could
            not be opened"), or the two give different frame sizes.
        ValueError: not two cameras, or a "sim" camera.
    """

    n_frames: int | None = None

    def __init__(
        self,
        cameras: Sequence[CameraConfig],
        opener: Opener = open_camera,
        *,
        timeout: float = 2.0,
        tolerance: float | None = None,
        depth: int = 2,
        retry: float = 1.0,
    ) -> None:
        if len(cameras) != 2:
            raise ValueError(f"a live pair needs two cameras, got {len(cameras)}")
        if any(c.is_simulator for c in cameras):
            raise ValueError("the simulator is not a camera: use armcap.sources.SimulatorSource")
        self.cameras: list[CameraConfig] = list(cameras)
        self.opener = opener
        self.timeout = float(timeout)
        self.retry = float(retry)
        self._cams = [_Camera(i, c) for i, c in enumerate(cameras)]
        self._lock = threading.Condition()
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        self._delivered = 0
        self._closed = False
        try:
            for cam in self._cams:
                self._open(cam, first=True)
            sizes = [(c.width, c.height) for c in self._cams]
            if sizes[0] != sizes[1]:
                shown = " and ".join(f"{c.config.describe()} gives {c.width}x{c.height}" for c in self._cams)
                raise SourceError(f"{shown}: use two cameras of one resolution")
        except BaseException:
            self._release()
            raise
        self.size: tuple[int, int] = sizes[0]
        rates = [c.fps for c in self._cams]
        self.fps: float = float(min(rates))
        self.pairer = FramePairer(tolerance if tolerance is not None else 0.5 / max(rates), depth=depth)
        for cam in self._cams:
            thread = threading.Thread(target=self._run, args=(cam,), name=f"armcap-live-{cam.slot}", daemon=True)
            self._threads.append(thread)
            thread.start()

    # -- opening -------------------------------------------------------------------------

    def _open(self, cam: _Camera, first: bool = False) -> None:
        """Open ``cam`` and read back its settings; raises SourceError when it fails."""
        name = cam.config.describe()
        try:
            cap = self.opener(cam.config)
        except SourceError:
            raise
        except Exception as exc:  # an opener may fail in any way; report it in one line
            raise SourceError(f"{name} could not be opened ({exc})") from None
        if cap is None or not cap.isOpened():
            if cap is not None:
                cap.release()
            raise SourceError(f"{name} could not be opened")
        width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        if width <= 0 or height <= 0:
            cap.release()
            raise SourceError(f"{name} gives no frames")
        if not first and (width, height) != (cam.width, cam.height):
            cap.release()
            raise SourceError(f"{name} came back at {width}x{height}, not {cam.width}x{cam.height}")
        reported = cap.get(cv2.CAP_PROP_FPS)
        fps = float(reported) if reported and 0 < reported < 1000 else float(cam.config.fps or 30.0)
        if cam.config.is_file and cam.config.fps:
            fps = float(cam.config.fps)
        fourcc = _fourcc_text(cap.get(cv2.CAP_PROP_FOURCC))
        with self._lock:
            cam.capture = cap
            cam.width, cam.height, cam.fps, cam.fourcc = width, height, fps, fourcc
            cam.state = CameraState.OPEN
            if cam.opened_once:
                cam.reopens += 1
            cam.opened_once = True
            self._lock.notify_all()

    def _release(self) -> None:
        for cam in self._cams:
            if cam.capture is not None:
                cam.capture.release()
                cam.capture = None

    # -- the reader threads --------------------------------------------------------------

    def _run(self, cam: _Camera) -> None:
        period = 1.0 / cam.fps
        due = time.monotonic()
        waits = (0.25, 0.5)
        failures = 0
        while not self._stopping.is_set():
            if cam.capture is None:
                with self._lock:
                    cam.state = CameraState.REOPENING
                    self._lock.notify_all()
                try:
                    self._open(cam)
                except SourceError as exc:
                    with self._lock:
                        cam.state, cam.last_error = CameraState.FAILED, str(exc)
                        self._lock.notify_all()
                    wait = waits[failures] if failures < len(waits) else self.retry
                    failures += 1
                    self._stopping.wait(min(wait, self.retry))
                    continue
                failures = 0
                due = time.monotonic()
                with self._lock:
                    self._lock.notify_all()
            if cam.config.is_file:  # a file stands in for a camera: one frame per period
                delay = due - time.monotonic()
                if delay > 0 and self._stopping.wait(delay):
                    break
                due = max(due + period, time.monotonic() - period)
            cap = cam.capture
            ok = cap.grab()
            t = time.monotonic()
            frame = None
            if ok:
                ok, frame = cap.retrieve()
            if self._stopping.is_set():
                break
            if not ok or frame is None or frame.shape[1] != cam.width or frame.shape[0] != cam.height:
                cap.release()
                with self._lock:
                    cam.capture = None
                    cam.state = CameraState.FAILED
                    cam.last_error = (f"{cam.config.describe()} stopped delivering frames" if not ok or frame is None
                                      else f"{cam.config.describe()} changed frame size")
                    self.pairer.flush(1 - cam.slot)
                    self._lock.notify_all()
                continue
            with self._lock:
                cam.last_frame = t
                cam.grabs.append(t)
                self.pairer.push(cam.slot, t, frame)
                self._lock.notify_all()
        with self._lock:
            cap, cam.capture = cam.capture, None
            cam.state = CameraState.CLOSED
            self._lock.notify_all()
        if cap is not None:
            cap.release()  # here, not from close(): a capture must not be released mid-grab

    # -- reading -------------------------------------------------------------------------

    def read_pair(self, timeout: float | None = None) -> FramePair | None:
        """The next frame pair with its capture times, or None once closed.

        Args:
            timeout: seconds to wait (default: the pair's ``timeout``).

        Raises:
            CameraLost: a camera is lost and did not come back within the timeout.
            LiveError: both cameras are open but no pair came within the timeout.
        """
        wait = self.timeout if timeout is None else float(timeout)
        deadline = time.monotonic() + wait
        with self._lock:
            while True:
                if self._closed:
                    return None
                pair = self.pairer.pop()
                if pair is not None:
                    self._delivered += 1
                    return pair
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._lock.wait(min(left, 0.1))  # 0.1 s slices: stop() may come from a signal handler
            now = time.monotonic()
            lost = [c for c in self._cams if c.state is not CameraState.OPEN]
            stalled = [c for c in self._cams
                       if c.last_frame is None or now - c.last_frame > max(wait, 5.0 / (c.fps or 30.0))]
            if lost or stalled:
                cam = (lost or stalled)[0]
                if not lost:
                    cam.last_error = f"{cam.config.describe()} gave no frame for {wait:.1f} s"
                reason = f" (last error: {cam.last_error})" if cam.last_error else ""
                raise CameraLost(f"{cam.config.describe()} is lost, reopening it{reason}", cam.slot,
                                 self._camera_status(cam))
            raise LiveError(f"no frame pair within {wait:.1f} s (cameras out of step?)")

    def read(self) -> list[Image] | None:
        """The next pair's two images, left first; None once closed. Raises as :meth:`read_pair`."""
        pair = self.read_pair()
        return None if pair is None else pair.images

    # -- status --------------------------------------------------------------------------

    def _camera_status(self, cam: _Camera) -> CameraStatus:
        counts = self.pairer.counts[cam.slot]
        grabs = [t for t in cam.grabs if t >= time.monotonic() - 1.5]
        measured = (len(grabs) - 1) / (grabs[-1] - grabs[0]) if len(grabs) > 2 and grabs[-1] > grabs[0] else 0.0
        return CameraStatus(
            slot=cam.slot, name=cam.config.describe(), state=cam.state, width=cam.width, height=cam.height,
            fps=cam.fps, fourcc=cam.fourcc, fps_measured=measured, frames=counts.frames, paired=counts.paired,
            dropped=counts.dropped, unpaired=counts.unpaired, reopens=cam.reopens, last_error=cam.last_error,
            last_frame=cam.last_frame,
        )

    def status(self) -> LiveStatus:
        """A consistent snapshot of both cameras (thread-safe, cheap: call it per frame if you like)."""
        with self._lock:
            return LiveStatus(
                cameras=tuple(self._camera_status(c) for c in self._cams),
                pairs=self._delivered, tolerance=self.pairer.tolerance, last_skew=self.pairer.last_skew,
            )

    # -- closing -------------------------------------------------------------------------

    def stop(self) -> None:
        """End the stream without waiting: ``read()`` returns None from now on (within 0.1 s).

        Safe to call from a signal handler (it takes no lock); :meth:`close`
        still releases the cameras.
        """
        self._closed = True
        self._stopping.set()

    def close(self) -> None:
        """Stop the readers and release the cameras; a blocked ``read()`` returns None."""
        with self._lock:
            self._closed = True
            self._lock.notify_all()
        self._stopping.set()
        alive = []
        for thread in self._threads:
            thread.join(timeout=3.0)
            if thread.is_alive():  # stuck in a driver's grab(): it releases its capture when that returns
                alive.append(thread)
        self._threads = []
        if not alive:
            self._release()

    def __enter__(self) -> "LivePair":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_live(specs: Sequence[CameraSpec | CameraConfig], opener: Opener = open_camera, **kwargs: object) -> LivePair:
    """A :class:`LivePair` from two camera indices, paths or configs (default settings).

    Raises:
        SourceError: as :class:`LivePair`.
    """
    configs = [s if isinstance(s, CameraConfig) else CameraConfig(source=s) for s in specs]
    return LivePair(configs, opener, **kwargs)  # type: ignore[arg-type]


@contextlib.contextmanager
def stop_on_interrupt(source: object) -> Iterator[None]:
    """While in the block, Ctrl-C (SIGINT) ends a live source's stream instead of the program.

    The first Ctrl-C calls ``source.stop()``: ``read()`` returns None, so a
    run over the source ends as at the end of a video and keeps what it
    made; a second one interrupts as usual. Does nothing for a source
    without ``stop`` or outside the main thread.
    """
    stop = getattr(source, "stop", None)
    if stop is None or threading.current_thread() is not threading.main_thread():
        yield
        return
    pressed = []

    def handler(signum: int, frame: object) -> None:
        if pressed:
            signal.default_int_handler(signum, frame)
        pressed.append(signum)
        stop()

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@dataclass(frozen=True)
class CameraInfo:
    """A camera found by :func:`list_cameras`.

    Attributes:
        index: what ``CameraConfig.source`` takes.
        name: the device's name where the system tells it (Linux), else ``"camera N"``.
        width, height, fps: what it gives by default.
    """

    index: int
    name: str
    width: int
    height: int
    fps: float


def _linux_devices(limit: int) -> list[int] | None:
    """Indices of /dev/videoN on Linux (None elsewhere): only these can open."""
    if not sys.platform.startswith("linux"):
        return None
    found = []
    for i in range(limit):
        if os.path.exists(f"/dev/video{i}"):
            found.append(i)
    return found


def _linux_name(index: int) -> str | None:
    try:
        with open(f"/sys/class/video4linux/video{index}/name", encoding="utf-8") as fh:
            return fh.read().strip() or None
    except OSError:
        return None


def list_cameras(limit: int = 8, backend: int = cv2.CAP_ANY) -> list[CameraInfo]:
    """The cameras that open among indices ``0 .. limit - 1``.

    On Linux only indices with a ``/dev/videoN`` are tried (a machine with no
    camera answers at once); elsewhere each index is opened in turn, which
    can take a moment per index on some backends.

    Args:
        limit: how many indices to try.
        backend: the ``cv2.CAP_*`` backend.
    """
    candidates = _linux_devices(limit)
    indices = range(limit) if candidates is None else candidates
    found = []
    for index in indices:
        cap = cv2.VideoCapture(index, backend)
        try:
            if not cap.isOpened():
                continue
            w, h = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
            if w <= 0 or h <= 0:
                continue  # a metadata node of a V4L2 camera
            fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
            found.append(CameraInfo(index, _linux_name(index) or f"camera {index}", w, h, fps))
        finally:
            cap.release()
    return found


__all__ = [
    "CameraConfig", "CameraInfo", "CameraLost", "CameraState", "CameraStatus", "FramePair", "FramePairer",
    "LiveError", "LivePair", "LiveStatus", "list_cameras", "open_camera", "open_live", "stop_on_interrupt",
]
