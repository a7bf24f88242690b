// The kinefit Python module (docs/python.md): arrays in, arrays out. Every call converts
// its arguments, releases the GIL for the library's work and wraps the result; messages
// of bad input are the CLI's (InputError → ValueError).
#include <pybind11/eigen.h>

#include <atomic>
#include <exception>
#include <filesystem>
#include <thread>

#include "bindings.h"
#include "kinefit/calibration/settings.h"
#include "kinefit/common/error.h"
#include "kinefit/io/force_plates.h"
#include "kinefit/results/outputs.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/model/model_file.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::python {

namespace {

py::object JsonToPython(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// --- Model -------------------------------------------------------------------------

py::list Coordinates(const Model& m) {
  py::list out;
  for (const Coordinate& c : m.coordinates()) {
    py::dict d;
    d["name"] = c.name;
    d["unit"] = std::string(c.unit == CoordinateUnit::kRadian ? "rad" : "m");
    d["joint"] = c.joint == kRootJoint ? m.root_joint().name : m.joints()[static_cast<std::size_t>(c.joint)].name;
    d["range"] = py::make_tuple(c.range_min, c.range_max);
    d["default"] = c.default_value;
    d["locked"] = c.locked;
    d["coupled"] = c.coupler >= 0;
    out.append(d);
  }
  return out;
}

py::list Sensors(const Model& m) {
  py::list out;
  for (const Sensor& s : m.sensors()) {
    py::dict d;
    d["name"] = s.name;
    d["kind"] = std::string(ToString(s.kind));
    d["segment"] = m.segments()[static_cast<std::size_t>(s.segment)].name;
    d["p_segment_sensor"] = Eigen::Vector3d(s.X_segment_sensor.p);
    d["R_segment_sensor"] = Eigen::Matrix3d(s.X_segment_sensor.R);
    out.append(d);
  }
  return out;
}

std::vector<std::string> Markers(const Model& m) {
  std::vector<std::string> out;
  for (const Sensor& s : m.sensors()) {
    if (MeasuresPosition(s.kind)) out.push_back(s.name);
  }
  return out;
}

// q: (n,) or (frames, n) → the poses of everything, frames first when q had them.
py::dict ForwardKinematics(const Model& model, const py::array& q_in) {
  const Array q = Array::ensure(q_in);
  const auto n = static_cast<py::ssize_t>(model.coordinates().size());
  if (!q || (q.ndim() != 1 && q.ndim() != 2) || q.shape(q.ndim() - 1) != n) {
    throw InputError("q must be an array of shape (" + std::to_string(n) + ",) or (frames, " + std::to_string(n) +
                     "): the model's coordinates in radians and metres (model.coordinate_names)");
  }
  const py::ssize_t nf = q.ndim() == 1 ? 1 : q.shape(0);
  for (py::ssize_t k = 0; k < nf * n; ++k) {
    if (!std::isfinite(q.data()[k])) {
      throw InputError("q holds a NaN or infinite value (frame " + std::to_string(k / n) + ", coordinate '" +
                       model.coordinates()[static_cast<std::size_t>(k % n)].name + "'): give finite radians and metres");
    }
  }
  const auto ns = static_cast<py::ssize_t>(model.sensors().size()), nseg = static_cast<py::ssize_t>(model.segments().size()),
             nj = static_cast<py::ssize_t>(model.joints().size());
  auto shape = [&](std::vector<py::ssize_t> tail) {
    if (q.ndim() == 2) tail.insert(tail.begin(), nf);
    return tail;
  };
  py::array_t<double> p_sensor(shape({ns, 3})), R_sensor(shape({ns, 3, 3})), p_seg(shape({nseg, 3})), R_seg(shape({nseg, 3, 3})),
      p_joint(shape({nj, 3}));
  double *ps = p_sensor.mutable_data(), *Rs = R_sensor.mutable_data(), *pg = p_seg.mutable_data(), *Rg = R_seg.mutable_data(),
         *pj = p_joint.mutable_data();
  {
    py::gil_scoped_release release;
    KinematicsData kd(model);
    auto put3 = [](double*& out, const Vec3& v) { for (int i = 0; i < 3; ++i) *out++ = v[i]; };
    auto put33 = [](double*& out, const Mat3& R) {
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) *out++ = R(i, j);
    };
    for (py::ssize_t f = 0; f < nf; ++f) {
      const State state = StateFromCoordinateRow(model, Eigen::Map<const Eigen::VectorXd>(q.data() + f * n, n));
      CalcForwardKinematics(model, state, kd);
      for (int s = 0; s < ns; ++s) {
        const Pose X = SensorPose(model, kd, s);
        put3(ps, X.p);
        put33(Rs, X.R);
      }
      for (const Pose& X : kd.X_world_segment) {
        put3(pg, X.p);
        put33(Rg, X.R);
      }
      for (int j = 0; j < nj; ++j) put3(pj, JointCentre(kd, j));
    }
  }
  // The markers (position sensors) in model.markers order.
  std::vector<py::ssize_t> marker_index;
  for (py::ssize_t s = 0; s < ns; ++s) {
    if (MeasuresPosition(model.sensors()[static_cast<std::size_t>(s)].kind)) marker_index.push_back(s);
  }
  py::dict d;
  d["markers"] = p_sensor.attr("take")(py::cast(marker_index), py::arg("axis") = q.ndim() == 2 ? 1 : 0);
  d["p_world_sensor"] = p_sensor;
  d["R_world_sensor"] = R_sensor;
  d["p_world_segment"] = p_seg;
  d["R_world_segment"] = R_seg;
  d["p_world_joint"] = p_joint;
  return d;
}

void BindModel(py::module_& m) {
  py::class_<Model>(m, "Model", "A biomechanical model: segments, joints, coordinates, sensors (SI units, radians).")
      .def_static(
          "load",
          [](const std::string& path, const std::string& sensors) {
            py::gil_scoped_release release;
            return opensim::LoadAnyModel(path, sensors);
          },
          py::arg("path_or_builtin"), py::arg("sensors") = "",
          "A built-in model (Model.builtins()), a model file (YAML, docs/model-format.md) or an OpenSim .osim; "
          "`sensors`: a built-in sensor set (Model.sensor_sets()) or a file, as `kinefit ik --sensors`.")
      .def_static("builtins", &BuiltinModels, "Names of the built-in models.")
      .def_static("sensor_sets", &BuiltinSensorSets, "Names of the built-in sensor sets.")
      .def_property_readonly("name", &Model::name)
      .def_property_readonly("coordinates", &Coordinates,
                             "Per coordinate: name, unit ('rad' or 'm'), joint, range (min, max), default, locked, coupled.")
      .def_property_readonly("coordinate_names", &CoordinateLabels, "The columns of track()'s coordinates.")
      .def_property_readonly("coordinate_units",
                             [](const Model& model) {
                               std::vector<std::string> u;
                               for (const auto& c : model.coordinates()) u.emplace_back(c.unit == CoordinateUnit::kRadian ? "rad" : "m");
                               return u;
                             })
      .def_property_readonly("segments",
                             [](const Model& model) {
                               std::vector<std::string> names;
                               for (const auto& s : model.segments()) names.push_back(s.name);
                               return names;
                             })
      .def_property_readonly("joints",
                             [](const Model& model) {
                               std::vector<std::string> names;
                               for (const auto& j : model.joints()) names.push_back(j.name);
                               return names;
                             })
      .def_property_readonly("markers", &Markers, "Names of the sensors that measure a position (markers, combined sensors).")
      .def_property_readonly("sensors", &Sensors, "Per sensor: name, kind, segment, its pose on the segment (m).")
      .def("reference_coordinates",
           [](const Model& model) { return Eigen::VectorXd(CoordinateRow(model, State::Reference(model))); },
           "Every coordinate at its default (the reference posture), radians and metres.")
      .def("forward_kinematics", &ForwardKinematics, py::arg("q"),
           "q: (n,) or (frames, n) coordinates (radians, metres). Returns a dict of arrays in the world frame, "
           "metres: markers (…, len(markers), 3), p_world_sensor / R_world_sensor, p_world_segment / "
           "R_world_segment (…, segments, 3[, 3]), p_world_joint (joint centres).")
      .def("to_yaml", [](const Model& model) { return ModelToYaml(model); }, "The model as a model file.")
      .def("__repr__", [](const Model& model) {
        return "<kinefit.Model '" + model.name() + "': " + std::to_string(model.segments().size()) + " segments, " +
               std::to_string(model.coordinates().size()) + " coordinates, " + std::to_string(model.sensors().size()) + " sensors>";
      });
}

// --- read --------------------------------------------------------------------------

Recording Read(const std::string& path) {
  py::gil_scoped_release release;
  Recording r;
  r.path = path;
  LabData d = LoadLabData(path);
  const char* formats[] = {"kinefit", "c3d", "trc", "opensense"};  // LabFormat order
  r.format = formats[static_cast<int>(d.format)];
  r.m = std::move(d.measurements);
  r.rate_hz = d.rate_hz > 0.0 ? d.rate_hz : r.m.rate_hz();
  r.warnings = std::move(d.warnings);
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".c3d") r.c3d = io::ReadC3d(path);  // analogs and force plates, which measurements leave out
  return r;
}

