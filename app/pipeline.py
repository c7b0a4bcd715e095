"""The stages joined: frames -> tracking -> triangulation -> arm rotations.

:class:`Pipeline` holds the only per-session state (the trackers and the last
good pose); everything it calls takes arrays and returns arrays. It times
each stage, so the benchmark and the status line can say where time goes.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Iterator, Mapping, Sequence

import numpy as np

from .calibration.file import Calibration
from .calibration.poses import average_pose_points, calibrate_poses
from .calibration.triangulate import confidence_from_error, triangulate
from .errors import ArmcapError
from .identity import AGREE_PX, find_swaps, fundamental
from .markers import MARKERS, RGB
from .solve import ARM_BONES, solve_arms_batch
from .sources import FrameSource, SourceError
from .tracker import Tracker, TrackState
from .types import FloatArray, Image

if TYPE_CHECKING:
    from .motion import MotionWriter
    from .protocol.sender import VmcSender

#: Frames triangulated and solved together by an offline run.
BATCH = 32

#: The rest pose (T-pose) of every streamed bone.
REST_POSE: dict[str, FloatArray] = {name: np.array([0.0, 0.0, 0.0, 1.0]) for name in ARM_BONES}


class PipelineError(ArmcapError):
    """A session that cannot be processed (e.g. calibration for other cameras)."""


@dataclass
class StageTimer:
    """Accumulated wall time per stage, in seconds."""

    totals: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    frames: int = 0

    def add(self, stage: str, seconds: float) -> None:
        self.totals[stage] += seconds

    def per_frame_ms(self) -> dict[str, float]:
        """Mean milliseconds per frame of each stage."""
        n = max(self.frames, 1)
        return {stage: 1000.0 * t / n for stage, t in self.totals.items()}


@dataclass
class FrameResult:
    """One processed frame.

    Attributes:
        image : (c, 6, 2) float, tracked pixel positions, nan where lost.
        position : (6, 3) float, body-frame positions, nan where not triangulated.
        confidence : (6,) float in [0, 1].
        bones: bone name -> (4,) quaternion, Unity convention, as streamed.
        particles : (c, 6, n, 2) float, the trackers' particles (for drawing).
    """

    frame: int
    time: float
    image: FloatArray
    position: FloatArray
    confidence: FloatArray
    bones: dict[str, FloatArray]
    particles: FloatArray | None = None

    @property
    def tracked(self) -> int:
        """How many markers have a 3D position."""
        return int(np.isfinite(self.position).all(axis=1).sum())


class Pipeline:
    """Tracks, triangulates and solves frame after frame.

    Args:
        colours: marker name -> sRGB colour.
        calibration: the cameras' calibration.
        particles: particles per marker per camera.
        sigma: the likelihood's sigma (eq. 3).
        seed: the particle filters' random seed.
    """

    def __init__(
        self,
        colours: Mapping[str, RGB],
        calibration: Calibration,
        *,
        particles: int = 1500,
        sigma: float = 30.0,
        seed: int = 0,
    ) -> None:
        self.calibration = calibration
        self.params = calibration.params
        self.tracker = Tracker(colours, n_cameras=len(calibration.cameras), particles=particles, sigma=sigma, seed=seed)
        self.timer = StageTimer()
        self.pose: dict[str, FloatArray] = {k: v.copy() for k, v in REST_POSE.items()}
        self._pairs = self.tracker.model.shared_pairs()
        self._pair_markers = np.array(sorted({m for pair in self._pairs for m in pair}), dtype=np.intp)
        self._fundamental = fundamental(*self.params) if len(self.params) == 2 and self._pairs else None
        self._previous = np.full((len(MARKERS), 3), np.nan)

    def check_size(self, size: Sequence[int]) -> None:
        """Raise PipelineError unless the calibration is for cameras of ``size``."""
        for cam in self.calibration.cameras:
            if tuple(cam.size) != tuple(size):
                raise PipelineError(
                    f"the calibration is for {cam.size[0]}x{cam.size[1]} images, the videos are {size[0]}x{size[1]}"
                )

    def start(self, images: Sequence[Image]) -> None:
        """Find the markers in a T-pose (raises TrackingError when not found)."""
        self.tracker.start(images)

    def track(self, images: Sequence[Image]) -> TrackState:
        """Track one frame pair (secs. 3.2-3.3), same-coloured markers checked across the cameras."""
        t0 = time.perf_counter()
        state = self.tracker.update(images)
        if self._fundamental is not None:
            for camera, i, j in find_swaps(self.params, self._fundamental, state.points, self._previous, self._pairs):
                self.tracker.swap(camera, i, j)
                for arr in (state.points, state.confidence, state.lost):
                    arr[camera, [i, j]] = arr[camera, [j, i]]
            self._remember(state)
        self.timer.add("track", time.perf_counter() - t0)
        self.timer.frames += 1
        return state

    def _remember(self, state: TrackState) -> None:
        """Keep the last known 3D position of the shared-colour markers (for :func:`find_swaps`)."""
        ids = self._pair_markers
        x, err, _ = triangulate(self.params, state.points[:, ids])
        good = np.isfinite(x[:, 0]) & (err < 2.0 * AGREE_PX)
        self._previous[ids[good]] = x[good]

    def solve(self, states: Sequence[TrackState], frames: Sequence[int], times: Sequence[float]) -> list[FrameResult]:
        """Triangulate and solve tracked frames, all at once (eqs. 11-19).

        Frames are independent here but for the held pose: a bone that cannot
        be solved in a frame keeps its last good rotation, in frame order.
        Batching many frames costs little more than one.
        """
        clock = time.perf_counter
        t0 = clock()
        image = np.stack([s.points for s in states])  # (n, c, 6, 2)
        n, c = image.shape[:2]
        flat, error, _ = triangulate(self.params, image.transpose(1, 0, 2, 3).reshape(c, n * len(MARKERS), 2))
        position = flat.reshape(n, len(MARKERS), 3)
        error = error.reshape(n, len(MARKERS))
        track_conf = np.stack([s.confidence for s in states])  # (n, c, 6)
        seen = np.isfinite(image[..., 0])
        mean_conf = np.where(seen, track_conf, 0.0).sum(axis=1) / np.maximum(seen.sum(axis=1), 1)
        confidence = np.where(np.isfinite(position[..., 0]), mean_conf * confidence_from_error(error), 0.0)
        t1 = clock()
        quats = solve_arms_batch(position)  # (n, 4, 4) in ARM_BONES order
        results = []
        for i in range(n):
            for b, name in enumerate(ARM_BONES):
                if np.all(np.isfinite(quats[i, b])):
                    self.pose[name] = quats[i, b]
            results.append(FrameResult(frame=int(frames[i]), time=float(times[i]), image=image[i],
                                       position=position[i], confidence=confidence[i],
                                       bones={k: v.copy() for k, v in self.pose.items()}))
        self.timer.add("triangulate", t1 - t0)
        self.timer.add("solve", clock() - t1)
        return results

    def step(self, images: Sequence[Image], frame: int, t: float) -> FrameResult:
        """Process one frame pair: track, triangulate, solve."""
        result = self.solve([self.track(images)], [frame], [t])[0]
        result.particles = self.tracker.particles
        return result


@dataclass
class RunStats:
    """What a run over a whole source did."""

    frames: int
    seconds: float
    triangulated: int  # marker positions triangulated, summed over frames

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    @property
    def triangulated_fraction(self) -> float:
        return self.triangulated / (len(MARKERS) * self.frames) if self.frames else 0.0


def run_source(
    source: FrameSource,
    pipeline: Pipeline,
    *,
    writer: "MotionWriter | None" = None,
    sender: "VmcSender | None" = None,
    realtime: bool = False,
    progress: Callable[[int], None] | None = None,
) -> RunStats:
    """Process every frame of ``source`` from a T-pose at its first frame.

    Frames are tracked one by one and triangulated, solved, written and sent
    :data:`BATCH` at a time (one at a time with ``realtime``), in order.

    Args:
        source: the frame pairs.
        pipeline: a fresh pipeline for the source's cameras.
        writer: where each frame's record goes, if anywhere.
        sender: where each frame's VMC bundle goes, if anywhere.
        realtime: pace the sender at the source's frame rate.
        progress: optional callable(frames done).

    Raises:
        TrackingError: no T-pose in the first frame.
        SourceError: the videos have no frames, or end unevenly.
    """
    from .motion import frame_record

    timer = pipeline.timer
    clock = time.perf_counter
    start = clock()
    triangulated = 0
    chunk = 1 if realtime else BATCH
    pending: list[TrackState] = []
    done = 0

    def flush() -> None:
        nonlocal triangulated, done
        if not pending:
            return
        indices = range(done, done + len(pending))
        results = pipeline.solve(pending, list(indices), [i / source.fps for i in indices])
        pending.clear()
        for result in results:
            triangulated += result.tracked
            if writer is not None:
                t0 = clock()
                writer.write(frame_record(result.frame, result.time, result.image, result.position,
                                          result.confidence, result.bones))
                timer.add("write", clock() - t0)
            if sender is not None:
                if realtime and (delay := start + result.time - clock()) > 0:
                    time.sleep(delay)
                t0 = clock()
                sender.send(result.bones, result.time)
                timer.add("send", clock() - t0)
        done += len(results)
        if progress is not None:
            progress(done)

    index = -1
    for index, frames in enumerate(timed_frames(source, timer)):
        if index == 0:
            pipeline.start(frames)
        pending.append(pipeline.track(frames))
        if len(pending) >= chunk:
            flush()
    flush()
    if index < 0:
        raise SourceError("the videos have no frames")
    return RunStats(frames=index + 1, seconds=clock() - start, triangulated=triangulated)


def timed_frames(source: FrameSource, timer: StageTimer) -> Iterator[list[Image]]:
    """Iterate a source's frames, adding the wait for each to the ``decode`` stage."""
    while True:
        t0 = time.perf_counter()
        frames = source.read()
        timer.add("decode", time.perf_counter() - t0)
        if frames is None:
            return
        yield frames


