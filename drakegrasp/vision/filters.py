"""Gaussian smoothing in numpy alone, equal to scipy.ndimage's to the last bit.

The fast vision path (:mod:`drakegrasp.vision.fast`) smooths the mask and the traced
edges exactly as the readable path does with ``scipy.ndimage.gaussian_filter`` and
``gaussian_filter1d``, but without importing scipy, whose import costs a command-line
process about 0.25 s. Equality to the last bit is by construction: the same kernel (a
sampled Gaussian of radius ``int(truncate * sigma + 0.5)``, normalized by its sum) and the
same order of floating-point operations as scipy's 1D correlation of a symmetric kernel,
``out = x[i] w[0]``, then ``out += (x[i - j] + x[i + j]) w[j]`` for j from the radius down
to 1; the tests compare the two on random data.

Boundary modes are scipy's: ``"reflect"`` (d c b a | a b c d), ``"wrap"`` (periodic) and
``"constant"`` (zeros beyond the ends).
"""

from __future__ import annotations

import numpy as np

#: Kernel half width in standard deviations (scipy's default ``truncate``).
TRUNCATE = 4.0
#: Boundary modes supported, with scipy's names.
MODES = ("reflect", "wrap", "constant")


def gaussian_radius(sigma: float, truncate: float = TRUNCATE) -> int:
    """The kernel's half width (samples) for a standard deviation of ``sigma`` samples."""
    return int(truncate * float(sigma) + 0.5)


def gaussian_weights(sigma: float, radius: int) -> np.ndarray:
    """The normalized sampled Gaussian, ``2 radius + 1`` weights, as scipy computes it."""
    offsets = np.arange(-radius, radius + 1)
    phi = np.exp(-0.5 / (sigma * sigma) * offsets ** 2)
    return phi / phi.sum()


def extension_indices(n: int, radius: int, mode: str) -> np.ndarray:
    """Indices into a line of ``n`` samples of its extension by ``radius`` on either side;
    -1 stands for a zero (``"constant"``)."""
    i = np.arange(-radius, n + radius)
    if mode == "wrap":
        return np.mod(i, n)
    if mode == "reflect":
        i = np.mod(i, 2 * n)
        return np.where(i < n, i, 2 * n - 1 - i)
    if mode == "constant":
        return np.where((i >= 0) & (i < n), i, -1)
    raise ValueError(f"mode must be one of {MODES}, got {mode!r}")


def correlate_symmetric(ext: np.ndarray, weights, radius: int, n: int) -> np.ndarray:
    """``n`` outputs of a symmetric correlation along the last axis of ``ext``, lines extended
    by ``radius`` samples on either side, in scipy's order of operations. ``weights[j]`` is
    the weight at offset j from the middle (j = 0 ... radius); each may be an array of n (one
    kernel per output sample)."""
    out = ext[..., radius:radius + n] * weights[0]
    pair = np.empty_like(out)
    for j in range(radius, 0, -1):
        np.add(ext[..., radius - j:radius - j + n], ext[..., radius + j:radius + j + n], out=pair)
        np.multiply(pair, weights[j], out=pair)
        out += pair
    return out


def gaussian_filter1d(x, sigma: float, mode: str = "reflect", truncate: float = TRUNCATE) -> np.ndarray:
    """scipy.ndimage.gaussian_filter1d(x, sigma, axis=0, mode=mode) of a float array."""
    lines = np.moveaxis(np.asarray(x, dtype=np.float64), 0, -1)
    radius = gaussian_radius(sigma, truncate)
    n = lines.shape[-1]
    idx = extension_indices(n, radius, mode)
    ext = lines[..., np.maximum(idx, 0)]
    if mode == "constant":
        ext[..., idx < 0] = 0.0
    out = correlate_symmetric(ext, gaussian_weights(sigma, radius)[radius:], radius, n)
    return np.moveaxis(out, -1, 0)


def gaussian_filter(image, sigma: float, mode: str = "reflect", truncate: float = TRUNCATE) -> np.ndarray:
    """scipy.ndimage.gaussian_filter(image, sigma, mode=mode) of a 2D float array: rows then
    columns, as scipy filters axis 0 first."""
    image = np.asarray(image, dtype=np.float64)
    if not sigma > 1e-15:  # scipy leaves such axes alone
        return image.copy()
    rows = gaussian_filter1d(image, sigma, mode, truncate)
    return gaussian_filter1d(rows.T, sigma, mode, truncate).T
