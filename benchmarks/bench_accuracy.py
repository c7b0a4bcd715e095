"""Accuracy of the whole pipeline on simulated sessions, against the truth.

Run: ``python benchmarks/bench_accuracy.py [--seeds 0 1 2 3 4] [--angle-seeds 0 1 2]``

For each seed it simulates a ``slow`` session (20 s: the four calibration
poses, then slow free arm motion), runs ``armcap calibrate`` and ``armcap
process`` on its two videos exactly as a user would, and compares:

- 2D: the fraction of frames where a marker is visible in which its tracked
  position is within 15 px of the truth (worst marker and camera);
- 3D: upper-arm and forearm direction errors (median, 95th percentile) and
  elbow-angle errors (median) over the free motion.

Then the method paper's own check (section 6.2) on the ``angle-check``
scenario: the arms held still at 90 and at 180 degrees, reconstructed through
pose calibration; the mean absolute error of each, beside the published 3.22
and 4.35 degrees. Sessions are cached in benchmarks/out/.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import OUT, calibrate, load_motion, process, session_info, simulated  # noqa: E402

from armcap.calibration.file import load_calibration  # noqa: E402
from armcap.evaluate import elbow_angles, pose_errors, tracking_errors  # noqa: E402


POOLED: dict[str, list[np.ndarray]] = {"direction": [], "elbow": [], "within": []}


def run_slow(seed: int) -> dict:
    folder = simulated("slow", seed)
    info = session_info(folder)
    calib = calibrate(folder)
    image, position, _ = load_motion(process(folder, calib))
    truth = np.load(folder / "truth.npz")
    track = tracking_errors(image, truth["image"], truth["visible"])
    worst, where = track.worst_within(15.0)
    start, end = info["motion_range"]
    errors = pose_errors(position[start:end], truth["points3d"][start:end])
    pose = errors.summary()
    POOLED["direction"].append(errors.direction.ravel())
    POOLED["elbow"].append(errors.elbow.ravel())
    POOLED["within"].append(track.within(15.0).ravel())
    rms = [cam.rms_px for cam in load_calibration(calib).cameras]
    return {"seed": seed, "within15_worst": worst, "within15_worst_marker": where,
            "within15_all": float(np.nanmean(track.within(15.0))), "calibration_rms_px": rms, **pose}


def run_angle_check(seed: int) -> dict:
    folder = simulated("angle-check", seed)
    calib = calibrate(folder)
    _, position, _ = load_motion(process(folder, calib))
    truth = np.load(folder / "truth.npz")
    held, arms = truth["held_angle"], truth["held_arms"].astype(bool)
    measured = elbow_angles(position)  # (n, 2): right, left
    out: dict = {"seed": seed}
    for angle in (90.0, 180.0):
        rows = np.isclose(held, angle)
        err = np.abs(measured[rows] - angle)[arms[rows]]
        err = err[np.isfinite(err)]
        out[f"mean_error_{angle:.0f}"] = float(err.mean()) if err.size else float("nan")
        out[f"samples_{angle:.0f}"] = int(err.size)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    parser.add_argument("--angle-seeds", type=int, nargs="*", default=[0, 1, 2])
    args = parser.parse_args()
    slow = [run_slow(seed) for seed in args.seeds]
    angle = [run_angle_check(seed) for seed in args.angle_seeds]

    print("\nslow sessions (20 s each, 640x480, 1500 particles, sigma 30):")
    print("| seed | worst marker within 15 px | all markers | direction median | direction p95 | elbow median | calib RMS (px) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in slow:
        print(f"| {r['seed']} | {100 * r['within15_worst']:.1f}% ({r['within15_worst_marker']}) | "
              f"{100 * r['within15_all']:.1f}% | {r['direction_median']:.2f} deg | {r['direction_p95']:.2f} deg | "
              f"{r['elbow_median']:.2f} deg | {', '.join(f'{v:.2f}' for v in r['calibration_rms_px'])} |")
    d = np.concatenate(POOLED["direction"])
    e = np.concatenate(POOLED["elbow"])
    w = np.concatenate(POOLED["within"])
    d, e = d[np.isfinite(d)], e[np.isfinite(e)]
    print(f"| all (pooled) | {100 * w.min():.1f}% (worst); {np.mean(w >= 0.99) * 100:.0f}% of marker-camera tracks >= 99% | "
          f"| {np.median(d):.2f} deg | {np.percentile(d, 95):.2f} deg | {np.median(e):.2f} deg | |")
    print("\nangle check (paper sec. 6.2; published: 3.22 deg at 90, 4.35 deg at 180):")
    print("| seed | mean error at 90 deg | mean error at 180 deg |")
    print("| --- | --- | --- |")
    for r in angle:
        print(f"| {r['seed']} | {r['mean_error_90']:.2f} deg ({r['samples_90']} samples) | "
              f"{r['mean_error_180']:.2f} deg ({r['samples_180']} samples) |")
    m90 = np.mean([r["mean_error_90"] for r in angle])
    m180 = np.mean([r["mean_error_180"] for r in angle])
    print(f"| all | {m90:.2f} deg | {m180:.2f} deg |")
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "accuracy.json").write_text(json.dumps({"slow": slow, "angle_check": angle}, indent=2))


if __name__ == "__main__":
    main()
