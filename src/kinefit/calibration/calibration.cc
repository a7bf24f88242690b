#include "kinefit/calibration/calibration.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "kinefit/calibration/internal.h"
#include "kinefit/calibration/joint_centre.h"
#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/rigid_fit.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_spec.h"

namespace kinefit {

using namespace calib;

namespace {

constexpr double kDeg = M_PI / 180.0;
// A cluster template whose markers are within this of one line cannot fix a rotation.
constexpr double kClusterMinSpread_m = 0.005;

[[noreturn]] void BadOption(const std::string& field, const std::string& rule, const std::string& got) {
  throw InputError("CalibrationOptions." + field + " " + rule + ", got " + got);
}

}  // namespace

void CalibrationOptions::Validate() const {
  const auto num = [](double v) { return fmt::format("{}", v); };
  if (reference_exercise < 0) BadOption("reference_exercise", "must be >= 0", std::to_string(reference_exercise));
  if (reference_begin_s && !std::isfinite(*reference_begin_s)) BadOption("reference_begin_s", "must be finite", num(*reference_begin_s));
  if (!(reference_duration_s > 0.0) || !std::isfinite(reference_duration_s)) {
    BadOption("reference_duration_s", "must be a positive number of seconds", num(reference_duration_s));
  }
  if (!(still_position_m > 0.0)) BadOption("still_position_m", "must be > 0", num(still_position_m));
  if (!(still_angle_deg > 0.0)) BadOption("still_angle_deg", "must be > 0", num(still_angle_deg));
  if (!up_world.allFinite() || up_world.norm() < 1e-9) BadOption("up_world", "must be a non-zero finite vector", "its norm " + num(up_world.norm()));
  if (!(min_rotation_change_deg >= 0.0) || !std::isfinite(min_rotation_change_deg)) {
    BadOption("min_rotation_change_deg", "must be >= 0", num(min_rotation_change_deg));
  }
  if (!(epsilon_k_m >= 0.0) || !std::isfinite(epsilon_k_m)) BadOption("epsilon_k_m", "must be >= 0", num(epsilon_k_m));
  if (!(singular_ratio_tolerance > 0.0 && singular_ratio_tolerance < 1.0)) {
    BadOption("singular_ratio_tolerance", "must lie in (0, 1)", num(singular_ratio_tolerance));
  }
  if (!(min_range_of_motion_deg >= 0.0)) BadOption("min_range_of_motion_deg", "must be >= 0", num(min_range_of_motion_deg));
  if (!(position_sigma_m > 0.0) || !std::isfinite(position_sigma_m)) BadOption("position_sigma_m", "must be > 0", num(position_sigma_m));
  if (!(orientation_sigma_deg > 0.0) || !std::isfinite(orientation_sigma_deg)) {
    BadOption("orientation_sigma_deg", "must be > 0", num(orientation_sigma_deg));
  }
  if (refine_max_frames < 2) BadOption("refine_max_frames", "must be >= 2", std::to_string(refine_max_frames));
  if (refine_max_iterations < 0) BadOption("refine_max_iterations", "must be >= 0", std::to_string(refine_max_iterations));
}

std::string_view ToString(JointVerdict v) {
  switch (v) {
    case JointVerdict::kOk: return "ok";
    case JointVerdict::kTooLittleRotation: return "too little rotation";
    case JointVerdict::kHingeAxisUsed: return "hinge-like: axis used";
    case JointVerdict::kNotLocated: return "not located: generic centre kept";
    case JointVerdict::kFromLandmarks: return "from landmarks";
  }
  return "?";
}

namespace {

// Upright frame: 3-axis `up`, 1-axis `lateral` orthogonalised against it, 2 = 3 × 1.
std::optional<Mat3> UprightFrame(const Vec3& lateral, const Vec3& up) {
  Vec3 e1 = lateral - lateral.dot(up) * up;
  if (e1.norm() < 1e-9) return std::nullopt;
  e1.normalize();
  Mat3 R;
  R.col(0) = e1;
  R.col(1) = up.cross(e1);
  R.col(2) = up;
  return R;
}

// Segment frame from its 3-axis and the direction its 1-axis is orthogonalised from
// (method.md §2); `fallback` when the two are parallel.
Mat3 FrameFromAxes(const Vec3& e3, const Vec3& lateral, const Mat3& fallback) {
  return UprightFrame(lateral, e3).value_or(fallback);
}

// What the reference posture holds, in the world: everything a subject model is built
// from (6.4–6.6). Missing entries fall back to the generic model.
struct ReferenceGeometry {
  std::vector<std::optional<Vec3>> x_joint_world;      // per joint: located centres
  std::vector<std::optional<Vec3>> lateral_ref_world;  // per segment: 1-axis direction override
  std::vector<std::optional<Vec3>> p_sensor_world;     // per sensor
  std::vector<std::optional<Mat3>> R_sensor_world;
  Mat3 R_upright_fallback = Mat3::Identity();          // heading-aligned upright frame (IMU placer)
  std::optional<Vec3> p_root_fallback;                 // root origin when the hips are not located
};

struct SubjectModel {
  Model model;
  std::vector<Pose> X_world_segment;  // reference posture
  std::vector<Vec3> x_joint_world;
  std::vector<char> length_calibrated;
};

// The subject model from the reference geometry: segment frames (6.4, §2), lengths (6.5),
// joint reference rotations (the joint frames coincide in the reference posture, so all
// joint rotations are identity there), sensor placements (6.6).
SubjectModel BuildSubjectModel(const Model& generic, const Model& placements, const ReferenceGeometry& geo,
                               const Vec3& up, int left_hip, int right_hip) {
  const std::size_t nseg = generic.segments().size(), nj = generic.joints().size();
  KinematicsData generic_ref(generic);
  CalcForwardKinematics(generic, State::Reference(generic), generic_ref);

  const bool hips = left_hip >= 0 && right_hip >= 0 && geo.x_joint_world[left_hip] && geo.x_joint_world[right_hip];
  Mat3 R_lat = geo.R_upright_fallback;
  if (hips) {
    if (auto R = UprightFrame(*geo.x_joint_world[right_hip] - *geo.x_joint_world[left_hip], up)) R_lat = *R;
  }
  const Vec3 v = R_lat.col(0);  // lateral, left to right
  const auto lateral_for = [&](std::size_t g) {
    if (!geo.lateral_ref_world[g]) return v;
    const Vec3 a = *geo.lateral_ref_world[g];
    return a.dot(v) < 0.0 ? Vec3(-a) : a;
  };

  SubjectModel out;
  out.X_world_segment.resize(nseg);
  out.x_joint_world.resize(nj);
  out.length_calibrated.assign(nseg, 0);
  // The pelvis: origin midway between the hips, 3-axis up (6.4).
  out.X_world_segment[0].R = R_lat;
  out.X_world_segment[0].p = hips ? Vec3(0.5 * (*geo.x_joint_world[left_hip] + *geo.x_joint_world[right_hip]))
                                  : geo.p_root_fallback.value_or(Vec3::Zero());
  for (std::size_t j = 0; j < nj; ++j) {  // parents before children
    const Joint& joint = generic.joints()[j];
    const Pose& X_P = out.X_world_segment[joint.parent];
    const Vec3 x = geo.x_joint_world[j] ? *geo.x_joint_world[j] : X_P * joint.X_parent_jointP.p;
    out.x_joint_world[j] = x;
    Pose& X_C = out.X_world_segment[joint.child];
    X_C.p = x;  // origin at the proximal joint
    const Segment& seg = generic.segments()[joint.child];
    const Mat3 fallback = R_lat * generic_ref.X_world_segment[joint.child].R;
    if (seg.child_joints.empty()) {
      X_C.R = FrameFromAxes(up, lateral_for(joint.child), fallback);  // feet: 3-axis up
    } else if (seg.child_joints.size() == 1 && geo.x_joint_world[j] && geo.x_joint_world[seg.child_joints[0]]) {
      const Vec3 e3 = (x - *geo.x_joint_world[seg.child_joints[0]]).normalized();  // distal → proximal
      X_C.R = FrameFromAxes(e3, lateral_for(joint.child), fallback);
    } else {
      X_C.R = fallback;  // joints not located: the generic orientation, heading-aligned
    }
  }

  ModelSpec spec = ToSpec(generic);
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = generic.joints()[j];
    const Pose& X_P = out.X_world_segment[joint.parent];
    const Pose& X_C = out.X_world_segment[joint.child];
    spec.joints[j].X_parent_jointP = {Orthonormalize(X_P.R.transpose() * X_C.R), X_P.R.transpose() * (out.x_joint_world[j] - X_P.p)};
    spec.joints[j].X_child_jointC = Pose::Identity();
  }
  for (std::size_t g = 0; g < nseg; ++g) {
    const Segment& seg = generic.segments()[g];
    if (seg.child_joints.empty()) continue;  // feet: the generic (given) length
    spec.segments[g].length_m.reset();      // BuildModel derives it from the joints (6.5)
    bool all = seg.parent_joint < 0 || geo.x_joint_world[seg.parent_joint].has_value();
    for (int cj : seg.child_joints) all = all && geo.x_joint_world[cj].has_value();
    out.length_calibrated[g] = all ? 1 : 0;
  }
  for (std::size_t s = 0; s < generic.sensors().size(); ++s) {
    const Pose& X_seg = out.X_world_segment[generic.sensors()[s].segment];
    Pose X = placements.sensors()[s].X_segment_sensor;
    if (geo.p_sensor_world[s]) X.p = X_seg.R.transpose() * (*geo.p_sensor_world[s] - X_seg.p);  // (6.13)
    if (geo.R_sensor_world[s]) X.R = Orthonormalize(X_seg.R.transpose() * *geo.R_sensor_world[s]);
    spec.sensors[s].X_segment_sensor = X;
  }
  out.model = BuildModel(spec);
  return out;
}

// Per joint: how far each Bryant angle ranged (degrees) over all frames where both
// segments have an orientation, given each source's rotation on its segment.
std::vector<Vec3> RangeOfMotion(const Model& model, const std::vector<std::optional<Mat3>>& R_seg_source,
                                const std::vector<std::vector<Pose>>& X_source, const std::vector<std::vector<double>>& q_source) {
  const std::size_t nseg = model.segments().size();
  std::vector<Vec3> rom(model.joints().size(), Vec3::Zero());
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    if (!R_seg_source[joint.parent] || !R_seg_source[joint.child]) continue;
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    for (std::size_t e = 0; e < X_source.size(); ++e) {
      const std::size_t nf = q_source[e].size() / nseg;
      for (std::size_t f = 0; f < nf; ++f) {
        const std::size_t kP = f * nseg + joint.parent, kC = f * nseg + joint.child;
        if (q_source[e][kP] <= 0.0 || q_source[e][kC] <= 0.0) continue;
        const Mat3 R_world_P = X_source[e][kP].R * R_seg_source[joint.parent]->transpose();
        const Mat3 R_world_C = X_source[e][kC].R * R_seg_source[joint.child]->transpose();
        const Mat3 R_joint = (R_world_P * joint.X_parent_jointP.R).transpose() * R_world_C * joint.X_child_jointC.R;
        const Vec3 a = Bryant123FromMatrix(R_joint);
        lo = lo.cwiseMin(a);
        hi = hi.cwiseMax(a);
      }
    }
    if (lo.allFinite()) rom[j] = (hi - lo) / kDeg;
  }
  return rom;
}

