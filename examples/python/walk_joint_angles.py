#!/usr/bin/python3
"""A walk from C3D to a joint-angle plot: read the C3D, track it with a sensor map, plot
hip, knee and ankle flexion of both legs with the file's gait events.

    /usr/bin/python3 examples/python/walk_joint_angles.py \
        ../shared/data/gait/pycgm-plugin-gait/Movement_trial.c3d --map plugin-gait -o walk.png

Needs the module on the path (README: install line, or PYTHONPATH=build/release/python)
and matplotlib (Debian: python3-matplotlib).
"""
import argparse

import matplotlib

matplotlib.use("Agg")  # files, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import kinefit  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("c3d")
    ap.add_argument("--model", default="lower-limb", help="built-in model, model file (e.g. a calibrated subject) or .osim")
    ap.add_argument("--map", default="plugin-gait", help="sensor map: the C3D's labels → the model's sensors")
    ap.add_argument("-o", "--out", default="walk_joint_angles.png")
    a = ap.parse_args()

    trial = kinefit.read(a.c3d)
    result = kinefit.track(kinefit.Model.load(a.model), trial, map=a.map)
    print(f"{len(result.times)} frames, mean marker error {1e3 * np.nanmean(result.marker_errors):.1f} mm, "
          f"{int(result.flags['failed'].sum())} failed frames")

    # Axis 1 of hip, knee and ankle is flexion/extension (docs/notation.md).
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    for ax, joint in zip(axes, ("Hip", "Knee", "Ankle")):
        for side, colour in (("L", "tab:red"), ("R", "tab:blue")):
            k = result.coordinate_names.index(f"{side}{joint}_1")
            ax.plot(result.times, np.degrees(result.coordinates[:, k]), colour, label=f"{side}{joint}_1")
        for e in trial.events:
            ax.axvline(e["time_s"], color="tab:red" if e["context"] == "Left" else "tab:blue", lw=0.5, ls="--")
        ax.set_ylabel(f"{joint.lower()} flexion, deg")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("time, s")
    fig.suptitle(f"{a.c3d.split('/')[-1]}: model {a.model}, map {a.map}")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
