"""Calibration refined from free arm motion: the arms as a calibration wand.

The pose-only DLT (:mod:`.poses`, paper sec. 4.1.2) is the starting point:
each camera's DLT becomes the nearest webcam model (:func:`.camera.from_dlt`;
or ChArUco intrinsics with the DLT's pose). Then the frames of free motion,
same-colour identity swaps put back (:func:`armcap.identity.find_swaps`),
are bundle-adjusted (:mod:`.bundle`), and the four poses, reconstructed by
the adjusted cameras, only fix the body frame (:mod:`.similarity`).
"""

from __future__ import annotations

import warnings
from typing import Sequence

import numpy as np
import numpy.typing as npt

from armcap.markers import MARKERS
from armcap.types import FloatArray, check_shape

from .bundle import MAX_FRAMES, NOMINAL_LENGTHS, SEGMENT_NAMES, SEGMENTS, bundle_adjust, select_frames
from .camera import Camera, from_dlt, undistort_points
from .dlt import CalibrationError
from .file import Calibration, CameraCalibration, now_iso
from .poses import MOTION_CONFIDENCE, POSE_TARGETS
from .report import CalibrationReport, advise
from .similarity import apply, body_similarity, to_body
from .triangulate import triangulate

METHOD = "poses-motion-bundle"
#: Pose points whose triangulation misses by more than this (px) are left out of the body frame.
POSE_AGREE_PX = 15.0
#: Pose points farther than this (body units) from their target after a first fit are left out.
POSE_OUTLIER = 30.0


def fix_swaps(params: FloatArray, image: FloatArray, pairs: Sequence[tuple[int, int]]) -> FloatArray:
    """Same-coloured markers swapped in one or both cameras, put back frame by frame.

    Swapped in one camera, a pair's two rays miss each other: when the
    crossed correspondences triangulate with less than half the error (and
    the error as tracked is over :data:`SWAP_PX`), one camera has it
    swapped, and the labelling whose segments come nearer the nominal
    lengths says which. Swapped in both, the rays meet but the body's
    proportions do not (:data:`SWAP_UNITS`).

    Args:
        params : (2, 11) float, the starting cameras' DLTs.
        image : (n, 2, 6, 2) float, the tracked pixels.
        pairs: marker index pairs that share a colour.

    Returns:
        (n, 2, 6, 2) float, a corrected copy.
    """
    out = np.array(image, dtype=np.float64)
    if not pairs or out.shape[1] != 2:
        return out
    for i in range(len(out)):
        x, err, _ = triangulate(params, out[i])
        for a, b in pairs:
            crossed_img = out[i].copy()
            crossed_img[0, [a, b]] = crossed_img[0, [b, a]]
            xc, errc, _ = triangulate(params, crossed_img[:, [a, b]])
            as_is = np.nanmax(err[[a, b]]) if np.isfinite(err[[a, b]]).any() else np.nan
            if np.isfinite(as_is) and as_is > SWAP_PX and np.isfinite(errc).all() and errc.max() < 0.5 * as_is:
                # One camera swapped: camera 0's swap names (xc[0], xc[1]) (a, b); camera 1's the reverse.
                lab0, lab1 = x.copy(), x.copy()
                lab0[[a, b]] = xc
                lab1[[a, b]] = xc[::-1]
                cam = 0 if _length_cost(lab0, (a, b)) <= _length_cost(lab1, (a, b)) else 1
                out[i, cam, [a, b]] = out[i, cam, [b, a]]
                x = lab0 if cam == 0 else lab1
            crossed = x.copy()
            crossed[[a, b]] = x[[b, a]]
            keep, cross = _length_cost(x, (a, b)), _length_cost(crossed, (a, b))
            if np.isfinite(keep) and np.isfinite(cross) and keep > SWAP_UNITS and cross < 0.5 * keep:
                out[i, :, [a, b]] = out[i, :, [b, a]]  # swapped in both cameras
                x = crossed
    return out


#: A pair whose rays miss each other by more than this (px, RMS) may be swapped in one camera.
SWAP_PX = 15.0


#: A same-colour pair whose segments miss the nominal lengths by more than this
#: (body units, mean) and by twice what the crossed labelling misses is swapped.
SWAP_UNITS = 15.0


