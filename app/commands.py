"""What each ``armcap`` subcommand does, once its arguments have parsed."""

from __future__ import annotations

import argparse
import os
import sys
from typing import TYPE_CHECKING


from .calibration.file import load_calibration, save_calibration
from .cli import UsageError, _output_path, pose_settings
from .live import stop_on_interrupt
from .markers import load_colours
from .motion import MotionWriter
from .pipeline import Pipeline, calibrate_session, run_source
from .progress import Progress
from .sources import FrameSource, SourceError, open_pair, parse_spec

if TYPE_CHECKING:
    from .protocol.sender import VmcStream


def _check_frames(pair: FrameSource, frames: list[int], what: str) -> None:
    if pair.n_frames is not None:
        beyond = [f for f in frames if f >= pair.n_frames]
        if beyond:
            raise SourceError(
                f"{what} {beyond[0]} is beyond the end of the videos ({pair.n_frames} frames, the last is {pair.n_frames - 1})"
            )


def run_calibrate(args: argparse.Namespace) -> int:
    """``armcap calibrate``: pose calibration from two videos."""
    colours = load_colours(args.colors)
    out = _output_path(args.out, "calibration")
    specs = [parse_spec(args.left), parse_spec(args.right)]
    with open_pair(specs) as probe:
        _check_frames(probe, args.pose_frames, "pose frame")
        if args.motion:
            _check_frames(probe, [args.motion[0], args.motion[1] - 1], "motion frame")
    previous = load_calibration(args.previous) if args.previous else None
    intrinsics = None
    if args.intrinsics:
        from .calibration.charuco import load_intrinsics
        intrinsics = [load_intrinsics(path) if path else None for path in args.intrinsics]
    with open_pair(specs, start=args.pose_frames[0]) as pair:
        with Progress("calibrate", None) as progress:
            calib = calibrate_session(pair, colours, args.pose_frames, particles=args.particles,
                                      sigma=args.sigma, seed=args.seed, progress=progress,
                                      motion=args.motion, refine=not args.poses_only, intrinsics=intrinsics)
    from .calibration.report import check
    from .calibration.wand import report_of
    report = report_of(calib)
    check(calib, report, previous)
    save_calibration(out, calib)
    if report is not None:
        for line in report.lines():
            print(line)
    else:
        for name, cam in zip(("left", "right"), calib.cameras):
            print(f"{name} camera: {cam.n_points} calibration points, reprojection RMS {cam.rms_px:.2f} px "
                  "(pose-only DLT)")
    print(f"wrote {out}")
    return 0


def run_intrinsics(args: argparse.Namespace) -> int:
    """``armcap intrinsics``: a camera's intrinsics from a ChArUco board video."""
    from .calibration.charuco import BoardSpec, calibrate_board, read_frames, save_intrinsics
    out = _output_path(args.out, "intrinsics file")
    across, sep, down = args.squares.partition("x")
    if not (sep and across.isdigit() and down.isdigit()):
        raise UsageError(f"--squares {args.squares!r} is not NxM, e.g. 7x5")
    spec = BoardSpec((int(across), int(down)), args.square, args.marker, args.dictionary)
    intr = calibrate_board(read_frames(args.video, args.every), spec)
    save_intrinsics(out, intr)
    print(f"focal {intr.f:.1f} px, principal point ({intr.cx:.1f}, {intr.cy:.1f}), k1 {intr.k1:+.3f}, "
          f"k2 {intr.k2:+.3f}; board RMS {intr.rms_px:.2f} px over {intr.views} views")
    print(f"wrote {out}")
    return 0


def open_vmc(args: argparse.Namespace, *, always: bool) -> "VmcStream | None":
    """The VMC stream the command line asks for (``--vmc``, ``--preset`` and the sender options).

    Args:
        args: parsed ``process`` or ``demo`` arguments.
        always: stream even without ``--vmc``/``--preset`` (the demo), to 127.0.0.1 at the preset's port.

    Raises:
        ArmcapError: a bad destination, preset, setting or avatar file.
    """
    from .protocol.avatar import load_avatar
    from .protocol.bones import STANDARD_OFFSETS
    from .protocol.presets import get_preset
    from .protocol.sender import open_stream, parse_destination
    if not (always or args.vmc or args.preset):
        return None
    preset = get_preset(args.preset or "default").with_options(
        ok_form=args.ok_form, root=args.root, rate=args.rate, keepalive=args.keepalive, mirror=args.mirror)
    destinations = [parse_destination(d) for d in args.vmc] if args.vmc else [("127.0.0.1", preset.port)]
    offsets = load_avatar(args.avatar).offsets if args.avatar else STANDARD_OFFSETS
    return open_stream(destinations, preset, offsets)


def run_process(args: argparse.Namespace) -> int:
    """``armcap process``: a motion file (and optionally a VMC stream) from two videos."""
    colours = load_colours(args.colors)
    calib = load_calibration(args.calibration)
    out = _output_path(args.out, "motion file")
    sender = open_vmc(args, always=False)
    try:
        with open_pair([parse_spec(args.left), parse_spec(args.right)]) as pair:
            pipeline = Pipeline(colours, calib, particles=args.particles, sigma=args.sigma, seed=args.seed,
                                **pose_settings(args))
            pipeline.check_size(pair.size)
            with Progress("process", pair.n_frames) as progress, MotionWriter(out) as writer, \
                    stop_on_interrupt(pair):  # live cameras: Ctrl-C ends the recording, keeping it
                stats = run_source(pair, pipeline, writer=writer, sender=sender,
                                   realtime=args.realtime, progress=progress)
    finally:
        if sender is not None:
            sender.close()
    print(f"{stats.frames} frames in {stats.seconds:.1f} s ({stats.fps:.0f} frame pairs/s), "
          f"{100.0 * stats.triangulated_fraction:.1f}% of marker positions triangulated")
    print(f"wrote {out}")
    return 0


def run_simulate(args: argparse.Namespace) -> int:
    """``armcap simulate``: write a simulated session to a folder."""
    from .sim import write_session
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise UsageError(f"cannot write into {args.out!r}: it is a file")
    with Progress("simulate", None) as progress:
        out = write_session(args.out, scenario=args.scenario, seconds=args.seconds, seed=args.seed, progress=progress)
    print(f"wrote {out}")
    return 0


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform in ("win32", "darwin")


def run_demo(args: argparse.Namespace) -> int:
    """``armcap demo``: the simulator through the whole pipeline, streaming VMC."""
    from .demo import run_headless
    if not args.no_gui:
        if not _has_display():
            print("armcap demo: no display found, running headless (as --no-gui)", file=sys.stderr)
        else:
            from .ui.demo import run_gui
            with open_vmc(args, always=True) as stream:
                return run_gui(args, stream)
    with open_vmc(args, always=True) as stream:
        return run_headless(args, stream)


def run_app() -> int:
    """``armcap`` alone: the desktop application."""
    if not _has_display() and os.environ.get("QT_QPA_PLATFORM") != "offscreen":
        raise UsageError("no display found: the tray application needs a desktop session; "
                         "try 'armcap demo --no-gui', or see 'armcap --help' for the offline commands")
    from .ui.tray import run
    return run()