// Positions (position and combined sensors) or orientations of a recording.
py::array RecordingArray(const Recording& r, bool positions) {
  std::vector<std::size_t> cols;
  for (std::size_t s = 0; s < r.m.num_sensors(); ++s) {
    if (positions ? MeasuresPosition(r.m.kinds[s]) : MeasuresOrientation(r.m.kinds[s])) cols.push_back(s);
  }
  const auto nf = static_cast<py::ssize_t>(r.m.num_frames()), nc = static_cast<py::ssize_t>(cols.size());
  py::array_t<double> a(positions ? std::vector<py::ssize_t>{nf, nc, 3} : std::vector<py::ssize_t>{nf, nc, 3, 3});
  double* out = a.mutable_data();
  for (py::ssize_t f = 0; f < nf; ++f) {
    for (std::size_t s : cols) {
      const Sample& x = r.m.at(static_cast<std::size_t>(f), s);
      if (positions) {
        for (int i = 0; i < 3; ++i) *out++ = x.valid() ? x.p_world[i] : NAN;
      } else {
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) *out++ = x.valid() ? x.R_world(i, j) : NAN;
      }
    }
  }
  return a;
}

std::vector<std::string> RecordingLabels(const Recording& r, bool positions) {
  std::vector<std::string> out;
  for (std::size_t s = 0; s < r.m.num_sensors(); ++s) {
    if (positions ? MeasuresPosition(r.m.kinds[s]) : MeasuresOrientation(r.m.kinds[s])) out.push_back(r.m.sensor_names[s]);
  }
  return out;
}

