"""``armcap demo``: the simulated performer through the whole pipeline, live.

The demo first calibrates from the simulated performer's four poses exactly
as ``armcap calibrate`` does from videos, then tracks the simulated cameras
in real time and streams VMC, printing a status line each second.
"""

from __future__ import annotations

import argparse
import sys
import time

from .cli import pose_settings
from .markers import parse_colour
from .pipeline import Pipeline, calibrate_session
from .protocol.sender import VmcStream
from .sources import SimulatorSource


def run_headless(args: argparse.Namespace, sender: VmcStream) -> int:
    """Run the demo without a window until ``args.seconds`` have streamed (or Ctrl-C).

    Args:
        args: the parsed ``demo`` arguments.
        sender: where VMC goes (:func:`armcap.commands.open_vmc`); closed by the caller.
    """
    from .sim import Session

    where = ", ".join(f"{h}:{p}" for h, p in sender.destinations)
    session = Session(scenario=args.scenario, seed=args.seed)
    colours = {name: parse_colour(c, name) for name, c in session.colours.items()}
    print("armcap demo: calibrating from the simulated performer's four poses ...", file=sys.stderr)
    calib = calibrate_session(SimulatorSource(session, start=int(session.pose_frames[0])), colours,
                              session.pose_frames, particles=args.particles, sigma=args.sigma, seed=args.seed,
                              refine=False)  # the pose DLT: refining would first render the whole session
    rms = ", ".join(f"{cam.rms_px:.2f} px" for cam in calib.cameras)
    print(f"armcap demo: calibrated (reprojection RMS {rms}); streaming VMC to "
          f"{where}", file=sys.stderr)
    pipeline = Pipeline(colours, calib, particles=args.particles, sigma=args.sigma, seed=args.seed,
                        **pose_settings(args))
    period = 1.0 / session.fps
    start = last_status = time.perf_counter()
    frames_done = status_frames = 0
    while args.seconds is None or time.perf_counter() - start < args.seconds:
        source = SimulatorSource(session)
        for index in range(session.n_frames):
            frames = source.read()
            assert frames is not None
            if index == 0:
                pipeline.start(frames)
            result = pipeline.step(frames, index, index * period)
            sender.send(result.bones, time.perf_counter() - start, tracking=result.tracked == len(result.position))
            frames_done += 1
            now = time.perf_counter()
            if now - last_status >= 1.0:
                fps = (frames_done - status_frames) / (now - last_status)
                print(f"armcap demo: {now - start:5.1f} s  {fps:4.1f} fps  {result.tracked}/6 markers tracked  "
                      f"{sender.packets_sent} VMC bundles to {where}", file=sys.stderr)
                status_frames, last_status = frames_done, now
            if args.seconds is not None and now - start >= args.seconds:
                break
            delay = start + frames_done * period - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
    print(f"armcap demo: streamed {frames_done} frames", file=sys.stderr)
    return 0
