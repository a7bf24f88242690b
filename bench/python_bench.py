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
import sys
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
    """Per call, medians (robust to the preemptions of a shared machine): the wall time of
    step() seen from Python, the C++ solve inside it (last_frame["solve_us"]), and the
    C++ per-frame solve of track() on the same frames (TrackingResult.solve_us)."""
    whole = kinefit.track(model, rec)
    cxx_track_us = statistics.median(whole.solve_us[1:])
    calls, solves = [], []
    for _ in range(runs):
        tracker = kinefit.Tracker(model, rec.labels, rec.rate)
        frames, times = rec.markers, rec.times
        tracker.step(frames[0], times[0])  # the first frame assembles: not a per-frame cost
        for k in range(1, len(times)):
            t0 = time.perf_counter()
            tracker.step(frames[k], times[k])
            calls.append((time.perf_counter() - t0) * 1e6)
            solves.append(tracker.last_frame["solve_us"])
    py_us, solve_us = statistics.median(calls), statistics.median(solves)
    print(f"Tracker.step: median {py_us:.1f} µs per call from Python, of which the C++ solve {solve_us:.1f} µs; "
          f"track()'s C++ solve median {cxx_track_us:.1f} µs per frame; step / C++ = {py_us / cxx_track_us:.2f} "
          f"({len(rec.times)} frames × {runs} runs)")


def bench_track(model, trial_dir, runs, label, map_name=None, model_name="lower-limb", sensors="v1-markers"):
    path = str(trial_dir)
    kw = {"map": map_name} if map_name else {}
    py = median_time(lambda: kinefit.track(model, kinefit.read(path), **kw), runs)
    with tempfile.TemporaryDirectory() as tmp:
        args = [CLI, "ik", "--model", model_name, "--data", path, "-o", tmp + "/ik", "--no-report"]
        args += ["--sensors", sensors] if sensors else []
        args += ["--map", map_name] if map_name else []
        cli = median_time(lambda: subprocess.run(args, capture_output=True).returncode in (0, 4) or sys.exit(f"{args} failed"), runs)
    n = len(kinefit.read(path).times)
    print(f"track ({label}, {n} frames): Python read+track {py * 1e3:.1f} ms, CLI ik {cli * 1e3:.1f} ms; "
          f"Python/CLI {py / cli:.2f} (median of {runs} runs)")


def bench_threads(model, rec, runs):
    """Wall and process CPU time of two trials with threads=1 and threads=2: with the GIL
    released and two free cores the wall time halves while the CPU time stays."""
    trial = (np.concatenate([rec.markers] * 8), rec.labels, rec.rate)

    def timed(threads):
        walls, cpus, mains = [], [], []
        for _ in range(runs):
            c0, w0, m0 = time.process_time(), time.perf_counter(), time.thread_time()
            kinefit.track_many(model, [trial, trial], threads=threads)
            walls.append(time.perf_counter() - w0)
            cpus.append(time.process_time() - c0)
            mains.append(time.thread_time() - m0)  # the calling thread: the serial part
        return statistics.median(walls), statistics.median(cpus), statistics.median(mains)

    (w1, c1, m1), (w2, c2, m2) = timed(1), timed(2)
    print(f"track_many of 2 trials ({len(trial[0])} frames each): threads=1 wall {w1 * 1e3:.0f} ms (CPU {c1 * 1e3:.0f} ms), "
          f"threads=2 wall {w2 * 1e3:.0f} ms (CPU {c2 * 1e3:.0f} ms); wall speed-up {w1 / w2:.2f}, CPU/wall with 2 "
          f"threads {c2 / w2:.2f}, calling thread's CPU {m1 * 1e3:.1f} ms (serial part), on {len(os.sched_getaffinity(0))} CPUs (load {os.getloadavg()[0]:.1f}; median of {runs} runs)")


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
