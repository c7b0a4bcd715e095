"""A minimal VMC receiver built on python-osc: prints the arm bones armcap streams.

Run ``python examples/python/receive_vmc.py [--port 39539]`` and, in another
terminal, ``armcap demo --no-gui``. Each second it prints, for every arm bone,
its local rotation and the direction the bone points to (applied to a T-pose
humanoid whose other bones are at rest, in Unity's frame: +X right, +Y up,
+Z forward). ``--once`` prints the first complete frame and exits.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_server import BlockingOSCUDPServer

#: T-pose direction of each arm bone in Unity's frame (the left arm along -X).
REST = {"LeftUpperArm": (-1, 0, 0), "LeftLowerArm": (-1, 0, 0), "RightUpperArm": (1, 0, 0), "RightLowerArm": (1, 0, 0)}
PARENT = {"LeftLowerArm": "LeftUpperArm", "RightLowerArm": "RightUpperArm"}


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate ``v`` (3,) by the unit quaternion ``q`` (x, y, z, w)."""
    u, w = q[:3], q[3]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product ``a b`` of two (x, y, z, w) quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def arm_directions(bones: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Where each received arm bone points: forward kinematics on the T-pose rig."""
    out = {}
    for name, rest in REST.items():
        if name not in bones:
            continue
        parent = PARENT.get(name)
        world = multiply(bones[parent], bones[name]) if parent in bones else bones[name]
        out[name] = rotate(world, np.array(rest, dtype=float))
    return out


class Receiver:
    """The latest pose, OK and T from a VMC stream, fed by python-osc's dispatcher."""

    def __init__(self) -> None:
        self.bones: dict[str, np.ndarray] = {}
        self.ok: tuple[int, ...] = ()
        self.time: float | None = None
        self.bundles = 0
        self.dispatcher = Dispatcher()
        self.dispatcher.map("/VMC/Ext/Bone/Pos", self.on_bone)
        self.dispatcher.map("/VMC/Ext/OK", self.on_ok)
        self.dispatcher.map("/VMC/Ext/T", self.on_time)

    def on_bone(self, _address: str, name: str, *values: float) -> None:
        if len(values) >= 7 and all(isinstance(v, float) for v in values[:7]):
            self.bones[name] = np.array(values[3:7])

    def on_ok(self, _address: str, *values: int) -> None:
        self.ok = tuple(values)

    def on_time(self, _address: str, t: float) -> None:
        self.time, self.bundles = t, self.bundles + 1  # one T per bundle, after its bones

    def report(self) -> str:
        tracking = {4: f", tracking {'good' if self.ok[3] else 'lost'}"}.get(len(self.ok), "")
        lines = [f"T={self.time:.2f} s, {self.bundles} bundles, OK {list(self.ok)}{tracking}"]
        for name, d in arm_directions(self.bones).items():
            q = ", ".join(f"{v:+.3f}" for v in self.bones[name])
            lines.append(f"  {name:14s} q=({q})  points ({d[0]:+.2f}, {d[1]:+.2f}, {d[2]:+.2f})")
        return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=39539)
    parser.add_argument("--seconds", type=float, default=None, help="stop after N seconds")
    parser.add_argument("--once", action="store_true", help="print the first complete frame and exit")
    args = parser.parse_args()
    receiver = Receiver()
    server = BlockingOSCUDPServer((args.host, args.port), receiver.dispatcher)
    server.timeout = 0.1
    print(f"listening for VMC on {args.host}:{args.port}", flush=True)
    start = last = time.monotonic()
    try:
        while args.seconds is None or time.monotonic() - start < args.seconds:
            server.handle_request()
            complete = receiver.time is not None and set(REST) <= set(receiver.bones)
            if complete and (args.once or time.monotonic() - last >= 1.0):
                last = time.monotonic()
                print(receiver.report(), flush=True)
                if args.once:
                    break
    finally:
        server.server_close()


if __name__ == "__main__":
    main()