py::list ForcePlates(const Recording& r) {
  py::list out;
  if (!r.c3d) return out;
  for (const io::ForcePlate& p : io::ReadForcePlates(*r.c3d)) {
    const io::PlateWrenches w = io::ComputeWrenches(*r.c3d, p);
    py::dict d;
    d["type"] = p.type;
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> corners;
    for (int k = 0; k < 4; ++k) corners.row(k) = p.corners_m[static_cast<std::size_t>(k)].transpose();
    d["corners_m"] = corners;
    d["centre_m"] = p.centre_m;
    d["R_lab_plate"] = p.R_lab_plate;
    d["origin_m"] = p.origin_m;
    d["channels"] = p.channels;
    d["force_N"] = w.force_N;
    d["moment_centre_Nm"] = w.moment_centre_Nm;
    d["cop_m"] = w.cop_m;
    d["free_moment_Nm"] = w.free_moment_Nm;
    out.append(d);
  }
  return out;
}

void BindRecording(py::module_& m) {
  py::class_<Recording>(m, "Recording", "A measurement file as kinefit reads it (kinefit.read).")
      .def_readonly("path", &Recording::path)
      .def_readonly("format", &Recording::format, "kinefit, c3d, trc or opensense")
      .def_readonly("rate", &Recording::rate_hz, "Frame rate, Hz (as the file declares it, else from the times)")
      .def_readonly("warnings", &Recording::warnings)
      .def_property_readonly("times", [](const Recording& r) { return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(r.m.time_s.data(), static_cast<Eigen::Index>(r.m.time_s.size()))); },
                             "Frame times, s (a C3D's on the recording's clock, matching its events)")
      .def_property_readonly("markers", [](const Recording& r) { return RecordingArray(r, true); },
                             "(frames, len(labels), 3) positions in metres, NaN where missing")
      .def_property_readonly("labels", [](const Recording& r) { return RecordingLabels(r, true); })
      .def_property_readonly("orientations", [](const Recording& r) { return RecordingArray(r, false); },
                             "(frames, len(orientation_labels), 3, 3) R_world_sensor, NaN where missing (IMUs)")
      .def_property_readonly("orientation_labels", [](const Recording& r) { return RecordingLabels(r, false); })
      .def_property_readonly("events",
                             [](const Recording& r) {
                               py::list out;
                               for (const TrialEvent& e : r.m.events) out.append(py::dict(py::arg("context") = e.context, py::arg("label") = e.label, py::arg("time_s") = e.time_s));
                               return out;
                             },
                             "C3D events: dicts of context ('Left'), label ('Foot Strike'), time_s")
      .def_property_readonly("analogs", [](const Recording& r) { return r.c3d ? Eigen::MatrixXd(r.c3d->analog) : Eigen::MatrixXd(); },
                             "C3D analog samples × channels, scaled to the channels' units")
      .def_property_readonly("analog_labels", [](const Recording& r) { return r.c3d ? r.c3d->analog_labels : std::vector<std::string>{}; })
      .def_property_readonly("analog_units", [](const Recording& r) { return r.c3d ? r.c3d->analog_units : std::vector<std::string>{}; })
      .def_property_readonly("analog_rate", [](const Recording& r) { return r.c3d ? r.c3d->analog_rate_hz : 0.0; }, "Hz")
      .def_property_readonly("force_plates", &ForcePlates,
                             "C3D force plates: dicts of type, corners_m, centre_m, R_lab_plate, origin_m, channels and per "
                             "analog sample force_N, moment_centre_Nm (at the plate centre), cop_m, free_moment_Nm (lab frame)")
      .def("__repr__", [](const Recording& r) {
        return "<kinefit.Recording " + r.format + " '" + r.path + "': " + std::to_string(r.m.num_frames()) + " frames, " +
               std::to_string(r.m.num_sensors()) + " sensors>";
      });
  m.def("read", &Read, py::arg("path"),
        "Reads a C3D, TRC, OpenSense .sto, kinefit .tsv or a `kinefit synth` directory as `kinefit ik --data` does.");
}

