"""track_many and the GIL: parallel trials give the serial results, and heavy calls let
other Python threads run. How much two threads gain on two cores is a speed figure:
bench/python_bench.py --threads measures it (bench/RESULTS.md), no test times it."""
import threading
import time

import numpy as np
import pytest

import kinefit


def long_trial(rec, repeats):
    """The trial played `repeats` times in a row: a call long enough to observe."""
    markers = np.concatenate([rec.markers] * repeats)
    return markers, rec.labels, rec.rate


def test_track_many_equals_track(synth_trial):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    rec = kinefit.read(str(synth_trial))
    trials = [rec, (rec.markers[:100], rec.labels, rec.rate), (rec.markers[50:], rec.labels, rec.rate)]
    results = kinefit.track_many(model, trials, threads=2, smooth=0.5)
    assert len(results) == 3
    for trial, got in zip(trials, results):
        want = kinefit.track(model, trial, smooth=0.5) if isinstance(trial, kinefit.Recording) else \
            kinefit.track(model, *trial, smooth=0.5)
        np.testing.assert_array_equal(got.coordinates, want.coordinates)
    with pytest.raises(ValueError, match=r"trials\[1\]"):
        kinefit.track_many(model, [rec, (rec.markers, rec.labels[:3], rec.rate)])


def test_track_releases_the_gil(synth_trial):
    """While track() runs in one thread, a pure-Python loop in this one keeps counting.
    With the GIL held for the whole call it could not advance at all until the call
    returned (the interpreter switches threads only between bytecodes)."""
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    rec = kinefit.read(str(synth_trial))
    trial = long_trial(rec, 8)
    done = threading.Event()
    window = {}

    def work():
        window["start"] = time.perf_counter()
        kinefit.track(model, *trial)
        window["end"] = time.perf_counter()
        done.set()

    ticks = []
    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
    worker.join()
    inside = [t for t in ticks if window["start"] < t < window["end"]]
    duration = window["end"] - window["start"]
    assert duration > 0.05, "the call is too short to observe"
    # The loop ran during the call: many ticks spread over it, not one burst at its end.
    assert len(inside) > 1000
    assert inside[0] - window["start"] < 0.5 * duration and window["end"] - inside[-1] < 0.5 * duration
