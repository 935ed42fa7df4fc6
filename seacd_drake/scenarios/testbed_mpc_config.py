"""Fields of the MPC on the test bed: the shared ``mpc`` part, test-bed defaults.

The test-bed MPC (``controllers/mpc/testbed.py``) runs on the bench's 5 ms
controller clock and plans the caliper lever (or, with ``testbed_damper =
mr``, the MR damper's yield stress); these are the shared
:class:`~seacd_drake.scenarios.mpc_config.MpcConfig` fields with the test
bed's defaults (its QPs solved by DAQP, warm-started), plus ``servo_aware``
(plan with the servo's lag, or as if the lever followed at once: the
comparison that shows what the lag costs) and ``kick_margin`` (a
predicted stuck joint keeps the grip the PID's encoder-line kicks need).
The damping weight (500 deg²·s per second of full lever) was chosen on
seeds 0 and 2 among 100, 200, 300, 500, 1000, 2000, on the bench's
calibration before the present one: the largest error after the crossing
moved by about 1.5° between them (as much as from seed to seed), the
effort stayed below 0.12 s. On the present defaults it gives 9.6-10.2° and
0.335-0.361 s of effort over seeds 0-4 (``python benchmarks/mpc_targets.py
--part testbed``; 9.0-11.1° and 0.322-0.375 s with the former OSQP
solver); it was not re-chosen.
"""

import dataclasses as dc

from seacd_drake.scenarios.config import param
from seacd_drake.scenarios.mpc_config import QP_SOLVERS, MpcConfig


@dc.dataclass
class TestbedMpcConfig(MpcConfig):
    """The MPC on the test bed (see ``controllers/mpc/testbed.py``)."""

    mpc_period: float = param(
        0.005,
        "s",
        "control period (one plan per period; the test bed's control_period)",
        gt=0.0,
        le=1.0,
    )
    damping_weight: float = param(
        500.0,
        "deg²·s per s",
        "cost of one second of full lever (effort): "
        "what keeps the joint compliant when precision is not at stake",
        ge=0.0,
    )
    qp_solver: str = param(
        "daqp-direct",
        "",
        "QP backend: daqp-direct (DAQP, warm-started, exact), osqp "
        "(direct, refactors every QP) or a qpsolvers backend (cross-checks)",
        choices=QP_SOLVERS,
    )
    max_iter: int = param(
        400, "iterations", "iteration limit per QP of DAQP or OSQP (deterministic)", ge=1
    )
    qp_tolerance: float = param(
        1e-3,
        "",
        "OSQP absolute and relative tolerance (lever levels in [0, 1]: "
        "1e-3 is 0.06° of servo travel)",
        gt=0.0,
        le=1.0,
    )
    kick_margin: bool = param(
        True,
        "",
        "a predicted stuck joint must also hold the PID's duty kick of "
        "one arm-encoder line (false: only the continuous PID's torques)",
    )
    servo_model: str = param(
        "actual",
        "",
        "the servo the prediction assumes: the scenario's own travel "
        "and dead time (actual) or the data sheet's, 60° in 0.2 s and no dead time "
        "(datasheet: a robustness study that varies the servo)",
        choices=("actual", "datasheet"),
    )
    servo_aware: bool = param(
        True,
        "",
        "predict the caliper servo's rate limit and delay, or with "
        "testbed_damper = mr the coil driver's lag (false: plan as if the lever "
        "or the yield stress followed its command at once)",
    )
