// `kinefit calibrate`'s settings as its command line names them (1-based exercise
// numbers, millimetres, JOINT=SENSOR,... text), turned into CalibrationOptions, and the
// step from a generic model and raw lab measurements to what Calibrate() takes. One
// implementation for the CLI and the Python module: same options, same messages.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "kinefit/calibration/calibration.h"

namespace kinefit {

struct CalibrationSettings {
  int reference_exercise = 1;  // 1-based
  double reference_at_s = NAN, reference_duration_s = 0.5;
  std::string frame_selection = "rotation", lateral_axis = "hip-line";
  double min_rotation_change_deg = 2.0, epsilon_k_mm = 2.0;
  bool keep_unmoved = false, no_refine = false, refine_centres = false;
  int refine_frames = 1000, refine_iterations = 100;
  std::vector<std::string> landmarks;        // JOINT=SENSOR[,SENSOR...]
  std::vector<std::string> hip_regressions;  // JOINT=harrington|davis|bell
  std::string pelvis_landmarks;              // LASI,RASI,PSIS[,PSIS]
  std::vector<std::string> foot_landmarks;   // SEGMENT=HEEL,TOE,LATERAL,MEDIAL
  double leg_length_mm = 0.0;
  std::vector<std::string> time_ranges;      // T0:T1 (every exercise) or N=T0:T1 (exercise N, from 1)
  double hinge_tolerance = 0.02;             // CalibrationOptions::singular_ratio_tolerance
};

// The options for exercises named `exercise_names` (one per exercise). Throws InputError
// naming the option (--reference-exercise, --landmark, ...) and the expected form.
CalibrationOptions MakeCalibrationOptions(const CalibrationSettings& settings, const std::vector<std::string>& exercise_names);

// The exercises through the sensor map (built-in or file; empty: none), and the generic
// model given the map's sensors when it has none (their placements are what calibration
// determines). Throws InputError when neither the model nor a map names sensors.
struct CalibrationInputs {
  Model generic;
  std::vector<Measurements> exercises;
  std::vector<std::string> notes;
};
CalibrationInputs PrepareCalibrationInputs(Model generic, std::vector<Measurements> exercises, const std::string& map);

}  // namespace kinefit
