"""Lesson: an LQR for a fully active damper, clipped to a semi-active one.

1. ``Linearize`` the plant (Drake) around rest with the damper released.
2. ``LinearQuadraticRegulator`` (Drake) gives ``u* = -K [e, edot]`` for an
   ideal *active* damper torque ``u``.
3. A semi-active damper can only resist relative motion, between its lowest
   and highest setting: ask for the setting whose torque is nearest ``u*``.

That is the ``clipped-lqr`` strategy (controllers/clipped_lqr.py); here it
runs next to the thesis' bang-bang on the ideal scenario, with ISE and the
damping effort side by side (ISE alone says little: the locked damper has
nearly the best ISE).

    python examples/lqr_baseline.py          # SEACD_EXAMPLE_QUICK=1: 2 s runs
"""

from __future__ import annotations

import os

import numpy as np
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.primitives import Linearize

from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate
from seacd_drake.systems.dampers import ViscousDamper
from seacd_drake.systems.plant import SeaPlant


def lqr_by_hand(Jl: float, k: float, b0: float, q=(1.0, 1.0), r=1e-3) -> np.ndarray:
    """Steps 1-2 with Drake alone (what the strategy does internally)."""
    plant = SeaPlant(ViscousDamper(b0, 0.0), Jl, k)
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)
    plant.get_damper_command_input_port().FixValue(context, [b0])
    plant.get_motor_motion_input_port().FixValue(context, [0.0, 0.0, 0.0])
    plant.get_external_torque_input_port().FixValue(context, [0.0])
    lin = Linearize(
        plant,
        context,
        input_port_index=plant.get_external_torque_input_port().get_index(),
        output_port_index=plant.get_arm_motor_error_output_port().get_index(),
    )
    # the active damper torque acts on the arm as -u
    K, _ = LinearQuadraticRegulator(lin.A(), -lin.B(), np.diag(q), np.array([[r]]))
    closed = np.linalg.eigvals(lin.A() + lin.B() @ K)
    print(
        f"K = {K.ravel()}, open-loop eigenvalues {np.round(np.linalg.eigvals(lin.A()), 3)}, "
        f"active closed loop {np.round(closed, 3)}"
    )
    return K


def main() -> None:
    quick = os.environ.get("SEACD_EXAMPLE_QUICK") == "1"
    overrides = ["duration=2.0"] if quick else ["duration=8.0"]
    scenario = make_scenario("ideal", overrides=overrides)
    lqr_by_hand(scenario.Jl, scenario.k, scenario.damper.b0)
    keys = ["ise_deg2s", "damping_effort_s", "max_overshoot_deg", "ringing_time_s"]
    print(f"{'strategy':14s}" + "".join(f"{k:>20s}" for k in keys))
    for name in ("passive", "bang-bang", "clipped-lqr", "locked"):
        m = simulate(scenario, name).metrics
        print(
            f"{name:14s}"
            + "".join(f"{m[k]:20.4g}" if m[k] is not None else f"{'-':>20s}" for k in keys)
        )


if __name__ == "__main__":
    main()
