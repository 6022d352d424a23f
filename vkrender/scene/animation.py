"""Keyframe animation as glTF 2.0 defines it (§3.11, Appendix C), in numpy.

A `Sampler` maps a time in seconds to a value from keyframes: ``STEP`` holds the previous
keyframe's value, ``LINEAR`` interpolates linearly (rotations, unit quaternions
``(x, y, z, w)``, by spherical linear interpolation along the shorter arc), ``CUBICSPLINE``
is the cubic Hermite spline through the keyframe values with the in- and out-tangents each
keyframe stores (scaled by the interval's length); a rotation it yields is normalised.
Before the first keyframe a sampler holds the first value, after the last the last value.

A `Channel` animates one property (``translation``, ``rotation``, ``scale`` or morph
``weights``) of one node; an `Animation` is the channels that play together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

Interpolation = Literal["STEP", "LINEAR", "CUBICSPLINE"]
Path = Literal["translation", "rotation", "scale", "weights"]
INTERPOLATIONS: tuple[Interpolation, ...] = ("STEP", "LINEAR", "CUBICSPLINE")
PATHS: tuple[Path, ...] = ("translation", "rotation", "scale", "weights")


@dataclass(frozen=True, eq=False)
class Sampler:
    """Keyframes ``times`` (K,) strictly increasing, finite, and ``values``: (K, C) for
    STEP and LINEAR, (K, 3, C) for CUBICSPLINE (in-tangent, value, out-tangent).
    ``rotation``: the values are quaternions (slerp, normalised results)."""

    times: NDArray[np.float64]
    values: NDArray[np.float64]
    interpolation: Interpolation = "LINEAR"
    rotation: bool = False

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=np.float64).reshape(-1)
        values = np.asarray(self.values, dtype=np.float64)
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"interpolation must be one of {', '.join(INTERPOLATIONS)}, "
                f"got {self.interpolation!r}"
            )
        if times.size == 0 or not np.all(np.isfinite(times)):
            raise ValueError("keyframe times must be one or more finite numbers")
        if times.size > 1 and not np.all(np.diff(times) > 0):
            raise ValueError("keyframe times must be strictly increasing")
        cubic = self.interpolation == "CUBICSPLINE"
        want = 3 if cubic else 2
        if values.ndim != want or values.shape[0] != times.size or (cubic and values.shape[1] != 3):
            shape = "(K, 3, C)" if cubic else "(K, C)"
            raise ValueError(
                f"{times.size} keyframes need values of shape {shape}, got {values.shape}"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError("keyframe values must be finite")
        if self.rotation and values.shape[-1] != 4:
            raise ValueError("rotation keyframes are quaternions (4 components)")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @property
    def duration(self) -> float:
        """The time of the last keyframe."""
        return float(self.times[-1])

    def sample(self, t: float) -> NDArray[np.float64]:
        """The value at time ``t`` seconds (clamped to the keyframes' span)."""
        if not math.isfinite(t):
            raise ValueError(f"time must be a finite number of seconds, got {t!r}")
        times = self.times
        cubic = self.interpolation == "CUBICSPLINE"
        keys = self.values[:, 1] if cubic else self.values
        if t <= times[0] or times.size == 1:
            return self._finish(keys[0].copy())
        if t >= times[-1]:
            return self._finish(keys[-1].copy())
        k = int(np.searchsorted(times, t, side="right")) - 1
        if self.interpolation == "STEP":
            return self._finish(keys[k].copy())
        dt = times[k + 1] - times[k]
        u = (t - times[k]) / dt
        if not cubic:
            if self.rotation:
                return slerp(keys[k], keys[k + 1], u)
            return (1.0 - u) * keys[k] + u * keys[k + 1]
        p0, m0 = self.values[k, 1], dt * self.values[k, 2]
        p1, m1 = self.values[k + 1, 1], dt * self.values[k + 1, 0]
        u2, u3 = u * u, u * u * u
        out = (
            (2 * u3 - 3 * u2 + 1) * p0
            + (u3 - 2 * u2 + u) * m0
            + (-2 * u3 + 3 * u2) * p1
            + (u3 - u2) * m1
        )
        return self._finish(out)

    def _finish(self, value: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.rotation:
            return value / max(float(np.linalg.norm(value)), 1e-300)
        return value


def slerp(a: ArrayLike, b: ArrayLike, u: float) -> NDArray[np.float64]:
    """Spherical linear interpolation of unit quaternions ``a`` → ``b`` at ``u`` ∈ [0, 1],
    along the shorter arc (``b`` negated when ``a · b < 0``); a unit quaternion."""
    qa = np.asarray(a, dtype=np.float64)
    qb = np.asarray(b, dtype=np.float64)
    qa = qa / np.linalg.norm(qa)
    qb = qb / np.linalg.norm(qb)
    d = float(np.dot(qa, qb))
    if d < 0.0:
        qb, d = -qb, -d
    if d > 1.0 - 1e-9:  # nearly equal: the chord is the arc
        out = (1.0 - u) * qa + u * qb
    else:
        theta = math.acos(min(d, 1.0))
        s = math.sin(theta)
        out = (math.sin((1.0 - u) * theta) / s) * qa + (math.sin(u * theta) / s) * qb
    return out / np.linalg.norm(out)


@dataclass(frozen=True)
class Channel:
    """``sampler`` drives property ``path`` of node ``node``."""

    node: int
    path: Path
    sampler: Sampler


@dataclass(frozen=True)
class Animation:
    """Channels played together; ``duration`` is their last keyframe's time."""

    name: str
    channels: tuple[Channel, ...]

    @property
    def duration(self) -> float:
        return max((c.sampler.duration for c in self.channels), default=0.0)

    def evaluate(self, t: float) -> dict[tuple[int, str], NDArray[np.float64]]:
        """Every channel's value at time ``t``, by (node, path)."""
        return {(c.node, c.path): c.sampler.sample(t) for c in self.channels}
