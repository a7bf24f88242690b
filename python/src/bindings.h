// Shared pieces of the kinefit Python module: numpy ↔ kinefit values, and the objects
// the module returns. Everything here converts; the work is the library's.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "kinefit/calibration/calibration.h"
#include "kinefit/ik/tracking.h"
#include "kinefit/results/tracking_setup.h"
#include "kinefit/io/c3d.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"

namespace kinefit::python {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A file read by kinefit.read(): the measurements exactly as `kinefit ik --data` sees
// them, and for a C3D the file itself (analogs, force plates).
struct Recording {
  std::string path, format;
  Measurements m;
  double rate_hz = 0.0;
  std::vector<std::string> warnings;
  std::optional<io::C3dFile> c3d;
};

// What kinefit.track() returns: the library's result plus the rows Python reads, computed
// once (in the call that released the GIL) and handed out without copies.
struct TrackResult {
  Model model;
  TrackingResult r;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> coordinates;  // frames × coordinates
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> position_error_m, orientation_error_rad;
  std::vector<std::string> notes;  // the sensor map's notes
};
TrackResult MakeTrackResult(Model model, TrackingResult r);

// An array owned by `owner` (a bound C++ object), viewed without a copy.
py::array View(const double* data, std::vector<py::ssize_t> shape, py::handle owner);

// (frames, markers, 3) positions in metres, NaN where missing, with labels and a rate (Hz)
// or times (s) → measurements, as a TRC of the same numbers would give. Throws
// InputError (ValueError in Python) for wrong shapes, labels or times.
Measurements MeasurementsFromArray(const py::array& markers, const std::vector<std::string>& labels, std::optional<double> rate_hz,
                                   const std::optional<py::array>& times_s);
// A trial argument of track/calibrate: a Recording, or (markers, labels, rate[, times]).
Measurements TrialFromObject(const py::handle& trial, const char* what);
// The same in two steps, so that track_many builds the measurements in its worker threads
// (copying long trials was most of its serial, GIL-held part: bench/RESULTS.md). The
// input is checked (InputError) and its buffers kept alive with the GIL held;
// ToMeasurements touches no Python object.
struct TrialInput {
  py::object keep;                          // the Recording, or the contiguous markers array
  const Measurements* recording = nullptr;  // a Recording's measurements
  const double* xyz_m = nullptr;            // (frames, labels, 3) row-major
  py::ssize_t frames = 0;
  std::vector<std::string> labels;
  std::vector<double> time_s;               // empty: frames at rate_hz
  double rate_hz = 0.0;
};
TrialInput TrialInputFromObject(const py::handle& trial, const char* what);
Measurements ToMeasurements(const TrialInput& in);

// Keyword options with the CLI's names → the library's settings. Unknown names raise.
TrackingSettings TrackingSettingsFromKwargs(const py::kwargs& kwargs, std::string* map);

void BindTracker(py::module_& m);

}  // namespace kinefit::python
