"""Camera calibration from four held poses (paper sec. 4.1.2).

The performer holds the four poses of the interface page in turn; the
markers' image positions in each pose, paired with the poses' body-frame
target coordinates (shoulder width 100, upper arm 75, forearm 75), give
each camera's DLT (eqs. 6-10). The paper uses the two hands of each pose
(eight points); every other marker seen is used as well: the elbows add
eight more, and the shoulders, whose targets are the same in every pose,
add one point each (their observations in the four poses are merged by the
median, so they neither count nor weigh four times).
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np
import numpy.typing as npt

from armcap.markers import MARKERS
from armcap.types import FloatArray

from .dlt import MIN_POINTS, MIN_THICKNESS, CalibrationError, reprojection_errors, solve_dlt
from .file import Calibration, CameraCalibration, camera_name, now_iso

#: A calibration point that the DLT of the other points misses by more than
#: this many pixels is an outlier. Real bodies and poses held a few degrees
#: off put points off the nominal targets' DLT, and the arms-forward hands,
#: the only points that far forward, are missed by up to about 35 px when
#: left out (measured on the simulator); a marker tracked onto the wrong spot
#: is off by far more.
OUTLIER_PX = 60.0
#: ... and dropping it must cut the RMS error of the rest below this fraction.
RMS_GAIN = 0.5

#: The left side's (shoulder, elbow, hand) targets of poses 1-4 (interface page).
_LEFT_TARGETS = np.array(
    [
        [[50, 0, 0], [125, 0, 0], [200, 0, 0]],  # 1 T-pose
        [[50, 0, 0], [50, 0, 75], [50, 0, 150]],  # 2 forward
        [[50, 0, 0], [50, 75, 0], [50, 150, 0]],  # 3 up
        [[50, 0, 0], [50, -75, 0], [50, -75, 75]],  # 4 elbows in
    ],
    dtype=np.float64,
)


def _pose_targets() -> FloatArray:
    mirror = np.array([-1.0, 1.0, 1.0])
    by_name = {}
    for j, part in enumerate(("shoulder", "elbow", "hand")):
        by_name[f"left_{part}"] = _LEFT_TARGETS[:, j]
        by_name[f"right_{part}"] = _LEFT_TARGETS[:, j] * mirror
    return np.stack([by_name[name] for name in MARKERS], axis=1)


#: (4, 6, 3) float: body-frame target of each marker (MARKERS order) in poses 1-4.
POSE_TARGETS: FloatArray = _pose_targets()
POSE_TARGETS.setflags(write=False)

#: Frames on each side of a pose frame that :func:`average_pose_points` uses.
POSE_WINDOW = 5
#: Tracker confidence below which a frame's marker position is not used.
MIN_CONFIDENCE = 0.5
#: Views of the free motion whose tracker confidence is under this are left out. The confidence
#: counts the particles near the reference colour, which a band sharing its colour with another
#: reaches less under a light unlike the other's: at 0.5 (the poses' threshold), the left elbow of
#: ``bench_calibration.py``'s slow seed 1 session never reached the adjustment, whose focal
#: lengths then came out 12-13% long.
MOTION_CONFIDENCE = 0.3
#: Fraction of a window's frames that must see a marker reliably.
MIN_FRACTION = 0.5


def average_pose_points(
    track: npt.ArrayLike,
    confidence: npt.ArrayLike | None,
    pose_frames: Sequence[int] | npt.ArrayLike,
    window: int = POSE_WINDOW,
    min_confidence: float = MIN_CONFIDENCE,
    min_fraction: float = MIN_FRACTION,
) -> FloatArray:
    """Robust image position of every marker in every pose.

    For pose k, the frames ``pose_frames[k] - window .. pose_frames[k] +
    window`` (clipped to the track) whose marker is finite and at least
    ``min_confidence`` are kept; the position is their median, or nan when
    fewer than ``min_fraction`` of the window's frames (and at least one)
    qualify.

    Args:
        track: (n_frames, c, 6, 2) float, tracked pixel positions, nan = lost.
        confidence: (n_frames, c, 6) float in [0, 1], or None to use every
            finite position.
        pose_frames: (4,) int, the frame at which pose k is held (0-based).
        window: frames on each side of a pose frame.
        min_confidence: see above.
        min_fraction: see above.

    Returns:
        (4, c, 6, 2) float, nan where a marker was not reliably seen.

    Raises:
        ValueError: on bad shapes.
        CalibrationError: when a pose frame lies outside the track.
    """
    tr = np.asarray(track, dtype=np.float64)
    if tr.ndim != 4 or tr.shape[2:] != (len(MARKERS), 2):
        raise ValueError(f"track must have shape (n_frames, c, 6, 2), got {tr.shape}")
    n = tr.shape[0]
    if confidence is None:
        conf = np.ones(tr.shape[:3])
    else:
        conf = np.asarray(confidence, dtype=np.float64)
        if conf.shape != tr.shape[:3]:
            raise ValueError(f"confidence must have shape {tr.shape[:3]}, got {conf.shape}")
    frames = np.asarray(pose_frames)
    if frames.shape != (4,) or not np.issubdtype(frames.dtype, np.integer):
        raise ValueError(f"pose_frames must be 4 integers, got {pose_frames!r}")
    for k, f in enumerate(frames):
        if not 0 <= f < n:
            raise CalibrationError(f"pose {k + 1} frame {int(f)} is outside the video's {n} frames")
    if window < 0:
        raise ValueError(f"window must be >= 0, got {window}")
    offsets = np.arange(-window, window + 1)
    idx = frames[:, None] + offsets[None, :]  # (4, L)
    inside = (idx >= 0) & (idx < n)
    pts = tr[np.clip(idx, 0, n - 1)]  # (4, L, c, 6, 2)
    good = inside[:, :, None, None] & np.isfinite(pts).all(axis=-1) & (conf[np.clip(idx, 0, n - 1)] >= min_confidence)
    pts = np.where(good[..., None], pts, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-nan slices -> nan
        med = np.nanmedian(pts, axis=1)  # (4, c, 6, 2)
    need = np.maximum(1, np.ceil(min_fraction * inside.sum(axis=1)))  # (4,)
    enough = good.sum(axis=1) >= need[:, None, None]
    return np.where(enough[..., None], med, np.nan)


def _merge_repeated(world: FloatArray, image: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Merge observations of the same 3D target into one point (median).

    Args:
        world: (n, 3) float targets, possibly repeated.
        image: (n, 2) float, nan = unseen.

    Returns:
        the distinct seen targets (k, 3) and their merged images (k, 2).
    """
    unique, inverse = np.unique(world, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    seen = np.isfinite(image).all(axis=1)
    merged = np.full((len(unique), 2), np.nan)
    for g in np.unique(inverse[seen]):
        merged[g] = np.median(image[seen & (inverse == g)], axis=0)
    keep = np.isfinite(merged).all(axis=1)
    return unique[keep], merged[keep]


def _rms(world: FloatArray, image: FloatArray, min_thickness: float) -> float:
    p = solve_dlt(world, image, min_thickness=min_thickness)
    return float(np.sqrt(np.mean(reprojection_errors(p, world, image) ** 2)))


def reject_outliers(
    world: FloatArray, image: FloatArray, outlier_px: float, min_thickness: float = MIN_THICKNESS
) -> tuple[FloatArray, FloatArray, int]:
    """Drop calibration points that the other points' DLT does not predict.

    A marker tracked onto the wrong spot at a pose (a shared colour, an
    occlusion) gives a point tens or hundreds of pixels off, which a least
    squares DLT would spread over every camera parameter. Each round, every
    point is predicted by the DLT of all the others (leave one out); the worst
    one goes if it is off by more than ``outlier_px``. Points the target
    mismatch of a real body puts a few pixels off stay, and so does a point
    whose removal does not at least halve the others' RMS error.

    Args:
        world: (n, 3) float distinct targets.
        image: (n, 2) float their image points.
        outlier_px: how far a left-out point may miss before it is dropped.
        min_thickness: coplanarity threshold of :func:`solve_dlt`.

    Returns:
        the kept world (k, 3) and image (k, 2) points and how many were dropped.
    """
    dropped = 0
    while len(world) > MIN_POINTS + 1:
        misses = np.zeros(len(world))
        for i in range(len(world)):
            keep = np.arange(len(world)) != i
            try:
                p = solve_dlt(world[keep], image[keep], min_thickness=min_thickness)
            except CalibrationError:
                continue  # without this point the rest is degenerate: it must stay
            misses[i] = reprojection_errors(p, world[i:i + 1], image[i:i + 1])[0]
        worst = int(np.argmax(misses))
        if not misses[worst] > outlier_px:
            break
        keep = np.arange(len(world)) != worst
        # A correct point far from the others also has a large leave-one-out
        # miss; only a point that spoils the fit of all the others is an outlier.
        if _rms(world[keep], image[keep], min_thickness) > RMS_GAIN * _rms(world, image, min_thickness):
            break
        world, image, dropped = world[keep], image[keep], dropped + 1
    return world, image, dropped


def resolve_shared(
    image_points: FloatArray,
    shared: Sequence[tuple[int, int]],
    targets: FloatArray,
    min_thickness: float = MIN_THICKNESS,
) -> FloatArray:
    """Undo identity swaps of markers that share a colour, in one camera.

    A tracker can follow the wrong one of two same-coloured markers (paper
    sec. 3.3 names it as the failure it cannot recover). At a pose the two
    image points may therefore belong to each other's targets. Every
    combination of swapping or not, per pose and per shared pair that is
    seen there, is solved by the DLT; the one that fits best is kept (the
    unswapped one wins ties). A swap of markers tens of pixels apart moves
    points far more than any error of proportions or pose.

    Args:
        image_points : (4, 6, 2) float, one camera's pose points, nan = unseen.
        shared: pairs of marker indices that share a colour.
        targets : (4, 6, 3) float.
        min_thickness: coplanarity threshold of :func:`solve_dlt`.

    Returns:
        (4, 6, 2) float, the image points with the best assignment.
    """
    toggles = [(k, i, j) for k in range(4) for i, j in shared
               if np.isfinite(image_points[k, [i, j]]).all(axis=-1).any()]
    if not toggles:
        return image_points
    best, best_rms = image_points, np.inf
    for mask in range(1 << len(toggles)):
        trial = image_points.copy()
        for bit, (k, i, j) in enumerate(toggles):
            if mask >> bit & 1:
                trial[k, [i, j]] = trial[k, [j, i]]
        world, image = _merge_repeated(targets.reshape(-1, 3), trial.reshape(-1, 2))
        if len(world) < MIN_POINTS:
            continue
        try:
            rms = _rms(world, image, min_thickness)
        except CalibrationError:
            continue
        if rms < best_rms - 1e-9:
            best, best_rms = trial, rms
    return best


def _sizes(size: Sequence[int] | Sequence[Sequence[int]], c: int) -> list[tuple[int, int]]:
    arr = np.asarray(size)
    if arr.shape == (2,):
        return [(int(arr[0]), int(arr[1]))] * c
    if arr.shape == (c, 2):
        return [(int(w), int(h)) for w, h in arr]
    raise ValueError(f"size must be (w, h) or one (w, h) per camera, got {size!r}")


def calibrate_poses(
    image_points: npt.ArrayLike,
    size: Sequence[int] | Sequence[Sequence[int]],
    targets: npt.ArrayLike = POSE_TARGETS,
    min_thickness: float = MIN_THICKNESS,
    outlier_px: float = OUTLIER_PX,
    shared: Sequence[tuple[int, int]] = (),
) -> Calibration:
    """Calibrate every camera from the markers' images in the four poses.

    Per camera: every (pose, marker) target with a finite image point,
    same-colour swaps undone (:func:`resolve_shared`), repeated targets (the
    shoulders) merged, outliers dropped (:func:`reject_outliers`), solved by
    :func:`solve_dlt`.

    Args:
        image_points: (4, c, 6, 2) float, pixel position of each marker in
            each pose and camera, nan = unseen (:func:`average_pose_points`).
        size: (w, h) of all cameras, or (c, 2) one per camera.
        targets: (4, 6, 3) float body-frame targets, default
            :data:`POSE_TARGETS`.
        min_thickness: coplanarity threshold passed to :func:`solve_dlt`.
        outlier_px: leave-one-out miss beyond which a point is dropped.
        shared: pairs of marker indices that share a colour (their identities
            may be swapped at a pose).

    Returns:
        the :class:`Calibration`, method ``"poses-dlt"``, with each
        camera's RMS reprojection error and number of distinct points.

    Raises:
        ValueError: on bad shapes.
        CalibrationError: one line naming the camera, e.g. "camera 1
            (left): only 5 calibration points seen, 6 or more are needed",
            or coplanar points / a degenerate system.
    """
    img = np.asarray(image_points, dtype=np.float64)
    if img.ndim != 4 or img.shape[0] != 4 or img.shape[2:] != (len(MARKERS), 2):
        raise ValueError(f"image_points must have shape (4, c, 6, 2), got {img.shape}")
    tgt = np.asarray(targets, dtype=np.float64)
    if tgt.shape != (4, len(MARKERS), 3):
        raise ValueError(f"targets must have shape (4, 6, 3), got {tgt.shape}")
    c = img.shape[1]
    sizes = _sizes(size, c)
    cameras = []
    for k in range(c):
        label = f"camera {k + 1} ({camera_name(k)})"
        points = resolve_shared(img[:, k], shared, tgt, min_thickness)
        world, image = _merge_repeated(tgt.reshape(-1, 3), points.reshape(-1, 2))
        if len(world) < MIN_POINTS:
            raise CalibrationError(
                f"{label}: only {len(world)} calibration points seen, {MIN_POINTS} or more are needed"
            )
        try:
            world, image, dropped = reject_outliers(world, image, outlier_px, min_thickness)
            p = solve_dlt(world, image, min_thickness=min_thickness)
        except CalibrationError as exc:
            per_pose = np.isfinite(img[:, k]).all(axis=-1).sum(axis=1)
            raise CalibrationError(
                f"{label}: {exc} (markers seen in poses 1-4: {', '.join(str(int(v)) for v in per_pose)})"
            ) from None
        err = reprojection_errors(p, world, image)
        cameras.append(CameraCalibration(p, sizes[k], float(np.sqrt(np.mean(err**2))), len(world), dropped))
    return Calibration(cameras=cameras, created=now_iso(), method="poses-dlt")


def pose_residuals(calib: Calibration, image_points: npt.ArrayLike, targets: npt.ArrayLike = POSE_TARGETS) -> FloatArray:
    """Reprojection error of every pose marker, for reports and debugging.

    Args:
        calib: the calibration.
        image_points: (4, c, 6, 2) float, nan = unseen.
        targets: (4, 6, 3) float.

    Returns:
        (4, c, 6) float pixels, nan where unseen.
    """
    img = np.asarray(image_points, dtype=np.float64)
    tgt = np.asarray(targets, dtype=np.float64).reshape(-1, 3)
    if img.ndim != 4 or img.shape[1] != len(calib.cameras):
        raise ValueError(f"image_points must have shape (4, {len(calib.cameras)}, 6, 2), got {img.shape}")
    out = np.empty(img.shape[:3])
    for k, cam in enumerate(calib.cameras):
        out[:, k] = reprojection_errors(cam.dlt, tgt, img[:, k].reshape(-1, 2)).reshape(4, -1)
    return out