def collect_pose_points(
    source: FrameSource,
    tracker: Tracker,
    pose_frames: Sequence[int],
    window: int = 5,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Track from the T-pose at ``pose_frames[0]`` through the last pose.

    The source must start at ``pose_frames[0]``.

    Args:
        source: frames from the first pose frame on.
        tracker: a fresh tracker; started here on the T-pose.
        pose_frames: the four pose frames, increasing.
        window: frames either side of each pose frame that the average uses.
        progress: optional callable(done, total).

    Returns:
        track : (n, c, 6, 2) float, tracked positions from ``pose_frames[0]``.
        confidence : (n, c, 6) float.
    """
    first, last = int(pose_frames[0]), int(pose_frames[-1]) + window
    total = last - first + 1
    points, confs = [], []
    for i in range(total):
        frames = source.read()
        if frames is None:
            break
        if i == 0:
            tracker.start(frames)
        state = tracker.update(frames)
        points.append(state.points.copy())
        confs.append(state.confidence.copy())
        if progress is not None:
            progress(i + 1, total)
    return np.asarray(points), np.asarray(confs)


def calibrate_session(
    source: FrameSource,
    colours: Mapping[str, RGB],
    pose_frames: Sequence[int],
    *,
    particles: int = 1500,
    sigma: float = 30.0,
    seed: int = 0,
    window: int = 5,
    progress: Callable[[int, int], None] | None = None,
) -> Calibration:
    """Pose calibration (section 4.1) from a source positioned at the T-pose frame.

    Raises:
        TrackingError: no T-pose at the first pose frame.
        CalibrationError: the poses give a degenerate calibration.
    """
    tracker = Tracker(colours, n_cameras=2, particles=particles, sigma=sigma, seed=seed)
    track, conf = collect_pose_points(source, tracker, pose_frames, window, progress)
    relative = np.asarray(pose_frames) - int(pose_frames[0])
    image_points = average_pose_points(track, conf, relative, window=window)
    return calibrate_poses(image_points, source.size, shared=tracker.model.shared_pairs())