std::string Mm(double m) { return fmt::format("{:.1f} mm", m * 1e3); }
std::string RomText(const Vec3& rom_deg) {
  return fmt::format("{:.1f}°, {:.1f}°, {:.1f}° about axes 1, 2, 3", rom_deg.x(), rom_deg.y(), rom_deg.z());
}

// Why a segment has no position source, and what it would need (6.3, 5.3).
std::string WhyNoPosition(const Model& model, int g, const PoseSource& src, const std::vector<Sample>& ref) {
  const std::string& seg = model.segments()[g].name;
  std::vector<std::string> markers, orient;
  for (int s : model.SensorsOn(g)) {
    if (!ref[s].valid()) continue;
    if (model.sensors()[s].kind == SensorKind::kPosition) markers.push_back(model.sensors()[s].name);
    if (model.sensors()[s].kind == SensorKind::kOrientation) orient.push_back(model.sensors()[s].name);
  }
  const std::string need =
      "a centre needs the segment's position and orientation: a combined sensor, >= 3 markers not on one line, "
      "or a marker beside an orientation sensor";
  if (src.kind == SourceKind::kOrientation) {
    return seg + " has only orientation sensors (" + Join(orient) + "), which cannot locate a centre (thesis 6.3); " + need;
  }
  if (markers.empty()) return seg + " has no sensor seen in the reference posture; " + need;
  return seg + " has " + std::to_string(markers.size()) + " usable marker(s) (" + Join(markers) + "); " + need;
}

