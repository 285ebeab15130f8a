"""Camera sensor: a smooth deterministic background and Gaussian noise quantised to 8 bits."""
from __future__ import annotations

import numpy as np

from ._body import BACKGROUND_BGR, PLAIN_BACKGROUND_BGR


def background_image(width: int, height: int, *, seed: int = 0, textured: bool = True) -> np.ndarray:
    """A smooth, low-saturation, deterministic background, float BGR (height, width, 3).

    The texture is a sum of a few long-wavelength plane waves (grey, with a
    faint colour tint), a floor band slightly darker than the wall.
    """
    if not textured:
        return np.broadcast_to(np.asarray(PLAIN_BACKGROUND_BGR), (height, width, 3)).astype(np.float64)
    rng = np.random.default_rng([int(seed), 7])
    x = np.arange(width, dtype=np.float64)[None, :] / height
    y = np.arange(height, dtype=np.float64)[:, None] / height
    grey = np.zeros((height, width))
    tint = np.zeros((height, width, 3))
    for _ in range(6):
        k = rng.uniform(1.5, 6.0) * 2 * np.pi
        a = rng.uniform(0, 2 * np.pi)
        wave = np.cos(k * (np.cos(a) * x + np.sin(a) * y) + rng.uniform(0, 2 * np.pi))
        grey += rng.uniform(3.0, 7.0) * wave
        tint += rng.uniform(-1.5, 1.5, size=3) * wave[..., None]
    floor = 1.0 / (1.0 + np.exp(-(y - 0.82) * 40.0))
    img = np.asarray(BACKGROUND_BGR)[None, None, :] + grey[..., None] + tint - 14.0 * floor[..., None]
    return np.clip(img, 0, 255)


_NOISE_LEVELS = 1 << 16
_NOISE_TABLE: list[np.ndarray] = []


def _normal_table() -> np.ndarray:
    """Standard normal quantiles at ``(k + 0.5) / 65536``: one uint16 draw -> one Gaussian sample.

    A table lookup is cheaper than ``Generator.standard_normal`` per sample; the
    tails are cut at 4.3 sigma, far beyond what 8-bit noise can show.
    """
    if not _NOISE_TABLE:
        from statistics import NormalDist

        inv = NormalDist().inv_cdf
        _NOISE_TABLE.append(np.array([inv((k + 0.5) / _NOISE_LEVELS) for k in range(_NOISE_LEVELS)], np.float32))
    return _NOISE_TABLE[0]


def _add_noise(image: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Add Gaussian noise of ``sigma`` levels (in place, float32) and quantise to uint8 (round half up)."""
    if sigma > 0:
        noise = np.take(_normal_table(), rng.integers(0, _NOISE_LEVELS, size=image.shape, dtype=np.uint16))
        noise *= np.float32(sigma)
        image += noise
    np.clip(image, 0.0, 255.0, out=image)
    image += np.float32(0.5)
    return image.astype(np.uint8)
