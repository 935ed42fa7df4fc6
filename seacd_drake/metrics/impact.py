"""Collision-safety metrics, from a trace of the impact scenario.

Pure functions of arrays (no Drake). The contact torque between two logged
samples is rebuilt by cubic Hermite interpolation from the torque and its
rate (the builder derives the rate from the logged arm acceleration), so the
peak is as accurate as the integrator, whatever the step size.

* ``peak_contact_torque_nm``: largest torque the obstacle feels.
* ``contact_energy_j``: work the arm does on the obstacle while pressing
  into it, the integral of max(F * dp/dt, 0).
* ``contact_net_work_j``: the integral of F * dp/dt (dissipated by the contact
  damping, plus what the contact spring holds at the end).
* ``impact_speed_deg_s``: the arm's speed into the obstacle at first contact.
* ``first_contact_s``: first contact, from the start of the move.
* ``press_torque_nm``: contact torque at the end of the run (the static press).
* ``contacts``: number of contact onsets (bounces + 1).
* ``peak_joint_torque_nm``: largest torque through the SEA (spring + damper)
  after the move starts: what the gearbox and the motor feel.
"""

from __future__ import annotations

import math

import numpy as np

from seacd_drake.metrics.dense import DenseTrace

_REFINE = 1e-4  # s: grid of the Hermite peak search within contact steps


def peak_of(dense: DenseTrace, name: str, mask_steps: np.ndarray) -> float:
    """Largest value of ``name`` over the steps where ``mask_steps`` holds."""
    cols = dense.trace.columns
    best = float(np.max(cols[name])) if cols[name].size else 0.0
    for s in np.flatnonzero(mask_steps):
        t0, t1 = dense.t0[s], dense.t1[s]
        n = max(2, int(math.ceil((t1 - t0) / _REFINE)) + 1)
        grid = np.linspace(t0, t1, n)
        best = max(best, float(np.max(dense.value(name, grid))))
    return best


def contact_metrics(
    dense: DenseTrace, move_start: float, spring_rate: float
) -> dict[str, float | int | None]:
    cols = dense.trace.columns
    in_contact = cols["in_contact"] > 0.5
    held = dense.held("in_contact") > 0.5
    metrics: dict[str, float | int | None] = {
        "peak_contact_torque_nm": peak_of(dense, "contact_torque", held),
        "contact_energy_j": float(cols["compression_work"][-1]),
        "contact_net_work_j": float(cols["contact_net_work"][-1]),
        "press_torque_nm": float(cols["contact_torque"][-1]),
        "contacts": int(np.count_nonzero(held[1:] & ~held[:-1]) + int(held[0])),
        "impact_speed_deg_s": None,
        "first_contact_s": None,
    }
    if in_contact.any():
        i = int(np.argmax(in_contact))
        metrics["first_contact_s"] = float(dense.trace.time[i] - move_start)
        metrics["impact_speed_deg_s"] = math.degrees(float(cols["penetration_rate"][i]))
    after = dense.trace.time >= move_start
    joint = spring_rate * cols["e"] + cols["damper_torque"]
    metrics["peak_joint_torque_nm"] = float(np.max(np.abs(joint[after]))) if after.any() else None
    return metrics
