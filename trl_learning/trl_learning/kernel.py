"""The revisit kernel of Tendency RL (paper Eq. 1 and 2) and the detector that uses it.

k(x, y) = exp(-sum_j min(max((x_j - y_j)^2 - delta, 0), 1) / sigma)          (Eq. 1)
rho(s_now) = max_{1 <= i <= d} k(s_now, s_i) over the d most recent frames    (Eq. 2)

Observation normalisation (the paper is silent; our choice): the kernel sees `normalise(obs)`, the observation
flattened to float64 with uint8 images divided by 255, so every pixel of an 8-bit image lies in [0, 1] and one
pixel can add at most 1 to the sum (the min(., 1) clip bounds it anyway). Float observations (depth in metres,
state vectors) are used as they are. Eq. 1 is also the J of the keyframe scheme (Eq. 5).
"""
import numpy as np


def normalise(obs) -> np.ndarray:
    """The vector the kernel compares: flat float64, uint8 scaled to [0, 1]."""
    arr = np.asarray(obs)
    flat = arr.astype(np.float64).ravel()
    return flat / 255.0 if arr.dtype == np.uint8 else flat


def kernel(x, y, sigma: float = 1.0, delta: float = 0.0) -> float:
    """Eq. 1 for two normalised vectors of equal length."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.shape != y.shape:
        raise ValueError(f'kernel: vectors of different shapes {x.shape} and {y.shape}')
    return float(np.exp(-np.sum(np.minimum(np.maximum((x - y) ** 2 - delta, 0.0), 1.0)) / sigma))


def kernel_matrix(xs, ys, sigma: float = 1.0, delta: float = 0.0) -> np.ndarray:
    """k(x_a, y_b) for every pair: rows are xs, columns ys (each a 2-D array of normalised vectors)."""
    xs, ys = np.atleast_2d(np.asarray(xs, dtype=np.float64)), np.atleast_2d(np.asarray(ys, dtype=np.float64))
    if xs.shape[1] != ys.shape[1]:
        raise ValueError(f'kernel_matrix: vectors of length {xs.shape[1]} and {ys.shape[1]}')
    sq = (xs[:, None, :] - ys[None, :, :]) ** 2
    return np.exp(-np.minimum(np.maximum(sq - delta, 0.0), 1.0).sum(axis=2) / sigma)


class RevisitDetector:
    """rho over the d most recent frames (Eq. 2); a state with rho > threshold is a revisit.

    The frame being judged is compared with the d frames *before* it, then joins the window. Call `reset()` at
    the start of every episode: revisits are counted within an episode.

    Speed (the hybrid reward judges every step): the window is a ring buffer, not a stack rebuilt per frame, and
    where Eq. 1's clip cannot bite (delta = 0 and every value of the window and the frame within one interval of
    width 1, so each (x_j - y_j)^2 <= 1: images scaled to [0, 1], one-hot codes) the sum is the squared distance,
    |x|^2 + |y|^2 - 2 x.y, one matrix-vector product against the window (equal to kernel_matrix's up to
    rounding, ~1e-12). Elsewhere rho is kernel_matrix's, as written.
    """

    def __init__(self, window: int, sigma: float = 1.0, delta: float = 0.0, threshold: float = 0.9):
        if window < 1:
            raise ValueError(f'RevisitDetector: window d must be >= 1, got {window}')
        self.window, self.sigma, self.delta, self.threshold = window, sigma, delta, threshold
        self._shape = None
        self._buffer = self._norms = None  # (window, n) frames and their squared norms, allocated at the first
        self.reset()

    def reset(self) -> None:
        self._count = self._next = 0
        self._low, self._high = np.inf, -np.inf  # the window's value range since the last reset (a bound)

    def rho(self, vec: np.ndarray) -> float:
        """Eq. 2 against the current window (0 when the window is empty)."""
        if not self._count:
            return 0.0
        frames = self._buffer[:self._count]
        if vec.size and self.delta == 0.0 and max(self._high, vec.max()) - min(self._low, vec.min()) <= 1.0:
            distance = self._norms[:self._count] + float(vec @ vec) - 2.0 * (frames @ vec)
            return float(np.exp(-max(float(distance.min()), 0.0) / self.sigma))
        return float(kernel_matrix(vec[None, :], frames, self.sigma, self.delta).max())

    def observe(self, obs) -> bool:
        """Judge one frame, then remember it. Returns True iff the frame is a revisit."""
        vec = normalise(obs)
        if self._shape is None:
            self._shape = vec.shape
            self._buffer = np.empty((self.window, vec.size))
            self._norms = np.empty(self.window)
        elif vec.shape != self._shape:
            raise ValueError(f'RevisitDetector: observation of {vec.size} values, window holds {self._shape[0]}')
        revisited = self.rho(vec) > self.threshold
        self._buffer[self._next], self._norms[self._next] = vec, float(vec @ vec)
        self._next = (self._next + 1) % self.window
        self._count = min(self._count + 1, self.window)
        if vec.size:
            self._low, self._high = min(self._low, float(vec.min())), max(self._high, float(vec.max()))
        return revisited
