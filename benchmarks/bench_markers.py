"""Where the 2D error comes from: the markers' visible parts against their joints, and the tracker against those.

Run: ``python benchmarks/bench_markers.py [--seed 0] [--step 5]``

On a ``slow`` session (cached in benchmarks/out/), for every ``--step``-th
frame of the free motion, the simulator renders each camera's marker ID
buffer at full resolution (the same solids, occlusion and lens distortion as
its images) and centres the pixels each marker shows as the tracker centres a
blob (the smallest circle round them, :func:`armcap.refine.blob_centre`). Then:

- *visible part - joint*: that centre against the true image point of the
  joint (the band's or glove's centre), mean and standard deviation per
  camera and marker: what no colour tracker can see past;
- *tracker - visible part*: ``armcap process`` with the simulator's true
  cameras (lens distortion included), its tracked points against the same
  centres;
- the arm directions of that run against the truth (median, 95th
  percentile): the floor that the cameras as tracked set, whatever the
  calibration.

Prints a Markdown table.

With ``--bands``, it measures the coefficients of the elbow bands' model instead
(:mod:`armcap.calibration.bands`): on sessions that no other benchmark uses
(``slow`` and ``angle-check``, seeds 20-22, proportions up to 8% off,
poses up to 5 degrees off), ``armcap process`` with the true cameras, then
the least squares fit of each elbow band's tracked point minus its joint's
true image point (where within 12 px) to the model's two terms, with the
RMS before and after.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import OUT, load_motion, session_info, simulated  # noqa: E402

from armcap.calibration.bands import band_terms  # noqa: E402
from armcap.calibration.camera import Camera  # noqa: E402
from armcap.calibration.file import Calibration, CameraCalibration, now_iso, save_calibration  # noqa: E402
from armcap.cli import main as armcap  # noqa: E402
from armcap.evaluate import pose_errors  # noqa: E402
from armcap.markers import CHAINS, MARKERS  # noqa: E402
from armcap.sim import Session  # noqa: E402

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


def process_true(folder: Path, calib: Calibration) -> tuple[np.ndarray, np.ndarray]:
    """``armcap process`` of a session folder through ``calib``: image (n, 2, 6, 2) and position (n, 6, 3)."""
    with tempfile.TemporaryDirectory() as tmp:
        path, motion = Path(tmp) / "true.json", Path(tmp) / "motion.jsonl"
        save_calibration(path, calib)
        assert armcap(["process", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
                       "--colors", str(folder / "colors.json"), "--calibration", str(path),
                       "--out", str(motion)]) == 0
        image, position, _ = load_motion(motion)
    return image, position


#: The sessions the bands' coefficients are measured on: (scenario, seed), none that a benchmark scores.
BAND_SESSIONS = tuple((scenario, seed) for scenario in ("slow", "angle-check") for seed in (20, 21, 22))


def band_rows(cams: list[Camera], joints: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The least-squares rows of the elbow bands' coefficients.

    Args:
        cams: the true cameras (body units).
        joints : (f, 6, 3) float, the true joints.
        offset : (f, c, 6, 2) float, where the tracker saw each marker minus its joint's true image
            point, nan where it is not counted.

    Returns:
        the design (r, terms) and the observed offsets (r,), px.
    """
    centres = np.stack([cam.centre for cam in cams])
    design, observed = [], []
    for chain in CHAINS:
        terms = band_terms(joints[:, list(chain)], centres)  # (f, c, j, 3)
        elbow = chain[1]
        for k, cam in enumerate(cams):
            at = cam.project(joints[:, elbow])
            cols = [cam.project(joints[:, elbow] + terms[:, k, j]) - at for j in range(terms.shape[2])]
            ok = np.isfinite(offset[:, k, elbow]).all(axis=1)
            design.append(np.stack(cols, axis=-1)[ok].reshape(-1, terms.shape[2]))
            observed.append(offset[ok, k, elbow].reshape(-1))
    return np.concatenate(design), np.concatenate(observed)


def fit_bands() -> None:
    """Print the bands' coefficients measured on :data:`BAND_SESSIONS` (tracked with the true cameras)."""
    from armcap.sim import write_session

    design, observed = [], []
    for scenario, seed in BAND_SESSIONS:
        folder = OUT / f"{scenario}-bands-s{seed}"
        if not (folder / "session.json").exists():
            write_session(folder, scenario=scenario, seed=seed, proportion=0.08, pose_jitter=5.0)
        info = session_info(folder)
        truth = np.load(folder / "truth.npz")
        calib = true_calibration(info)
        image, _ = process_true(folder, calib)
        offset = image - truth["image"]
        counted = truth["visible"].astype(bool) & (np.linalg.norm(offset, axis=-1) < 12.0)  # on its own marker
        offset[~counted] = np.nan
        d, o = band_rows([c.camera for c in calib.cameras], truth["points3d"], offset)
        design.append(d)
        observed.append(o)
    a, b = np.concatenate(design), np.concatenate(observed)
    coef = np.linalg.lstsq(a, b, rcond=None)[0]
    before, after = np.sqrt(np.mean(b ** 2)), np.sqrt(np.mean((b - a @ coef) ** 2))
    print(f"ELBOW = [{', '.join(f'{v:.2f}' for v in coef)}]: tracked - joint {before:.2f} -> {after:.2f} px RMS "
          f"over {len(b) // 2} views")
    print(json.dumps({"elbow": {"coefficients": coef.tolist(), "rms_px": [before, after]}}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--step", type=int, default=5, help="every this many frames of the free motion")
    ap.add_argument("--bands", action="store_true", help="measure the coefficients of the bands' model instead")
    args = ap.parse_args()
    if args.bands:
        fit_bands()
        return
    folder = simulated("slow", args.seed)
    info = session_info(folder)
    truth = np.load(folder / "truth.npz")
    start, end = info["motion_range"]
    frames = np.arange(start, end, args.step)
    centroids = Session("slow", seed=args.seed).marker_centres(frames)
    image, position = process_true(folder, true_calibration(info))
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