// --- track -------------------------------------------------------------------------

struct TrackJob {
  Model model;
  Measurements data;
  TrackingOptions options;
  std::vector<std::string> notes;
};

TrackJob PrepareJob(const Model& model, Measurements data, const py::kwargs& kwargs) {
  std::string map;
  const TrackingSettings s = TrackingSettingsFromKwargs(kwargs, &map);
  TrackingInputs in = PrepareTrackingInputs(model, std::move(data), map, s.locks);
  TrackingOptions o = MakeTrackingOptions(s, in.model);
  return {std::move(in.model), std::move(in.data), o, std::move(in.notes)};
}

TrackResult RunJob(TrackJob& job) {
  TrackResult r = MakeTrackResult(job.model, Track(job.model, job.data, job.options));
  r.notes = std::move(job.notes);
  return r;
}

Measurements DataArgument(const py::object& data, const py::object& labels, const py::object& rate, const py::object& times) {
  if (py::isinstance<Recording>(data)) {
    if (!labels.is_none() || !rate.is_none() || !times.is_none()) {
      throw InputError("track: a Recording carries its labels, rate and times: give only the Recording");
    }
    return data.cast<const Recording&>().m;
  }
  if (labels.is_none()) throw InputError("track: give the markers' labels (one name per marker)");
  std::optional<py::array> t;
  if (!times.is_none()) t = times.cast<py::array>();
  return MeasurementsFromArray(data.cast<py::array>(), labels.cast<std::vector<std::string>>(),
                               rate.is_none() ? std::nullopt : std::optional<double>(rate.cast<double>()), t);
}

