"""Pairing two cameras' frames by capture time (no threads: :class:`armcap.live.LivePair` locks it).

Two frames pair when their ``time.monotonic()`` stamps at grab are within a
tolerance, half a frame period by default; a frame left with no partner is
*unpaired*; a pair pushed out of the reader's queue before it was read is
*dropped* (both its frames).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from .types import Image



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
