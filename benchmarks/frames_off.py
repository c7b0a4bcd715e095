"""Frames off: per stress session, the (camera, marker, frame) triples whose marker is visible and
whose tracked point is not within 15 px of the truth (a lost one counts).

Run after ``bench_scenarios.py``, on the motion files it wrote:
``python benchmarks/frames_off.py [--scenarios crossing hide ...] [--seeds 0 1 2 3 4]``.
It tracks nothing: it reads ``benchmarks/out/<scenario>-s<seed>/motion.jsonl`` and ``truth.npz``.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import OUT, load_motion  # noqa: E402

SCENARIOS = ["crossing", "hide", "clap", "punch", "distractor", "lighting"]
#: The benchmark's "within" distance, px.
WITHIN_PX = 15.0


def frames_off(scenario: str, seed: int) -> int:
    """The session's frames off (see the module docstring); raises FileNotFoundError before the benchmark ran."""
    folder = OUT / f"{scenario}-s{seed}"
    for name in ("motion.jsonl", "truth.npz"):
        if not (folder / name).is_file():
            raise FileNotFoundError(2, "missing", str(folder / name))
    image, _, _ = load_motion(folder / "motion.jsonl")
    truth = np.load(folder / "truth.npz")
    err = np.hypot(*(image - truth["image"]).transpose(3, 0, 1, 2))  # (n, c, 6), nan where lost
    return int(np.count_nonzero(truth["visible"].astype(bool) & ~(err <= WITHIN_PX)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="*", default=SCENARIOS)
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2, 3, 4])
    args = parser.parse_args()
    total = 0
    for scenario in args.scenarios:
        try:
            counts = [frames_off(scenario, seed) for seed in args.seeds]
        except FileNotFoundError as exc:
            sys.exit(f"frames_off: {exc.filename} is missing: run bench_scenarios.py for it first")
        total += sum(counts)
        print(f"{scenario:10s} {sum(counts):5d}  (seeds {' / '.join(map(str, args.seeds))}: "
              f"{' / '.join(map(str, counts))})")
    print(f"{'all':10s} {total:5d}")


if __name__ == "__main__":
    main()
