"""Frame sources: a frame-aligned pair of video files or cameras, or the simulator.

Every source yields, frame after frame, one BGR image per camera (left camera
first). Decoding runs in one thread per camera, so both videos decode at once
while the caller tracks the previous frame.
"""

from __future__ import annotations

import os
import queue
import threading
from typing import TYPE_CHECKING, Iterator, Protocol, Sequence

import cv2

from .errors import ArmcapError
from .types import Image

if TYPE_CHECKING:
    from .live import LivePair


class SourceError(ArmcapError):
    """A video or camera that cannot be opened, read, or paired."""


class FrameSource(Protocol):
    """What the pipeline reads frames from."""

    fps: float
    size: tuple[int, int]
    #: The number of frame pairs, or None for a live source.
    n_frames: int | None

    def read(self) -> list[Image] | None:
        """Return the next frame of every camera, or None at the end."""

    def close(self) -> None:
        """Release the cameras or files."""


def _describe(spec: str | int) -> str:
    return f"camera {spec}" if isinstance(spec, int) else repr(os.fspath(spec))


def open_video(path: str | os.PathLike[str]) -> cv2.VideoCapture:
    """``cv2.VideoCapture`` of a video file, checked.

    Raises:
        SourceError: the file does not exist, is not a file, or OpenCV cannot open it.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise SourceError(f"video {path!r} does not exist")
    if not os.path.isfile(path):
        raise SourceError(f"video {path!r} is not a file")
    cap = cv2.VideoCapture(path)
    if not cap.isOpened():
        cap.release()
        raise SourceError(f"video {path!r} cannot be opened")
    return cap


def parse_spec(text: str) -> str | int:
    """A command-line video argument: a camera index (``"0"``) or a file path."""
    return int(text) if text.isdigit() else text


def open_pair(specs: Sequence[str | int], start: int = 0) -> "VideoPair | LivePair":
    """The source for two command-line video arguments.

    Two files give a frame-aligned :class:`VideoPair`; a camera index among
    them gives a live :class:`armcap.live.LivePair` (a file beside a camera
    plays at its frame rate), of which the first ``start`` pairs are skipped.

    Raises:
        SourceError: a file or camera cannot be opened ("camera 0 could not be opened").
    """
    if not any(isinstance(s, int) for s in specs):
        return VideoPair(specs, start=start)
    from .live import open_live
    pair = open_live(specs)
    try:
        for _ in range(start):
            pair.read()
    except BaseException:
        pair.close()
        raise
    return pair


class _Reader(threading.Thread):
    """Decodes one video or camera into a bounded queue."""

    def __init__(self, capture: cv2.VideoCapture, depth: int = 8) -> None:
        super().__init__(daemon=True)
        self.capture = capture
        self.frames: queue.Queue[Image | None] = queue.Queue(maxsize=depth)
        self.stopping = threading.Event()

    def run(self) -> None:
        while not self.stopping.is_set():
            ok, frame = self.capture.read()
            item = frame if ok else None
            while not self.stopping.is_set():
                try:
                    self.frames.put(item, timeout=0.1)
                    break
                except queue.Full:
                    continue
            if item is None:
                return

    def get(self) -> Image | None:
        return self.frames.get()

    def stop(self) -> None:
        self.stopping.set()
        self.join(timeout=2.0)


class VideoPair:
    """Two frame-aligned videos (or cameras) read in step.

    Args:
        specs: the left and the right source: a file path or a camera index.
        start: the first frame to deliver (earlier frames are skipped).

    Raises:
        SourceError: when a source is missing or unreadable, or the two differ
            in frame size or length.
    """

    def __init__(self, specs: Sequence[str | int], start: int = 0) -> None:
        if len(specs) < 2:
            raise SourceError("two videos are needed, one per camera")
        self.specs = list(specs)
        self._captures: list[cv2.VideoCapture] = []
        self._readers: list[_Reader] = []
        try:
            for spec in self.specs:
                self._captures.append(self._open(spec))
            self._check_pair()
            for cap in self._captures:
                for _ in range(start):
                    cap.grab()
            self._readers = [_Reader(cap) for cap in self._captures]
            for reader in self._readers:
                reader.start()
        except BaseException:
            self.close()
            raise
        self.index = start

    @staticmethod
    def _open(spec: str | int) -> cv2.VideoCapture:
        if isinstance(spec, str):
            return open_video(spec)
        cap = cv2.VideoCapture(spec)
        if not cap.isOpened():
            raise SourceError(f"{_describe(spec)} cannot be opened as a video")
        return cap

    def _check_pair(self) -> None:
        sizes, counts, rates = [], [], []
        for spec, cap in zip(self.specs, self._captures):
            w = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
            h = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
            if w <= 0 or h <= 0:
                raise SourceError(f"{_describe(spec)} has no readable frames")
            sizes.append((w, h))
            counts.append(int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) if isinstance(spec, str) else 0)
            rates.append(cap.get(cv2.CAP_PROP_FPS))
        names = " and ".join(_describe(s) for s in self.specs)
        if len(set(sizes)) > 1:
            shown = ", ".join(f"{w}x{h}" for w, h in sizes)
            raise SourceError(f"{names} differ in frame size ({shown}): use two cameras of one resolution")
        live = any(isinstance(s, int) for s in self.specs)
        if not live:
            if min(counts) <= 0:
                raise SourceError(f"{names}: a video has no frames")
            if len(set(counts)) > 1:
                shown = ", ".join(str(c) for c in counts)
                raise SourceError(f"{names} differ in length ({shown} frames): the videos must be frame-aligned")
        self.size: tuple[int, int] = sizes[0]
        self.n_frames: int | None = None if live else counts[0]
        fps = rates[0] if rates[0] and rates[0] > 0 else 30.0
        self.fps: float = float(fps)

    def read(self) -> list[Image] | None:
        """Return the next frame pair, or None at the end of the videos.

        Raises:
            SourceError: when one video ends before the other, or a frame has
                another size than the first.
        """
        frames = [reader.get() for reader in self._readers]
        missing = [i for i, f in enumerate(frames) if f is None]
        if len(missing) == len(frames):
            return None
        if missing:
            raise SourceError(
                f"{_describe(self.specs[missing[0]])} ended at frame {self.index} before the other video"
            )
        w, h = self.size
        for spec, frame in zip(self.specs, frames):
            if frame.shape[1] != w or frame.shape[0] != h:  # type: ignore[union-attr]
                raise SourceError(f"{_describe(spec)} changes frame size at frame {self.index}")
        self.index += 1
        return frames  # type: ignore[return-value]

    def __iter__(self) -> Iterator[list[Image]]:
        while (frames := self.read()) is not None:
            yield frames

    def close(self) -> None:
        """Stop the readers and release the captures."""
        for reader in self._readers:
            reader.stop()
        for cap in self._captures:
            cap.release()
        self._readers, self._captures = [], []

    def __enter__(self) -> "VideoPair":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class SimulatorSource:
    """The simulator's two cameras as a frame source.

    Args:
        session: an :class:`armcap.sim.Session`.
        start: the first frame to deliver.
    """

    def __init__(self, session: "object", start: int = 0) -> None:
        self.session = session
        self.fps = float(session.fps)  # type: ignore[attr-defined]
        self.size = tuple(session.size)  # type: ignore[attr-defined]
        self.n_frames: int | None = int(session.n_frames)  # type: ignore[attr-defined]
        self.index = start

    def read(self) -> list[Image] | None:
        if self.index >= (self.n_frames or 0):
            return None
        frames = self.session.render(self.index)  # type: ignore[attr-defined]
        self.index += 1
        return list(frames)

    def close(self) -> None:
        pass
