"""Fields of the clipped-LQR damper strategy, a part shared by scenario kinds.

A scenario that offers ``clipped-lqr`` holds one :class:`LqrConfig` as its
field ``lqr``; a scenario without one gets these defaults. The leaf names
are ``--set`` keys, unique within every scenario that includes this part.
"""

import dataclasses as dc

from seacd_drake.scenarios.config import param


@dc.dataclass
class LqrConfig:
    """LQR on the fully active damper, clipped to what the damper can do.

    Cost ``integral of q_e*e^2 + q_edot*edot^2 + r*u^2``, with ``u`` the
    active damper torque (N·m). The defaults give the ideal scenario's
    unconstrained loop a damping ratio of about 0.79 (from 0.05).
    """

    lqr_error_weight: float = param(1.0, "1/rad²", "q_e, weight of e²", ge=0.0)
    lqr_rate_weight: float = param(1.0, "s²/rad²", "q_edot, weight of edot²", ge=0.0)
    lqr_torque_weight: float = param(1e-3, "1/(N·m)²", "r, weight of u²", gt=0.0)
    lqr_period: float = param(
        2e-3, "s", "control period (sampled controller, 500 Hz)", gt=0.0, le=1.0
    )