std::vector<TrackResult> TrackMany(const Model& model, const py::list& trials, int threads, const py::kwargs& kwargs) {
  if (threads < 0) throw InputError("threads must be >= 1 (0: one per CPU)");
  // With the GIL: only what reads Python objects (checks, buffers, options). Building the
  // measurements and the job is per trial and runs in the threads.
  std::string map;
  const TrackingSettings settings = TrackingSettingsFromKwargs(kwargs, &map);
  std::vector<TrialInput> inputs;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const std::string name = "trials[" + std::to_string(k) + "]";
    try {
      inputs.push_back(TrialInputFromObject(trials[k], name.c_str()));
    } catch (const InputError& e) {
      throw InputError(name + ": " + e.what());
    }
  }
  std::vector<std::optional<TrackResult>> results(inputs.size());
  std::vector<std::string> errors(inputs.size());
  std::vector<std::exception_ptr> other(inputs.size());
  {
    py::gil_scoped_release release;
    const unsigned n = threads > 0 ? static_cast<unsigned>(threads) : std::max(1u, std::thread::hardware_concurrency());
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t k; (k = next++) < inputs.size();) {
        try {
          TrackingInputs in = PrepareTrackingInputs(model, ToMeasurements(inputs[k]), map, settings.locks);
          const TrackingOptions options = MakeTrackingOptions(settings, in.model);  // may throw: not inside the braces (PR66139)
          TrackJob job{std::move(in.model), std::move(in.data), options, std::move(in.notes)};
          results[k] = RunJob(job);
        } catch (const InputError& e) {
          errors[k] = e.what();
        } catch (...) {
          other[k] = std::current_exception();
        }
      }
    };
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < std::min<std::size_t>(n, inputs.size()); ++t) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  std::vector<TrackResult> out;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    if (!errors[k].empty()) throw InputError("trials[" + std::to_string(k) + "]: " + errors[k]);
    if (other[k]) std::rethrow_exception(other[k]);
    out.push_back(std::move(*results[k]));
  }
  return out;
}

py::dict Flags(const TrackingResult& r) {
  const auto nf = static_cast<py::ssize_t>(r.frames.size());
  const char* names[] = {"failed", "poor", "reinitialised", "underdetermined", "gap_filled", "met_budget"};
  py::dict d;
  for (int k = 0; k < 6; ++k) {
    py::array_t<bool> a(nf);
    bool* out = a.mutable_data();
    for (const FrameResult& f : r.frames) {
      const bool v[] = {f.failed, f.poor, f.reinitialised, f.underdetermined, f.gap_filled, f.met_budget};
      *out++ = v[k];
    }
    d[names[k]] = a;
  }
  return d;
}

