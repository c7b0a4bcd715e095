"""The preview draws each marker's estimate in its colour where it is tracked, and the avatar (offscreen)."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest

pytest.importorskip("pytestqt")

from armcap.engine import Engine, simulator_session  # noqa: E402
from armcap.fit import view_weight  # noqa: E402
from armcap.markers import MARKERS, parse_colour  # noqa: E402
from armcap.sources import SimulatorSource  # noqa: E402
from armcap.ui.preview import PreviewWindow  # noqa: E402


SHOTS = os.environ.get("ARMCAP_SCREENSHOTS")


def test_preview_draws_markers_particles_and_the_avatar(qtbot) -> None:
    session = simulator_session()
    engine = Engine(lambda: SimulatorSource(session), session.colours, session.true_calibration(),
                    destinations=[("127.0.0.1", 9)], particles=300, realtime=True)
    engine.set_sending(True)
    window = PreviewWindow(engine)
    qtbot.addWidget(window)
    window.resize(1000, 760)
    window.show()
    with engine:
        qtbot.waitUntil(lambda: window.frames_drawn >= 15 and window.avatar_view.paints >= 5 and engine.latest().result is not None, timeout=20000)
        engine.remove_listener(window._wake)  # hold one snapshot on screen
        window.timer.stop()
        snap = engine.latest()
        window.show_snapshot(snap)
        window.poll()
        shots = [view.grab().toImage() for view in (window.left, window.right)]
        avatar = window.avatar_view.grab().toImage()
        if SHOTS:
            window.grab().save(os.path.join(SHOTS, "preview.png"))
    # A view that shows only a sliver of its marker gets a less sure ring.
    sliver = snap.state.shown.copy()
    sliver[0, 1] = 0.1
    window.show_snapshot(dataclasses.replace(snap, state=dataclasses.replace(snap.state, shown=sliver)))
    assert window.left._confidence[1] == pytest.approx(snap.state.confidence[0, 1] * view_weight(0.1))
    assert window.left._confidence[1] < 0.2 * snap.state.confidence[0, 1]
    text = window.status.text()
    assert "tracking" in text and "markers" in text and "latency" in text and "VMC → 127.0.0.1:9" in text
    for c, image in enumerate(shots):
        view = (window.left, window.right)[c]
        for m, name in enumerate(MARKERS):
            x, y = snap.state.points[c, m]
            assert np.isfinite(x)
            at = view.to_widget(x, y)
            got = image.pixelColor(int(at.x()), int(at.y()))
            want = parse_colour(session.colours[name])
            assert max(abs(got.red() - want[0]), abs(got.green() - want[1]), abs(got.blue() - want[2])) <= 3, \
                (c, name, got.getRgb(), want)
    # The avatar's arms are drawn where the solved rotations put them: a hand's pixel is not the background.
    view = window.avatar_view
    posed = {part.name: v for part, (v, _, _) in zip(view.avatar.parts, view.avatar.pose(snap.result.bones))}
    background = view._background[1]
    for hand in ("left_hand", "right_hand"):
        xy, _ = view.project(posed[hand].mean(axis=0, keepdims=True))
        px, py = int(xy[0, 0]), int(xy[0, 1])
        got = avatar.pixelColor(px, py)
        bg = background[py, px]
        assert abs(got.red() - int(bg[0])) + abs(got.green() - int(bg[1])) + abs(got.blue() - int(bg[2])) > 60, hand


def test_preview_draws_each_frame_when_the_engine_says_it_is_ready(qtbot) -> None:
    session = simulator_session()
    engine = Engine(lambda: SimulatorSource(session), session.colours, particles=100, realtime=True)
    window = PreviewWindow(engine)
    qtbot.addWidget(window)
    window.timer.stop()  # only the engine's signal is left to start a drawing
    window.show()
    with engine:
        qtbot.waitUntil(lambda: window.frames_drawn >= 20, timeout=20000)
    # The engine's last frame may have been signalled just before it stopped: the preview draws it too.
    qtbot.waitUntil(lambda: window._seq == engine.latest().seq, timeout=2000)
    assert window.frames_drawn >= 20
    other = Engine(lambda: SimulatorSource(session), session.colours, particles=100)
    window.set_engine(other)
    assert window._wake not in engine._listeners and window._wake in other._listeners


def test_preview_loads_the_users_model_or_says_why_not(qtbot, tmp_path) -> None:
    import trimesh

    from armcap.ui.avatar import Avatar

    session = simulator_session()
    engine = Engine(lambda: SimulatorSource(session), session.colours, particles=100)  # not started
    window = PreviewWindow(engine)
    qtbot.addWidget(window)
    chosen = []
    window.avatar_chosen = chosen.append
    bad = tmp_path / "broken.vrm"
    bad.write_bytes(b"glTF nonsense")
    assert not window.load_avatar(str(bad))
    window.poll()
    assert "cannot be read" in window.status.text() and window.avatar_view.avatar.source == "built-in"
    pieces = [trimesh.Trimesh(p.vertices, p.faces) for p in Avatar.builtin().parts]
    pieces.append(trimesh.creation.box([0.3, 0.9, 0.2]).apply_translation([0.0, 0.45, 0.0]))  # legs
    mesh = trimesh.util.concatenate(pieces)
    mesh.vertices[:, 0] *= -1
    good = tmp_path / "me.glb"
    mesh.export(good)
    assert window.load_avatar(str(good))
    window.poll()
    assert window.avatar_view.avatar.source == str(good) and chosen == [str(good)]
    assert "⚠" not in window.status.text()