// Per-joint working data.
struct JointWork {
  bool has_sources = false;
  JointCentreFit fit;
  std::vector<std::vector<std::size_t>> kept;  // per exercise: frame indices used
  int valid = 0;
  double largest_rotation_rad = 0.0;           // relative to the first valid frame
  double selection_threshold = 0.0;            // the frame-selection threshold used (rad or m)
  Vec3 x_world_ref = Vec3::Zero();
  Vec3 axis_sourceK = Vec3::Zero();            // unit: principal rotation axis, in K's source frame
  bool hinge = false, located = false;
  bool landmark = false;                       // centre from CalibrationOptions::landmark_centres
  std::string message;
};

}  // namespace

CalibrationResult Calibrate(const Model& generic, const std::vector<Measurements>& exercises, const CalibrationOptions& o) {
  o.Validate();
  if (exercises.empty()) throw InputError("calibration needs at least one exercise (a recording of calibration motions)");
  if (static_cast<std::size_t>(o.reference_exercise) >= exercises.size()) {
    throw InputError("CalibrationOptions.reference_exercise is " + std::to_string(o.reference_exercise) + " but only " +
                     std::to_string(exercises.size()) + " exercise(s) were given (counting from 0)");
  }
  if (generic.sensors().empty()) {
    throw InputError("model '" + generic.name() + "' has no sensors; load it with the sensor set the data were recorded with");
  }
  const Vec3 up = o.up_world.normalized();
  const std::size_t nseg = generic.segments().size(), nj = generic.joints().size(), ns = generic.sensors().size();
  const double tol_rot = o.min_rotation_change_deg * kDeg;

  CalibrationResult res;
  res.generic_model_name = generic.name();
  auto warn = [&](std::string w) { res.warnings.push_back(std::move(w)); };

  // 1. Each exercise mapped to the model's sensors by name.
  std::vector<ExerciseSamples> ex;
  std::vector<char> seen(ns, 0);
  int total_matched = 0;
  for (std::size_t e = 0; e < exercises.size(); ++e) {
    ExerciseSummary sum;
    sum.name = e < o.exercise_names.size() && !o.exercise_names[e].empty() ? o.exercise_names[e] : "exercise " + std::to_string(e + 1);
    sum.frames = exercises[e].num_frames();
    sum.duration_s = exercises[e].duration_s();
    sum.rate_hz = exercises[e].rate_hz();
    ex.push_back(MapToModel(generic, exercises[e], sum.name, &sum.unknown_sensors, &sum.sensors_matched));
    total_matched += sum.sensors_matched;
    if (!sum.unknown_sensors.empty()) {
      warn(sum.name + ": " + std::to_string(sum.unknown_sensors.size()) + " data column(s) are not sensors of model '" +
           generic.name() + "' and were ignored: " + Join(sum.unknown_sensors));
    }
    if (sum.sensors_matched == 0) warn(sum.name + ": none of its sensors belongs to the model; it was ignored");
    for (std::size_t f = 0; f < ex.back().num_frames(); ++f) {
      for (std::size_t s = 0; s < ns; ++s) seen[s] = seen[s] || ex.back().frame(f)[s].valid();
    }
    res.exercises.push_back(std::move(sum));
  }
  if (total_matched == 0) {
    std::vector<std::string> names;
    for (const Sensor& s : generic.sensors()) names.push_back(s.name);
    throw InputError("none of the exercises holds a sensor of model '" + generic.name() + "' (model sensors: " + Join(names) +
                     "; data sensors: " + Join(exercises.front().sensor_names) + ")");
  }
  for (std::size_t s = 0; s < ns; ++s) {
    if (!seen[s]) warn("sensor " + generic.sensors()[s].name + " is in the model but has no valid sample in any exercise; its generic placement is kept");
  }

  // 2. The reference posture: the mean of every sensor over the reference interval.
  const ExerciseSamples& rex = ex[o.reference_exercise];
  if (rex.num_frames() == 0) throw InputError(rex.name + ": the reference exercise has no frames");
  const double t0 = o.reference_begin_s.value_or(rex.time_s.front());
  const double t1 = t0 + o.reference_duration_s;
  std::vector<std::size_t> ref_frames;
  for (std::size_t f = 0; f < rex.num_frames(); ++f) {
    if (rex.time_s[f] >= t0 - 1e-9 && rex.time_s[f] <= t1 + 1e-9) ref_frames.push_back(f);
  }
  if (ref_frames.empty()) {
    throw InputError(fmt::format("{}: the reference interval {:.3f}–{:.3f} s holds no frame (the exercise spans {:.3f}–{:.3f} s)",
                                 rex.name, t0, t1, rex.time_s.front(), rex.time_s.back()));
  }
  res.reference = fmt::format("{}, {:.3f}–{:.3f} s ({} frames)", rex.name, rex.time_s[ref_frames.front()],
                              rex.time_s[ref_frames.back()], ref_frames.size());
  if (ref_frames.size() < 3) warn("the reference interval holds only " + std::to_string(ref_frames.size()) + " frame(s); hold the reference posture for >= 0.5 s");
  std::vector<Sample> ref(ns);
  std::vector<int> ref_count(ns, 0);
  std::vector<std::string> moved;
  for (std::size_t s = 0; s < ns; ++s) {
    std::vector<Pose> poses;
    for (std::size_t f : ref_frames) {
      const Sample& x = rex.frame(f)[s];
      if (x.valid()) poses.push_back({x.R_world, x.p_world});
    }
    ref_count[s] = static_cast<int>(poses.size());
    if (poses.empty()) {
      ref[s].quality = 0.0;
      continue;
    }
    const Pose mean = AveragePoses(poses);
    ref[s].quality = 1.0;
    ref[s].p_world = mean.p;
    ref[s].R_world = mean.R;
    double dp = 0.0, da = 0.0;
    for (const Pose& X : poses) {
      dp = std::max(dp, (X.p - mean.p).norm());
      da = std::max(da, LogSO3(mean.R.transpose() * X.R).norm());
    }
    const SensorKind kind = generic.sensors()[s].kind;
    if ((MeasuresPosition(kind) && dp > o.still_position_m) || (MeasuresOrientation(kind) && da > o.still_angle_deg * kDeg)) {
      moved.push_back(fmt::format("{} ({}, {:.1f}°)", generic.sensors()[s].name, Mm(MeasuresPosition(kind) ? dp : 0.0), da / kDeg));
    }
  }
  if (!moved.empty()) {
    warn("the subject was not still during the reference interval (" + res.reference + "): " + Join(moved) +
         "; segment frames and sensor placements assume the reference posture there — choose a still interval");
  }

  // 3. A pose source per segment: combined sensor, marker cluster (11.3), orientation +
  //    marker, or orientation only.
  std::vector<PoseSource> src(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    PoseSource& ps = src[g];
    std::vector<int> markers;
    int orient = -1;
    for (int s : generic.SensorsOn(static_cast<int>(g))) {
      if (!ref[s].valid()) continue;
      const SensorKind kind = generic.sensors()[s].kind;
      if (kind == SensorKind::kCombined && ps.kind == SourceKind::kNone) {
        ps.kind = SourceKind::kSensor;
        ps.sensor = s;
      }
      if (kind == SensorKind::kPosition) markers.push_back(s);
      if (kind == SensorKind::kOrientation && orient < 0) orient = s;
    }
    if (ps.kind == SourceKind::kSensor) continue;
    if (markers.size() >= 3) {
      Vec3 centroid = Vec3::Zero();
      for (int s : markers) centroid += ref[s].p_world;
      centroid /= static_cast<double>(markers.size());
      std::vector<Vec3> p;
      for (int s : markers) p.push_back(ref[s].p_world - centroid);
      try {
        (void)FitRigid(p, p, {}, kClusterMinSpread_m);
        ps.kind = SourceKind::kCluster;
        ps.markers = markers;
        ps.p_cluster = p;  // the virtual sensor: world axes and the centroid in the reference posture
        continue;
      } catch (const InputError&) {
        warn(generic.segments()[g].name + ": its markers lie within 5 mm of one line; they cannot form a virtual combined sensor");
      }
    }
    if (orient >= 0) {
      ps.sensor = orient;
      if (!markers.empty()) {
        ps.kind = SourceKind::kOrientationPlusPosition;
        ps.position_sensor = markers.front();
      } else {
        ps.kind = SourceKind::kOrientation;
      }
    }
  }

  // 4. Source poses in every frame of every exercise, and in the reference posture.
  std::vector<std::vector<Pose>> X_src(ex.size());
  std::vector<std::vector<double>> q_src(ex.size());
  for (std::size_t e = 0; e < ex.size(); ++e) {
    X_src[e].assign(ex[e].num_frames() * nseg, Pose::Identity());
    q_src[e].assign(ex[e].num_frames() * nseg, 0.0);
    for (std::size_t f = 0; f < ex[e].num_frames(); ++f) {
      for (std::size_t g = 0; g < nseg; ++g) q_src[e][f * nseg + g] = CalcSourcePose(src[g], ex[e].frame(f), &X_src[e][f * nseg + g]);
    }
  }
  std::vector<std::optional<Pose>> X_ref_src(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    std::vector<Pose> poses;
    for (std::size_t f : ref_frames) {
      if (q_src[o.reference_exercise][f * nseg + g] > 0.0) poses.push_back(X_src[o.reference_exercise][f * nseg + g]);
    }
    if (!poses.empty()) X_ref_src[g] = AveragePoses(poses);
  }

  // 5. The heading-aligned upright frame from the base segment's sensors with their
  //    generic placements (OpenSense IMU placer): used where joint centres cannot say.
  KinematicsData generic_ref(generic);
  CalcForwardKinematics(generic, State::Reference(generic), generic_ref);
  int base = generic.root();
  if (!o.base_segment.empty()) {
    base = generic.FindSegment(o.base_segment);
    if (base < 0) {
      std::vector<std::string> names;
      for (const Segment& s : generic.segments()) names.push_back(s.name);
      const auto close = CloseMatches(o.base_segment, names);
      throw InputError("CalibrationOptions.base_segment: unknown segment '" + o.base_segment + "'" +
                       (close.empty() ? "; segments: " + Join(names) : "; did you mean " + Join(close, " or ") + "?"));
    }
  }
  Mat3 R_lat0 = UprightFrame(Vec3::UnitX(), up).value_or(Mat3::Identity());
  {
    std::optional<Mat3> R_world_base;
    std::vector<Vec3> local, world;
    for (int s : generic.SensorsOn(base)) {
      const Sensor& sensor = generic.sensors()[s];
      if (!ref[s].valid()) continue;
      if (MeasuresOrientation(sensor.kind) && !R_world_base) R_world_base = ref[s].R_world * sensor.X_segment_sensor.R.transpose();
      if (sensor.kind == SensorKind::kPosition) {
        local.push_back(sensor.X_segment_sensor.p);
        world.push_back(ref[s].p_world);
      }
    }
    if (!R_world_base && local.size() >= 3) {
      try {
        R_world_base = FitRigid(local, world, {}, kClusterMinSpread_m).X_world_local.R;
      } catch (const InputError&) {
      }
    }
    if (R_world_base) {
      const Mat3 R_world_root = *R_world_base * generic_ref.X_world_segment[base].R.transpose();
      auto R = UprightFrame(R_world_root.col(0), up);
      if (!R) R = UprightFrame(R_world_root.col(1).cross(up), up);
      if (R) R_lat0 = *R;
    } else {
      warn("the heading cannot be taken from segment " + generic.segments()[base].name +
           " (no orientation sensor and fewer than 3 markers in the reference posture); the world 1-axis is taken as lateral");
    }
  }

  // Provisional rotations of each source on its segment: the generic reference posture,
  // heading-aligned. Used for the range of motion before the frames are known.
  std::vector<std::optional<Mat3>> R_seg_src_prov(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    if (X_ref_src[g] && src[g].HasOrientation()) {
      R_seg_src_prov[g] = (R_lat0 * generic_ref.X_world_segment[g].R).transpose() * X_ref_src[g]->R;
    }
  }
  const std::vector<Vec3> rom_prov = RangeOfMotion(generic, R_seg_src_prov, X_src, q_src);

  // Landmark centres: the mean of their sensors in the reference posture.
  std::vector<std::optional<Vec3>> x_landmark(nj);
  std::vector<std::string> landmark_names(nj);
  for (const LandmarkCentre& lc : o.landmark_centres) {
    const int j = generic.FindJoint(lc.joint);
    if (j < 0) {
      std::vector<std::string> names;
      for (const Joint& jt : generic.joints()) names.push_back(jt.name);
      const auto close = CloseMatches(lc.joint, names);
      throw InputError("landmark centre: unknown joint '" + lc.joint + "'" +
                       (close.empty() ? "; joints: " + Join(names) : "; did you mean " + Join(close, " or ") + "?"));
    }
    if (lc.sensors.empty()) throw InputError("landmark centre of " + lc.joint + ": no landmark sensors given");
    Vec3 sum = Vec3::Zero();
    for (const std::string& name : lc.sensors) {
      const int s = generic.FindSensor(name);
      if (s < 0 || generic.sensors()[s].kind != SensorKind::kPosition) {
        throw InputError("landmark centre of " + lc.joint + ": '" + name + "' is not a position sensor (marker) of model '" + generic.name() + "'");
      }
      if (!ref[s].valid()) {
        throw InputError("landmark centre of " + lc.joint + ": marker " + name + " has no valid sample in the reference posture (" +
                         res.reference + ")");
      }
      sum += ref[s].p_world;
    }
    x_landmark[j] = sum / static_cast<double>(lc.sensors.size());
    landmark_names[j] = Join(lc.sensors);
  }

  // 6. Functional joint centres (6.6–6.12) over the informative frames (6.14 or the
  //    change of relative rotation).
  std::vector<JointWork> jw(nj);
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = generic.joints()[j];
    const int K = joint.parent, L = joint.child;
    JointWork& w = jw[j];
    w.kept.resize(ex.size());
    if (!src[K].HasPosition() || !src[L].HasPosition() || !X_ref_src[K] || !X_ref_src[L]) {
      std::vector<std::string> why;
      if (!src[K].HasPosition() || !X_ref_src[K]) why.push_back(WhyNoPosition(generic, K, src[K], ref));
      if (!src[L].HasPosition() || !X_ref_src[L]) why.push_back(WhyNoPosition(generic, L, src[L], ref));
      w.message = Join(why, "; ");
      if (x_landmark[j]) {  // the landmarks still place it; no motion to compare with
        w.located = w.landmark = true;
        w.x_world_ref = *x_landmark[j];
        w.message = "centre from landmarks " + landmark_names[j] + " in the reference posture (no functional check: " + w.message + ")";
      }
      continue;
    }
    w.has_sources = true;
    // The thresholds are raised above the largest change between any two frames of the
    // still reference interval (×1.2), so that frames differing only by noise (≈ 1° per
    // axis for a 3-marker cluster with 1 mm noise, more about its long axis) never count
    // as information; pairs rather than an RMS, because such noise is far from isotropic.
    double noise_rot = 0.0, noise_dist = 0.0;
    {
      std::vector<Mat3> R_rels;
      std::vector<double> dists;
      const std::size_t stride = std::max<std::size_t>(1, ref_frames.size() / 60);  // ≤ 60 frames, ≤ 1770 pairs
      for (std::size_t i = 0; i < ref_frames.size(); i += stride) {
        const std::size_t kK = ref_frames[i] * nseg + K, kL = ref_frames[i] * nseg + L;
        if (q_src[o.reference_exercise][kK] <= 0.0 || q_src[o.reference_exercise][kL] <= 0.0) continue;
        const Pose& A = X_src[o.reference_exercise][kK];
        const Pose& B = X_src[o.reference_exercise][kL];
        R_rels.push_back(A.R.transpose() * B.R);
        dists.push_back((A.p - B.p).norm());
      }
      for (std::size_t a = 0; a < R_rels.size(); ++a) {
        for (std::size_t b = a + 1; b < R_rels.size(); ++b) {
          noise_rot = std::max(noise_rot, LogSO3(R_rels[a].transpose() * R_rels[b]).norm());
          noise_dist = std::max(noise_dist, std::abs(dists[a] - dists[b]));
        }
      }
    }
    const double thr_rot = std::max(tol_rot, 1.2 * noise_rot);
    const double thr_dist = std::max(o.epsilon_k_m, 1.2 * noise_dist);
    w.selection_threshold = o.frame_selection == FrameSelection::kSensorDistance ? thr_dist : thr_rot;
    std::vector<Pose> XK, XL;
    std::vector<double> weights;
    std::optional<Mat3> R_rel_first;
    for (std::size_t e = 0; e < ex.size(); ++e) {
      std::optional<Mat3> R_rel_last;
      double d_last = 0.0;
      for (std::size_t f = 0; f < ex[e].num_frames(); ++f) {
        const double qK = q_src[e][f * nseg + K], qL = q_src[e][f * nseg + L];
        if (qK <= 0.0 || qL <= 0.0) continue;
        ++w.valid;
        const Pose& A = X_src[e][f * nseg + K];
        const Pose& B = X_src[e][f * nseg + L];
        const Mat3 R_rel = A.R.transpose() * B.R;
        const double d = (A.p - B.p).norm();
        if (!R_rel_first) R_rel_first = R_rel;
        w.largest_rotation_rad = std::max(w.largest_rotation_rad, LogSO3(R_rel_first->transpose() * R_rel).norm());
        // Compared with the last kept frame, not the previous one: a slow motion sampled
        // fast would otherwise never pass the threshold (6.14 compares neighbours).
        bool keep = !R_rel_last;
        if (!keep) {
          switch (o.frame_selection) {
            case FrameSelection::kRelativeRotation: keep = LogSO3(R_rel_last->transpose() * R_rel).norm() > thr_rot; break;
            case FrameSelection::kSensorDistance: keep = std::abs(d - d_last) > thr_dist; break;
            case FrameSelection::kAll: keep = true; break;
          }
        }
        if (!keep) continue;
        R_rel_last = R_rel;
        d_last = d;
        w.kept[e].push_back(f);
        XK.push_back(A);
        XL.push_back(B);
        weights.push_back(std::min(qK, qL));
      }
    }
    w.fit = FitJointCentre(XK, XL, weights, o.singular_ratio_tolerance);
    w.located = w.fit.rank != JointCentreRank::kNone;
    w.hinge = w.fit.rank == JointCentreRank::kAxis;
    if (w.located) {
      w.x_world_ref = JointCentreWorld(*X_ref_src[K], *X_ref_src[L], w.fit.c_sensorK, w.fit.c_sensorL);
      // The principal axis of the relative rotations from the first kept frame, in K's
      // source frame: the flexion axis for a knee (exactly the null vector for a hinge).
      Mat3 M = Mat3::Zero();
      const Mat3 R_rel0 = XK.front().R.transpose() * XL.front().R;
      for (std::size_t i = 0; i < XK.size(); ++i) {
        const Vec3 a = LogSO3((XK[i].R.transpose() * XL[i].R) * R_rel0.transpose());
        M += a * a.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Mat3> es(M);
      w.axis_sourceK = w.hinge ? Vec3(w.fit.axis_sensorK.normalized()) : Vec3(es.eigenvectors().col(2));
    }
    if (x_landmark[j]) {
      // The landmark centre replaces the functional one; its gap (6.12) over the same
      // frames says how well the two segments' motion agrees with it.
      const std::string functional = !w.located ? "too little rotation to locate it functionally"
                                     : w.hinge  ? "the motion alone is hinge-like"
                                                : fmt::format("the functional centre lies {} away", Mm((w.x_world_ref - *x_landmark[j]).norm()));
      w.located = w.landmark = true;
      w.hinge = false;
      w.x_world_ref = *x_landmark[j];
      w.fit.c_sensorK = X_ref_src[K]->Inverse() * w.x_world_ref;
      w.fit.c_sensorL = X_ref_src[L]->Inverse() * w.x_world_ref;
      const GapStats gap = CalcJointGap(XK, XL, w.fit.c_sensorK, w.fit.c_sensorL);
      w.fit.delta_max_m = gap.delta_max_m;
      w.fit.rms_m = gap.rms_m;
      w.message = "centre from landmarks " + landmark_names[j] + " in the reference posture; " + functional;
    }
  }

  // Joints that did not rotate: the error the caller must act on, or generic centres.
  std::vector<std::string> unmoved;
  for (std::size_t j = 0; j < nj; ++j) {
    const JointWork& w = jw[j];
    if (!w.has_sources || w.located) continue;
    const Joint& joint = generic.joints()[j];
    int kept = 0;
    for (const auto& k : w.kept) kept += static_cast<int>(k.size());
    unmoved.push_back(fmt::format("{} ({}–{}): range of motion seen {} (largest rotation {:.1f}°), {} of {} frames informative",
                                  joint.name, generic.segments()[joint.parent].name, generic.segments()[joint.child].name,
                                  RomText(rom_prov[j]), w.largest_rotation_rad / kDeg, kept, w.valid));
  }
  if (!unmoved.empty()) {
    if (o.unmoved_joint == UnmovedJointPolicy::kError) {
      throw InputError("too little rotation to locate the centre of " + std::to_string(unmoved.size()) + " joint(s): " +
                       Join(unmoved, "; ") + ". Record an exercise that rotates each of them through >= " +
                       fmt::format("{:.0f}", o.min_range_of_motion_deg) +
                       "° about at least two axes (thesis 6.7), or keep their generic centres (UnmovedJointPolicy::kKeepGeneric)");
    }
    for (const std::string& u : unmoved) warn("too little rotation: " + u + "; its generic centre is kept");
  }

  // Hinge-like joints: the centre on the axis nearest the line through the neighbouring
  // centres (thesis 6.3: knee on the hip–ankle line), in the reference posture. Returns
  // how far along `dv` (world) the centre x moves; used again after the refinement, with
  // the refined neighbours.
  const auto place_on_axis = [&](std::size_t j, const std::vector<std::optional<Vec3>>& centres, const Vec3& x,
                                 const Vec3& dv, std::string* message) {
    const Joint& joint = generic.joints()[j];
    std::optional<Vec3> prox, dist;
    std::string prox_name, dist_name;
    const int pj = generic.segments()[joint.parent].parent_joint;
    if (pj >= 0 && jw[pj].located && !jw[pj].hinge && centres[pj]) {
      prox = centres[pj];
      prox_name = generic.joints()[pj].name;
    }
    const auto& cj = generic.segments()[joint.child].child_joints;
    if (cj.size() == 1 && jw[cj[0]].located && !jw[cj[0]].hinge && centres[cj[0]]) {
      dist = centres[cj[0]];
      dist_name = generic.joints()[cj[0]].name;
    }
    if (prox && dist) {
      *message = "moved about one axis only; centre placed on the axis nearest the line " + prox_name + "–" + dist_name;
      return ClosestPointOnLine(x, dv, *prox, *dist - *prox);
    }
    if (prox || dist) {
      *message = "moved about one axis only; centre placed on the axis nearest " + (prox ? prox_name : dist_name);
      return -dv.dot(x - (prox ? *prox : *dist)) / dv.squaredNorm();
    }
    *message = "moved about one axis only; no neighbouring centre, so the axis point nearest both sensors is used";
    return 0.0;
  };
  {
    std::vector<std::optional<Vec3>> centres(nj);
    for (std::size_t j = 0; j < nj; ++j) {
      if (jw[j].located) centres[j] = jw[j].x_world_ref;
    }
    for (std::size_t j = 0; j < nj; ++j) {
      JointWork& w = jw[j];
      if (!w.hinge) continue;
      const Joint& joint = generic.joints()[j];
      const int K = joint.parent, L = joint.child;
      // The world motion of the centre per unit step along the null vector.
      const Vec3 dv = 0.5 * (X_ref_src[K]->R * w.fit.axis_sensorK + X_ref_src[L]->R * w.fit.axis_sensorL);
      const double mu = place_on_axis(j, centres, w.x_world_ref, dv, &w.message);
      w.fit.c_sensorK += mu * w.fit.axis_sensorK;
      w.fit.c_sensorL += mu * w.fit.axis_sensorL;
      w.x_world_ref = JointCentreWorld(*X_ref_src[K], *X_ref_src[L], w.fit.c_sensorK, w.fit.c_sensorL);
      warn(joint.name + ": " + w.message + "; add rotation about a second axis (≈ 10°, thesis 9.5) to locate its centre along the axis");
    }
  }

  // 7. The subject model from the reference posture.
  int left_hip = -1, right_hip = -1;
  {
    const auto& hips = generic.segments()[generic.root()].child_joints;
    if (hips.size() == 2) {
      const bool first_left = generic.joints()[hips[0]].X_parent_jointP.p.x() <= generic.joints()[hips[1]].X_parent_jointP.p.x();
      left_hip = first_left ? hips[0] : hips[1];
      right_hip = first_left ? hips[1] : hips[0];
    }
  }
  ReferenceGeometry geo;
  geo.x_joint_world.resize(nj);
  geo.lateral_ref_world.resize(nseg);
  geo.p_sensor_world.resize(ns);
  geo.R_sensor_world.resize(ns);
  geo.R_upright_fallback = R_lat0;
  for (std::size_t j = 0; j < nj; ++j) {
    if (jw[j].located) geo.x_joint_world[j] = jw[j].x_world_ref;
  }
  const auto long_bone = [&](int g) {
    const Segment& s = generic.segments()[g];
    return s.parent_joint >= 0 && s.child_joints.size() == 1;
  };
  if (o.lateral_axis == LateralAxis::kFunctionalAxis) {
    for (std::size_t j = 0; j < nj; ++j) {
      const Joint& joint = generic.joints()[j];
      if (!jw[j].located || !long_bone(joint.parent) || !long_bone(joint.child)) continue;
      if (!X_ref_src[joint.parent] || jw[j].axis_sourceK.squaredNorm() == 0.0) continue;  // a landmark centre without motion
      const Vec3 a = X_ref_src[joint.parent]->R * jw[j].axis_sourceK;
      geo.lateral_ref_world[joint.parent] = a;
      geo.lateral_ref_world[joint.child] = a;
    }
  }
  for (std::size_t s = 0; s < ns; ++s) {
    if (!ref[s].valid()) continue;
    if (MeasuresPosition(generic.sensors()[s].kind)) geo.p_sensor_world[s] = ref[s].p_world;
    if (MeasuresOrientation(generic.sensors()[s].kind)) geo.R_sensor_world[s] = ref[s].R_world;
  }
  {
    const int root = generic.root();
    const PoseSource& rs = src[root];
    if (rs.HasPosition() && X_ref_src[root]) {
      Vec3 c_generic = Vec3::Zero();
      if (rs.kind == SourceKind::kCluster) {
        for (int s : rs.markers) c_generic += generic.sensors()[s].X_segment_sensor.p / static_cast<double>(rs.markers.size());
      } else {
        c_generic = generic.sensors()[rs.kind == SourceKind::kSensor ? rs.sensor : rs.position_sensor].X_segment_sensor.p;
      }
      geo.p_root_fallback = X_ref_src[root]->p - R_lat0 * c_generic;
    }
  }
  SubjectModel sm = BuildSubjectModel(generic, generic, geo, up, left_hip, right_hip);
  // Functional axes in the world, reference posture (they turn with their parent segment).
  // A hinge's is the mean of both segments' view of its null vector, the direction its
  // centre was moved along.
  std::vector<Vec3> axis_world(nj, Vec3::UnitX());
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = generic.joints()[j];
    if (jw[j].hinge) {
      axis_world[j] = (X_ref_src[joint.parent]->R * jw[j].fit.axis_sensorK + X_ref_src[joint.child]->R * jw[j].fit.axis_sensorL).normalized();
    } else if (jw[j].located && X_ref_src[joint.parent]) {
      axis_world[j] = X_ref_src[joint.parent]->R * jw[j].axis_sourceK;
    }
  }

  // 8. Global refinement from the per-joint solution.
  std::vector<Vec3> x_before(nj);
  for (std::size_t j = 0; j < nj; ++j) x_before[j] = sm.x_joint_world[j];
  bool any_located = false;
  for (const JointWork& w : jw) any_located = any_located || w.located;
  RefinementSummary& rs = res.refinement;
  if (!o.refine) {
    rs.note = "off";
  } else if (!any_located) {
    rs.note = "not run: no joint centre was located, so there is nothing to refine";
  } else {
    // Every frame of every exercise, evenly thinned in time, plus the reference posture as
    // frame 0 (it defines the segment frames afterwards). Not only the informative frames
    // of step 6: those thin out the slow turning points of a motion, where the centre
    // shows best, and the maximum-likelihood fit has no bias from static frames to avoid.
    std::vector<std::pair<std::size_t, std::size_t>> picks;
    for (std::size_t e = 0; e < ex.size(); ++e) {
      if (res.exercises[e].sensors_matched == 0) continue;
      for (std::size_t f = 0; f < ex[e].num_frames(); ++f) picks.emplace_back(e, f);
    }
    const std::size_t cap = static_cast<std::size_t>(o.refine_max_frames - 1);
    std::vector<std::vector<Sample>> frames{ref};
    for (std::size_t i = 0; i < picks.size() && cap > 0; ++i) {
      // Bresenham-style thinning keeps the first and spreads the rest evenly.
      if (picks.size() > cap && (i * cap) / picks.size() == ((i + 1) * cap) / picks.size()) continue;
      const auto sp = ex[picks[i].first].frame(picks[i].second);
      frames.emplace_back(sp.begin(), sp.end());
    }
    const double sigma_R = o.orientation_sigma_deg * kDeg;
    std::vector<State> start;
    for (const auto& fr : frames) start.push_back(EstimatePostureFromSamples(sm.model, fr));
    start = FitPostures(sm.model, frames, std::move(start), o.position_sigma_m, sigma_R, o.refine_max_iterations);
    const ResidualStats before = CalcResidualStats(sm.model, frames, start);

    RefineProblem prob;
    prob.frames = frames;
    prob.states = start;
    prob.sigma_position_m = o.position_sigma_m;
    prob.sigma_orientation_rad = sigma_R;
    prob.max_iterations = o.refine_max_iterations;
    prob.joint_basis.resize(nj);
    // Every located centre is free; a hinge's is held on its axis by the hinge rule as a
    // residual of the reference frame. (Fixing its position along the axis in the
    // parent's working frame would not hold it: that frame can turn against the sensors.)
    for (std::size_t j = 0; j < nj; ++j) {
      if (!jw[j].located || jw[j].landmark) continue;  // landmark centres stay where the landmarks put them
      prob.joint_basis[j] = Mat3::Identity();
      if (!jw[j].hinge) continue;
      HingeConstraint h;
      h.joint = static_cast<int>(j);
      h.axis_world = axis_world[j].normalized();
      const int pj = generic.segments()[generic.joints()[j].parent].parent_joint;
      if (pj >= 0 && jw[pj].located && !jw[pj].hinge) h.proximal = pj;
      const auto& cj = generic.segments()[generic.joints()[j].child].child_joints;
      if (cj.size() == 1 && jw[cj[0]].located && !jw[cj[0]].hinge) h.distal = cj[0];
      if (h.proximal >= 0 || h.distal >= 0) prob.hinge_constraints.push_back(h);
    }
    prob.sensor_position_free.assign(ns, 0);
    prob.sensor_rotation_free.assign(ns, 0);
    for (std::size_t s = 0; s < ns; ++s) {
      bool any = false;
      for (const auto& fr : frames) any = any || fr[s].valid();
      prob.sensor_position_free[s] = any && MeasuresPosition(generic.sensors()[s].kind);
      prob.sensor_rotation_free[s] = any && MeasuresOrientation(generic.sensors()[s].kind);
    }
    const RefineResult rr = Refine(sm.model, prob);
    const ResidualStats after = CalcResidualStats(rr.model, frames, rr.states);
    rs.ran = true;
    rs.iterations = rr.iterations;
    rs.frames = static_cast<int>(frames.size());
    rs.parameters = rr.parameters;
    rs.cost_before = rr.cost_before;
    rs.cost_after = rr.cost_after;
    rs.rms_position_before_m = before.rms_position_m;
    rs.rms_position_after_m = after.rms_position_m;
    rs.rms_orientation_before_deg = before.rms_orientation_rad / kDeg;
    rs.rms_orientation_after_deg = after.rms_orientation_rad / kDeg;
    rs.note = rr.termination;

    // Back to the frames of method.md §2, now from the refined reference posture.
    KinematicsData d(rr.model);
    CalcForwardKinematics(rr.model, rr.states[0], d);
    ReferenceGeometry geo2 = geo;
    for (std::size_t j = 0; j < nj; ++j) {
      if (jw[j].located) geo2.x_joint_world[j] = JointCentre(d, static_cast<int>(j));
    }
    for (std::size_t s = 0; s < ns; ++s) {
      const Pose X = SensorPose(rr.model, d, static_cast<int>(s));
      if (prob.sensor_position_free[s]) geo2.p_sensor_world[s] = X.p;
      if (prob.sensor_rotation_free[s]) geo2.R_sensor_world[s] = X.R;
    }
    if (geo.p_root_fallback) geo2.p_root_fallback = d.X_world_segment[0].p;
    for (std::size_t j = 0; j < nj; ++j) {
      if (!jw[j].hinge) continue;
      std::string unused;
      const Vec3 a = axis_world[j].normalized();
      geo2.x_joint_world[j] = *geo2.x_joint_world[j] + place_on_axis(j, geo2.x_joint_world, *geo2.x_joint_world[j], a, &unused) * a;
    }
    sm = BuildSubjectModel(generic, rr.model, geo2, up, left_hip, right_hip);
    for (std::size_t s = 0; s < ns; ++s) {
      if (prob.sensor_position_free[s]) geo.p_sensor_world[s] = geo2.p_sensor_world[s];
      if (prob.sensor_rotation_free[s]) geo.R_sensor_world[s] = geo2.R_sensor_world[s];
    }
  }
  res.model = sm.model;
  const Model& model = res.model;

  // 9. Feedback: per joint, segment, sensor and exercise.
  std::vector<std::optional<Mat3>> R_seg_src(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    if (X_ref_src[g] && src[g].HasOrientation()) R_seg_src[g] = sm.X_world_segment[g].R.transpose() * X_ref_src[g]->R;
  }
  const std::vector<Vec3> rom = RangeOfMotion(model, R_seg_src, X_src, q_src);
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = model.joints()[j];
    const JointWork& w = jw[j];
    JointCalibration jc;
    jc.name = joint.name;
    jc.parent = model.segments()[joint.parent].name;
    jc.child = model.segments()[joint.child].name;
    jc.c_parent = joint.X_parent_jointP.p;
    jc.c_child = joint.X_child_jointC.p;
    jc.c_world_reference = sm.x_joint_world[j];
    jc.c_sensorK = w.fit.c_sensorK;
    jc.c_sensorL = w.fit.c_sensorL;
    jc.singular_values = w.fit.singular_values;
    jc.delta_max_m = w.fit.delta_max_m;
    jc.rms_m = w.fit.rms_m;
    jc.frames_valid = w.valid;
    for (const auto& k : w.kept) {
      jc.frames_used_per_exercise.push_back(static_cast<int>(k.size()));
      jc.frames_used += static_cast<int>(k.size());
    }
    jc.range_of_motion_deg = rom[j];
    jc.refinement_shift_m = (sm.x_joint_world[j] - x_before[j]).norm();
    if (w.landmark) {
      jc.verdict = JointVerdict::kFromLandmarks;
      jc.message = w.message;
    } else if (!w.has_sources) {
      jc.verdict = JointVerdict::kNotLocated;
      jc.message = w.message;
      warn(joint.name + " not located, generic centre kept: " + w.message);
    } else if (!w.located) {
      jc.verdict = JointVerdict::kTooLittleRotation;
      jc.message = fmt::format("largest rotation seen {:.1f}°; record a larger motion of {}", w.largest_rotation_rad / kDeg, joint.name);
    } else if (w.hinge) {
      jc.verdict = JointVerdict::kHingeAxisUsed;
      jc.message = w.message;
      JointAxis axis;
      const Mat3& R_P = sm.X_world_segment[joint.parent].R;
      Vec3 d_world = axis_world[j].normalized();
      if (d_world.dot(sm.X_world_segment[0].R.col(0)) < 0.0) d_world = -d_world;
      axis.direction_world = d_world;
      axis.point_world = sm.x_joint_world[j];
      axis.direction_parent = R_P.transpose() * d_world;
      axis.point_parent = joint.X_parent_jointP.p;
      jc.axis = axis;
    } else {
      jc.verdict = JointVerdict::kOk;
      jc.message = fmt::format("centre located from {} frames", jc.frames_used);
    }
    if (w.located && rom[j].maxCoeff() < o.min_range_of_motion_deg) {
      warn(fmt::format("{}: range of motion only {} (< {:.0f}° about every axis); its centre is less certain — record larger motions",
                       joint.name, RomText(rom[j]), o.min_range_of_motion_deg));
    }
    res.joints.push_back(std::move(jc));
  }
  for (std::size_t g = 0; g < nseg; ++g) {
    SegmentCalibration sc;
    sc.name = model.segments()[g].name;
    sc.length_m = model.segments()[g].length_m;
    sc.length_calibrated = sm.length_calibrated[g] != 0;
    sc.pose_source = DescribeSource(generic, src[g]);
    res.segments.push_back(std::move(sc));
  }
  for (std::size_t s = 0; s < ns; ++s) {
    SensorCalibration sc;
    sc.name = model.sensors()[s].name;
    sc.segment = model.segments()[model.sensors()[s].segment].name;
    sc.X_segment_sensor = model.sensors()[s].X_segment_sensor;
    sc.position_calibrated = geo.p_sensor_world[s].has_value();
    sc.orientation_calibrated = geo.R_sensor_world[s].has_value();
    sc.reference_frames = ref_count[s];
    if (model.sensors()[s].kind == SensorKind::kOrientation) {
      // Its position on the segment is not observable: the generic one is kept.
      sc.position_calibrated = false;
    }
    res.sensors.push_back(std::move(sc));
  }
  for (std::size_t e = 0; e < ex.size(); ++e) {
    ExerciseSummary& sum = res.exercises[e];
    for (std::size_t j = 0; j < nj; ++j) sum.frames_used_per_joint.push_back(static_cast<int>(jw[j].kept[e].size()));
    sum.initial_state = ex[e].num_frames() > 0 ? EstimatePostureFromSamples(model, ex[e].frame(0)) : State::Reference(model);
  }
  return res;
}

}  // namespace kinefit
