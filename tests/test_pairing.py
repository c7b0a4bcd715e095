"""Pairing by capture time on time stamps given by hand: nearest within tolerance, unpaired, dropped."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.pairing import FramePairer


def frame(value: int = 0) -> np.ndarray:
    return np.full((2, 2, 3), value, np.uint8)


def test_pairer_pairs_nearest_within_half_a_period():
    pairer = FramePairer(tolerance=0.5 / 30, depth=10)
    period = 1 / 30
    for i in range(10):  # camera 1 lags by a quarter period: every frame pairs
        pairer.push(0, i * period, frame(i))
        pairer.push(1, i * period + period / 4, frame(i))
    pairs = [pairer.pop() for _ in range(10)]
    assert pairer.pop() is None
    assert [int(p.images[0][0, 0, 0]) for p in pairs] == list(range(10))
    assert all(int(p.images[1][0, 0, 0]) == int(p.images[0][0, 0, 0]) for p in pairs)
    assert all(p.skew == pytest.approx(period / 4) for p in pairs)
    assert [(c.frames, c.paired, c.unpaired, c.dropped) for c in pairer.counts] == [(10, 10, 0, 0)] * 2


def test_pairer_counts_frames_without_partner_as_unpaired():
    period = 1 / 30
    pairer = FramePairer(tolerance=0.5 * period, depth=100)
    for i in range(30):  # camera 0 at 30 fps, camera 1 at 15 fps: every other frame of 0 has no partner
        pairer.push(0, i * period, frame(i))
        if i % 2 == 0:
            pairer.push(1, i * period + 0.002, frame(i))
    made = []
    while (pair := pairer.pop()) is not None:
        made.append(pair)
    assert len(made) == 15
    assert all(int(p.images[0][0, 0, 0]) % 2 == 0 for p in made)
    # frame 29 of camera 0 may still pair with a later frame of camera 1: it waits
    assert pairer.counts[0].unpaired == 14 and len(pairer.pending[0]) == 1
    assert pairer.counts[1].unpaired == 0


def test_pairer_takes_the_nearer_of_two_candidates():
    pairer = FramePairer(tolerance=0.02)
    pairer.push(0, 1.000, frame(1))
    pairer.push(0, 1.015, frame(2))  # both within 0.02 of the partner below; this one is nearer
    pairer.push(1, 1.012, frame(9))
    pair = pairer.pop()
    assert int(pair.images[0][0, 0, 0]) == 2
    assert pairer.counts[0].unpaired == 1


def test_pairer_counts_overwritten_pairs_as_dropped():
    pairer = FramePairer(tolerance=0.01, depth=2)
    for i in range(5):
        pairer.push(0, i * 0.1, frame(i))
        pairer.push(1, i * 0.1, frame(i))
    assert [c.dropped for c in pairer.counts] == [3, 3]
    assert [c.paired for c in pairer.counts] == [2, 2]
    assert [pairer.pop().index, pairer.pop().index] == [3, 4]


def test_pairer_bounds_the_backlog_of_a_lone_camera():
    pairer = FramePairer(tolerance=0.01, backlog=4)
    for i in range(10):
        pairer.push(0, i * 0.1, frame(i))
    assert pairer.counts[0].unpaired == 6 and len(pairer.pending[0]) == 4
    with pytest.raises(ValueError, match="increase"):
        pairer.push(0, 0.0, frame())


def test_pairer_rejects_bad_settings():
    with pytest.raises(ValueError):
        FramePairer(tolerance=0.0)
    with pytest.raises(ValueError):
        FramePairer(tolerance=0.1, depth=0)
