// Virtual subjects and calibration exercises for the calibration tests.
#pragma once

#include <cmath>
#include <tuple>
#include <utility>
#include <string>
#include <vector>

#include "kinefit/calibration/calibration.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/synth/synth.h"

namespace kinefit::test {

inline Model Generic(const std::string& sensors) { return LoadModel("lower-limb", sensors); }

// A subject unlike the generic model: other segment lengths, hip width, and every sensor
// moved on its segment (up to 3 cm, up to 12° for sensors that measure orientation).
inline Model Subject(const std::string& sensors) {
  const Model generic = Generic(sensors);
  ModelSpec spec = ToSpec(generic);
  for (std::size_t s = 0; s < spec.sensors.size(); ++s) {
    const double k = static_cast<double>(s);
    spec.sensors[s].X_segment_sensor.p += Vec3(0.012 * std::sin(1.3 * k), 0.015 * std::cos(0.7 * k), 0.02 * std::sin(2.1 * k + 0.4));
    if (spec.sensors[s].kind != "position") {
      spec.sensors[s].X_segment_sensor.R =
          spec.sensors[s].X_segment_sensor.R * MatrixFromBryant123(Vec3(8.0 * std::sin(k), -6.0 * std::cos(1.7 * k), 12.0 * std::sin(0.9 * k + 1.0)) * kRadPerDeg);
    }
  }
  const Model misplaced = BuildModel(spec);
  return ScaleSegments(misplaced, {{"Pelvis", 0.16}, {"LThigh", 0.45}, {"RThigh", 0.44}, {"LLowerLeg", 0.37}, {"RLowerLeg", 0.365}});
}

struct VirtualSession {
  std::vector<Measurements> exercises;
  std::vector<std::string> names;
  std::vector<Vec3> centres_reference;  // truth joint centres, world, first frame of exercise 0
};

inline VirtualSession Record(const Model& truth, const std::vector<std::string>& motions, const SynthOptions& synth,
                             double rate_hz = 50.0) {
  VirtualSession v;
  for (std::size_t k = 0; k < motions.size(); ++k) {
    SynthOptions o = synth;
    o.seed = synth.seed + 17 * k;  // independent noise per exercise
    SynthResult r = Synthesize(truth, SampleBuiltinMotion(motions[k], truth, rate_hz), o);
    if (k == 0) v.centres_reference = r.joint_centres_world.front();
    v.exercises.push_back(std::move(r.measurements));
    v.names.push_back(motions[k]);
  }
  return v;
}

inline VirtualSession Record(const Model& truth, const MotionCurves& motion, const SynthOptions& synth) {
  VirtualSession v;
  SynthResult r = Synthesize(truth, motion, synth);
  v.centres_reference = r.joint_centres_world.front();
  v.exercises.push_back(std::move(r.measurements));
  v.names.push_back("custom");
  return v;
}

inline const std::vector<std::string>& ThreeExercises() {
  static const std::vector<std::string> m{"calib-hips", "calib-knees", "calib-ankles"};
  return m;
}

inline double AngleDeg(const Mat3& A, const Mat3& B) { return LogSO3(A.transpose() * B).norm() * kDegPerRad; }

// Largest differences between a calibrated model and the truth it was made from.
struct ModelErrors {
  double joint_position_m = 0.0;   // X_parent_jointP.p
  double joint_rotation_deg = 0.0; // X_parent_jointP.R
  double length_m = 0.0;           // segment lengths
  double sensor_position_m = 0.0;  // sensors that measure position
  double sensor_rotation_deg = 0.0;  // sensors that measure orientation
};

inline ModelErrors Compare(const Model& calibrated, const Model& truth) {
  ModelErrors e;
  for (std::size_t j = 0; j < truth.joints().size(); ++j) {
    e.joint_position_m = std::max(e.joint_position_m, (calibrated.joints()[j].X_parent_jointP.p - truth.joints()[j].X_parent_jointP.p).norm());
    e.joint_rotation_deg = std::max(e.joint_rotation_deg, AngleDeg(calibrated.joints()[j].X_parent_jointP.R, truth.joints()[j].X_parent_jointP.R));
  }
  for (std::size_t g = 0; g < truth.segments().size(); ++g) {
    e.length_m = std::max(e.length_m, std::abs(calibrated.segments()[g].length_m - truth.segments()[g].length_m));
  }
  for (std::size_t s = 0; s < truth.sensors().size(); ++s) {
    const Sensor& c = calibrated.sensors()[s];
    const Sensor& t = truth.sensors()[s];
    if (MeasuresPosition(t.kind)) e.sensor_position_m = std::max(e.sensor_position_m, (c.X_segment_sensor.p - t.X_segment_sensor.p).norm());
    if (MeasuresOrientation(t.kind)) e.sensor_rotation_deg = std::max(e.sensor_rotation_deg, AngleDeg(c.X_segment_sensor.R, t.X_segment_sensor.R));
  }
  return e;
}

// Per joint: distance of the calibrated centre (world, reference posture) from the truth.
inline std::vector<double> CentreErrors(const CalibrationResult& r, const VirtualSession& v) {
  std::vector<double> e;
  for (std::size_t j = 0; j < r.joints.size(); ++j) e.push_back((r.joints[j].c_world_reference - v.centres_reference[j]).norm());
  return e;
}

}  // namespace kinefit::test

