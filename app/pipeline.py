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
from .calibration.triangulate import confidence_from_error, depth_all, project_all, triangulate
from .chains import SegmentLengths, implausible, place_single_view
from .errors import ArmcapError
from .fit import fit_chains, view_confidence
from .identity import (crowded_twins, find_swaps, fundamental, locate, nearer_twins, placed_on_slivers,
                       shoulders_behind, wrong_views)
from .markers import MARKERS, RGB
from .hold import BACK, EASE, HOLD, PoseHold
from .hold import REST_POSE as _ARM_REST
from .smoothing import OneEuroFilter
from .solve import ARM_BONES, ArmSolver
from .sources import FrameSource, SourceError
from .tracker import Tracker, TrackState
from .types import FloatArray, Image

if TYPE_CHECKING:
    from .calibration.camera import Camera
    from .motion import MotionWriter
    from .protocol.sender import VmcSender, VmcStream

#: Frames triangulated and solved together by an offline run.
BATCH = 32

#: A marker is placed from one view only this many frames after it last had a position, from
#: two views or placed (that position decides between the ray's two crossings).
RECENT = 15
#: A hand or an elbow moves at most this far a frame (body units, a segment's length; the
#: simulator's punches move a hand up to 35): views that meet farther from where it last was
#: are on something else. Not the shoulders: they hardly move, and placed from one view
#: (two spheres' crossing) one can be 100 off, which would turn its next good views away.
STEP = 75.0
_STEPPING = np.array([name.endswith(("hand", "elbow")) for name in MARKERS])
#: Confidence factor of a marker placed from one view (:mod:`armcap.chains`).
SINGLE_VIEW_CONFIDENCE = 0.5

