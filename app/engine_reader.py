"""The engine's reader thread: opens the frame source, reads it, paces it, and opens it again.

A :class:`SourceReader` pulls frame pairs from the source into the queue the
engine thread works from: paced at the source's frame rate for files and the
simulator, as they come for cameras (a camera does not wait: when the engine
falls behind, the oldest pair is dropped).

A source that fails (a camera unplugged, a file gone) is closed, reported in
:attr:`armcap.engine_status.EngineStats.error` and opened again every
``reopen_delay`` seconds until it works; a file or the simulator that ends
starts over when ``loop``. Every (re)opened source is a new *generation*.
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass
from typing import Callable

from .engine_status import EngineStats
from .errors import ArmcapError
from .live import LiveError
from .sources import FrameSource
from .types import Image


@dataclass
class QueuedPair:
    """A frame pair on its way from the reader to the engine thread.

    Attributes:
        generation: which opening of the source it came from.
        frame: its index within its generation.
        arrival: ``time.perf_counter()`` when it arrived: its capture time when the source stamps it,
            the time it was due for a paced source.
        images: one BGR image per camera.
    """

    generation: int
    frame: int
    arrival: float
    images: list[Image]


def _source_status(source: FrameSource | None) -> str | None:
    status = getattr(source, "status", None)
    if status is None:
        return None
    try:
        value = status() if callable(status) else status
    except Exception:  # a status line must never stop the engine
        return None
    return None if value is None else str(value)


def _read(source: FrameSource) -> tuple[list[Image] | None, float]:
    """The next pair and when it arrived (``perf_counter``): its capture time when the source stamps it."""
    read_pair = getattr(source, "read_pair", None)
    if read_pair is None:
        images = source.read()
        return images, time.perf_counter()
    pair = read_pair()
    if pair is None:
        return None, time.perf_counter()
    age = time.monotonic() - max(pair.times)  # live.FramePair stamps grabs with time.monotonic()
    return list(pair.images), time.perf_counter() - max(age, 0.0)


class SourceReader:
    """Reads frame pairs from a source into a queue until stopped (the engine's reader thread).

    Args:
        open_source: opens the source, again after every failure or end;
            raises ArmcapError or OSError when it cannot.
        pairs: where the :class:`QueuedPair` go; None follows the last one
            (the source ended without ``loop``, or the reader failed).
        stop: set to end :meth:`run`.
        stats: the engine's statistics, in which the reader reports its
            status, error, reopens, dropped pairs and the source's status line.
        lock: guards ``stats``.
        realtime: pace a finite source at its frame rate (None: finite sources are paced).
        loop: start a finite source over when it ends (otherwise :meth:`run` ends there).
        reopen_delay: seconds between attempts to open a failed source.
        opened: called with each opened source's ``(size, fps)``.
    """

    def __init__(self, open_source: Callable[[], FrameSource], pairs: queue.Queue[QueuedPair | None],
                 stop: threading.Event, stats: EngineStats, lock: threading.Lock, *, realtime: bool | None,
                 loop: bool, reopen_delay: float,
                 opened: Callable[[tuple[int, int], float], None] | None = None) -> None:
        self.open_source = open_source
        self.pairs, self.stop = pairs, stop
        self.stats, self.lock = stats, lock
        self.realtime, self.loop, self.reopen_delay = realtime, loop, reopen_delay
        self.opened = opened

    def _set(self, **values: object) -> None:
        with self.lock:
            for k, v in values.items():
                setattr(self.stats, k, v)

    def _put(self, item: QueuedPair | None, live: bool) -> None:
        """Queue ``item`` (None: the end) unless stopped; a live source's oldest pair makes way."""
        while not self.stop.is_set():
            try:
                self.pairs.put(item, timeout=0.1)
                return
            except queue.Full:
                if live:  # a camera does not wait: drop the oldest pair
                    try:
                        self.pairs.get_nowait()
                        with self.lock:
                            self.stats.dropped += 1
                    except queue.Empty:
                        pass

    def run(self) -> None:
        """Open, read and queue until :attr:`stop` is set (or the source ends without ``loop``)."""
        source: FrameSource | None = None
        generation, failed = -1, False
        frame, t0, period = 0, 0.0, 0.0
        try:
            while not self.stop.is_set():
                if source is None:
                    try:
                        source = self.open_source()
                    except (ArmcapError, OSError) as exc:
                        self._set(error=str(exc), status="cannot open the cameras, retrying")
                        failed = True
                        self.stop.wait(self.reopen_delay)
                        continue
                    generation += 1
                    if failed:
                        with self.lock:
                            self.stats.reopens += 1
                            self.stats.error, self.stats.status = None, "opened again"
                    failed = False
                    if self.opened is not None:
                        self.opened(tuple(source.size), float(source.fps))  # type: ignore[arg-type]
                    paced = source.n_frames is not None if self.realtime is None else self.realtime
                    period = 1.0 / source.fps if paced and source.fps > 0 else 0.0
                    frame, t0 = 0, time.perf_counter()
                try:
                    images, arrival = _read(source)
                except LiveError as exc:  # the live source reopens its own cameras: read on
                    self._set(error=str(exc), status="a camera is lost, reopening it",
                              source_status=_source_status(source))
                    continue
                except (ArmcapError, OSError) as exc:
                    self._set(error=f"{exc}; reopening", status="source lost, reopening")
                    source.close()
                    source, failed = None, True
                    self.stop.wait(self.reopen_delay)
                    continue
                if images is None:
                    source.close()
                    source = None
                    if not self.loop:
                        self._set(status="the video ended")
                        break
                    continue
                if period:
                    delay = t0 + frame * period - time.perf_counter()
                    if delay > 0:
                        self.stop.wait(delay)
                    elif delay < -0.25:  # fell behind: do not rush to catch up
                        t0 = time.perf_counter() - frame * period
                    # a paced frame arrives when it is due, as a camera's would: read ahead, it only waited
                    arrival = max(arrival, time.perf_counter())
                live = getattr(source, "n_frames", None) is None
                status = _source_status(source)
                if status is not None:
                    self._set(source_status=status)
                if self.stats.error is not None and self.stats.status.startswith("a camera is lost"):
                    self._set(error=None, status="tracking")
                self._put(QueuedPair(generation, frame, arrival, list(images)), live)
                frame += 1
        finally:
            if source is not None:
                source.close()
            if not self.stop.is_set():
                self._put(None, live=False)
