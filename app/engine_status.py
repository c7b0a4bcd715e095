"""What an :class:`armcap.engine.Engine` shows the UI: its newest frame pair and its statistics.

The UI polls both from a timer (:meth:`armcap.engine.Engine.latest`,
:meth:`armcap.engine.Engine.stats`); the engine's threads fill them in.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from .pipeline import FrameResult
from .tracker import TrackState
from .types import FloatArray, Image


@dataclass
class Snapshot:
    """The newest processed frame pair, for drawing.

    Attributes:
        seq: increases by one per processed pair (the UI redraws when it changes).
        generation: which opening of the source the frame came from.
        frame: index of the frame within its generation.
        arrival: ``time.perf_counter()`` when the pair arrived from the source.
        images: one ``(h, w, 3) uint8`` BGR image per camera.
        state: the tracker's output, None while waiting for a T-pose.
        result: the solved frame (positions, bones, particles), None while waiting.
        particles : (c, 6, n, 2) float or None.
    """

    seq: int
    generation: int
    frame: int
    arrival: float
    images: list[Image]
    state: TrackState | None = None
    result: FrameResult | None = None
    particles: FloatArray | None = None


@dataclass
class EngineStats:
    """What the engine is doing, for the tray tooltip and the preview.

    Attributes:
        running: the threads are up.
        sending: VMC bundles are being sent.
        status: one short line ("tracking", "waiting for a T-pose", ...).
        error: the last source or tracking problem, None when all is well.
        fps: frame pairs processed per second over the last second.
        tracked: markers with a 3D position (calibrated) or seen by every camera (not).
        latency_ms: median ms from a pair's arrival to its bundle sent (or processed).
        latency_p99_ms: 99th percentile of the same.
        frames: pairs processed; sent: bundles sent; dropped: pairs skipped to keep up.
        reopens: times the source was opened again after it failed (not counting loops).
        source_status: the source's own status line, when it has one (live cameras).
        destinations: where VMC goes, ``"host:port"``.
    """

    running: bool = False
    sending: bool = False
    status: str = "stopped"
    error: str | None = None
    fps: float = 0.0
    tracked: int = 0
    latency_ms: float = float("nan")
    latency_p99_ms: float = float("nan")
    frames: int = 0
    sent: int = 0
    dropped: int = 0
    reopens: int = 0
    source_status: str | None = None
    destinations: list[str] = field(default_factory=list)

    def copy(self) -> EngineStats:
        """A copy that later changes to this one do not reach (the destinations list included)."""
        out = dataclasses.replace(self)
        out.destinations = list(self.destinations)
        return out
