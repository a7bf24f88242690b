"""kinefit.track: the CLI's coordinates, the ground truth, the CLI's messages for bad input."""
import numpy as np
import pytest

import kinefit
from conftest import GAIT, need_shared, read_csv, run_cli


def cli_angles(out_dir, names):
    """The CLI's joint_angles.csv (degrees for angles) as radians and metres in `names` order."""
    header, rows = read_csv(out_dir / "joint_angles.csv")
    return rows[:, 0], rows[:, [header.index(n) for n in names]]


def as_file_units(result):
    q = np.array(result.coordinates)
    rad = np.array([u == "rad" for u in result.coordinate_units])
    q[:, rad] = np.degrees(q[:, rad])
    return q


def test_python_and_cli_give_the_same_coordinates_on_a_virtual_trial(synth_trial, tmp_path):
    run_cli("ik", "--model", "lower-limb", "--sensors", "v1-markers", "--data", synth_trial, "-o", tmp_path / "ik", "--no-report",
            "--angles", "bryant")
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    result = kinefit.track(model, kinefit.read(str(synth_trial)))
    times, cli = cli_angles(tmp_path / "ik", result.coordinate_names)
    np.testing.assert_allclose(result.times, times, rtol=1e-9)
    # joint_angles.csv holds 10 significant digits.
    np.testing.assert_allclose(as_file_units(result), cli, rtol=1e-9, atol=1e-9)
    # The same trial as plain arrays: the same numbers.
    rec = kinefit.read(str(synth_trial))
    again = kinefit.track(model, rec.markers, rec.labels, rec.rate)
    np.testing.assert_allclose(again.coordinates, result.coordinates, rtol=0, atol=1e-12)


