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

:class:`LivePair` is a :class:`armcap.sources.FrameSource`. Camera settings
and the opener are in :mod:`armcap.cameras`, the pairing rules in
:mod:`armcap.pairing`, the status snapshots in :mod:`armcap.live_status`;
all are re-exported here.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Iterator, Sequence

import cv2

from .cameras import CameraConfig, CameraInfo, CameraSpec, Opener, fourcc_text, list_cameras, open_camera
from .live_status import CameraState, CameraStatus, LiveStatus
from .pairing import FramePair, FramePairer
from .sources import SourceError
from .types import Image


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
    ``read()`` again (the same object: do not close it). A video file plays
    in a loop at its frame rate, like a camera that never ends (read a file
    once with :class:`armcap.sources.VideoPair`).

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
        fourcc = fourcc_text(cap.get(cv2.CAP_PROP_FOURCC))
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
                failures, period, due = 0, 1.0 / cam.fps, time.monotonic()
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
                ended = cam.config.is_file and (not ok or frame is None)  # a file plays again from the start
                with self._lock:
                    cam.capture = None
                    cam.state = CameraState.REOPENING if ended else CameraState.FAILED
                    if not ended:
                        cam.last_error = (f"{cam.config.describe()} changed frame size" if ok and frame is not None
                                          else f"{cam.config.describe()} stopped delivering frames")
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


__all__ = [
    "CameraConfig", "CameraInfo", "CameraLost", "CameraSpec", "CameraState", "CameraStatus", "FramePair",
    "FramePairer", "LiveError", "LivePair", "LiveStatus", "Opener", "list_cameras", "open_camera", "open_live",
    "stop_on_interrupt",
]
