"""Each arm's three markers fitted together: a chain of two near-rigid segments.

Triangulating markers one by one (eqs. 11-13) lets each take its own error,
and a band's error is large: what a camera sees of an elbow band is the part
the bent arm leaves visible, whose centre can sit a few pixels off the
joint's, and the two cameras see different parts. The arm's structure
removes much of it: shoulder to elbow and elbow to hand keep their lengths
(:class:`armcap.chains.SegmentLengths` measures them). Each arm's shoulder,
elbow and hand are fitted by Gauss-Newton to every view of them (the DLT of
eqs. 6-7), each view weighted by how well its kind of marker is measured
(:data:`SIGMA`: a glove's centre far better than a band's), together with the two
lengths as soft constraints (:data:`LENGTH_SIGMA`). Soft, because a length
measured a percent long would force a straight arm to bend: at 145 units
from shoulder to hand, 1.5 units too much in the forearm is a 17 degree bend.
A bent elbow's band is seen toward the outside of the bend
(:mod:`armcap.calibration.bands`): each view of it is compared with where
that camera sees it, so the fit returns the joint. A view of a marker
that shows little of itself (an elbow behind its glove, a shoulder behind a
punching arm: the tracker still finds the sliver left, some pixels off) counts
for less: its weight falls with the square of its blob's share below
:data:`SHOWN_FULL` of its T-pose area (:func:`view_weight`), so that a
sliver's offset, which both cameras can share, does not set the depth. The
triangulated positions start the fit; an arm with a marker that no
camera sees is left as it is. Views on the wrong spot are not this module's
business: :func:`armcap.identity.wrong_views` has dropped them before.

Pure numpy, vectorised over frames and arms.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .calibration.bands import band_shift
from .calibration.dlt import camera_centre
from .markers import CHAINS
from .types import FloatArray, check_shape

__all__ = ["LENGTH_SIGMA", "SHOWN_FULL", "SIGMA", "fit_chains", "view_confidence", "view_weight"]

#: Image noise of each kind of marker, px, in chain order (shoulder band, elbow band, glove).
SIGMA: FloatArray = np.array([1.5, 1.5, 1.0])
SIGMA.setflags(write=False)
#: How far (body units) a segment may be from its measured length, one sigma.
LENGTH_SIGMA = 3.0
#: A view whose blob has at least this fraction of its T-pose area counts in full ...
SHOWN_FULL = 0.7
#: ... and one that shows less by the square of its share, down to this factor (its sigma times up to 50).
SHOWN_FLOOR = 0.02
#: Gauss-Newton iterations.
ITERATIONS = 4
#: Levenberg damping, relative to the normal matrix's diagonal.
DAMPING = 1e-3


def view_weight(shown: npt.ArrayLike) -> FloatArray:
    """How much a view counts, from how much of its marker it shows.

    Args:
        shown : (...) float, each view's blob area against its T-pose area
            (:attr:`armcap.tracker.TrackState.shown`), nan where unknown.

    Returns:
        (...) float in [:data:`SHOWN_FLOOR`, 1], the factor on the view's
        weighted residual (1 where unknown).
    """
    s = np.asarray(shown, dtype=np.float64)
    return np.where(np.isnan(s), 1.0, np.clip((s / SHOWN_FULL) ** 2, SHOWN_FLOOR, 1.0))


def view_confidence(confidence: npt.ArrayLike, shown: npt.ArrayLike) -> FloatArray:
    """How sure a view is: the tracker's confidence, less where it shows a sliver of its marker.

    The one place the motion file's confidence, the preview's rings and the
    wizard's rings come from.

    Args:
        confidence : (...) float, the tracker's confidence in [0, 1].
        shown : (...) float, the same views' :attr:`armcap.tracker.TrackState.shown`.

    Returns:
        (...) float in [0, 1]: ``confidence`` times :func:`view_weight` of ``shown``.
    """
    return np.asarray(confidence, dtype=np.float64) * view_weight(shown)


def fit_chains(params: npt.ArrayLike, image: npt.ArrayLike, position: npt.ArrayLike,
               lengths: npt.ArrayLike, sigma: npt.ArrayLike = SIGMA, bands: bool = True,
               shown: npt.ArrayLike | None = None) -> FloatArray:
    """Fit both arms of every frame as near-rigid two-segment chains.

    Args:
        params : (c, 11) float, each camera's DLT (of undistorted pixels).
        image : (n, c, 6, 2) float, undistorted image points, nan where a
            camera does not see a marker.
        position : (n, 6, 3) float, the markers' positions to start from
            (triangulated, or placed from one view), nan where unknown.
        lengths : (2, 2) float, ``[[upper arm, forearm]]`` of each chain of
            :data:`armcap.markers.CHAINS`, body units.
        sigma : (3,) float, image noise of shoulder, elbow and hand, px.
        bands: whether an elbow band's views are where each camera sees it
            (:mod:`armcap.calibration.bands`) rather than at its joint.
        shown : (n, c, 6) float, how much of its marker each view shows
            (:func:`view_weight`), or None (every view in full).

    Returns:
        (n, 6, 3) float: the fitted positions; unchanged for an arm with a
        marker that no camera sees or has no position to start from.

    Raises:
        ValueError: on arrays of the wrong shape.
    """
    p = np.asarray(params, dtype=np.float64)
    im = np.asarray(image, dtype=np.float64)
    x = np.array(position, dtype=np.float64)
    seg = np.asarray(lengths, dtype=np.float64)
    check_shape(p, (None, 11), "params")
    c = p.shape[0]
    check_shape(im, (None, c, 6, 2), "image")
    check_shape(x, (im.shape[0], 6, 3), "position")
    check_shape(seg, (len(CHAINS), 2), "lengths")
    factor = np.ones(im.shape[:3]) if shown is None else view_weight(shown)
    check_shape(factor, im.shape[:3], "shown")
    w_sigma = 1.0 / np.asarray(sigma, dtype=np.float64)
    chains = np.asarray(CHAINS)  # (2, 3) marker indices: shoulder, elbow, hand
    n = x.shape[0]
    pts = x[:, chains].reshape(n * len(CHAINS), 3, 3)  # (a, 3 markers, 3)
    obs = im[:, :, chains].transpose(0, 2, 3, 1, 4).reshape(n * len(CHAINS), 3, c, 2)  # (a, marker, camera, 2)
    length = np.tile(seg, (n, 1))  # (a, 2)
    factor = factor[:, :, chains].transpose(0, 2, 3, 1).reshape(n * len(CHAINS), 3, c)  # (a, marker, camera)
    views = np.isfinite(obs).all(axis=3)  # (a, 3, c)
    ok = np.isfinite(pts).all(axis=(1, 2)) & views.any(axis=2).all(axis=1) & (views.sum(axis=(1, 2)) >= 4)
    if not ok.any():
        return x
    joints, obs, length, factor = pts[ok].copy(), obs[ok], length[ok], factor[ok]
    seen = views[ok]
    obs = np.where(seen[..., None], obs, 0.0)
    rows = np.stack([p[:, [0, 1, 2]], p[:, [4, 5, 6]]], axis=1)  # (c, 2, 3)
    offset, depth = p[:, [3, 7]], p[:, 8:11]  # (c, 2), (c, 3)
    weight = np.where(seen, factor, 0.0)[..., None] * w_sigma[None, :, None, None]  # (k, 3, c, 1)
    k = len(joints)
    centres = np.stack([camera_centre(q) for q in p])
    shift = np.zeros((k, 3, c, 3))
    ends = ((1, 0), (2, 1))  # the segments: elbow - shoulder, hand - elbow
    for _ in range(ITERATIONS):
        if bands:  # where each camera sees each marker now, held for this step's derivatives
            shift = band_shift(joints, centres)
        seen_at = joints[:, :, None, :] + shift  # (k, 3, c, 3)
        wz = np.einsum("kmca,ca->kmc", seen_at, depth) + 1.0  # (k, 3, c)
        proj = (np.einsum("kmca,cia->kmci", seen_at, rows) + offset) / wz[..., None]  # (k, 3, c, 2)
        # d proj / d joint: (row - proj * depth) / w  -> (k, 3, c, 2, 3)
        dproj = (rows[None, None] - proj[..., None] * depth[None, None, :, None, :]) / wz[..., None, None]
        r = (proj - obs) * weight
        jr = dproj * weight[..., None]  # (k, 3, c, 2, 3): each residual moves one joint
        # Normal equations over the 9 unknowns (3 joints x 3), reprojection first.
        normal = np.zeros((k, 3, 3, 3, 3))
        grad = np.zeros((k, 3, 3))
        jj = np.einsum("kmcia,kmcib->kmab", jr, jr)
        for m in range(3):
            normal[:, m, :, m, :] += jj[:, m]
        grad += np.einsum("kmcia,kmci->kma", jr, r)
        for s_i, (a_, b_) in enumerate(ends):
            d = joints[:, a_] - joints[:, b_]
            dist = np.linalg.norm(d, axis=1, keepdims=True)
            u = d / np.maximum(dist, 1e-9)
            rl = (dist[:, 0] - length[:, s_i]) / LENGTH_SIGMA  # (k,)
            g = u / LENGTH_SIGMA  # d rl / d joint a; minus for joint b
            outer = np.einsum("ka,kb->kab", g, g)
            normal[:, a_, :, a_, :] += outer
            normal[:, b_, :, b_, :] += outer
            normal[:, a_, :, b_, :] -= outer
            normal[:, b_, :, a_, :] -= outer
            grad[:, a_] += g * rl[:, None]
            grad[:, b_] -= g * rl[:, None]
        normal = normal.reshape(k, 9, 9)
        normal += DAMPING * np.einsum("kii->ki", normal)[..., None] * np.eye(9) + 1e-9 * np.eye(9)
        step = -np.linalg.solve(normal, grad.reshape(k, 9, 1))[..., 0]
        joints = joints + step.reshape(k, 3, 3)
    out = x[:, chains].reshape(n * len(CHAINS), 3, 3)
    out[ok] = joints
    x[:, chains] = out.reshape(n, len(CHAINS), 3, 3)
    return x
