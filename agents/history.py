"""A short observation history for residual policies: the last frames, stacked.

One observation carries the state of one instant; the plant's loop gain (beta, the
piston's friction, whether it sits at a stop) shows only in how the state *responds* to the
command over a few milliseconds.  :class:`History` keeps, per environment of a batch, the
feature vectors of the last ``(frames - 1) * stride + 1`` agent steps and returns the
``frames`` of them that are ``stride`` agent steps apart, newest first::

    stacked(t) = [x(t), x(t - stride), ..., x(t - (frames - 1) stride)]     (B, frames * n)

At an episode start (``reset``) every slot is filled with the first observation, so the
network never sees a jump from zeros.  ``frames = 1`` is the memoryless policy (the stacked
vector is the observation itself).

The same class runs in training (:func:`agents.train`'s VecEnv wrapper, masked resets of the
finished sub-envs) and in inference (:class:`agents.policy.LoadedPolicy` holds one and
updates it at every :meth:`~agents.policy.LoadedPolicy.predict`), so the two cannot drift
apart.  Numpy only.
"""

from __future__ import annotations

import numpy as np

from pneumatic_env.exceptions import ConfigError

__all__ = ["History", "check_history"]


def check_history(frames: object, stride: object) -> tuple[int, int]:
    """Validate (frames, stride): integers, frames in [1, 64], stride in [1, 100]."""
    for name, val, hi in (("history frames", frames, 64), ("history stride", stride, 100)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer) or not 1 <= int(val) <= hi:
            raise ConfigError(f"{name}={val!r}: must be an integer in [1, {hi}]")
    return int(frames), int(stride)


class History:
    """Stacked recent feature vectors of a batch (see the module docstring).

    ``n_envs`` batch size, ``n_features`` length of one feature vector, ``frames`` how many
    are stacked, ``stride`` [agent steps] their spacing.
    """

    def __init__(self, n_envs: int, n_features: int, frames: int = 1, stride: int = 1) -> None:
        self.frames, self.stride = check_history(frames, stride)
        self.n_envs, self.n_features = int(n_envs), int(n_features)
        self.depth = (self.frames - 1) * self.stride + 1
        self._buf = np.zeros((self.n_envs, self.depth, self.n_features))
        self._pos = 0  # slot of the newest frame (a ring over the depth axis)
        self._taps = np.arange(self.frames) * self.stride

    @property
    def width(self) -> int:
        """Length of a stacked vector: frames * n_features."""
        return self.frames * self.n_features

    def _check(self, x: np.ndarray) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64)
        if arr.shape != (self.n_envs, self.n_features):
            raise ConfigError(f"history: features of shape {arr.shape}, expected ({self.n_envs}, {self.n_features})")
        return arr

    def reset(self, x: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """Fill every slot of the envs in ``mask`` (default all) with ``x``; return the stack."""
        arr = self._check(x)
        if mask is None:
            self._buf[:] = arr[:, None, :]
        else:
            m = np.asarray(mask, dtype=bool)
            self._buf[m] = arr[m][:, None, :]
        return self.stacked()

    def push(self, x: np.ndarray) -> np.ndarray:
        """Append the newest features ``x`` (n_envs, n_features); return the stack."""
        arr = self._check(x)
        self._pos = (self._pos + 1) % self.depth
        self._buf[:, self._pos] = arr
        return self.stacked()

    def stacked(self) -> np.ndarray:
        """The (n_envs, frames * n_features) stack, newest frame first."""
        idx = (self._pos - self._taps) % self.depth
        return self._buf[:, idx].reshape(self.n_envs, self.width)
