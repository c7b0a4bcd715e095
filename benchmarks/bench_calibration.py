"""Pose-only DLT against the calibration refined from free motion, side by side.

Run: ``nice python benchmarks/bench_calibration.py [--seeds 0 1 2] [--angle-seeds 0 1 2]``

Sessions are simulated with the performer at the issue's limits: poses held
up to 5 degrees off and proportions up to 8% off nominal
(``Session(proportion=0.08, pose_jitter=5)``), cached in
benchmarks/out/<scenario>-p8j5-s<seed>/. Each is calibrated twice by the
real ``armcap calibrate`` (``--poses-only``, then the default refinement
from the free motion after the poses) and processed by ``armcap process``
with each calibration; then, against the simulator's truth:

- ``slow``: upper-arm and forearm direction errors over the free motion
  (median, 95th percentile); the calibration's reprojection RMS per camera
  beside the tracker's own 2D noise (RMS distance of the tracked markers
  from the true image points over the same frames, misses over 12 px, the
  bundle adjustment's outlier threshold, left out of both); the recovered
  focal lengths against the true ones;
- ``angle-check`` (paper sec. 6.2): mean elbow-angle errors of the arms
  held at 90 and at 180 degrees.

Each figure is given twice: through the whole pipeline (tracked markers),
and with the simulator's true (distorted) image points triangulated through
the same calibration, which leaves only the calibration's own error (the
tracker's, 2-4 px on the bands, is the rest). For ``slow`` the second also
says how far the body frame is turned (the rotation that best takes those
arm directions onto the true ones) and how far the held poses alone turn it
(the frame found from the true joints of the poses' frames: the poses are
held up to 5 degrees off). ``--ideal-only`` recomputes the second from the
calibration files a previous run left.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import OUT, load_motion, process, session_info  # noqa: E402

from armcap.calibration.file import load_calibration  # noqa: E402
from armcap.cli import main as armcap  # noqa: E402
from armcap.evaluate import elbow_angles, pose_errors  # noqa: E402

PROPORTION, JITTER = 0.08, 5.0
#: Tracking misses beyond this are mistracks, not noise (bundle.OUTLIER_PX).
NOISE_CUT_PX = 12.0


def session(scenario: str, seed: int) -> Path:
    """Write (once) the session folder of ``scenario`` at the issue's limits."""
    from armcap.sim import write_session

    folder = OUT / f"{scenario}-p8j5-s{seed}"
    if not (folder / "session.json").exists():
        write_session(folder, scenario=scenario, seed=seed, proportion=PROPORTION, pose_jitter=JITTER)
    return folder


def calibrate(folder: Path, name: str, extra: list[str]) -> tuple[Path, float]:
    info = session_info(folder)
    out = folder / name
    t0 = time.perf_counter()
    args = ["calibrate", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
            "--colors", str(folder / "colors.json"),
            "--pose-frames", ",".join(str(f) for f in info["pose_frames"]), "--out", str(out)] + extra
    assert armcap(args) == 0, f"calibrate {folder.name} {extra} failed"
    return out, time.perf_counter() - t0


def angle_errors(position: np.ndarray, truth: np.lib.npyio.NpzFile) -> dict:
    held, arms = truth["held_angle"], truth["held_arms"].astype(bool)
    measured = elbow_angles(position)
    out = {}
    for angle in (90.0, 180.0):
        rows = np.isclose(held, angle)
        err = np.abs(measured[rows] - angle)[arms[rows]]
        err = err[np.isfinite(err)]
        out[f"angle_{angle:.0f}"] = float(err.mean()) if err.size else float("nan")
    return out


def tracker_noise(image: np.ndarray, truth: np.lib.npyio.NpzFile, frames: slice) -> list[float]:
    """Per camera: RMS px of tracked minus true image points (visible, within NOISE_CUT_PX)."""
    err = np.linalg.norm(image[frames] - truth["image"][frames], axis=-1)  # (n, c, 6)
    ok = truth["visible"][frames] & np.isfinite(err) & (err <= NOISE_CUT_PX)
    return [float(np.sqrt(np.mean(err[:, k][ok[:, k]] ** 2))) for k in range(err.shape[1])]


