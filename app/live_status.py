"""What a live source reports: each camera's state and counts, and the pair's (snapshots, immutable)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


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
            ``REOPENING`` is trying now (or a video file starts again at its end).
        width, height, fps, fourcc: what the camera actually gives (read
            back after asking), or 0 / ``""`` before it first opened.
        fps_measured: frames per second over the last ~second of grabs.
        frames: frames grabbed since the start.
        paired: frames that went into a pair.
        dropped: frames of pairs overwritten before being read.
        unpaired: frames with no partner within the tolerance.
        reopens: how many times the camera was opened again after a loss.
        last_error: the last failure (kept after the camera came back), or None.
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
        pairs: frame pairs delivered by :meth:`armcap.live.LivePair.read`.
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
