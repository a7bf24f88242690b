"""Shared fixtures: the CLI built beside the module (KINEFIT_CLI, set by ctest), virtual
trials it writes, and the public recordings in ../shared/data (skipped when absent)."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

SOURCE = pathlib.Path(os.environ.get("KINEFIT_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SHARED = SOURCE.parent / "shared" / "data"
GAIT = SHARED / "gait" / "opensim-gait2354"


def cli_path():
    path = os.environ.get("KINEFIT_CLI", str(SOURCE / "build" / "release" / "apps" / "kinefit" / "kinefit"))
    if not os.access(path, os.X_OK):
        pytest.skip(f"the kinefit CLI is not built at {path} (set KINEFIT_CLI)")
    return path


def run_cli(*args, expect=0):
    """Runs the CLI; returns (exit code, stdout, stderr), asserting the exit code."""
    p = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    if expect is not None:
        assert p.returncode == expect, f"kinefit {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}"
    return p.returncode, p.stdout, p.stderr


def need_shared(path):
    if not path.exists():
        pytest.skip(f"{path} is absent: the public recordings of ../shared/data are not here (see shared/data/MANIFEST.md)")
    return path


def read_csv(path):
    """A CLI output CSV as (header, float rows); its '#' lines (the run's provenance) skipped."""
    lines = [line for line in pathlib.Path(path).read_text().splitlines() if not line.startswith("#")]
    header = lines[0].split(",")
    rows = np.array([[float(x) if x else np.nan for x in line.split(",")] for line in lines[1:]])
    return header, rows


@pytest.fixture(scope="session")
def synth_trial(tmp_path_factory):
    """A virtual sit-down trial (50 Hz, 1 mm noise, a dropout) and its ground truth, in the
    model's coordinates (--angles bryant), which is what kinefit.track returns."""
    out = tmp_path_factory.mktemp("synth") / "trial"
    run_cli("synth", "--model", "lower-limb", "--sensors", "v1-markers", "--motion", "sit-down", "--rate", "50",
            "--noise-mm", "1", "--dropout", "LThigh1:3.0-3.5", "--angles", "bryant", "-o", out)
    return out


@pytest.fixture(scope="session")
def exact_trial(tmp_path_factory):
    """A virtual trial without noise: markers are forward kinematics of truth.mot."""
    out = tmp_path_factory.mktemp("exact") / "trial"
    run_cli("synth", "--model", "lower-limb", "--sensors", "v1-markers", "--motion", "sit-down", "--rate", "25",
            "--noise-mm", "0", "--angles", "bryant", "-o", out)
    return out
