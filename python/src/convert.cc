#include <fmt/format.h>

#include <cmath>
#include <set>

#include "bindings.h"
#include "kinefit/common/error.h"
#include "kinefit/io/trc.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/motion/lab_files.h"

namespace kinefit::python {

py::array View(const double* data, std::vector<py::ssize_t> shape, py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(double);
  for (std::size_t k = shape.size(); k-- > 0;) {
    strides[k] = stride;
    stride *= shape[k];
  }
  py::array a(py::dtype::of<double>(), shape, strides, data, owner);
  // Results are read-only views: writing into them would change the owner's state.
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

namespace {
std::string Shape(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s += (k ? ", " : "") + std::to_string(a.shape(k));
  return s + (a.ndim() == 1 ? ",)" : ")");
}
}  // namespace

TrialInput CheckedTrial(const py::array& markers_in, const std::vector<std::string>& labels, std::optional<double> rate_hz,
                        const std::optional<py::array>& times_in) {
  const Array markers = Array::ensure(markers_in);
  if (!markers || markers.ndim() != 3 || markers.shape(2) != 3) {
    throw InputError("markers must be a float array of shape (frames, markers, 3) in metres, got shape " +
                     (markers ? Shape(markers) : std::string("(not numeric)")));
  }
  const auto nf = markers.shape(0), nm = markers.shape(1);
  if (nf == 0) throw InputError("the measurements hold no frames");
  if (static_cast<py::ssize_t>(labels.size()) != nm) {
    throw InputError(fmt::format("labels: {} names for {} markers (markers has shape {}): give one label per marker", labels.size(),
                                 nm, Shape(markers)));
  }
  std::set<std::string> seen;
  for (const auto& l : labels) {
    if (l.empty()) throw InputError("labels: an empty label; every marker needs a name");
    if (!seen.insert(l).second) throw InputError("labels: '" + l + "' appears twice; every marker needs its own name");
  }
  TrialInput in;
  in.keep = markers;
  in.xyz_m = markers.data();
  in.frames = nf;
  in.labels = labels;
  if (times_in) {
    const Array times = Array::ensure(*times_in);
    if (!times || times.ndim() != 1 || times.shape(0) != nf) {
      throw InputError(fmt::format("times must be a 1-D array of {} times in seconds (one per frame), got shape {}", nf,
                                   times ? Shape(times) : std::string("(not numeric)")));
    }
    in.time_s.assign(times.data(), times.data() + nf);
    for (py::ssize_t f = 0; f < nf; ++f) {
      if (!std::isfinite(in.time_s[f])) throw InputError(fmt::format("times[{}] is {}: times must be finite seconds", f, in.time_s[f]));
    }
  } else if (!rate_hz || !(*rate_hz > 0.0) || !std::isfinite(*rate_hz)) {
    throw InputError(fmt::format("rate must be the recording's frame rate, a positive number of Hz, got {}",
                                 rate_hz ? fmt::format("{:g}", *rate_hz) : std::string("None")));
  }
  in.rate_hz = rate_hz.value_or(0.0);
  return in;
}

Measurements ToMeasurements(const TrialInput& in) {
  if (in.recording) return *in.recording;
  const auto nf = in.frames, nm = static_cast<py::ssize_t>(in.labels.size());
  io::MarkerTable t;
  t.marker_names = in.labels;
  t.units = "m";
  t.time_s = in.time_s;
  if (t.time_s.empty()) {
    for (py::ssize_t f = 0; f < nf; ++f) t.time_s.push_back(static_cast<double>(f) / in.rate_hz);
  }
  t.data_rate_hz = in.rate_hz;
  t.xyz_m.resize(nf, 3 * nm);
  for (py::ssize_t f = 0; f < nf; ++f) {
    for (py::ssize_t k = 0; k < 3 * nm; ++k) t.xyz_m(f, k) = in.xyz_m[f * 3 * nm + k];
  }
  Measurements m = MeasurementsFromMarkers(t);
  DropImplausibleSamples(m, nullptr);
  return m;
}

Measurements MeasurementsFromArray(const py::array& markers, const std::vector<std::string>& labels, std::optional<double> rate_hz,
                                   const std::optional<py::array>& times_s) {
  return ToMeasurements(CheckedTrial(markers, labels, rate_hz, times_s));
}

TrialInput TrialInputFromObject(const py::handle& trial, const char* what) {
  if (py::isinstance<Recording>(trial)) {
    TrialInput in;
    in.keep = py::reinterpret_borrow<py::object>(trial);
    in.recording = &trial.cast<const Recording&>().m;
    return in;
  }
  if (py::isinstance<py::tuple>(trial) || py::isinstance<py::list>(trial)) {
    const py::sequence s = trial.cast<py::sequence>();
    if (s.size() == 3 || s.size() == 4) {
      std::optional<py::array> times;
      if (s.size() == 4 && !s[3].is_none()) times = s[3].cast<py::array>();
      const std::optional<double> rate = s[2].is_none() ? std::nullopt : std::optional<double>(s[2].cast<double>());
      return CheckedTrial(s[0].cast<py::array>(), s[1].cast<std::vector<std::string>>(), rate, times);
    }
  }
  throw InputError(std::string(what) + ": expected a kinefit.Recording (from kinefit.read) or a tuple (markers, labels, rate[, times])");
}

Measurements TrialFromObject(const py::handle& trial, const char* what) { return ToMeasurements(TrialInputFromObject(trial, what)); }

TrackResult MakeTrackResult(Model model, TrackingResult r) {
  TrackResult out{std::move(model), std::move(r), {}, {}, {}, {}};
  const auto nf = static_cast<Eigen::Index>(out.r.states.size());
  out.coordinates.resize(nf, static_cast<Eigen::Index>(out.model.coordinates().size()));
  for (Eigen::Index f = 0; f < nf; ++f) out.coordinates.row(f) = CoordinateRow(out.model, out.r.states[f]).transpose();
  // -1 (no sample, or not measured) becomes NaN: numpy's nanmean etc. then skip it.
  out.position_error_m = (out.r.position_error_m.array() < 0.0).select(NAN, out.r.position_error_m);
  out.orientation_error_rad = (out.r.orientation_error_rad.array() < 0.0).select(NAN, out.r.orientation_error_rad);
  return out;
}

TrackingSettings TrackingSettingsFromKwargs(const py::kwargs& kwargs, std::string* map) {
  TrackingSettings s;
  for (const auto& [key_obj, value] : kwargs) {
    if (value.is_none()) continue;  // None: the default
    const std::string key = key_obj.cast<std::string>();
    auto text = [&] { return value.is_none() ? std::string() : py::str(value).cast<std::string>(); };
    auto number = [&](double* out) {
      try {
        *out = value.cast<double>();
      } catch (const py::cast_error&) {
        throw InputError(key + " must be a number, got " + py::repr(value).cast<std::string>());
      }
    };
    if (key == "solver") s.solver = text();
    else if (key == "weights") s.weights = text();
    else if (key == "robust") s.robust = text();
    else if (key == "dropout_policy") s.dropout_policy = text();
    else if (key == "map") *map = text();
    else if (key == "locks") {
      if (py::isinstance<py::str>(value)) s.locks = {text()};
      else if (!value.is_none()) s.locks = value.cast<std::vector<std::string>>();
    } else if (key == "resample") number(&s.rate_hz);
    else if (key == "fill_gaps") number(&s.fill_gaps_s);
    else if (key == "smooth") number(&s.smooth_deg);
    else if (key == "realtime") s.realtime = value.cast<bool>();
    else if (key == "allow_underdetermined") s.allow_underdetermined = value.cast<bool>();
    else {
      throw InputError("unknown option '" + key + "': the options are solver, resample, locks, weights, robust, "
                       "dropout_policy, smooth, fill_gaps, realtime, allow_underdetermined, map");
    }
  }
  // The checks of the CLI's option parser (ik --rate, --smooth, --fill-gaps bounds).
  auto bounded = [](double v, double lo, double hi, const char* option, const char* unit) {
    if (!(v >= lo && v <= hi)) throw InputError(fmt::format("{}: '{:g}' is not a number from {:g} to {:g} {}", option, v, lo, hi, unit));
  };
  if (s.rate_hz != 0.0) bounded(s.rate_hz, 1e-3, kMaxRate_hz, "--rate", "Hz");
  bounded(s.smooth_deg, 0.0, 180.0, "--smooth", "degrees per frame");
  bounded(s.fill_gaps_s, 0.0, 3600.0, "--fill-gaps", "s");
  return s;
}

}  // namespace kinefit::python
