"""Fields of the MPC damper controller, a part shared by every scenario kind.

Each scenario that offers the ``mpc`` strategy holds one :class:`MpcConfig`
as its field ``mpc``; the leaf names below are its ``--set`` keys, so they
must stay unique within every scenario that includes this part.
"""

import dataclasses as dc

from seacd_drake.scenarios.config import param

#: QP backends: ``daqp-direct`` (the damper-torque MPC's default: DAQP's dual
#: active set on one warm-started ``daqp.Model``, compiled preparation and
#: KKT certificate, OSQP for a piece DAQP leaves uncertified); ``osqp`` is the
#: package used directly (set up once, updated and warm-started every step,
#: with its own active-set shortcut); the others go through ``qpsolvers`` (a
#: new problem every step: for cross-checks, not for speed).
QP_SOLVERS = (
    "osqp",
    "daqp-direct",
    "clarabel",
    "daqp",
    "proxqp",
    "piqp",
    "highs",
    "quadprog",
    "cvxopt",
    "ecos",
    "scs",
    "qpsolvers-osqp",
)


TERMINAL_COSTS = ("best-constant", "locked", "passive", "none")


@dc.dataclass
class MpcConfig:
    """Receding-horizon QP over the damper torque (see ``controllers/mpc/controller.py``)."""

    horizon: int = param(40, "steps", "prediction horizon N", ge=1, le=2000)
    mpc_period: float = param(1e-3, "s", "control period (one QP per period)", gt=0.0, le=1.0)
    error_weight: float = param(1.0, "1", "weight of the arm-motor error, cost in deg²·s", ge=0.0)
    tracking_weight: float = param(
        0.0, "1", "weight of the arm-to-command error, cost in deg²·s", ge=0.0
    )
    damping_weight: float = param(
        0.0, "deg²·s per s", "cost of one second of full damping (effort)", ge=0.0
    )
    effort_budget: float = param(
        0.0,
        "s",
        "hard budget of full-damping seconds over the metrics window "
        "after the move starts (0: no budget)",
        ge=0.0,
    )
    terminal_cost: str = param(
        "best-constant",
        "",
        "cost-to-go after the horizon (Lyapunov equation) "
        "with the damper held at the constant level that best does the planned "
        "move (best-constant), at its highest (locked) or lowest (passive) "
        "setting, or none",
        choices=TERMINAL_COSTS,
    )
    preview: bool = param(True, "", "predict with the planned motor motion (false: motor held)")
    qp_solver: str = param(
        "osqp",
        "",
        "QP backend (daqp-direct: warm-started DAQP, the default of the "
        "ideal, impact and mr scenarios; osqp direct; others through qpsolvers)",
        choices=QP_SOLVERS,
    )
    max_iter: int = param(
        400, "iterations", "OSQP (and DAQP) iteration limit per solve (deterministic)", ge=1
    )
    qp_tolerance: float = param(
        1e-4,
        "",
        "OSQP absolute and relative tolerance (scaled problem)",
        gt=0.0,
        le=1.0,
    )
    solve_time_limit: float = param(
        0.0,
        "s",
        "OSQP (and DAQP) wall-clock limit per solve (0: off; makes runs non-deterministic)",
        ge=0.0,
    )
    qp_active_set: bool = param(
        True,
        "",
        "osqp: first try the active sets of no extra torque, of full "
        "level and of the previous period's solution (shifted), each kept only "
        "if the KKT conditions hold to 1e-7; OSQP solves the rest",
    )
    sign_iterations: int = param(
        3,
        "",
        "QPs per step at most: re-solve while the predicted sign "
        "pattern of the relative velocity changes",
        ge=1,
        le=50,
    )
    # The prediction model's own constants: a controller designed for the
    # nominal joint meets a plant that differs from it (robustness studies
    # sample the plant's Jl and k and fix these at the nominal values).
    model_Jl: float = param(  # noqa: N815 (the thesis symbol, as Jl)
        0.0,
        "kg·m²",
        "arm inertia of the MPC's prediction model (0: the plant's own Jl)",
        ge=0.0,
    )
    model_k: float = param(
        0.0,
        "N·m/rad",
        "spring rate of the MPC's prediction model (0: the plant's own k)",
        ge=0.0,
    )

    def model_inertia(self, plant_Jl: float) -> float:
        """The arm inertia the prediction uses."""
        return self.model_Jl or plant_Jl

    def model_stiffness(self, plant_k: float) -> float:
        """The spring rate the prediction uses."""
        return self.model_k or plant_k


def damper_torque_mpc() -> MpcConfig:
    """The damper-torque MPC's defaults (ideal and impact scenarios): the
    shared fields, solved with ``daqp-direct`` (replaying the 20 s ideal
    run's periods: 13.7 µs per solve against the osqp backend's 31.4 µs,
    same first torques to 4e-8 N·m; ``benchmarks/mpc_peers.py``). The test
    bed keeps ``osqp``: its lever QP has no daqp-direct path."""
    return MpcConfig(qp_solver="daqp-direct")
