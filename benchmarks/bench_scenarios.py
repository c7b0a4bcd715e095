"""Tracking on the issue-3 simulator scenarios, per scenario, against the truth.

Run: ``nice python benchmarks/bench_scenarios.py [--scenario crossing hide ...] [--seconds S]
[--seeds 0 1] [--json]``

For each scenario (default: crossing, hide, clap, punch, distractor,
lighting) and seed it simulates the session once (cached in
benchmarks/out/<scenario>-s<seed>[-<S>s]/; delete the folder after changing
the scenario), runs ``armcap calibrate`` and ``armcap process`` as a user
would and scores the motion file (armcap.evaluate). Calibration is by
default from the ``slow`` session of the same seed (the same cameras and
performer, calibrated once, so that a scenario's difficulty does not also
change the calibration); ``--calibrate-on self`` calibrates on the
scenario's own videos. When calibrate refuses to refine from the free
motion it falls back to ``--poses-only`` (the row says which). Scores:

- within 15 px: the worst (camera, marker) track's fraction of its visible
  frames with the estimate within 15 px of the truth, and how many of the 12
  tracks are below 99%;
- swaps: the longest run of frames in which an estimate sits nearer another
  visible marker's truth than its own (and > 15 px from its own), and how
  many such runs last more than 5 frames; in brackets the same counting
  only frames where the estimate's own marker is visible;
- re-acquire: after each hiding of 3+ frames, the frames from the marker's
  return until the estimate is within 15 px: the most, and how many took
  more than 5;
- 3D: upper-arm and forearm direction error median and 95th percentile and
  elbow-angle error median over the free motion (after the poses);
- hidden reported: the fraction of hidden (track, frame)s for which the
  motion file still has an image point (honest confidence: should be low);
- confidence: the motion file's median confidence of the markers with a 3D
  position, seen by both cameras / hidden from one / hidden from both.

Prints a Markdown table (or JSON with ``--json``) and keeps every row run
so far in benchmarks/out/scenarios.json (``--report`` prints them all).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import OUT, calibrate, load_motion, process, session_info, simulated  # noqa: E402
from pathlib import Path  # noqa: E402

from armcap.evaluate import identity_swaps, reacquisition, runs, scenario_metrics  # noqa: E402
from armcap.markers import MARKERS  # noqa: E402

SCENARIOS = ("crossing", "hide", "clap", "punch", "distractor", "lighting")
CAMERAS = ("left", "right")


def _where(c: int, m: int, frame: int) -> str:
    return f"{CAMERAS[c]}:{MARKERS[m]}@{frame}"


#: session folder -> (calibration file, how), calibrated once per run of the benchmark.
_CALIBRATED: dict[Path, tuple[Path, str]] = {}


def _calibrate(folder: Path) -> tuple[Path, str]:
    """``armcap calibrate`` on a session, or its pose-only DLT when that is refused; the file and which."""
    try:
        return calibrate(folder), "refined"
    except AssertionError:  # refused or impossible (armcap said why on stderr)
        return calibrate(folder, ["--poses-only"]), "poses-only"


def run(scenario: str, seed: int, seconds: float | None, calibrate_on: str = "slow") -> dict:
    """Simulate (cached), calibrate, process and score one session.

    Args:
        calibrate_on: "slow" to calibrate on the ``slow`` session of the same
            seed (the same cameras and performer: a user calibrates once,
            calmly), "self" to calibrate on the scenario's own videos.
    """
    folder = simulated(scenario, seed, seconds)
    info = session_info(folder)
    t0 = time.perf_counter()
    try:
        source = folder if calibrate_on == "self" else simulated("slow", seed)
        if source not in _CALIBRATED:
            _CALIBRATED[source] = _calibrate(source)
        calib, how = _CALIBRATED[source]
        how = f"{how} ({calibrate_on})"
        t1 = time.perf_counter()
        image, position, confidence = load_motion(process(folder, calib))
    except AssertionError as exc:
        return {"scenario": scenario, "seed": seed, "error": str(exc)}
    t2 = time.perf_counter()
    truth = np.load(folder / "truth.npz")
    timage, visible = truth["image"], truth["visible"].astype(bool)
    start, end = info["motion_range"]
    out: dict = {"scenario": scenario, "seed": seed, "frames": int(len(image)), "calibration": how,
                 "calibrate_s": round(t1 - t0, 1), "process_s": round(t2 - t1, 1)}
    out.update(scenario_metrics(image, timage, visible, position[start:end], truth["points3d"][start:end]))
    seen_by = visible.sum(axis=1)  # (n, 6) cameras that see each marker
    placed = np.isfinite(position[..., 0])
    for key, k in (("confidence_seen", 2), ("confidence_hidden_one", 1), ("confidence_hidden_both", 0)):
        sel = placed & (seen_by == k)
        out[key] = float(np.median(confidence[sel])) if sel.any() else float("nan")
    # where the worst happens, for whoever improves the tracker
    swaps = identity_swaps(image, timage, visible)
    if swaps.longest.max() > 0:
        c, m = np.unravel_index(int(np.argmax(swaps.longest)), swaps.longest.shape)
        starts, lengths = runs(swaps.swapped[:, c, m])
        out["swap_longest_at"] = _where(int(c), int(m), int(starts[np.argmax(lengths)]))
    back = reacquisition(image, timage, visible)
    if len(back.frames):
        c, m, frame, _ = back.events[int(np.argmax(back.frames))]
        out["reacquire_max_at"] = _where(int(c), int(m), int(frame))
    return out


def _pct(x: float) -> str:
    return "-" if not np.isfinite(x) else f"{100 * x:.1f}%"


def _conf(r: dict) -> str:
    keys = ("confidence_seen", "confidence_hidden_one", "confidence_hidden_both")
    return " / ".join("-" if not np.isfinite(r.get(k, np.nan)) else f"{r[k]:.2f}" for k in keys)


def table(rows: list[dict]) -> str:
    """The Markdown table of the rows."""
    lines = ["| scenario | seed | calibration | worst within 15 px | tracks < 99% | longest swap, frames (own visible) | "
             "swaps > 5 frames (own visible) | "
             "max re-acquire (frames) | re-acquire > 5 | direction median | direction p95 | elbow median | "
             "hidden reported | confidence: seen / hidden from one / from both |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['scenario']} | {r['seed']} | {r['error']} |" + " |" * 11)
            continue
        lines.append(
            f"| {r['scenario']} | {r['seed']} | {r['calibration']} | {_pct(r['within_worst'])} ({r['within_worst_track']}) | "
            f"{r['tracks_below_99']}/12 | {r['swap_longest']} ({r['swap_longest_seen']}) | "
            f"{r['swaps_long']} ({r['swaps_long_seen']}) | "
            f"{r['reacquire_max']} (of {r['reacquire_events']} returns) | {r['reacquire_late']} | "
            f"{r['direction_median']:.2f} deg | {r['direction_p95']:.2f} deg | {r['elbow_median']:.2f} deg | "
            f"{_pct(r['hidden_reported'])} | {_conf(r)} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", nargs="*", default=list(SCENARIOS), help="scenario names (default: all six)")
    parser.add_argument("--seconds", type=float, default=None, help="session length (default: the scenario's, 45 s)")
    parser.add_argument("--seeds", type=int, nargs="*", default=[0])
    parser.add_argument("--calibrate-on", choices=("slow", "self"), default="slow",
                        help="calibrate on the same seed's slow session (default: the same cameras and performer) "
                             "or on the scenario's own videos")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")
    parser.add_argument("--report", action="store_true",
                        help="run nothing: print every row saved in benchmarks/out/scenarios.json")
    args = parser.parse_args()
    saved = OUT / "scenarios.json"
    old = json.loads(saved.read_text()) if saved.exists() else []
    if args.report:
        rows = old
    else:
        rows = [run(name, seed, args.seconds, args.calibrate_on) for name in args.scenario for seed in args.seeds]
        for r in rows:
            r["seconds"], r["calibrate_on"] = args.seconds, args.calibrate_on

        def key(r: dict) -> tuple:
            return r["scenario"], r["seed"], r.get("seconds"), r.get("calibrate_on", "self")

        keys = {key(r) for r in rows}
        merged = [r for r in old if key(r) not in keys] + rows
        OUT.mkdir(parents=True, exist_ok=True)
        saved.write_text(json.dumps(merged, indent=2) + "\n")  # every row run so far, newest last
    if args.json:
        print(json.dumps(rows, indent=2))
        return
    print(table(rows))
    for r in rows:
        where = [f"{k}={r[k]}" for k in ("swap_longest_at", "reacquire_max_at") if k in r]
        if where:
            print(f"{r['scenario']}-s{r['seed']}: " + ", ".join(where))


if __name__ == "__main__":
    main()
