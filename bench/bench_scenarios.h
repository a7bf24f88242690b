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

// Holds every locked coordinate's column of `motion` at its default value, as the solvers
// hold it, so that virtual data of a model with locks stay consistent.
inline void HoldLocked(const Model& model, MotionCurves& motion) {
  for (const Coordinate& c : model.coordinates()) {
    if (!c.locked) continue;
    for (std::size_t k = 0; k < motion.labels.size(); ++k)
      if (motion.labels[k] == c.name) motion.values.col(static_cast<Eigen::Index>(k)).setConstant(c.default_value);
  }
}

// A gait2354-like model built here, so the gait benchmark runs without ../shared: the same
// topology and coordinate count (23: free pelvis 6, hips 3 rotations each and the lumbar
// joint as custom joints, knees custom with spline translations of the angle, ankle,
// subtalar and mtp pins with subtalar and mtp locked), 12 bodies, 31 markers. Segment
// sizes are an adult's; y is up, as in OpenSim.
inline Model GaitLikeModel() {
  std::string y = "kinefit_model: 1\nname: gait2354-like\nsegments:\n  - {name: pelvis}\n  - {name: torso}\n";
  const char* sides[] = {"r", "l"};
  for (const char* sd : sides)
    for (const char* seg : {"femur_", "tibia_", "talus_", "calcn_", "toes_"}) y += std::string("  - {name: ") + seg + sd + "}\n";
  auto rotations3 = [](const std::string& a, const std::string& b, const std::string& c) {
    return "    transform:\n      - {axis: [0, 0, 1], coordinates: [" + a + "]}\n      - {axis: [1, 0, 0], coordinates: [" + b +
           "]}\n      - {axis: [0, 1, 0], coordinates: [" + c +
           "]}\n      - {axis: [1, 0, 0]}\n      - {axis: [0, 1, 0]}\n      - {axis: [0, 0, 1]}\n";
  };
  y += "joints:\n  - name: back\n    type: custom\n    parent: pelvis\n    child: torso\n"
       "    parent_frame: {position: [-0.1007, 0.0815, 0]}\n    coordinates: [{name: lumbar_extension}, {name: lumbar_bending}, {name: lumbar_rotation}]\n" +
       rotations3("lumbar_extension", "lumbar_bending", "lumbar_rotation");
  for (const char* sd : sides) {
    const std::string s = sd, z = s == "r" ? "0.0835" : "-0.0835", m = s == "r" ? "" : "-";
    y += "  - name: hip_" + s + "\n    type: custom\n    parent: pelvis\n    child: femur_" + s +
         "\n    parent_frame: {position: [-0.0707, -0.0661, " + z + "]}\n    coordinates: [{name: hip_flexion_" + s +
         "}, {name: hip_adduction_" + s + "}, {name: hip_rotation_" + s + "}]\n" +
         rotations3("hip_flexion_" + s, "hip_adduction_" + s, "hip_rotation_" + s);
    // OpenSim's knee: flexion about z, the tibia's origin sliding along splines of it.
    y += "  - name: knee_" + s + "\n    type: custom\n    parent: femur_" + s + "\n    child: tibia_" + s +
         "\n    coordinates: [{name: knee_angle_" + s + ", range_deg: [-120, 10]}]\n    transform:\n"
         "      - {axis: [0, 0, 1], coordinates: [knee_angle_" + s + "]}\n      - {axis: [0, 1, 0]}\n      - {axis: [1, 0, 0]}\n"
         "      - {axis: [1, 0, 0], coordinates: [knee_angle_" + s + "], function: {type: natural_cubic_spline, "
         "x: [-2.094, -1.745, -1.396, -1.047, -0.698, -0.349, -0.175, 0.197, 0.337, 0.489, 0.663, 1.0, 2.094], "
         "y: [-0.0032, 0.00179, 0.00411, 0.0041, 0.00212, -0.001, -0.0031, -0.005227, -0.005435, -0.005574, -0.005435, -0.005253, -0.0025]}}\n"
         "      - {axis: [0, 1, 0], coordinates: [knee_angle_" + s + "], function: {type: natural_cubic_spline, "
         "x: [-2.094, -1.222, -0.524, -0.349, -0.175, 0.159, 2.094], y: [-0.4226, -0.4082, -0.399, -0.3976, -0.3966, -0.395264, -0.396]}}\n"
         "      - {axis: [0, 0, 1]}\n";
    y += "  - {name: ankle_" + s + ", type: revolute, parent: tibia_" + s + ", child: talus_" + s +
         ", parent_frame: {position: [0, -0.43, 0]}, axes: [[" + m + "0.1048, " + m + "0.1741, 0.9791]], coordinates: [{name: ankle_angle_" + s + "}]}\n";
    y += "  - {name: subtalar_" + s + ", type: revolute, parent: talus_" + s + ", child: calcn_" + s +
         ", parent_frame: {position: [-0.0488, -0.0419, " + m + "0.00792]}, axes: [[0.7879, 0.6047, " + m +
         "0.1168]], coordinates: [{name: subtalar_angle_" + s + ", locked: true}]}\n";
    y += "  - {name: mtp_" + s + ", type: revolute, parent: calcn_" + s + ", child: toes_" + s +
         ", parent_frame: {position: [0.1788, -0.002, " + m + "0.00108]}, axes: [[" + m + "0.5809, 0, 0.8139]], coordinates: [{name: mtp_angle_" + s +
         ", locked: true}]}\n";
  }
  // Markers: 4 pelvis, 5 torso, per side 3 femur, 3 tibia, 3 calcaneus, 2 toes.
  struct M { std::string seg; double x, y, z; bool mirror; };
  std::vector<M> markers = {{"pelvis", 0.01, 0.02, 0.128, false}, {"pelvis", 0.01, 0.02, -0.128, false},
                            {"pelvis", -0.155, 0.035, 0.0, false}, {"pelvis", -0.12, 0.05, 0.05, false},
                            {"torso", -0.03, 0.42, 0.0, false}, {"torso", 0.03, 0.35, 0.17, false},
                            {"torso", 0.03, 0.35, -0.17, false}, {"torso", -0.1, 0.3, 0.0, false},
                            {"torso", 0.08, 0.2, 0.0, false}};
  for (const M& per_side : std::vector<M>{{"femur_", 0.0, -0.2, 0.08, true}, {"femur_", 0.03, -0.35, 0.05, true},
                                          {"femur_", -0.01, -0.4, 0.05, true}, {"tibia_", 0.0, -0.04, 0.06, true},
                                          {"tibia_", 0.02, -0.2, 0.06, true}, {"tibia_", 0.0, -0.4, 0.05, true},
                                          {"calcn_", -0.02, 0.03, 0.0, true}, {"calcn_", 0.1, 0.01, 0.04, true},
                                          {"calcn_", 0.1, 0.01, -0.03, true}, {"toes_", 0.05, 0.0, 0.01, true},
                                          {"toes_", 0.03, 0.01, -0.03, true}}) {
    for (const char* sd : sides) {
      M m = per_side;
      m.seg += sd;
      if (sd[0] == 'l') m.z = -m.z;
      markers.push_back(m);
    }
  }
  y += "sensors:\n";
  for (std::size_t k = 0; k < markers.size(); ++k) {
    y += "  - {name: m" + std::to_string(k) + ", type: position, segment: " + markers[k].seg + ", position: [" +
         std::to_string(markers[k].x) + ", " + std::to_string(markers[k].y) + ", " + std::to_string(markers[k].z) + "]}\n";
  }
  return BuildModel(ParseModelYaml(y, "gait2354-like.yaml"));
}

// Virtual data of GaitLikeModel on GenericMotion (locked coordinates held), 100 frames.
inline Scenario GaitLikeScenario(double noise_m) {
  Model model = GaitLikeModel();
  MotionCurves motion = GenericMotion(model, 50.0, 2.0);
  HoldLocked(model, motion);
  return MakeScenario(std::move(model), motion, 50.0, noise_m, 0.0);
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