namespace kinefit::test {

// The same recording in a world turned about the vertical (the subject faces elsewhere).
inline Measurements TurnWorld(const Measurements& m, double yaw_rad, const Vec3& shift_m = Vec3::Zero()) {
  Measurements out = m;
  const Mat3 R = AxisRotation(2, yaw_rad);
  for (Sample& s : out.samples) {
    s.p_world = R * s.p_world + shift_m;
    s.R_world = R * s.R_world;
  }
  return out;
}

// Pure flexion: the built-in knee exercise without its rotations about axes 2 and 3.
inline MotionCurves HingeKnees(const Model& model, double rate_hz = 50.0) {
  MotionCurves c = SampleBuiltinMotion("calib-knees", model, rate_hz);
  for (std::size_t k = 0; k < c.labels.size(); ++k) {
    const std::string& l = c.labels[k];
    if (l == "LKnee_2" || l == "LKnee_3" || l == "RKnee_2" || l == "RKnee_3") c.values.col(static_cast<Eigen::Index>(k)).setZero();
  }
  return c;
}

}  // namespace kinefit::test

namespace kinefit::test {

// `model` with anatomical landmark markers: epicondyles on each thigh and malleoli on each
// shank, 45 and 35 mm either side of the knee and ankle centre along the segment's 1-axis,
// so that their midpoint is the centre.
inline Model WithLandmarks(const Model& model) {
  std::vector<SensorSpec> sensors = ToSpec(model).sensors;
  for (const std::string side : {"L", "R"}) {
    for (const auto& [joint, segment, half_width_m] :
         {std::tuple{side + "Knee", side + "Thigh", 0.045}, std::tuple{side + "Ankle", side + "LowerLeg", 0.035}}) {
      const Vec3 c = model.joints()[model.FindJoint(joint)].X_parent_jointP.p;
      for (const auto& [suffix, sign] : {std::pair{"Lat", 1.0}, std::pair{"Med", -1.0}}) {
        SensorSpec s;
        s.name = joint + suffix;
        s.kind = "position";
        s.segment = segment;
        // Lateral is −1 on the left, +1 on the right (segment 1-axis: left to right).
        s.X_segment_sensor.p = c + Vec3((side == "L" ? -1.0 : 1.0) * sign * half_width_m, 0.0, 0.0);
        sensors.push_back(s);
      }
    }
  }
  return WithSensors(model, sensors);
}

inline std::vector<LandmarkCentre> KneeAndAnkleLandmarks() {
  std::vector<LandmarkCentre> l;
  for (const std::string j : {"LKnee", "RKnee", "LAnkle", "RAnkle"}) l.push_back({j, {j + "Lat", j + "Med"}});
  return l;
}

// A standing trial of `seconds` (the reference posture held, every angle zero).
inline Measurements StaticTrial(const Model& truth, double seconds, const SynthOptions& synth, double rate_hz = 50.0) {
  MotionCurves c = SampleBuiltinMotion("calib-hips", truth, rate_hz);
  const auto n = static_cast<Eigen::Index>(std::lround(seconds * rate_hz)) + 1;
  const Eigen::RowVectorXd first = c.values.row(0);
  c.values = first.replicate(n, 1);
  c.time_s.resize(static_cast<std::size_t>(n));
  for (Eigen::Index f = 0; f < n; ++f) c.time_s[static_cast<std::size_t>(f)] = static_cast<double>(f) / rate_hz;
  return Synthesize(truth, c, synth).measurements;
}

}  // namespace kinefit::test

namespace kinefit::test {

// The frames of `m` for which keep(frame index) holds.
template <class Keep>
Measurements KeepFrames(const Measurements& m, Keep keep) {
  Measurements out = m;
  out.time_s.clear();
  out.samples.clear();
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    if (!keep(f)) continue;
    out.time_s.push_back(m.time_s[f]);
    for (std::size_t s = 0; s < m.num_sensors(); ++s) out.samples.push_back(m.at(f, s));
  }
  return out;
}

// `m` with the data of sensors a and b exchanged from time t_s on (a label swap).
inline Measurements SwapLabelsFrom(const Measurements& m, const std::string& a, const std::string& b, double t_s) {
  Measurements out = m;
  const int ia = m.FindSensor(a), ib = m.FindSensor(b);
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    if (m.time_s[f] < t_s) continue;
    std::swap(out.at(f, static_cast<std::size_t>(ia)), out.at(f, static_cast<std::size_t>(ib)));
  }
  return out;
}

// A built-in motion with every angle of the joints named `prefix`* scaled by `k`.
inline MotionCurves ScaledJoint(const std::string& motion, const Model& model, const std::string& prefix, double k) {
  MotionCurves c = SampleBuiltinMotion(motion, model, 50.0);
  for (std::size_t i = 0; i < c.labels.size(); ++i) {
    if (c.labels[i].rfind(prefix, 0) == 0) c.values.col(static_cast<Eigen::Index>(i)) *= k;
  }
  return c;
}

}  // namespace kinefit::test
