"""``armcap demo`` with a display: the simulated performer, calibrated from its four poses, in the preview.

It calibrates as ``armcap calibrate`` does from videos, in a thread while
the window already shows the simulator tracked: first from the four poses
alone (``--poses-only``, quick), and streaming starts with that; then refined
with a few seconds of the free motion after them, and streaming goes on with
the refined calibration. An :class:`armcap.engine.Engine` tracks the
simulator at 30 fps and streams VMC while the preview draws.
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
        source = lambda: SimulatorSource(session, start=int(session.pose_frames[0]))  # noqa: E731
        options = dict(particles=args.particles, sigma=args.sigma, seed=args.seed)
        try:  # the four poses alone first (quick), then refined with free motion after them
            found["poses"] = calibrate_session(source(), colours, session.pose_frames, refine=False, **options)
            start = int(session.motion_range[0])
            found["refined"] = calibrate_session(source(), colours, session.pose_frames,
                                                 motion=(start, min(start + MOTION_FRAMES, session.n_frames)),
                                                 **options)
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
    used: list[str] = []

    def stream_with(key: str) -> None:
        calib = found[key]
        rms = ", ".join(f"{c.rms_px:.2f} px" for c in calib.cameras)
        what = "from the four poses" if key == "poses" else "from the poses, refined with free motion"
        print(f"armcap demo: calibrated {what} (reprojection RMS {rms}); streaming VMC to {where}", file=sys.stderr)
        engines[-1].stop()
        engine = Engine(lambda: SimulatorSource(session), colours, calib, destinations=list(stream.destinations),
                        particles=args.particles, sigma=args.sigma, seed=args.seed,
                        pipeline_options=pose_settings(args), sender_factory=lambda _: _Shared(stream))
        engine.set_sending(True)
        engine.start()
        engines.append(engine)
        window.set_engine(engine)
        window.setWindowTitle(f"armcap demo: the simulated performer, VMC to {where} (calibration {what})")
        used.append(key)

    def check() -> None:
        for key in ("poses", "refined"):
            if key in found and key not in used:
                stream_with(key)
        if "error" in found and "error" not in used:
            used.append("error")
            print(f"armcap demo: calibration failed: {found['error']}", file=sys.stderr)
            if not any(k in used for k in ("poses", "refined")):
                window.setWindowTitle(f"armcap demo: calibration failed: {found['error']}")
        if not worker.is_alive():
            poll.stop()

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
    sent = sum(e.stats().sent for e in engines[1:])
    print(f"armcap demo: streamed {sent} frames" + (" (closed before calibration finished)" if not used else ""),
          file=sys.stderr)
    return 0
