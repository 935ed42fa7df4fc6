"""Memory of runs: a finished run leaves its simulator to the garbage
collector."""

from __future__ import annotations

import gc
import weakref

import seacd_drake.simulation.experiment as experiment
from seacd_drake.scenarios import make_scenario


def test_a_finished_run_releases_its_simulator(monkeypatch):
    made: list[weakref.ref] = []
    make = experiment.make_simulator

    def tracked(*args, **kwargs):
        simulator = make(*args, **kwargs)
        made.append(weakref.ref(simulator))
        return simulator

    monkeypatch.setattr(experiment, "make_simulator", tracked)
    run = experiment.simulate(make_scenario("ideal", overrides=["duration=2"]), "passive")
    assert run.status == "ok" and len(made) == 1
    gc.collect()
    # the monitor (a Python callable held by C++) referred back to the
    # simulator: a cycle the collector cannot see, kept for the process's life
    assert made[0]() is None
