"""Where the 2D error comes from: the markers' visible parts against their joints, and the tracker against those.

Run: ``python benchmarks/bench_markers.py [--seed 0] [--step 5]``

On a ``slow`` session (cached in benchmarks/out/), for every ``--step``-th
frame of the free motion, the simulator renders each camera's marker ID
buffer at full resolution (the same solids, occlusion and lens distortion as
its images) and takes the centroid of the pixels each marker shows. Then:

- *visible part - joint*: that centroid against the true image point of the
  joint (the band's or glove's centre), mean and standard deviation per
  camera and marker: what no colour tracker can see past;
- *tracker - visible part*: ``armcap process`` with the simulator's true
  cameras (lens distortion included), its tracked points against the same
  centroids;
- the arm directions of that run against the truth (median, 95th
  percentile): the floor that the cameras as tracked set, whatever the
  calibration.

Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import load_motion, session_info, simulated  # noqa: E402

from armcap.calibration.camera import Camera  # noqa: E402
from armcap.calibration.file import Calibration, CameraCalibration, now_iso, save_calibration  # noqa: E402
from armcap.cli import main as armcap  # noqa: E402
from armcap.evaluate import pose_errors  # noqa: E402
from armcap.markers import MARKERS  # noqa: E402
from armcap.sim import Session  # noqa: E402
from armcap.sim.body import primitives  # noqa: E402
from armcap.sim.render import Renderer  # noqa: E402

CAMERAS = ("left", "right")


def true_calibration(info: dict) -> Calibration:
    """The session's own cameras, lens distortion included (session.json's K, dist, R, t)."""
    unit = info["body_unit_m"]
    cams = []
    for c in info["cameras"]:
        k, d = np.array(c["K"]), c["dist"]
        model = Camera(k[0, 0], k[0, 2] + 0.5, k[1, 2] + 0.5, d[0], d[1], np.array(c["R"]), np.array(c["t"]) / unit)
        cams.append(CameraCalibration(np.zeros(11), tuple(info["size"]), 0.0, 0, camera=model))
    return Calibration(cameras=cams, created=now_iso(), method="simulator")


def visible_centroids(session: Session, frames: np.ndarray) -> np.ndarray:
    """(f, 2, 6, 2) float: centre (corner-origin px) of the pixels each marker shows, nan under 20 px."""
    renderers = [Renderer(cam, None, session._desk, step=1, props=session.script.props) for cam in session.cameras]
    out = np.full((len(frames), 2, len(MARKERS), 2), np.nan)
    for n, i in enumerate(frames):
        prims = primitives(session.performer, session._skeleton[i], session._rgb)
        for c, r in enumerate(renderers):
            ids, _ = r.ids(prims)
            shown = cv2.remap((ids.astype(np.int16) + 3).astype(np.uint8), r.map1, r.map2, cv2.INTER_NEAREST)
            for m in range(len(MARKERS)):
                ys, xs = np.nonzero(shown == m + 3)
                if len(xs) > 20:
                    out[n, c, m] = (xs.mean() + 0.5, ys.mean() + 0.5)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--step", type=int, default=5, help="every this many frames of the free motion")
    args = ap.parse_args()
    folder = simulated("slow", args.seed)
    info = session_info(folder)
    truth = np.load(folder / "truth.npz")
    start, end = info["motion_range"]
    frames = np.arange(start, end, args.step)
    centroids = visible_centroids(Session("slow", seed=args.seed), frames)
    with tempfile.TemporaryDirectory() as tmp:
        calib, motion = Path(tmp) / "true.json", Path(tmp) / "motion.jsonl"
        save_calibration(calib, true_calibration(info))
        assert armcap(["process", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
                       "--colors", str(folder / "colors.json"), "--calibration", str(calib),
                       "--out", str(motion)]) == 0
        image, position, _ = load_motion(motion)
    joint = truth["image"][frames]
    seen = truth["visible"][frames].astype(bool) & np.isfinite(centroids[..., 0]) & np.isfinite(image[frames][..., 0])
    print(f"slow seed {args.seed}, {len(frames)} frames of free motion; px, mean (x, y) and sd (x, y)\n")
    print("| camera | marker | visible part - joint: mean | sd | tracker - visible part: mean | sd |")
    print("| --- | --- | --- | --- | --- | --- |")
    for c in range(2):
        for m in range(len(MARKERS)):
            ok = seen[:, c, m]
            part = centroids[ok, c, m] - joint[ok, c, m]
            track = image[frames][ok, c, m] - centroids[ok, c, m]
            mean = lambda v: f"{v[0]:+.2f}, {v[1]:+.2f}"  # noqa: E731
            sd = lambda v: f"{v[0]:.2f}, {v[1]:.2f}"  # noqa: E731
            print(f"| {CAMERAS[c]} | {MARKERS[m]} | {mean(part.mean(0))} | {sd(part.std(0))} | "
                  f"{mean(track.mean(0))} | {sd(track.std(0))} |")
    summary = pose_errors(position[start:end], truth["points3d"][start:end]).summary()
    print(f"\nwith the true cameras: direction median {summary['direction_median']:.2f} deg, "
          f"p95 {summary['direction_p95']:.2f} deg, elbow median {summary['elbow_median']:.2f} deg")
    print(json.dumps({"seed": args.seed, **summary}))


if __name__ == "__main__":
    main()
