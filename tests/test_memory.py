"""Memory of runs: the recorder stores its samples in growing numpy blocks
(not one Python object per sample), and a finished run leaves its
simulator to the garbage collector."""

from __future__ import annotations

import gc
import weakref

import numpy as np

import seacd_drake.simulation.experiment as experiment
from seacd_drake.scenarios import make_scenario
from seacd_drake.systems.recording import (
    INITIAL,
    STEP_END,
    STEP_START,
    SampleBuffer,
    SampleRecorder,
)


def test_the_sample_buffer_keeps_every_row_through_its_growths():
    rng = np.random.default_rng(3)
    rows = rng.normal(size=(1000, 4))
    buffer = SampleBuffer(4, capacity=3)
    for row in rows:
        buffer.next_row()[:] = row
    assert len(buffer) == 1000
    assert np.array_equal(buffer.view(), rows)
    assert np.array_equal(buffer.last(), rows[-1])
    # amortized doubling: 3 * 2**9 = 1536 rows allocated for 1000
    assert buffer._data.shape == (1536, 4)


def test_an_empty_sample_buffer_is_a_zero_row_array():
    buffer = SampleBuffer(5)
    assert buffer.view().shape == (0, 5)
    assert buffer.last() is None


def test_the_trace_brackets_every_step_with_its_two_samples():
    scenario = make_scenario("ideal", overrides=["duration=3"])
    run = experiment.simulate(scenario, "bang-bang")
    trace = run.trace
    steps = run.stats["integrator_steps"]
    # Initialize publishes the per-step publish too: one end sample at t = 0
    assert list(trace.kind[:2]) == [INITIAL, STEP_END] and trace.time[1] == 0.0
    pairs = (trace.kind.size - 2) // 2
    assert np.array_equal(trace.kind[2:], np.tile([STEP_START, STEP_END], pairs))
    # the integrator also counts the steps witness isolation re-integrated
    assert 0 < pairs <= steps
    assert np.all(np.diff(trace.time) >= 0)
    assert trace.time[-1] == run.stats["simulated_s"]
    for column in trace.columns.values():
        assert column.shape == trace.time.shape and column.flags.owndata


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


def test_clear_records_drops_the_samples_but_not_the_runs_trace():
    run = experiment.simulate(make_scenario("ideal", overrides=["duration=3"]), "bang-bang")
    samples = run.trace.time.size
    assert samples > 100
    run.built.clear_records()
    assert run.built.trace().time.size == 0 and run.built.trace().crossing_times.size == 0
    assert run.built.recorder._rows._data.shape[0] == 1
    assert run.trace.time.size == samples  # the result keeps its own copy


def test_a_cleared_sample_recorder_is_empty():
    recorder = SampleRecorder(["a", "b"], period=0.1)
    recorder.clear()
    assert {name: values.shape for name, values in recorder.samples().items()} == {
        "t": (0,),
        "a": (0,),
        "b": (0,),
    }
