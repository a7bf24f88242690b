// kinefit.Tracker: frame by frame over the library's streaming tracker (ik/tracker.h), the
// same per-frame path as track() and the CLI.
#include <cmath>

#include "bindings.h"
#include "kinefit/common/error.h"
#include "kinefit/ik/tracker.h"
#include "kinefit/kinematics/state.h"

namespace kinefit::python {

namespace {

class Tracker {
 public:
  Tracker(const Model& model, std::vector<std::string> labels, double rate_hz, const TrackingSettings& settings)
      : labels_(std::move(labels)), rate_hz_(rate_hz) {
    if (settings.rate_hz != 0.0 || settings.fill_gaps_s != 0.0 || settings.dropout_policy != "remove") {
      throw InputError("Tracker: resample, fill_gaps and dropout_policy='hold' need the whole trial: use kinefit.track");
    }
    if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
      throw InputError("rate must be the recording's frame rate, a positive number of Hz");
    }
    Measurements one;  // one empty frame with the labels: the same label checks as a trial
    one.sensor_names = labels_;
    one.kinds.assign(labels_.size(), SensorKind::kPosition);
    one.time_s = {0.0};
    one.samples.assign(labels_.size(), Sample{0.0, Vec3::Zero(), Mat3::Identity()});
    TrackingInputs in = PrepareTrackingInputs(model, one, "", settings.locks);
    model_ = std::move(in.model);
    options_ = MakeTrackingOptions(settings, model_);
    options_.Validate();
    PrepareMeasurements(model_, one, options_, nullptr, nullptr);  // unknown labels, kinds: the CLI's messages
    for (const auto& l : labels_) sensor_.push_back(model_.FindSensor(l));
    tracker_.Initialize(model_, options_);
    samples_.assign(model_.sensors().size(), Sample{0.0, Vec3::Zero(), Mat3::Identity()});
  }

  py::array Step(const py::array& frame_in, std::optional<double> time_s) {
    const Array frame = Array::ensure(frame_in);
    const auto n = static_cast<py::ssize_t>(labels_.size());
    if (!frame || frame.ndim() != 2 || frame.shape(0) != n || frame.shape(1) != 3) {
      throw InputError("step: a frame is an array of shape (" + std::to_string(n) + ", 3), metres, NaN where a marker is missing");
    }
    const double t = time_s.value_or(frames_ == 0 ? 0.0 : time_s_ + 1.0 / rate_hz_);
    if (!std::isfinite(t) || (frames_ > 0 && !(t > time_s_))) {
      throw InputError("step: time_s must be finite and after the previous frame's");
    }
    const double* p = frame.data();
    {
      py::gil_scoped_release release;
      for (Sample& s : samples_) s.quality = 0.0;
      for (py::ssize_t k = 0; k < n; ++k) {
        const Vec3 x(p[3 * k], p[3 * k + 1], p[3 * k + 2]);
        if (!x.allFinite() || x.cwiseAbs().maxCoeff() > kMaxAbsPosition_m) continue;  // missing or implausible
        Sample& s = samples_[static_cast<std::size_t>(sensor_[static_cast<std::size_t>(k)])];
        s.quality = 1.0;
        s.p_world = x;
      }
      last_ = tracker_.Step({t, samples_, false});
    }
    time_s_ = t;
    ++frames_;
    py::array_t<double> row(static_cast<py::ssize_t>(model_.coordinates().size()));
    Eigen::Map<Eigen::VectorXd>(row.mutable_data(), row.shape(0)) = CoordinateRow(model_, tracker_.state());
    return row;
  }

  void Reset() {
    tracker_.Initialize(model_, options_);
    frames_ = 0;
  }

  py::dict LastFrame() const {
    py::dict d;
    d["time_s"] = time_s_;
    d["iterations"] = last_.report.iterations;
    d["termination"] = std::string(ToString(last_.report.termination));
    d["cost"] = last_.report.cost;
    d["residual_rms_m"] = last_.report.residual_rms_m;
    d["max_position_error_m"] = last_.report.max_position_error_m;
    d["solve_us"] = last_.solve_us;
    d["reinitialised"] = last_.reinitialised;
    d["failed"] = last_.failed;
    return d;
  }

  const Model& model() const { return model_; }
  const std::vector<std::string>& labels() const { return labels_; }
  int frames() const { return frames_; }

 private:
  Model model_;
  std::vector<std::string> labels_;
  double rate_hz_;
  TrackingOptions options_;
  kinefit::Tracker tracker_;  // on model_
  std::vector<int> sensor_;   // per label: the model sensor
  std::vector<Sample> samples_;
  FrameResult last_;
  double time_s_ = 0.0;
  int frames_ = 0;
};

}  // namespace

void BindTracker(py::module_& m) {
  py::class_<Tracker>(m, "Tracker", R"(Frame-by-frame tracking for live data.

Tracker(model, labels, rate, **options): `labels` name the markers of each frame (the
model's sensor names), `rate` is the frame rate in Hz (times when step() is given none).
Options as for track(), except resample, fill_gaps and dropout_policy='hold', which need
the whole trial. The first frame is assembled as track() does; later frames start from
the previous solution.)")
      .def(py::init([](const Model& model, std::vector<std::string> labels, double rate, py::kwargs kwargs) {
             std::string map;
             const TrackingSettings s = TrackingSettingsFromKwargs(kwargs, &map);
             if (!map.empty()) throw InputError("Tracker: a sensor map needs the whole trial: use kinefit.track, or give model sensor names");
             return new Tracker(model, std::move(labels), rate, s);
           }),
           py::arg("model"), py::arg("labels"), py::arg("rate"))
      .def("step", &Tracker::Step, py::arg("frame"), py::arg("time_s") = py::none(),
           "Solves one frame: `frame` (len(labels), 3) metres, NaN for a missing marker; returns the coordinates "
           "(radians and metres, model.coordinate_names order). `time_s` defaults to the previous time + 1/rate.")
      .def("reset", &Tracker::Reset, "Starts over: the next frame is assembled from its markers again.")
      .def_property_readonly("last_frame", &Tracker::LastFrame,
                             "The last step's diagnostics: iterations, termination, cost, residual_rms_m, "
                             "max_position_error_m, solve_us (µs), reinitialised, failed.")
      .def_property_readonly("model", &Tracker::model, "The model tracked (with its locks).")
      .def_property_readonly("labels", &Tracker::labels)
      .def_property_readonly("frames", &Tracker::frames, "Frames stepped since the start or the last reset().");
}

}  // namespace kinefit::python
