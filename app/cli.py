"""The ``armcap`` command (interface page: Commands).

Every error caused by the input ends with one line on stderr and exit
status 2; nothing is left under an output name by a run that failed.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import NoReturn, Sequence

from .errors import ArmcapError


class UsageError(ArmcapError):
    """A command line that does not parse."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and a UsageError."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _pose_frames(text: str) -> list[int]:
    parts = text.split(",")
    if len(parts) != 4 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"{text!r} is not four frame numbers like 30,90,150,210")
    frames = [int(p) for p in parts]
    if any(b <= a for a, b in zip(frames, frames[1:])):
        raise argparse.ArgumentTypeError(f"{text!r}: the four pose frames must increase (pose 1 first)")
    return frames


def _frame_range(text: str) -> tuple[int, int]:
    start, sep, end = text.partition(":")
    if not sep or not start.strip().isdigit() or not end.strip().isdigit() or int(end) <= int(start):
        raise argparse.ArgumentTypeError(f"{text!r} is not a frame range START:END with END > START")
    return int(start), int(end)


def _intrinsics_pair(text: str) -> list[str | None]:
    parts = text.split(",")
    if len(parts) != 2 or not any(p.strip() for p in parts):
        raise argparse.ArgumentTypeError(f"{text!r} is not LEFT,RIGHT intrinsics files (either may be empty)")
    return [p.strip() or None for p in parts]


def _positive_int(text: str) -> int:
    if not text.isdigit() or int(text) <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive whole number")
    return int(text)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def _output_path(path: str, what: str) -> Path:
    out = Path(path)
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise UsageError(f"cannot write {what} {path!r}: folder {str(folder)!r} does not exist")
    if out.is_dir():
        raise UsageError(f"cannot write {what} {path!r}: it is a folder")
    if not os.access(folder, os.W_OK):
        raise UsageError(f"cannot write {what} {path!r}: folder {str(folder)!r} is not writable")
    return out


def _tracking_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--particles", type=_positive_int, default=1500, help="particles per marker per camera (1500)")
    p.add_argument("--sigma", type=_positive_float, default=30.0, help="colour likelihood sigma, eq. 3 (30)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the particle filters (0)")


def _ok_form(text: str) -> int:
    if text.strip() not in ("1", "3", "4"):
        raise argparse.ArgumentTypeError(f"{text!r}: /VMC/Ext/OK has 1, 3 or 4 arguments")
    return int(text)


def _vmc_options(p: argparse.ArgumentParser) -> None:
    """The VMC sender's settings; each overrides the preset's (protocol/presets.py)."""
    from .protocol.presets import PRESETS
    p.add_argument("--preset", metavar="NAME", help=f"receiver preset: {', '.join(PRESETS)} (default)")
    p.add_argument("--avatar", metavar="FILE", help="the avatar's .vrm/.glb: send its own bone offsets")
    p.add_argument("--ok-form", type=_ok_form, metavar="N", help="/VMC/Ext/OK with 1, 3 or 4 arguments")
    p.add_argument("--root", action=argparse.BooleanOptionalAction, default=None,
                   help="send an identity /VMC/Ext/Root/Pos")
    p.add_argument("--rate", type=_positive_float, metavar="HZ", help="bundles per second, re-sending the latest pose")
    p.add_argument("--keepalive", type=_positive_float, metavar="S", help="re-send a still pose after S seconds")
    p.add_argument("--mirror", action=argparse.BooleanOptionalAction, default=None, help="mirror left and right")


def _smoothing(text: str) -> tuple[float, float] | None:
    from .smoothing import BETA
    if text.strip().lower() == "off":
        return None
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (1, 2) or not values[0] > 0 or not all(v >= 0 and v != float("inf") for v in values):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not MIN_CUTOFF[,BETA] or off, e.g. 1.0 or 1.0,0.2 (Hz > 0, beta >= 0)")
    return values[0], values[1] if len(values) == 2 else BETA


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds >= 0")
    return value


def _pose_options(p: argparse.ArgumentParser) -> None:
    """How the arm rotations are solved, smoothed and held (armcap.solve, .smoothing, .hold)."""
    from .hold import EASE, HOLD
    from .smoothing import BETA, MIN_CUTOFF
    p.add_argument("--arms", choices=("twist", "minimal"), default="twist",
                   help="arm solution: twist = whole rotation, elbow a hinge (default); "
                        "minimal = the paper's smallest rotations (eqs. 15-19), twist left free")
    p.add_argument("--shoulders", action="store_true",
                   help="also stream LeftShoulder/RightShoulder from the shoulder markers' rise and fall")
    p.add_argument("--smooth", type=_smoothing, default=(MIN_CUTOFF, BETA), metavar="MIN_CUTOFF[,BETA]|off",
                   help=f"One Euro filter on the 3D markers (default {MIN_CUTOFF:g},{BETA:g}; off turns it off); "
                        "MIN_CUTOFF in Hz, BETA per body unit; its lag is measured by benchmarks/bench_solve.py")
    p.add_argument("--hold", type=_seconds, default=HOLD, metavar="SECONDS",
                   help=f"a lost arm holds its last pose this long ({HOLD:g})")
    p.add_argument("--ease", type=_seconds, default=EASE, metavar="SECONDS",
                   help=f"then eases to rest (arms hanging) over this long ({EASE:g})")


