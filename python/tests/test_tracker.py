"""kinefit.Tracker: frame by frame gives what track() gives on the whole trial."""
import numpy as np
import pytest

import kinefit


def test_step_by_step_equals_track(synth_trial):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    rec = kinefit.read(str(synth_trial))
    whole = kinefit.track(model, rec)
    tracker = kinefit.Tracker(model, rec.labels, rec.rate)
    rows = np.array([tracker.step(frame, t) for frame, t in zip(rec.markers, rec.times)])
    assert tracker.frames == len(rec.times)
    # Same solver, same warm starts, same first-frame assembly: the same solution to
    # within the solver's convergence tolerance.
    np.testing.assert_allclose(rows, whole.coordinates, rtol=0, atol=1e-7)
    last = tracker.last_frame
    assert last["termination"] in ("converged", "max_iterations", "step_too_small")
    assert last["max_position_error_m"] < 0.005 and last["solve_us"] > 0 and not last["failed"]
    # Without times: 1/rate apart, the same result.
    tracker.reset()
    again = np.array([tracker.step(frame) for frame in rec.markers[:20]])
    np.testing.assert_allclose(again, rows[:20], rtol=0, atol=1e-7)


def test_tracker_refuses_bad_input(synth_trial):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    rec = kinefit.read(str(synth_trial))
    with pytest.raises(ValueError, match="the data's sensor 'Nope' is not a sensor of model 'lower-limb'"):
        kinefit.Tracker(model, ["Nope"] + rec.labels[1:], rec.rate)
    with pytest.raises(ValueError, match="need the whole trial"):
        kinefit.Tracker(model, rec.labels, rec.rate, fill_gaps=0.1)
    with pytest.raises(ValueError, match="--solver must be lm or penalty"):
        kinefit.Tracker(model, rec.labels, rec.rate, solver="x")
    tracker = kinefit.Tracker(model, rec.labels, rec.rate)
    with pytest.raises(ValueError, match=r"shape \(15, 3\)"):
        tracker.step(rec.markers[0, :5])
    tracker.step(rec.markers[0], 1.0)
    with pytest.raises(ValueError, match="after the previous"):
        tracker.step(rec.markers[1], 1.0)