void BindTrack(py::module_& m) {
  py::class_<TrackResult>(m, "TrackingResult", "What track() returns: coordinates per frame with errors and diagnostics.")
      .def_property_readonly("coordinates",
                             [](py::object self) {
                               const auto& r = self.cast<const TrackResult&>();
                               return View(r.coordinates.data(), {r.coordinates.rows(), r.coordinates.cols()}, self);
                             },
                             "(frames, len(coordinate_names)) radians and metres (read-only view)")
      .def_property_readonly("coordinate_names", [](const TrackResult& r) { return CoordinateLabels(r.model); })
      .def_property_readonly("coordinate_units",
                             [](const TrackResult& r) {
                               std::vector<std::string> u;
                               for (const auto& c : r.model.coordinates()) u.emplace_back(c.unit == CoordinateUnit::kRadian ? "rad" : "m");
                               return u;
                             })
      .def_property_readonly("times", [](py::object self) {
        const auto& r = self.cast<const TrackResult&>();
        return View(r.r.time_s.data(), {static_cast<py::ssize_t>(r.r.time_s.size())}, self);
      }, "Frame times, s")
      .def_property_readonly("sensor_names",
                             [](const TrackResult& r) {
                               std::vector<std::string> names;
                               for (const auto& s : r.model.sensors()) names.push_back(s.name);
                               return names;
                             })
      .def_property_readonly("marker_errors",
                             [](py::object self) {
                               const auto& r = self.cast<const TrackResult&>();
                               return View(r.position_error_m.data(), {r.position_error_m.rows(), r.position_error_m.cols()}, self);
                             },
                             "(frames, sensors) position error, m; NaN where the sensor had no sample or measures no position")
      .def_property_readonly("orientation_errors",
                             [](py::object self) {
                               const auto& r = self.cast<const TrackResult&>();
                               return View(r.orientation_error_rad.data(), {r.orientation_error_rad.rows(), r.orientation_error_rad.cols()}, self);
                             },
                             "(frames, sensors) orientation error, rad; NaN where none")
      .def_property_readonly("flags", [](const TrackResult& r) { return Flags(r.r); },
                             "Per-frame bool arrays: failed, poor, reinitialised, underdetermined, gap_filled, met_budget")
      .def_property_readonly("iterations",
                             [](const TrackResult& r) {
                               std::vector<int> it;
                               for (const auto& f : r.r.frames) it.push_back(f.report.iterations);
                               return it;
                             })
      .def_property_readonly("solve_us",
                             [](const TrackResult& r) {
                               std::vector<double> us;
                               for (const auto& f : r.r.frames) us.push_back(f.solve_us);
                               return us;
                             }, "Per-frame solve time, µs")
      .def_property_readonly("segment_poses",
                             [](const TrackResult& r) {
                               const auto nf = static_cast<py::ssize_t>(r.r.X_world_segment.size()),
                                          ns = static_cast<py::ssize_t>(r.model.segments().size());
                               py::array_t<double> T({nf, ns, py::ssize_t{4}, py::ssize_t{4}});
                               double* out = T.mutable_data();
                               for (const auto& frame : r.r.X_world_segment) {
                                 for (const Pose& X : frame) {
                                   Eigen::Matrix<double, 4, 4, Eigen::RowMajor> H = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>::Identity();
                                   H.topLeftCorner<3, 3>() = X.R;
                                   H.topRightCorner<3, 1>() = X.p;
                                   std::copy(H.data(), H.data() + 16, out);
                                   out += 16;
                                 }
                               }
                               return T;
                             },
                             "(frames, segments, 4, 4) X_world_segment, metres")
      .def_property_readonly("summary",
                             [](const TrackResult& r) {
                               RunInfo info;
                               info.model_name = r.model.name();
                               info.duration_s = r.r.time_s.empty() ? 0.0 : r.r.time_s.back() - r.r.time_s.front();
                               info.rate_hz = r.r.time_s.size() > 1 ? (r.r.time_s.size() - 1) / info.duration_s : 0.0;
                               return JsonToPython(SummaryJson(r.model, r.r, info, nullptr).dump());
                             },
                             "The run's summary, as summary.json of `kinefit ik`")
      .def_property_readonly("warnings", [](const TrackResult& r) { return r.r.warnings; })
      .def_property_readonly("notes", [](const TrackResult& r) { return r.notes; })
      .def_property_readonly("model", [](const TrackResult& r) { return r.model; }, "The model tracked (locks, map sensors)")
      .def_property_readonly("solver", [](const TrackResult& r) { return r.r.solver; })
      .def_property_readonly("compute_s", [](const TrackResult& r) { return r.r.compute_s; }, "Wall time of the frame loop, s");

  m.def(
      "track",
      [](const Model& model, py::object data, py::object labels, py::object rate, py::object times, py::kwargs kwargs) {
        TrackJob job = PrepareJob(model, DataArgument(data, labels, rate, times), kwargs);
        py::gil_scoped_release release;
        return RunJob(job);
      },
      py::arg("model"), py::arg("data"), py::arg("labels") = py::none(), py::arg("rate") = py::none(), py::kw_only(),
      py::arg("times") = py::none(), "Tracks a trial; see docs/python.md.");
  m.def("track_many", &TrackMany, py::arg("model"), py::arg("trials"), py::kw_only(), py::arg("threads") = 0,
        "Tracks trials in parallel threads (GIL released); trials are Recordings or (markers, labels, rate[, times]).");
}

