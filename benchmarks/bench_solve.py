"""Arms that bend the right way, and what smoothing costs in lag.

Run: ``nice python benchmarks/bench_solve.py [--seeds 0 1 2] [--no-pipeline]``

1. Hand position on an avatar, twist-correct solution against the minimal
   rotation (eqs. 15-19), on ``elbows`` sessions (elbow flexion with the upper
   arm in many orientations, the forearm up, down, forward, back, inward).
   The avatar is a T-pose humanoid whose upper arm and forearm have the
   performer's own lengths (the truth's mean segment lengths); the streamed
   local rotations are applied to it three ways:

   - ``free``: as streamed (any rig that takes the rotations as they are);
   - ``hinge``: the forearm keeps only its turn about the elbow's hinge axis
     (swing-twist decomposition of ``LowerArm``; the twist about the forearm's
     own axis, which Mecanim also allows, does not move the hand), what a
     muscle-limited humanoid (Unity Mecanim: forearm = one bend + twist) or an
     IK-constrained avatar does;
   - ``limited``: ``hinge`` with the bend limited to 0..160 degrees (no
     hyperextension).

   Error: distance between the avatar's hand and the performer's hand,
   both relative to the shoulder in the torso frame, over the performer's
   arm length (upper arm + forearm), every frame of free motion, both arms.
   From the truth's 3D markers, and from the whole pipeline (``armcap
   calibrate`` then ``armcap process`` on the session's videos, once with
   ``--arms twist`` and once with ``--arms minimal``).
2. The One Euro filter's added latency at the default setting (1.0 Hz,
   beta 0.2, :data:`armcap.smoothing.BETA`): a 20-unit step (time to 50% and 90%), ramps at 25, 100 and
   300 units/s (steady lag), and the lag that best aligns the filtered with
   the raw hand tracks of a processed ``slow`` session (least squares over
   shifts, 1 ms steps), with the jitter and truth error it trades for it.
3. Milliseconds per frame of the solvers, the hold and the filter (rerun on
   an idle machine before quoting them).

Sessions are cached in benchmarks/out/; results go to benchmarks/out/solve.json.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

from common import OUT, calibrate, load_motion, process, simulated  # noqa: E402

from armcap.cli import main as armcap  # noqa: E402
from armcap.markers import CHAINS  # noqa: E402
from armcap.motion import read_motion  # noqa: E402
from armcap.protocol.unity import rotate, vector_to_unity  # noqa: E402
from armcap.smoothing import BETA, MIN_CUTOFF, OneEuroFilter  # noqa: E402
from armcap.solve import (  # noqa: E402
    ARM_BONES, HINGE_AXES, REST_DIRECTIONS, hinge_rotation, quaternion_multiply, solve_arms_batch, torso_frame,
)

#: (shoulder, elbow, hand) markers and (UpperArm, LowerArm) bone index of the left then the right arm.
ARMS = ((CHAINS[1], (0, 1)), (CHAINS[0], (2, 3)))
LIMIT = np.radians(160.0)
#: Body units: a frame counts as well tracked when every marker is this close to the truth.
GOOD = 15.0
FPS = 30.0


def _limit(q: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Hinge turns ``(n, 4)`` about ``axis`` with the angle clipped to 0..LIMIT."""
    angle = 2.0 * np.arctan2(np.sum(q[:, :3] * axis, axis=1), q[:, 3])
    angle = (angle + np.pi) % (2.0 * np.pi) - np.pi
    half = np.clip(angle, 0.0, LIMIT)[:, None] / 2.0
    return np.concatenate([axis * np.sin(half), np.cos(half)], axis=1)


