#!/usr/bin/python3
"""The Python module's costs against the C++ ones (bench/RESULTS.md, "Python module").

    PYTHONPATH=build/release/python taskset -c 0 /usr/bin/python3 bench/python_bench.py   # step and track figures
    PYTHONPATH=build/release/python /usr/bin/python3 bench/python_bench.py --threads      # 1 vs 2 threads (2 cores)

1. Tracker.step: wall time per call from Python (the array in, the coordinates out)
   against the C++ solve time of the same frames inside track() (TrackingResult.solve_us).
2. track: read + track from Python against the CLI (`kinefit ik --no-report`, a process
   that also writes its outputs) on the same trial, end to end, median of N runs.
3. --threads: two trials through track_many with threads=1 and threads=2.
"""
import argparse
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import numpy as np

import kinefit

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLI = os.environ.get("KINEFIT_CLI", str(ROOT / "build" / "release" / "apps" / "kinefit" / "kinefit"))


def synth(out, rate):
    subprocess.run([CLI, "synth", "--model", "lower-limb", "--sensors", "v1-markers", "--motion", "sit-down", "--rate",
                    str(rate), "--noise-mm", "1", "-o", str(out)], check=True, capture_output=True)
    return out


def median_time(f, runs):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_step(model, rec, runs):
    whole = kinefit.track(model, rec)
    cxx_us = statistics.median(whole.solve_us[1:])
    per_call = []
    for _ in range(runs):
        tracker = kinefit.Tracker(model, rec.labels, rec.rate)
        frames, times = rec.markers, rec.times
        tracker.step(frames[0], times[0])  # the first frame assembles: not a per-frame cost
        t0 = time.perf_counter()
        for k in range(1, len(times)):
            tracker.step(frames[k], times[k])
        per_call.append((time.perf_counter() - t0) / (len(times) - 1) * 1e6)
    py_us = statistics.median(per_call)
    print(f"Tracker.step: {py_us:.1f} µs per frame from Python; C++ solve in track(): median {cxx_us:.1f} µs "
          f"per frame; ratio {py_us / cxx_us:.2f} ({len(rec.times)} frames, median of {runs} runs)")


def bench_track(model, trial_dir, runs, label, map_name=None, model_name="lower-limb", sensors="v1-markers"):
    path = str(trial_dir)
    kw = {"map": map_name} if map_name else {}
    py = median_time(lambda: kinefit.track(model, kinefit.read(path), **kw), runs)
    with tempfile.TemporaryDirectory() as tmp:
        args = [CLI, "ik", "--model", model_name, "--data", path, "-o", tmp + "/ik", "--no-report"]
        args += ["--sensors", sensors] if sensors else []
        args += ["--map", map_name] if map_name else []
        cli = median_time(lambda: subprocess.run(args, check=True, capture_output=True), runs)
    n = len(kinefit.read(path).times)
    print(f"track ({label}, {n} frames): Python read+track {py * 1e3:.1f} ms, CLI ik {cli * 1e3:.1f} ms; "
          f"Python/CLI {py / cli:.2f} (median of {runs} runs)")


def bench_threads(model, rec, runs):
    trial = (np.concatenate([rec.markers] * 4), rec.labels, rec.rate)
    one = median_time(lambda: kinefit.track_many(model, [trial, trial], threads=1), runs)
    two = median_time(lambda: kinefit.track_many(model, [trial, trial], threads=2), runs)
    print(f"track_many of 2 trials ({len(trial[0])} frames each): threads=1 {one * 1e3:.0f} ms, threads=2 "
          f"{two * 1e3:.0f} ms; speed-up {one / two:.2f} on {len(os.sched_getaffinity(0))} CPUs "
          f"(load {os.getloadavg()[0]:.1f}; median of {runs} runs)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--threads", action="store_true", help="only the threads figure (run without taskset)")
    a = ap.parse_args()
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    with tempfile.TemporaryDirectory() as tmp:
        trial50 = synth(pathlib.Path(tmp) / "t50", 50)
        rec = kinefit.read(str(trial50))
        if a.threads:
            bench_threads(model, rec, a.runs)
            return
        bench_step(model, rec, a.runs)
        bench_track(model, trial50, a.runs, "sit-down 50 Hz")
        trial500 = synth(pathlib.Path(tmp) / "t500", 500)
        bench_track(model, trial500, a.runs, "sit-down 500 Hz")
        walk = ROOT.parent / "shared" / "data" / "gait" / "opensim-gait2354" / "subject01_walk1.trc"
        if walk.exists():
            bench_track(kinefit.Model.load("lower-limb"), walk, a.runs, "gait2354 walk, map gait2354", map_name="gait2354",
                        sensors="")


if __name__ == "__main__":
    main()
