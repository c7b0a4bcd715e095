"""Writing output files so that no half-written file is ever left behind."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import IO, Any, Iterator, Mapping


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path``; rename it over ``path`` on success.

    If the block raises, the temporary file is removed and ``path`` is left as
    it was (absent or the previous version).

    Args:
        path: the final file name.
        mode: ``"w"`` for text (UTF-8) or ``"wb"`` for bytes.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent or ".")
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:
            yield fh
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for a writer that takes a file name.

    On success the temporary file is renamed to ``path``; on failure it is
    removed. ``suffix`` keeps an extension a writer needs (``".mp4"``).
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=f".tmp{suffix}", dir=target.parent or ".")
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def read_json(path: str | os.PathLike[str], what: str, error: type[Exception]) -> Any:
    """Read a JSON file, turning every way it can fail into one ``error`` line.

    Args:
        path: the file.
        what: how the message names it (``"colours file"``).
        error: the exception class to raise.

    Raises:
        error: when the file is missing, unreadable or not JSON.
    """
    source = f"{what} {os.fspath(path)!r}"
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise error(f"{source} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{source} cannot be read: {exc}") from None
    except json.JSONDecodeError as exc:
        raise error(f"{source} is not valid JSON: {exc}") from None


def check_version(data: Any, fmt: str, newest: int, source: str, kind: str, error: type[Exception]) -> int:
    """The version of a versioned JSON object ``{"format": fmt, "version": n, ...}``.

    Args:
        data: the parsed JSON.
        fmt: the ``format`` it must have.
        newest: the newest version this armcap reads (and writes).
        source: how messages name the file.
        kind: what the file is, for messages (``"profile"``).
        error: the exception class to raise.

    Raises:
        error: not an object of that format, a malformed version, or a newer one.
    """
    if not isinstance(data, Mapping) or data.get("format") != fmt:
        raise error(f"{source} is not an armcap {kind}")
    version = data.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise error(f"{source}: bad version {version!r}")
    if version > newest:
        raise error(f"{source} is version {version}, made by a newer armcap (this one reads {newest})")
    return version

