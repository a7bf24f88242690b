# Type stub of the kinefit package (the pybind11 module kinefit._kinefit plus
# TrackingResult.to_pandas). Units: metres, seconds, radians unless a name says otherwise.
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Trial = Union["Recording", Tuple[npt.ArrayLike, Sequence[str], float], Tuple[npt.ArrayLike, Sequence[str], Optional[float], npt.ArrayLike]]

__version__: str

class Model:
    @staticmethod
    def load(path_or_builtin: str, sensors: str = "") -> Model:
        """A built-in model, a model file (YAML) or an OpenSim .osim; `sensors`: a built-in sensor set or a file."""
    @staticmethod
    def builtins() -> List[str]: ...
    @staticmethod
    def sensor_sets() -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def coordinates(self) -> List[Dict[str, Any]]:
        """Per coordinate: name, unit ('rad' | 'm'), joint, range (min, max), default, locked, coupled."""
    @property
    def coordinate_names(self) -> List[str]: ...
    @property
    def coordinate_units(self) -> List[str]: ...
    @property
    def segments(self) -> List[str]: ...
    @property
    def joints(self) -> List[str]: ...
    @property
    def markers(self) -> List[str]:
        """Sensors that measure a position (markers, combined sensors)."""
    @property
    def sensors(self) -> List[Dict[str, Any]]:
        """Per sensor: name, kind, segment, p_segment_sensor (m), R_segment_sensor."""
    def reference_coordinates(self) -> FloatArray:
        """Every coordinate at its default value, radians and metres."""
    def forward_kinematics(self, q: npt.ArrayLike) -> Dict[str, FloatArray]:
        """q (n,) or (frames, n) → markers, p_world_sensor, R_world_sensor, p_world_segment, R_world_segment, p_world_joint."""
    def to_yaml(self) -> str: ...

class Recording:
    path: str
    format: str
    rate: float
    """Frame rate, Hz."""
    warnings: List[str]
    @property
    def times(self) -> FloatArray:
        """Frame times, s."""
    @property
    def markers(self) -> FloatArray:
        """(frames, len(labels), 3) metres, NaN where missing."""
    @property
    def labels(self) -> List[str]: ...
    @property
    def orientations(self) -> FloatArray:
        """(frames, len(orientation_labels), 3, 3) R_world_sensor, NaN where missing."""
    @property
    def orientation_labels(self) -> List[str]: ...
    @property
    def events(self) -> List[Dict[str, Any]]:
        """C3D events: context, label, time_s."""
    @property
    def analogs(self) -> FloatArray:
        """C3D analog samples × channels, in the channels' units."""
    @property
    def analog_labels(self) -> List[str]: ...
    @property
    def analog_units(self) -> List[str]: ...
    @property
    def analog_rate(self) -> float:
        """Hz."""
    @property
    def force_plates(self) -> List[Dict[str, Any]]:
        """Per plate: type, corners_m, centre_m, R_lab_plate, origin_m, channels, force_N, moment_centre_Nm, cop_m, free_moment_Nm."""

class TrackingResult:
    @property
    def coordinates(self) -> FloatArray:
        """(frames, n) radians and metres, read-only."""
    @property
    def coordinate_names(self) -> List[str]: ...
    @property
    def coordinate_units(self) -> List[str]: ...
    @property
    def times(self) -> FloatArray:
        """s."""
    @property
    def sensor_names(self) -> List[str]: ...
    @property
    def marker_errors(self) -> FloatArray:
        """(frames, sensors) m; NaN where no sample."""
    @property
    def orientation_errors(self) -> FloatArray:
        """(frames, sensors) rad; NaN where none."""
    @property
    def flags(self) -> Dict[str, npt.NDArray[np.bool_]]:
        """failed, poor, reinitialised, underdetermined, gap_filled, met_budget per frame."""
    @property
    def iterations(self) -> List[int]: ...
    @property
    def solve_us(self) -> List[float]:
        """Per-frame solve time, µs."""
    @property
    def segment_poses(self) -> FloatArray:
        """(frames, segments, 4, 4) X_world_segment, metres."""
    @property
    def summary(self) -> Dict[str, Any]:
        """As summary.json of `kinefit ik`."""
    @property
    def warnings(self) -> List[str]: ...
    @property
    def notes(self) -> List[str]: ...
    @property
    def model(self) -> Model: ...
    @property
    def solver(self) -> str: ...
    @property
    def compute_s(self) -> float:
        """Wall time of the frame loop, s."""
    def to_pandas(self, degrees: bool = False) -> Any:
        """pandas.DataFrame indexed by time_s: coordinates and flags."""

