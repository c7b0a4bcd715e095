"""``armcap demo`` with a display: the simulated performer, calibrated from its four poses, in the preview.

As the headless demo (:mod:`armcap.demo`) it calibrates exactly as
``armcap calibrate`` does from videos (in a thread, while the window already
shows the simulator tracked); then an :class:`armcap.engine.Engine` tracks
the simulator at 30 fps and streams VMC while the preview draws.
"""

from __future__ import annotations

import argparse
import sys
import threading
from typing import Any

from ..cli import pose_settings
from ..engine import Engine, simulator_session
from ..errors import ArmcapError
from ..markers import parse_colour
from ..pipeline import calibrate_session
from ..sources import SimulatorSource


#: Frames of free motion after the poses that the demo's calibration refines with (4 s: it starts sooner).
MOTION_FRAMES = 120


class _Shared:
    """The command's VMC stream lent to the engine: the engine's close() leaves it open for the caller."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def send(self, bones: Any, time: float, *, tracking: bool = True) -> int:
        return int(self.stream.send(bones, time, tracking=tracking))

    def close(self) -> None:
        pass


def run_gui(args: argparse.Namespace, stream: Any) -> int:
    """Run the demo in the preview window until it is closed or ``args.seconds`` pass.

    The window opens at once, tracking the simulator; calibration runs in a
    thread meanwhile, and streaming starts when it is done.

    Args:
        args: the parsed ``demo`` arguments.
        stream: where VMC goes (:func:`armcap.commands.open_vmc`); closed by the caller.
    """
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    from .preview import PreviewWindow

    app = QApplication.instance() or QApplication(sys.argv[:1])
    session = simulator_session(args.scenario, args.seed)
    colours = {name: parse_colour(c, name) for name, c in session.colours.items()}
    where = ", ".join(f"{h}:{p}" for h, p in stream.destinations)
    found: dict[str, Any] = {}

    def calibrate() -> None:
        try:
            start = int(session.motion_range[0])
            found["calibration"] = calibrate_session(
                SimulatorSource(session, start=int(session.pose_frames[0])), colours, session.pose_frames,
                particles=args.particles, sigma=args.sigma, seed=args.seed,
                motion=(start, min(start + MOTION_FRAMES, session.n_frames)))
        except ArmcapError as exc:
            found["error"] = exc

    print("armcap demo: calibrating from the simulated performer's four poses ...", file=sys.stderr)
    worker = threading.Thread(target=calibrate, name="armcap-demo-calibrate", daemon=True)
    worker.start()
    engines = [Engine(lambda: SimulatorSource(session), colours, particles=args.particles, sigma=args.sigma,
                      seed=args.seed)]
    engines[0].start()
    window = PreviewWindow(engines[0])
    window.setWindowTitle("armcap demo: the simulated performer (calibrating …)")
    window.show()

    def check() -> None:
        if worker.is_alive():
            return
        poll.stop()
        if "error" in found:
            print(f"armcap demo: calibration failed: {found['error']}", file=sys.stderr)
            window.setWindowTitle(f"armcap demo: calibration failed: {found['error']}")
            return
        calib = found["calibration"]
        rms = ", ".join(f"{c.rms_px:.2f} px" for c in calib.cameras)
        print(f"armcap demo: calibrated (reprojection RMS {rms}); streaming VMC to {where}", file=sys.stderr)
        engines[0].stop()
        engine = Engine(lambda: SimulatorSource(session), colours, calib, destinations=list(stream.destinations),
                        particles=args.particles, sigma=args.sigma, seed=args.seed,
                        pipeline_options=pose_settings(args), sender_factory=lambda _: _Shared(stream))
        engine.set_sending(True)
        engine.start()
        engines.append(engine)
        window.set_engine(engine)
        window.setWindowTitle(f"armcap demo: the simulated performer, VMC to {where}")

    poll = QTimer()
    poll.setInterval(200)
    poll.timeout.connect(check)
    poll.start()
    if args.seconds is not None:
        QTimer.singleShot(int(args.seconds * 1000), window.close)
    app.setQuitOnLastWindowClosed(True)
    try:
        app.exec()
    finally:
        poll.stop()
        for engine in engines:
            engine.stop()
    if worker.is_alive():
        print("armcap demo: closed before calibration finished", file=sys.stderr)
        return 0
    print(f"armcap demo: streamed {engines[-1].stats().sent if len(engines) > 1 else 0} frames", file=sys.stderr)
    return 0
