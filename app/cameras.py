"""Opening one camera: its settings, the default OpenCV opener, and finding the cameras there are.

A :class:`CameraConfig` names a camera by index (or a video file standing in
for one, or ``"sim"``) with the resolution, frame rate and MJPG to ask for;
:func:`open_camera` opens it with ``cv2.VideoCapture`` and asks; what the
camera actually gives is read back by :class:`armcap.live.LivePair`.
:func:`list_cameras` probes indices for the wizard's camera choice.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Callable

import cv2

from .sources import SourceError, open_video

#: What a profile or the command line names a camera by: an index, a video file, or "sim".
CameraSpec = int | str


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


def fourcc_text(value: float) -> str:
    """The four characters of a ``CAP_PROP_FOURCC`` value (``"MJPG"``), or ``""``."""
    code = int(value) if value == value else 0  # nan from a backend that does not say
    if code <= 0:
        return ""
    text = "".join(chr((code >> (8 * i)) & 0xFF) for i in range(4))
    return text if text.isascii() and text.isprintable() and text.strip() else ""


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
        return open_video(str(config.source))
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

#: Opens a camera: returns an opened capture, or raises (any exception) / returns one not opened.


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
