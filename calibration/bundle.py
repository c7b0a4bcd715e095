"""Bundle adjustment with the arms as a calibration wand.

Professional optical systems calibrate with a wand of known length waved
through the volume; the performer's arms are such a wand. Every frame of
free motion gives six correspondences between the cameras, and the
shoulder-elbow, elbow-hand and shoulder-shoulder distances never change.
One least-squares problem (scipy's ``least_squares``, trust region, sparse
Jacobian) adjusts together:

- both cameras' parameters (:mod:`.camera`: f, cx, cy, k1, k2, pose);
- every marker's 3D point in every frame used;
- the five segment lengths, unknown but the same in every frame,

against the reprojection errors (robust loss: a mistracked frame costs
little), the lengths' constancy, and weak priors (principal point near the
image centre, small distortion). The gauge (a similarity of the world) is
fixed by holding camera 0's pose and the shoulder width (= 100, the body
frame's unit); :mod:`.similarity` then moves the result into the body frame.
The problem itself (unknowns, residuals, Jacobian, weights) is
:mod:`.bundle_problem`; this module solves it, twice when observations are
mistracked, and reports the result.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from armcap.markers import MARKERS
from armcap.types import FloatArray, check_shape

from .bundle_problem import (FOCAL_PRIOR, LENGTH_WEIGHT, NOMINAL_LENGTHS, OFFSET_MARKERS, OFFSET_SIGMA,
                             PRINCIPAL_SIGMA, RADIAL_SIGMA, SEGMENT_NAMES, SEGMENTS, BundleProblem)
from .camera import Camera, project_vectors
from .dlt import CalibrationError

#: Focal lengths (fractions of the image width) outside which a camera's field of view is no
#: webcam's: horizontal fields of view of 90 down to 45 degrees.
FOCAL_RANGE = (0.5, 1.2)
#: Robust loss scale, pixels: residuals beyond it count less than squared.
F_SCALE_PX = 3.0
#: After the first solve, observations missing by more than this (px) are dropped and it is solved again.
OUTLIER_PX = 12.0
#: Frames used at most (evenly spaced over the motion).
MAX_FRAMES = 160
#: Fewest marker positions (and arm segments) seen by both cameras that a refinement accepts.
MIN_POINTS = 60
#: A frame is used when at least this many markers are seen by both cameras.
MIN_MARKERS = 4


@dataclass
class BundleResult:
    """A solved bundle adjustment.

    Attributes:
        cameras: the adjusted cameras (in the adjustment's world frame).
        points : (n, 6, 3) float, each frame's markers, nan where not solved.
        lengths : (5,) float, :data:`SEGMENTS` lengths (shoulders = the gauge value).
        residuals : (n, c, 6) float, reprojection error in pixels, nan where not observed.
        used : (n, c, 6) bool, observations kept (not dropped as outliers).
        seconds: wall time of the solve.
        nfev: residual evaluations.
    """

    cameras: list[Camera]
    points: FloatArray
    lengths: FloatArray
    residuals: FloatArray
    used: npt.NDArray[np.bool_]
    seconds: float
    nfev: int

    def rms(self) -> FloatArray:
        """(c,) float: RMS reprojection error of each camera's kept observations, pixels."""
        r = np.where(self.used, self.residuals, np.nan)
        return np.sqrt(np.nanmean(r.transpose(1, 0, 2).reshape(r.shape[1], -1) ** 2, axis=1))


def select_frames(image: npt.ArrayLike, max_frames: int = MAX_FRAMES, min_markers: int = MIN_MARKERS) -> npt.NDArray[np.intp]:
    """Frames worth adjusting: enough markers seen by every camera, evenly thinned.

    Args:
        image : (n, c, 6, 2) float, nan = unseen.
        max_frames: the most frames returned.
        min_markers: markers that all cameras must see in a frame.

    Returns:
        (k,) int frame indices, increasing.
    """
    im = np.asarray(image, dtype=np.float64)
    check_shape(im, (None, None, len(MARKERS), 2), "image")
    both = np.isfinite(im).all(axis=-1).all(axis=1).sum(axis=1)  # (n,)
    good = np.flatnonzero(both >= min_markers)
    if len(good) > max_frames:
        good = good[np.unique(np.round(np.linspace(0, len(good) - 1, max_frames)).astype(np.intp))]
    return good


def bundle_adjust(
    cameras: Sequence[Camera],
    image: npt.ArrayLike,
    sizes: Sequence[Sequence[int]],
    *,
    free_intrinsics: Sequence[bool] | None = None,
    radial: int = 1,
    shoulder_width: float = 100.0,
    f_scale: float = F_SCALE_PX,
    outlier_px: float = OUTLIER_PX,
    max_nfev: int = 100,
    hold_focal: Sequence[bool] | None = None,
) -> BundleResult:
    """Adjust cameras, points and segment lengths to the tracked markers (module docstring).

    Arm motion a metre and a half away hardly tells a focal length from a
    distance, and the bands' offsets from their joints can pull the
    adjustment to a field of view no webcam has (:data:`FOCAL_RANGE`). Such
    a camera is adjusted again with its focal length held at
    :data:`.bundle_problem.FOCAL_PRIOR` (the camera moved along its view to
    keep the image's scale), which is what is returned.

    Args:
        cameras: the starting cameras (e.g. from the poses), c >= 2.
        image : (n, c, 6, 2) float, tracked pixels of the frames to use, nan = unseen.
        sizes: (w, h) of each camera.
        free_intrinsics: per camera, whether f, cx, cy, k1, k2 are adjusted
            (False for intrinsics known from a ChArUco board); default all.
        radial: radial terms adjusted, 0, 1 or 2.
        shoulder_width: the gauge's shoulder width.
        f_scale: the soft-L1 loss scale, pixels.
        outlier_px: observations missing by more than this after the first
            solve are dropped before the second.
        max_nfev: residual evaluations per solve at most.
        hold_focal: per camera, whether its focal length is held as given.

    Returns:
        the :class:`BundleResult`.

    Raises:
        ValueError: on bad shapes.
        CalibrationError: when too little is seen to adjust anything.
    """
    im = np.asarray(image, dtype=np.float64)
    c = len(cameras)
    check_shape(im, (None, c, len(MARKERS), 2), "image")
    if c < 2 or len(sizes) != c:
        raise ValueError("bundle adjustment needs two or more cameras, each with its size")
    if radial not in (0, 1, 2):
        raise ValueError(f"radial must be 0, 1 or 2, got {radial}")
    free = [True] * c if free_intrinsics is None else list(free_intrinsics)
    start = time.perf_counter()
    work = im.copy()
    cams = list(cameras)
    nfev = 0
    for round_ in range(2):
        prob = BundleProblem(cams, work, sizes, free, radial, shoulder_width, hold_focal)
        n_len = int((prob.len_s > 0).sum())
        if prob.n_points < MIN_POINTS or n_len < MIN_POINTS:
            raise CalibrationError(
                f"too little free motion to refine with: {prob.n_points} marker positions seen by both cameras "
                f"({n_len} arm segments); move both arms through the cameras' view for some seconds")
        x0 = prob.pack(prob.initial_lengths())
        sol = least_squares(prob.residuals, x0, jac=prob.jacobian, loss="soft_l1", f_scale=f_scale,
                            x_scale="jac", method="trf", tr_solver="lsmr", max_nfev=max_nfev,
                            xtol=1e-8, ftol=1e-6)
        nfev += int(sol.nfev)
        vec, lengths, pts = prob.unpack(sol.x)
        try:
            cams = [Camera.from_vector(v) for v in vec]
        except ValueError as exc:
            raise CalibrationError(f"the bundle adjustment found no valid camera ({exc})") from None
        resid = np.full(prob.shape, np.nan)
        resid[prob.obs] = np.linalg.norm(prob.project(vec, pts) - prob.obs_uv, axis=1)
        bad = resid > outlier_px
        if round_ > 0 or not bad.any():
            break  # nothing mistracked: one solve is enough
        # Mistracked: dropped before the second solve (the robust loss only softens a miss, and one
        # of 50 px among 900 observations still pulled a camera to 1.8 px RMS, p8j5 seed 2).
        work[bad] = np.nan
    # Every observation's miss (kept or not) through the final cameras and points.
    points = np.full((im.shape[0] * len(MARKERS), 3), np.nan)
    points[prob.point_id >= 0] = pts
    points = points.reshape(-1, len(MARKERS), 3)
    seen = np.isfinite(im).all(axis=-1) & np.isfinite(points[:, None, :, 0])
    f_idx, c_idx, m_idx = np.nonzero(seen)
    all_resid = np.full(prob.shape, np.nan)
    for k in range(c):
        sel = c_idx == k
        proj = project_vectors(vec[k:k + 1], points[f_idx[sel], m_idx[sel]][None])[0]
        all_resid[f_idx[sel], k, m_idx[sel]] = np.linalg.norm(proj - im[f_idx[sel], k, m_idx[sel]], axis=1)
    used = np.isfinite(work).all(axis=-1) & np.isfinite(all_resid)
    result = BundleResult(cameras=cams, points=points, lengths=lengths, residuals=all_resid, used=used,
                          seconds=time.perf_counter() - start, nfev=nfev)
    held = [False] * c if hold_focal is None else list(hold_focal)
    odd = [ok and not held_k and not FOCAL_RANGE[0] <= cam.f / float(size[0]) <= FOCAL_RANGE[1]
           for cam, size, ok, held_k in zip(cams, sizes, free, held)]
    if not any(odd):
        return result
    moved = []
    for cam, size, bad in zip(cams, sizes, odd):
        f0 = FOCAL_PRIOR * float(size[0])  # moved along its view, to keep the image's scale
        moved.append(Camera(f0, cam.cx, cam.cy, cam.k1, cam.k2, cam.R, -cam.R @ (cam.centre * (f0 / cam.f)))
                     if bad else cam)
    again = bundle_adjust(moved, im, sizes, free_intrinsics=free, radial=radial, shoulder_width=shoulder_width,
                          f_scale=f_scale, outlier_px=outlier_px, max_nfev=max_nfev,
                          hold_focal=[h or o for h, o in zip(held, odd)])
    again.seconds += result.seconds
    again.nfev += nfev
    return again


def fit_camera(camera: Camera, world: npt.ArrayLike, image: npt.ArrayLike, size: Sequence[int],
               f_scale: float = 10.0) -> Camera:
    """Fit one camera's f, principal point and pose (no distortion) to known 3D points.

    The camera model's starting point from the poses: the DLT's camera
    (:func:`.camera.from_dlt`) refined to square pixels, no skew and a
    principal point held near the centre (weak prior), with a robust loss.

    Args:
        camera: the starting camera.
        world : (n, 3) float, n >= 6.
        image : (n, 2) float.
        size: (w, h).
        f_scale: loss scale, pixels (the pose targets are centimetres off).

    Returns:
        the fitted camera (k1 = k2 = 0).
    """
    w3 = np.asarray(world, dtype=np.float64)
    i2 = np.asarray(image, dtype=np.float64)
    v0 = camera.vector()[:9]
    centre = np.array([size[0] / 2.0, size[1] / 2.0])
    sigma = PRINCIPAL_SIGMA * size[0]

    def fun(v: FloatArray) -> FloatArray:
        full = np.concatenate([v, [0.0, 0.0]])[None]
        proj = project_vectors(full, w3[None])[0]
        return np.concatenate([(proj - i2).ravel(), (v[7:9] - centre) / sigma])

    sol = least_squares(fun, v0, loss="soft_l1", f_scale=f_scale, x_scale="jac", method="trf", max_nfev=200)
    try:
        return Camera.from_vector(np.concatenate([sol.x, [0.0, 0.0]]))
    except ValueError as exc:
        raise CalibrationError(f"no camera fits the pose points ({exc})") from None


__all__ = [
    "F_SCALE_PX", "LENGTH_WEIGHT", "MAX_FRAMES", "MIN_MARKERS", "MIN_POINTS", "NOMINAL_LENGTHS", "OFFSET_MARKERS",
    "OFFSET_SIGMA", "OUTLIER_PX", "PRINCIPAL_SIGMA", "RADIAL_SIGMA", "SEGMENTS", "SEGMENT_NAMES", "BundleProblem",
    "BundleResult", "bundle_adjust", "fit_camera", "select_frames",
]
