"""kinefit.calibrate: the CLI's subject model from the same exercises, and its messages."""
import re

import numpy as np
import pytest

import kinefit
from conftest import run_cli


@pytest.fixture(scope="module")
def exercises(tmp_path_factory):
    root = tmp_path_factory.mktemp("calib")
    paths = []
    for motion in ("hips", "knees", "ankles"):
        out = root / motion
        run_cli("synth", "--model", "lower-limb", "--sensors", "v3-clusters", "--motion", "calib-" + motion, "--rate", "50",
                "--noise-mm", "0.5", "-o", out)
        paths.append(out)
    return root, paths


def strip_comments(yaml):
    return "\n".join(line for line in yaml.splitlines() if not line.startswith("#"))


def assert_same_yaml(ours, theirs):
    """The same text, numbers equal to 1e-12 (the two paths may sum in another order: the
    last bit of a rotation entry can differ)."""
    def tokens(text):
        return re.findall(r"[-+]?\d+\.?\d*(?:e[-+]?\d+)?|[^\s\d.+-]+|\S", strip_comments(text))
    a, b = tokens(ours), tokens(theirs)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        try:
            assert abs(float(x) - float(y)) <= 1e-12, (x, y)
        except ValueError:
            assert x == y


def test_python_and_cli_calibrate_the_same_model(exercises):
    root, paths = exercises
    run_cli("calibrate", "--model", "lower-limb", "--sensors", "v3-clusters", "--data", *paths, "-o", root / "subject.yaml",
            "--name", "lower-limb")  # the CLI names a model after its file; Python keeps the generic name
    generic = kinefit.Model.load("lower-limb", sensors="v3-clusters")
    result = kinefit.calibrate(generic, [kinefit.read(str(p)) for p in paths])
    assert result.trusted and result.problems == []
    assert_same_yaml(result.model.to_yaml(), (root / "subject.yaml").read_text())
    assert [j["name"] for j in result.joints] == generic.joints
    assert all(j["verdict"] in ("ok", "hinge-like: axis used") for j in result.joints)
    assert "joints" in result.report and "LHip" in result.table
    # The subject model tracks: its own exercise fits to about the noise.
    tracked = kinefit.track(result.model, kinefit.read(str(paths[0])))
    assert np.nanmean(tracked.marker_errors) < 0.002


def test_bad_calibration_options_raise_the_clis_message(exercises, tmp_path):
    root, paths = exercises
    generic = kinefit.Model.load("lower-limb", sensors="v3-clusters")
    recs = [kinefit.read(str(p)) for p in paths]
    for kwargs, args in [(dict(frame_selection="best"), ["--frame-selection", "best"]),
                         (dict(reference_exercise=4), ["--reference-exercise", "4"]),
                         (dict(landmarks="LKnee"), ["--landmark", "LKnee"]),
                         (dict(hinge_tolerance=2.0), ["--hinge-tolerance", "2"])]:
        with pytest.raises(ValueError) as e:
            kinefit.calibrate(generic, recs, **kwargs)
        _, _, stderr = run_cli("calibrate", "--model", "lower-limb", "--sensors", "v3-clusters", "--data", *paths, "-o",
                               tmp_path / "x.yaml", *args, expect=None)
        assert str(e.value) in stderr, kwargs
    with pytest.raises(ValueError, match="unknown option 'landmark'"):
        kinefit.calibrate(generic, recs, landmark="LKnee=A,B")