#: The rest pose of every streamed arm bone: arms hanging (:data:`armcap.hold.REST_POSE`).
REST_POSE: dict[str, FloatArray] = {name: _ARM_REST[name].copy() for name in ARM_BONES}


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
        method: the arm solution, ``"twist"`` or ``"minimal"`` (:mod:`armcap.solve`).
        shoulders: also solve and stream ``LeftShoulder``/``RightShoulder``.
        smoothing: ``(min_cutoff Hz, beta)`` of a One Euro filter on the 3D
            markers (:mod:`armcap.smoothing`), or None (off). The frames'
            ``position`` is then the filtered one, which the bones follow.
        hold: seconds a lost bone holds its last rotation (:mod:`armcap.hold`).
        ease: seconds it then takes to ease to the rest pose.
        back: seconds a bone that is found again takes to ease back in.
    """

    def __init__(
        self,
        colours: Mapping[str, RGB],
        calibration: Calibration,
        *,
        particles: int = 1500,
        sigma: float = 30.0,
        seed: int = 0,
        method: str = "twist",
        shoulders: bool = False,
        smoothing: tuple[float, float] | None = None,
        hold: float = HOLD,
        ease: float = EASE,
        back: float = BACK,
    ) -> None:
        self.calibration = calibration
        self.params = calibration.params
        self.tracker = Tracker(colours, n_cameras=len(calibration.cameras), particles=particles, sigma=sigma, seed=seed)
        self.timer = StageTimer()
        self.solver = ArmSolver(method, shoulders=shoulders)
        self.smoother = OneEuroFilter(*smoothing) if smoothing is not None else None
        self.hold = PoseHold(self.solver.bones, hold=hold, ease=ease, back=back)
        self.pose: dict[str, FloatArray] = {k: v.copy() for k, v in zip(self.hold.bones, self.hold.shown)}
        self._last_time = -np.inf
        self._pairs = self.tracker.model.shared_pairs()
        self._fundamental = fundamental(*self.params) if len(self.params) == 2 and self._pairs else None
        self._previous = np.full((len(MARKERS), 3), np.nan)  # each marker's last two-view 3D position
        self._age = np.full(len(MARKERS), np.inf)  # frames since then
        self._placed = np.full((len(MARKERS), 3), np.nan)  # each marker's last position, one view or two
        self._placed_age = np.full(len(MARKERS), np.inf)  # frames since then
        self.lengths = SegmentLengths()  # between the markers, for the checks on them
        self.joint_lengths = SegmentLengths()  # between the joints the chain fit finds (a band is seen off its joint)

    def check_size(self, size: Sequence[int]) -> None:
        """Raise PipelineError unless the calibration is for cameras of ``size``."""
        for cam in self.calibration.cameras:
            if tuple(cam.size) != tuple(size):
                raise PipelineError(
                    f"the calibration is for {cam.size[0]}x{cam.size[1]} images, the videos are {size[0]}x{size[1]}"
                )

    def start(self, images: Sequence[Image]) -> None:
        """Find the markers in a T-pose (raises TrackingError when not found); the pose state starts over."""
        self.tracker.start(images)
        self._restart()

    def _restart(self) -> None:
        self.solver.reset()
        self.hold.reset()
        if self.smoother is not None:
            self.smoother.reset()
        self._last_time = -np.inf

    def track(self, images: Sequence[Image], in_place: bool = False) -> TrackState:
        """Track and triangulate one frame pair (secs. 3.2-3.3, 4.2).

        A view that is what shows of a band behind its same-coloured twin
        (:attr:`TrackState.behind`) is reported but not triangulated. The
        views are checked against each other: same-coloured markers
        swapped in one camera are put back (:func:`find_swaps`), a view that
        does not meet the other in 3D is dropped (:func:`wrong_views`), as is
        the worse view (or both) of a marker whose position breaks its segment
        lengths (:func:`armcap.chains.implausible`), is a hand or an elbow
        more than :data:`STEP` a frame from where it was, or sits on its
        same-coloured twin (:func:`crowded_twins`), a marker one camera sees
        is placed on its ray at its chain neighbour's distance
        (:mod:`armcap.chains`; not reported when that view is a sliver of
        its marker, :func:`placed_on_slivers`), a blob on which two
        same-coloured markers line up goes to the nearer one
        (:func:`nearer_twins`), each lost filter is told where the 3D
        position puts its marker in its camera (:meth:`Tracker.hint`), and
        the tracker how far each marker is from each camera
        (:meth:`Tracker.depth`: how large each band looks, and which of two
        same-coloured markers hides the other, where a shoulder is behind the
        other arm's, :func:`shoulders_behind`).

        ``in_place``: the caller has no further use for the images
        (:meth:`Tracker.update`).
        """
        clock = time.perf_counter
        t0 = clock()
        state = self.tracker.update(images, in_place)
        self.timer.add("track", clock() - t0)
        t1 = clock()
        self._triangulate(state)
        self.timer.add("triangulate", clock() - t1)
        self.timer.frames += 1
        return state

    def _triangulate(self, state: TrackState) -> None:
        """Fill ``state.position`` and ``state.error``, fixing the views first."""
        points = self.calibration.undistort(state.points)  # pinhole pixels, what self.params project to
        if state.behind is not None:  # what shows beside a twin in front: reported, not triangulated
            points = np.where(state.behind[..., None], np.nan, points)
        x, err, _ = triangulate(self.params, points)
        if len(self.params) != 2:
            state.position, state.error, state.pinhole = x, err, points
            return
        if self._fundamental is not None:
            # Where they just were: from two views, else from one. Without the one-view
            # positions a marker one camera has lost could be given any blob on its ray.
            last = np.where((self._age <= 3)[:, None], self._previous, np.nan)
            last = np.where(np.isnan(last) & (self._placed_age <= 3)[:, None], self._placed, last)
            swaps = find_swaps(self.params, self._fundamental, points, last, self._pairs,
                               self.lengths.lengths, current=x)
            for camera, i, j in swaps:
                self._swap_views(state, points, camera, i, j)
            if swaps:
                x, err, _ = triangulate(self.params, points)
        broken = implausible(x, self.lengths.lengths)
        with np.errstate(invalid="ignore"):  # nan: not known where it was
            broken |= _STEPPING & (np.linalg.norm(x - self._placed, axis=1) > STEP * (self._placed_age + 1))
        if self._pairs:
            broken |= crowded_twins(x, self._pairs, self.lengths.lengths, state.shown)
        wrong = wrong_views(self.params, points, err, self._previous, self.lengths.lengths, broken=broken,
                            shown=state.shown)
        if wrong.any():
            for camera, marker in zip(*np.nonzero(wrong)):
                self._drop_view(state, points, int(camera), int(marker))
            x, err, _ = triangulate(self.params, points)
        self.lengths.update(x[None], err[None])
        known = np.isfinite(x[:, 0])
        self._previous[known] = x[known]
        self._age = np.where(known, 0, self._age + 1)
        recent = np.where((self._placed_age <= RECENT)[:, None], self._placed, np.nan)
        x, placed = place_single_view(self.params, points, x, self.lengths.lengths, recent)
        hidden = nearer_twins(self.params, points, x, self._pairs) if self._pairs else []
        if hidden:  # a blob that two same-coloured markers line up on is the nearer one's
            for camera, a, b in hidden:
                self._swap_views(state, points, camera, a, b)
                self._drop_view(state, points, camera, a)
            x, err, _ = triangulate(self.params, points)
            x, placed = place_single_view(self.params, points, x, self.lengths.lengths, recent)
        err[placed] = np.nan
        here = np.isfinite(x[:, 0])
        self._placed[here] = x[here]
        self._placed_age = np.where(here, 0, self._placed_age + 1)
        expected = np.full(state.points.shape, np.nan)  # (c, 6, 2) tracked pixels, for the lost filters
        if state.lost.any():  # most frames have none: no projection to make
            expected = self.calibration.distort(project_all(self.params, x))
            for m in np.flatnonzero(state.lost.all(axis=0)):
                expected[:, m] = self._locate(int(m), x)
        self.tracker.hint(np.where(state.lost[..., None], expected, np.nan))
        depth = depth_all(self.params, x)
        self.tracker.depth(depth, shoulders_behind(depth, self._pairs))
        # A marker placed from a sliver of its band guides the tracker, but is not reported:
        # the bones hold it (:mod:`armcap.hold`).
        rough = placed_on_slivers(placed, points, state.shown)
        state.position, state.error, state.pinhole = np.where(rough[:, None], np.nan, x), err, points

    def _swap_views(self, state: TrackState, points: FloatArray, camera: int, i: int, j: int) -> None:
        """Markers ``i`` and ``j`` trade places in one camera: its filters, and this frame's views of them."""
        self.tracker.swap(camera, i, j)
        for arr in (state.points, state.confidence, state.lost, state.shown, state.behind, points):
            if arr is not None:
                arr[camera, [i, j]] = arr[camera, [j, i]]

    def _drop_view(self, state: TrackState, points: FloatArray, camera: int, marker: int) -> None:
        """One camera's view of a marker is wrong: its filter is lost, and this frame has no view of it."""
        self.tracker.mark_lost(camera, marker)
        state.points[camera, marker], state.confidence[camera, marker] = np.nan, 0.0
        state.lost[camera, marker], state.shown[camera, marker] = True, np.nan
        if state.behind is not None:
            state.behind[camera, marker] = False
        points[camera, marker] = np.nan

    def _locate(self, marker: int, position: FloatArray) -> FloatArray:
        """Where the blobs put a marker both cameras lost: (c, 2) tracked pixels, nan if nowhere."""
        blobs = [self.tracker.blobs(c, marker) for c in range(2)]
        k = max(len(b) for b in blobs)
        padded = np.full((2, k, 2), np.nan)
        for c, b in enumerate(blobs):
            padded[c, : len(b)] = b
        ideal = self.calibration.undistort(padded)
        found = locate(self.params, [ideal[c, : len(b)] for c, b in enumerate(blobs)],
                       marker, position, self.lengths.lengths, self.tracker.model.members(marker))
        if found is None:
            return np.full((2, 2), np.nan)
        _, (i0, i1) = found
        return np.stack([blobs[0][i0], blobs[1][i1]])

    def solve(self, states: Sequence[TrackState], frames: Sequence[int], times: Sequence[float]) -> list[FrameResult]:
        """Triangulate and solve tracked frames, all at once (eqs. 11-19).

        Frames are solved in order: the elbows' hinge carries over near-straight
        arms, the optional smoothing runs on frame times, and a bone that
        cannot be solved holds, then eases to rest (:class:`armcap.hold.PoseHold`).
        Times must increase from call to call; times that go back start the
        pose state over (as :meth:`start` does). Batching many frames costs
        little more than one.
        """
        clock = time.perf_counter
        t0 = clock()
        for s in states:
            if s.position is None:
                self._triangulate(s)
        image = np.stack([s.points for s in states])  # (n, c, 6, 2)
        n = image.shape[0]
        position = np.stack([s.position for s in states])  # type: ignore[misc]  # (n, 6, 3)
        error = np.stack([s.error for s in states])  # type: ignore[misc]  # (n, 6)
        part = np.stack([s.shown for s in states])  # (n, c, 6) how much of its marker each view shows
        # A view of a marker that shows little of itself is less sure (armcap.fit.view_confidence).
        track_conf = view_confidence(np.stack([s.confidence for s in states]), part)  # (n, c, 6)
        seen = np.isfinite(image[..., 0])
        mean_conf = np.where(seen, track_conf, 0.0).sum(axis=1) / np.maximum(seen.sum(axis=1), 1)
        # Two views: the reprojection error says how well they agree; one view: half as sure.
        geometry = np.where(np.isfinite(error), confidence_from_error(error), SINGLE_VIEW_CONFIDENCE)
        confidence = np.where(np.isfinite(position[..., 0]), mean_conf * geometry, 0.0)
        if len(self.params) >= 2 and n:
            pinhole = np.stack([s.pinhole for s in states])  # type: ignore[misc]  # (n, c, 6, 2)
            position = fit_chains(self.params, pinhole, position, self.joint_lengths.lengths[1:].reshape(2, 2),
                                  shown=part)
        self.joint_lengths.update(position, error)
        t1 = clock()
        t = np.asarray(times, dtype=np.float64)
        if np.any(np.diff(t) <= 0) or not np.isfinite(t).all():
            raise PipelineError("frame times must be finite and increase")
        if n and t[0] <= self._last_time:
            self._restart()
        if self.smoother is not None:
            position = self.smoother.filter(t, position)
        shown = self.hold.apply(t, self.solver.solve(position))  # (n, k, 4) in solver.bones order
        results = []
        for i in range(n):
            self.pose = {name: shown[i, b].copy() for b, name in enumerate(self.hold.bones)}
            results.append(FrameResult(frame=int(frames[i]), time=float(times[i]), image=image[i],
                                       position=position[i], confidence=confidence[i],
                                       bones={k: v.copy() for k, v in self.pose.items()}))
        if n:
            self._last_time = float(t[-1])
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
    sender: "VmcSender | VmcStream | None" = None,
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
                sender.send(result.bones, result.time, tracking=result.tracked == len(MARKERS))
                timer.add("send", clock() - t0)
        done += len(results)
        if progress is not None:
            progress(done)

    index = -1
    for index, frames in enumerate(timed_frames(source, timer)):
        if index == 0:
            pipeline.start(frames)
        pending.append(pipeline.track(frames, in_place=True))  # each frame is read once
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
    motion: tuple[int, int] | None = None,
    refine: bool = True,
    intrinsics: "Sequence[Camera | None] | None" = None,
) -> Calibration:
    """Pose calibration (section 4.1), refined with the free motion after it, from a source at the T-pose frame.

    Args:
        motion: the frames ``[start, end)`` of free arm motion (0-based, of
            the whole video); default every frame after the last pose's window.
        refine: refine with the motion (:func:`armcap.calibration.wand.refine_calibration`);
            without it, or when the video ends within the poses' frames
            (and ``motion`` is not given), the result is the pose-only DLT.
        intrinsics: per camera, known intrinsics (ChArUco) or None.

    Raises:
        TrackingError: no T-pose at the first pose frame.
        CalibrationError: the poses give a degenerate calibration, or the
            motion too little to refine with.
    """
    from .calibration.wand import refine_calibration

    tracker = Tracker(colours, n_cameras=2, particles=particles, sigma=sigma, seed=seed)
    first = int(pose_frames[0])
    n_frames = getattr(source, "n_frames", None)
    total = (motion[1] if motion else n_frames if refine and n_frames else int(pose_frames[-1]) + window + 1) - first

    def report(done: int, _total: int) -> None:
        if progress is not None:
            progress(done, max(total, done))

    track, conf = collect_pose_points(source, tracker, pose_frames, window, report)
    relative = np.asarray(pose_frames) - first
    image_points = average_pose_points(track, conf, relative, window=window)
    shared = tracker.model.shared_pairs()
    calib = calibrate_poses(image_points, source.size, shared=shared)
    if not refine:
        return calib
    start, end = motion if motion else (int(pose_frames[-1]) + window + 1, None)
    points, confs = list(track), list(conf)
    # The motion is tracked with the views checked against the pose calibration
    # (Pipeline.track), so mistracked markers rarely reach the refinement.
    checked = Pipeline(colours, calib, particles=particles, sigma=sigma, seed=seed)
    checked.tracker = tracker  # tracking goes on from the poses
    while end is None or first + len(points) < end:
        frames = source.read()
        if frames is None:
            break
        state = checked.track(frames)
        points.append(state.points.copy())
        confs.append(state.confidence.copy())
        report(len(points), total)
    lo, hi = max(start - first, 0), len(points) if end is None else min(end - first, len(points))
    if motion is None and hi - lo < 30:
        return calib  # no free motion recorded: the pose-only calibration
    return refine_calibration(calib, image_points, np.asarray(points[lo:hi]), np.asarray(confs[lo:hi]),
                              shared=shared, intrinsics=intrinsics)
