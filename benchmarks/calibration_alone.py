"""Calibration alone: the arm direction errors of a stress session's true image points
triangulated through the calibration its benchmark used (that seed's ``slow`` session's).

What the calibration leaves in a session's direction figures with perfect tracking. Run after
``bench_scenarios.py``: ``python benchmarks/calibration_alone.py [--scenario crossing] [--seeds 0 8]``.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from bench_calibration import ideal_positions  # noqa: E402
from common import OUT, session_info  # noqa: E402

from armcap.evaluate import pose_errors  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="crossing")
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    args = parser.parse_args()
    for seed in args.seeds:
        folder, calib = OUT / f"{args.scenario}-s{seed}", OUT / f"slow-s{seed}" / "calibration.json"
        if not (folder / "truth.npz").is_file() or not calib.is_file():
            sys.exit(f"calibration_alone: no {args.scenario} session or slow calibration for seed {seed}: "
                     "run bench_scenarios.py for it first")
        truth = np.load(folder / "truth.npz")
        start, end = session_info(folder)["motion_range"]
        d = pose_errors(ideal_positions(calib, truth)[start:end], truth["points3d"][start:end]).direction
        print(f"{args.scenario} seed {seed}: direction median {np.nanmedian(d):.2f} deg, "
              f"p95 {np.nanpercentile(d, 95):.2f} deg")


if __name__ == "__main__":
    main()
