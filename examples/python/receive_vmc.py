"""A minimal VMC receiver: prints the arm bones armcap streams.

Run ``python examples/python/receive_vmc.py [--port 39539]`` and, in another
terminal, ``armcap demo --no-gui``. Each second it prints, for every arm bone,
its local rotation and the direction the bone points to (applied to a T-pose
humanoid at rest, in Unity's frame: +X right, +Y up, +Z forward).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pythonosc.dispatcher import Dispatcher
from pythonosc.osc_server import BlockingOSCUDPServer

REST = {"LeftUpperArm": (-1, 0, 0), "LeftLowerArm": (-1, 0, 0), "RightUpperArm": (1, 0, 0), "RightLowerArm": (1, 0, 0)}
PARENT = {"LeftLowerArm": "LeftUpperArm", "RightLowerArm": "RightUpperArm"}


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=39539)
    parser.add_argument("--seconds", type=float, default=None, help="stop after N seconds")
    args = parser.parse_args()
    bones: dict[str, np.ndarray] = {}
    stamp = {"t": None, "bundles": 0}

    def on_bone(_address: str, name: str, *values: float) -> None:
        if name in REST:
            bones[name] = np.array(values[3:7])

    def on_time(_address: str, t: float) -> None:
        stamp["t"], stamp["bundles"] = t, stamp["bundles"] + 1

    dispatcher = Dispatcher()
    dispatcher.map("/VMC/Ext/Bone/Pos", on_bone)
    dispatcher.map("/VMC/Ext/T", on_time)
    server = BlockingOSCUDPServer(("127.0.0.1", args.port), dispatcher)
    server.timeout = 0.1
    print(f"listening for VMC on 127.0.0.1:{args.port}")
    start = last = time.monotonic()
    while args.seconds is None or time.monotonic() - start < args.seconds:
        server.handle_request()
        if time.monotonic() - last >= 1.0 and bones:
            last = time.monotonic()
            print(f"t={stamp['t']:.2f} s, {stamp['bundles']} bundles")
            for name in REST:
                if name in bones:
                    world = multiply(bones[PARENT[name]], bones[name]) if name in PARENT and PARENT[name] in bones else bones[name]
                    d = rotate(world, np.array(REST[name], float))
                    print(f"  {name:14s} q=({', '.join(f'{v:+.3f}' for v in bones[name])})  points ({d[0]:+.2f}, {d[1]:+.2f}, {d[2]:+.2f})")
    server.server_close()


if __name__ == "__main__":
    main()
