"""A bank of particle filters, vectorised over filters and particles (sec. 3.2).

``K`` filters (cameras x markers) of ``N`` particles each. A particle's
state is ``s = (x, y, vx, vy)`` in pixel coordinates (origin at the
top-left pixel's corner). One frame is:

1. :meth:`ParticleBank.predict` -- constant velocity plus noise, eq. 1;
2. (the caller) the likelihood of each particle, eqs. 2-3;
3. :meth:`ParticleBank.weigh` -- normalised weights, eq. 4;
4. :meth:`ParticleBank.estimate` -- the weighted mean position, eq. 5;
5. :meth:`ParticleBank.resample` -- systematic resampling.

Speed: the noise of eq. 1 is read from a pool of standard normal numbers
drawn once, at a random offset each frame (drawing 4 K N fresh normals
costs about as much as the rest of a frame); resampling is one
``np.bincount`` and one ``np.cumsum`` of copy counts over all filters.
"""

from __future__ import annotations

import cv2
import numpy as np
import numpy.typing as npt

from .types import FloatArray

F32 = npt.NDArray[np.float32]

#: The noise pool holds this many frames' worth of normal numbers.
POOL_FRAMES = 16


class ParticleBank:
    """``K`` particle filters of ``N`` particles over an image of a given size.

    Args:
        n_filters: K.
        n_particles: N.
        size: ``(w, h)`` of the image, or ``(K, 2)`` one per filter;
            particles are kept inside it.
        pos_noise: standard deviation of the position noise of eq. 1, px.
        vel_noise: standard deviation of the velocity noise, px/frame.
        rng: the random generator (seeds the noise pool).

    Raises:
        ValueError: on non-positive sizes or negative noise.

    Attributes:
        state: ``(K, N, 4) float32`` particles ``(x, y, vx, vy)`` (a view).
        weights: ``(K, N) float32`` normalised weights (eq. 4).
        sizes: ``(K, 2) int`` image ``(w, h)`` of each filter.
    """

    def __init__(
        self,
        n_filters: int,
        n_particles: int,
        size: tuple[int, int] | npt.ArrayLike,
        pos_noise: float = 4.0,
        vel_noise: float = 2.0,
        rng: np.random.Generator | None = None,
    ) -> None:
        sizes = np.broadcast_to(np.asarray(size, dtype=np.int64).reshape(-1, 2), (max(int(n_filters), 1), 2))
        if n_filters < 1 or n_particles < 1 or sizes.min() < 1:
            raise ValueError(f"need filters, particles and sizes >= 1, got {n_filters}, {n_particles}, {size}")
        if pos_noise < 0 or vel_noise < 0:
            raise ValueError("noise must not be negative")
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.n_filters, self.n_particles = int(n_filters), int(n_particles)
        self.sizes = sizes.copy()
        k, n = self.n_filters, self.n_particles
        # Stored component-major, (4, K, N): x, y, vx, vy each contiguous.
        self._soa: F32 = np.zeros((4, k, n), np.float32)
        self._spare: F32 = np.zeros((4, k * n), np.float32)
        self.weights: F32 = np.full((k, n), 1.0 / n, np.float32)
        self._hi = (self.sizes.astype(np.float32) * np.float32(1 - 1e-6)).T[:, :, None]  # (2, K, 1)
        scale = np.array([pos_noise, pos_noise, vel_noise, vel_noise], np.float32)[:, None]
        self._pool: F32 = self.rng.standard_normal((4, POOL_FRAMES * k * n), dtype=np.float32) * scale
        self._row_start = (np.arange(k) * n)[:, None]
        self._grid_counts = np.arange(1, n + 1)  # one copy of each particle

    @property
    def state(self) -> F32:
        """``(K, N, 4) float32`` view of the particles ``(x, y, vx, vy)`` (writable)."""
        return self._soa.transpose(1, 2, 0)

    @property
    def xy(self) -> F32:
        """``(2, K, N) float32`` view: particle x and y, each contiguous."""
        return self._soa[:2]

    @property
    def velocity(self) -> F32:
        """``(2, K, N) float32`` view: particle vx and vy, each contiguous."""
        return self._soa[2:]

    @property
    def positions(self) -> F32:
        """``(K, N, 2) float32`` view of the particle positions."""
        return self.state[..., :2]

    def swap(self, a: int, b: int) -> None:
        """Exchange the particles and weights of filters ``a`` and ``b``."""
        self._soa[:, [a, b]] = self._soa[:, [b, a]]
        self.weights[[a, b]] = self.weights[[b, a]]

    def reseed(
        self,
        k_indices: npt.ArrayLike,
        centres: npt.ArrayLike,
        spread: npt.ArrayLike,
        rng: np.random.Generator | None = None,
    ) -> None:
        """Place the particles of some filters uniformly in discs, at rest.

        Used to start tracking (sec. 3.2: particles in the regions of sec.
        3.1) and to recover (sec. 3.3).

        Args:
            k_indices: ``(m,) int`` filters to reseed.
            centres: ``(m, 2) float`` disc centres.
            spread: ``(m,)`` or scalar disc radius, px.
            rng: the generator to use (default: the bank's).

        Raises:
            ValueError: on mismatched shapes or non-finite centres.
        """
        ks = np.atleast_1d(np.asarray(k_indices, dtype=np.intp))
        c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
        r = np.broadcast_to(np.asarray(spread, dtype=np.float64), ks.shape)
        if c.shape[0] != ks.shape[0] or not np.all(np.isfinite(c)):
            raise ValueError(f"need {ks.shape[0]} finite centres, got {c.shape}")
        n, rng = self.n_particles, rng or self.rng
        rad = r[:, None] * np.sqrt(rng.random((ks.size, n)))
        ang = rng.random((ks.size, n)) * (2 * np.pi)
        self.state[ks, :, 0] = c[:, :1] + rad * np.cos(ang)
        self.state[ks, :, 1] = c[:, 1:] + rad * np.sin(ang)
        self.state[ks, :, 2:] = 0.0
        self.weights[ks] = 1.0 / n
        self.clip()

    def clip(self) -> None:
        """Keep every particle inside the image: ``0 <= x < w``, ``0 <= y < h``."""
        pos = self._soa[:2]
        np.maximum(pos, 0.0, out=pos)
        np.minimum(pos, self._hi, out=pos)

    def predict(self, rng: np.random.Generator | None = None) -> None:
        """Move every particle by eq. 1: constant velocity plus noise, then clip.

        ``x_t = x + vx + n_x``, ``vx_t = vx + n_vx`` (likewise y).

        Args:
            rng: the generator choosing the noise (default: the bank's).
        """
        k, n = self.n_filters, self.n_particles
        off = int((rng or self.rng).integers(0, self._pool.shape[1] - k * n + 1))
        self._soa[:2] += self._soa[2:]
        self._soa += self._pool[:, off : off + k * n].reshape(4, k, n)
        self.clip()

    def weigh(self, likelihood: npt.ArrayLike, ks: npt.ArrayLike | None = None) -> None:
        """Set the normalised weights of eq. 4 from unnormalised likelihoods.

        Args:
            likelihood: ``(K, N)`` (or ``(len(ks), N)``) non-negative,
                proportional (per filter) to eq. 3. A filter whose
                likelihoods are all zero gets uniform weights.
            ks: the filters the rows are for (default all).

        Raises:
            ValueError: on a wrong shape.
        """
        w = np.asarray(likelihood, dtype=np.float32)
        rows = self.n_filters if ks is None else np.asarray(ks).size
        if w.shape != (rows, self.n_particles):
            raise ValueError(f"likelihood must have shape {(rows, self.n_particles)}, got {w.shape}")
        total = w.sum(axis=1, keepdims=True)
        empty = total[:, 0] <= 0
        out = np.divide(w, np.where(empty[:, None], np.float32(1.0), total))
        out[empty] = 1.0 / self.n_particles
        if ks is None:
            self.weights[...] = out
        else:
            self.weights[np.asarray(ks)] = out

    def estimate(self) -> FloatArray:
        """Return eq. 5: the weighted mean position of each filter, ``(K, 2)``."""
        return np.einsum("kn,ckn->kc", self.weights, self._soa[:2]).astype(np.float64)

    def resample(self, which: npt.ArrayLike | None = None, rng: np.random.Generator | None = None) -> None:
        """Systematic resampling by the weights (sec. 3.2), all filters at once.

        The weights are reset to uniform. ``state`` is updated in place, so
        views of it stay valid.

        Args:
            which: ``(K,) bool`` filters to resample (default all); the
                others keep their particles.
            rng: the generator to use (default: the bank's).
        """
        k, n = self.n_filters, self.n_particles
        # Needles u_j = (j + r) / n; particle i gets the needles in
        # [C_{i-1}, C_i), i.e. ceil(n C_i - r) - ceil(n C_{i-1} - r) copies.
        # Row-wise cumulative sums from one integral image (faster than np.cumsum).
        integral = cv2.integral(self.weights, sdepth=cv2.CV_64F)
        cum = integral[1:, 1:] - integral[:-1, 1:]
        cum *= n / cum[:, -1:]
        cum -= (rng or self.rng).random(k)[:, None]
        upto = np.ceil(cum).astype(np.intp)
        np.clip(upto, 0, n, out=upto)
        upto[:, -1] = n  # exactly n per filter despite rounding
        if which is not None:
            keep = ~np.asarray(which, dtype=bool)
            upto[keep] = self._grid_counts
        # Needle j (over all filters) takes the particle whose copies end after
        # it: the number of copy ends <= j, one bincount and one cumsum.
        upto += self._row_start
        idx = np.cumsum(np.bincount(upto.ravel(), minlength=k * n + 1)[: k * n])
        np.take(self._soa.reshape(4, k * n), idx, axis=1, out=self._spare, mode="clip")  # in range; clip skips the check
        np.copyto(self._soa.reshape(4, k * n), self._spare)  # in place: views stay valid
        self.weights.fill(1.0 / n)
