"""What the engine shows the UI: a statistics copy stands alone, a snapshot starts with nothing tracked."""

from __future__ import annotations

import math

import numpy as np

from armcap.engine_status import EngineStats, Snapshot


def test_stats_copy_is_independent() -> None:
    stats = EngineStats(running=True, status="tracking", frames=12, destinations=["127.0.0.1:39539"])
    copy = stats.copy()
    assert copy == stats and copy is not stats
    stats.frames += 1
    stats.destinations.append("127.0.0.1:39540")
    assert copy.frames == 12 and copy.destinations == ["127.0.0.1:39539"]


def test_defaults() -> None:
    stats = EngineStats()
    assert not stats.running and stats.status == "stopped" and stats.error is None
    assert math.isnan(stats.latency_ms) and math.isnan(stats.latency_p99_ms) and stats.destinations == []
    assert EngineStats().destinations is not stats.destinations
    snap = Snapshot(1, 0, 0, 0.0, [np.zeros((2, 2, 3), np.uint8)])
    assert snap.state is None and snap.result is None and snap.particles is None
