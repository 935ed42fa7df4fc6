"""The MPC's effort budget (`EffortWindow`) against hand computations.

The window is ``[start, start + length)``; a controller period ``[t0, t0 +
dt)`` counts the fraction of it inside (exactly 1 or 0 for a period wholly
inside or outside, else the overlap over ``dt``); a period may damp while
budget is left or when it lies wholly outside; the level applied is clipped
to what is left, so the full-damping seconds spent never exceed the budget.
Found by mutation testing (benchmarks/mutation.py): the MPC runs of
tests/test_mpc.py never had a period straddle an edge of the window.
"""

from __future__ import annotations

import math

import pytest

from seacd_drake.controllers.mpc.controller import EffortWindow

WINDOW = EffortWindow(start=1.0, length=4.0, budget=0.25)


@pytest.mark.parametrize(
    "t0, dt, expected",
    [
        (2.0, 0.5, 1.0),  # inside
        (1.0, 0.5, 1.0),  # starts at the window's start
        (4.5, 0.5, 1.0),  # ends at the window's end
        (5.0, 0.5, 0.0),  # starts at the end: [start, end) is half-open
        (0.5, 0.5, 0.0),  # ends at the start
        (6.0, 0.5, 0.0),  # after
        (0.0, 0.25, 0.0),  # before
        (0.75, 0.5, 0.5),  # straddles the start: [1, 1.25) of [0.75, 1.25)
        (4.75, 0.5, 0.5),  # straddles the end: [4.75, 5) of [4.75, 5.25)
        (0.875, 0.5, 0.75),  # [1, 1.375) of [0.875, 1.375)
        (4.875, 0.5, 0.25),  # [4.875, 5) of [4.875, 5.375)
        (0.0, 8.0, 0.5),  # the whole window inside the period: 4 of 8 s
    ],
)
def test_fraction_of_a_period_inside_the_window(t0, dt, expected):
    assert WINDOW.fraction(t0, dt) == expected


def test_a_short_window_inside_or_at_the_end_of_one_period():
    """A window shorter than the period: the overlap, wherever it lies."""
    short = EffortWindow(start=1.0, length=0.25, budget=1.0)
    assert short.fraction(0.5, 2.0) == 0.125  # the whole window: 0.25 of 2 s
    assert short.fraction(1.125, 0.25) == 0.5  # [1.125, 1.25) of [1.125, 1.375)
    assert short.fraction(0.875, 0.25) == 0.5  # [1, 1.125) of [0.875, 1.125)


def test_a_period_wholly_inside_is_exactly_one_whatever_the_rounding():
    """0.7 + 0.1 - 0.7 is 0.09999999999999987 in binary: the overlap formula
    would give a fraction below 1 where the period lies wholly inside,
    starting at the window's start or ending at its end."""
    assert (0.7 + 0.1) - 0.7 < 0.1  # the rounding the rule must not see
    assert EffortWindow(0.7, 4.0, 1.0).fraction(0.7, 0.1) == 1.0
    assert EffortWindow(0.0, 0.7 + 0.1, 1.0).fraction(0.7, 0.1) == 1.0


def test_a_fraction_never_exceeds_one():
    """A period starting one ulp before the window: the overlap computed in
    binary exceeds dt (by rounding of t0 + dt); the fraction stays 1."""
    t0 = 0.0061417149879627875
    start = math.nextafter(t0, 1.0)
    assert (t0 + 0.01) - start > 0.01  # the rounding
    assert EffortWindow(start, 4.0, 1.0).fraction(t0, 0.01) == 1.0


@pytest.mark.parametrize(
    "spent, fraction, allowed",
    [
        (0.0, 1.0, True),
        (0.125, 0.5, True),  # budget left
        (0.25, 1.0, False),  # all spent: exactly the budget
        (0.25, 0.5, False),
        (0.25, 0.0, True),  # but a period wholly outside may damp
        (0.5, 0.5, False),  # overspent (cannot happen; refused all the same)
        (0.5, 0.0, True),
    ],
)
def test_a_period_may_damp_while_budget_is_left_or_wholly_outside(spent, fraction, allowed):
    assert WINDOW.allows_damping(spent, fraction) is allowed


def test_spend_clips_the_level_to_what_is_left():
    dt = 0.125
    # 0.25 s left: a full period at level 1 costs 0.125
    assert WINDOW.spend(1.0, 0.0, 1.0, dt) == (1.0, 0.125)
    # 0.0625 s left: level 0.5 for a full period, which spends exactly the rest
    assert WINDOW.spend(1.0, 0.1875, 1.0, dt) == (0.5, 0.25)
    # half the period inside: half the cost, so level 1 fits 0.0625 s
    assert WINDOW.spend(1.0, 0.1875, 0.5, dt) == (1.0, 0.25)
    # outside the window: no clip, no cost
    assert WINDOW.spend(0.75, 0.25, 0.0, dt) == (0.75, 0.25)
    # overspent: nothing left, level 0
    assert WINDOW.spend(1.0, 0.5, 1.0, dt) == (0.0, 0.5)


def test_no_budget_spends_but_never_clips():
    free = EffortWindow(1.0, 4.0, math.inf)
    assert free.spend(0.75, 10.0, 0.5, 0.25) == (0.75, 10.0 + 0.75 * 0.5 * 0.25)
    assert free.allows_damping(1e9, 1.0)


def test_the_budget_is_kept_over_a_run_of_periods():
    """Level 1 asked every period of 1/64 s over [0, 6): the window [1, 5)
    spends exactly the budget (the first 0.25 s inside it) and no more; the
    periods outside keep their level."""
    dt, spent, applied = 1.0 / 64, 0.0, []
    for k in range(6 * 64):
        t0 = k * dt
        fraction = WINDOW.fraction(t0, dt)
        level = 1.0 if WINDOW.allows_damping(spent, fraction) else 0.0
        level, spent = WINDOW.spend(level, spent, fraction, dt)
        applied.append(level)
    assert spent == 0.25
    inside_until = int((1.0 + 0.25) * 64)  # 16 full periods from 1 s
    assert applied[:inside_until] == [1.0] * inside_until
    assert applied[inside_until : 5 * 64] == [0.0] * (5 * 64 - inside_until)
    assert applied[5 * 64 :] == [1.0] * 64
