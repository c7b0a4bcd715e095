"""The live engine: source -> tracking -> triangulation -> arm rotations -> VMC, off the GUI thread.

Two threads: a reader (:class:`armcap.engine_reader.SourceReader`) pulls
frame pairs from the source (paced at the source's frame rate for files and
the simulator, as they come for cameras) and an engine thread tracks, solves
and sends each pair. The UI never waits on either: a listener
(:meth:`Engine.add_listener`) tells it a new frame is ready, and it reads
:meth:`Engine.latest` (the newest images, result and particles) and
:meth:`Engine.stats` (:mod:`armcap.engine_status`). Qt-free.

A source that fails (a camera unplugged, a file gone) is closed, reported in
:attr:`EngineStats.error` and opened again every ``reopen_delay`` seconds
until it works; a file or the simulator that ends starts over when ``loop``.
Every (re)opened source is a new *generation*: tracking restarts from a
T-pose on it (sec. 3.1), as the markers may be anywhere by then.

Without a calibration the engine only tracks (the calibration wizard).
"""

from __future__ import annotations

import functools
import inspect
import queue
import threading
import time
from collections import deque
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .calibration.file import Calibration
from .detect import TrackingError
from .engine_reader import QueuedPair, SourceReader
from .engine_status import EngineStats, Snapshot
from .errors import ArmcapError
from .markers import MARKERS, RGB
from .pipeline import FrameResult, Pipeline
from .sources import FrameSource
from .tracker import Tracker, TrackState
from .types import FloatArray

#: Seconds between two T-pose searches while waiting for one.
TPOSE_RETRY = 0.2
#: Seconds with every marker lost in every camera after which tracking restarts from a T-pose.
LOST_RESTART = 2.0
#: Frame pairs waiting between the reader and the engine: one, so that a pair waits at most one
#: frame's processing (with two, a paced file or the simulator ahead of a slow engine waited two).
QUEUE_DEPTH = 1
#: Frames after tracking starts that the latency statistics leave out.
WARM_FRAMES = 3
#: Latencies kept for the median and 99th percentile.
LATENCY_WINDOW = 600


class EngineError(ArmcapError):
    """An engine that cannot run as asked (e.g. started twice, bad arguments)."""


def _takes_tracking(sender: object) -> bool:
    """Whether ``sender.send`` takes ``tracking=`` (:class:`armcap.protocol.sender.VmcStream` does)."""
    return _class_takes_tracking(type(sender))


@functools.lru_cache(maxsize=16)
def _class_takes_tracking(cls: type) -> bool:
    try:
        return "tracking" in inspect.signature(cls.send).parameters  # type: ignore[attr-defined]
    except (AttributeError, TypeError, ValueError):
        return False


