"""Where a campaign's heading wander on the straights comes from.

:mod:`campaigns.metrics` counts the heading change flown on straight legs,
``straight_heading_wander_turns``: the total variation of the 1 s means of the heading
``psi`` between straight window pairs, in full turns. This module splits it, per completed
run of a campaign folder, into what the guidance asked for and what the aircraft added:

* ``heading_turns``: that wander (the metric itself, recomputed from the log);
* ``reference_turns``: the same sum over the heading reference ``psi_ref`` the guidance gave
  (its cross-track corrections and wind triangle);
* ``course_turns``: over the ground course ``chi = atan2(v_E, v_N)``, the direction the
  aircraft actually moved;
* ``above_cutoff_share``: the share of ``heading_turns`` that goes when ``psi`` is first
  low-passed at ``cutoff_hz`` (second-order Butterworth, forward and backward, each
  straight segment on its own so a turn does not leak into it):
  ``1 - TV(psi_lowpassed) / TV(psi)``. A 1 s mean keeps about 70 % of a 0.45 Hz swing's
  amplitude (``sinc(f T)``), so a lateral mode at a few tenths of a hertz passes the metric;
* ``lateral_peak_hz``: the frequency of the highest local maximum above 0.1 Hz of the yaw
  rate ``r``'s power spectrum on the straights (NaN for a spectrum without one) (Welch, 25.6 s segments, averaged over the
  straight segments that long): the closed loop's Dutch-roll frequency, where the gusts
  excite it;
* ``extra_turns_by_mean_s``: the run's ``extra_heading_turns`` recomputed with the heading
  averaged over 1, 2 and 3 s windows instead of 1 s (the plan taken from the record:
  ``planned = TV_1s - 2 pi extra``, the metric's own definition): how much of the figure is
  the averaging window's (a T s mean takes out a swing at 1 / T Hz exactly);
* ``straight_s`` and ``speed_scale``: the time on straight window pairs and the run's drawn
  speed factor (slower aircraft fly longer, at a lower Dutch-roll frequency that 1 s means
  damp less).

Per campaign: the medians, and the Pearson correlation of the heading wander per straight
hour with ``1 / speed_scale``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from campaigns.experiments.violations import CampaignRuns
from campaigns.metrics import (STRAIGHT_PHASE, heading_means_1s, straight_window_pairs,
                              extra_heading_turns, straight_heading_wander_turns)

__all__ = ["RunWander", "CampaignWander", "run_wander", "campaign_wander", "straight_segments",
           "yaw_rate_spectrum", "plot_wander"]

#: Samples per second of the campaign logs.
LOG_RATE_HZ = 10.0
#: Averaging windows of ``extra_turns_by_mean_s``, s.
MEAN_WINDOWS_S = (1, 2, 3)
#: Welch segment length of the yaw-rate spectrum, samples (25.6 s at 10 Hz).
SPECTRUM_SEGMENT = 256


@dataclass(frozen=True)
class RunWander:
    """One run's split (module docstring); NaN where a run has too little straight flight."""

    index: int
    speed_scale: float
    straight_s: float
    heading_turns: float
    reference_turns: float
    course_turns: float
    above_cutoff_share: float
    lateral_peak_hz: float
    extra_turns_by_mean_s: dict


@dataclass(frozen=True)
class CampaignWander:
    """A campaign's runs and their medians (module docstring)."""

    scenario: str | None
    cutoff_hz: float
    runs: list
    median: dict
    wander_rate_vs_inverse_speed_correlation: float

    def to_dict(self) -> dict:
        """JSON-able, NaN as None (strict JSON has no NaN)."""
        return _none_for_nan({
            "scenario": self.scenario, "cutoff_hz": self.cutoff_hz,
            "runs": [asdict(r) for r in self.runs], "median": self.median,
            "wander_rate_vs_inverse_speed_correlation":
                self.wander_rate_vs_inverse_speed_correlation})


def _none_for_nan(value):
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _none_for_nan(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_none_for_nan(v) for v in value]
    return value


def straight_segments(phase: np.ndarray, min_samples: int) -> list[tuple[int, int]]:
    """``[start, end)`` index ranges of the runs of ``phase == STRAIGHT_PHASE`` that are at
    least ``min_samples`` long."""
    on = np.concatenate([[0], (np.asarray(phase) == STRAIGHT_PHASE).astype(int), [0]])
    edges = np.flatnonzero(np.diff(on))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2]) if b - a >= min_samples]


