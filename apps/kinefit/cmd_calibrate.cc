// `kinefit calibrate`: a subject model from calibration exercises (thesis ch. 6), with a
// feedback table per joint on stdout and, optionally, calibration.json.
//
//   kinefit calibrate --model lower-limb --sensors v3-clusters --data hips knees ankles
//                     -o subject.yaml --json calibration.json
//
// Errors are kinefit::InputError, which main.cc prints to stderr with a non-zero exit.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "calibrate_command.h"
#include "commands.h"
#include "kinefit/calibration/calibration.h"
#include "kinefit/common/error.h"
#include "kinefit/common/file_id.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/common/text.h"
#include "kinefit/model/model_file.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/calibration/landmark_sensors.h"
#include "kinefit/motion/lab_files.h"
#include "kinefit/motion/sensor_map.h"

namespace kinefit::cli {

const std::string& CommandLine();  // as typed (cli_util.cc; commands.h)

namespace {

// Where a calibration came from (issue 14): kinefit version, command line, generic model,
// the input files with their content hashes, and every setting; the same record as
// summary.json's "provenance" of a tracking run.
nlohmann::json CalibrationProvenance(const CalibrateArgs& a) {
  nlohmann::json inputs = nlohmann::json::object();
  std::error_code ec;
  std::vector<std::string> paths = a.data;
  for (const std::string* p : {&a.model, &a.sensors, &a.map}) paths.push_back(*p);
  for (const std::string& path : paths) {
    if (!path.empty() && std::filesystem::exists(path, ec)) inputs[path] = HashFile(path);  // built-ins: named by the version
  }
  nlohmann::json o = {{"reference_exercise", a.reference_exercise}, {"reference_duration_s", a.reference_duration_s},
                      {"frame_selection", a.frame_selection},       {"knee_axis", a.lateral_axis},
                      {"refine", !a.no_refine},                     {"refine_centres", a.refine_centres},
                      {"refine_frames", a.refine_frames},           {"refine_iterations", a.refine_iterations},
                      {"hinge_tolerance", a.hinge_tolerance},       {"keep_unmoved", a.keep_unmoved}};
  if (!std::isnan(a.reference_at_s)) o["reference_at_s"] = a.reference_at_s;
  if (a.frame_selection == "rotation") o["min_rotation_change_deg"] = a.min_rotation_change_deg;
  if (a.frame_selection == "distance") o["epsilon_k_mm"] = a.epsilon_k_mm;
  if (!a.landmarks.empty()) o["landmarks"] = a.landmarks;
  if (!a.hip_regressions.empty()) o["hip_regressions"] = a.hip_regressions;
  if (!a.pelvis_landmarks.empty()) o["pelvis_landmarks"] = a.pelvis_landmarks;
  if (!a.foot_landmarks.empty()) o["foot_landmarks"] = a.foot_landmarks;
  if (a.leg_length_mm > 0.0) o["leg_length_mm"] = a.leg_length_mm;
  if (!a.time_ranges.empty()) o["time_ranges"] = a.time_ranges;
  if (a.accept_problems) o["accept_problems"] = true;
  return {{"version", KINEFIT_VERSION}, {"command", CommandLine()}, {"model", a.model}, {"inputs", inputs}, {"options", o}};
}

// calibration.json with the provenance added.
void WriteJsonWithProvenance(const std::string& path, const CalibrationResult& r, const nlohmann::json& provenance) {
  nlohmann::json j = nlohmann::json::parse(FormatCalibrationJson(r));
  j["provenance"] = provenance;
  WriteFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace

CalibrationResult RunCalibrate(const CalibrateArgs& a, bool print) {
  // An unusable output fails now, not after the solve.
  RequireWritableFile(a.out);
  if (!a.json.empty()) RequireWritableFile(a.json);
  std::vector<Measurements> raw;
  std::vector<std::string> names, notes;
  for (const std::string& path : a.data) {
    raw.push_back(LoadMeasurements(path, &notes));
    names.push_back(LastName(path));  // "hips/" is exercise "hips"
  }
  CalibrationInputs in = PrepareCalibrationInputs(opensim::LoadAnyModel(a.model, a.sensors), std::move(raw), a.map);
  notes.insert(notes.end(), in.notes.begin(), in.notes.end());
  if (print) for (const std::string& n : notes) fmt::print("note: {}\n", n);
  CalibrationOptions options = MakeCalibrationOptions(a, names);
  // Progress on a terminal only: piped output (logs, tests) stays free of it.
  const bool tty = print && ::isatty(::fileno(stderr)) != 0;
  if (tty) {
    options.refine_progress = [](int iteration, int max_iterations) {
      std::fprintf(stderr, "\rrefinement: iteration %d (at most %d)   ", iteration, max_iterations);
      std::fflush(stderr);
    };
  }
  CalibrationResult r = Calibrate(in.generic, in.exercises, options);
  if (tty && r.refinement.ran) std::fprintf(stderr, "\r%60s\r", "");
  std::vector<std::string> landmark_sensors;
  for (const LandmarkCentre& l : options.landmark_centres) landmark_sensors.insert(landmark_sensors.end(), l.sensors.begin(), l.sensors.end());
  std::vector<std::string> dropped;
  r.model = WithoutStaticOnlyLandmarks(r.model, in.exercises, landmark_sensors, &dropped);
  if (print) for (const std::string& n : dropped) fmt::print("note: {}\n", n);
  {  // named after the subject: --name, else the output file's name (subject01.yaml → subject01)
    ModelSpec spec = ToSpec(r.model);
    spec.name = a.name.empty() ? std::filesystem::path(a.out).stem().string() : a.name;
    r.model = BuildModel(spec);
  }
  if (print) fmt::print("{}", FormatCalibrationTable(r));
  const nlohmann::json provenance = CalibrationProvenance(a);
  if (!r.problems.empty() && !a.accept_problems) {
    // A result that failed a check is not written as a model to track with; the JSON
    // (when asked for) is, to inspect it.
    if (!a.json.empty()) WriteJsonWithProvenance(a.json, r, provenance);
    throw InputError(fmt::format("calibration is not trustworthy ({} problem(s)): {}. {} was not written; fix the recordings, or "
                                 "pass --accept-problems to write it anyway",
                                 r.problems.size(), Join(r.problems, "; "), a.out_shown.empty() ? a.out : a.out_shown));
  }
  WriteFileAtomic(a.out, ModelToYaml(r.model, "Subject model calibrated by `kinefit calibrate` from " + Join(names) + " (generic model " +
                                                  r.generic_model_name + "; reference posture " + r.reference + ").\nkinefit_provenance: " +
                                                  provenance.dump()));
  if (print) fmt::print("wrote {}\n", a.out_shown.empty() ? a.out : a.out_shown);
  if (!a.json.empty()) {
    WriteJsonWithProvenance(a.json, r, provenance);
    if (print) fmt::print("wrote {}\n", a.json_shown.empty() ? a.json : a.json_shown);
  }
  return r;
}

void AddCalibrationOptions(CLI::App* c, CalibrateArgs& a) {
  c->add_option("--reference-exercise", a.reference_exercise, "Which calibration file starts with the reference posture (from 1)")
      ->capture_default_str();
  // Each option checked here, by its own name: the library's checks name its fields.
  c->add_option("--reference-at", a.reference_at_s, "Start of the reference posture in that file, s (default: its first frame)")
      ->check(Bounded(-1e9, 1e9, "s"));
  c->add_option("--reference-duration", a.reference_duration_s, "Length of the still reference posture averaged, s")
      ->capture_default_str()
      ->check(Bounded(1e-3, 3600.0, "s"));
  c->add_option("--frame-selection", a.frame_selection, "Frames the joint-centre fit uses: rotation (default: a new frame once the joint turned by --min-rotation-change), "
                "distance (once two sensors' distance changed by --epsilon-k) or all")->capture_default_str();
  c->add_option("--min-rotation-change", a.min_rotation_change_deg, "rotation: least change of relative rotation for a new frame, deg")
      ->capture_default_str()
      ->check(Bounded(0.0, 180.0, "degrees"));
  c->add_option("--epsilon-k", a.epsilon_k_mm, "distance: a frame counts when the distance between a joint's two sensors changed by more than this since the last frame kept, mm")
      ->capture_default_str()
      ->check(Bounded(0.0, 1000.0, "mm"));
  c->add_option("--knee-axis", a.lateral_axis, "1-axis of thigh and shank: hip-line (default) or functional")->capture_default_str();
  c->add_flag("--keep-unmoved", a.keep_unmoved,
              "Keep generic centres for joints that did not rotate or cannot be located (e.g. IMUs only) instead of failing");
  c->add_flag("--accept-problems", a.accept_problems,
              "Write the model even when a check failed (verdicts other than ok, hinge-like, from landmarks; no convergence)");
  c->add_flag("--no-refine", a.no_refine, "Skip the global refinement of all joints together (each joint's own fit only)");
  c->add_flag("--refine-centres", a.refine_centres,
              "Let the refinement move functional centres too (default: it keeps the per-joint solution)");
  c->add_option("--refine-frames", a.refine_frames, "At most this many frames in the refinement")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000000));
  c->add_option("--refine-iterations", a.refine_iterations, "At most this many refinement iterations; reaching it is reported as not converged")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  c->add_option("--landmark", a.landmarks,
                "JOINT=SENSOR[,SENSOR...]: that joint's centre is the mean of these markers in the reference posture "
                "(e.g. knee epicondyles, malleoli) instead of the motion's (repeatable)");
  c->add_option("--hip-regression", a.hip_regressions,
                "JOINT=harrington|davis|bell: that hip's centre by a regression on the pelvic markers of the reference posture "
                "(Harrington 2007, Davis 1991, Bell 1990; repeatable)");
  c->add_option("--pelvis-landmarks", a.pelvis_landmarks, "LASI,RASI,PSIS[,PSIS]: the markers --hip-regression uses");
  c->add_option("--foot-landmarks", a.foot_landmarks,
                "FOOT=HEEL,TOE,LATERAL,MEDIAL: that foot's anatomical frame for the ankle angles, from the heel to the toe marker and "
                "across the lateral and medial markers (repeatable)");
  c->add_option("--leg-length-mm", a.leg_length_mm, "Leg length (ASIS to medial malleolus) for --hip-regression davis (and harrington's "
                                                    "leg-length equations), mm")
      ->check(Bounded(100.0, 2000.0, "mm"));
  c->add_option("--time-range", a.time_ranges,
                "T0:T1 (every file) or FILE=T0:T1 (FILE counts --data from 1): use only these seconds of the file (repeatable)");
  c->add_option("--hinge-tolerance", a.hinge_tolerance,
                "Weakest-direction ratio (how well the motion determines the centre's least determined direction, "
                "about half the RMS rotation about it, rad; see the calibration table) below which that direction is "
                "undetermined: one makes a joint hinge-like (its axis is used), three unmoved; between 0 and 1")
      ->capture_default_str();  // checked with the library's message, which names the flag (and Python shares)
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
  c->add_option("--name", a.name, "Name of the calibrated model (default: the output file's name, e.g. subject01 for -o subject01.yaml)");
  AddCalibrationOptions(c, a);
  c->callback([args] { RunCalibrate(*args, true); });
}

}  // namespace kinefit::cli
