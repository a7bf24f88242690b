"""kinefit in Python: motion capture onto a biomechanical model, arrays in and arrays out.

    import kinefit
    model = kinefit.Model.load("lower-limb", sensors="v1-markers")
    trial = kinefit.read("walk.c3d")                  # or a TRC, OpenSense .sto, kinefit .tsv
    result = kinefit.track(model, trial)              # or track(model, markers, labels, rate)
    result.coordinates                                # (frames, n) radians and metres

Units are SI and radians throughout; names carry frames and units (p_world_segment,
force_N). Options have the names of the CLI's (`kinefit ik --help`), with `resample` for
`--rate` and `locks` for `--lock`. Bad input raises ValueError with the CLI's message.
See docs/python.md.
"""

from ._kinefit import (  # noqa: F401
    CalibrationResult,
    Model,
    Recording,
    Tracker,
    TrackingResult,
    calibrate,
    read,
    track,
    track_many,
)

__version__ = "0.1.0"
__all__ = ["Model", "Recording", "TrackingResult", "CalibrationResult", "Tracker", "read", "track", "track_many",
           "calibrate"]


def _to_pandas(self, degrees=False):
    """The coordinates as a pandas DataFrame indexed by time (s), one column per coordinate
    (radians and metres; degrees=True: angles in degrees, columns suffixed "_deg"), and
    the per-frame flags. Needs pandas (Debian: python3-pandas)."""
    try:
        import pandas as pd
    except ImportError as e:  # optional dependency
        raise ImportError("TrackingResult.to_pandas needs pandas (Debian: apt-get install python3-pandas)") from e
    import numpy as np

    values = np.array(self.coordinates)
    names = list(self.coordinate_names)
    if degrees:
        for k, unit in enumerate(self.coordinate_units):
            if unit == "rad":
                values[:, k] = np.degrees(values[:, k])
                names[k] += "_deg"
    frame = pd.DataFrame(values, index=pd.Index(np.array(self.times), name="time_s"), columns=names)
    for flag, column in self.flags.items():
        frame[flag] = column
    return frame


TrackingResult.to_pandas = _to_pandas
