// `kinefit calibrate`'s arguments and runner, shared with `kinefit run` and `kinefit demo`
// (which calibrate before they track). Kept apart from commands.h so that the calibration
// CLI test can compile cmd_calibrate.cc on its own.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "kinefit/calibration/calibration.h"
#include "kinefit/calibration/settings.h"

namespace kinefit::cli {

// The calibration settings (reference posture, frame selection, ...) are the library's
// (calibration/settings.h).
struct CalibrateArgs : CalibrationSettings {
  std::string model = "lower-limb", sensors, map, out, json, name;
  // The paths printed as written: `run` writes into its staging directory and names the
  // final place. Empty: out, json.
  std::string out_shown, json_shown;
  std::vector<std::string> data;
  bool accept_problems = false;
};

void RegisterCalibrateCommand(CLI::App& app);
// Loads a.data (through a.map), calibrates a.model, writes a.out (and a.json when set);
// prints the notes and the per-joint table when `print`.
CalibrationResult RunCalibrate(const CalibrateArgs& a, bool print);
// The options that tune the calibration itself (reference posture, frame selection, ...).
void AddCalibrationOptions(CLI::App* command, CalibrateArgs& a);

}  // namespace kinefit::cli
