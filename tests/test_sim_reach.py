"""Two-link inverse kinematics of the simulated arm."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.sim.body import Performer
from armcap.sim.reach import ReachError, arm_points, mirror, reach


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reach_puts_the_hand_on_target(seed: int) -> None:
    rng = np.random.default_rng(seed)
    performer = Performer.random(rng, 0.04)
    shoulder = np.array([performer.shoulder_width / 2.0, 0.0, 0.0])
    for _ in range(50):
        direction = rng.normal(size=3)
        hand = shoulder + direction / np.linalg.norm(direction) * rng.uniform(0.1, 0.55)
        hint = rng.normal(size=3)
        state = reach(performer, hand, hint)
        elbow, got = arm_points(performer, state)
        np.testing.assert_allclose(got, hand, atol=1e-9)
        assert 0.0 <= state[3] <= 180.0  # the elbow bends one way only
        # the elbow leans toward the hint, off the shoulder->hand line
        n = (hand - shoulder) / np.linalg.norm(hand - shoulder)
        off = elbow - shoulder - ((elbow - shoulder) @ n) * n
        assert off @ (hint - (hint @ n) * n) > 0


def test_reach_vectorised_points_and_unwrap() -> None:
    performer = Performer()
    state = reach(performer, np.array([0.3, -0.2, 0.35]), np.array([1.0, -1.0, 0.0]))
    near = state + np.array([720.0, 0.0, -360.0, 0.0])
    unwrapped = reach(performer, np.array([0.3, -0.2, 0.35]), np.array([1.0, -1.0, 0.0]), near)
    np.testing.assert_allclose(unwrapped, near, atol=1e-9)
    elbows, hands = arm_points(performer, np.stack([state, unwrapped]))
    assert elbows.shape == hands.shape == (2, 3)
    np.testing.assert_allclose(hands[0], hands[1], atol=1e-9)
    np.testing.assert_allclose(mirror([0.1, 0.2, 0.3]), [-0.1, 0.2, 0.3])


def test_unreachable_targets() -> None:
    performer = Performer()
    with pytest.raises(ReachError, match="reaches"):
        reach(performer, np.array([0.19 + 0.6, 0.0, 0.0]), np.array([0.0, -1.0, 0.0]))
    with pytest.raises(ReachError, match="degenerate"):
        reach(performer, np.array([0.19, -0.3, 0.0]), np.array([0.0, -1.0, 0.0]))  # hint along the line
