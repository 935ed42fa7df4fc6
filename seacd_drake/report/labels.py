"""One human label per JSON metric key, for every table and figure.

docs/metrics.md defines each key of ``seacd run --json`` (what it measures,
over which window, in which unit) and gives its label in the last column;
this mapping is that column, so a metric reads the same in ``bench``,
``compare``, ``reproduce``, ``sweep`` and on every axis. A test checks the
two agree.
"""

from __future__ import annotations

from collections.abc import Iterable

#: key -> label (unit in parentheses), as in docs/metrics.md
METRIC_LABELS: dict[str, str] = {
    "scenario": "scenario",
    "strategy": "strategy",
    "status": "status",
    "error": "error",
    "crossing_time_s": "crossing (s)",
    "max_overshoot_deg": "overshoot (deg)",
    "largest_error_deg": "largest error (deg)",
    "ringing_time_s": "ringing (s)",
    "settling_time_s": "settling (s)",
    "ise_deg2s": "ISE (deg²·s)",
    "damping_effort_s": "effort (s)",
    "damper_energy_j": "damper energy (J)",
    "peak_spring_torque_nm": "peak spring (N·m)",
    "peak_damper_torque_nm": "peak damper (N·m)",
    "damper_switches": "switches",
    "energy_balance_error_j": "energy balance (J)",
    "stick_time_s": "stick (s)",
    "mode_switches": "stick/slip switches",
    "late_peak_to_peak_deg": "late p-p (deg)",
    "late_tracking_peak_to_peak_deg": "late arm p-p (deg)",
    "oscillations": "oscillations",
    "peak_contact_torque_nm": "peak contact (N·m)",
    "contact_energy_j": "contact energy (J)",
    "contact_net_work_j": "contact net work (J)",
    "press_torque_nm": "press at end (N·m)",
    "contacts": "contacts",
    "impact_speed_deg_s": "impact speed (deg/s)",
    "first_contact_s": "first contact (s)",
    "peak_joint_torque_nm": "peak joint (N·m)",
    "integrator": "integrator",
    "sim_wall_s": "sim wall (s)",
    "simulated_s": "simulated (s)",
    "integrator_steps": "integrator steps",
    "derivative_evaluations": "derivative evaluations",
    "unrestricted_updates": "unrestricted updates",
    "mpc_solve_us_median": "MPC solve median (µs)",
    "mpc_solve_us_p99": "MPC solve p99 (µs)",
    "mpc_solve_cpu_us_median": "MPC CPU median (µs)",
    "mpc_solve_cpu_us_p99": "MPC CPU p99 (µs)",
    "mpc_iterations_median": "MPC iterations median",
    "mpc_fallbacks": "MPC fallbacks",
    "mpc_qp_solves": "MPC QP solves",
    "mpc_active_set_solves": "MPC active-set solves",
    "mpc_solving_updates": "MPC solving periods",
    "mpc_updates": "MPC periods",
}


def label(key: str) -> str:
    """The label of ``key``; the key itself for a key without one (e.g. a
    plugin's metric), so nothing is ever left unlabelled."""
    return METRIC_LABELS.get(key, key)


def columns(keys: Iterable[str]) -> list[tuple[str, str]]:
    """``(key, label)`` pairs of ``keys``: the columns of a table."""
    return [(key, label(key)) for key in keys]
