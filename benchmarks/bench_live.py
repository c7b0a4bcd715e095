"""Live capture: pairing skew, grab-to-read latency and counts of a LivePair.

Run: ``nice python benchmarks/bench_live.py [--seconds 10] [--fps 30] [--size 640x480] [--work-ms 0]``

Two MJPG videos written here stand in for two webcams (each paced at
``--fps`` by its reader thread, as live.py does for files). A consumer reads
pairs for ``--seconds``, spending ``--work-ms`` on each (the tracker's share),
and the run prints: pairs read per second, each camera's measured fps and
dropped / unpaired counts, the capture-time skew within a pair, and the
latency from a pair's later grab to ``read_pair()`` returning it (median and
99th percentile). The numbers depend on the machine's load: run on an idle one.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from armcap.live import CameraConfig, LivePair  # noqa: E402


def write_video(path: str, n: int, fps: float, size: tuple[int, int]) -> None:
    w, h = size
    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
    for i in range(n):
        writer.write(np.roll(base, 4 * i, axis=1))
    writer.release()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--work-ms", type=float, default=0.0, help="time the consumer spends per pair")
    args = parser.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    with tempfile.TemporaryDirectory() as folder:
        paths = [os.path.join(folder, f"{side}.avi") for side in ("left", "right")]
        for path in paths:
            write_video(path, int(args.fps * (args.seconds + 2)), args.fps, size)  # type: ignore[arg-type]
        skews, latencies = [], []
        with LivePair([CameraConfig(p, fps=args.fps) for p in paths], timeout=5.0) as live:
            start = time.monotonic()
            while time.monotonic() - start < args.seconds:
                pair = live.read_pair()
                latencies.append(time.monotonic() - pair.time)
                skews.append(pair.skew)
                if args.work_ms:
                    time.sleep(args.work_ms / 1000.0)
            elapsed = time.monotonic() - start
            status = live.status()
    lat = np.asarray(latencies) * 1000.0
    skew = np.asarray(skews) * 1000.0
    print(f"{len(latencies)} pairs in {elapsed:.1f} s ({len(latencies) / elapsed:.1f} pairs/s), "
          f"{size[0]}x{size[1]} at {args.fps:g} fps, consumer work {args.work_ms:g} ms/pair")
    for cam in status.cameras:
        print(f"  {cam.name}: {cam.fps_measured:.1f} fps measured, {cam.frames} frames, "
              f"{cam.dropped} dropped, {cam.unpaired} unpaired")
    print(f"  skew within a pair: median {np.median(skew):.2f} ms, max {skew.max():.2f} ms "
          f"(tolerance {status.tolerance * 1000:.1f} ms)")
    print(f"  grab -> read_pair latency: median {np.median(lat):.2f} ms, p99 {np.percentile(lat, 99):.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
