import io

import pytest

from armcap.progress import Progress


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_terminal_gets_one_rewritten_line():
    out = Terminal()
    with Progress("process", 10, stream=out, interval=0.0) as progress:
        for i in range(1, 11):
            progress(i)
    text = out.getvalue()
    assert text.count("\r") >= 10 and text.endswith("\n") and text.count("\n") == 1
    assert "10/10 frames (100%)" in text


def test_error_erases_the_line():
    out = Terminal()
    with pytest.raises(RuntimeError):
        with Progress("calibrate", 5, stream=out, interval=0.0) as progress:
            progress(2)
            raise RuntimeError
    assert out.getvalue().endswith("\r\x1b[K")
    assert "\n" not in out.getvalue()


def test_silent_when_not_a_terminal():
    out = io.StringIO()
    with Progress("process", 3, stream=out, interval=0.0) as progress:
        progress(3)
    assert out.getvalue() == ""