def ideal_positions(calib_path: Path, truth: np.lib.npyio.NpzFile) -> np.ndarray:
    """(n, 6, 3): the true image points triangulated through a calibration."""
    from armcap.calibration.triangulate import triangulate

    calib = load_calibration(calib_path)
    image = truth["image"]
    flat = image.transpose(1, 0, 2, 3).reshape(image.shape[1], -1, 2)
    x, _, _ = triangulate(calib.params, calib.undistort(flat))
    return x.reshape(len(image), -1, 3)


def ideal(scenario: str, seed: int, label: str) -> dict:
    folder = session(scenario, seed)
    truth = np.load(folder / "truth.npz")
    start, end = session_info(folder)["motion_range"]
    position = ideal_positions(folder / f"calibration-{label}.json", truth)
    if scenario == "angle-check":
        return angle_errors(position, truth)
    out = pose_errors(position[start:end], truth["points3d"][start:end]).summary()
    out["frame_turn"] = frame_turn(position[start:end], truth["points3d"][start:end])
    return out


def frame_turn(position: np.ndarray, truth: np.ndarray) -> float:
    """Degrees: the rotation that best takes the arm directions of ``position`` onto the truth's."""
    from armcap.calibration.similarity import kabsch
    from armcap.evaluate import segments

    a, b = segments(position).reshape(-1, 3), segments(truth).reshape(-1, 3)
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    a, b = (v[ok] / np.linalg.norm(v[ok], axis=1, keepdims=True) for v in (a, b))
    return turn_degrees(kabsch(a, b))


def poses_turn(scenario: str, seed: int) -> float:
    """Degrees: how far the body frame turns when found from the true joints of the poses as held."""
    from armcap.calibration.poses import POSE_TARGETS
    from armcap.calibration.similarity import body_similarity

    folder = session(scenario, seed)
    held = np.load(folder / "truth.npz")["points3d"][session_info(folder)["pose_frames"]]
    _, q, _ = body_similarity(held, POSE_TARGETS)
    return turn_degrees(q)


def turn_degrees(q: np.ndarray) -> float:
    """The angle of a (3, 3) rotation matrix, degrees."""
    return float(np.degrees(np.arccos(np.clip((np.trace(q) - 1.0) / 2.0, -1.0, 1.0))))


