"""The Settings dialog: one profile's VMC destinations and receiver, smoothing and particles."""

from __future__ import annotations

from dataclasses import replace

from PySide6.QtWidgets import (QCheckBox, QComboBox, QDialog, QDialogButtonBox, QDoubleSpinBox, QFormLayout, QLabel,
                               QLineEdit, QSpinBox, QWidget)

from ..errors import ArmcapError
from ..profiles import ParticleSettings, Profile, SmoothingSettings, VmcSettings
from ..protocol.presets import PRESETS
from ..protocol.sender import parse_destination


class SettingsDialog(QDialog):
    """Edits a copy of ``profile``; :meth:`result_profile` gives the edited one after OK.

    Args:
        profile: the profile to start from (not changed).
    """

    def __init__(self, profile: Profile, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle(f"armcap settings: {profile.name}")
        self.profile = profile
        form = QFormLayout(self)
        self.destinations = QLineEdit(", ".join(profile.vmc.destinations))
        self.destinations.setToolTip("host:port, several separated by commas")
        form.addRow("VMC goes to", self.destinations)
        self.receiver = QComboBox()
        for name, preset in PRESETS.items():
            self.receiver.addItem(preset.title, name)
        index = self.receiver.findData(profile.vmc.receiver if profile.vmc.receiver in PRESETS else "default")
        self.receiver.setCurrentIndex(max(index, 0))
        form.addRow("Receiver", self.receiver)
        self.smooth = QCheckBox("smooth the markers (One Euro filter)")
        self.smooth.setChecked(profile.smoothing.enabled)
        form.addRow("", self.smooth)
        self.min_cutoff = QDoubleSpinBox(decimals=2, minimum=0.05, maximum=20.0, singleStep=0.1)
        self.min_cutoff.setValue(profile.smoothing.min_cutoff)
        form.addRow("Cut-off at rest (Hz)", self.min_cutoff)
        self.beta = QDoubleSpinBox(decimals=3, minimum=0.0, maximum=5.0, singleStep=0.01)
        self.beta.setValue(profile.smoothing.beta)
        form.addRow("Speed response (beta)", self.beta)
        self.particles = QSpinBox(minimum=50, maximum=10000, singleStep=100)
        self.particles.setValue(profile.particles.particles)
        form.addRow("Particles per marker", self.particles)
        self.sigma = QDoubleSpinBox(decimals=1, minimum=1.0, maximum=200.0)
        self.sigma.setValue(profile.particles.sigma)
        form.addRow("Colour sigma (eq. 3)", self.sigma)
        cams = " + ".join(c.describe() for c in profile.cameras)
        form.addRow("Cameras", QLabel(f"{cams}  (change them in Calibrate…)"))
        self.error = QLabel("")
        self.error.setStyleSheet("color: #b00020")
        form.addRow(self.error)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def result_profile(self) -> Profile:
        """The edited profile.

        Raises:
            ArmcapError: a destination that does not parse.
        """
        dests = [d.strip() for d in self.destinations.text().split(",") if d.strip()]
        if not dests:
            raise ArmcapError("give at least one VMC destination, e.g. 127.0.0.1:39539")
        for d in dests:
            parse_destination(d)
        return replace(
            self.profile,
            vmc=VmcSettings(dests, str(self.receiver.currentData())),
            smoothing=SmoothingSettings(self.smooth.isChecked(), self.min_cutoff.value(), self.beta.value()),
            particles=ParticleSettings(self.particles.value(), self.sigma.value()),
        )

    def accept(self) -> None:
        try:
            self.result_profile()
        except ArmcapError as exc:
            self.error.setText(str(exc))
            return
        super().accept()
