"""kinefit.Model: loading, what it exposes, forward kinematics against the CLI's virtual data."""
import numpy as np
import pytest

import kinefit
from conftest import GAIT, need_shared


def read_mot(path):
    lines = path.read_text().splitlines()
    start = lines.index("endheader") + 1
    header = lines[start].split("\t")
    rows = np.array([[float(x) for x in line.split("\t")] for line in lines[start + 1:]])
    return header, rows


def test_builtins_and_structure():
    assert "lower-limb" in kinefit.Model.builtins()
    assert "v1-markers" in kinefit.Model.sensor_sets()
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    assert model.name == "lower-limb"
    assert model.segments[0] == "Pelvis" and len(model.segments) == 7
    assert model.joints == ["LHip", "LKnee", "LAnkle", "RHip", "RKnee", "RAnkle"]
    names = model.coordinate_names
    assert names[:6] == ["Pelvis_tx", "Pelvis_ty", "Pelvis_tz", "Pelvis_1", "Pelvis_2", "Pelvis_3"]
    assert model.coordinate_units[:3] == ["m", "m", "m"] and set(model.coordinate_units[3:]) == {"rad"}
    assert [c["name"] for c in model.coordinates] == names
    assert all(c["range"][0] <= c["default"] <= c["range"][1] for c in model.coordinates)
    assert len(model.markers) == 15 and "LThigh1" in model.markers
    thigh = next(s for s in model.sensors if s["name"] == "LThigh1")
    assert thigh["segment"] == "LThigh" and thigh["kind"] == "position"
    assert np.array(thigh["p_segment_sensor"]).shape == (3,)
    # The YAML round trip keeps the model.
    assert "LThigh1" in model.to_yaml()


def test_unknown_model_raises_value_error():
    with pytest.raises(ValueError, match="no-such-model"):
        kinefit.Model.load("no-such-model")


def test_forward_kinematics_reproduces_virtual_markers(exact_trial):
    """synth's markers are forward kinematics of truth.mot (no noise): the same numbers."""
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    header, truth = read_mot(exact_trial / "truth.mot")
    assert header[1:] == model.coordinate_names
    q = truth[:, 1:].copy()
    rad = np.array([u == "rad" for u in model.coordinate_units])
    q[:, rad] = np.radians(q[:, rad])
    fk = model.forward_kinematics(q)
    rec = kinefit.read(str(exact_trial))
    assert rec.labels == model.markers
    # truth.mot holds 12 significant digits of degrees: about 1e-13 rad, far below 1 nm.
    np.testing.assert_allclose(fk["markers"], rec.markers, atol=1e-9, rtol=0)
    # One frame at a time gives the same as the batch.
    one = model.forward_kinematics(q[40])
    np.testing.assert_array_equal(one["p_world_segment"], fk["p_world_segment"][40])
    assert fk["R_world_segment"].shape == (len(q), 7, 3, 3)
    R = fk["R_world_segment"][40]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    assert fk["p_world_joint"].shape == (len(q), 6, 3)


def test_reference_posture_puts_the_pelvis_at_its_default_height():
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    q = model.reference_coordinates()
    fk = model.forward_kinematics(q)
    np.testing.assert_allclose(fk["p_world_segment"][0], q[:3], atol=1e-15)
    np.testing.assert_allclose(fk["R_world_segment"][0], np.eye(3), atol=1e-15)


def test_forward_kinematics_refuses_bad_q():
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    n = len(model.coordinate_names)
    with pytest.raises(ValueError, match=rf"shape \({n},\)"):
        model.forward_kinematics(np.zeros(n + 1))
    q = np.zeros(n)
    q[7] = np.nan
    with pytest.raises(ValueError, match="LHip_2"):
        model.forward_kinematics(q)


def test_osim_model_loads():
    osim = need_shared(GAIT / "subject01_simbody.osim")
    model = kinefit.Model.load(str(osim))
    assert "pelvis" in model.segments
    assert "knee_angle_r" in model.coordinate_names
    assert len(model.markers) > 30