// --- calibrate ---------------------------------------------------------------------

struct CalibrateResult {
  CalibrationResult r;
  std::vector<std::string> notes;
};

CalibrationSettings CalibrationSettingsFromKwargs(const py::kwargs& kwargs, std::string* map, std::string* name) {
  CalibrationSettings s;
  auto strings = [](const py::handle& v) {
    if (py::isinstance<py::str>(v)) return std::vector<std::string>{v.cast<std::string>()};
    return v.cast<std::vector<std::string>>();
  };
  for (const auto& [key_obj, value] : kwargs) {
    if (value.is_none()) continue;  // None: the default
    const std::string key = key_obj.cast<std::string>();
    if (key == "map") *map = value.cast<std::string>();
    else if (key == "name") *name = value.cast<std::string>();
    else if (key == "reference_exercise") s.reference_exercise = value.cast<int>();
    else if (key == "reference_at") s.reference_at_s = value.cast<double>();
    else if (key == "reference_duration") s.reference_duration_s = value.cast<double>();
    else if (key == "frame_selection") s.frame_selection = value.cast<std::string>();
    else if (key == "knee_axis") s.lateral_axis = value.cast<std::string>();
    else if (key == "min_rotation_change") s.min_rotation_change_deg = value.cast<double>();
    else if (key == "epsilon_k") s.epsilon_k_mm = value.cast<double>();
    else if (key == "keep_unmoved") s.keep_unmoved = value.cast<bool>();
    else if (key == "no_refine") s.no_refine = value.cast<bool>();
    else if (key == "refine_centres") s.refine_centres = value.cast<bool>();
    else if (key == "refine_frames") s.refine_frames = value.cast<int>();
    else if (key == "refine_iterations") s.refine_iterations = value.cast<int>();
    else if (key == "landmarks") s.landmarks = strings(value);
    else if (key == "hip_regressions") s.hip_regressions = strings(value);
    else if (key == "pelvis_landmarks") s.pelvis_landmarks = value.cast<std::string>();
    else if (key == "foot_landmarks") s.foot_landmarks = strings(value);
    else if (key == "leg_length_mm") s.leg_length_mm = value.cast<double>();
    else if (key == "time_ranges") s.time_ranges = strings(value);
    else if (key == "hinge_tolerance") s.hinge_tolerance = value.cast<double>();
    else {
      throw InputError("unknown option '" + key + "': the options are `kinefit calibrate`'s: map, name, reference_exercise, "
                       "reference_at, reference_duration, frame_selection, knee_axis, min_rotation_change, epsilon_k, "
                       "keep_unmoved, no_refine, refine_centres, refine_frames, refine_iterations, landmarks, "
                       "hip_regressions, pelvis_landmarks, foot_landmarks, leg_length_mm, time_ranges, hinge_tolerance");
    }
  }
  return s;
}