def hand_errors(quats: np.ndarray, truth: np.ndarray, lengths: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Avatar hand error over arm length per rig, ``(n * 2,)`` each (see the module docstring).

    Args:
        quats: (n, 4, 4) float, streamed bones in ARM_BONES order.
        truth: (n, 6, 3) float, the markers the avatar's hand is compared with.
        lengths: (6, 3) float markers whose segment lengths the avatar has
            (the performer's: the true markers); ``truth`` by default.
    """
    frame = torso_frame(truth)
    ref = truth if lengths is None else lengths
    out: dict[str, list[np.ndarray]] = {"free": [], "hinge": [], "limited": []}
    for side, ((sh, el, ha), (u, lo)) in enumerate(ARMS):
        l_u = np.nanmean(np.linalg.norm(ref[:, el] - ref[:, sh], axis=1))
        l_f = np.nanmean(np.linalg.norm(ref[:, ha] - ref[:, el], axis=1))
        want = vector_to_unity(np.einsum("nji,nj->ni", frame, truth[:, ha] - truth[:, sh]))
        if lengths is not None:  # the tracked arm, scaled to the avatar's segment lengths
            d_u = vector_to_unity(np.einsum("nji,nj->ni", frame, truth[:, el] - truth[:, sh]))
            d_f = vector_to_unity(np.einsum("nji,nj->ni", frame, truth[:, ha] - truth[:, el]))
            want = (l_u * d_u / np.linalg.norm(d_u, axis=1, keepdims=True)
                    + l_f * d_f / np.linalg.norm(d_f, axis=1, keepdims=True))
        rest, axis = REST_DIRECTIONS[u], HINGE_AXES[side]
        q_u, q_l = quats[:, u], quats[:, lo]
        elbow = l_u * rotate(q_u, rest)
        q_h = hinge_rotation(q_l, axis)
        for rig, lower in (("free", q_l), ("hinge", q_h), ("limited", _limit(q_h, axis))):
            hand = elbow + l_f * rotate(quaternion_multiply(q_u, lower), rest)
            out[rig].append(np.linalg.norm(hand - want, axis=1) / (l_u + l_f))
    return {k: np.concatenate(v) for k, v in out.items()}


def _summary(errors: dict[str, np.ndarray]) -> dict[str, float]:
    res = {}
    for rig, e in errors.items():
        e = e[np.isfinite(e)]
        res[f"{rig}_median"] = float(np.median(e))
        res[f"{rig}_p95"] = float(np.percentile(e, 95))
    return res


def bones_of(motion) -> np.ndarray:
    return np.array([[rec["bones"][name] for name in ARM_BONES] for rec in read_motion(motion)])


def run_truth(seed: int) -> dict:
    from armcap.sim import Session
    s = Session("elbows", seed=seed)
    start, end = s.motion_range
    p = s.truth.points3d[start:end]
    return {method: _summary(hand_errors(solve_arms_batch(p, method), p)) for method in ("twist", "minimal")}


def run_pipeline(seed: int) -> dict:
    folder = simulated("elbows", seed)
    info = json.loads((folder / "session.json").read_text())
    start, end = info["motion_range"]
    truth = np.load(folder / "truth.npz")["points3d"][start:end]
    calib = calibrate(folder)
    twist = process(folder, calib, ["--arms", "twist"])
    minimal = folder / "motion-minimal.jsonl"
    args = ["process", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
            "--colors", str(folder / "colors.json"), "--calibration", str(calib), "--out", str(minimal),
            "--arms", "minimal"]
    assert armcap(args) == 0
    _, position, _ = load_motion(twist)
    position = position[start:end]
    tracked = float(np.isfinite(position).all(axis=2).mean())
    err = np.linalg.norm(position - truth, axis=2)
    good = np.all(err < GOOD, axis=1)  # frames whose every marker is within GOOD units of the truth
    out: dict = {"tracked_fraction": tracked, "good_fraction": float(good.mean())}
    for method, motion in (("twist", twist), ("minimal", minimal)):
        bones = bones_of(motion)[start:end]
        out[method] = _summary(hand_errors(bones, truth))
        out[method + "_good"] = _summary(hand_errors(bones[good], truth[good]))
        # Against the tracked arm itself (the solution's own error, tracking taken out).
        out[method + "_tracked"] = _summary(hand_errors(bones, position, lengths=truth))
    return out


def _lag_to(filtered: np.ndarray, raw: np.ndarray, times: np.ndarray, max_ms: float = 300.0) -> float:
    """The delay (ms) d minimising |filtered(t) - raw(t - d)|^2, 1 ms steps (linear interpolation)."""
    best, best_d = np.inf, 0.0
    inner = (times > times[0] + max_ms / 1000.0)
    for d in np.arange(0.0, max_ms + 0.5, 1.0):
        shifted = np.stack([np.interp(times - d / 1000.0, times, raw[:, k]) for k in range(raw.shape[1])], axis=1)
        err = np.nanmean(np.sum((filtered[inner] - shifted[inner]) ** 2, axis=1))
        if err < best:
            best, best_d = err, d
    return float(best_d)


def run_latency(min_cutoff: float = MIN_CUTOFF, beta: float = BETA) -> dict:
    out: dict = {"min_cutoff": min_cutoff, "beta": beta}
    t = np.arange(0, 4.0, 1.0 / FPS)
    after = t >= 1.0
    for size in (2.0, 20.0):
        step = np.where(after, size, 0.0)
        y = OneEuroFilter(min_cutoff, beta).filter(t, step[:, None, None] * np.array([1.0, 0.0, 0.0]))[:, 0, 0]
        for frac in (0.5, 0.9):
            k = np.flatnonzero(after & (y >= frac * size))[0]
            out[f"step{size:g}_{int(frac * 100)}_ms"] = float(1000.0 * (t[k] - 1.0))
    for speed in (5.0, 25.0, 100.0, 300.0):
        ramp = np.where(t >= 1.0, speed * (t - 1.0), 0.0)
        y = OneEuroFilter(min_cutoff, beta).filter(t, ramp[:, None, None] * np.array([1.0, 0.0, 0.0]))[:, 0, 0]
        out[f"ramp_{speed:g}_ms"] = float(1000.0 * (ramp[-1] - y[-1]) / speed)
    folder = simulated("slow", 0)
    motion = folder / "motion-solvebench.jsonl"
    calib = folder / "calibration.json"
    if not calib.exists():
        calib = calibrate(folder)
    if not motion.exists():
        args = ["process", "--left", str(folder / "left.mp4"), "--right", str(folder / "right.mp4"),
                "--colors", str(folder / "colors.json"), "--calibration", str(calib), "--out", str(motion)]
        assert armcap(args) == 0
    info = json.loads((folder / "session.json").read_text())
    start, end = info["motion_range"]
    _, position, _ = load_motion(motion)
    truth = np.load(folder / "truth.npz")["points3d"]
    times = np.arange(len(position)) / FPS
    filt = OneEuroFilter(min_cutoff, beta).filter(times, position)
    lags, jitter_raw, jitter_f, err_raw, err_f = [], [], [], [], []
    for hand in (0, 5):
        raw, fl = position[start:end, hand], filt[start:end, hand]
        ok = np.isfinite(raw).all(axis=1)
        if ok.mean() < 0.95:
            continue
        tt = times[start:end]
        raw_i = np.stack([np.interp(tt, tt[ok], raw[ok, k]) for k in range(3)], axis=1)
        fl_i = np.stack([np.interp(tt, tt[ok], fl[ok, k]) for k in range(3)], axis=1)
        lags.append(_lag_to(fl_i, raw_i, tt))
        jitter_raw.append(np.linalg.norm(np.diff(raw_i, 2, axis=0), axis=1))
        jitter_f.append(np.linalg.norm(np.diff(fl_i, 2, axis=0), axis=1))
        err_raw.append(np.linalg.norm(raw[ok] - truth[start:end, hand][ok], axis=1))
        err_f.append(np.linalg.norm(fl[ok] - truth[start:end, hand][ok], axis=1))
    out["slow_lag_ms"] = [float(v) for v in lags]
    out["slow_jitter_raw"] = float(np.median(np.concatenate(jitter_raw)))
    out["slow_jitter_filtered"] = float(np.median(np.concatenate(jitter_f)))
    out["slow_error_raw"] = float(np.median(np.concatenate(err_raw)))
    out["slow_error_filtered"] = float(np.median(np.concatenate(err_f)))
    return out


def run_timing(repeats: int = 3) -> dict:
    """Milliseconds per frame of each step on an elbows session's truth, in 32-frame batches and one by one."""
    import time

    from armcap.hold import PoseHold
    from armcap.sim import Session
    from armcap.solve import ArmSolver
    p = Session("elbows", seed=0).truth.points3d
    t = np.arange(len(p)) / FPS
    q = ArmSolver().solve(p)
    steps = {
        "minimal": (lambda: ArmSolver("minimal"), lambda o, i, n: o.solve(p[i:i + n])),
        "twist": (lambda: ArmSolver(), lambda o, i, n: o.solve(p[i:i + n])),
        "hold": (lambda: PoseHold(ARM_BONES), lambda o, i, n: o.apply(t[i:i + n], q[i:i + n])),
        "one_euro": (lambda: OneEuroFilter(), lambda o, i, n: o.filter(t[i:i + n], p[i:i + n])),
    }
    out: dict = {}
    for name, (make, step) in steps.items():
        for size in (32, 1):
            best = np.inf
            for _ in range(repeats):
                obj, t0 = make(), time.perf_counter()
                for i in range(0, len(p), size):
                    step(obj, i, size)
                best = min(best, (time.perf_counter() - t0) / len(p) * 1000.0)
            out[f"{name}_{size}"] = best
    return out


def _row(name: str, r: dict) -> str:
    return (f"| {name} | {100 * r['free_median']:.2f}% / {100 * r['free_p95']:.2f}% | "
            f"{100 * r['hinge_median']:.2f}% / {100 * r['hinge_p95']:.2f}% | "
            f"{100 * r['limited_median']:.2f}% / {100 * r['limited_p95']:.2f}% |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    parser.add_argument("--no-pipeline", action="store_true", help="truth 3D and latency only (no videos)")
    args = parser.parse_args()
    results: dict = {"truth": {}, "pipeline": {}}
    header = ("| seed, solution | free: median / p95 | hinge: median / p95 | hinge 0..160: median / p95 |\n"
              "| --- | --- | --- | --- |")
    print("\nhand position error / arm length, elbows sessions, from the truth's 3D markers:")
    print(header)
    for seed in args.seeds:
        r = results["truth"][seed] = run_truth(seed)
        for method in ("twist", "minimal"):
            print(_row(f"{seed} {method}", r[method]))
    if not args.no_pipeline:
        print("\nthe same through the whole pipeline (armcap calibrate + process on the videos):")
        rows: dict[str, list[str]] = {"": [], "_good": [], "_tracked": []}
        for seed in args.seeds:
            r = results["pipeline"][seed] = run_pipeline(seed)
            for key in rows:
                for method in ("twist", "minimal"):
                    rows[key].append(_row(f"{seed} {method}", r[method + key]))
            print(f"seed {seed}: {100 * r['tracked_fraction']:.1f}% of marker positions triangulated, "
                  f"{100 * r['good_fraction']:.1f}% of frames with every marker within {GOOD:g} units of the truth")
        for key, title in (("", "every frame of free motion"),
                           ("_good", f"the frames with every marker within {GOOD:g} units of the truth"),
                           ("_tracked", "against the tracked arm (segment directions as triangulated), not the truth")):
            print(f"\npipeline, {title}:")
            print(header)
            print("\n".join(rows[key]))
    lat = results["latency"] = run_latency()
    print(f"\nOne Euro filter at {lat['min_cutoff']:g} Hz, beta {lat['beta']:g}, 30 fps: a step of 2 units reaches "
          f"50% after {lat['step2_50_ms']:.0f} ms, 90% after {lat['step2_90_ms']:.0f} ms; of 20 units "
          f"{lat['step20_50_ms']:.0f} and {lat['step20_90_ms']:.0f} ms; ramp lag "
          f"{lat['ramp_5_ms']:.0f} ms at 5 units/s, {lat['ramp_25_ms']:.0f} ms at 25, "
          f"{lat['ramp_100_ms']:.0f} ms at 100, {lat['ramp_300_ms']:.0f} ms at 300")
    print(f"slow-s0 hands: best-aligning lag {', '.join(f'{v:.0f}' for v in lat['slow_lag_ms'])} ms; frame-to-frame "
          f"jitter (2nd difference, median) {lat['slow_jitter_raw']:.2f} -> {lat['slow_jitter_filtered']:.2f} units; "
          f"error to truth (median) {lat['slow_error_raw']:.2f} -> {lat['slow_error_filtered']:.2f} units")
    tm = results["timing"] = run_timing()
    print("\nms per frame (best of 3; 32-frame batches / one frame at a time): "
          + "; ".join(f"{k} {tm[k + '_32']:.3f} / {tm[k + '_1']:.3f}" for k in ("minimal", "twist", "hold", "one_euro")))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "solve.json").write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
