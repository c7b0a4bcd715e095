"""Writing a simulated session to a folder: two videos, colours, session info, truth."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from ..files import atomic_path, atomic_write
from ..markers import save_colours
from .script import SimError
from .session import Session

VIDEO_NAMES = ("left.mp4", "right.mp4")


def write_session(out_dir: str | os.PathLike[str], scenario: str = "slow", seconds: float | None = None,
                  seed: int = 0, progress: Callable[[int, int], None] | None = None, **options: object) -> Path:
    """Simulate a session and write it to ``out_dir`` (created if needed).

    Writes ``left.mp4`` and ``right.mp4`` (mp4v, 30 fps, each written to a
    temporary file and renamed), ``colors.json``, ``session.json`` (see
    :meth:`Session.info`) and ``truth.npz`` (points3d, image, visible,
    pose_frames, fps, motion_range, held_angle, held_arms).

    Args:
        out_dir: the folder.
        scenario, seconds, seed, options: as for :class:`Session`.
        progress: called as ``progress(done, total)`` after each frame.

    Returns:
        the folder.

    Raises:
        SimError: for a bad request, an unwritable folder, or a video writer
            that cannot be opened.
    """
    session = Session(scenario, seconds, seed, **options)  # type: ignore[arg-type]
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SimError(f"cannot create {os.fspath(out)!r}: {exc.strerror or exc}") from None
    w, h = session.size
    total = session.n_frames
    fourcc = cv2.VideoWriter_fourcc(*"mp4v")
    with atomic_path(out / VIDEO_NAMES[0], suffix=".mp4") as tmp_left, \
            atomic_path(out / VIDEO_NAMES[1], suffix=".mp4") as tmp_right:
        writers = [cv2.VideoWriter(str(p), fourcc, session.fps, (w, h)) for p in (tmp_left, tmp_right)]
        try:
            if not all(wr.isOpened() for wr in writers):
                raise SimError(f"cannot open an mp4v video writer in {os.fspath(out)!r}")
            for i in range(total):
                for writer, img in zip(writers, session.render(i)):
                    writer.write(img)
                session.frame_visibility(i)
                if progress is not None:
                    progress(i + 1, total)
        finally:
            for writer in writers:
                writer.release()
    save_colours(out / "colors.json", session.colours)
    with atomic_write(out / "session.json") as fh:
        json.dump(session.info(), fh, indent=2)
        fh.write("\n")
    truth = session.truth
    arrays = dict(points3d=truth.points3d, image=truth.image, visible=truth.visible,
                  pose_frames=session.pose_frames, fps=np.float64(session.fps),
                  motion_range=np.array(session.motion_range))
    if np.isfinite(truth.held_angle).any():
        arrays.update(held_angle=truth.held_angle, held_arms=truth.held_arms)
    with atomic_write(out / "truth.npz", "wb") as fh:
        np.savez_compressed(fh, **arrays)
    return out
