"""The particle filter bank: eq. 1 prediction, eqs. 4-5, systematic resampling."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.particle import ParticleBank


def test_estimate_is_the_weighted_mean() -> None:
    rng = np.random.default_rng(0)
    bank = ParticleBank(3, 50, (640, 480), rng=rng)
    bank.state[...] = rng.uniform(0, 400, bank.state.shape)
    like = rng.uniform(0, 1, (3, 50))
    bank.weigh(like)
    np.testing.assert_allclose(bank.weights.sum(axis=1), 1.0, rtol=1e-5)
    expected = (like[..., None] * bank.state[..., :2]).sum(axis=1) / like.sum(axis=1)[:, None]
    np.testing.assert_allclose(bank.estimate(), expected, rtol=1e-5)


def test_all_zero_likelihood_gives_uniform_weights() -> None:
    bank = ParticleBank(2, 10, (100, 100))
    like = np.zeros((2, 10))
    like[1, 3] = 2.0
    bank.weigh(like)
    np.testing.assert_allclose(bank.weights[0], 0.1)
    np.testing.assert_allclose(bank.weights[1], np.eye(10)[3])
    with pytest.raises(ValueError):
        bank.weigh(np.ones((3, 10)))


def test_systematic_resampling_preserves_the_distribution() -> None:
    k, n = 4, 1000
    bank = ParticleBank(k, n, (640, 480), rng=np.random.default_rng(1))
    # Three kinds of particle in contiguous blocks, with known total weights.
    kind = np.arange(n) * 3 // n
    bank.state[:, :, 0] = kind * 100 + 10.0
    bank.state[:, :, 1] = np.arange(k)[:, None] * 50 + 5.0
    target = np.array([[0.5, 0.3, 0.2], [0.1, 0.1, 0.8], [1 / 3, 1 / 3, 1 / 3], [0.0, 0.0, 1.0]])
    counts = np.array([np.sum(kind == c) for c in range(3)])
    bank.weigh(target[:, kind] / counts[kind])
    before = bank.estimate()
    bank.resample()
    for f in range(k):
        got = np.array([np.sum(bank.state[f, :, 0] == c * 100 + 10.0) for c in range(3)])
        # Systematic resampling: each count within 1 of n * weight.
        assert np.all(np.abs(got - n * target[f]) <= 1.0), (f, got)
        assert np.all(bank.state[f, :, 1] == f * 50 + 5.0)  # never mixes filters
    np.testing.assert_allclose(bank.estimate(), before, atol=0.2)
    np.testing.assert_allclose(bank.weights, 1.0 / n)


def test_systematic_resampling_copies_each_particle_floor_or_ceil_times() -> None:
    rng = np.random.default_rng(7)
    k, n = 3, 500
    bank = ParticleBank(k, n, (640, 480), rng=rng)
    bank.state[:, :, 0] = np.arange(n)
    like = rng.exponential(1.0, (k, n)) ** 3
    bank.weigh(like)
    expect = n * bank.weights.astype(np.float64)
    bank.resample()
    for f in range(k):
        copies = np.bincount(bank.state[f, :, 0].astype(int), minlength=n)
        assert copies.sum() == n
        assert np.all(copies >= np.floor(expect[f] - 1e-3)) and np.all(copies <= np.ceil(expect[f] + 1e-3))


def test_resample_only_selected_filters() -> None:
    bank = ParticleBank(2, 20, (100, 100), rng=np.random.default_rng(2))
    bank.state[:, :, 0] = np.arange(20)
    like = np.zeros((2, 20))
    like[:, 7] = 1.0
    bank.weigh(like)
    bank.resample(which=[True, False])
    assert np.all(bank.state[0, :, 0] == 7)
    np.testing.assert_array_equal(bank.state[1, :, 0], np.arange(20))


def test_predict_is_constant_velocity_plus_noise() -> None:
    bank = ParticleBank(2, 4000, (640, 480), pos_noise=0.0, vel_noise=0.0, rng=np.random.default_rng(3))
    bank.state[..., 0] = 100.0
    bank.state[..., 1] = 200.0
    bank.state[..., 2] = 3.0
    bank.state[..., 3] = -2.0
    bank.predict()
    np.testing.assert_allclose(bank.state[..., 0], 103.0)
    np.testing.assert_allclose(bank.state[..., 1], 198.0)
    assert np.all(bank.state[..., 2] == 3.0) and np.all(bank.state[..., 3] == -2.0)

    noisy = ParticleBank(2, 4000, (640, 480), pos_noise=4.0, vel_noise=2.0, rng=np.random.default_rng(4))
    noisy.state[..., :2] = 300.0
    start = noisy.state.copy()
    noisy.predict()
    step = noisy.state - start
    np.testing.assert_allclose(step.reshape(-1, 4).std(axis=0), [4, 4, 2, 2], rtol=0.05)
    np.testing.assert_allclose(step.reshape(-1, 4).mean(axis=0), 0, atol=0.15)
    # Two frames draw different noise.
    again = noisy.state.copy()
    noisy.predict()
    assert not np.allclose(noisy.state - again, step, atol=1e-3)


def test_particles_stay_inside_the_image() -> None:
    bank = ParticleBank(1, 500, (64, 48), pos_noise=30.0, rng=np.random.default_rng(5))
    bank.state[..., :2] = [1.0, 47.0]
    bank.state[..., 2:] = [-5.0, 5.0]
    for _ in range(3):
        bank.predict()
        x, y = bank.state[..., 0], bank.state[..., 1]
        assert x.min() >= 0 and x.max() < 64 and y.min() >= 0 and y.max() < 48
        assert np.all(x.astype(int) <= 63) and np.all(y.astype(int) <= 47)


def test_reseed_places_particles_in_a_disc_at_rest() -> None:
    bank = ParticleBank(3, 3000, (640, 480), rng=np.random.default_rng(6))
    bank.state[...] = 1.0
    bank.reseed([0, 2], [[100.0, 120.0], [300.0, 200.0]], [10.0, 5.0])
    for k, c, r in [(0, (100, 120), 10), (2, (300, 200), 5)]:
        d = np.hypot(bank.state[k, :, 0] - c[0], bank.state[k, :, 1] - c[1])
        assert d.max() <= r + 1e-3
        # Uniform in the disc: half the particles within r / sqrt(2).
        assert abs(np.mean(d < r / np.sqrt(2)) - 0.5) < 0.03
        np.testing.assert_allclose(bank.state[k, :, :2].mean(axis=0), c, atol=0.3)
        assert np.all(bank.state[k, :, 2:] == 0)
    assert np.all(bank.state[1] == 1.0)
    with pytest.raises(ValueError):
        bank.reseed([0], [[np.nan, 1.0]], 3.0)


def test_swap_exchanges_two_filters():
    import numpy as np
    from armcap.particle import ParticleBank

    bank = ParticleBank(3, 50, (640, 480), rng=np.random.default_rng(0))
    bank.reseed([0, 1, 2], np.array([[10.0, 10.0], [100.0, 200.0], [300.0, 50.0]]), 2.0)
    before = bank.state.copy()
    bank.swap(0, 2)
    np.testing.assert_array_equal(bank.state[0], before[2])
    np.testing.assert_array_equal(bank.state[2], before[0])
    np.testing.assert_array_equal(bank.state[1], before[1])
