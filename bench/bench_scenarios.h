// Benchmark scenarios shared by the Simbody comparison (simbody_benchmark.cc) and its
// agreement test: a model, virtual measurements along a motion, and the per-frame sample
// arrays every FrameSolver takes. Also the one residual measure all solvers are scored
// with, computed from segment poses so that no solver's own report is trusted.
#pragma once

#include <cmath>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/opensim/ik_setup.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/synth/motion.h"
#include "kinefit/synth/synth.h"

namespace kinefit::bench {

struct Scenario {
  Model model;
  SynthResult data;
  std::vector<std::vector<Sample>> frames;  // per frame, per model sensor (model order)
  State initial;                            // the exact posture of frame 0
  double rate_hz = 50.0;
};

// A smooth, non-planar motion for any model (the built-in motions name only the
// lower-limb joints): every coordinate a slow sine of its own.
inline MotionCurves GenericMotion(const Model& model, double rate_hz, double duration_s) {
  MotionCurves c;
  c.labels = MotionLabels(model);
  const auto n = static_cast<Eigen::Index>(duration_s * rate_hz) + 1;
  c.values.resize(n, static_cast<Eigen::Index>(c.labels.size()));
  for (Eigen::Index f = 0; f < n; ++f) {
    const double t = static_cast<double>(f) / rate_hz;
    c.time_s.push_back(t);
    for (Eigen::Index k = 0; k < c.values.cols(); ++k) {
      const double amp = k < 3 ? 0.1 : 0.4;
      c.values(f, k) = (k == 2 ? 0.9 : 0.0) + amp * std::sin(0.7 * t + 0.37 * static_cast<double>(k));
    }
  }
  return c;
}

// `ring_markers_per_segment` > 0 replaces the sensor set by that many markers per
// segment on a ring around the bone (the marker-count scaling study); at least 3 per
// segment keep every segment's pose observable.
inline std::vector<SensorSpec> RingMarkers(const Model& model, int per_segment) {
  std::vector<SensorSpec> specs;
  for (const Segment& seg : model.segments()) {
    for (int k = 0; k < per_segment; ++k) {
      const double a = 2.0 * M_PI * k / per_segment;
      SensorSpec s;
      s.name = seg.name + "_m" + std::to_string(k);
      s.kind = "position";
      s.segment = seg.name;
      s.X_segment_sensor.p = Vec3(0.06 * std::cos(a), 0.06 * std::sin(a), -0.05 - 0.2 * k / per_segment);
      specs.push_back(s);
    }
  }
  return specs;
}

// Virtual data for `model` at 50 Hz: the built-in sit-down motion for the lower-limb
// model's joints, GenericMotion otherwise.
// Virtual data for `model` along `motion` (its sample rate `rate_hz`).
inline Scenario MakeScenario(Model model, const MotionCurves& motion, double rate_hz, double noise_m, double noise_rad) {
  SynthOptions o;
  o.noise_position_m = noise_m;
  o.noise_orientation_rad = noise_rad;
  Scenario sc{model, Synthesize(model, motion, o), {}, {}, rate_hz};
  for (std::size_t f = 0; f < sc.data.measurements.num_frames(); ++f) {
    std::vector<Sample> x(sc.model.sensors().size());
    for (std::size_t s = 0; s < x.size(); ++s) x[s] = sc.data.measurements.at(f, s);  // same order as the model
    sc.frames.push_back(std::move(x));
  }
  sc.initial = StateFromCurves(sc.model, sc.data.truth, 0);
  return sc;
}

inline Scenario MakeScenario(Model model, double noise_m, double noise_rad, bool sit_down = true) {
  const double rate_hz = 50.0;
  const MotionCurves motion =
      sit_down ? SampleBuiltinMotion("sit-down", model, rate_hz) : GenericMotion(model, rate_hz, 6.0);
  return MakeScenario(std::move(model), motion, rate_hz, noise_m, noise_rad);
}

// OpenSim's gait2354 subject in ../shared (MANIFEST), when it is there.
inline std::filesystem::path Gait2354Dir() {
  return std::filesystem::path(KINEFIT_SHARED_DIR) / "data" / "gait" / "opensim-gait2354";
}
inline bool HaveGait2354() { return std::filesystem::exists(Gait2354Dir() / "subject01_simbody.osim"); }

// The gait2354 subject (23 coordinates: custom hips, knees with spline translations,
// pins, locked subtalar and mtp angles) with the markers of the IK setup's weighted tasks
// (31, all in the TRC: tests/opensim), moving along OpenSim's own IK result of the walk.
inline Scenario Gait2354Scenario(double noise_m) {
  const std::filesystem::path dir = Gait2354Dir();
  ModelSpec spec = opensim::ReadOsim((dir / "subject01_simbody.osim").string()).spec;
  const opensim::IkSetup setup = opensim::ReadIkSetup((dir / "subject01_Setup_IK.xml").string());
  std::vector<SensorSpec> used;
  for (const auto& task : setup.marker_tasks) {
    if (!task.apply || task.weight <= 0) continue;
    for (const SensorSpec& s : spec.sensors)
      if (s.name == task.name) used.push_back(s);
  }
  spec.sensors = used;
  Model model = BuildModel(spec);
  const MotionCurves motion = ReadMotion(dir / "subject01_walk1_ik.mot", model);
  const double rate_hz = 1.0 / (motion.time_s[1] - motion.time_s[0]);
  return MakeScenario(std::move(model), motion, rate_hz, noise_m, 0.0);
}

inline Scenario MakeScenario(const std::string& model_name, const std::string& sensors, double noise_m,
                             double noise_rad, int ring_markers_per_segment = 0) {
  Model model = LoadModel(model_name, sensors);
  if (ring_markers_per_segment > 0) model = WithSensors(model, RingMarkers(model, ring_markers_per_segment));
  return MakeScenario(std::move(model), noise_m, noise_rad, model_name == "lower-limb");
}

// Sums of squared sensor residuals of one frame, from the segment poses a solver found.
struct Residuals {
  double position_sq = 0.0;     // Σ |p_pred − p_meas|² over present position-measuring sensors (m²)
  long positions = 0;
  double orientation_sq = 0.0;  // Σ angle(R_measᵀ R_pred)² over present orientation sensors (rad²)
  long orientations = 0;
  void Add(const Residuals& r) {
    position_sq += r.position_sq, positions += r.positions;
    orientation_sq += r.orientation_sq, orientations += r.orientations;
  }
  double position_rms_m() const { return positions ? std::sqrt(position_sq / static_cast<double>(positions)) : 0.0; }
  double orientation_rms_rad() const {
    return orientations ? std::sqrt(orientation_sq / static_cast<double>(orientations)) : 0.0;
  }
};

inline Residuals FrameResiduals(const Model& model, std::span<const Sample> samples,
                                std::span<const Pose> X_world_segment) {
  Residuals r;
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const Sensor& sensor = model.sensors()[s];
    if (!samples[s].valid()) continue;
    const Pose X = X_world_segment[sensor.segment] * sensor.X_segment_sensor;
    if (MeasuresPosition(sensor.kind)) r.position_sq += (X.p - samples[s].p_world).squaredNorm(), ++r.positions;
    if (MeasuresOrientation(sensor.kind)) {
      r.orientation_sq += LogSO3(samples[s].R_world.transpose() * X.R).squaredNorm();
      ++r.orientations;
    }
  }
  return r;
}

}  // namespace kinefit::bench