def run(scenario: str, seed: int) -> dict:
    folder = session(scenario, seed)
    info = session_info(folder)
    truth = np.load(folder / "truth.npz")
    start, end = info["motion_range"]
    out: dict = {"scenario": scenario, "seed": seed}
    for label, extra in (("dlt", ["--poses-only"]), ("refined", [])):
        calib_path, seconds = calibrate(folder, f"calibration-{label}.json", extra)
        calib = load_calibration(calib_path)
        motion = process(folder, calib_path)
        image, position, _ = load_motion(motion)
        row: dict = {"calibrate_s": seconds, "rms_px": [c.rms_px for c in calib.cameras]}
        if scenario == "angle-check":
            row.update(angle_errors(position, truth))
        else:
            row.update(pose_errors(position[start:end], truth["points3d"][start:end]).summary())
            row["tracker_noise_px"] = tracker_noise(image, truth, slice(start, end))
        if calib.cameras[0].camera is not None:
            row["focal_px"] = [c.camera.f for c in calib.cameras]
            row["true_focal_px"] = [cam["K"][0][0] for cam in info["cameras"]]
            row["k1"] = [c.camera.k1 for c in calib.cameras]
            row["true_k1"] = [cam["dist"][0] for cam in info["cameras"]]
            row["refine_s"] = calib.report["seconds"] if calib.report else float("nan")
            row["lengths"] = calib.report["lengths"] if calib.report else {}
        out[label] = row
        out[f"{label}_ideal"] = ideal(scenario, seed, label)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    parser.add_argument("--angle-seeds", type=int, nargs="*", default=[0, 1, 2])
    parser.add_argument("--ideal-only", action="store_true",
                        help="only the true-image-point figures, from the calibration files of a previous run")
    args = parser.parse_args()
    if args.ideal_only:
        print_ideal([{"seed": s, **{f"{lb}_ideal": ideal("slow", s, lb) for lb in ("dlt", "refined")}} for s in args.seeds],
                    [{"seed": s, **{f"{lb}_ideal": ideal("angle-check", s, lb) for lb in ("dlt", "refined")}}
                     for s in args.angle_seeds])
        return
    slow = [run("slow", s) for s in args.seeds]
    angle = [run("angle-check", s) for s in args.angle_seeds]

    def pair(r: dict, key: str, fmt: str = "{:.2f}") -> str:
        return f"{fmt.format(r['dlt'][key])} / {fmt.format(r['refined'][key])}"

    print(f"\nslow sessions (proportions up to {PROPORTION:.0%} off, poses up to {JITTER:g} deg off); "
          "pose-only DLT / refined:")
    print("| seed | direction median (deg) | direction p95 (deg) | elbow median (deg) | calib RMS L, R (px) | "
          "tracker 2D noise L, R (px) | refined RMS / noise | focal L, R (true) | refine (s) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in slow:
        d, f = r["dlt"], r["refined"]
        ratio = max(a / b for a, b in zip(f["rms_px"], f["tracker_noise_px"]))
        print(f"| {r['seed']} | {pair(r, 'direction_median')} | {pair(r, 'direction_p95')} | {pair(r, 'elbow_median')} | "
              f"{', '.join(f'{v:.2f}' for v in d['rms_px'])} / {', '.join(f'{v:.2f}' for v in f['rms_px'])} | "
              f"{', '.join(f'{v:.2f}' for v in f['tracker_noise_px'])} | {ratio:.2f} | "
              f"{', '.join(f'{a:.0f} ({b:.0f})' for a, b in zip(f['focal_px'], f['true_focal_px']))} | "
              f"{f['refine_s']:.1f} |")
    print("\nangle check (paper sec. 6.2, published 3.22 / 4.35 deg); pose-only DLT / refined:")
    print("| seed | mean error at 90 deg | mean error at 180 deg |")
    print("| --- | --- | --- |")
    for r in angle:
        print(f"| {r['seed']} | {pair(r, 'angle_90')} | {pair(r, 'angle_180')} |")
    for label in ("dlt", "refined"):
        print(f"{label}: mean over seeds {np.mean([r[label]['angle_90'] for r in angle]):.2f} deg at 90, "
              f"{np.mean([r[label]['angle_180'] for r in angle]):.2f} deg at 180; slow median "
              f"{np.mean([r[label]['direction_median'] for r in slow]):.2f}, p95 "
              f"{np.mean([r[label]['direction_p95'] for r in slow]):.2f} deg (mean over seeds)")
    print_ideal(slow, angle)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "calibration.json").write_text(json.dumps({"slow": slow, "angle_check": angle}, indent=2))


def print_ideal(slow: list[dict], angle: list[dict]) -> None:
    """The calibration-only table (true image points); pose-only DLT / refined."""
    print("\ncalibration alone (true image points through each calibration); pose-only DLT / refined:")
    print("| session | direction median | direction p95 | body frame turned | from the held poses alone | "
          "angle error at 90 | angle error at 180 |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in slow:
        d, f = r["dlt_ideal"], r["refined_ideal"]
        print(f"| slow s{r['seed']} | {d['direction_median']:.2f} / {f['direction_median']:.2f} deg | "
              f"{d['direction_p95']:.2f} / {f['direction_p95']:.2f} deg | "
              f"{d['frame_turn']:.2f} / {f['frame_turn']:.2f} deg | {poses_turn('slow', r['seed']):.2f} deg | | |")
    for r in angle:
        d, f = r["dlt_ideal"], r["refined_ideal"]
        print(f"| angle-check s{r['seed']} | | | | | {d['angle_90']:.2f} / {f['angle_90']:.2f} deg | "
              f"{d['angle_180']:.2f} / {f['angle_180']:.2f} deg |")
    for label in ("dlt", "refined"):
        k = f"{label}_ideal"
        print(f"{label}: mean over seeds: direction median {np.mean([r[k]['direction_median'] for r in slow]):.2f}, "
              f"p95 {np.mean([r[k]['direction_p95'] for r in slow]):.2f}; angle "
              f"{np.mean([r[k]['angle_90'] for r in angle]):.2f} at 90, {np.mean([r[k]['angle_180'] for r in angle]):.2f} at 180")


if __name__ == "__main__":
    main()
