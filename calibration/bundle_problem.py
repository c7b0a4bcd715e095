"""The least-squares problem of a bundle adjustment with the arms as a wand.

:class:`BundleProblem` packs the unknowns of one adjustment and gives its
residuals and sparse Jacobian, for :func:`.bundle.bundle_adjust` to hand to
scipy's ``least_squares``. Unknowns: the cameras' free parameters
(:mod:`.camera`), the four free segment lengths (the shoulder width is the
gauge), each shoulder marker's constant offset from its joint centre, and
every marker position seen by two cameras. Residuals: each observation's
reprojection error, each segment's length error in each frame, and weak
priors (principal point near the image centre, small distortion, a webcam's
focal length, small offsets), weighted by this module's constants.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.sparse import csr_matrix

from armcap.markers import CHAINS, MARKERS
from armcap.types import FloatArray

from .camera import N_PARAMS, Camera, project_vectors, rodrigues, undistort_points
from .triangulate import triangulate

#: Segments as marker index pairs: the shoulders, then (upper arm, forearm) of each chain.
SEGMENTS: tuple[tuple[int, int], ...] = ((CHAINS[0][0], CHAINS[1][0]),) + tuple(
    seg for s, e, h in CHAINS for seg in ((s, e), (e, h)))
#: Names of :data:`SEGMENTS`, for reports.
SEGMENT_NAMES: tuple[str, ...] = ("shoulders",) + tuple(
    f"{MARKERS[s].split('_')[0]} {part}" for s, _, _ in CHAINS for part in ("upper arm", "forearm"))
#: Nominal lengths of :data:`SEGMENTS` in body units (interface page).
NOMINAL_LENGTHS = np.array([100.0, 75.0, 75.0, 75.0, 75.0])

#: The joint centres the shoulder markers stand for: a constant offset (body
#: units) of each shoulder marker, fitted as the centre of the sphere its elbow
#: moves on. A shoulder band's tracked centre is a few pixels off the joint in
#: a way that does not change (the shoulders hardly move), and the lengths
#: measured from it would change with the arm's direction. Prior sigma:
OFFSET_SIGMA = 3.0
#: The markers that have such an offset (right, left shoulder).
OFFSET_MARKERS = (CHAINS[0][0], CHAINS[1][0])

#: Pixels of reprojection error worth one body unit of segment-length error.
LENGTH_WEIGHT = 5.0
#: Prior sigma of the principal point's offset from the image centre, fraction of the width:
#: webcams' principal points are within a few pixels of the centre, and arm motion seen
#: from two nearly parallel cameras cannot tell a shifted one from a turned camera.
PRINCIPAL_SIGMA = 0.003
#: Prior sigma of k1 and k2: webcams' barrel distortion is small; with 0.1 the
#: systematic band offsets of the tracker pushed k1 to -0.25 in one session
#: (true -0.07), 0.05 keeps it near (bench_calibration, slow seed 1: direction
#: median through true image points 3.5 -> 2.9 deg, seed 0 unchanged).
RADIAL_SIGMA = 0.05
#: Prior on the focal length, as a fraction of the image width: webcams' horizontal
#: fields of view lie within about 55-80 degrees (focal 0.6-0.95 widths). Arm
#: motion a metre and a half away is nearly weak perspective, where a longer focal
#: length and a farther camera look alike (bench_accuracy and bench_calibration,
#: slow seeds 1, 2 and p8j5 seed 1: direction median 3.1-3.2 -> 2.8-3.1 deg).
FOCAL_PRIOR, FOCAL_SIGMA = 0.75, 0.12


class BundleProblem:
    """The packed unknowns, residuals and sparse Jacobian of one adjustment.

    Unknowns: the cameras' free parameters, the four free segment lengths,
    the shoulder markers' offsets, then every kept marker position ``(m, 3)``
    (those seen by two cameras, triangulated to start from). Residuals: each
    observation's reprojection error (2 per observation, pixels), each
    segment's length error in each frame (times :data:`LENGTH_WEIGHT`), the
    priors.

    Args:
        cameras: the starting cameras, camera 0's pose held (the gauge).
        image : (n, c, 6, 2) float, tracked pixels, nan = unseen.
        sizes: (w, h) of each camera.
        free_intrinsics: per camera, whether f, cx, cy, k1, k2 are unknowns.
        radial: radial terms that are unknowns, 0, 1 or 2.
        shoulder_width: the gauge's shoulder width.
        hold_focal: per camera, whether its focal length is held as given.
    """

    def __init__(self, cameras: Sequence[Camera], image: FloatArray, sizes: Sequence[Sequence[int]],
                 free_intrinsics: Sequence[bool], radial: int, shoulder_width: float,
                 hold_focal: Sequence[bool] | None = None) -> None:
        self.c = len(cameras)
        self.vectors = np.stack([cam.vector() for cam in cameras])  # (c, 11)
        self.free = np.ones((self.c, N_PARAMS), bool)
        self.free[0, :6] = False  # gauge: camera 0's pose
        for k in range(self.c):
            if not free_intrinsics[k]:
                self.free[k, 6:] = False
            elif radial < 2:
                self.free[k, 10] = False
                if radial < 1:
                    self.free[k, 9] = False
            if hold_focal is not None and hold_focal[k]:
                self.free[k, 6] = False
        self.centres = np.array([[w / 2.0, h / 2.0] for w, h in sizes])
        self.widths = np.array([float(w) for w, _ in sizes])
        self.prior_cams = np.array([k for k in range(self.c) if self.free[k, 6:].any()], np.intp)
        self.shoulder_width = shoulder_width
        n = image.shape[0]
        self.shape = image.shape[:3]
        seen = np.isfinite(image).all(axis=-1)  # (n, c, 6)
        intr = self.vectors[:, 6:]
        und = undistort_points(image.transpose(1, 0, 2, 3).reshape(self.c, -1, 2), intr)
        x, _, views = triangulate(np.stack([cam.dlt() for cam in cameras]), und)
        ok = (views >= 2) & np.isfinite(x).all(axis=1)
        self.point_id = np.full(n * len(MARKERS), -1, np.intp)
        self.point_id[ok] = np.arange(ok.sum())
        self.x_points = x[ok]
        self.n_points = int(ok.sum())
        pid = self.point_id.reshape(n, len(MARKERS))
        f_idx, c_idx, m_idx = np.nonzero(seen & (pid[:, None, :] >= 0))
        self.obs = (f_idx, c_idx, m_idx)
        self.obs_cam = c_idx
        self.obs_pt = pid[f_idx, m_idx]
        self.obs_uv = image[f_idx, c_idx, m_idx]
        self.by_cam = [np.flatnonzero(c_idx == k) for k in range(self.c)]
        a_ids, b_ids, s_ids = [], [], []
        for s, (a, b) in enumerate(SEGMENTS):
            both = (pid[:, a] >= 0) & (pid[:, b] >= 0)
            a_ids.append(pid[both, a])
            b_ids.append(pid[both, b])
            s_ids.append(np.full(both.sum(), s))
        self.len_a, self.len_b, self.len_s = (np.concatenate(v).astype(np.intp) for v in (a_ids, b_ids, s_ids))
        seg = np.array(SEGMENTS, np.intp)
        offset_of = {m: i for i, m in enumerate(OFFSET_MARKERS)}
        self.off_a = np.array([offset_of.get(int(m), -1) for m in seg[self.len_s, 0]], np.intp)
        self.off_b = np.array([offset_of.get(int(m), -1) for m in seg[self.len_s, 1]], np.intp)
        self.n_cam_free = int(self.free.sum())
        self.col_of = np.full((self.c, N_PARAMS), -1, np.intp)
        self.col_of[self.free] = np.arange(self.n_cam_free)
        self.o0 = self.n_cam_free + len(SEGMENTS) - 1  # first offset column
        self.p0 = self.o0 + 3 * len(OFFSET_MARKERS)  # first point column
        self.n_obs = len(self.obs_cam)
        self.n_len = len(self.len_a)
        self.n_rows = 2 * self.n_obs + self.n_len + 5 * len(self.prior_cams) + 3 * len(OFFSET_MARKERS)
        self.n_cols = self.p0 + 3 * self.n_points

    def initial_lengths(self) -> FloatArray:
        """(5,) float: each segment's median length between the starting points, in the gauge's scale."""
        d = np.linalg.norm(self.x_points[self.len_a] - self.x_points[self.len_b], axis=1)
        out = NOMINAL_LENGTHS.copy()
        for s in range(len(SEGMENTS)):
            sel = self.len_s == s
            if sel.any():
                out[s] = np.median(d[sel])
        return out * (self.shoulder_width / out[0])  # in the gauge's scale

    def pack(self, lengths: FloatArray) -> FloatArray:
        """The unknowns at the start: the cameras as given, ``lengths`` (5,), no offsets, the starting points."""
        offsets = np.zeros(3 * len(OFFSET_MARKERS))
        return np.concatenate([self.vectors[self.free], lengths[1:], offsets, self.x_points.ravel()])

    def unpack(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The packed cameras ``(c, 11)``, the lengths ``(5,)`` and the points ``(m, 3)`` of unknowns ``x``."""
        vec = self.vectors.copy()
        vec[self.free] = x[:self.n_cam_free]
        lengths = np.concatenate([[self.shoulder_width], x[self.n_cam_free:self.o0]])
        return vec, lengths, x[self.p0:].reshape(-1, 3)

    def offsets(self, x: FloatArray) -> FloatArray:
        """(k + 1, 3) float: each offset marker's offset, then a zero row (markers without one)."""
        return np.concatenate([x[self.o0:self.p0].reshape(-1, 3), np.zeros((1, 3))])

    def _segment_vectors(self, x: FloatArray, pts: FloatArray) -> FloatArray:
        off = self.offsets(x)
        return (pts[self.len_a] + off[self.off_a]) - (pts[self.len_b] + off[self.off_b])

    def project(self, vec: FloatArray, pts: FloatArray) -> FloatArray:
        """(N, 2) float: every observation's projection."""
        out = np.empty((self.n_obs, 2))
        for k, sel in enumerate(self.by_cam):
            out[sel] = project_vectors(vec[k:k + 1], pts[self.obs_pt[sel]][None])[0]
        return out

    def residuals(self, x: FloatArray) -> FloatArray:
        """(n_rows,) float: the weighted residuals at ``x`` (1e4 where one is not finite)."""
        vec, lengths, pts = self.unpack(x)
        r_img = (self.project(vec, pts) - self.obs_uv).ravel()
        d = np.linalg.norm(self._segment_vectors(x, pts), axis=1)
        r_len = LENGTH_WEIGHT * (d - lengths[self.len_s])
        k = self.prior_cams
        sigma_c = PRINCIPAL_SIGMA * self.widths[k][:, None]
        r_pp = ((vec[k, 7:9] - self.centres[k]) / sigma_c).ravel()
        r_rad = (vec[k, 9:11] / RADIAL_SIGMA).ravel()
        r_off = x[self.o0:self.p0] / OFFSET_SIGMA
        r_f = (vec[k, 6] / self.widths[k] - FOCAL_PRIOR) / (FOCAL_PRIOR * FOCAL_SIGMA)
        out = np.concatenate([r_img, r_len, r_pp, r_rad, r_off, r_f])
        return np.where(np.isfinite(out), out, 1e4)

    def jacobian(self, x: FloatArray) -> csr_matrix:
        """The analytic (points, lengths) and finite-difference (cameras) Jacobian, sparse."""
        vec, lengths, pts = self.unpack(x)
        rows, cols, vals = [], [], []
        obs_rows = np.arange(2 * self.n_obs).reshape(self.n_obs, 2)
        # Cameras: central differences, each parameter moves only its camera's observations.
        for k, sel in enumerate(self.by_cam):
            xp = pts[self.obs_pt[sel]][None]
            for p in np.flatnonzero(self.free[k]):
                h = 1e-6 * max(1.0, abs(vec[k, p]))
                hi, lo = vec[k:k + 1].copy(), vec[k:k + 1].copy()
                hi[0, p] += h
                lo[0, p] -= h
                dp = (project_vectors(hi, xp)[0] - project_vectors(lo, xp)[0]) / (2 * h)  # (s, 2)
                for r in range(2):
                    rows.append(obs_rows[sel, r])
                    cols.append(np.full(len(sel), self.col_of[k, p]))
                    vals.append(dp[:, r])
        # Points: d uv / d X = J_distortion @ J_perspective @ R.
        rot = rodrigues(vec[:, :3])[self.obs_cam]  # (N, 3, 3)
        xc = np.einsum("nij,nj->ni", rot, pts[self.obs_pt]) + vec[self.obs_cam, 3:6]
        z = xc[:, 2]
        xy = xc[:, :2] / z[:, None]
        r2 = np.sum(xy * xy, axis=1)
        k1, k2, f = vec[self.obs_cam, 9], vec[self.obs_cam, 10], vec[self.obs_cam, 6]
        dist = 1.0 + r2 * (k1 + k2 * r2)
        ddist = k1 + 2.0 * k2 * r2  # d dist / d r2
        jd = np.empty((self.n_obs, 2, 2))
        jd[:, 0, 0] = dist + 2.0 * xy[:, 0] ** 2 * ddist
        jd[:, 1, 1] = dist + 2.0 * xy[:, 1] ** 2 * ddist
        jd[:, 0, 1] = jd[:, 1, 0] = 2.0 * xy[:, 0] * xy[:, 1] * ddist
        jd *= f[:, None, None]
        jp = np.zeros((self.n_obs, 2, 3))
        jp[:, 0, 0] = jp[:, 1, 1] = 1.0 / z
        jp[:, :, 2] = -xy / z[:, None]
        jx = jd @ jp @ rot  # (N, 2, 3)
        for r in range(2):
            for d in range(3):
                rows.append(obs_rows[:, r])
                cols.append(self.p0 + 3 * self.obs_pt + d)
                vals.append(jx[:, r, d])
        # Lengths.
        base = 2 * self.n_obs
        lrows = base + np.arange(self.n_len)
        diff = self._segment_vectors(x, pts)
        unit = diff / np.maximum(np.linalg.norm(diff, axis=1, keepdims=True), 1e-12)
        for ids, off, sign in ((self.len_a, self.off_a, 1.0), (self.len_b, self.off_b, -1.0)):
            has = off >= 0
            for d in range(3):
                rows.append(lrows)
                cols.append(self.p0 + 3 * ids + d)
                vals.append(sign * LENGTH_WEIGHT * unit[:, d])
                rows.append(lrows[has])
                cols.append(self.o0 + 3 * off[has] + d)
                vals.append(sign * LENGTH_WEIGHT * unit[has, d])
        free_len = self.len_s > 0
        rows.append(lrows[free_len])
        cols.append(self.n_cam_free + self.len_s[free_len] - 1)
        vals.append(np.full(free_len.sum(), -LENGTH_WEIGHT))
        # Priors.
        r0 = base + self.n_len
        n_prior = len(self.prior_cams)
        for block, params, sigma in ((0, (7, 8), PRINCIPAL_SIGMA * self.widths), (1, (9, 10), None)):
            for i, k in enumerate(self.prior_cams):
                for j, p in enumerate(params):
                    if self.col_of[k, p] >= 0:
                        rows.append(np.array([r0 + 2 * n_prior * block + 2 * i + j]))
                        cols.append(np.array([self.col_of[k, p]]))
                        vals.append(np.array([1.0 / (sigma[k] if sigma is not None else RADIAL_SIGMA)]))
        r0 += 4 * n_prior
        n_off = 3 * len(OFFSET_MARKERS)
        rows.append(r0 + np.arange(n_off))
        cols.append(self.o0 + np.arange(n_off))
        vals.append(np.full(n_off, 1.0 / OFFSET_SIGMA))
        r0 += n_off
        for i, k in enumerate(self.prior_cams):
            if self.col_of[k, 6] >= 0:
                rows.append(np.array([r0 + i]))
                cols.append(np.array([self.col_of[k, 6]]))
                vals.append(np.array([1.0 / (self.widths[k] * FOCAL_PRIOR * FOCAL_SIGMA)]))
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        v = np.where(np.isfinite(v), v, 0.0)
        return csr_matrix((v, (r, c)), shape=(self.n_rows, self.n_cols))
