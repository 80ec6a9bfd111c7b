"""Quality checks of single hammer hits: double impacts and overloaded channels.

A hit that fails a check is *rejected*: :func:`modalid.frf.estimate_frf` leaves it out
of the average and reports it as a :class:`HitRejection` (file, hit and reason), never
averaging it in silently.

- **Double hit**: the hammer bounced and struck again: ``|force|`` has a second peak
  whose prominence exceeds ``double_hit_level`` times the peak force
  (:func:`find_double_hit`).
- **Clipping / overload**: a channel reached the full-scale range of its amplifier or
  ADC. With the range known (``Hit.force_range`` / ``Hit.response_range``) any sample at
  or above ``clip_fraction * range`` is an overload. Without it, a run of at least
  ``min_flat_samples`` consecutive samples sitting at the channel's extreme value is the
  signature of a clipped (flat-topped) record; an unclipped analogue signal sampled by a
  fine ADC does not repeat its extreme value.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .prominence import prominent_peaks
from .records import Hit

__all__ = ["HitRejection", "QualitySettings", "check_hit", "find_clipping", "find_double_hit"]


@dataclass(frozen=True)
class QualitySettings:
    """Thresholds of the hit checks.

    Attributes
    ----------
    double_hit_level : float
        A second excursion above this fraction of the peak force is a double hit.
    clip_fraction : float
        Fraction of the full-scale range at which a sample counts as overloaded.
    min_flat_samples : int
        Samples at the extreme absolute value that reveal clipping (range unknown).
    """

    double_hit_level: float = 0.1
    clip_fraction: float = 0.999
    min_flat_samples: int = 8

    def __post_init__(self) -> None:
        for name in ("double_hit_level", "clip_fraction"):
            v = getattr(self, name)
            if not 0.0 < v <= 1.0:
                raise ValueError(f"{name} must lie in (0, 1], not {v}")
        if self.min_flat_samples < 2:
            raise ValueError(f"min_flat_samples must be at least 2, not {self.min_flat_samples}")


class HitRejection(NamedTuple):
    """A hit left out of the FRF average, and why."""

    source: str
    point_id: str
    excitation_id: str
    hit_id: str
    reason: str

    def __str__(self) -> str:
        return (f"{self.source}: hit {self.hit_id!r} at {self.point_id} / "
                f"{self.excitation_id} rejected: {self.reason}")


def find_double_hit(force: np.ndarray, fs: float, *,
                    settings: QualitySettings = QualitySettings()) -> str | None:
    """Describe a second impact in ``force``, or return None.

    A second impact is any peak of ``|force|`` other than the main one whose
    *prominence* (height above the higher of the two valleys separating it from the main
    peak) is at least ``double_hit_level`` times the peak
    force. Prominence catches a rebound that merges with the first pulse (the force dips
    and rises again) as well as a separate later or earlier impact, while noise and the
    smooth flanks of a single pulse have no such peak.

    Parameters
    ----------
    force : ndarray, shape (n_samples,)
        Hammer force [N].
    fs : float
        Sampling rate [Hz].
    settings : QualitySettings
        Thresholds.

    Returns
    -------
    str or None
        E.g. ``"double hit: second impact 4.1 ms after the main one, at 38 % of its peak
        force"``.
    """
    f = np.asarray(force, dtype=float)
    a = np.abs(f - np.median(f))
    main = int(np.argmax(a))
    peak = a[main]
    if peak == 0:
        return None
    idx, _ = prominent_peaks(np.r_[0.0, a, 0.0], settings.double_hit_level * peak)
    idx = idx - 1
    others = idx[idx != main]
    if others.size == 0:
        return None
    k = int(others[np.argmax(a[others])])
    dt_ms = (k - main) / fs * 1e3
    when = f"{dt_ms:.1f} ms after" if dt_ms > 0 else f"{-dt_ms:.1f} ms before"
    return (f"double hit: second impact {when} the main one, at "
            f"{100 * a[k] / peak:.0f} % of its peak force")


def find_clipping(x: np.ndarray, *, full_range: float | None, name: str,
                  settings: QualitySettings = QualitySettings()) -> str | None:
    """Describe an overload of channel ``x``, or return None.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        One channel.
    full_range : float or None
        Full-scale range of the channel (same unit as ``x``), None if unknown.
    name : str
        Channel name for the message.
    settings : QualitySettings
        Thresholds.
    """
    a = np.abs(np.asarray(x, dtype=float))
    if full_range is not None:
        over = np.flatnonzero(a >= settings.clip_fraction * full_range)
        if over.size:
            return (f"overload: channel {name!r} reaches the full-scale range {full_range:g} "
                    f"at {over.size} sample(s), first at sample {int(over[0])}")
        return None
    top = a.max()
    if top == 0:
        return None
    # ADC rail: integer codes of size lsb saturate at 2^(bits-1) (or one code less)
    steps = np.diff(np.unique(np.asarray(x, dtype=float)))
    lsb = float(steps.min()) if steps.size else 0.0
    if lsb > 0:
        codes = top / lsb
        bits = int(np.round(np.log2(codes)))
        near_rail = np.flatnonzero(a >= top - 1.01 * lsb)
        if bits >= 7 and abs(codes - 2.0**bits) <= 1.0 and near_rail.size >= 2:
            return (f"clipping: channel {name!r} sits at the rail of a {bits + 1}-bit ADC "
                    f"({top:g}) at {near_rail.size} samples, first at sample "
                    f"{int(near_rail[0])}")
    at_top = np.flatnonzero(a >= top * (1.0 - 1e-9))
    if at_top.size >= settings.min_flat_samples:
        return (f"clipping: channel {name!r} sits at its extreme value {top:g} at "
                f"{at_top.size} samples, first at sample {int(at_top[0])}")
    return None


def check_hit(hit: Hit, *, channel_names: tuple[str, ...] | None = None,
              settings: QualitySettings = QualitySettings()) -> list[str]:
    """Run every check on one hit; return the reasons to reject it (empty if it is good).

    Parameters
    ----------
    hit : Hit
        The hit.
    channel_names : tuple of str, optional
        Names of the response channels for the messages (default ``r0, r1, ...``).
    settings : QualitySettings
        Thresholds.
    """
    names = channel_names or tuple(f"r{i}" for i in range(hit.n_channels))
    reasons = []
    dh = find_double_hit(hit.force, hit.fs, settings=settings)
    if dh:
        reasons.append(dh)
    c = find_clipping(hit.force, full_range=hit.force_range, name="force", settings=settings)
    if c:
        reasons.append(c)
    for name, r in zip(names, hit.response, strict=True):
        c = find_clipping(r, full_range=hit.response_range, name=name, settings=settings)
        if c:
            reasons.append(c)
    return reasons