def test_coordinates_follow_the_ground_truth(synth_trial):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    result = kinefit.track(model, kinefit.read(str(synth_trial)))
    lines = (synth_trial / "truth.mot").read_text().splitlines()
    start = lines.index("endheader") + 1
    header = lines[start].split("\t")
    truth = np.array([[float(x) for x in line.split("\t")] for line in lines[start + 1:]])
    assert len(truth) == len(result.times)
    for name in ("LHip_1", "LKnee_3", "RKnee_3", "RAnkle_3"):
        err = np.degrees(result.coordinates[:, result.coordinate_names.index(name)]) - truth[:, header.index(name)]
        # 1 mm marker noise on segments ~0.1 m apart: about a degree; a wrong solve is tens.
        assert np.sqrt(np.mean(err ** 2)) < 1.5, name
    k = result.sensor_names.index("LThigh1")
    gap = (result.times >= 3.0 - 1e-9) & (result.times <= 3.5 + 1e-9)
    assert np.isnan(result.marker_errors[gap, k]).all()
    assert np.nanmax(result.marker_errors) < 0.005
    assert not result.flags["failed"].any()
    summary = result.summary
    assert summary["frames"] == len(result.times)
    assert result.coordinates.flags.writeable is False
    # The segment poses are forward kinematics of the coordinates (joint-coordinate solver).
    fk = model.forward_kinematics(result.coordinates)
    np.testing.assert_allclose(result.segment_poses[:, :, :3, 3], fk["p_world_segment"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(result.segment_poses[:, :, :3, :3], fk["R_world_segment"], rtol=0, atol=1e-9)
    assert np.isnan(result.orientation_errors).all(), "markers measure no orientation"
    assert len(result.iterations) == len(result.solve_us) == len(result.times) and result.compute_s > 0


def test_to_pandas(synth_trial):
    pd = pytest.importorskip("pandas")
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    result = kinefit.track(model, kinefit.read(str(synth_trial)))
    frame = result.to_pandas(degrees=True)
    assert isinstance(frame, pd.DataFrame)
    assert frame.index.name == "time_s" and len(frame) == len(result.times)
    np.testing.assert_allclose(frame["LKnee_3_deg"], np.degrees(result.coordinates[:, result.coordinate_names.index("LKnee_3")]))
    assert frame["failed"].dtype == bool


def test_python_and_cli_agree_on_the_gait2354_walk(tmp_path):
    trc = need_shared(GAIT / "subject01_walk1.trc")
    # Exit 4: the generic model fits some frames of this subject poorly (flagged, outputs complete).
    code, _, _ = run_cli("ik", "--model", "lower-limb", "--map", "gait2354", "--data", trc, "-o", tmp_path / "walk", "--no-report",
                         "--angles", "bryant", expect=None)
    assert code in (0, 4)
    result = kinefit.track(kinefit.Model.load("lower-limb"), kinefit.read(str(trc)), map="gait2354")
    times, cli = cli_angles(tmp_path / "walk", result.coordinate_names)
    np.testing.assert_allclose(result.times, times, rtol=1e-9)
    np.testing.assert_allclose(as_file_units(result), cli, rtol=1e-9, atol=1e-9)
    assert result.notes, "the map's placement notes"
    assert (code == 4) == bool(result.flags["poor"].any() or result.flags["failed"].any())


BAD_OPTIONS = [
    (dict(solver="newton"), ["--solver", "newton"]),
    (dict(locks="LKnee:9"), ["--lock", "LKnee:9"]),
    (dict(locks=["LKnee:3:hard@2-1"]), ["--lock", "LKnee:3:hard@2-1"]),
    (dict(dropout_policy="keep"), ["--dropout-policy", "keep"]),
    (dict(robust="tukey"), ["--robust", "tukey"]),
    (dict(resample=1e5), ["--rate", "100000"]),
    (dict(smooth=200), ["--smooth", "200"]),
]


@pytest.mark.parametrize("kwargs,args", BAD_OPTIONS)
def test_bad_options_raise_the_clis_message(synth_trial, tmp_path, kwargs, args):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    with pytest.raises(ValueError) as e:
        kinefit.track(model, kinefit.read(str(synth_trial)), **kwargs)
    _, _, stderr = run_cli("ik", "--model", "lower-limb", "--sensors", "v1-markers", "--data", synth_trial, "-o",
                           tmp_path / "bad", "--no-report", *args, expect=None)
    assert str(e.value) in stderr


def test_unknown_labels_and_wrong_shapes_raise(synth_trial):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    rec = kinefit.read(str(synth_trial))
    labels = list(rec.labels)
    labels[3] = "LThigh9"
    with pytest.raises(ValueError, match="the data's sensor 'LThigh9' is not a sensor of model 'lower-limb'; did you mean"):
        kinefit.track(model, rec.markers, labels, rec.rate)
    with pytest.raises(ValueError, match=r"shape \(frames, markers, 3\)"):
        kinefit.track(model, rec.markers[:, :, :2], rec.labels, rec.rate)
    with pytest.raises(ValueError, match="one label per marker"):
        kinefit.track(model, rec.markers, rec.labels[:-1], rec.rate)
    with pytest.raises(ValueError, match="rate must be"):
        kinefit.track(model, rec.markers, rec.labels, float("nan"))
    with pytest.raises(ValueError, match="appears twice"):
        kinefit.track(model, rec.markers, [rec.labels[0]] * len(rec.labels), rec.rate)
    with pytest.raises(ValueError, match="unknown option 'lock'"):
        kinefit.track(model, rec, lock="LKnee:3")
    with pytest.raises(ValueError, match="has no sensors"):
        kinefit.track(kinefit.Model.load("lower-limb"), rec)
    times = np.array(rec.times)
    times[5] = times[4]
    with pytest.raises(ValueError, match="increas"):
        kinefit.track(model, rec.markers, rec.labels, times=times)


def test_options_change_the_solve(synth_trial):
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    rec = kinefit.read(str(synth_trial))
    locked = kinefit.track(model, rec, locks="LKnee:12:hard")
    k = locked.coordinate_names.index("LKnee_1")
    np.testing.assert_allclose(locked.coordinates[:, k], 0.0, atol=1e-12)
    resampled = kinefit.track(model, rec, resample=25)
    assert len(resampled.times) == (len(rec.times) - 1) // 2 + 1
    assert kinefit.track(model, rec, solver="penalty").solver != locked.solver
