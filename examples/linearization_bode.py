"""Lesson: linearize the SEA with Drake and read its modes and Bode plot.

``SeaPlant`` is a templated Drake system (float, AutoDiffXd, Expression), so
Drake's ``Linearize`` works on it directly: fix every input in a context,
pick one input and one output port, and get ``A, B, C, D``. Here, for the
ideal scenario's arm (Jl = 5, k = 80) at three damping levels:

* eigenvalues, natural frequency ``sqrt(l1*l2)``, damping ratio
  ``-(l1+l2)/(2 wn)``, next to the closed forms sqrt(k/Jl), b/(2 sqrt(k Jl));
* the Bode magnitude from the external torque on the arm to the arm angle,
  which you can compare with ``1/(Jl s^2 + b s + k)``.

    python examples/linearization_bode.py [bode.png]

``seacd analyze --scenario ideal --plot bode.png`` does the same for any
scenario (seacd_drake/analysis/linearization.py).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from pydrake.systems.primitives import Linearize

from seacd_drake.systems.dampers import ViscousDamper
from seacd_drake.systems.plant import SeaPlant

JL, K = 5.0, 80.0


def linearize_at(b: float):
    """Drake's linearization from external torque to the joint state."""
    plant = SeaPlant(ViscousDamper(b, 0.0), JL, K)  # a damper fixed at b
    context = plant.CreateDefaultContext()
    plant.set_initial_state(context)  # at rest: an equilibrium
    plant.get_damper_command_input_port().FixValue(context, [b])
    plant.get_motor_motion_input_port().FixValue(context, [0.0, 0.0, 0.0])
    plant.get_external_torque_input_port().FixValue(context, [0.0])
    return Linearize(
        plant,
        context,
        input_port_index=plant.get_external_torque_input_port().get_index(),
        output_port_index=plant.get_joint_state_output_port().get_index(),
    )


def main(out: str | None = None) -> None:
    w = np.logspace(-1, 2, 400)
    curves = []
    for b in (2.0, 12.0, 52.0):
        lin = linearize_at(b)
        lam = np.linalg.eigvals(lin.A())
        wn = math.sqrt((lam[0] * lam[1]).real)
        zeta = -(lam[0] + lam[1]).real / (2 * wn)
        print(
            f"b = {b:5.1f}: eigenvalues {np.round(lam, 4)}, wn = {wn:.4f} "
            f"(closed form {math.sqrt(K / JL):.4f}), zeta = {zeta:.4f} "
            f"(closed form {b / (2 * math.sqrt(K * JL)):.4f})"
        )
        # H(jw) = C (jw I - A)^-1 B + D, first output (arm angle)
        H = [
            (lin.C() @ np.linalg.solve(1j * wi * np.eye(2) - lin.A(), lin.B()) + lin.D())[0, 0]
            for wi in w
        ]
        exact = 1.0 / (JL * (1j * w) ** 2 + b * 1j * w + K)
        print(
            f"          largest |H - 1/(Jl s^2 + b s + k)| over the grid: "
            f"{np.max(np.abs(np.array(H) - exact)):.2e} rad/(N·m)"
        )
        curves.append((b, np.abs(H)))
    if out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        for b, mag in curves:
            ax.loglog(w, np.degrees(mag), label=f"b = {b:g} N·m·s/rad")
        ax.set_xlabel("frequency (rad/s)")
        ax.set_ylabel("arm angle per load torque (deg/(N·m))")
        ax.grid(alpha=0.3, which="both")
        ax.legend()
        fig.tight_layout()
        fig.savefig(out, dpi=100)
        print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