def _length_cost(points: FloatArray, markers: tuple[int, int]) -> float:
    """Mean |length - nominal| (body units) of the segments touching ``markers``; nan if none is seen."""
    errs = [abs(np.linalg.norm(points[a] - points[b]) - NOMINAL_LENGTHS[s]) for s, (a, b) in enumerate(SEGMENTS)
            if (a in markers or b in markers) and np.isfinite(points[[a, b]]).all()]
    return float(np.mean(errs)) if errs else float("nan")


def elbow_angles(points: FloatArray) -> FloatArray:
    """(..., 2) float elbow angles (right, left), degrees, of markers ``(..., 6, 3)``."""
    from armcap.evaluate import elbow_angles as angles

    return angles(points)


def _triangulate(cameras: Sequence[Camera], image: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Points (m, 3) and RMS errors (m,) of pixels (c, m, 2) through camera models."""
    intr = np.array([[c.f, c.cx, c.cy, c.k1, c.k2] for c in cameras])
    x, err, _ = triangulate(np.stack([c.dlt() for c in cameras]), undistort_points(image, intr))
    return x, err


def pose_points(cameras: Sequence[Camera], pose_image: FloatArray) -> FloatArray:
    """(4, 6, 3) float: the poses' markers through ``cameras``, nan where unseen or inconsistent."""
    c = len(cameras)
    x, err = _triangulate(cameras, pose_image.transpose(1, 0, 2, 3).reshape(c, -1, 2))
    x[~(err <= POSE_AGREE_PX)] = np.nan
    return x.reshape(4, len(MARKERS), 3)


def measured_lengths(points: FloatArray, shoulder_width: float) -> dict[str, float]:
    """The arms' segment lengths as the adjusted cameras see the markers, body units.

    The median, over the free motion, of each segment's length between its
    two markers' adjusted positions. The adjustment's own lengths run from
    the shoulders' joint centres, which two nearly parallel cameras fix
    poorly along the line between the shoulders: they moved both centres
    sideways: on simulated sessions whose performer's arms are alike
    (`bench_calibration.py`, `bench_scenarios.py`), one upper arm read up to
    56% longer than the other, while the markers measure the two upper arms
    within 3% of each other and the forearms within 4%.

    Args:
        points : (n, 6, 3) float, the adjusted marker positions, nan where not kept.
        shoulder_width: the adjustment's gauge (its shoulder width).

    Returns:
        segment name (:data:`.bundle.SEGMENT_NAMES`) -> length, shoulders 100
        (the gauge); a segment whose two markers were never both kept is left out.
    """
    out = {SEGMENT_NAMES[0]: 100.0}
    for name, (a, b) in zip(SEGMENT_NAMES[1:], SEGMENTS[1:]):
        d = np.linalg.norm(points[:, a] - points[:, b], axis=1)
        d = d[np.isfinite(d)]
        if d.size:
            out[name] = float(np.median(d) * 100.0 / shoulder_width)
    return out


def refine_calibration(
    initial: Calibration,
    pose_image: npt.ArrayLike,
    motion_image: npt.ArrayLike,
    motion_confidence: npt.ArrayLike | None = None,
    *,
    shared: Sequence[tuple[int, int]] = (),
    intrinsics: Sequence[Camera | None] | None = None,
    max_frames: int = MAX_FRAMES,
    radial: int = 1,
    targets: npt.ArrayLike = POSE_TARGETS,
) -> Calibration:
    """Refine a pose calibration with free motion; the result has camera models and a report.

    Args:
        initial: the pose-only DLT calibration (:func:`.poses.calibrate_poses`).
        pose_image : (4, c, 6, 2) float, the markers in the four poses.
        motion_image : (n, c, 6, 2) float, tracked pixels of the free motion, nan = lost.
        motion_confidence : (n, c, 6) float, the tracker's confidence, or None.
        shared: marker index pairs that share a colour.
        intrinsics: per camera, known intrinsics (a ChArUco calibration:
            f, cx, cy, k1, k2 of the given camera, its pose ignored) or None.
        max_frames: the most motion frames adjusted.
        radial: radial distortion terms, 0-2.
        targets : (4, 6, 3) float pose targets.

    Returns:
        the refined :class:`Calibration` (method ``"poses-motion-bundle"``),
        its ``report`` filled (:class:`.report.CalibrationReport`).

    Raises:
        ValueError: on bad shapes.
        CalibrationError: too little motion, or no body frame from the poses.
    """
    c = len(initial.cameras)
    poses = np.asarray(pose_image, dtype=np.float64)
    check_shape(poses, (4, c, len(MARKERS), 2), "pose_image")
    motion = np.array(motion_image, dtype=np.float64)
    check_shape(motion, (None, c, len(MARKERS), 2), "motion_image")
    if motion_confidence is not None:
        conf = np.asarray(motion_confidence, dtype=np.float64)
        check_shape(conf, motion.shape[:3], "motion_confidence")
        motion[conf < MOTION_CONFIDENCE] = np.nan
    sizes = initial.sizes
    start = []
    for k, cam in enumerate(initial.cameras):
        model = from_dlt(cam.dlt, cam.size)
        known = None if intrinsics is None else intrinsics[k]
        if known is not None:
            model = Camera(known.f, known.cx, known.cy, known.k1, known.k2, model.R, model.t)
        start.append(model)
    frames = select_frames(motion, max_frames=max_frames)
    chosen = fix_swaps(initial.params, motion[frames], shared) if c == 2 else motion[frames]
    # The held poses are frames of the wand too, and the ones reaching farthest (arms up, forward):
    # the cameras must fit them, and the body frame is found from them below.
    if c == 2:
        poses = fix_swaps(initial.params, poses, shared)
    chosen = np.concatenate([chosen, poses])
    free = None if intrinsics is None else [m is None for m in intrinsics]
    result = bundle_adjust(start, chosen, sizes, free_intrinsics=free, radial=radial)
    # The body frame from the poses, through the adjusted cameras.
    tgt = np.asarray(targets, dtype=np.float64)
    pts = pose_points(result.cameras, poses)
    scale, rot, origin = body_similarity(pts, tgt, shoulder_width=result.lengths[0])
    far = np.linalg.norm(apply(pts, scale, rot, origin) - tgt, axis=-1) > POSE_OUTLIER
    if far.any() and (~far & np.isfinite(pts[..., 0])).sum() >= 6:
        kept = pts.copy()
        kept[far] = np.nan
        try:
            scale, rot, origin = body_similarity(kept, tgt, shoulder_width=result.lengths[0])
            pts = kept
        except CalibrationError:  # the points left do not fix the frame: keep the fit with them all
            pass
    cameras = to_body(result.cameras, scale, rot, origin)
    rms = result.rms()
    seen = np.isfinite(result.residuals)
    used = result.used
    outliers = [float(1.0 - used[:, k].sum() / max(seen[:, k].sum(), 1)) for k in range(c)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        angles = elbow_angles(apply(pts, scale, rot, origin))
    lengths = measured_lengths(result.points[:len(frames)], result.lengths[0])
    report = CalibrationReport(
        method=METHOD, rms_px=[float(v) for v in rms], rms_pose_dlt_px=[cam.rms_px for cam in initial.cameras],
        outliers=outliers, focal_px=[m.f for m in cameras], k1=[m.k1 for m in cameras], k2=[m.k2 for m in cameras],
        lengths=lengths, pose_angles=angles.tolist(), frames=int(len(frames)), seconds=result.seconds)
    report.advice = advise(report)
    cams = [CameraCalibration(model.dlt(), sizes[k], float(rms[k]), int(used[:, k].sum()),
                              int(seen[:, k].sum() - used[:, k].sum()), camera=model)
            for k, model in enumerate(cameras)]
    return Calibration(cameras=cams, created=now_iso(), method=METHOD, report=report.to_dict())


def report_of(calib: Calibration) -> CalibrationReport | None:
    """The :class:`.report.CalibrationReport` stored in a calibration, if any."""
    data = calib.report
    if not data:
        return None
    try:
        fields = dict(data)
        fields["pose_angles"] = [[np.nan if v is None else v for v in row] for row in fields["pose_angles"]]
        return CalibrationReport(**fields)
    except (TypeError, KeyError):
        raise CalibrationError("the calibration's report is not one this armcap wrote") from None
