"""The thesis' metrics from sampled encoder readings (the test bed's view).

On the real bench the thesis measured everything from the two encoders,
logged every 5 ms: the arm-motor error is ``arm reading - motor reading``
(the motor encoder sits at the gearbox output, so the error includes the
slack), the tracking error ``arm reading - commanded angle``. These
functions compute the figures of docs/model.md §9.2 from such samples, so the
model is judged the way the thesis judged the bench:

* crossing: first sample after the move starts where the error goes from
  negative to non-negative (``sign(move) * e``);
* max overshoot: the largest error sample after that crossing (the
  overshoot side only, so not the largest error of the run);
* largest error: the largest ``abs`` error sample from the start of the move
  to the end of the run, on either side of the crossing (usually the lag
  before it, while the motor runs ahead of the arm); ``None`` without
  samples after the move;
* ringing / settling: the last sample outside 5 % (error) / 2 % (tracking)
  of the move; ``None`` when the last sample is still outside;
* ISE: the sum of squared error samples times the period over the window;
* ``late_peak_to_peak_deg``: max - min of the error over the last
  ``late_span`` seconds (a sustained oscillation shows here; on the test
  bed it also holds the gearbox's travel in the slack);
* ``late_tracking_peak_to_peak_deg``: the same of the tracking error, the
  arm alone (the slack and the gearbox's rattle in it are not in it);
* ``oscillations``: how the thesis counted them off its plots: half the
  number of swings of the error from beyond one side of the ringing band
  (5 % of the move) to beyond the other, after the move starts (a swing
  from -band to +band and back is one oscillation; excursions that return
  inside the band without crossing to the other side do not count);
  ``None`` without samples after the move.

Pure numpy; all times from the start of the move.
"""

from __future__ import annotations

import math

import numpy as np


def sampled_metrics(
    t: np.ndarray,
    error: np.ndarray,
    tracking: np.ndarray,
    move_start: float,
    move: float,
    window: float,
    late_span: float = 2.0,
    ringing_fraction: float = 0.05,
    settling_fraction: float = 0.02,
) -> dict[str, float | None]:
    """Metrics of error and tracking samples at times ``t`` (rad; module doc)."""
    t = np.asarray(t, dtype=float)
    sign = 1.0 if move >= 0 else -1.0
    err = sign * np.asarray(error, dtype=float)
    after = t >= move_start
    ta, ea = t[after], err[after]

    crossing_index = None
    rising = np.flatnonzero((ea[:-1] < 0.0) & (ea[1:] >= 0.0))
    if rising.size:
        crossing_index = int(rising[0]) + 1
    crossing = None if crossing_index is None else float(ta[crossing_index] - move_start)
    overshoot = None
    if crossing_index is not None:
        overshoot = math.degrees(float(np.max(ea[crossing_index:])))

    def last_outside(values: np.ndarray, threshold: float) -> float | None:
        outside = np.flatnonzero(np.abs(values) > threshold)
        if outside.size == 0:
            return 0.0
        if outside[-1] == values.size - 1:
            return None
        return float(ta[outside[-1]] - move_start)

    amplitude = abs(move)
    ringing = last_outside(ea, ringing_fraction * amplitude)
    settling = last_outside(np.asarray(tracking, dtype=float)[after], settling_fraction * amplitude)
    period = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    in_window = ta < move_start + window
    ise = float(np.sum(np.degrees(ea[in_window]) ** 2) * period)
    late = t >= t[-1] - late_span + 0.5 * period if t.size else np.zeros(0, bool)
    late_p2p = math.degrees(float(np.ptp(err[late]))) if np.any(late) else None
    tracking_late = np.asarray(tracking, dtype=float)[late]
    late_tracking_p2p = math.degrees(float(np.ptp(tracking_late))) if tracking_late.size else None
    largest = math.degrees(float(np.max(np.abs(ea)))) if ea.size else None
    oscillations = None
    if ea.size:
        band = ringing_fraction * amplitude
        side = np.where(ea > band, 1, np.where(ea < -band, -1, 0))
        outside = side[side != 0]
        oscillations = np.count_nonzero(outside[1:] != outside[:-1]) / 2.0
    return {
        "crossing_time_s": crossing,
        "max_overshoot_deg": overshoot,
        "largest_error_deg": largest,
        "ringing_time_s": ringing,
        "settling_time_s": settling,
        "ise_deg2s": ise,
        "late_peak_to_peak_deg": late_p2p,
        "late_tracking_peak_to_peak_deg": late_tracking_p2p,
        "oscillations": oscillations,
    }
