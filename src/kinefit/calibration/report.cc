// Calibration feedback: the console table and calibration.json.
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "kinefit/calibration/calibration.h"
#include "kinefit/common/files.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"

namespace kinefit {

namespace {

nlohmann::json Array(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

double SmallestRatio(const Eigen::Matrix<double, 6, 1>& sv) { return sv(0) > 0.0 ? sv(5) / sv(0) : 0.0; }

std::string MmTriple(const Vec3& v) { return fmt::format("({:.1f}, {:.1f}, {:.1f})", v.x() * 1e3, v.y() * 1e3, v.z() * 1e3); }

}  // namespace

std::string FormatCalibrationJson(const CalibrationResult& r) {
  using nlohmann::json;
  json j;
  j["kinefit_calibration"] = 1;
  j["generic_model"] = r.generic_model_name;
  j["reference_posture"] = r.reference;
  j["units"] = "metres, degrees; frames as in method.md §2 (columns of a rotation = the frame's axes)";
  json exercises = json::array();
  for (const ExerciseSummary& e : r.exercises) {
    json x;
    x["name"] = e.name;
    x["frames"] = e.frames;
    x["duration_s"] = e.duration_s;
    x["rate_hz"] = e.rate_hz;
    x["sensors_matched"] = e.sensors_matched;
    x["unknown_sensors"] = e.unknown_sensors;
    json used = json::object();
    for (std::size_t k = 0; k < e.frames_used_per_joint.size() && k < r.joints.size(); ++k) used[r.joints[k].name] = e.frames_used_per_joint[k];
    x["frames_used_per_joint"] = used;
    exercises.push_back(x);
  }
  j["exercises"] = exercises;
  json joints = json::array();
  for (const JointCalibration& c : r.joints) {
    json x;
    x["name"] = c.name;
    x["parent"] = c.parent;
    x["child"] = c.child;
    x["verdict"] = std::string(ToString(c.verdict));
    x["message"] = c.message;
    x["method"] = c.method;
    x["centre_parent_m"] = Array(c.c_parent);
    x["centre_child_m"] = Array(c.c_child);
    x["centre_world_reference_m"] = Array(c.c_world_reference);
    x["centre_sensorK_m"] = Array(c.c_sensorK);
    x["centre_sensorL_m"] = Array(c.c_sensorL);
    x["singular_values"] = std::vector<double>(c.singular_values.data(), c.singular_values.data() + 6);
    x["smallest_singular_ratio"] = SmallestRatio(c.singular_values);
    x["delta_max_m"] = c.delta_max_m;
    x["rms_m"] = c.rms_m;
    x["frames_used"] = c.frames_used;
    x["frames_used_per_exercise"] = c.frames_used_per_exercise;
    x["frames_valid"] = c.frames_valid;
    x["range_of_motion_deg"] = Array(c.range_of_motion_deg);
    x["refinement_shift_m"] = c.refinement_shift_m;
    x["centre_uncertainty_m"] = c.centre_uncertainty_m;
    x["marker_noise_m"] = c.marker_noise_m;
    x["centre_bias_m"] = c.centre_bias_m;
    x["trusted"] = IsTrusted(c.verdict);
    if (c.axis) {
      x["axis"] = {{"point_parent_m", Array(c.axis->point_parent)},
                   {"direction_parent", Array(c.axis->direction_parent)},
                   {"point_world_reference_m", Array(c.axis->point_world)},
                   {"direction_world_reference", Array(c.axis->direction_world)}};
    } else {
      x["axis"] = nullptr;
    }
    joints.push_back(x);
  }
  j["joints"] = joints;
  json segments = json::array();
  for (const SegmentCalibration& s : r.segments) {
    segments.push_back({{"name", s.name},
                        {"length_m", s.length_m},
                        {"length_calibrated", s.length_calibrated},
                        {"length_note", s.length_note},
                        {"pose_source", s.pose_source}});
  }
  j["segments"] = segments;
  json sensors = json::array();
  for (const SensorCalibration& s : r.sensors) {
    sensors.push_back({{"name", s.name},
                       {"segment", s.segment},
                       {"position_m", Array(s.X_segment_sensor.p)},
                       {"bryant_deg", Array(Bryant123FromMatrix(s.X_segment_sensor.R) * kDegPerRad)},
                       {"position_calibrated", s.position_calibrated},
                       {"orientation_calibrated", s.orientation_calibrated},
                       {"reference_frames", s.reference_frames}});
  }
  j["sensors"] = sensors;
  const RefinementSummary& f = r.refinement;
  j["refinement"] = {{"ran", f.ran},
                     {"note", f.note},
                     {"converged", f.converged},
                     {"iterations", f.iterations},
                     {"frames", f.frames},
                     {"parameters", f.parameters},
                     {"cost_before", f.cost_before},
                     {"cost_after", f.cost_after},
                     {"rms_position_before_m", f.rms_position_before_m},
                     {"rms_position_after_m", f.rms_position_after_m},
                     {"rms_orientation_before_deg", f.rms_orientation_before_deg},
                     {"rms_orientation_after_deg", f.rms_orientation_after_deg}};
  j["anatomical_frames"] = r.anatomical_frames;
  j["warnings"] = r.warnings;
  j["problems"] = r.problems;
  j["trustworthy"] = r.problems.empty();
  return j.dump(2) + "\n";
}

void WriteCalibrationJson(const std::filesystem::path& path, const CalibrationResult& result) {
  WriteFileAtomic(path, FormatCalibrationJson(result));
}

std::string FormatCalibrationTable(const CalibrationResult& r) {
  std::string out = fmt::format("Calibration of model '{}' from {} exercise(s); reference posture: {}\n\n", r.generic_model_name,
                                r.exercises.size(), r.reference);
  // Column names say what they measure (docs/calibration.md, "Reading the feedback").
  out += fmt::format("{:<8} {:<28} {:>11}  {:>17}  {:>11} {:>8} {:>9} {:>9}  {}\n", "joint", "verdict", "informative",
                     "range of motion", "largest", "RMS", "centre", "weakest", "centre in parent frame");
  out += fmt::format("{:<8} {:<28} {:>11}  {:>17}  {:>11} {:>8} {:>9} {:>9}  {}\n", "", "", "frames", "1 / 2 / 3 (deg)",
                     "centre gap", "gap", "+/-", "direction", "(mm)");
  for (const JointCalibration& c : r.joints) {
    const bool fitted = c.frames_used > 0 && c.verdict != JointVerdict::kTooLittleRotation && c.verdict != JointVerdict::kNotLocated;
    out += fmt::format("{:<8} {:<28} {:>11}  {:>5.0f} {:>5.0f} {:>5.0f}  {:>11} {:>8} {:>9} {:>9}  {}\n", c.name, ToString(c.verdict),
                       c.frames_used, c.range_of_motion_deg.x(), c.range_of_motion_deg.y(), c.range_of_motion_deg.z(),
                       fitted ? fmt::format("{:.1f} mm", c.delta_max_m * 1e3) : "-",
                       fitted ? fmt::format("{:.1f} mm", c.rms_m * 1e3) : "-",
                       c.centre_uncertainty_m > 0.0 ? fmt::format("{:.1f} mm", c.centre_uncertainty_m * 1e3) : "-",
                       c.singular_values(0) > 0.0 ? fmt::format("{:.3f}", SmallestRatio(c.singular_values)) : "-",
                       MmTriple(c.c_parent));
  }
  out += "\njoints:";
  for (const JointCalibration& c : r.joints) {
    out += fmt::format("\n  {:<8} {}", c.name, c.message);
    if (c.marker_noise_m > 0.0) {
      out += fmt::format("\n  {:<8} marker noise {:.1f} mm (the clusters' rigid-fit residuals){}", "", c.marker_noise_m * 1e3,
                         c.centre_bias_m > 0.0 ? fmt::format("; it pulls the per-joint centre by ≈ {:.1f} mm", c.centre_bias_m * 1e3) : "");
    }
    if (c.axis) {
      const Vec3& d = c.axis->direction_parent;
      out += fmt::format("\n  {:<8} {} axis in the {} frame ({:.3f}, {:.3f}, {:.3f})", "",
                         c.verdict == JointVerdict::kHingeAxisUsed ? "hinge" : "main rotation", c.parent, d.x(), d.y(), d.z());
    }
  }
  out += "\n\nsegments:";
  for (const SegmentCalibration& s : r.segments) {
    out += fmt::format("\n  {:<10} {:>7.1f} mm{}  pose from {}", s.name, s.length_m * 1e3, s.length_note.empty() ? "" : " (" + s.length_note + ")",
                       s.pose_source);
  }
  out += "\n\nexercises:";
  for (const ExerciseSummary& e : r.exercises) {
    out += fmt::format("\n  {} — {} frames, {:.1f} s, {} sensors matched; informative frames:", e.name, e.frames, e.duration_s,
                       e.sensors_matched);
    for (std::size_t k = 0; k < e.frames_used_per_joint.size() && k < r.joints.size(); ++k) {
      out += fmt::format(" {} {}", r.joints[k].name, e.frames_used_per_joint[k]);
    }
  }
  const RefinementSummary& f = r.refinement;
  if (f.ran) {
    out += fmt::format(
        "\n\nrefinement: {} after {} iterations over {} frames, {} calibration parameters; residual RMS: position {:.2f} → {:.2f} mm, "
        "orientation {:.2f} → {:.2f}°",
        f.converged ? f.note : "NOT CONVERGED (" + f.note + ")", f.iterations, f.frames, f.parameters, f.rms_position_before_m * 1e3,
        f.rms_position_after_m * 1e3, f.rms_orientation_before_deg, f.rms_orientation_after_deg);
  } else {
    out += "\n\nrefinement: " + f.note;
  }
  if (!r.warnings.empty()) {
    out += "\n\nwarnings:";
    for (const std::string& w : r.warnings) out += "\n  - " + w;
  }
  if (!r.problems.empty()) {
    out += "\n\nPROBLEMS — do not use this model as it is:";
    for (const std::string& p : r.problems) out += "\n  - " + p;
  }
  return out + "\n";
}

}  // namespace kinefit
