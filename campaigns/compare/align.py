"""Deviation between two flown tracks, aligned by time and by progress along the planned path.

Time alignment compares the positions at the same time ``t`` over the common time span, the
new track interpolated linearly at the reference's sample times::

    e_h(t) = || (n, e)_new(t) - (n, e)_ref(t) ||,     e_v(t) = | h_new(t) - h_ref(t) |.

A run that flies the same path 1 s later is ``V * 1 s`` away under this alignment (13.5 m at
cruise), which is a timing difference, not a different flight. Path alignment removes it:

* each sample gets its progress ``s`` along the planned path (the polyline through the
  waypoints): the arc length, from the first waypoint, of its projection onto the leg it is
  nearest to among the current leg and the next few (:func:`path_progress`; the leg only
  moves forward, so a pattern of parallel legs is followed leg by leg);
* each sample of one track is matched to the nearest point of the other track (as a
  polyline through its samples) among the points whose progress is within
  ``window_m`` of its own (:data:`PATH_WINDOW_M`), and the horizontal deviation is the
  distance to it, the vertical one the altitude difference there (altitude interpolated
  along the matched segment);
* both directions (reference to new, new to reference) are pooled, so a track that cuts a
  corner the other flies around is seen from either side.

Samples with no point of the other track within the window, or whose nearest point is the
other track's first or last sample (the part of a longer run beyond the end of a shorter
one) are not matched; the difference in final progress reports them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PATH_WINDOW_M", "LOOKAHEAD_LEGS", "Track", "TrackDeviation", "path_progress",
           "time_aligned_deviation", "path_aligned_deviation", "deviation_profile",
           "resample_polyline"]

#: Half-width of the progress window in which a sample looks for its match on the other
#: track, m: larger than the progress a timing shift of a few seconds makes (13.5 m/s) and
#: than the jump of the progress where a turn cuts a corner, smaller than the length of
#: the missions' legs.
PATH_WINDOW_M = 50.0
#: Legs ahead of the current one that :func:`path_progress` may move to at each sample.
LOOKAHEAD_LEGS = 3


@dataclass(frozen=True)
class Track:
    """One run's track as path alignment sees it: its samples' times, positions and
    progress along the planned path (float arrays of one length).

    Attributes
    ----------
    time_s : numpy.ndarray
        Sample times, s.
    north_m, east_m, h_m : numpy.ndarray
        Position about the mission's home and altitude, m.
    progress_m : numpy.ndarray
        Progress along the planned path, m (:func:`path_progress`).
    """

    time_s: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray
    h_m: np.ndarray
    progress_m: np.ndarray

    def __post_init__(self):
        for name in ("time_s", "north_m", "east_m", "h_m", "progress_m"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))

    @classmethod
    def from_log(cls, log, progress_m) -> Track:
        """The track of a flight log (its ``time_s, north_m, east_m, h_m`` columns) with
        the progress ``progress_m`` of its samples."""
        return cls(log["time_s"], log["north_m"], log["east_m"], log["h_m"], progress_m)


@dataclass(frozen=True)
class TrackDeviation:
    """Deviation between two tracks under one alignment.

    Attributes
    ----------
    horizontal_max_m, horizontal_rms_m : float
        Maximum and RMS of the horizontal distance over the matched samples, m (NaN when
        nothing could be matched).
    vertical_max_m : float
        Maximum absolute altitude difference over the matched samples, m.
    matched : int
        Samples compared (both directions for path alignment).
    unmatched : int
        Samples without a counterpart (outside the common time span / progress window).
    worst_time_s : float
        Reference time of the largest horizontal deviation (for path alignment the time of
        the sample, on whichever track, where it occurs), s.
    worst_ref_row, worst_new_row : int
        The rows of the two logs compared there (for path alignment the matched point's
        nearest sample on the other track); -1 when nothing was matched.
    """

    horizontal_max_m: float
    horizontal_rms_m: float
    vertical_max_m: float
    matched: int
    unmatched: int
    worst_time_s: float
    worst_ref_row: int = -1
    worst_new_row: int = -1

    @classmethod
    def from_samples(cls, horizontal: np.ndarray, vertical: np.ndarray, times: np.ndarray,
                     unmatched: int, ref_rows: np.ndarray | None = None,
                     new_rows: np.ndarray | None = None) -> TrackDeviation:
        if horizontal.size == 0:
            nan = float("nan")
            return cls(nan, nan, nan, 0, int(unmatched), nan)
        worst = int(np.argmax(horizontal))
        rows = (-1, -1) if ref_rows is None else (int(ref_rows[worst]), int(new_rows[worst]))
        return cls(float(horizontal[worst]), float(np.sqrt(np.mean(horizontal**2))),
                   float(np.max(vertical)), int(horizontal.size), int(unmatched),
                   float(times[worst]), *rows)


def resample_polyline(north: np.ndarray, east: np.ndarray, spacing_m: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``spacing_m`` of arc length along a polyline (its ends kept): the
    stand-in planned path when only a flown track is known."""
    step = np.hypot(np.diff(north), np.diff(east))
    arc = np.concatenate([[0.0], np.cumsum(step)])
    if arc[-1] == 0.0:
        return north[:1].copy(), east[:1].copy()
    stations = np.append(np.arange(0.0, arc[-1], spacing_m), arc[-1])
    return np.interp(stations, arc, north), np.interp(stations, arc, east)


