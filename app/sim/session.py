"""A simulated session: performer, script, two cameras, renderers and truth.

Frames (see docs/design.md, "Simulator"): the truth's 3D points are in the
interface page's body frame (origin midway between this performer's
shoulder markers as seated at calibration, +X the performer's left, +Y up,
+Z toward the cameras, unit = this performer's shoulder width / 100).
Internally the simulator works in metres with the same axes and origin
("world"); ``Session.unit`` is the metres per body unit. The true cameras
(:class:`~armcap.sim.camera.SimCamera`) map *world metres* to OpenCV camera
coordinates, ``x_c = R @ (unit * X_body) + t``; ``projection_matrix(unit)``
gives the 3x4 matrix for body-frame points and corner-origin pixels.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Mapping

import cv2
import numpy as np
import numpy.typing as npt

from ..markers import MARKERS, REFERENCE_COLOURS, parse_colour
from ..types import BoolArray, FloatArray, Image
from .background import clear_colour, room
from .body import Performer, arm_primitives, primitives, skeleton, torso_primitives
from .camera import SimCamera, place_cameras
from .render import Desk, Layer, Renderer
from .script import SimError, build_script

if TYPE_CHECKING:
    from ..calibration.file import Calibration

FPS = 30.0
#: Exposure as a fraction of the frame time (motion blur length), noise pool margin.
EXPOSURE, NOISE_MARGIN = 0.5, 24
#: Blur: one sub-frame per this many pixels of streak, at most this many.
BLUR_PX, BLUR_MAX = 5.0, 8
#: The torso (not the arms) is drawn at its sway rounded to these steps (degrees, metres), so that
#: one render of it serves many frames; the markers are always exact.
SWAY_QUANTUM = np.array([0.05, 0.05, 0.05, 0.0003, 0.0003, 0.0003])
#: A marker is visible when at least this fraction of its unoccluded projected area is.
VISIBLE_FRACTION = 0.25


@dataclass
class Truth:
    """Ground truth of a session (shapes for n frames).

    Attributes:
        points3d : (n, 6, 3) float, body frame units.
        image : (n, 2, 6, 2) float, distorted corner-origin pixels of each marker centre per camera.
        held_angle : (n,) float, the elbow angle (degrees, 180 = straight) a scenario holds still, nan elsewhere.
        held_arms : (n, 2) bool, which arms (right, left) hold ``held_angle``.
        visible : (n, 2, 6) bool (computed on first use): the centre is in
            the image and at least 25% of the marker's unoccluded projected
            area is seen.
    """

    points3d: FloatArray
    image: FloatArray
    held_angle: FloatArray
    held_arms: BoolArray
    _visible_fn: Callable[[], BoolArray] = field(repr=False, default=None)  # type: ignore[assignment]

    @property
    def visible(self) -> BoolArray:
        return self._visible_fn()


class Session:
    """A simulated two-camera session (docs/design.md, "Simulator").

    Args:
        scenario: a name in :data:`armcap.sim.SCENARIOS`.
        seconds: the length, or None for the scenario's default.
        seed: the random seed; everything is deterministic for it.
        proportion: how far each body segment may differ from nominal (0.04 = 4%).
        pose_jitter: how far (degrees, <= 5) each calibration pose is held off the ideal.
        sway: torso sway scale during free motion (1 = a few mm and degrees).
        noise: sensor noise sigma in grey levels.
        blur: whether fast motion is blurred.
        desk: whether a desk top is in front of the performer.
        threads: render the two cameras in two threads (same images, faster).
        colours: marker name -> "#rrggbb" as the cameras see them (default the reference colours).

    Raises:
        SimError: for an unknown scenario or option, or too short a length.
    """

    def __init__(self, scenario: str = "slow", seconds: float | None = None, seed: int = 0, *,
                 proportion: float = 0.04, pose_jitter: float = 3.0, sway: float = 1.0, noise: float = 2.5,
                 blur: bool = True, desk: bool = True, threads: bool = True, colours: Mapping[str, str] | None = None) -> None:
        if not 0.0 <= proportion <= 0.12:
            raise SimError(f"proportion must be within 0..0.12, got {proportion}")
        if not 0.0 <= noise <= 20.0:
            raise SimError(f"noise must be within 0..20 grey levels, got {noise}")
        self.scenario, self.seed = scenario, int(seed)
        self.fps = FPS
        self.colours = dict(REFERENCE_COLOURS if colours is None else colours)
        rgb = [parse_colour(self.colours[name], name) for name in MARKERS]
        seeds = np.random.SeedSequence(self.seed).spawn(6)
        rng = [np.random.default_rng(s) for s in seeds]
        self.performer = Performer.random(rng[0], proportion)
        self.script = build_script(scenario, seconds, rng[1], pose_jitter, sway, self.fps, self.performer,
                                   dict(zip(MARKERS, rgb)))
        self.n_frames = int(round(self.script.duration * self.fps))
        self.cameras: list[SimCamera] = place_cameras(rng[2])
        self.size = self.cameras[0].size
        self.unit = self.performer.unit
        holds = self.script.pose_holds
        self.pose_frames = np.array([int(round((a + b) / 2.0 * self.fps)) for a, b in holds])
        self.motion_range = (int(round(holds[3, 1] * self.fps)), self.n_frames)
        times = np.arange(self.n_frames) / self.fps
        self._sway = self.script.sway_at(times)
        self._skeleton = skeleton(self.performer, self.script.arm_states(times), self._sway)
        self._rgb = rgb
        points = self._skeleton[:, :6] / self.unit
        image = np.stack([cam.project(self._skeleton[:, :6]) for cam in self.cameras], axis=1)
        held_angle = np.full(self.n_frames, np.nan)
        held_arms = np.zeros((self.n_frames, 2), bool)
        for start, end, angle, arms in self.script.holds:
            sl = slice(int(np.ceil(start * self.fps - 1e-9)), min(int(np.floor(end * self.fps + 1e-9)) + 1, self.n_frames))
            held_angle[sl], held_arms[sl] = angle, arms
        self.truth = Truth(points, image, held_angle, held_arms, self._all_visible)
        desk_rng, noise_rng = rng[3], rng[4]
        self._desk = Desk(clear_colour(desk_rng, (0.1, 0.45), (0.35, 0.7))) if desk else None
        self._room_seeds = seeds[5].spawn(2)
        self._renderers_: list[Renderer] | None = None
        self._id_renderers_: list[Renderer] | None = None
        w, h = self.size
        self._noise = [np.clip(np.round(noise_rng.normal(8.0, noise, (h + NOISE_MARGIN, w + NOISE_MARGIN, 3))), 0, 16)
                       .astype(np.uint8) if noise > 0 else None for _ in self.cameras]
        self._subframes = self._blur_plan() if blur else np.ones(self.n_frames, int)
        gains = self.script.gains(times)
        #: (n, 3) float gains on (blue, green, red) of each frame, or None (the lighting never changes).
        self.gains = None if gains is None else gains
        prims = primitives(self.performer, self._skeleton[0], self._rgb)
        self._n_torso = len(torso_primitives(self.performer, self._skeleton[0]))
        self._palette = Renderer.palette([p.colour for p in prims])
        self._torso_cache: list[tuple[tuple[int, ...], Layer] | None] = [None, None]
        self.threads = threads
        self._pool: ThreadPoolExecutor | None = None
        self._visible = np.zeros((self.n_frames, 2, len(MARKERS)), bool)
        self._visible_done = np.zeros(self.n_frames, bool)

    @property
    def _renderers(self) -> list[Renderer]:
        """The two cameras' renderers, built on first use (so truth-only sessions are cheap)."""
        if self._renderers_ is None:
            self._renderers_ = [Renderer(cam, lambda w, h, s=s: room(np.random.default_rng(s), (w, h)), self._desk,
                                         props=self.script.props)
                                for cam, s in zip(self.cameras, self._room_seeds)]
        return self._renderers_

    @property
    def _id_renderers(self) -> list[Renderer]:
        """Half-resolution ID-only renderers for :meth:`frame_visibility`, built on first use."""
        if self._id_renderers_ is None:
            self._id_renderers_ = [Renderer(cam, None, self._desk, step=2, props=self.script.props)
                                   for cam in self.cameras]
        return self._id_renderers_

    def _blur_plan(self) -> np.ndarray:
        """Sub-frames per frame (n,) int: more when a marker's image moves fast."""
        img = self.truth.image
        speed = np.zeros(self.n_frames)
        if self.n_frames > 1:
            step = np.linalg.norm(np.diff(img, axis=0), axis=-1).max(axis=(1, 2))
            speed[1:] = step
            speed[:-1] = np.maximum(speed[:-1], step)
        streak = speed * EXPOSURE
        return np.where(streak < BLUR_PX, 1, np.clip(np.ceil(streak / BLUR_PX), 2, BLUR_MAX)).astype(int)

    def _check(self, i: int) -> int:
        if not 0 <= i < self.n_frames:
            raise IndexError(f"frame {i} out of range 0..{self.n_frames - 1}")
        return int(i)

    def _frame_at(self, times: FloatArray) -> FloatArray:
        return skeleton(self.performer, self.script.arm_states(times), self.script.sway_at(times))

    def _torso_layer(self, c: int, i: int) -> Layer:
        steps = np.round(self._sway[i] / SWAY_QUANTUM)
        key = tuple(int(k) for k in steps)
        cached = self._torso_cache[c]
        if cached is None or cached[0] != key:
            frame = skeleton(self.performer, np.zeros((1, 2, 4)), (steps * SWAY_QUANTUM)[None])[0]
            cached = self._torso_cache[c] = (key, self._renderers[c].layer(torso_primitives(self.performer, frame)))
        return cached[1]

    def render(self, i: int) -> list[Image]:
        """The two camera images of frame ``i``: [left, right], each (h, w, 3) uint8 BGR.

        Fast motion is blurred by averaging sub-frame renders over the
        exposure (half a frame, centred on the frame's time): one per
        :data:`BLUR_PX` pixels of the fastest marker's streak, 2 to
        :data:`BLUR_MAX`. A scenario's lighting change scales the whole image.

        Raises:
            IndexError: when ``i`` is not a frame of the session.
        """
        i = self._check(i)
        n_sub = int(self._subframes[i])
        if n_sub == 1:
            frames = self._skeleton[i:i + 1]
        else:
            frames = self._frame_at((i + EXPOSURE * np.linspace(-0.5, 0.5, n_sub)) / self.fps)
        arms = [arm_primitives(self.performer, f, self._rgb) for f in frames]
        offsets = np.random.default_rng([self.seed, i]).integers(0, NOISE_MARGIN + 1, (2, 2))

        def one(c: int) -> Image:
            renderer = self._renderers[c]
            base = self._torso_layer(c, i)
            canvases = [renderer.compose(renderer.layer(p, base, self._n_torso), self._palette) for p in arms]
            canvas = canvases[0] if n_sub == 1 else \
                (np.sum(np.stack(canvases), axis=0, dtype=np.uint16) // n_sub).astype(np.uint8)
            noise = self._noise[c]
            if noise is not None:
                oy, ox = offsets[c]
                noise = noise[oy:oy + self.size[1], ox:ox + self.size[0]]
            return renderer.finish(canvas, noise, None if self.gains is None else self.gains[i])

        self._renderers  # build them here, not in two threads at once
        if self.threads:
            if self._pool is None:
                self._pool = ThreadPoolExecutor(max_workers=2, thread_name_prefix="armcap-sim")
            return list(self._pool.map(one, range(len(self.cameras))))
        return [one(c) for c in range(len(self.cameras))]

    def close(self) -> None:
        """Stop the render threads (they also stop when the session is garbage-collected)."""
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def __del__(self) -> None:
        pool = getattr(self, "_pool", None)
        if pool is not None:
            pool.shutdown(wait=False)

    def frame_visibility(self, i: int) -> BoolArray:
        """Visibility (2, 6) bool of the markers in frame ``i`` (see :class:`Truth`)."""
        i = self._check(i)
        if not self._visible_done[i]:
            prims = primitives(self.performer, self._skeleton[i], self._rgb)
            w, h = self.size
            for c, renderer in enumerate(self._id_renderers):
                ids, area = renderer.ids(prims)
                seen = np.bincount(ids[ids >= 0].astype(np.intp), minlength=len(MARKERS))
                uv = self.truth.image[i, c]
                inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
                full = np.array([area.get(m, 0) for m in range(len(MARKERS))])
                self._visible[i, c] = inside & (seen >= VISIBLE_FRACTION * np.maximum(full, 1)) & (full > 0)
            self._visible_done[i] = True
        return self._visible[i]

    def marker_centres(self, frames: npt.ArrayLike) -> FloatArray:
        """Where the centre of what each camera shows of each marker lies, full resolution.

        The marker ID buffer of the same solids, occlusion and lens
        distortion as the images, without noise or blur: what no colour
        tracker can see past. A marker's pixels are centred as the tracker
        centres its blob (:func:`armcap.refine.blob_centre`).

        Args:
            frames : (f,) int, frame indices.

        Returns:
            (f, 2, 6, 2) float: centre (corner-origin px) of the pixels each
            marker shows, nan where it shows 20 or fewer.
        """
        from ..refine import blob_centre

        idx = np.asarray(frames, dtype=np.intp).ravel()
        renderers = [Renderer(cam, None, self._desk, step=1, props=self.script.props) for cam in self.cameras]
        out = np.full((len(idx), len(renderers), len(MARKERS), 2), np.nan)
        for n, i in enumerate(idx):
            prims = primitives(self.performer, self._skeleton[self._check(int(i))], self._rgb)
            for c, r in enumerate(renderers):
                ids, _ = r.ids(prims)
                shown = cv2.remap((ids.astype(np.int16) + 3).astype(np.uint8), r.map1, r.map2, cv2.INTER_NEAREST)
                for m in range(len(MARKERS)):
                    ys, xs = np.nonzero(shown == m + 3)
                    if len(xs) > 20:
                        out[n, c, m] = blob_centre(xs, ys) + 0.5
        return out

    def _all_visible(self) -> BoolArray:
        for i in np.flatnonzero(~self._visible_done):
            self.frame_visibility(int(i))
        return self._visible

    def true_calibration(self) -> "Calibration":
        """The simulator's own cameras as a calibration (pinhole, lens distortion left out).

        For tests and benchmarks that need calibrated cameras without
        running a calibration.
        """
        from ..calibration.file import make_calibration
        params = []
        for cam in self.cameras:
            p = cam.projection_matrix(self.unit)
            params.append((p / p[2, 3]).reshape(-1)[:11])
        return make_calibration(np.stack(params), [self.size] * 2, [0.0, 0.0], [16, 16], method="simulator")

    def info(self) -> dict:
        """What session.json holds: frame rate, sizes, pose frames, the true cameras and the performer."""
        return {
            "fps": self.fps, "n_frames": self.n_frames, "size": list(self.size),
            "pose_frames": [int(f) for f in self.pose_frames], "motion_range": [int(f) for f in self.motion_range],
            "scenario": self.scenario, "seed": self.seed,
            "body_unit_m": self.unit,
            "camera_frame": "x_cam = R @ X + t with X in metres along the body frame's axes from its origin "
                            "(X = body_unit_m * X_body); K and dist are OpenCV's (pixel centres at integers, "
                            "add 0.5 for corner origin); P_body maps body-frame points to corner-origin "
                            "undistorted pixels",
            "cameras": [dict(name=name, **cam.to_json(self.unit)) for name, cam in zip(("left", "right"), self.cameras)],
            "performer": {"shoulder_width_m": self.performer.shoulder_width, "upper_arm_m": self.performer.upper_arm,
                          "forearm_m": self.performer.forearm},
        }
