"""Sampling stochastic clearances (the polishing paper's Eq. (28)): truncated normals, seeded.

Sample ``i`` of a run with seed ``s`` draws from its own stream,
``numpy.random.default_rng(SeedSequence(s).spawn(n)[i])`` (built directly as
``SeedSequence(s, spawn_key=(i,))``, the same stream for any n): a sample's values depend on
(seed, index) alone, never on how the samples are spread over workers. Within a sample, bearing
k's radial and axial clearances have streams of their own, children (k, 0) and (k, 1) of the
sample's (:func:`sample_bearings`): a bearing's draws do not change when another bearing gets
or loses a statistical description.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..topology.schema_clearance import ClearanceDistribution

__all__ = ["sample_rng", "sample_truncated_normal", "sample_clearance", "sample_bearings",
           "sample_robot_clearances", "stochastic_bearings", "is_stochastic"]


def sample_rng(seed: int, index: int, *sub: int) -> np.random.Generator:
    """The generator of sample ``index``: child ``index`` of ``SeedSequence(seed).spawn``
    (with ``sub``, that child's descendant ``sub``, e.g. (bearing, 0))."""
    key = (int(index),) + tuple(int(k) for k in sub)
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def sample_truncated_normal(rng: np.random.Generator, mean: float, std: float, lo: float,
                            hi: float) -> float:
    """One draw of N(mean, std²) restricted to [lo, hi] (inverse CDF, one uniform draw)."""
    if std <= 0.0 or lo == hi:
        return float(min(max(mean, lo), hi))
    from scipy.special import ndtr, ndtri

    a, b = ndtr((lo - mean) / std), ndtr((hi - mean) / std)
    u = rng.random()
    return float(min(max(mean + std * ndtri(a + u * (b - a)), lo), hi))


def sample_clearance(rng: np.random.Generator, value) -> float:
    """A clearance value (m): fixed values pass through, distributions are sampled."""
    if isinstance(value, ClearanceDistribution):
        lo, hi = value.truncation if value.truncation is not None else (value.mean, value.mean)
        return sample_truncated_normal(rng, value.mean, value.std, lo, hi)
    return float(value)


def sample_bearings(bearings, seed: int, index: int) -> dict[str, dict[str, float]]:
    """Sample ``index``'s clearances (m) of ``bearings`` (a sequence of objects with ``key`` and
    ``spec.radial``, ``spec.axial``, as :func:`.robot_bearings.robot_bearings` lists them):
    ``{key: {"radial": m, "axial": m}}`` in the same order, fixed values passed through."""
    out = {}
    for k, b in enumerate(bearings):
        out[b.key] = {"radial": sample_clearance(sample_rng(seed, index, k, 0), b.spec.radial),
                      "axial": sample_clearance(sample_rng(seed, index, k, 1), b.spec.axial)}
    return out


def _bearings(robot) -> list:
    """The bearings with clearance of a Robot (from its file's text) or of a robot file."""
    from .robot_bearings import robot_bearings

    if isinstance(robot, (str, Path)):
        return robot_bearings(robot)
    text = getattr(robot, "text", "") or getattr(robot, "file", None)
    if not text:
        from ..errors import ModelError

        raise ModelError("the robot carries no robot-file text to read its bearings from",
                         expected="a robot loaded with pk.load_robot (file or text)",
                         got=type(robot).__name__)
    return robot_bearings(text)


def sample_robot_clearances(robot, seed: int, index: int) -> dict[str, dict[str, float]]:
    """Sample ``index``'s clearances of every bearing ``robot`` declares (a Robot or a robot
    file): ``{"limb.joint.axis": {"radial": m, "axial": m}}`` in file order, each drawn from the
    file's truncated normal (Eq. (28)) where it has one, its fixed value otherwise; the mapping
    ``pk.simulate(..., clearance=...)`` takes. Depends on (seed, index) alone."""
    return sample_bearings(_bearings(robot), _seed(seed), int(index))


def is_stochastic(bearing) -> bool:
    """Whether a bearing's radial or axial clearance is a distribution with std > 0."""
    return any(isinstance(v, ClearanceDistribution) and v.std > 0
               for v in (bearing.spec.radial, bearing.spec.axial))


def stochastic_bearings(robot) -> list[str]:
    """The bearings of ``robot`` whose radial or axial clearance is a distribution (std > 0)."""
    return [b.key for b in _bearings(robot) if is_stochastic(b)]


def _seed(seed) -> int:
    """A seed for numpy's SeedSequence: an integer >= 0 (ModelError otherwise)."""
    import numbers

    from ..errors import ModelError

    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ModelError("the Monte Carlo seed must be an integer >= 0", path="seed",
                         expected="an integer >= 0", got=repr(seed))
    return int(seed)