def _lowpassed_on_straights(psi: np.ndarray, phase: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """``psi`` (unwrapped) with each straight segment low-passed on its own; the rest as it
    is. Segments too short for the filter's padding are left as they are."""
    from scipy.signal import butter, filtfilt

    b, a = butter(2, cutoff_hz / (0.5 * LOG_RATE_HZ))
    pad = 3 * max(len(a), len(b))
    out = psi.copy()
    for start, end in straight_segments(phase, pad + 1):
        out[start:end] = filtfilt(b, a, psi[start:end])
    return out


def yaw_rate_spectrum(log) -> tuple[np.ndarray, np.ndarray] | None:
    """``(freq_hz, power)``: the yaw rate's Welch spectrum averaged over the straight
    segments at least 25.6 s long, (rad/s)^2 / Hz; None without such a segment."""
    from scipy.signal import welch

    r = np.asarray(log["r_radps"], float)
    spectra = []
    for start, end in straight_segments(log["phase"], SPECTRUM_SEGMENT):
        freq, power = welch(r[start:end], fs=LOG_RATE_HZ, nperseg=SPECTRUM_SEGMENT,
                            detrend="linear")
        spectra.append(power)
    if not spectra:
        return None
    return freq, np.mean(spectra, axis=0)


def _peak_hz(log) -> float:
    from scipy.signal import find_peaks

    spectrum = yaw_rate_spectrum(log)
    if spectrum is None:
        return math.nan
    freq, power = spectrum
    peaks, _ = find_peaks(power)               # local maxima: a red or flat spectrum has none
    peaks = peaks[freq[peaks] > 0.1]
    if peaks.size == 0:
        return math.nan
    return float(freq[peaks[np.argmax(power[peaks])]])


def extra_turns_by_mean_s(psi_rad: np.ndarray, extra_turns_1s: float) -> dict:
    """``{"1": .., "2": .., "3": ..}``: ``extra_heading_turns`` with T s means, the plan
    recovered from the 1 s figure ``extra_turns_1s`` (module docstring); NaN without it."""
    rate = int(LOG_RATE_HZ)
    tv_1s = float(np.sum(np.abs(np.diff(heading_means_1s(psi_rad, rate)))))
    planned = tv_1s - 2.0 * math.pi * float(extra_turns_1s)
    return {str(t): extra_heading_turns(psi_rad, planned, rate * t) for t in MEAN_WINDOWS_S}


def run_wander(log, index: int, speed_scale: float, cutoff_hz: float = 0.3,
               extra_turns_1s: float = math.nan) -> RunWander:
    """The split of one run's straight-leg heading wander (module docstring);
    ``extra_turns_1s`` is the run record's ``extra_heading_turns``."""
    phase = log["phase"]
    psi = np.unwrap(np.asarray(log["psi_rad"], float))
    windows = len(phase) // int(LOG_RATE_HZ)
    pairs = (int(np.sum(straight_window_pairs(phase, windows, int(LOG_RATE_HZ))))
             if windows > 1 else 0)
    if pairs == 0:  # no straight flight: nothing to split
        nan = math.nan
        return RunWander(index, float(speed_scale), 0.0, nan, nan, nan, nan, nan,
                         extra_turns_by_mean_s(psi, extra_turns_1s))
    heading = straight_heading_wander_turns(psi, phase)
    course = np.arctan2(log["v_east_mps"], log["v_north_mps"])
    low = straight_heading_wander_turns(_lowpassed_on_straights(psi, phase, cutoff_hz), phase)
    return RunWander(
        index=index, speed_scale=float(speed_scale), straight_s=float(pairs),
        heading_turns=heading,
        reference_turns=straight_heading_wander_turns(log["psi_ref_rad"], phase),
        course_turns=straight_heading_wander_turns(course, phase),
        above_cutoff_share=(1.0 - low / heading) if heading > 0 else math.nan,
        lateral_peak_hz=_peak_hz(log),
        extra_turns_by_mean_s=extra_turns_by_mean_s(psi, extra_turns_1s))


def _number(value) -> float:
    """A record's number, NaN for a missing or null one."""
    return math.nan if value is None else float(value)


def campaign_wander(runs: CampaignRuns, cutoff_hz: float = 0.3) -> CampaignWander:
    """:func:`run_wander` of every completed run of ``runs``, their medians and the
    correlation of the wander rate with ``1 / speed_scale``."""
    if not 0.0 < cutoff_hz < 0.5 * LOG_RATE_HZ:
        raise ValueError(f"cutoff_hz: expected 0 < value < {0.5 * LOG_RATE_HZ:g}, "
                         f"got {cutoff_hz!r}")
    rows = [run_wander(log, int(rec["index"]), float(rec["speed_scale"]), cutoff_hz,
                       _number(rec.get("extra_heading_turns")))
            for rec, log in zip(runs.records, runs.logs)]
    fields = ("speed_scale", "straight_s", "heading_turns", "reference_turns", "course_turns",
              "above_cutoff_share", "lateral_peak_hz")
    median = {}
    for name in fields:
        values = np.array([getattr(r, name) for r in rows], float)
        values = values[np.isfinite(values)]
        median[name] = float(np.median(values)) if values.size else math.nan
    for t in MEAN_WINDOWS_S:
        values = np.array([r.extra_turns_by_mean_s[str(t)] for r in rows], float)
        values = values[np.isfinite(values)]
        median[f"extra_turns_{t}s_means"] = float(np.median(values)) if values.size else math.nan
    rate = np.array([r.heading_turns / r.straight_s if r.straight_s > 0 else math.nan
                     for r in rows])
    inverse_speed = np.array([1.0 / r.speed_scale for r in rows])
    ok = np.isfinite(rate)
    correlation = (float(np.corrcoef(rate[ok], inverse_speed[ok])[0, 1])
                   if ok.sum() >= 3 and np.ptp(inverse_speed[ok]) > 0 else math.nan)
    return CampaignWander(runs.scenario, cutoff_hz, rows, median, correlation)


def plot_wander(campaigns: list, path) -> None:
    """Two panels to ``path`` (PNG), for ``[(CampaignRuns, CampaignWander), ...]``: every
    run's yaw-rate spectrum on the straights, coloured by its speed factor (the Dutch-roll
    peak moving with the speed), and each run's heading wander per straight hour against
    its speed factor, one marker per campaign, with the ground course's beside it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    from campaigns.sil.flight_log import atomic_savefig

    speeds = [r.speed_scale for _, result in campaigns for r in result.runs]
    norm = colors.Normalize(min(speeds), max(speeds)) if speeds else colors.Normalize(0.7, 1.3)
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6))
    for runs, result in campaigns:
        for record, log, row in zip(runs.records, runs.logs, result.runs):
            spectrum = yaw_rate_spectrum(log)
            if spectrum is not None:
                freq, power = spectrum
                left.semilogy(freq, power, color=cm.viridis(norm(row.speed_scale)), lw=0.8,
                              alpha=0.8)
    left.set_xlim(0.0, 2.0)
    left.set_xlabel("frequency [Hz]")
    left.set_ylabel("yaw rate r, power on straights [(rad/s)$^2$/Hz]")
    left.set_title("the Dutch roll the gusts excite (1 s means keep sinc(f))")
    left.grid(True, alpha=0.3)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=left, label="speed factor")
    markers = "osd^v<>"
    for i, (_, result) in enumerate(campaigns):
        rows = [r for r in result.runs if r.straight_s > 0 and math.isfinite(r.heading_turns)]
        hours = np.array([r.straight_s / 3600.0 for r in rows])
        if not rows:
            continue
        marker = markers[i % len(markers)]
        right.plot([r.speed_scale for r in rows], [r.heading_turns for r in rows] / hours,
                   marker, color="tab:red", ms=5, label=f"{result.scenario}: nose (psi)")
        right.plot([r.speed_scale for r in rows], [r.course_turns for r in rows] / hours,
                   marker, color="tab:blue", mfc="none", ms=5,
                   label=f"{result.scenario}: ground course")
    right.set_xlabel("speed factor")
    right.set_ylabel("heading wander on straights [turns per hour]")
    right.set_title("wander per straight hour, 1 s means")
    right.grid(True, alpha=0.3)
    right.legend(fontsize=8)
    fig.tight_layout()
    try:
        atomic_savefig(fig, path, dpi=110)   # never half a PNG on disk
    finally:
        plt.close(fig)
