#include "kinefit/calibration/settings.h"

#include <fmt/format.h>

#include "kinefit/common/error.h"
#include "kinefit/common/text.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit {

namespace {

std::vector<std::string> CommaList(const std::string& list) {
  std::vector<std::string> out;
  for (auto name : SplitAny(list, ",")) {
    if (!Trim(name).empty()) out.emplace_back(Trim(name));
  }
  return out;
}

double ParseSeconds(const std::string& text, const std::string& option) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError(option + ": '" + text + "' is not a number of seconds");
}

// --time-range T0:T1 (every file) or N=T0:T1 (file N, counting from 1).
void AddTimeRange(const std::string& spec, std::size_t files, CalibrationOptions* o) {
  const std::string what = "--time-range '" + spec + "'";
  const auto eq = spec.find('=');
  const std::string range = eq == std::string::npos ? spec : spec.substr(eq + 1);
  const auto colon = range.find(':');
  if (colon == std::string::npos) throw InputError(what + ": expected T0:T1 or FILE=T0:T1 (seconds; FILE counts --data from 1)");
  const CalibrationOptions::TimeRange r{ParseSeconds(range.substr(0, colon), what), ParseSeconds(range.substr(colon + 1), what)};
  o->exercise_time_ranges.resize(files);
  if (eq == std::string::npos) {
    for (auto& x : o->exercise_time_ranges) x = r;
    return;
  }
  const std::string file = spec.substr(0, eq);
  std::size_t n = 0;
  try {
    n = std::stoul(file);
  } catch (const std::exception&) {
  }
  if (n < 1 || n > files) throw InputError(fmt::format("{}: file number must be 1–{} (the --data files)", what, files));
  o->exercise_time_ranges[n - 1] = r;
}

// --hip-regression JOINT=harrington|davis|bell with --pelvis-landmarks and --leg-length-mm.
RegressionCentre ParseHipRegression(const std::string& spec, const CalibrationSettings& a) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError("--hip-regression '" + spec + "': expected JOINT=harrington|davis|bell, e.g. LHip=harrington");
  RegressionCentre rc;
  rc.joint = spec.substr(0, eq);
  const std::string method = spec.substr(eq + 1);
  if (method == "harrington") rc.method = HipRegression::kHarrington2007;
  else if (method == "davis") rc.method = HipRegression::kDavis1991;
  else if (method == "bell") rc.method = HipRegression::kBell1990;
  else throw InputError("--hip-regression '" + spec + "': the method must be harrington, davis or bell");
  const std::vector<std::string> pelvis = CommaList(a.pelvis_landmarks);
  if (pelvis.size() < 3 || pelvis.size() > 4) {
    throw InputError("--hip-regression needs --pelvis-landmarks LASI,RASI,PSIS[,PSIS] (the markers of the left and right ASIS and one "
                     "sacral or two PSIS markers), got '" + a.pelvis_landmarks + "'");
  }
  rc.left_asis = pelvis[0];
  rc.right_asis = pelvis[1];
  rc.psis.assign(pelvis.begin() + 2, pelvis.end());
  rc.leg_length_m = a.leg_length_mm * 1e-3;
  return rc;
}

}  // namespace

CalibrationOptions MakeCalibrationOptions(const CalibrationSettings& a, const std::vector<std::string>& names) {
  CalibrationOptions o;
  if (a.reference_exercise < 1 || static_cast<std::size_t>(a.reference_exercise) > names.size()) {
    throw InputError(fmt::format("--reference-exercise {}: there are {} --data files (count from 1)", a.reference_exercise, names.size()));
  }
  o.reference_exercise = a.reference_exercise - 1;
  if (!std::isnan(a.reference_at_s)) o.reference_begin_s = a.reference_at_s;
  o.reference_duration_s = a.reference_duration_s;
  if (a.frame_selection == "rotation") o.frame_selection = FrameSelection::kRelativeRotation;
  else if (a.frame_selection == "distance") o.frame_selection = FrameSelection::kSensorDistance;
  else if (a.frame_selection == "all") o.frame_selection = FrameSelection::kAll;
  else throw InputError("--frame-selection must be rotation, distance or all, got '" + a.frame_selection + "'");
  if (a.lateral_axis == "hip-line") o.lateral_axis = LateralAxis::kHipLine;
  else if (a.lateral_axis == "functional") o.lateral_axis = LateralAxis::kFunctionalAxis;
  else throw InputError("--knee-axis must be hip-line or functional, got '" + a.lateral_axis + "'");
  o.min_rotation_change_deg = a.min_rotation_change_deg;
  o.epsilon_k_m = a.epsilon_k_mm * 1e-3;
  o.unmoved_joint = a.keep_unmoved ? UnmovedJointPolicy::kKeepGeneric : UnmovedJointPolicy::kError;
  o.refine = !a.no_refine;
  o.refine_centres = a.refine_centres;
  o.refine_max_frames = a.refine_frames;
  o.refine_max_iterations = a.refine_iterations;
  o.exercise_names = names;
  if (!(a.hinge_tolerance > 0.0 && a.hinge_tolerance < 1.0)) {
    throw InputError(fmt::format("--hinge-tolerance must lie between 0 and 1 (exclusive), got {}", a.hinge_tolerance));
  }
  o.singular_ratio_tolerance = a.hinge_tolerance;
  for (const std::string& l : a.landmarks) {
    // JOINT=SENSOR[,SENSOR...]
    const auto eq = l.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == l.size()) {
      throw InputError("--landmark '" + l + "': expected JOINT=SENSOR[,SENSOR...], e.g. LKnee=LKneeLat,LKneeMed");
    }
    o.landmark_centres.push_back({l.substr(0, eq), CommaList(l.substr(eq + 1))});
  }
  for (const std::string& f : a.foot_landmarks) {
    const auto eq = f.find('=');
    const std::vector<std::string> m = eq == std::string::npos ? std::vector<std::string>{} : CommaList(f.substr(eq + 1));
    if (eq == 0 || m.size() != 4) {
      throw InputError("--foot-landmarks '" + f + "': expected SEGMENT=HEEL,TOE,LATERAL,MEDIAL, e.g. RFoot=RHEE,RTOE,RMT5,RMT1");
    }
    o.foot_landmarks.push_back({f.substr(0, eq), m[0], m[1], m[2], m[3]});
  }
  for (const std::string& h : a.hip_regressions) o.regression_centres.push_back(ParseHipRegression(h, a));
  for (const std::string& t : a.time_ranges) AddTimeRange(t, names.size(), &o);
  o.Validate();
  return o;
}

CalibrationInputs PrepareCalibrationInputs(Model generic, std::vector<Measurements> exercises, const std::string& map) {
  CalibrationInputs in{std::move(generic), std::move(exercises), {}};
  if (in.exercises.empty()) throw InputError("calibration needs at least one exercise (--data)");
  if (!map.empty()) {
    const SensorMap m = LoadSensorMap(map);
    for (Measurements& e : in.exercises) e = ApplySensorMap(m, e, nullptr, &in.notes);  // lab labels → the model's sensors
    if (in.generic.sensors().empty()) in.generic = WithSensors(in.generic, SensorSpecsFromMap(m, in.generic, &in.exercises.front()));
  }
  if (in.generic.sensors().empty()) {
    throw InputError("model '" + in.generic.name() + "' has no sensors: give --sensors (a built-in set such as v3-clusters, or a file) or --map");
  }
  return in;
}

}  // namespace kinefit