def pose_settings(args: argparse.Namespace) -> dict:
    """The :class:`armcap.pipeline.Pipeline` keywords of :func:`_pose_options`."""
    return {"method": args.arms, "shoulders": args.shoulders, "smoothing": args.smooth,
            "hold": args.hold, "ease": args.ease}


def build_parser() -> argparse.ArgumentParser:
    """The ``armcap`` argument parser with its subcommands."""
    parser = _Parser(prog="armcap", description="Arm motion capture with two webcams and colour markers, streamed as VMC.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    cal = sub.add_parser("calibrate", help="calibrate both cameras from two videos of the four poses")
    cal.add_argument("--left", required=True, help="left camera video (or camera index)")
    cal.add_argument("--right", required=True, help="right camera video (or camera index)")
    cal.add_argument("--colors", required=True, help="colours file (JSON)")
    cal.add_argument("--pose-frames", required=True, type=_pose_frames, metavar="F1,F2,F3,F4",
                     help="0-based frames at which poses 1-4 are held")
    cal.add_argument("--out", required=True, help="calibration file to write")
    cal.add_argument("--motion", type=_frame_range, metavar="START:END",
                     help="frames of free arm motion that calibration may refine with")
    cal.add_argument("--poses-only", action="store_true",
                     help="the pose-only DLT, without refining from the free motion")
    cal.add_argument("--intrinsics", type=_intrinsics_pair, metavar="LEFT,RIGHT",
                     help="intrinsics files from 'armcap intrinsics' (ChArUco), either may be empty")
    cal.add_argument("--previous", metavar="CALIB",
                     help="an earlier calibration of these cameras: refuse a much worse one")
    _tracking_options(cal)

    proc = sub.add_parser("process", help="track, triangulate and solve two videos into a motion file")
    proc.add_argument("--left", required=True, help="left camera video (or camera index)")
    proc.add_argument("--right", required=True, help="right camera video (or camera index)")
    proc.add_argument("--colors", required=True, help="colours file (JSON)")
    proc.add_argument("--calibration", required=True, help="calibration file from armcap calibrate")
    proc.add_argument("--out", required=True, help="motion file to write (JSON Lines)")
    proc.add_argument("--vmc", metavar="HOST:PORT", action="append",
                      help="also stream each frame as VMC to HOST:PORT (repeat for several receivers)")
    proc.add_argument("--realtime", action="store_true", help="pace the VMC stream at the videos' frame rate")
    _vmc_options(proc)
    _pose_options(proc)
    _tracking_options(proc)

    demo = sub.add_parser("demo", help="the whole pipeline on the simulated performer, streaming VMC")
    demo.add_argument("--no-gui", action="store_true", help="run headless, without the preview window")
    demo.add_argument("--seconds", type=_positive_float, help="stop after N seconds")
    demo.add_argument("--vmc", metavar="HOST:PORT", action="append",
                      help="where VMC goes (127.0.0.1:39539, or the preset's port); repeat for several receivers")
    demo.add_argument("--scenario", default="slow", help="simulator scenario (slow)")
    _vmc_options(demo)
    _pose_options(demo)
    _tracking_options(demo)

    intr = sub.add_parser("intrinsics", help="one camera's intrinsics from a video of a ChArUco board (optional)")
    intr.add_argument("--video", required=True, help="video of the board held at several angles")
    intr.add_argument("--out", required=True, help="intrinsics file to write (for calibrate --intrinsics)")
    intr.add_argument("--squares", default="7x5", metavar="NxM", help="board squares across x down (7x5)")
    intr.add_argument("--square", type=_positive_float, default=0.04, help="square side (0.04)")
    intr.add_argument("--marker", type=_positive_float, default=0.03, help="marker side (0.03)")
    intr.add_argument("--dictionary", default="DICT_4X4_50", help="ArUco dictionary (DICT_4X4_50)")
    intr.add_argument("--every", type=_positive_int, default=10, help="use every N-th frame (10)")

    sim = sub.add_parser("simulate", help="write a simulated session: two videos, colours, pose frames, truth")
    sim.add_argument("--out", required=True, help="folder to write into (created)")
    sim.add_argument("--scenario", default="slow", help="scenario name (slow)")
    sim.add_argument("--seconds", type=_positive_float, help="length in seconds (the scenario's own by default)")
    sim.add_argument("--seed", type=int, default=0, help="random seed (0)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``armcap`` command; returns the exit status."""
    # FFmpeg and OpenCV print their own complaints about a bad file on stderr;
    # armcap reports the problem itself, in one line.
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            from .commands import run_app
            return run_app()
        from . import commands
        return int(getattr(commands, f"run_{args.command}")(args) or 0)
    except ArmcapError as exc:
        print(f"armcap: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("armcap: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"armcap: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