class Engine:
    """Runs a source through tracking (and, with a calibration, solving and VMC).

    Args:
        open_source: called (in the reader thread) to open the source, again
            after every failure or end; raises ArmcapError or OSError when it cannot.
        colours: marker name -> sRGB colour.
        calibration: the cameras' calibration, or None to track only.
        destinations: VMC ``(host, port)`` pairs.
        particles, sigma, seed: the trackers' settings (see :class:`armcap.tracker.Tracker`).
        pipeline_options: more keyword arguments of :class:`armcap.pipeline.Pipeline`
            (e.g. ``smoothing``, as :meth:`armcap.profiles.Profile.pipeline_options` gives).
        sender_factory: opens the VMC sender for a list of destinations (anything
            with ``send(bones, time)`` and ``close()``); :class:`VmcSender` by default.
        realtime: pace a finite source at its frame rate (default: finite sources are paced).
        loop: start a finite source over when it ends (otherwise the engine stops there).
        reopen_delay: seconds between attempts to open a failed source.
        history: frames of tracked points kept for :meth:`recent`.

    Raises:
        EngineError: on bad arguments.
    """

    def __init__(
        self,
        open_source: Callable[[], FrameSource],
        colours: Mapping[str, RGB | str],
        calibration: Calibration | None = None,
        *,
        destinations: Sequence[tuple[str, int]] = (),
        particles: int = 1500,
        sigma: float = 30.0,
        seed: int = 0,
        pipeline_options: Mapping[str, Any] | None = None,
        sender_factory: Callable[[list[tuple[str, int]]], Any] | None = None,
        realtime: bool | None = None,
        loop: bool = True,
        reopen_delay: float = 0.5,
        history: int = 90,
    ) -> None:
        if not callable(open_source):
            raise EngineError("open_source must be a callable that opens the frame source")
        if set(colours) != set(MARKERS):
            raise EngineError(f"colours must name the six markers, got {sorted(colours)}")
        if particles < 1 or not sigma > 0 or reopen_delay < 0 or history < 1:
            raise EngineError("need particles >= 1, sigma > 0, reopen_delay >= 0 and history >= 1")
        self.open_source = open_source
        self.colours = dict(colours)
        self.calibration = calibration
        self.particles, self.sigma, self.seed = int(particles), float(sigma), int(seed)
        self.pipeline_options = {k: v for k, v in dict(pipeline_options or {}).items()
                                 if k not in ("particles", "sigma", "seed")}
        self.sender_factory = sender_factory
        self.realtime, self.loop, self.reopen_delay = realtime, bool(loop), float(reopen_delay)
        self._destinations = [tuple(d) for d in destinations]
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._queue: queue.Queue[QueuedPair | None] = queue.Queue(maxsize=QUEUE_DEPTH)
        self._latest: Snapshot | None = None
        self._listeners: list[Callable[[], None]] = []
        self._stats = EngineStats(destinations=[f"{h}:{p}" for h, p in self._destinations])
        self._latencies: deque[float] = deque(maxlen=LATENCY_WINDOW)
        self._done_times: deque[float] = deque(maxlen=240)
        self._history: deque[tuple[int, FloatArray, FloatArray]] = deque(maxlen=int(history))
        self._history_generation = -1
        self._sending = False
        self._sender_dirty = True
        self._restart = False
        self.size: tuple[int, int] | None = None
        self.fps: float | None = None

    # -- control (any thread) ----------------------------------------------------

    @property
    def running(self) -> bool:
        return any(t.is_alive() for t in self._threads)

    def start(self) -> None:
        """Start the reader and engine threads (does nothing when running)."""
        if self.running:
            return
        self._stop.clear()
        self._queue = queue.Queue(maxsize=QUEUE_DEPTH)
        with self._lock:
            self._stats.running, self._stats.status, self._stats.error = True, "opening the cameras", None
        reader = SourceReader(self.open_source, self._queue, self._stop, self._stats, self._lock,
                              realtime=self.realtime, loop=self.loop, reopen_delay=self.reopen_delay,
                              opened=self._opened)
        self._threads = [threading.Thread(target=reader.run, name="armcap-reader", daemon=True),
                         threading.Thread(target=self._work_loop, name="armcap-engine", daemon=True)]
        for t in self._threads:
            t.start()

    def stop(self, timeout: float = 3.0) -> None:
        """Stop both threads and close the source and the VMC socket."""
        self._stop.set()
        for t in self._threads:
            t.join(timeout)
        self._threads = []
        with self._lock:
            self._stats.running, self._stats.sending, self._stats.status = False, False, "stopped"
            self._stats.fps = 0.0

    @property
    def sending(self) -> bool:
        return self._sending

    def set_sending(self, on: bool) -> None:
        """Send (or stop sending) a VMC bundle per processed frame; needs a calibration."""
        if on and self.calibration is None:
            raise EngineError("cannot stream VMC before the cameras are calibrated")
        self._sending = bool(on)

    def set_destinations(self, destinations: Sequence[tuple[str, int]]) -> None:
        """Where VMC goes from the next frame on."""
        with self._lock:
            self._destinations = [tuple(d) for d in destinations]
            self._stats.destinations = [f"{h}:{p}" for h, p in self._destinations]
            self._sender_dirty = True

    def restart_tracking(self) -> None:
        """Search for a T-pose again from the next frame on."""
        self._restart = True

    def add_listener(self, callback: Callable[[], None]) -> None:
        """Call ``callback()`` (in the engine thread: it must only hand over, e.g. emit a Qt signal)
        after every new :meth:`latest`."""
        with self._lock:
            self._listeners.append(callback)

    def remove_listener(self, callback: Callable[[], None]) -> None:
        """Stop calling ``callback`` (no error when it was not added)."""
        with self._lock:
            if callback in self._listeners:
                self._listeners.remove(callback)

    def latest(self) -> Snapshot | None:
        """The newest processed frame pair (or None before the first)."""
        with self._lock:
            return self._latest

    def stats(self) -> EngineStats:
        """A copy of the current statistics."""
        with self._lock:
            out = self._stats.copy()
        out.sending = self._sending and out.running
        return out

    def latencies(self) -> FloatArray:
        """The last (up to 600) latencies in seconds, arrival to bundle sent (or processed), oldest first."""
        with self._lock:
            return np.asarray(self._latencies, dtype=np.float64)

    def recent(self, n: int) -> tuple[np.ndarray, FloatArray, FloatArray]:
        """The last ``n`` tracked frames of the current tracking run.

        Returns:
            frames : (k,) int, points : (k, c, 6, 2) float, confidence : (k, c, 6) float,
            with k <= n (fewer when tracking started less than n frames ago).
        """
        with self._lock:
            items = list(self._history)[-n:] if n > 0 else []
        if not items:
            return np.zeros(0, int), np.zeros((0, 2, len(MARKERS), 2)), np.zeros((0, 2, len(MARKERS)))
        return (np.array([i[0] for i in items]), np.stack([i[1] for i in items]), np.stack([i[2] for i in items]))

    def __enter__(self) -> "Engine":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- engine thread ---------------------------------------------------------------

    def _opened(self, size: tuple[int, int], fps: float) -> None:
        """The reader opened the source (called in the reader thread)."""
        self.size, self.fps = size, fps

    def _set(self, **values: object) -> None:
        with self._lock:
            for k, v in values.items():
                setattr(self._stats, k, v)

    def _new_tracking(self) -> Pipeline | Tracker:
        if self.calibration is not None:
            pipeline = Pipeline(self.colours, self.calibration, particles=self.particles, sigma=self.sigma,
                                seed=self.seed, **self.pipeline_options)
            if self.size is not None:
                pipeline.check_size(self.size)
            return pipeline
        return Tracker(self.colours, n_cameras=2, particles=self.particles, sigma=self.sigma, seed=self.seed)

    def _work_loop(self) -> None:
        sender = None
        worker: Pipeline | Tracker | None = None
        generation, started, last_try, lost_since, warm = -1, False, -np.inf, None, 0
        seq = 0
        try:
            while not self._stop.is_set():
                try:
                    item = self._queue.get(timeout=0.1)
                except queue.Empty:
                    continue
                if item is None:
                    break
                if item.generation != generation or self._restart:
                    generation, started, last_try, self._restart = item.generation, False, -np.inf, False
                    try:
                        worker = self._new_tracking()
                    except ArmcapError as exc:
                        self._set(error=str(exc), status="calibration does not fit these cameras")
                        worker = None
                if worker is None:
                    continue
                seq += 1
                snap = Snapshot(seq, item.generation, item.frame, item.arrival, item.images)
                now = time.perf_counter()
                if not started:
                    if now - last_try < TPOSE_RETRY:
                        self._publish(snap)
                        continue
                    last_try = now
                    try:
                        worker.start(item.images)
                    except TrackingError as exc:
                        self._set(status="waiting for a T-pose", error=str(exc))
                        self._publish(snap)
                        continue
                    except ValueError as exc:
                        self._set(status="the cameras' images cannot be tracked", error=str(exc))
                        self._publish(snap)
                        continue
                    started, lost_since, warm = True, None, WARM_FRAMES
                    with self._lock:
                        self._history.clear()
                    self._set(status="tracking", error=None)
                state, result = self._process(worker, item)
                snap.state, snap.result = state, result
                snap.particles = result.particles if result is not None else worker.particles  # type: ignore[union-attr]
                sent = False
                if not self._sending and sender is not None:
                    sender.close()  # type: ignore[attr-defined]  # a stream's keep-alive would go on sending
                    sender = None
                if result is not None and self._sending:
                    sender = self._sender(sender)
                    if sender is not None:
                        if _takes_tracking(sender):  # a VmcStream: the OK flag says whether all six are tracked
                            sender.send(result.bones, result.time,  # type: ignore[attr-defined]
                                        tracking=result.tracked == len(MARKERS))
                        else:
                            sender.send(result.bones, result.time)  # type: ignore[attr-defined]
                        sent = True
                done = time.perf_counter()
                if state.lost.all():
                    lost_since = done if lost_since is None else lost_since
                    if done - lost_since > LOST_RESTART:
                        started = False
                        self._set(status="all markers lost: waiting for a T-pose")
                else:
                    lost_since = None
                tracked = result.tracked if result is not None else int((~state.lost).all(axis=0).sum())
                with self._lock:
                    if warm > 0:  # the frames right after a T-pose search waited on it: not the steady latency
                        warm -= 1
                    else:
                        self._latencies.append(done - item.arrival)
                    self._done_times.append(done)
                    self._history.append((item.frame, state.points.copy(), state.confidence.copy()))
                    s = self._stats
                    s.frames += 1
                    s.sent += int(sent)
                    s.tracked = tracked
                    recent = [t for t in self._done_times if t > done - 1.0]
                    s.fps = (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 1 and recent[-1] > recent[0] else 0.0
                    if self._latencies:
                        lat = np.asarray(self._latencies) * 1000.0
                        s.latency_ms = float(np.median(lat))
                        s.latency_p99_ms = float(np.percentile(lat, 99))
                self._publish(snap)
        except Exception as exc:  # the thread must report, not vanish
            self._set(status="stopped by an error", error=f"{type(exc).__name__}: {exc}")
            raise
        finally:
            if sender is not None:
                sender.close()
            with self._lock:
                self._stats.running = False
                if self._stats.status not in ("the video ended", "stopped by an error"):
                    self._stats.status = "stopped"

    def _process(self, worker: Pipeline | Tracker, item: QueuedPair) -> tuple[TrackState, FrameResult | None]:
        if isinstance(worker, Pipeline):
            state = worker.track(item.images)
            t = item.frame / (self.fps or 30.0)
            result = worker.solve([state], [item.frame], [t])[0]
            result.particles = worker.tracker.particles
            return state, result
        return worker.update(item.images), None

    def _sender(self, sender: object) -> object:
        from .protocol.sender import VmcSender
        with self._lock:
            dirty, dests = self._sender_dirty, list(self._destinations)
            self._sender_dirty = False
        if dirty or sender is None:
            if sender is not None:
                sender.close()  # type: ignore[attr-defined]
            if not dests:
                self._set(error="no VMC destination set")
                return None
            try:
                return (self.sender_factory or VmcSender)(dests)  # type: ignore[arg-type]
            except ArmcapError as exc:
                self._set(error=str(exc))
                return None
        return sender

    def _publish(self, snap: Snapshot) -> None:
        with self._lock:
            self._latest = snap
            listeners = list(self._listeners)
        for callback in listeners:
            callback()


_SESSIONS: dict[tuple[str, int], Any] = {}


def simulator_session(scenario: str = "slow", seed: int = 0) -> Any:
    """The simulator session for (scenario, seed), made once per process (its renderers are costly)."""
    key = (scenario, int(seed))
    if key not in _SESSIONS:
        from .sim import Session
        _SESSIONS[key] = Session(scenario=scenario, seed=seed)
    return _SESSIONS[key]


def source_opener(cameras: Sequence[Any], *, scenario: str = "slow", seed: int = 0) -> Callable[[], FrameSource]:
    """What an :class:`Engine` opens for two :class:`armcap.live.CameraConfig` (a profile's cameras).

    Two ``"sim"`` cameras are the simulator (one session, made on first use,
    played from its start each time); two video files are a frame-aligned
    :class:`armcap.sources.VideoPair`; camera indices (or a mix) are a
    :class:`armcap.live.LivePair`.

    Raises:
        EngineError: not two cameras, or the simulator paired with something else.
    """
    from .live import LivePair
    from .sources import SimulatorSource, VideoPair

    cams = list(cameras)
    if len(cams) != 2:
        raise EngineError(f"two cameras are needed, got {len(cams)}")
    sims = [bool(getattr(c, "is_simulator", False)) for c in cams]
    if any(sims):
        if not all(sims):
            raise EngineError("the simulator stands in for both cameras: choose it for the left and the right")
        def open_sim() -> FrameSource:
            return SimulatorSource(simulator_session(scenario, seed))
        return open_sim
    if all(getattr(c, "is_file", False) for c in cams):
        return lambda: VideoPair([c.source for c in cams])
    return lambda: LivePair(cams)


__all__ = ["LATENCY_WINDOW", "LOST_RESTART", "QUEUE_DEPTH", "TPOSE_RETRY", "WARM_FRAMES", "Engine", "EngineError",
           "EngineStats", "Snapshot", "simulator_session", "source_opener"]
