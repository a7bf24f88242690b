// `kinefit calibrate`: a subject model from calibration exercises (thesis ch. 6), with a
// feedback table per joint on stdout and, optionally, calibration.json.
//
//   kinefit calibrate --model lower-limb --sensors v3-clusters --data hips knees ankles
//                     -o subject.yaml --json calibration.json
//
// Errors are kinefit::InputError, which main.cc prints to stderr with a non-zero exit.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calibrate_command.h"
#include "kinefit/calibration/calibration.h"
#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/common/text.h"
#include "kinefit/model/model_file.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit::cli {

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
RegressionCentre ParseHipRegression(const std::string& spec, const CalibrateArgs& a) {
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

CalibrationOptions ToOptions(const CalibrateArgs& a, const std::vector<std::string>& names) {
  CalibrationOptions o;
  if (a.reference_exercise < 1 || static_cast<std::size_t>(a.reference_exercise) > a.data.size()) {
    throw InputError(fmt::format("--reference-exercise {}: there are {} --data files (count from 1)", a.reference_exercise, a.data.size()));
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
  for (const std::string& h : a.hip_regressions) o.regression_centres.push_back(ParseHipRegression(h, a));
  for (const std::string& t : a.time_ranges) AddTimeRange(t, a.data.size(), &o);
  o.Validate();
  return o;
}

}  // namespace

CalibrationResult RunCalibrate(const CalibrateArgs& a, bool print) {
  // An unusable output fails now, not after the solve.
  RequireWritableFile(a.out);
  if (!a.json.empty()) RequireWritableFile(a.json);
  Model generic = opensim::LoadAnyModel(a.model, a.sensors);
  std::vector<Measurements> exercises;
  std::vector<std::string> names, notes;
  std::optional<SensorMap> map;
  if (!a.map.empty()) map = LoadSensorMap(a.map);
  for (const std::string& path : a.data) {
    Measurements m = LoadMeasurements(path, &notes);
    if (map) m = ApplySensorMap(*map, m, nullptr, &notes);  // lab labels → the model's sensors
    exercises.push_back(std::move(m));
    names.push_back(std::filesystem::path(path).filename().string());
  }
  if (generic.sensors().empty()) {
    if (!map) {
      throw InputError("model '" + generic.name() + "' has no sensors: give --sensors (a built-in set such as v3-clusters, or a file) or --map");
    }
    // The map names the sensors; their placements are what calibration determines.
    generic = WithSensors(generic, SensorSpecsFromMap(*map, generic, &exercises.front()));
  }
  if (print) for (const std::string& n : notes) fmt::print("note: {}\n", n);
  CalibrationOptions options = ToOptions(a, names);
  // Progress on a terminal only: piped output (logs, tests) stays free of it.
  const bool tty = print && ::isatty(::fileno(stderr)) != 0;
  if (tty) {
    options.refine_progress = [](int iteration, int max_iterations) {
      std::fprintf(stderr, "\rrefinement: iteration %d (at most %d)   ", iteration, max_iterations);
      std::fflush(stderr);
    };
  }
  CalibrationResult r = Calibrate(generic, exercises, options);
  if (tty && r.refinement.ran) std::fprintf(stderr, "\r%60s\r", "");
  if (!a.name.empty()) {
    ModelSpec spec = ToSpec(r.model);
    spec.name = a.name;
    r.model = BuildModel(spec);
  }
  if (print) fmt::print("{}", FormatCalibrationTable(r));
  if (!r.problems.empty() && !a.accept_problems) {
    // A result that failed a check is not written as a model to track with; the JSON
    // (when asked for) is, to inspect it.
    if (!a.json.empty()) WriteCalibrationJson(a.json, r);
    throw InputError(fmt::format("calibration is not trustworthy ({} problem(s)): {}. {} was not written; fix the recordings, or "
                                 "pass --accept-problems to write it anyway",
                                 r.problems.size(), Join(r.problems, "; "), a.out_shown.empty() ? a.out : a.out_shown));
  }
  WriteFileAtomic(a.out, ModelToYaml(r.model, "Subject model calibrated by `kinefit calibrate` from " + Join(names) + " (generic model " +
                                                  r.generic_model_name + "; reference posture " + r.reference + ")."));
  if (print) fmt::print("wrote {}\n", a.out_shown.empty() ? a.out : a.out_shown);
  if (!a.json.empty()) {
    WriteCalibrationJson(a.json, r);
    if (print) fmt::print("wrote {}\n", a.json_shown.empty() ? a.json : a.json_shown);
  }
  return r;
}

void AddCalibrationOptions(CLI::App* c, CalibrateArgs& a) {
  c->add_option("--reference-exercise", a.reference_exercise, "Which calibration file starts with the reference posture (from 1)")
      ->capture_default_str();
  c->add_option("--reference-at", a.reference_at_s, "Start of the reference posture in that file, s (default: its first frame)");
  c->add_option("--reference-duration", a.reference_duration_s, "Length of the still reference posture averaged, s")->capture_default_str();
  c->add_option("--frame-selection", a.frame_selection, "rotation (default), distance (thesis 6.14) or all")->capture_default_str();
  c->add_option("--min-rotation-change", a.min_rotation_change_deg, "rotation: least change of relative rotation for a new frame, deg")
      ->capture_default_str();
  c->add_option("--epsilon-k", a.epsilon_k_mm, "distance: the thesis's εK, mm")->capture_default_str();
  c->add_option("--knee-axis", a.lateral_axis, "1-axis of thigh and shank: hip-line (default) or functional")->capture_default_str();
  c->add_flag("--keep-unmoved", a.keep_unmoved,
              "Keep generic centres for joints that did not rotate or cannot be located (e.g. IMUs only) instead of failing");
  c->add_flag("--accept-problems", a.accept_problems,
              "Write the model even when a check failed (verdicts other than ok, hinge-like, from landmarks; no convergence)");
  c->add_flag("--no-refine", a.no_refine, "Skip the global refinement (per-joint solution only, as in the thesis)");
  c->add_flag("--refine-centres", a.refine_centres,
              "Let the refinement move functional centres too (default: it keeps the per-joint solution)");
  c->add_option("--refine-frames", a.refine_frames, "At most this many frames in the refinement")->capture_default_str();
  c->add_option("--refine-iterations", a.refine_iterations, "At most this many refinement iterations; reaching it is reported as not converged")
      ->capture_default_str();
  c->add_option("--landmark", a.landmarks,
                "JOINT=SENSOR[,SENSOR...]: that joint's centre is the mean of these markers in the reference posture "
                "(e.g. knee epicondyles, malleoli) instead of the motion's (repeatable)");
  c->add_option("--hip-regression", a.hip_regressions,
                "JOINT=harrington|davis|bell: that hip's centre by a regression on the pelvic markers of the reference posture "
                "(Harrington 2007, Davis 1991, Bell 1990; repeatable)");
  c->add_option("--pelvis-landmarks", a.pelvis_landmarks, "LASI,RASI,PSIS[,PSIS]: the markers --hip-regression uses");
  c->add_option("--leg-length-mm", a.leg_length_mm, "Leg length (ASIS to medial malleolus) for --hip-regression davis (and harrington's "
                                                    "leg-length equations), mm");
  c->add_option("--time-range", a.time_ranges,
                "T0:T1 (every file) or FILE=T0:T1 (FILE counts --data from 1): use only these seconds of the file (repeatable)");
  c->add_option("--hinge-tolerance", a.hinge_tolerance,
                "Smallest/largest singular-value ratio below which a joint counts as hinge-like (its axis is used)")
      ->capture_default_str();
}

void RegisterCalibrateCommand(CLI::App& app) {
  // The arguments live as long as the subcommand's callback that holds them.
  const auto args = std::make_shared<CalibrateArgs>();
  CalibrateArgs& a = *args;
  auto* c = app.add_subcommand("calibrate", "Calibrate a subject model from calibration exercises (joint centres, lengths, sensor placement)");
  c->add_option("--model", a.model, "Generic model: built-in or model file")->capture_default_str();
  c->add_option("--sensors", a.sensors, "Sensor set the data were recorded with (built-in or file); default: the model file's own");
  c->add_option("--data", a.data, "Calibration exercises: kinefit .tsv, 'kinefit synth' directories, .c3d, .trc, OpenSense .sto")
      ->required()
      ->expected(1, -1);
  c->add_option("--map", a.map, "Sensor map for lab files: data labels → the model's sensors");
  c->add_option("-o,--out", a.out, "The calibrated subject model (YAML, for kinefit ik --model)")->required();
  c->add_option("--json", a.json, "Write the per-joint feedback as calibration.json");
  c->add_option("--name", a.name, "Name of the calibrated model (default: the generic model's)");
  AddCalibrationOptions(c, a);
  c->callback([args] { RunCalibrate(*args, true); });
}

}  // namespace kinefit::cli
