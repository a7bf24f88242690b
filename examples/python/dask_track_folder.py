#!/usr/bin/python3
"""Tracks every trial of a folder on a Dask cluster: a local one here, the same code on a
real one (pass --scheduler tcp://HOST:8786). Each worker reads and tracks one file and
sends back the coordinates and the summary, never a file it wrote.

    /usr/bin/python3 examples/python/dask_track_folder.py ../shared/data/gait/opensim-gait2354 \
        --pattern 'subject01_*.trc' --map gait2354 --workers 2

Needs dask.distributed (Debian: python3-distributed) and the kinefit module on every
worker (README's install line on each machine).
"""
import argparse
import pathlib

import numpy as np
from dask.distributed import Client, LocalCluster


def track_file(path, model_name, sensors, map_name):
    """Runs on a worker: one trial in, arrays and a summary out (all picklable)."""
    import kinefit

    model = kinefit.Model.load(model_name, sensors=sensors)
    result = kinefit.track(model, kinefit.read(path), map=map_name)
    return {
        "path": path,
        "coordinate_names": result.coordinate_names,
        "times": np.array(result.times),
        "coordinates": np.array(result.coordinates),
        "summary": result.summary,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder")
    ap.add_argument("--pattern", default="*.c3d")
    ap.add_argument("--model", default="lower-limb")
    ap.add_argument("--sensors", default="")
    ap.add_argument("--map", default="")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler", help="address of a running Dask scheduler; default: a local cluster")
    a = ap.parse_args()

    paths = sorted(str(p) for p in pathlib.Path(a.folder).glob(a.pattern))
    if not paths:
        raise SystemExit(f"no file matches {a.pattern} in {a.folder}")
    if a.scheduler:
        client = Client(a.scheduler)
    else:
        # One thread per worker process: kinefit.track releases the GIL, but separate
        # processes are what a real cluster has, so the local run behaves the same.
        client = Client(LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None))
    with client:
        futures = client.map(track_file, paths, model_name=a.model, sensors=a.sensors, map_name=a.map)
        for r in client.gather(futures):
            s = r["summary"]
            knee = r["coordinates"][:, r["coordinate_names"].index("LKnee_1")]
            print(f"{pathlib.Path(r['path']).name}: {s['frames']} frames, knee flexion range "
                  f"{np.degrees(knee.max() - knee.min()):.1f} deg")


if __name__ == "__main__":
    main()
