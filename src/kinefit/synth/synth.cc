#include "kinefit/synth/synth.h"

#include <fmt/format.h>

#include <cmath>
#include <random>

#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/text.h"
#include "kinefit/io/trc.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"

namespace kinefit {

namespace {

int SensorIndex(const Model& model, const std::string& name, const std::string& option) {
  const int s = model.FindSensor(name);
  if (s < 0) {
    std::vector<std::string> names;
    for (const Sensor& x : model.sensors()) names.push_back(x.name);
    const auto close = CloseMatches(name, names);
    throw InputError(option + ": unknown sensor '" + name + "'" +
                     (close.empty() ? "; sensors: " + Join(names) : "; did you mean " + Join(close, " or ") + "?"));
  }
  return s;
}

// The truth in the columns of `angles` (degrees, metres).
io::NumericTable TruthTable(const Model& model, const MotionCurves& truth, AngleConvention angles) {
  const AngleColumns cols = AngleColumnsFor(model, angles);
  std::vector<State> states;
  for (std::size_t f = 0; f < truth.time_s.size(); ++f) states.push_back(StateFromCurves(model, truth, f));
  MotionCurves c;
  c.labels = cols.labels;
  c.is_angle = cols.is_angle;
  c.time_s = truth.time_s;
  c.values = AngleRows(model, cols, states);
  return ToMotTable(c, "truth");
}

}  // namespace

SynthResult Synthesize(const Model& model, const MotionCurves& motion, const SynthOptions& options) {
  if (!(options.noise_position_m >= 0.0) || !(options.noise_orientation_rad >= 0.0)) {
    throw InputError("noise must be >= 0");
  }
  if (model.sensors().empty()) throw InputError("model '" + model.name() + "' has no sensors to synthesise");
  const std::size_t ns = model.sensors().size();

  // Body-sensor poses the data are made with: the model's, moved by any misplacement.
  std::vector<Pose> X_segment_sensor(ns);
  for (std::size_t s = 0; s < ns; ++s) X_segment_sensor[s] = model.sensors()[s].X_segment_sensor;
  for (const Misplacement& mp : options.misplacements) {
    const int s = SensorIndex(model, mp.sensor, "--misplace");
    X_segment_sensor[s].p += mp.offset_m;
    X_segment_sensor[s].R = X_segment_sensor[s].R * MatrixFromBryant123(mp.rotation_rad);
  }
  std::vector<bool> keep(ns, true);
  for (const std::string& name : options.without) keep[SensorIndex(model, name, "--without")] = false;
  std::vector<std::pair<int, Dropout>> dropouts;
  for (const Dropout& d : options.dropouts) {
    if (!(d.t_begin_s <= d.t_end_s)) throw InputError("--dropout " + d.sensor + ": the interval is empty");
    dropouts.emplace_back(SensorIndex(model, d.sensor, "--dropout"), d);
  }

  SynthResult r;
  r.truth = motion;
  Measurements& m = r.measurements;
  std::vector<int> columns;
  for (std::size_t s = 0; s < ns; ++s) {
    if (!keep[s]) continue;
    columns.push_back(static_cast<int>(s));
    m.sensor_names.push_back(model.sensors()[s].name);
    m.kinds.push_back(model.sensors()[s].kind);
  }
  if (columns.empty()) throw InputError("--without removed every sensor");
  m.time_s = motion.time_s;
  m.samples.resize(m.time_s.size() * columns.size());

  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  KinematicsData data(model);
  for (std::size_t f = 0; f < m.time_s.size(); ++f) {
    const State state = StateFromCurves(model, motion, f);
    CalcForwardKinematics(model, state, data);
    std::vector<Vec3> centres;
    for (std::size_t j = 0; j < model.joints().size(); ++j) centres.push_back(JointCentre(data, static_cast<int>(j)));
    r.joint_centres_world.push_back(centres);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const int s = columns[c];
      const Pose X = data.X_world_segment[model.sensors()[s].segment] * X_segment_sensor[s];
      Sample& sample = m.at(f, c);
      sample.p_world = X.p;
      sample.R_world = X.R;
      // Noise is drawn for every sample (also dropped ones) so that adding a dropout does
      // not change the noise of the other samples.
      const Vec3 np(gauss(rng), gauss(rng), gauss(rng));
      const Vec3 nr(gauss(rng), gauss(rng), gauss(rng));
      if (MeasuresPosition(m.kinds[c])) sample.p_world += options.noise_position_m * np;
      if (MeasuresOrientation(m.kinds[c])) sample.R_world = sample.R_world * ExpSO3(options.noise_orientation_rad * nr);
      for (const auto& [ds, d] : dropouts) {
        if (ds == s && m.time_s[f] >= d.t_begin_s - 1e-12 && m.time_s[f] <= d.t_end_s + 1e-12) sample.quality = 0.0;
      }
    }
  }
  return r;
}

std::vector<std::filesystem::path> WriteSynthOutputs(const std::filesystem::path& dir, const Model& model,
                                                     const SynthResult& r, AngleConvention angles) {
  std::vector<std::filesystem::path> written;
  const Measurements& m = r.measurements;
  WriteMeasurements(dir / "measurements.tsv", m);
  written.push_back(dir / "measurements.tsv");
  io::WriteSto(dir / "truth.mot", TruthTable(model, r.truth, angles));
  written.push_back(dir / "truth.mot");
  std::string centres = "time";
  for (const Joint& j : model.joints()) centres += fmt::format(",{0}_x,{0}_y,{0}_z", j.name);
  centres += "\n";
  for (std::size_t f = 0; f < r.joint_centres_world.size(); ++f) {
    centres += fmt::format("{:.10g}", m.time_s[f]);
    for (const Vec3& c : r.joint_centres_world[f]) centres += fmt::format(",{:.17g},{:.17g},{:.17g}", c.x(), c.y(), c.z());
    centres += "\n";
  }
  WriteFileAtomic(dir / "joint_centres.csv", centres);
  written.push_back(dir / "joint_centres.csv");
  WriteFileAtomic(dir / "model.yaml", ModelToYaml(model, "The model these virtual measurements were made with."));
  written.push_back(dir / "model.yaml");
  bool positions_only = true;
  for (SensorKind k : m.kinds) positions_only = positions_only && k == SensorKind::kPosition;
  if (positions_only) {
    io::MarkerTable t;
    t.data_rate_hz = t.camera_rate_hz = t.orig_data_rate_hz = m.rate_hz();
    t.units = "mm";
    t.marker_names = m.sensor_names;
    t.time_s = m.time_s;
    t.xyz_m.resize(static_cast<Eigen::Index>(m.num_frames()), static_cast<Eigen::Index>(3 * m.num_sensors()));
    for (std::size_t f = 0; f < m.num_frames(); ++f) {
      t.frame_numbers.push_back(static_cast<int>(f) + 1);
      for (std::size_t s = 0; s < m.num_sensors(); ++s) {
        const Sample& x = m.at(f, s);
        const Vec3 p = x.valid() ? x.p_world : Vec3::Constant(NAN);
        t.xyz_m.block<1, 3>(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(3 * s)) = p.transpose();
      }
    }
    io::WriteTrc(dir / "markers.trc", t);
    written.push_back(dir / "markers.trc");
  }
  return written;
}

}  // namespace kinefit