def path_progress(north: np.ndarray, east: np.ndarray, path_north: np.ndarray,
                  path_east: np.ndarray, lookahead: int = LOOKAHEAD_LEGS) -> np.ndarray:
    r"""Progress of each sample along a planned path, m.

    With legs ``k`` from ``P_k`` to ``P_{k+1}``, of length ``L_k`` and arc length ``S_k`` at
    their start, a sample ``x`` on leg ``k`` has

    .. math:: \lambda = \mathrm{clip}\left(\frac{(x - P_k)\cdot(P_{k+1} - P_k)}{L_k^2},
              0, 1\right), \qquad s = S_k + \lambda L_k .

    The leg of each sample is the nearest (distance to the segment) among the previous
    sample's leg and the ``lookahead`` legs after it.
    """
    pn = np.asarray(path_north, dtype=float)
    pe = np.asarray(path_east, dtype=float)
    n = np.asarray(north, dtype=float)
    e = np.asarray(east, dtype=float)
    if pn.size < 2:
        return np.zeros_like(n)
    dn, de = np.diff(pn), np.diff(pe)
    length2 = dn**2 + de**2
    length = np.sqrt(length2)
    start = np.concatenate([[0.0], np.cumsum(length)])[:-1]
    legs = length.size
    safe2 = np.where(length2 > 0, length2, 1.0)
    out = np.empty_like(n)
    k = 0
    for i in range(n.size):
        j = np.arange(k, min(k + lookahead + 1, legs))
        lam = np.clip(((n[i] - pn[j]) * dn[j] + (e[i] - pe[j]) * de[j]) / safe2[j], 0.0, 1.0)
        dist2 = (pn[j] + lam * dn[j] - n[i]) ** 2 + (pe[j] + lam * de[j] - e[i]) ** 2
        best = int(np.argmin(dist2))
        k = int(j[best])
        out[i] = start[k] + lam[best] * length[k]
    return out


def time_aligned_deviation(ref_t, ref_n, ref_e, ref_h, new_t, new_n, new_e, new_h
                           ) -> TrackDeviation:
    """Deviation at equal times over the common span (see the module docstring)."""
    ref_t = np.asarray(ref_t, dtype=float)
    new_t = np.asarray(new_t, dtype=float)
    if ref_t.size == 0 or new_t.size == 0:
        return TrackDeviation.from_samples(np.empty(0), np.empty(0), np.empty(0),
                                           ref_t.size + new_t.size)
    lo, hi = max(ref_t[0], new_t[0]), min(ref_t[-1], new_t[-1])
    inside = (ref_t >= lo - 1e-9) & (ref_t <= hi + 1e-9)
    t = ref_t[inside]
    dn = np.interp(t, new_t, new_n) - np.asarray(ref_n, dtype=float)[inside]
    de = np.interp(t, new_t, new_e) - np.asarray(ref_e, dtype=float)[inside]
    dh = np.interp(t, new_t, new_h) - np.asarray(ref_h, dtype=float)[inside]
    new_inside = int(np.sum((new_t >= lo - 1e-9) & (new_t <= hi + 1e-9)))
    unmatched = int(ref_t.size - t.size + new_t.size - new_inside)
    right = np.clip(np.searchsorted(new_t, t), 1, new_t.size - 1) if new_t.size > 1 else (
        np.zeros(t.size, dtype=int))
    nearest = (right - (np.abs(new_t[right - 1] - t) <= np.abs(new_t[right] - t))
               if new_t.size > 1 else right)
    return TrackDeviation.from_samples(np.hypot(dn, de), np.abs(dh), t, unmatched,
                                       np.flatnonzero(inside), nearest)


