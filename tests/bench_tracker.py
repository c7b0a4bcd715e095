"""Micro-benchmark of Tracker.update(), run by hand (not collected by pytest).

    python tests/bench_tracker.py [frames]

Two cameras x six markers x 1500 particles on synthetic 640x480 frames of
moving discs (healthy tracking, no recovery); prints the median and 90th
percentile of update() and the time of its parts.
"""

from __future__ import annotations

import sys
import time

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from test_tracker import COLOURS, Scene  # noqa: E402

from armcap.tracker import Tracker  # noqa: E402


def per_call(fn, n: int = 300) -> float:
    """Mean microseconds per call of ``fn``."""
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


def main(frames: int = 300) -> None:
    scene = Scene()
    images = [scene.frame(i) for i in range(frames)]
    tracker = Tracker(COLOURS, n_cameras=2, particles=1500, seed=0)
    tracker.start(images[0])
    times = []
    for frame in images:
        t0 = time.perf_counter()
        state = tracker.update(frame)
        times.append(time.perf_counter() - t0)
        assert not state.lost.any(), "tracking was not healthy"
    ms = np.array(times[10:]) * 1e3
    print(f"update(): median {np.median(ms):.3f} ms, p90 {np.percentile(ms, 90):.3f} ms over {ms.size} frames")
    bank, imgs = tracker.bank, tracker._check(images[-1])
    d2 = tracker._sq_distance(imgs, None)
    ks = np.arange(bank.n_filters)
    live = ~tracker.lost
    for name, fn in [
        ("predict (eq. 1)", bank.predict),
        ("gather + cvtColor + eq. 2", lambda: tracker._sq_distance(imgs, None)),
        ("eqs. 3-4", lambda: tracker._weigh(ks, d2)),
        ("eq. 5", bank.estimate),
        ("resample", lambda: bank.resample(which=live)),
    ]:
        print(f"  {name:28s} {per_call(fn):7.1f} us")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 300)
