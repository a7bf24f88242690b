// Reference motions (thesis 8.2): root pose and joint angles over time, built in or read
// from a .mot file, and their conversion to model States.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "kinefit/io/sto.h"
#include "kinefit/kinematics/state.h"

namespace kinefit {

// A motion as curves: one column per model coordinate, labelled with its name
// (CoordinateLabels: a ball joint's Bryant 1-2-3 angles are "<joint>_1/_2/_3"); angles in
// degrees in files, radians here; translations in metres.
struct MotionCurves {
  std::vector<std::string> labels;
  std::vector<double> time_s;
  Eigen::MatrixXd values;  // frames × labels; angles in radians
  std::vector<bool> is_angle;  // per label: radians (degrees in files) or metres
};

std::vector<std::string> BuiltinMotions();  // sit-down, walk, calib-hips, calib-knees, calib-ankles, calib-all

// Samples a built-in motion for `model` at `rate_hz` (first sample at t = 0). Built-in
// motions name the lower-limb model's joints; joints they do not name stay at zero.
// Throws InputError for an unknown name (listing the built-ins) or a bad rate.
MotionCurves SampleBuiltinMotion(const std::string& name, const Model& model, double rate_hz);

// A motion from a .mot/.sto file with the columns above, or with the model's clinical
// angles (kinematics/clinical_angles.h; truth.mot) (angles in degrees unless inDegrees=no). Missing joint columns are zero; unknown columns are an error naming them.
MotionCurves ReadMotion(const std::filesystem::path& path, const Model& model);
// `name`: a built-in motion or a .mot path; resampled to `rate_hz` when it is a file.
MotionCurves LoadMotion(const std::string& name, const Model& model, double rate_hz);

// Column labels for a model, in the order above.
std::vector<std::string> MotionLabels(const Model& model);

// Frame `f` as a State, and a State as a row of curves.
State StateFromCurves(const Model& model, const MotionCurves& curves, std::size_t frame);
Eigen::VectorXd CurvesRowFromState(const Model& model, const State& state);

// The curves as an OpenSim-compatible .mot table (degrees).
io::NumericTable ToMotTable(const MotionCurves& curves, const std::string& name);

}  // namespace kinefit