def deviation_profile(a: Track, b: Track, window_m: float = PATH_WINDOW_M
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample deviation of track a from track b under path alignment (see
    :func:`_profile`): ``(horizontal, vertical)``."""
    horizontal, vertical, _ = _profile(a, b, window_m)
    return horizontal, vertical


def _profile(a: Track, b: Track, window_m: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-sample deviation of track a from track b under path alignment.

    Returns ``(horizontal, vertical)``, one value per sample of a: the distance to the
    nearest point of b (as a polyline through its samples) among b's segments whose
    progress overlaps ``[s_a - window_m, s_a + window_m]``, and the altitude difference at
    that point; NaN where b has no segment in the window, or where the nearest point is
    b's first or last sample with the projection clamped there (a is beyond b's ends).
    The third array is the sample of b nearest the matched point (-1 where unmatched).
    """
    s_a, n_a, e_a, h_a = a.progress_m, a.north_m, a.east_m, a.h_m
    s_b, n_b, e_b, h_b = b.progress_m, b.north_m, b.east_m, b.h_m
    horizontal = np.full(s_a.size, np.nan)
    vertical = np.full(s_a.size, np.nan)
    match = np.full(s_a.size, -1, dtype=int)
    if s_b.size < 2:  # no sample, or a single one with no extent to project onto
        return horizontal, vertical, match
    an, ae, ah = n_b[:-1], e_b[:-1], h_b[:-1]
    dn, de, dh = np.diff(n_b), np.diff(e_b), np.diff(h_b)
    sb = np.minimum(s_b[:-1], s_b[1:])
    sb_hi = np.maximum(s_b[:-1], s_b[1:])
    last = dn.size - 1
    len2 = dn**2 + de**2
    safe2 = np.where(len2 > 0, len2, 1.0)
    # progress of b is nearly monotone: bracket the candidate segments by the running
    # maximum of their upper progress and the running minimum (from the end) of the lower
    run_max = np.maximum.accumulate(sb_hi)
    run_min = np.minimum.accumulate(sb[::-1])[::-1]
    lo_idx = np.searchsorted(run_max, s_a - window_m, side="left")
    hi_idx = np.searchsorted(run_min, s_a + window_m, side="right")
    for i in range(s_a.size):
        lo, hi = lo_idx[i], hi_idx[i]
        if hi <= lo:
            continue
        sl = slice(lo, hi)
        ok = (sb_hi[sl] >= s_a[i] - window_m) & (sb[sl] <= s_a[i] + window_m)
        if not ok.any():
            continue
        lam = np.clip(((n_a[i] - an[sl]) * dn[sl] + (e_a[i] - ae[sl]) * de[sl]) / safe2[sl],
                      0.0, 1.0)
        dist = np.hypot(an[sl] + lam * dn[sl] - n_a[i], ae[sl] + lam * de[sl] - e_a[i])
        dist = np.where(ok, dist, np.inf)
        best = int(np.argmin(dist))
        if (lo + best == 0 and lam[best] == 0.0) or (lo + best == last and lam[best] == 1.0):
            continue  # beyond b's first or last sample: nothing to compare with
        horizontal[i] = dist[best]
        vertical[i] = abs(ah[sl][best] + lam[best] * dh[sl][best] - h_a[i])
        match[i] = lo + best + int(lam[best] > 0.5)
    return horizontal, vertical, match


def path_aligned_deviation(ref: Track, new: Track, window_m: float = PATH_WINDOW_M
                           ) -> TrackDeviation:
    """Deviation between the tracks matched by progress along the planned path (see the
    module docstring); their progress from :func:`path_progress`."""
    h1, v1, m1 = _profile(ref, new, window_m)
    h2, v2, m2 = _profile(new, ref, window_m)
    horizontal = np.concatenate([h1, h2])
    vertical = np.concatenate([v1, v2])
    times = np.concatenate([ref.time_s, new.time_s])
    ref_rows = np.concatenate([np.arange(ref.progress_m.size), m2])
    new_rows = np.concatenate([m1, np.arange(new.progress_m.size)])
    matched = np.isfinite(horizontal)
    return TrackDeviation.from_samples(horizontal[matched], vertical[matched], times[matched],
                                       int(np.sum(~matched)), ref_rows[matched],
                                       new_rows[matched])
