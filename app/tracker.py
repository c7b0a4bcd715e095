"""All six markers in all cameras: particle filters plus recovery (secs. 3.1-3.3).

One :class:`~armcap.particle.ParticleBank` holds ``K = cameras x 6``
filters (filter ``k`` is camera ``k // 6``, marker ``k % 6``). A frame is:

1. predict every particle (eq. 1);
2. gather the pixels under all particles of a camera with one
   nearest-pixel ``cv2.remap`` (a fancy index, but about twice as fast on
   a frame not yet in cache) and convert them all with one HSV and one
   YCrCb ``cvtColor``;
3. eq. 2 distance to the filter's marker colour, eq. 3 likelihood, eq. 4
   weights, eq. 5 estimate, systematic resampling;
4. recovery (sec. 3.3): a filter with fewer than ``min_good`` particles of
   high unnormalised likelihood (eq. 2 distance below ``good_distance``)
   is lost: it reports nan and confidence 0. A lost filter that the other
   camera tells where to look (:meth:`Tracker.hint`) is reseeded there and
   measured; one that this does not bring back, or that has no hint,
   searches blobs of its colour in the same frame, nearest first: round its
   last position every frame (every other frame once it has been lost for a
   while), the whole image every third frame; each search is made once a
   frame per camera and colour. A blob that another filter of the same
   colour sits on, or that is nearer to another such filter's position than
   to this filter's last position, is skipped; on a free blob the filter is
   reseeded and measured again. Where recovery's colours find nothing near
   its last position, a blob of the refining colours
   (:meth:`armcap.refine.BlobRefiner.blobs`: hue and saturation, shading
   kept) that shows a quarter of the marker and that no other live filter,
   of any colour, sits on is taken: a band seen from below, its shaded
   side, or half of it in front of a cushion of its colour.

A filter's particles on its same-coloured twin's band count as off its
colour while the two are apart, or while the twin is nearer the camera
(:meth:`Tracker.depth`; the twin's band a disc of its T-pose radius, scaled
by its depth then and now). Two live filters of one colour on one blob too
small for both: the one behind the other follows what shows of its band
beside the front one's (:meth:`armcap.refine.BlobRefiner.beside`), a view
reported but not triangulated (:attr:`TrackState.behind`), and is lost when
too little shows; without depths, the one whose last position was farther
from the spot is lost. Unless their bands touch (one blob over twice a
marker's T-pose area): then each takes its own side of the blob
(:meth:`armcap.refine.BlobRefiner.split`). A lost filter behind a live twin
is reseeded on what shows of its band the same way, looked for where the band was last seen
clearly, else where its filter was last (:meth:`Tracker._seed_behind`).

Each live estimate then moves to the centre of its blob (:mod:`armcap.refine`).
A cloud whose estimate refines more than its marker's T-pose radius away
has slid off its band (onto a wall that eq. 2 finds nearly the band's
colour in a changed light, which the refining hues do not): its particles
are moved over the blob, at rest.

Marker-coloured things in the room (found in the T-pose frames) are greyed
out of each frame where they still look as they did (:mod:`armcap.clutter`).

Each frame starts by measuring every camera's exposure and white balance
on the still background (:mod:`armcap.lighting`); when they have drifted, that
camera's colour model is lit anew, so the references follow the light.

Confidence is the fraction of particles of high likelihood divided by
``CONFIDENT_FRACTION`` (the fraction a healthy filter on a fully visible
marker keeps), clipped to [0, 1].

For later 3D constraints, :meth:`Tracker.reseed` puts a filter at a given
position and :meth:`Tracker.mark_lost` drops it into recovery.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import cv2
import numpy as np
import numpy.typing as npt

from .clutter import StaticClutter
from .colour import LUMA_WEIGHT, VALUE_WEIGHT, ColourModel, SlotDistance
from .detect import TrackingError, detect_tpose, find_blobs
from .lighting import TOLERANCE as LIGHT_TOLERANCE
from .lighting import LightingGain
from .markers import MARKERS
from .particle import ParticleBank
from .refine import BlobRefiner, refine_views
from .types import BoolArray, FloatArray, Image, check_shape

__all__ = ["Tracker", "TrackState", "TrackingError"]

N_MARKERS = len(MARKERS)
#: A healthy filter on a visible marker keeps about this fraction of good particles.
CONFIDENT_FRACTION = 0.3
#: Radius of the disc particles are seeded in at start, px.
SEED_RADIUS = 8.0
#: The light is measured every this many frames (it drifts over seconds).
LIGHT_EVERY = 3
#: Half-width of the first recovery search box round the last position, px.
NEAR_SEARCH = 60
#: Subsampling of the whole-image recovery search.
WIDE_STEP = 2
#: A lost filter searches the whole image every this many frames (the region
#: round its last position every frame); the filters take turns.
WIDE_EVERY = 3
#: A filter lost for more frames than this searches only every other frame.
PATIENT_AFTER = 5
#: A blob is taken by another filter whose estimate is this close (plus the blob radius), px.
OCCUPIED_MARGIN = 6.0
#: A blob twice a marker's T-pose area, under two same-coloured markers' filters, is both
#: bands touching (one alone, nearer the camera than in the T-pose, stays under it).
MERGED_SHOWN = 2.0
#: A filter's particles within this fraction of its same-coloured twin's T-pose radius of where
#: the twin is going count as off its colour, when the twin is apart from it or nearer the camera
#: (that band hides what is behind it).
EXCLUDE = 1.0
#: A marker is in front of its twin when nearer the camera by this fraction of the depth.
FRONT_MARGIN = 0.02
#: A band behind its same-coloured twin, on one blob with it, shows when the blob beside the
#: front band's disc is at least this fraction of its own disc (its T-pose area at its depth
#: now). Chosen on crossing seeds 0-12: with the front disc centred on its own band's outline,
#: 0.35 took the rim of a front band seen from the side for a hidden band behind it (before
#: the other guards, swaps over 5 frames in 7 of the 13 sessions, against 5 at 0.45).
BEHIND_SHOWS = 0.45
#: One marker's blob spans a circle of radius at most this times the square root of its
#: T-pose area (a wider one has the room in it: :func:`armcap.refine.blob_centre`). On the
#: simulator's marker ID buffer, a band's circle reached 0.91 and a glove's 1.05.
WIDEST = 1.0
#: Radius of the disc a lost filter is reseeded in round a hint from the other views, px ...
HINT_SPREAD = 12.0
#: ... when no free blob of its colour lies within this half-width of the hint, px.
HINT_SEARCH = 30
#: A live estimate on no blob of its colour for this many frames in a row is lost.
OFF_BLOB_FRAMES = 3
#: A lost filter with no blob of recovery's colours near its last position takes a blob of the
#: refining colours there that shows this fraction of its marker's T-pose area.
SHADED_SHOWN = 0.25
#: Eq. 2 distance of the pixels of a blob that recovery reseeds on.
RECOVER_DISTANCE = 40.0
#: What shows of a band behind its same-coloured twin's is centred at least this many times the
#: front band's radius from the front band's centre: where 0.45 of a band up to 1.17 times the front
#: band's radius shows beside it, 1.08 times or more (discs, computed). Nearer, it is the
#: front band's own rim, the band turned toward the camera and larger than its disc: crossing
#: seed 18 reported the hidden left shoulder there for 16 frames, seed 5 the right for 11.
FRONT_RIM = 0.8
#: A band was last seen clearly where its estimate's blob showed this fraction of its T-pose area,
#: or what showed of it behind its twin was reported (:meth:`Tracker._seed_behind` looks there
#: first). Ad hoc, crossing seeds 0-18: 267 frames off 15 px at 0.35 and 0.5, 270 at 0.7.
CLEAR_SHOWN = 0.5
#: A band's outline is at most this many times its T-pose radius (a disc of its T-pose blob's
#: area): seen end on, a ring round the arm is a circle as wide as the arm and the band.
OUTLINE = 1.6


def _box(centre: FloatArray, half: int) -> tuple[int, int, int, int]:
    x, y = int(centre[0]), int(centre[1])
    return x - half, y - half, x + half, y + half


@dataclass
class TrackState:
    """The tracker's output for one frame.

    Attributes:
        points: ``(c, 6, 2) float`` marker estimates (eq. 5), nan where lost.
        confidence: ``(c, 6) float`` in [0, 1], 0 where lost.
        lost: ``(c, 6) bool``.
        shown: ``(c, 6) float``, the area of each estimate's blob against its
            marker's in the T-pose (a marker mostly hidden behind an arm
            shows a quarter or less); nan where not measured (lost, or a
            marker the refiner cannot see by hue); 0 where its blob is shared
            with a same-coloured twin's and its share unknown, or where it is on no blob.
        behind: ``(c, 6) bool``, views that are what shows of a band behind
            its same-coloured twin (:meth:`Tracker._refine`): reported, but
            too biased in depth to triangulate; None: none such.
        position: ``(6, 3) float`` body-frame positions, nan where unknown;
            None until the pipeline triangulates the frame.
        error: ``(6,) float`` their RMS reprojection errors, px (nan where a
            position rests on one view); None until triangulated.
        pinhole: ``(c, 6, 2) float``, ``points`` undistorted, as the
            triangulation used them; None until triangulated.
    """

    points: FloatArray
    confidence: FloatArray
    lost: BoolArray
    shown: FloatArray
    behind: BoolArray | None = None
    position: FloatArray | None = None
    error: FloatArray | None = None
    pinhole: FloatArray | None = None


class Tracker:
    """Track the six markers in every camera.

    Args:
        colours: marker name -> sRGB ``(r, g, b)`` (or ``"#rrggbb"``).
        n_cameras: number of cameras.
        particles: particles per filter (the paper: 1500).
        sigma: eq. 3 standard deviation (the paper: 30).
        seed: random seed (tracking is deterministic for a seed).
        pos_noise: eq. 1 position noise, px.
        vel_noise: eq. 1 velocity noise, px/frame.
        good_distance: eq. 2 distance below which a particle counts as
            high likelihood (default 2 sigma).
        min_good: a filter with fewer good particles is lost (default 2 %).
        recover_distance: eq. 2 distance of the blob pixels recovery looks
            for; stricter than ``good_distance`` so that a blob must hold
            pixels that match well (a marker's lit side) and faint clutter
            of a similar colour (a magenta book for a pink marker) is
            skipped.
        value_weight: weight of the V term of eq. 2 (see :mod:`armcap.colour`).
        luma_weight: weight of the Y term of eq. 2.
        follow_light: re-light the colour model as each camera's exposure
            and white balance drift (:mod:`armcap.lighting`).

    Raises:
        ValueError: on bad sizes or colours.
    """

    def __init__(
        self,
        colours: Mapping[str, Sequence[int] | str],
        n_cameras: int = 2,
        particles: int = 1500,
        sigma: float = 30.0,
        seed: int = 0,
        pos_noise: float = 15.0,
        vel_noise: float = 4.0,
        good_distance: float | None = None,
        min_good: int | None = None,
        recover_distance: float = RECOVER_DISTANCE,
        value_weight: float = VALUE_WEIGHT,
        luma_weight: float = LUMA_WEIGHT,
        follow_light: bool = True,
    ) -> None:
        if n_cameras < 1 or particles < 1 or not sigma > 0:
            raise ValueError(f"need n_cameras, particles >= 1 and sigma > 0, got {n_cameras}, {particles}, {sigma}")
        self.model = ColourModel(colours, value_weight=value_weight, luma_weight=luma_weight)
        self.n_cameras, self.n_particles, self.sigma = int(n_cameras), int(particles), float(sigma)
        self.pos_noise, self.vel_noise = float(pos_noise), float(vel_noise)
        self.good_distance = 2.0 * self.sigma if good_distance is None else float(good_distance)
        self.recover_distance = float(recover_distance)
        self.min_good = max(1, round(0.02 * particles)) if min_good is None else int(min_good)
        self.rng = np.random.default_rng(seed)
        k = self.n_cameras * N_MARKERS
        self.marker_of = np.tile(np.arange(N_MARKERS), self.n_cameras)  # (K,)
        self._camera_of = np.repeat(np.arange(self.n_cameras), N_MARKERS)  # (K,)
        self._all = np.arange(k)
        # Pairs of filters of one camera whose markers share a colour.
        pairs = [(c * N_MARKERS + i, c * N_MARKERS + j)
                 for c in range(self.n_cameras) for i, j in self.model.shared_pairs()]
        self._twins = tuple(np.array(p, dtype=np.intp).reshape(-1) for p in zip(*pairs)) if pairs else (
            np.zeros(0, np.intp), np.zeros(0, np.intp))
        self.bank: ParticleBank | None = None
        self.lost: BoolArray = np.ones(k, bool)
        self.last: FloatArray = np.full((k, 2), np.nan)  # last good estimate per filter
        self._clear: FloatArray = np.full((k, 2), np.nan)  # last estimate that showed its band (CLEAR_SHOWN)
        self.points: FloatArray = np.full((k, 2), np.nan)
        self.confidence: FloatArray = np.zeros(k)
        self.shown: FloatArray = np.full(k, np.nan)  # blob area against the T-pose's
        self._touching = np.zeros(k, bool)  # split from a same-coloured twin's blob this frame
        self._depth: FloatArray = np.full(k, np.nan)  # each marker's depth in each camera (any scale)
        self._order: FloatArray = np.full(k, np.nan)  # the depths that say which of two is in front
        self._tpose_area: FloatArray = np.full(k, np.nan)
        self._tpose_depth: FloatArray = np.full(k, np.nan)  # the first depths told after start
        self._alone_radius: FloatArray = np.full(k, np.nan)  # disc radius of its blob last seen alone, at T-pose depth
        self.behind: BoolArray = np.zeros(k, bool)  # this frame's views of a band behind its twin
        self._searched = np.zeros(k, bool)  # brought back by a search this frame
        self.follow_light = bool(follow_light)
        self.light: LightingGain | None = None
        self.clutter: StaticClutter | None = None
        self._light_models(np.ones((self.n_cameras, 3)))
        self.frame = 0
        self.lost_for = np.zeros(k, np.intp)  # frames each filter has been lost
        self.hints: FloatArray = np.full((k, 2), np.nan)  # where the other views expect a lost marker
        self._skip_hint = np.zeros(k, bool)  # a filter that drifted off: its next hint may be where it went
        self._off_blob = np.zeros(k, np.intp)  # frames each live estimate has sat on no blob of its colour
        self._blob_cache: dict[tuple, tuple[FloatArray, FloatArray]] = {}
        self._images: list[Image] = []  # this frame's, for blobs()

    # -- set-up ---------------------------------------------------------------

    def _check(self, images: Sequence[Image]) -> list[Image]:
        if len(images) != self.n_cameras:
            raise ValueError(f"need {self.n_cameras} images, got {len(images)}")
        out = []
        for c, img in enumerate(images):
            if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
                raise ValueError(f"image {c} must be (h, w, 3) uint8, got {img.shape} {img.dtype}")
            out.append(np.ascontiguousarray(img))
        return out

    def start(self, images: Sequence[Image]) -> None:
        """Find the markers in T-pose images (sec. 3.1) and seed every filter.

        Args:
            images: one ``(h, w, 3) uint8`` BGR image per camera.

        Raises:
            TrackingError: when a camera does not show all six markers in T-pose order.
            ValueError: on a wrong number or kind of images.
        """
        imgs = self._check(images)
        found = np.concatenate([detect_tpose(img, self.model, camera=c) for c, img in enumerate(imgs)])
        sizes = np.repeat([[img.shape[1], img.shape[0]] for img in imgs], N_MARKERS, axis=0)
        k = self.n_cameras * N_MARKERS
        self.bank = ParticleBank(k, self.n_particles, sizes, self.pos_noise, self.vel_noise, rng=self.rng)
        self.bank.reseed(np.arange(k), found, SEED_RADIUS)
        self.lost[:] = False
        self._touching[:] = False
        self._tpose_depth[:] = self._depth[:] = self._order[:] = np.nan
        self._alone_radius[:] = np.nan
        self.last[:] = found
        self._clear[:] = found
        self.points[:] = found
        self.confidence[:] = 1.0
        m = k * self.n_particles
        self._pix = np.empty((1, m, 3), np.uint8)
        self.clutter = StaticClutter(self.model, imgs, found.reshape(self.n_cameras, N_MARKERS, 2))
        self.light = LightingGain(imgs)
        self._light_models(self.light.gain.copy())
        _, area = refine_views(self._refiners, imgs, found, self._camera_of, self.marker_of)
        self._tpose_area[:] = np.where(area > 0, area, np.nan)

    def _light_models(self, gains: FloatArray) -> None:
        """Each camera's colour model (and what is built on it) lit by its gain."""
        self._lit_by = gains
        self.models = [self.model if np.all(g == 1.0) else self.model.lit(g) for g in gains]
        self._distance = SlotDistance([self.models[k // N_MARKERS] for k in self._all],
                                      self.marker_of, self.n_particles)  # eq. 2, hot path
        self._refiners = [BlobRefiner(m) for m in self.models]
        if self.clutter is not None:
            self.clutter.relight(self.models, gains)  # what the still room shows in this light

    def _follow_light(self, imgs: list[Image]) -> None:
        """Re-light the colour models where a camera's exposure or white balance drifted."""
        assert self.light is not None
        gains = self.light.measure(imgs)
        if np.any(np.abs(gains - self._lit_by) > LIGHT_TOLERANCE):
            self._light_models(gains.copy())

    @property
    def _tpose_radius(self) -> FloatArray:
        """``(K,) float``, the radius of a disc of each marker's T-pose blob area, px (nan: none)."""
        return np.sqrt(self._tpose_area / np.pi)

    @property
    def _depth_scale(self) -> FloatArray:
        """``(K,) float``, how much larger each marker looks than in the T-pose, from its depths
        then and now (:meth:`depth`; 1 where either is unknown)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            scale = self._tpose_depth / self._depth
        return np.where(np.isfinite(scale), scale, 1.0)

    @property
    def particles(self) -> FloatArray:
        """``(c, 6, N, 2) float32`` view of the particle positions, for drawing."""
        bank = self._require()
        return bank.state[..., :2].reshape(self.n_cameras, N_MARKERS, self.n_particles, 2)

    def _require(self) -> ParticleBank:
        if self.bank is None:
            raise RuntimeError("Tracker.start() must be called before update()")
        return self.bank

    # -- measurement ----------------------------------------------------------

    def _sq_distance(self, imgs: list[Image], ks: npt.NDArray[np.intp] | None) -> npt.NDArray[np.float32]:
        """Eq. 2 squared distance of every particle of filters ``ks`` (None = all).

        Returns ``(len(ks), N) float32``, rows in ascending filter order.
        """
        bank = self._require()
        n = self.n_particles
        if ks is None:
            xy, kk = bank.xy, self._all
        else:
            kk = np.sort(ks)
            xy = bank.xy[:, kk]
        pix = self._pix[:, : kk.size * n]
        cams = kk // N_MARKERS
        for c in range(self.n_cameras):  # one lookup per camera (rows of a camera are contiguous)
            rows = np.flatnonzero(cams == c)
            if rows.size:
                lo, hi = rows[0] * n, (rows[-1] + 1) * n
                # Nearest-pixel lookup: remap rounds, and pixel (col, row) is centred
                # on (col + .5, row + .5), so x - .5 rounds to floor(x) = col.
                mx = xy[0, rows[0] : rows[-1] + 1].reshape(1, -1) - np.float32(0.5)
                my = xy[1, rows[0] : rows[-1] + 1].reshape(1, -1) - np.float32(0.5)
                cv2.remap(imgs[c], mx, my, cv2.INTER_NEAREST, dst=pix[:, lo:hi], borderMode=cv2.BORDER_REPLICATE)
        return self._distance(pix, None if ks is None else kk).reshape(kk.size, n)

    # -- per frame ------------------------------------------------------------

    def update(self, images: Sequence[Image], in_place: bool = False) -> TrackState:
        """Track one frame (secs. 3.2-3.3).

        Args:
            images: one ``(h, w, 3) uint8`` BGR image per camera, the sizes
                of the start images.
            in_place: the caller has no further use for the images: the
                clutter is greyed in them, not in a copy
                (:meth:`armcap.clutter.StaticClutter.remove`).

        Returns:
            The frame's :class:`TrackState`.

        Raises:
            RuntimeError: before :meth:`start`.
            ValueError: on a wrong number or kind of images.
        """
        bank = self._require()
        imgs = self._check(images)
        self.frame += 1
        self._blob_cache.clear()
        if self.follow_light and self.frame % LIGHT_EVERY == 0:
            self._follow_light(imgs)
        imgs = self._images = self.clutter.remove(imgs, self._lit_by, in_place)
        bank.predict()
        d2 = self._sq_distance(imgs, None)
        self._exclude(d2)
        good = np.count_nonzero(d2 < np.float32(self.good_distance**2), axis=1)
        self.lost |= good < self.min_good
        self._weigh(self._all, d2)
        est = bank.estimate()
        self.points[:] = np.where(self.lost[:, None], np.nan, est)
        self._searched[:] = False
        if self.lost.any():
            good = self._recover(imgs, good)  # updates points of the filters it revives
        live = ~self.lost
        bank.resample(which=live)
        self._fix_duplicates(good)
        live = ~self.lost
        self.points[~live] = np.nan
        self._refine(imgs, good)  # may drop a filter that has left its marker's colour, or sits on its twin's blob
        live = ~self.lost
        self.last[live] = self.points[live]
        with np.errstate(invalid="ignore"):
            clear = live & ((self.shown >= CLEAR_SHOWN) | self.behind)
        self._clear[clear] = self.points[clear]
        self.confidence[:] = np.where(live, np.minimum(1.0, good / (CONFIDENT_FRACTION * self.n_particles)), 0.0)
        c = self.n_cameras
        return TrackState(
            points=self.points.reshape(c, N_MARKERS, 2).copy(),
            confidence=self.confidence.reshape(c, N_MARKERS).copy(),
            lost=self.lost.reshape(c, N_MARKERS).copy(),
            shown=self.shown.reshape(c, N_MARKERS).copy(),
            behind=self.behind.reshape(c, N_MARKERS).copy(),
        )

    def _exclude(self, d2: npt.NDArray[np.float32]) -> None:
        """Keep each filter's particles off its same-coloured twin's band (in place).

        A filter's particles within :data:`EXCLUDE` times its live twin's
        T-pose radius of where the twin is going (its last estimate plus its
        cloud's velocity) get eq. 2 distance ``2 * good_distance``, as if off
        its colour, when the twin's band cannot be this filter's:

        - the two markers are apart (the twin's disc and this filter's last
          one do not overlap): the few particles that strayed that far would
          otherwise take the filter over to the twin's evenly lit band;
        - the twin is nearer the camera (:meth:`depth`): two markers lined up
          in a camera show one blob, the nearer one's. The farther filter sees
          only what shows of its own band beside the twin's (its particles
          would otherwise slide onto the larger band), and is lost when
          nothing does.

        The twin's band is a disc of its T-pose radius, scaled by its depth
        then and now (nearer the camera, larger).

        Args:
            d2 : (K, N) float32, every particle's squared eq. 2 distance.
        """
        a, b = self._twins
        if a.size == 0:
            return
        bank = self._require()
        mine, twin = np.concatenate([a, b]), np.concatenate([b, a])  # every filter against its twin
        behind = self._farther(mine, twin)
        radius = self._tpose_radius
        going = (self.last[twin] + bank.velocity[:, twin].mean(axis=2).T).astype(np.float32)
        with np.errstate(invalid="ignore"):
            apart = np.hypot(*(self.last[mine] - going).T) > radius[mine] + radius[twin]  # nan: False
        use = np.flatnonzero(~self.lost[twin] & np.isfinite(radius[twin]) & (behind | apart))
        if use.size == 0:
            return
        ks, reach = mine[use], EXCLUDE * radius[twin[use]] * self._depth_scale[twin[use]]
        off = bank.xy[:, ks] - going[use].T[:, :, None]  # (2, k, N)
        inside = np.einsum("jkn,jkn->kn", off, off) < (reach**2).astype(np.float32)[:, None]
        rows = d2[ks]
        d2[ks] = np.where(inside, np.maximum(rows, np.float32((2.0 * self.good_distance) ** 2)), rows)

    def _refine(self, imgs: list[Image], good: npt.NDArray[np.intp]) -> None:
        """Move every live estimate to its blob's centre (:mod:`armcap.refine`).

        The blob takes the other pieces of its colour that fit with it in the
        band's outline (:data:`OUTLINE` times its T-pose radius, at its depth
        now): a band seen end on, the arm through it, whose shaded side has
        faded, is two pieces, and the blob under the estimate only one side
        (lighting seed 1: the left elbow band 12-13 px off for 60 frames).
        Not where a same-coloured marker is near, whose band the pieces may be.

        Two same-coloured markers whose bands touch make one blob: both
        estimates would move to its centre, which is neither's. On a blob
        over :data:`MERGED_SHOWN` of a marker's T-pose area (measured in one
        window round both: each estimate's own window cuts it where it will)
        each takes its own side of it (:meth:`armcap.refine.BlobRefiner.split`);
        a smaller one, under both however far apart they are, is
        one marker's, and of two filters on it the one behind the other, else
        the one that came from farther, is lost (:meth:`_newcomer`): a filter
        whose marker went fast or hidden slides onto its twin's band. Unless
        recovery's stricter colours see two blobs there, one under each
        filter: two bands that a shaded rim joins, each filter takes its
        blob's centre, and neither shows anything the 3D can weigh (``shown``
        0). But where one of the two markers is behind the other
        (:meth:`depth`), the one behind sees what shows of its band beside
        the front one's: the blob less the front band's disc (its radius as
        last seen alone, at least its T-pose one, at its depth now). While that is at least
        :data:`BEHIND_SHOWS` of its own disc, on its side of the front
        band's centre (not the front band's far rim) and no rim round the front
        band (:meth:`_shows_behind`), it is the estimate, flagged
        (:attr:`TrackState.behind`: the shared blob's pull leaves the view
        too biased in depth to triangulate), the front band's estimate goes to
        its disc's centre (off the pull toward the one behind) and its particles
        with it (left where the pull put them, the next frame's estimate starts
        pulled again), and the filter
        behind is lost when less shows; one that a search has just put there is
        a newcomer, as above.
        The particles follow an estimate that took its own part of a
        shared blob, and one that refined more than its marker's T-pose
        radius away (the cloud slid off its band), whose velocities are also
        zeroed.
        """
        before = self.points.copy()
        self.behind[:] = False
        widest = WIDEST * np.sqrt(self._tpose_area)
        widest[np.isnan(widest)] = np.inf  # no T-pose blob: no limit
        # With a same-coloured marker near, the pieces round a blob may be the twin's: no outline.
        a, b = self._twins
        near = self._near_twins()
        outline = OUTLINE * self._tpose_radius * self._depth_scale
        outline[a[near]] = outline[b[near]] = np.nan
        self.points[:], area = refine_views(self._refiners, imgs, self.points, self._camera_of, self.marker_of, widest,
                                            outline)
        usable = np.concatenate([refiner.usable for refiner in self._refiners])
        with np.errstate(invalid="ignore"):
            self.shown[:] = np.where(usable & ~self.lost, area / self._tpose_area, np.nan)
        # A blob with no same-coloured marker near it is its band's alone: how large it looks.
        near = self._near_twins()
        alone = ~self.lost & (area > 0)
        alone[a[near]] = alone[b[near]] = False
        self._alone_radius[alone] = np.sqrt(area[alone] / np.pi) / self._depth_scale[alone]
        # A filter whose estimate has sat on no blob of its colour for a while follows
        # something else (the room under a changed light): it is lost, and recovery looks.
        self._off_blob = np.where(~self.lost & usable & (area == 0), self._off_blob + 1, 0)
        drifted = self._off_blob >= OFF_BLOB_FRAMES
        if drifted.any():
            self.lost |= drifted
            self.points[drifted] = np.nan
            self._off_blob[drifted] = 0
            # A hint put it there as likely as not (the other camera's view of the same wrong
            # spot): recovery searches for its blob first.
            self._skip_hint |= drifted
        # Two same-coloured bands that touch make one blob, whose centre is neither's. On
        # a blob big enough for both, each filter takes its own side (from where it last
        # was) and its particles move with it; a smaller blob is one marker's.
        bank = self._require()
        self._touching[:] = False
        for ka, kb in zip(*self._twins):
            if self.lost[ka] or self.lost[kb]:
                continue
            gap = float(np.hypot(*(self.points[ka] - self.points[kb])))
            sides = None
            cam = ka // N_MARKERS
            if gap < self._refiners[cam].window:
                anchors = self.last[[ka, kb]]
                if not (np.isfinite(anchors).all() and np.hypot(*(anchors[0] - anchors[1])) > OCCUPIED_MARGIN):
                    anchors = before[[ka, kb]]
                sides = self._refiners[cam].split(imgs[cam], anchors, int(self.marker_of[ka]),
                                                  MERGED_SHOWN * np.fmin(self._tpose_area[ka], self._tpose_area[kb]))
            if sides is not None:
                self._touching[[ka, kb]] = True
                for k, centre, pixels in zip((ka, kb), *sides):
                    self.points[k] = centre
                    self.shown[k] = pixels / self._tpose_area[k]
            elif gap < OCCUPIED_MARGIN or (gap < self._refiners[cam].window and self._refiners[cam].shared(
                    imgs[cam], self.points[[ka, kb]], int(self.marker_of[ka]))):
                apart = self._apart(cam, imgs[cam], before[[ka, kb]], int(self.marker_of[ka]))
                if apart is not None:
                    # Two bands that only the refining colours join: each filter takes its own band's
                    # blob of those colours, and its particles follow (they would slide onto the rim).
                    # Neither view says how much of its marker it shows (the 3D gives them no weight).
                    self._touching[[ka, kb]] = True
                    self.points[[ka, kb]], self.shown[[ka, kb]] = apart, 0.0
                elif (back := self._behind(ka, kb)) >= 0 and not self._searched[back]:
                    # One band in front of the other: what shows of the one behind is the blob less
                    # the front band's disc. Enough of it is reported, not triangulated.
                    front = ka + kb - back
                    rest = self._shows_behind(imgs[cam], back, front, before[back])
                    if rest is not None:  # the front band's estimate, and its particles, go to its disc's centre
                        self.points[back], self.shown[back], self.behind[back] = rest[0], 0.0, True
                        self.points[front] = rest[2]
                        self._touching[front] = True
                    else:
                        self.lost[back], self.points[back] = True, np.nan
                else:  # one blob, too small for both: it is one marker's
                    k = self._newcomer(ka, kb, good)
                    self.lost[k], self.points[k] = True, np.nan
        # The particles go with an estimate that took its side of a shared blob, and with one
        # whose cloud has slid off the blob it refines onto (a band's colour grown faint in a
        # changed light, or half hidden), which would go on to the nearest pixels of a like
        # colour: that cloud is brought back over the blob, at rest.
        with np.errstate(invalid="ignore"):
            off = ~self.lost & ~self._touching & (area > 0)
            off &= np.hypot(*(self.points - before).T) > self._tpose_radius
        moved = self._touching | off
        bank.state[moved, :, :2] += (self.points[moved] - before[moved]).astype(np.float32)[:, None, :]
        bank.state[off, :, 2:] = 0.0  # what carried it off

    def _near_twins(self) -> BoolArray:
        """Per pair of same-coloured filters (:attr:`_twins`), whether they are within a refining
        window of each other (a lost one where it was last)."""
        where = np.where(self.lost[:, None], self.last, self.points)
        a, b = self._twins
        with np.errstate(invalid="ignore"):
            return np.hypot(*(where[a] - where[b]).T) < self._refiners[0].window

    def _shows_behind(self, img: Image, back: int, front: int, near: FloatArray,
                      was: FloatArray | None = None) -> tuple[FloatArray, float, FloatArray] | None:
        """What shows of filter ``back``'s band (estimate ``near``) behind its same-coloured twin
        ``front``'s (:meth:`armcap.refine.BlobRefiner.beside`): the centroid and pixel count of
        the blob less the front band's disc, and the disc's centre; None unless that is at least
        :data:`BEHIND_SHOWS` of ``back``'s disc, on its side of the front band's centre (not the
        front band's far rim), centred outside :data:`FRONT_RIM` of the disc (not a rim all round
        a front band that looks larger than its disc), and within its disc of ``was`` (default:
        where its filter was last).

        The front band's disc has its radius as last seen alone, at least its T-pose one, at its
        depth now (an elbow band turned toward the camera looks larger than its depth says), and
        is found round the front band's last estimate."""
        scale = self._depth_scale
        radius = np.fmax(self._tpose_radius[front], self._alone_radius[front]) * scale[front]
        anchor = self.last[front] if np.all(np.isfinite(self.last[front])) else self.points[front]
        rest = self._refiners[back // N_MARKERS].beside(img, anchor, float(radius), near, int(self.marker_of[back]))
        was = self.last[back] if was is None else was
        if (rest is None or not rest[1] >= BEHIND_SHOWS * self._tpose_area[back] * scale[back] ** 2
                or not np.dot(rest[0] - rest[2], near - rest[2]) > 0
                or not np.hypot(*(rest[0] - rest[2])) > FRONT_RIM * radius
                or not np.hypot(*(rest[0] - was)) <= self._tpose_radius[back] * scale[back]):
            return None
        return rest

    def _weigh(self, ks: npt.NDArray[np.intp], d2: npt.NDArray[np.float32]) -> None:
        """Eqs. 3-4 for filters ``ks``; the exponent is shifted per filter against underflow."""
        w = d2 - d2.min(axis=1, keepdims=True)
        w *= np.float32(-0.5 / self.sigma**2)
        np.exp(w, out=w)
        self._require().weigh(w, None if ks.size == self.bank.n_filters else ks)

    # -- recovery (sec. 3.3) --------------------------------------------------

    def _claimed(self, k: int, centre: FloatArray, radius: float) -> bool:
        """Whether a blob belongs to another filter of ``k``'s colour and camera.

        It does when another live filter sits on it, or when another filter's
        position (the current estimate if live, else its last one) is nearer
        to it than ``k``'s last position, while that is recent (a filter lost
        for over :data:`PATIENT_AFTER` frames has no say where its marker is now).
        """
        cam, m = divmod(k, N_MARKERS)
        mine = self.last[k] if self.lost_for[k] <= PATIENT_AFTER else np.full(2, np.nan)
        for other in self.model.members(m):
            j = cam * N_MARKERS + other
            if j == k:
                continue
            pos = self.last[j] if self.lost[j] else self.points[j]
            if not np.all(np.isfinite(pos)):
                continue
            gap = float(np.hypot(*(pos - centre)))
            if not self.lost[j] and gap < radius + OCCUPIED_MARGIN:
                return True
            # Nearer to the twin than to where this filter was: the twin's, unless this
            # filter was lost on the twin's own spot (it had drifted there), where
            # nearness says nothing.
            apart = np.all(np.isfinite(mine)) and float(np.hypot(*(mine - pos))) > radius + OCCUPIED_MARGIN
            if apart and gap < float(np.hypot(*(mine - centre))):
                return True
        return False

    def _blobs(self, camera: int, img: Image, marker: int, roi: tuple[int, int, int, int] | None,
               step: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:func:`find_blobs`, once per frame for each camera, colour and region."""
        key = (camera, int(self.model.group[marker]), roi, step)
        if key not in self._blob_cache:
            self._blob_cache[key] = find_blobs(img, self.models[camera], marker, roi=roi, step=step,
                                               threshold=self.recover_distance)
        return self._blob_cache[key]

    def _free_blob(self, img: Image, k: int, roi: tuple[int, int, int, int] | None, step: int,
                   near: FloatArray | None = None) -> tuple[FloatArray, float] | None:
        """The best unclaimed blob of filter ``k``'s colour: nearest to ``near`` (default its
        last position), else largest; its centre and reach (:func:`find_blobs`)."""
        centres, areas, reach = self._blobs(k // N_MARKERS, img, int(self.marker_of[k]), roi, step)
        return self._unclaimed(k, centres, areas, reach, self.last[k] if near is None else near)

    def _shaded_blob(self, img: Image, k: int, roi: tuple[int, int, int, int]) -> tuple[FloatArray, float] | None:
        """The unclaimed blob nearest filter ``k``'s last position by the refining colours (a band's
        shaded side, too dark for recovery's), if it shows :data:`SHADED_SHOWN` of the marker and
        no live filter of any colour sits on it (these hues are loose enough to take a glove's)."""
        cam = k // N_MARKERS
        centres, areas, reach = self._refiners[cam].blobs(img, roi, int(self.marker_of[k]))
        sl = slice(cam * N_MARKERS, (cam + 1) * N_MARKERS)
        others = self.points[sl][~self.lost[sl]]
        gaps = np.hypot(*(centres[:, None, :] - others[None]).transpose(2, 0, 1))  # (blobs, others)
        free = ~np.any(gaps < np.sqrt(areas / np.pi)[:, None] + OCCUPIED_MARGIN, axis=1)
        keep = free & (areas >= SHADED_SHOWN * self._tpose_area[k])
        return self._unclaimed(k, centres[keep], areas[keep], reach[keep], self.last[k])

    def _unclaimed(self, k: int, centres: FloatArray, areas: FloatArray, reach: FloatArray,
                   near: FloatArray) -> tuple[FloatArray, float] | None:
        """Of blobs (largest first), the nearest to ``near`` (the largest where it is unknown) that
        is not another filter's (:meth:`_claimed`): its centre and reach."""
        radii = np.sqrt(areas / np.pi)
        order = np.arange(len(areas))
        if np.all(np.isfinite(near)):
            order = np.argsort(np.hypot(*(centres - near).T), kind="stable")
        for i in order:
            if not self._claimed(k, centres[i], radii[i]):
                return centres[i], float(reach[i])
        return None

    def _recover(self, imgs: list[Image], good: npt.NDArray[np.intp]) -> npt.NDArray[np.intp]:
        """Re-detect and reseed the lost filters; return the updated good counts.

        A lost filter with a hint (:meth:`hint`) is reseeded there first. One
        that the hint does not bring back, or that has none, searches round
        its last position and, in turns, the whole image, in the same frame.
        One still lost, behind a live same-coloured twin, is reseeded on what
        shows of its band beside the twin's (:meth:`_seed_behind`).
        """
        self.lost_for = np.where(self.lost, self.lost_for + 1, 0)
        hinted = [k for k in np.flatnonzero(self.lost) if self._reseed_on_hint(imgs, int(k))]
        good = self._measure(imgs, hinted, good)
        searched = [k for k in np.flatnonzero(self.lost) if self._search(imgs, int(k))]
        good = self._measure(imgs, searched, good)
        self._searched[searched] = ~self.lost[searched]
        behind = [k for k in np.flatnonzero(self.lost) if self._seed_behind(imgs, int(k))]
        return self._measure(imgs, behind, good)

    def _reseed_on_hint(self, imgs: list[Image], k: int) -> bool:
        """Reseed lost filter ``k`` where the other views put it: on the free blob nearest to
        that, else right there unless a live filter of its colour sits there; whether it was."""
        if self._skip_hint[k]:
            self._skip_hint[k] = False  # this once, its blob is searched for first
            return False
        hint = self.hints[k]
        if not np.all(np.isfinite(hint)):
            return False
        bank = self._require()
        blob = self._free_blob(imgs[k // N_MARKERS], k, _box(hint, HINT_SEARCH), 1, near=hint)
        if blob is not None:
            bank.reseed([k], blob[0][None], max(2.0, blob[1]))
        elif not self._claimed(k, hint, 0.0):
            bank.reseed([k], hint[None], HINT_SPREAD)
        else:
            return False
        return True

    def _search(self, imgs: list[Image], k: int) -> bool:
        """Reseed lost filter ``k`` on a free blob of its colour round its last position, else
        (every :data:`WIDE_EVERY` frames) in the whole image; whether one was found. Without
        one it is parked at its last position. Lost for over :data:`PATIENT_AFTER` frames, it
        searches every other frame."""
        if self.lost_for[k] > PATIENT_AFTER and (self.frame + k) % 2:
            return False
        bank = self._require()
        img = imgs[k // N_MARKERS]
        blob = None
        if np.all(np.isfinite(self.last[k])):
            blob = self._free_blob(img, k, _box(self.last[k], NEAR_SEARCH), 1)
            if blob is None:
                blob = self._shaded_blob(img, k, _box(self.last[k], NEAR_SEARCH))
        if blob is None and (self.frame + k) % WIDE_EVERY == 0:
            blob = self._free_blob(img, k, None, WIDE_STEP)
        if blob is not None:
            bank.reseed([k], blob[0][None], max(2.0, blob[1]))
            return True
        if np.all(np.isfinite(self.last[k])):
            bank.reseed([k], self.last[k][None], SEED_RADIUS)  # park at the last position
        return False

    def _seed_behind(self, imgs: list[Image], k: int) -> bool:
        """Reseed lost filter ``k`` on what shows of its band beside a live same-coloured twin in
        front of it (:meth:`_shows_behind`, round where the band last showed :data:`CLEAR_SHOWN` of
        itself, else round its last position), unless the other views put
        it farther than :data:`HINT_SEARCH` from there (:meth:`hint`); whether it was. Without
        the bound to its last position, clap seed 2 put the hidden left shoulder's filter on the
        right elbow band's rim, 150 px away, for 7 frames; without the hint's, punch seed 2 put
        it there for 13, its last position taken over from the elbow's filter (:meth:`swap`).

        Recovery's search leaves the blob they share to the twin's filter (:meth:`_claimed`), so
        a band whose filter was lost beside its twin was not found again until it came out: in
        crossing seed 0, the left shoulder band in the right camera, its filter lost where the
        hidden right elbow's slid onto it, was null for 8 frames in view.

        The twin's estimate goes to its disc's centre, as in :meth:`_refine`: its particles,
        pulled toward this band, put it within :data:`OCCUPIED_MARGIN` of this filter's, and
        :meth:`_fix_duplicates` lost this one again (crossing seed 8: the left shoulder in the
        left camera, for 22 frames).

        Where the band last showed clearly comes first: while the band is hidden its filter may be
        reseeded for a frame or two on a sliver of its twin's band or its own, and its last position
        is then where it never was. Crossing seed 11: the hidden right shoulder's filter, twice for
        a frame on the left elbow band's lower edge 15 px below the shoulder, was then reseeded
        beside that band as it moved down, took it over and held it for 6 frames (each 22-25 px
        off). Ad hoc, on the benchmark's sessions: crossing seeds 0-18 298 -> 267 frames off 15 px,
        the other scenarios' seeds 0-6 157 -> 153; the clear position alone, or the last position
        first, left crossing at 275 and 281."""
        cam, m = divmod(k, N_MARKERS)
        if not np.all(np.isfinite(self.last[k])):
            return False
        for other in self.model.members(m):
            j = cam * N_MARKERS + other
            if j == k or self.lost[j] or self._behind(k, j) != k:
                continue
            for n, was in enumerate((self._clear[k], self.last[k])):
                if not np.all(np.isfinite(was)) or (n and np.array_equal(was, self._clear[k])):
                    continue  # unknown, or the same place looked at already
                rest = self._shows_behind(imgs[cam], k, j, was, was)
                if rest is not None and not np.hypot(*(rest[0] - self.hints[k])) > HINT_SEARCH:  # no hint: nan
                    self._require().reseed([k], rest[0][None], max(2.0, float(np.sqrt(rest[1] / np.pi))))
                    self.points[j] = rest[2]
                    return True
        return False

    def _measure(self, imgs: list[Image], ks: list[np.intp], good: npt.NDArray[np.intp]) -> npt.NDArray[np.intp]:
        """Weigh reseeded filters ``ks`` (ascending) on this frame; those with ``min_good`` good
        particles are live again, with an estimate. Returns the updated good counts."""
        if not ks:
            return good
        kk = np.array(ks)
        d2 = self._sq_distance(imgs, kk)
        good = good.copy()
        good[kk] = np.count_nonzero(d2 < np.float32(self.good_distance**2), axis=1)
        self._weigh(kk, d2)
        self.lost[kk] = good[kk] < self.min_good
        self.points[kk] = np.where(self.lost[kk, None], np.nan, self._require().estimate()[kk])
        return good

    def _fix_duplicates(self, good: npt.NDArray[np.intp]) -> None:
        """Two live filters of one colour on one spot: one is lost (:meth:`_newcomer`).

        The spot belongs to the marker in front, else to the one that was
        there: a filter whose own marker was hidden drifts onto its twin's
        blob, while the twin's filter stays put. Which one has more good
        particles says nothing of that.
        """
        a, b = self._twins
        if a.size == 0:
            return
        gap = self.points[a] - self.points[b]
        close = np.flatnonzero(np.einsum("ij,ij->i", gap, gap) < OCCUPIED_MARGIN**2)  # nan -> False
        for i in close:
            ka, kb = a[i], b[i]
            if self._touching[ka] and self._touching[kb]:
                continue  # two bands that touch, split last frame: each keeps its side (:meth:`_refine`)
            if not (self.lost[ka] or self.lost[kb]):
                self.lost[self._newcomer(ka, kb, good)] = True

    def _apart(self, camera: int, img: Image, points: FloatArray, marker: int) -> FloatArray | None:
        """The centres ((2, 2) float) of the two blobs of recovery's stricter colours that two
        same-coloured filters' ``points`` ((2, 2) float) lie on, each within its blob's reach
        (:func:`armcap.detect.find_blobs`), or None when they do not lie on two."""
        centres, _, reach = self._blobs(camera, img, marker, _box(points.mean(axis=0), NEAR_SEARCH), 1)
        if len(centres) < 2:
            return None
        gaps = np.hypot(*(points[:, None, :] - centres[None]).transpose(2, 0, 1))  # (2, blobs)
        own = np.argmin(gaps, axis=1)
        if own[0] == own[1] or not np.all(gaps[[0, 1], own] <= reach[own]):
            return None
        return centres[own]

    def _farther(self, ka: npt.ArrayLike, kb: npt.ArrayLike) -> BoolArray:
        """Whether filter ``ka``'s marker is behind filter ``kb``'s in their camera (:meth:`depth`'s
        order; elementwise; False where either is unknown)."""
        return self._order[ka] > self._order[kb] / (1.0 - FRONT_MARGIN)  # nan: False

    def _behind(self, ka: int, kb: int) -> int:
        """Which of two filters' markers is behind the other in their camera (:meth:`depth`), -1 if not known."""
        if self._farther(ka, kb):
            return int(ka)
        if self._farther(kb, ka):
            return int(kb)
        return -1

    def _newcomer(self, ka: int, kb: int, good: npt.NDArray[np.intp]) -> int:
        """Of two filters on one spot, the one whose marker is behind the other (:meth:`depth`), else
        the one that came from farther (without history, the weaker)."""
        back = self._behind(ka, kb)
        if back >= 0:
            return back
        spot = 0.5 * (self.points[ka] + self.points[kb])
        came_a = np.hypot(*(self.last[ka] - spot))
        came_b = np.hypot(*(self.last[kb] - spot))
        if not np.isfinite(came_a) or not np.isfinite(came_b):
            return int(kb if good[kb] <= good[ka] else ka)
        return int(ka if came_a > came_b else kb)

    # -- hooks ----------------------------------------------------------------

    def reseed(self, camera: int, marker: int, position: Sequence[float], spread: float = SEED_RADIUS) -> None:
        """Put one filter's particles round a given position (e.g. from 3D constraints).

        Args:
            camera: camera index.
            marker: marker index.
            position: ``(2,)`` pixel position.
            spread: seeding disc radius, px.
        """
        k = camera * N_MARKERS + marker
        self._require().reseed([k], np.asarray(position, float)[None], spread)
        self.lost[k] = False
        self.last[k] = position

    def swap(self, camera: int, a: int, b: int) -> None:
        """Exchange two filters of one camera: each takes over the other's particles and history.

        Used when the other camera shows that two same-coloured markers'
        filters follow each other's marker (:mod:`armcap.identity`).
        """
        ka, kb = camera * N_MARKERS + a, camera * N_MARKERS + b
        self._require().swap(ka, kb)
        for arr in (self.lost, self.last, self._clear, self.points, self.confidence, self.lost_for, self._touching):
            arr[[ka, kb]] = arr[[kb, ka]]

    def mark_lost(self, camera: int, marker: int) -> None:
        """Drop one filter into recovery from the next frame on."""
        self.lost[camera * N_MARKERS + marker] = True

    def blobs(self, camera: int, marker: int) -> FloatArray:
        """Centres of the blobs of a marker's colour in this frame's image of a camera.

        The whole-image search of recovery (shared with it, made once a
        frame), in the image without the room's clutter (:mod:`armcap.clutter`).

        Returns:
            (k, 2) float pixel centres, largest blob first.
        """
        return self._blobs(camera, self._images[camera], marker, None, WIDE_STEP)[0]

    def depth(self, depth: FloatArray, order: FloatArray | None = None) -> None:
        """How far each marker is from each camera (any positive scale per camera), e.g. from
        its 3D position: of two same-coloured markers, which one hides the other (:meth:`_exclude`).
        The first depths told after :meth:`start` are taken for the T-pose's: a band looks as many
        times larger as it is nearer than then.

        A depth unknown now (nan) is taken as the last one known: a band that no camera pair
        places now (both cameras lost it behind its twin) keeps the size it had. Taken for its
        T-pose size instead, a shoulder band farther than then had more to show behind the elbow
        band in front than it could (crossing seed 8: the left shoulder in the left camera, needing
        410 pixels where its last depth said 342, 16 frames off in 23; 2 now). Ad hoc, crossing
        seeds 0-18 267 -> 252 frames off 15 px; the other scenarios' seeds 0-6 unchanged.

        ``order``, where given, says instead which of two markers is in front, e.g. a shoulder
        put behind the other arm's same-coloured marker (:func:`armcap.identity.shoulders_behind`).
        It leaves a band's size to its depth: taken for the T-pose's, that rule put each
        shoulder of the benchmark's sessions 10-15% farther than it was, and the shoulder, once
        the rule no longer held it back, was expected to look as much larger than it did (a fifth
        to a third more of its band to show behind its twin).

        Args:
            depth : (c, 6) float, nan = unknown.
            order : (c, 6) float or None (the depths), nan = unknown.

        Raises:
            ValueError: on arrays that are not (c, 6).
        """
        given = np.asarray(depth, dtype=np.float64)
        ranks = given if order is None else np.asarray(order, dtype=np.float64)
        check_shape(given, (self.n_cameras, N_MARKERS), "depth")
        check_shape(ranks, (self.n_cameras, N_MARKERS), "order")
        told = given.reshape(-1)
        self._depth[:] = np.where(np.isnan(told), self._depth, told)  # unknown now: as last known
        self._order[:] = ranks.reshape(-1)
        unset = np.isnan(self._tpose_depth)
        self._tpose_depth[unset] = self._depth[unset]

    def hint(self, expected: FloatArray) -> None:
        """Where the other cameras expect each marker (e.g. its 3D position projected).

        A lost filter with a hint is reseeded on the free blob of its colour
        nearest to it, else round it (:data:`HINT_SPREAD`) unless a live filter
        of its colour sits there, and measured; one that this does not bring
        back, or that has no hint, searches blobs round its last position and
        in the whole image in the same frame.

        Args:
            expected : (c, 6, 2) float pixel positions, nan = no hint.
        """
        self.hints[:] = np.asarray(expected, dtype=np.float64).reshape(-1, 2)
