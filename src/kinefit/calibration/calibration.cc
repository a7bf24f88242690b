#include "kinefit/calibration/calibration.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "kinefit/calibration/internal.h"
#include "kinefit/calibration/steps.h"
#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/rigid_fit.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_spec.h"

namespace kinefit {

using namespace calib;

namespace {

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
  if (min_informative_frames < 3) BadOption("min_informative_frames", "must be >= 3", std::to_string(min_informative_frames));
  for (const auto& [name, v] : {std::pair{"max_centre_uncertainty_m", max_centre_uncertainty_m}, std::pair{"max_gap_rms_m", max_gap_rms_m},
                                std::pair{"max_gap_m", max_gap_m}, std::pair{"max_cluster_deformation_m", max_cluster_deformation_m}}) {
    if (!(v > 0.0)) BadOption(name, "must be > 0", num(v));
  }
  if (!(min_length_ratio > 0.0 && min_length_ratio < 1.0 && max_length_ratio > 1.0)) {
    BadOption("min_length_ratio/max_length_ratio", "must satisfy 0 < min < 1 < max", num(min_length_ratio) + "/" + num(max_length_ratio));
  }
  for (std::size_t e = 0; e < exercise_time_ranges.size(); ++e) {
    const auto& r = exercise_time_ranges[e];
    if (r && !(r->begin_s < r->end_s)) {
      BadOption("exercise_time_ranges[" + std::to_string(e) + "]", "must have begin < end", num(r->begin_s) + "–" + num(r->end_s));
    }
  }
  if (refine_max_iterations < 0) BadOption("refine_max_iterations", "must be >= 0", std::to_string(refine_max_iterations));
}

std::string_view ToString(JointVerdict v) {
  switch (v) {
    case JointVerdict::kOk: return "ok";
    case JointVerdict::kTooLittleRotation: return "too little rotation";
    case JointVerdict::kHingeAxisUsed: return "hinge-like: axis used";
    case JointVerdict::kNotLocated: return "not located: generic centre kept";
    case JointVerdict::kFromLandmarks: return "from landmarks";
    case JointVerdict::kFromRegression: return "from regression";
    case JointVerdict::kFewFrames: return "too few informative frames";
    case JointVerdict::kUncertain: return "uncertain: small motion";
    case JointVerdict::kNoiseBias: return "uncertain: marker noise";
    case JointVerdict::kLargeGap: return "large gap: check markers";
    case JointVerdict::kMarkersInconsistent: return "markers inconsistent";
    case JointVerdict::kImplausible: return "implausible";
  }
  return "?";
}

bool IsTrusted(JointVerdict v) {
  return v == JointVerdict::kOk || v == JointVerdict::kHingeAxisUsed || v == JointVerdict::kFromLandmarks ||
         v == JointVerdict::kFromRegression;
}

std::string_view ToString(HipRegression m) {
  switch (m) {
    case HipRegression::kHarrington2007: return "Harrington 2007";
    case HipRegression::kDavis1991: return "Davis 1991";
    case HipRegression::kBell1990: return "Bell 1990";
  }
  return "?";
}

CalibrationResult Calibrate(const Model& generic, const std::vector<Measurements>& exercises, const CalibrationOptions& o) {
  o.Validate();
  if (!generic.IsBallModel()) {
    throw InputError("functional calibration handles models of ball joints with a free root (the thesis's models, e.g. "
                     "lower-limb); model '" + generic.name() + "' has other joint types, couplers or locked coordinates");
  }
  if (exercises.empty()) throw InputError("calibration needs at least one exercise (a recording of calibration motions)");
  if (static_cast<std::size_t>(o.reference_exercise) >= exercises.size()) {
    throw InputError("CalibrationOptions.reference_exercise is " + std::to_string(o.reference_exercise) + " but only " +
                     std::to_string(exercises.size()) + " exercise(s) were given (counting from 0)");
  }
  if (generic.sensors().empty()) {
    throw InputError("model '" + generic.name() + "' has no sensors; load it with the sensor set the data were recorded with");
  }
  const std::size_t nseg = generic.segments().size(), nj = generic.joints().size();
  CalibrationResult res;
  res.generic_model_name = generic.name();

  const std::vector<ExerciseSamples> ex = MapExercises(generic, exercises, o, &res);
  const ReferencePosture reference = AverageReferencePosture(generic, ex[o.reference_exercise], o, &res);
  const std::vector<PoseSource> src = ChoosePoseSources(generic, reference.samples, &res.warnings);
  SourcePoses poses = CalcAllSourcePoses(src, ex, reference, o.reference_exercise);
  const std::vector<ClusterDeformation> deformed = DropDeformedClusterFrames(generic, src, ex, o.max_cluster_deformation_m, &poses);
  const std::vector<SourceNoise> noise = EstimateSourceNoise(src, ex, poses);
  const Heading heading = HeadingFrame(generic, reference.samples, o, &res.warnings);
  const Mat3& R_heading = heading.R_world;

  // Provisional rotations of each source on its segment: the generic reference posture,
  // heading-aligned. Used for the range of motion before the frames are known.
  KinematicsData generic_ref(generic);
  CalcForwardKinematics(generic, State::Reference(generic), generic_ref);
  std::vector<std::optional<Mat3>> R_seg_src_prov(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    if (poses.X_reference[g] && src[g].HasOrientation()) {
      R_seg_src_prov[g] = (R_heading * generic_ref.X_world_segment[g].R).transpose() * poses.X_reference[g]->R;
    }
  }
  const std::vector<Vec3> rom_prov = RangeOfMotion(generic, R_seg_src_prov, poses);

  const auto given = GivenCentres(generic, o, reference, res.reference);
  std::vector<JointWork> jw;
  for (std::size_t j = 0; j < nj; ++j) {
    jw.push_back(FitFunctionalCentre(generic, static_cast<int>(j), src, poses, noise, reference, o.reference_exercise, o, given[j]));
  }
  RejectUnmovedJoints(generic, jw, rom_prov, o, &res.warnings);
  PlaceHingeCentres(generic, poses, &jw, &res.warnings);

  const HipJoints hips = FindHipJoints(generic);
  ReferenceGeometry geo = MakeReferenceGeometry(generic, jw, src, poses, reference, R_heading, o.lateral_axis);
  SubjectModel sm = BuildSubjectModel(generic, generic, geo, o.up_world.normalized(), hips);
  const std::vector<Vec3> axis_world = FunctionalAxesWorld(generic, jw, poses);
  const std::vector<Vec3> x_before = sm.x_joint_world;
  RefineCalibration(generic, ex, reference, jw, axis_world, o, hips, &geo, &sm, &res);
  const auto anatomical = AnatomicalFramesFromLandmarks(sm.model, o, &res.anatomical_frames);
  if (!anatomical.empty()) sm.model = WithAnatomicalFrames(sm.model, anatomical);
  res.model = sm.model;

  std::vector<std::optional<Mat3>> R_seg_src(nseg);
  for (std::size_t g = 0; g < nseg; ++g) {
    if (poses.X_reference[g] && src[g].HasOrientation()) R_seg_src[g] = sm.X_world_segment[g].R.transpose() * poses.X_reference[g]->R;
  }
  ReportJoints(sm, jw, axis_world, RangeOfMotion(sm.model, R_seg_src, poses), x_before, &res);
  ReportSegmentsSensorsExercises(generic, sm, src, geo, reference, jw, ex, &res);
  CheckJoints(generic, sm, jw, deformed, heading.measured ? std::optional<Mat3>(R_heading) : std::nullopt, o, &res);
  CollectProblems(jw, o, &res);
  return res;
}

}  // namespace kinefit
