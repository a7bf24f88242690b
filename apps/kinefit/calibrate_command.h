// `kinefit calibrate`'s arguments and runner, shared with `kinefit run` and `kinefit demo`
// (which calibrate before they track). Kept apart from commands.h so that the calibration
// CLI test can compile cmd_calibrate.cc on its own.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "kinefit/calibration/calibration.h"

namespace kinefit::cli {

struct CalibrateArgs {
  std::string model = "lower-limb", sensors, map, out, json, name;
  // The paths printed as written: `run` writes into its staging directory and names the
  // final place. Empty: out, json.
  std::string out_shown, json_shown;
  std::vector<std::string> data;
  int reference_exercise = 1;  // 1-based on the command line
  double reference_at_s = NAN, reference_duration_s = 0.5;
  std::string frame_selection = "rotation", lateral_axis = "hip-line";
  double min_rotation_change_deg = 2.0, epsilon_k_mm = 2.0;
  bool keep_unmoved = false, no_refine = false, refine_centres = false, accept_problems = false;
  int refine_frames = 1000, refine_iterations = 100;
  std::vector<std::string> landmarks;  // JOINT=SENSOR[,SENSOR...]
  std::vector<std::string> hip_regressions;  // JOINT=harrington|davis|bell
  std::string pelvis_landmarks;              // LASI,RASI,PSIS[,PSIS]
  double leg_length_mm = 0.0;
  std::vector<std::string> time_ranges;      // T0:T1 (every file) or N=T0:T1 (file N, from 1)
  double hinge_tolerance = 0.02;       // CalibrationOptions::singular_ratio_tolerance
};

void RegisterCalibrateCommand(CLI::App& app);
// Loads a.data (through a.map), calibrates a.model, writes a.out (and a.json when set);
// prints the notes and the per-joint table when `print`.
CalibrationResult RunCalibrate(const CalibrateArgs& a, bool print);
// The options that tune the calibration itself (reference posture, frame selection, ...).
void AddCalibrationOptions(CLI::App* command, CalibrateArgs& a);

}  // namespace kinefit::cli
