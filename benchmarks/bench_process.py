"""Throughput of ``armcap process``: frame pairs per second and time per stage.

Run: ``python benchmarks/bench_process.py [--seconds 30] [--particles 1500] [--runs 3]``

It simulates a 640x480 session (cached in benchmarks/out/), calibrates it, then
processes the two videos the way ``armcap process`` does (decode threads,
tracking, triangulation, solving, motion file) and reports the best of
``--runs`` runs with the mean milliseconds per frame of each stage. ``decode``
is the time the pipeline waited for the decoding threads.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))

from common import calibrate, simulated  # noqa: E402

from armcap.calibration.file import load_calibration  # noqa: E402
from armcap.markers import load_colours  # noqa: E402
from armcap.motion import MotionWriter  # noqa: E402
from armcap.pipeline import Pipeline, run_source  # noqa: E402
from armcap.sources import VideoPair  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--particles", type=int, default=1500)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    folder = simulated("slow", args.seed, args.seconds)
    calib_path = folder / "calibration.json"
    if not calib_path.exists():
        calibrate(folder)
    calib = load_calibration(calib_path)
    colours = load_colours(folder / "colors.json")
    best = None
    for run in range(args.runs):
        with VideoPair([str(folder / "left.mp4"), str(folder / "right.mp4")]) as pair, \
                tempfile.TemporaryDirectory() as tmp:
            pipeline = Pipeline(colours, calib, particles=args.particles)
            with MotionWriter(os.path.join(tmp, "motion.jsonl")) as writer:
                stats = run_source(pair, pipeline, writer=writer)
        stages = pipeline.timer.per_frame_ms()
        print(f"run {run + 1}: {stats.frames} frame pairs in {stats.seconds:.2f} s = {stats.fps:.0f} frame pairs/s; "
              + ", ".join(f"{k} {v:.2f} ms" for k, v in stages.items()))
        if best is None or stats.fps > best[0].fps:
            best = (stats, stages)
    stats, stages = best
    print(f"\nbest: {stats.fps:.0f} frame pairs/s at {pair.size[0]}x{pair.size[1]}, "
          f"{args.particles} particles per marker per camera ({12 * args.particles} in all)")
    print("time per frame pair, by stage:")
    for k, v in stages.items():
        print(f"  {k:12s} {v:6.2f} ms")
    print(f"  {'total':12s} {1000.0 / stats.fps:6.2f} ms (wall)")


if __name__ == "__main__":
    main()
