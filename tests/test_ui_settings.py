"""The Settings dialog edits a copy of a profile and refuses a destination that does not parse (offscreen)."""

from __future__ import annotations

import pytest

pytest.importorskip("pytestqt")

from armcap.errors import ArmcapError  # noqa: E402
from armcap.profiles import Profile  # noqa: E402
from armcap.ui.settings import SettingsDialog  # noqa: E402


def test_settings_dialog_edits_a_copy_of_the_profile(qtbot) -> None:
    profile = Profile("Desk")
    dialog = SettingsDialog(profile)
    qtbot.addWidget(dialog)
    dialog.destinations.setText("127.0.0.1:39539, 192.168.1.20:39540")
    dialog.receiver.setCurrentIndex(dialog.receiver.findData("vseeface"))
    dialog.smooth.setChecked(False)
    dialog.particles.setValue(800)
    dialog.sigma.setValue(25.0)
    edited = dialog.result_profile()
    assert edited.vmc.destinations == ["127.0.0.1:39539", "192.168.1.20:39540"]
    assert edited.vmc.receiver == "vseeface" and not edited.smoothing.enabled
    assert edited.particles.particles == 800 and edited.particles.sigma == 25.0
    assert profile.vmc.destinations == ["127.0.0.1:39539"] and profile.particles.particles == 1500  # a copy

    dialog.destinations.setText("localhost:notaport")
    with pytest.raises(ArmcapError):
        dialog.result_profile()
    dialog.accept()  # refused: the dialog stays open and says why
    assert dialog.result() == 0 and dialog.error.text()
    dialog.destinations.setText("")
    with pytest.raises(ArmcapError, match="at least one"):
        dialog.result_profile()
