"""Stiffness of a plant and the integrator ``integrator: auto`` picks for it.

A strong viscous damper makes the SEA stiff: while it is high, the relative
motion decays at a rate ``c * (1/Jl + 1/Jm)`` (``c`` its viscous
coefficient), far faster than the spring mode the metrics care about. An
explicit Runge-Kutta method must then take steps of about ``3 / rate`` for
stability alone; an implicit one (Radau IIA, third order) need not.

The rate comes from the eigenvalues of the plant's linear part (spring,
the damper's highest viscous coefficient, motor friction). The yield part
of a damper is piecewise constant between mode events and adds no
stiffness. ``STIFF_RATE`` is the measured crossover of the two methods on
the ideal scenario (``benchmarks/stiff_integrator.py``): below it the
explicit method is faster, above it the implicit one.

A sampled strategy (a command updated every period, e.g. the clipped LQR)
ends a step at every update, so its steps are short whatever the method:
there a third-order method is enough (``SAMPLED_PERIOD``).
"""

from __future__ import annotations

import numpy as np

#: fastest decay rate (1/s) above which ``auto`` chooses the implicit method
STIFF_RATE = 5.0e3
EXPLICIT, IMPLICIT = "runge_kutta5", "radau3"
#: a strategy that updates its command at least this often (s) ends a step
#: at every update; at such steps ``auto`` takes the third-order method: its
#: three evaluations a step beat RK5's seven at the same accuracy target
#: (ideal clipped-lqr, wall RK3 / RK5: 0.67 at a 2 ms period, 0.76 at 10 ms,
#: 1.18 at 50 ms; ``benchmarks/sampled_step_cost.py --set lqr_period=P
#: --set integrator=runge_kutta3``, then ``runge_kutta5``)
SAMPLED_PERIOD = 0.01
SAMPLED = "runge_kutta3"


def linear_part(plant, viscous: float) -> np.ndarray:
    """State matrix of the plant's physical states with damping ``viscous``.

    Prescribed motor (motor at rest): states ``[e, wl]``; two-inertia:
    ``[e, wl, thm, wm]``.
    """
    k, Jl, c = plant.k, plant.Jl, viscous
    if plant.prescribed:
        return np.array([[0.0, 1.0], [-k / Jl, -c / Jl]])
    Jm, bm = plant.Jm, plant.bm
    return np.array(
        [
            [0.0, 1.0, 0.0, -1.0],
            [-k / Jl, -c / Jl, 0.0, c / Jl],
            [0.0, 0.0, 0.0, 1.0],
            [k / Jm, c / Jm, 0.0, -(c + bm) / Jm],
        ]
    )


def fastest_rate(plant) -> float:
    """Largest eigenvalue magnitude (1/s) over the damper's command range."""
    damper = plant.damper
    rates = []
    for command in damper.command_range:
        viscous = float(damper.viscous_coefficient(float(command)))
        rates.append(float(np.max(np.abs(np.linalg.eigvals(linear_part(plant, viscous))))))
    return max(rates)


def resolve_integrator(name: str, plant, update_period: float | None = None) -> str:
    """``name`` itself, or for ``auto`` the method suited to the plant and
    to the strategy's ``update_period`` (s; None for a strategy that
    updates at events only): implicit if stiff, else RK3 if the period is
    at most ``SAMPLED_PERIOD``, else RK5."""
    if name != "auto":
        return name
    if fastest_rate(plant) > STIFF_RATE:
        return IMPLICIT
    if update_period is not None and 0.0 < update_period <= SAMPLED_PERIOD:
        return SAMPLED
    return EXPLICIT