class CalibrationResult:
    @property
    def model(self) -> Model: ...
    @property
    def problems(self) -> List[str]: ...
    @property
    def trusted(self) -> bool: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def notes(self) -> List[str]: ...
    @property
    def joints(self) -> List[Dict[str, Any]]: ...
    @property
    def report(self) -> Dict[str, Any]:
        """calibration.json's content."""
    @property
    def table(self) -> str: ...

class Tracker:
    def __init__(self, model: Model, labels: Sequence[str], rate: float, *, solver: str = "lm",
                 locks: Union[str, Sequence[str], None] = None, weights: Optional[str] = None, robust: Optional[str] = None,
                 smooth: float = 0.0, realtime: bool = False, allow_underdetermined: bool = False) -> None:
        """Frame-by-frame tracking; `rate` in Hz."""
    def step(self, frame: npt.ArrayLike, time_s: Optional[float] = None) -> FloatArray:
        """frame (len(labels), 3) metres, NaN = missing → coordinates (radians, metres)."""
    def reset(self) -> None: ...
    @property
    def last_frame(self) -> Dict[str, Any]: ...
    @property
    def model(self) -> Model: ...
    @property
    def labels(self) -> List[str]: ...
    @property
    def frames(self) -> int: ...

def read(path: str) -> Recording:
    """C3D, TRC, OpenSense .sto, kinefit .tsv or a `kinefit synth` directory."""

def track(model: Model, data: Union[Recording, npt.ArrayLike], labels: Optional[Sequence[str]] = None,
          rate: Optional[float] = None, *, times: Optional[npt.ArrayLike] = None, map: Optional[str] = None,
          solver: str = "lm", resample: float = 0.0, locks: Union[str, Sequence[str], None] = None,
          weights: Optional[str] = None, robust: Optional[str] = None, dropout_policy: str = "remove",
          smooth: float = 0.0, fill_gaps: float = 0.0, realtime: bool = False,
          allow_underdetermined: bool = False) -> TrackingResult:
    """Tracks a trial: a Recording, or markers (frames, n, 3) metres with labels and rate (Hz) or times (s)."""

def track_many(model: Model, trials: Sequence[Trial], *, threads: int = 0, map: Optional[str] = None,
               solver: str = "lm", resample: float = 0.0, locks: Union[str, Sequence[str], None] = None,
               weights: Optional[str] = None, robust: Optional[str] = None, dropout_policy: str = "remove",
               smooth: float = 0.0, fill_gaps: float = 0.0, realtime: bool = False,
               allow_underdetermined: bool = False) -> List[TrackingResult]:
    """Tracks trials in `threads` parallel threads (0: one per CPU)."""

def calibrate(model: Model, exercises: Sequence[Trial], *, map: Optional[str] = None, name: Optional[str] = None,
              reference_exercise: int = 1, reference_at: Optional[float] = None, reference_duration: float = 0.5,
              frame_selection: str = "rotation", knee_axis: str = "hip-line", min_rotation_change: float = 2.0,
              epsilon_k: float = 2.0, keep_unmoved: bool = False, no_refine: bool = False, refine_centres: bool = False,
              refine_frames: int = 1000, refine_iterations: int = 100, landmarks: Union[str, Sequence[str], None] = None,
              hip_regressions: Union[str, Sequence[str], None] = None, pelvis_landmarks: str = "",
              foot_landmarks: Union[str, Sequence[str], None] = None, leg_length_mm: float = 0.0, time_ranges: Union[str, Sequence[str], None] = None,
              hinge_tolerance: float = 0.02) -> CalibrationResult:
    """Calibrates a subject model from exercises; options as `kinefit calibrate`'s (reference_exercise from 1, epsilon_k mm)."""
