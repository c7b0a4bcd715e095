"""The desktop app's live numbers: the preview's frame rate while streaming, and frame-to-VMC latency.

The simulator plays at its 30 fps into an :class:`armcap.engine.Engine`
(default 1500 particles, the simulator's own cameras as the calibration),
which streams VMC to a real UDP receiver on this machine while a
:class:`armcap.ui.preview.PreviewWindow` (offscreen Qt) polls and draws.

Reported:
- preview fps: frames the preview painted per second (the avatar view's paint
  events; each new snapshot repaints both camera views and the avatar), and
  how many of the engine's frames it skipped (a newer one was ready first);
- engine fps: frames tracked, solved and sent per second;
- latency: from a frame pair arriving from the source to its VMC bundle
  handed to the socket (median, 99th percentile), the engine's own clock;
- receiver: bundles the UDP receiver got per second;
- CPU ms per frame of each thread (reader = the simulator's rendering, engine =
  tracking + solving + sending, gui = the preview's drawing), which a loaded
  machine inflates far less than wall-clock rates (the simulator also renders
  in two pool threads of its own, not counted).

Run: ``nice python benchmarks/bench_app.py [--seconds 20] [--particles 1500] [--prerendered N]``;
``--prerendered 600`` renders the session's 20 s beforehand and plays them
forward and backward, so the simulator's rendering does not compete with the
app for the CPU. (Rendering live, the session starts over every 20 s, and
tracking with it from the T-pose.)
Writes benchmarks/out/app.json (app-prerendered.json). Numbers from a loaded machine need a rerun on an idle one.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import threading
import time

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from armcap.engine import Engine, simulator_session  # noqa: E402
from armcap.sources import SimulatorSource  # noqa: E402
from armcap.ui.preview import PreviewWindow  # noqa: E402

from common import OUT  # noqa: E402



def thread_cpu(native_id: int) -> float:
    """CPU seconds (user + system) a thread of this process has used (Linux /proc)."""
    fields = open(f"/proc/self/task/{native_id}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Replay:
    """The simulator's first frames rendered beforehand, played forward, backward, forward … (a FrameSource):
    what the app costs without the simulator's rendering competing for the two cores. The motion
    stays continuous where it turns, so the source never ends and tracking never restarts: an
    endless source, like a camera."""

    def __init__(self, frames: list, fps: float, size: tuple[int, int]) -> None:
        self.frames, self.fps, self.size, self.n_frames = frames, fps, size, None
        self.index = 0

    def read(self):
        period = 2 * len(self.frames) - 2
        i = self.index % period if period > 0 else 0
        self.index += 1
        return self.frames[i if i < len(self.frames) else period - i]

    def close(self) -> None:
        pass


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--particles", type=int, default=1500)
    ap.add_argument("--prerendered", type=int, default=0, metavar="N",
                    help="render the first N frames beforehand and play them forward and backward (0: render live)")
    args = ap.parse_args()
    app = QApplication.instance() or QApplication([])
    session = simulator_session()
    session.render(0)  # build the renderers before timing

    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.1)
    got: list[float] = []
    stop = threading.Event()

    def receive() -> None:
        while not stop.is_set():
            try:
                rx.recv(65536)
                got.append(time.perf_counter())
            except socket.timeout:
                pass

    listener = threading.Thread(target=receive, daemon=True)
    listener.start()
    if args.prerendered:
        frames = [session.render(i) for i in range(args.prerendered)]
        open_source = lambda: Replay(frames, session.fps, tuple(session.size))  # noqa: E731
    else:
        open_source = lambda: SimulatorSource(session)  # noqa: E731
    engine = Engine(open_source, session.colours, session.true_calibration(),
                    destinations=[("127.0.0.1", rx.getsockname()[1])], particles=args.particles, realtime=True)
    engine.set_sending(True)
    window = PreviewWindow(engine)
    window.resize(1000, 760)
    window.show()
    engine.start()
    while engine.stats().sent < 5:  # past the T-pose start
        app.processEvents()
        time.sleep(0.005)
    ids = {t.name: t.native_id for t in engine._threads}
    ids["gui"] = threading.get_native_id()
    cpu0 = {k: thread_cpu(v) for k, v in ids.items()}
    drawn0, frames0, t0 = window.frames_drawn, engine.stats().frames, time.perf_counter()
    paints0 = window.avatar_view.paints
    while time.perf_counter() - t0 < args.seconds:
        app.processEvents()
        time.sleep(0.002)
    elapsed = time.perf_counter() - t0
    cpu = {k: thread_cpu(v) - cpu0[k] for k, v in ids.items()}
    stats = engine.stats()
    drawn, frames = window.frames_drawn - drawn0, stats.frames - frames0
    painted = window.avatar_view.paints - paints0
    latencies = engine.latencies() * 1000.0
    engine.stop()
    stop.set()
    listener.join()
    received = [t for t in got if t0 <= t <= t0 + elapsed]
    result = {
        "seconds": round(elapsed, 2), "particles": args.particles, "source_fps": session.fps,
        "source": f"{args.prerendered} pre-rendered frames, forward and backward" if args.prerendered else "simulator rendering live",
        "preview_fps": round(painted / elapsed, 2), "preview_snapshots_per_s": round(drawn / elapsed, 2),
        "engine_fps": round(frames / elapsed, 2), "engine_frames": frames,
        "preview_frames_skipped": max(frames - drawn, 0),
        "receiver_bundles_per_s": round(len(received) / elapsed, 1),
        "latency_ms_median": round(float(np.median(latencies)), 1),
        "latency_ms_p99": round(float(np.percentile(latencies, 99)), 1),
        "latency_samples": int(len(latencies)),
        "cpu_ms_per_frame_reader_sim_render": round(1000 * cpu["armcap-reader"] / max(frames, 1), 1),
        "cpu_ms_per_frame_engine": round(1000 * cpu["armcap-engine"] / max(frames, 1), 1),
        "cpu_ms_per_drawn_frame_gui": round(1000 * cpu["gui"] / max(painted, 1), 1),
        "markers_tracked_last": stats.tracked, "dropped": stats.dropped,
        "cpu_count": os.cpu_count(), "load_average_1min": round(os.getloadavg()[0], 2),
    }
    OUT.mkdir(exist_ok=True)
    name = "app-prerendered.json" if args.prerendered else "app.json"
    (OUT / name).write_text(json.dumps(result, indent=2) + "\n")
    for key, value in result.items():
        print(f"{key:26s} {value}")


if __name__ == "__main__":
    main()
