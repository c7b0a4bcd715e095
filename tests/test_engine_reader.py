"""The engine's reader thread on stand-in sources: generations, reopening, ends, pacing, dropping, lost cameras."""

from __future__ import annotations

import queue
import threading
import time

import numpy as np

from armcap.engine_reader import QueuedPair, SourceReader
from armcap.engine_status import EngineStats
from armcap.live import LiveError
from armcap.sources import SourceError

IMAGE = np.zeros((3, 4, 3), np.uint8)


class Source:
    """``n`` frame pairs (None: endless, a live source); ``fail`` maps a read index to the error it raises."""

    def __init__(self, n: int | None, fail: dict[int, Exception] | None = None, fps: float = 30.0) -> None:
        self.fps, self.size, self.n_frames = fps, (4, 3), n
        self.fail = dict(fail or {})
        self.reads = 0
        self.closed = False
        self.status = lambda: f"read {self.reads}"

    def read(self) -> list[np.ndarray] | None:
        i = self.reads
        self.reads += 1
        if i in self.fail:
            raise self.fail.pop(i)
        if self.n_frames is not None and i >= self.n_frames:
            return None
        return [IMAGE, IMAGE]

    def close(self) -> None:
        self.closed = True


def _reader(opener, pairs: queue.Queue, **options) -> tuple[SourceReader, EngineStats, list]:
    stats, opened = EngineStats(), []
    settings = {"realtime": False, "loop": False, "reopen_delay": 0.0} | options
    reader = SourceReader(opener, pairs, threading.Event(), stats, threading.Lock(),
                          opened=lambda size, fps: opened.append((size, fps)), **settings)
    return reader, stats, opened


def _drain(pairs: queue.Queue) -> list[QueuedPair | None]:
    out = []
    while not pairs.empty():
        out.append(pairs.get_nowait())
    return out


def test_a_source_that_cannot_open_is_retried_then_read_to_its_end() -> None:
    sources = [Source(3)]
    attempts = []

    def opener() -> Source:
        attempts.append(1)
        if len(attempts) < 3:
            raise SourceError("camera 0 could not be opened")
        return sources[0]

    pairs: queue.Queue = queue.Queue()
    reader, stats, opened = _reader(opener, pairs)
    reader.run()  # returns: the source ended and does not loop
    items = _drain(pairs)
    assert items[-1] is None and [(i.generation, i.frame) for i in items[:-1]] == [(0, 0), (0, 1), (0, 2)]
    assert all(len(i.images) == 2 for i in items[:-1])
    assert stats.reopens == 1 and stats.error is None and stats.status == "the video ended"
    assert stats.source_status == "read 3" and opened == [((4, 3), 30.0)] and sources[0].closed


def test_a_failed_read_reopens_as_a_new_generation_and_an_end_loops() -> None:
    made = [Source(2, fail={1: SourceError("'left.mp4' ended")}), Source(1), Source(1)]
    pairs: queue.Queue = queue.Queue()

    def opener() -> Source:
        if not made:
            raise SourceError("video 'left.mp4' does not exist")
        return made.pop(0)

    reader, stats, _ = _reader(opener, pairs, loop=True)
    thread = threading.Thread(target=reader.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 5.0
    while made and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.05)
    reader.stop.set()
    thread.join(2.0)
    items = [i for i in _drain(pairs) if i is not None]
    assert [(i.generation, i.frame) for i in items[:3]] == [(0, 0), (1, 0), (2, 0)]
    assert stats.reopens == 1  # a loop is not a reopening, and the last source never opened again
    assert "does not exist" in (stats.error or "") and stats.status == "cannot open the cameras, retrying"


def test_finite_sources_are_paced_at_their_frame_rate() -> None:
    pairs: queue.Queue = queue.Queue()
    reader, _, _ = _reader(lambda: Source(6, fps=50.0), pairs, realtime=None)
    start = time.perf_counter()
    reader.run()
    assert time.perf_counter() - start >= 5 / 50.0 - 0.01
    items = _drain(pairs)
    assert len(items) == 7
    # A paced frame arrives when it is due (as a camera's would), not when it was read ahead of time.
    due = np.array([i.arrival for i in items[:-1]]) - items[0].arrival
    assert np.all(np.abs(due - np.arange(6) / 50.0) < 0.008), due


def test_a_live_source_drops_the_oldest_pair_and_recovers_from_a_lost_camera() -> None:
    source = Source(None, fail={0: LiveError("no frame pair within 1 s")})
    pairs: queue.Queue = queue.Queue(maxsize=1)
    reader, stats, _ = _reader(lambda: source, pairs)
    thread = threading.Thread(target=reader.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 5.0
    while stats.dropped < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    item = pairs.get(timeout=1.0)
    reader.stop.set()
    thread.join(2.0)
    assert not thread.is_alive() and source.closed
    assert stats.dropped >= 2
    assert item is not None and item.frame >= 2  # the newest pair waited, the oldest were dropped
    assert stats.error is None and stats.status == "tracking"  # the lost camera came back
