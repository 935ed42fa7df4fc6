"""ErrorCrossingDetector on a bare owner system: the arming rule, the step
the detector asks for (a Newton prediction of the zero, in closed form) and
the direction of a crossing, with ``[e, edot]`` fixed on its input port."""

from __future__ import annotations

import math

import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem

from seacd_drake.systems.crossings import APPROACH, FINAL_BRACKET, ErrorCrossingDetector

THRESHOLD = 0.02


class Owner(LeafSystem):
    """A system whose only job is to own a detector of its input ``[e, edot]``."""

    def __init__(self) -> None:
        super().__init__()
        port = self.DeclareVectorInputPort("error", 2)
        self.seen: list[bool] = []
        self.detector = ErrorCrossingDetector(
            self, port, THRESHOLD, lambda context, state, rising: None
        )
        self.detector.add_listener(lambda t, rising: self.seen.append(rising))


def context_at(e: float, edot: float, armed: bool | None = None, t: float = 2.0):
    owner = Owner()
    context = owner.CreateDefaultContext()
    owner.get_input_port(0).FixValue(context, [e, edot])
    context.SetTime(t)
    if armed is not None:
        context.get_mutable_discrete_state(0).SetAtIndex(0, 1.0 if armed else 0.0)
    return owner, context


def test_threshold_must_be_positive():
    with pytest.raises(ValueError, match=r"^crossing threshold = 0 must be > 0 rad$"):
        ErrorCrossingDetector(Owner(), None, 0, lambda *a: None)


@pytest.mark.parametrize(
    "e, edot, expected",
    [
        (-1.0, 2.0, 2.0 + APPROACH * 0.5),  # closing in: 0.99 of the way to the zero
        (-FINAL_BRACKET, 1.0, 2.0 + APPROACH * FINAL_BRACKET),  # not yet nearer than it
        (-2e-8, 1.0, 2.0 + 4e-8),  # nearer: just past the zero, twice as far
        (-1e-9, 1.0, 2.0 + FINAL_BRACKET),  # but no nearer than the bracket
        (0.0, 1.0, math.inf),  # at zero
        (-1.0, 0.0, math.inf),  # at rest
        (1.0, 2.0, math.inf),  # moving away
    ],
)
def test_next_stop_time_is_the_newton_prediction(e, edot, expected):
    owner, context = context_at(e, edot, armed=True)
    assert owner.detector.next_stop_time(context) == pytest.approx(expected, rel=1e-15, abs=0)


def test_a_disarmed_detector_asks_for_no_stop_and_has_no_witness():
    owner, context = context_at(-1.0, 2.0, armed=False)
    assert owner.detector.next_stop_time(context) == math.inf
    assert owner.detector.witnesses(context) == []


@pytest.mark.parametrize("e, armed", [(THRESHOLD, True), (0.5 * THRESHOLD, False)])
def test_armed_at_initialization_from_the_threshold_on(e, armed):
    owner, context = context_at(e, 0.0)
    simulator = Simulator(owner, context)
    simulator.Initialize()
    assert (context.get_discrete_state(0).GetAtIndex(0) > 0.5) == armed
    assert len(owner.detector.witnesses(context)) == int(armed)


def test_rearmed_per_step_once_the_error_reaches_the_threshold():
    owner, context = context_at(THRESHOLD, 0.0, armed=False)
    state = context.get_mutable_state()
    owner.detector._on_step_rearm(context, state)
    assert context.get_discrete_state(0).GetAtIndex(0) == 1.0


@pytest.mark.parametrize(
    "e, edot, rising",
    [
        (-1.0, 0.5, True),  # the rate decides where it is nonzero
        (1.0, -0.5, False),
        (-1.0, 1.0, True),
        (1.0, 0.0, True),  # at rest: the side it lands on decides
        (0.5, 0.0, True),
        (0.0, 0.0, True),
        (-0.5, 0.0, False),
    ],
)
def test_direction_of_a_crossing(e, edot, rising):
    owner, context = context_at(e, edot, armed=True)
    owner.detector._on_crossing(context, None, context.get_mutable_state())
    assert owner.seen == [rising]
    assert context.get_discrete_state(0).GetAtIndex(0) == 0.0  # disarmed until rearmed
