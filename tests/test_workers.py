"""Worker pools: results of every item whatever order they finish in, and
a run that kills its process becomes that item's crash result only."""

from __future__ import annotations

from seacd_drake.studies.workers import resilient_map

#: builtin eval pickles by name, so this works with fork and spawn alike
KILL = "__import__('os')._exit(3)"


def test_a_crashing_item_is_reported_and_the_others_still_run():
    items = ["1 + 1", KILL, "2 * 3", "sum(range(5))", KILL, "7"]
    results = dict(resilient_map(eval, items, 2, on_crash=lambda item: "crashed",
                                 order=[5, 4, 3, 2, 1, 0]))
    assert results == {0: 2, 1: "crashed", 2: 6, 3: 10, 4: "crashed", 5: 7}


def test_without_crashes_every_item_once():
    items = [f"{i} * {i}" for i in range(7)]
    pairs = list(resilient_map(eval, items, 2, on_crash=lambda item: None))
    assert sorted(pairs) == [(i, i * i) for i in range(7)]
