"""Latency of the VMC sender: from a solved pose handed over to its datagram leaving.

Run: ``nice python benchmarks/bench_vmc.py [--frames 1000] [--pushes 150] [--out benchmarks/out/vmc.json]``

Poses are solved from a simulated session's true 3D markers (the four arm
bones the pipeline streams). For every preset and every ``/VMC/Ext/OK`` form:

- ``send``: ``VmcSender.send(bones, t, tracking=...)`` from the call to the
  return of ``sendto`` (mirroring, encoding, the system call), i.e. until the
  datagram has left for the kernel;
- ``loopback``: from the same call to a receiving socket's ``recv`` returning
  on 127.0.0.1 (a thread blocked in ``recv``; ``perf_counter`` on both ends).

And for each preset rate (``VmcStream`` re-sending the latest pose at a
steady rate): ``stream``: from ``VmcStream.send(pose)`` to the first datagram
carrying that pose arriving on loopback; by design up to one period.

Median and 99th percentile in microseconds (milliseconds for ``stream``).
On a loaded machine these are upper bounds; rerun on an idle one.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
import threading
import time
from pathlib import Path

import numpy as np

from armcap.protocol.encoding import OK_FORMS
from armcap.protocol.presets import PRESETS
from armcap.protocol.sender import VmcSender, VmcStream
from armcap.solve import ARM_BONES, solve_arms_batch

OUT = Path(__file__).resolve().parent / "out"


def solved_poses(n: int) -> list[dict[str, np.ndarray]]:
    from armcap.sim import Session

    session = Session("slow", seed=0)
    points = session.truth.points3d[session.motion_range[0]:]
    q = solve_arms_batch(points[np.arange(n) % len(points)])
    return [{name: q[i, k] for k, name in enumerate(ARM_BONES)} for i in range(n)]


class Receiver:
    """A loopback socket whose thread stamps each datagram's arrival (perf_counter_ns)."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.settimeout(0.5)
        self.arrivals: list[tuple[int, bytes]] = []
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def _run(self) -> None:
        while not self._stop:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            self.arrivals.append((time.perf_counter_ns(), data))

    def close(self) -> None:
        self._stop = True
        self._thread.join()
        self.sock.close()


def stats_us(ns: list[int] | np.ndarray) -> dict[str, float]:
    a = np.asarray(ns, dtype=np.float64) / 1000.0
    return {"median_us": round(float(np.median(a)), 1), "p99_us": round(float(np.percentile(a, 99)), 1), "n": int(a.size)}


def bench_send(preset_name: str, form: int, poses: list[dict[str, np.ndarray]]) -> dict:
    preset = PRESETS[preset_name].with_options(ok_form=form)
    rx = Receiver()
    sent: list[int] = []
    returned: list[int] = []
    try:
        with VmcSender([rx.address], root=preset.root, ok_form=form, mirror=preset.mirror) as sender:
            size = 0
            for i, pose in enumerate(poses):
                t0 = time.perf_counter_ns()
                size = sender.send(pose, i / 30.0, tracking=i % 7 != 0)
                returned.append(time.perf_counter_ns() - t0)
                sent.append(t0)
                time.sleep(0.001)  # the receiver's thread takes each one before the next
        time.sleep(0.05)
    finally:
        rx.close()
    arrivals = [t for t, _ in rx.arrivals]
    if len(arrivals) != len(sent):
        raise RuntimeError(f"{preset_name}/OK{form}: {len(sent)} sent, {len(arrivals)} received")
    loop = np.array(arrivals) - np.array(sent)
    return {"preset": preset_name, "ok_form": form, "bytes": size,
            "send": stats_us(returned), "loopback": stats_us(loop)}


def bench_stream(rate: float, poses: list[dict[str, np.ndarray]], pushes: int) -> dict:
    rx = Receiver()
    rng = np.random.default_rng(0)
    handed: list[tuple[int, dict[str, np.ndarray]]] = []
    try:
        with VmcStream(VmcSender([rx.address]), rate=rate, keepalive=None) as stream:
            for i in range(pushes):
                pose = poses[i % len(poses)]
                handed.append((time.perf_counter_ns(), pose))
                stream.send(pose, 0.0)
                time.sleep(rng.uniform(1.5, 2.5) / rate)  # random phase against the ticks
        time.sleep(0.05)
    finally:
        rx.close()
    delays = []
    for t0, pose in handed:
        sig = np.float32(pose["LeftUpperArm"]).astype(">f4").tobytes()
        for t, data in rx.arrivals:
            if t >= t0 and sig in data:
                delays.append(t - t0)
                break
    a = np.asarray(delays, dtype=np.float64) / 1e6
    return {"rate_hz": rate, "stream": {"median_ms": round(float(np.median(a)), 2),
                                        "p99_ms": round(float(np.percentile(a, 99)), 2), "n": int(a.size),
                                        "period_ms": round(1000.0 / rate, 2)}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1000, help="sends per preset and OK form")
    parser.add_argument("--pushes", type=int, default=150, help="poses handed to each steady-rate stream")
    parser.add_argument("--out", default=str(OUT / "vmc.json"))
    args = parser.parse_args()
    poses = solved_poses(args.frames)
    load = os.getloadavg()
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} on {os.cpu_count()} CPUs", file=sys.stderr)
    rows = []
    print(f"{'preset':14s} OK bytes   send median/p99 us   loopback median/p99 us")
    for name in PRESETS:
        for form in OK_FORMS:
            row = bench_send(name, form, poses)
            rows.append(row)
            print(f"{name:14s} {form}  {row['bytes']:5d}   {row['send']['median_us']:8.1f} {row['send']['p99_us']:8.1f}"
                  f"        {row['loopback']['median_us']:8.1f} {row['loopback']['p99_us']:8.1f}", flush=True)
    streams = []
    for rate in sorted({p.rate for p in PRESETS.values() if p.rate is not None}):
        row = bench_stream(rate, poses, args.pushes)
        streams.append(row)
        s = row["stream"]
        print(f"stream at {rate:g} Hz: pose handed -> first datagram received: median {s['median_ms']} ms, "
              f"p99 {s['p99_ms']} ms (period {s['period_ms']} ms, n={s['n']})", flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    result = {"command": "nice python benchmarks/bench_vmc.py " + " ".join(sys.argv[1:]),
              "load_average": load, "bones": list(ARM_BONES), "send": rows, "streams": streams}
    out.write_text(json.dumps(result, indent=1))
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