CalibrateResult CalibratePy(const Model& generic, const py::list& exercises, const py::kwargs& kwargs) {
  std::string map, name;
  const CalibrationSettings s = CalibrationSettingsFromKwargs(kwargs, &map, &name);
  std::vector<Measurements> data;
  std::vector<std::string> names;
  for (std::size_t k = 0; k < exercises.size(); ++k) {
    data.push_back(TrialFromObject(exercises[k], ("exercises[" + std::to_string(k) + "]").c_str()));
    names.push_back(py::isinstance<Recording>(exercises[k])
                        ? std::filesystem::path(exercises[k].cast<const Recording&>().path).filename().string()
                        : "exercise " + std::to_string(k + 1));
  }
  py::gil_scoped_release release;
  CalibrationInputs in = PrepareCalibrationInputs(generic, std::move(data), map);
  const CalibrationOptions o = MakeCalibrationOptions(s, names);
  CalibrateResult out{Calibrate(in.generic, in.exercises, o), std::move(in.notes)};
  if (!name.empty()) {
    ModelSpec spec = ToSpec(out.r.model);
    spec.name = name;
    out.r.model = BuildModel(spec);
  }
  return out;
}

void BindCalibrate(py::module_& m) {
  py::class_<CalibrateResult>(m, "CalibrationResult", "What calibrate() returns: the subject model and the feedback per joint.")
      .def_property_readonly("model", [](const CalibrateResult& c) { return c.r.model; }, "The calibrated subject model")
      .def_property_readonly("problems", [](const CalibrateResult& c) { return c.r.problems; },
                             "Why the result must not be trusted (empty: every verdict can be relied on); the CLI refuses to "
                             "write such a model without --accept-problems")
      .def_property_readonly("trusted", [](const CalibrateResult& c) { return c.r.problems.empty(); })
      .def_property_readonly("warnings", [](const CalibrateResult& c) { return c.r.warnings; })
      .def_property_readonly("notes", [](const CalibrateResult& c) { return c.notes; })
      .def_property_readonly("joints",
                             [](const CalibrateResult& c) {
                               py::list out;
                               for (const JointCalibration& j : c.r.joints) {
                                 out.append(py::dict(py::arg("name") = j.name, py::arg("verdict") = std::string(ToString(j.verdict)),
                                                     py::arg("message") = j.message, py::arg("method") = j.method,
                                                     py::arg("c_parent_m") = Eigen::Vector3d(j.c_parent),
                                                     py::arg("c_world_reference_m") = Eigen::Vector3d(j.c_world_reference),
                                                     py::arg("rms_m") = j.rms_m, py::arg("frames_used") = j.frames_used));
                               }
                               return out;
                             },
                             "Per joint: name, verdict, message, method, centre (m), rms_m, frames_used")
      .def_property_readonly("report", [](const CalibrateResult& c) { return JsonToPython(FormatCalibrationJson(c.r)); },
                             "calibration.json's content")
      .def_property_readonly("table", [](const CalibrateResult& c) { return FormatCalibrationTable(c.r); },
                             "The per-joint table `kinefit calibrate` prints");
  m.def("calibrate", &CalibratePy, py::arg("model"), py::arg("exercises"),
        "Calibrates a subject model from exercises (Recordings or (markers, labels, rate[, times])); options are "
        "`kinefit calibrate`'s.");
}

}  // namespace

PYBIND11_MODULE(_kinefit, m) {
  m.doc() = "kinefit: motion capture onto a biomechanical model (the C++ library; use the `kinefit` package).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const ResourceError& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    }
  });
  BindModel(m);
  BindRecording(m);
  BindTrack(m);
  BindTracker(m);
  BindCalibrate(m);
}

}  // namespace kinefit::python
