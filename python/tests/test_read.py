"""kinefit.read: every format, against independent references (OpenSim's own tables for
the C3D, the file's text for TRC, the CLI's virtual data)."""
import numpy as np
import pytest

import kinefit
from conftest import GAIT, SHARED, need_shared

C3D = SHARED / "c3d" / "opensim"


def read_sto(path):
    lines = path.read_text().splitlines()
    start = lines.index("endheader") + 1
    header = lines[start].split()
    return header, np.array([[float(x) for x in line.split()] for line in lines[start + 1:]])


def test_synth_directory_has_nan_in_the_dropout(synth_trial):
    rec = kinefit.read(str(synth_trial))
    assert rec.format == "kinefit"
    assert rec.rate == pytest.approx(50.0)
    assert rec.markers.shape == (len(rec.times), 15, 3)
    k = rec.labels.index("LThigh1")
    gap = (rec.times >= 3.0 - 1e-9) & (rec.times <= 3.5 + 1e-9)
    assert np.isnan(rec.markers[gap, k]).all()
    assert np.isfinite(rec.markers[~gap]).all()
    assert rec.orientations.shape == (len(rec.times), 0, 3, 3)
    assert rec.events == [] and rec.force_plates == [] and rec.analogs.shape == (0, 0)


def test_trc_equals_the_file_text():
    trc = need_shared(GAIT / "subject01_walk1.trc")
    rec = kinefit.read(str(trc))
    assert rec.format == "trc"
    lines = trc.read_text().splitlines()
    labels = [x for x in lines[3].split("\t")[2:] if x]
    assert rec.labels == labels
    rows = [line.split("\t") for line in lines[5:] if line.strip()]
    assert rec.markers.shape == (len(rows), len(labels), 3)
    scale = {"mm": 1e-3, "m": 1.0}[lines[2].split("\t")[4]]
    first = np.array([float(x) if x else np.nan for x in rows[0][2:2 + 3 * len(labels)]]) * scale
    np.testing.assert_allclose(rec.markers[0].ravel(), first, rtol=1e-12)
    np.testing.assert_allclose(rec.times[:2], [float(rows[0][1]), float(rows[1][1])], rtol=1e-12)


def test_c3d_markers_analogs_and_plates_match_opensim():
    c3d = need_shared(C3D / "walking2.c3d")
    rec = kinefit.read(str(c3d))
    assert rec.format == "c3d" and rec.rate == pytest.approx(250.0)
    # Markers: OpenSim's TRC of the same file, every 10th frame (and the last), 5 digits in mm.
    lines = (C3D / "std_walking2_markers.trc").read_text().splitlines()
    names = [x for x in lines[3].split("\t")[2:] if x]
    rows = np.array([[float(x) for x in line.split("\t")] for line in lines[6:] if line.strip()])
    frames = list(range(0, len(rec.times), 10))
    if frames[-1] != len(rec.times) - 1:
        frames.append(len(rec.times) - 1)
    assert len(frames) == len(rows)
    for k, name in enumerate(names):
        ours = rec.markers[frames, rec.labels.index(name)] * 1e3
        np.testing.assert_allclose(ours, rows[:, 2 + 3 * k:5 + 3 * k], rtol=1e-4, atol=1e-3, err_msg=name)
    # Analogs: OpenSim's table of every 1000th sample.
    header, table = read_sto(C3D / "std_walking2_analog.sto")
    assert rec.analog_rate == pytest.approx(2000.0)
    samples = np.rint(table[:, 0] * rec.analog_rate).astype(int)
    for c, name in enumerate(header[1:], start=1):
        np.testing.assert_allclose(rec.analogs[samples, rec.analog_labels.index(name)], table[:, c], rtol=1e-6, atol=1e-9)
    # Force plates: OpenSim's forces (N) per plate, lab frame.
    header, grf = read_sto(C3D / "std_walking2_grfs.sto")
    plates = rec.force_plates
    assert [p["type"] for p in plates] == [2, 2]
    samples = np.rint(grf[:, 0] * rec.analog_rate).astype(int)
    for k, plate in enumerate(plates, start=1):
        assert plate["force_N"].shape == (rec.analogs.shape[0], 3)
        cols = [header.index(f"f{k}_{a}") for a in (1, 2, 3)]
        np.testing.assert_allclose(plate["force_N"][samples], grf[:, cols], rtol=1e-6, atol=1e-6)
    # Events come with the recording's clock.
    for e in rec.events:
        assert set(e) == {"context", "label", "time_s"}
        assert rec.times[0] - 1e-9 <= e["time_s"] <= rec.times[-1] + 1e-9


def test_bad_files_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="missing.trc"):
        kinefit.read(str(tmp_path / "missing.trc"))
    bad = tmp_path / "angles.mot"
    bad.write_text("x\nendheader\ntime\ta\n0\t1\n")
    with pytest.raises(ValueError, match="not sensor measurements"):
        kinefit.read(str(bad))
