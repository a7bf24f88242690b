"""The examples in examples/python run (each skipped without its optional package)."""
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import GAIT, SHARED, SOURCE, need_shared

EXAMPLES = SOURCE / "examples" / "python"


def run(script, *args, cwd):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(str(pathlib.Path(p).resolve()) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p)
    p = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], capture_output=True, text=True, cwd=cwd,
                       env=env, timeout=600)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_walk_joint_angles_plots_a_c3d_walk(tmp_path):
    pytest.importorskip("matplotlib")
    c3d = need_shared(SHARED / "gait" / "pycgm-plugin-gait" / "Movement_trial.c3d")
    out = run("walk_joint_angles.py", c3d, "--map", "plugin-gait", "-o", tmp_path / "walk.png", cwd=tmp_path)
    assert "323 frames" in out and " 0 failed frames" in out
    assert (tmp_path / "walk.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dask_tracks_a_folder_on_a_local_cluster(tmp_path):
    pytest.importorskip("dask.distributed")
    need_shared(GAIT / "subject01_walk1.trc")
    out = run("dask_track_folder.py", GAIT, "--pattern", "subject01_*.trc", "--map", "gait2354", "--workers", "2",
              cwd=tmp_path)
    assert "subject01_static.trc:" in out and "subject01_walk1.trc:" in out
