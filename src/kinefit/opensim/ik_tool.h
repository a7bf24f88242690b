// OpenSim's InverseKinematicsTool on kinefit's solver: a setup (or a model and a marker
// file) becomes OpenSim's objective, Σ_markers w_i |p_model − p_data|² + Σ_tasks
// w_j (q_j − q_j*)², locked coordinates held, couplers exact, clamped ranges as bounds,
// and every frame is solved to its optimum. kinefit's extras (robust loss, prior,
// re-initialisation) stay off, so the result is OpenSim's optimum.
//
// The LM solver's cost is Σ (r/σ)²: marker i gets σ_i = σ0/√w_i and coordinate task j a
// soft lock of weight √w_j/σ0, so its cost is OpenSim's objective divided by σ0².
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"
#include "kinefit/opensim/ik_setup.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::opensim {

// Command-line values that replace the setup's fields (empty: keep the setup's).
struct IkToolOverrides {
  std::filesystem::path model_file, marker_file;
  std::optional<std::array<double, 2>> time_range_s;
};

struct IkCoordinateTarget {
  int coordinate = -1;  // model coordinate
  double weight = 1.0, value = 0.0;  // OpenSim's weight; target in rad or m
};

// One trial's IK problem as OpenSim defines it.
struct IkProblem {
  OsimModel osim;
  Model model;                             // sensors: the markers in use; tasks as soft locks
  std::vector<double> marker_weight;       // per model sensor
  std::vector<IkCoordinateTarget> coordinate_targets;
  Measurements data;                       // frames in the time range, one column per model sensor
  std::vector<std::string> warnings;
};

// From a setup. Throws InputError naming the setup's element and line for a file that
// does not exist, and for tasks kinefit cannot honour (from_file, a coupled coordinate).
IkProblem BuildIkProblem(const IkSetup& setup, const IkToolOverrides& overrides);
// Without a setup: every model marker that has data, weight 1.
IkProblem BuildIkProblem(const std::filesystem::path& model_file, const std::filesystem::path& marker_file,
                         std::optional<std::array<double, 2>> time_range_s);

// OpenSim's objective at `state` for `frame` (m², with weights as written); `kd` is
// scratch for the problem's model. No allocation.
double OpenSimObjective(const IkProblem& problem, std::size_t frame, const State& state, KinematicsData& kd);

struct IkToolResult {
  std::vector<State> states;     // per frame
  std::vector<double> objective; // OpenSim's objective per frame
  std::vector<double> solve_us;  // per frame
  int not_converged = 0;         // frames that hit the iteration cap or failed
};

// Solves every frame, warm-started from the previous one (the first from the markers).
// `step_tolerance` (rad, m): OpenSim stops at `accuracy` 1e-5 on its objective; the
// default is far tighter, so kinefit's objective is at or below OpenSim's.
IkToolResult SolveIkProblem(const IkProblem& problem, double step_tolerance = 1e-9);

// Per frame × OpenSim coordinate (CoordinateSet order), SI units: what the .mot holds.
Eigen::MatrixXd OsimCoordinateValues(const IkProblem& problem, const IkToolResult& result);
// The same for any states of `model`, a model built from `osim` (the IMU tool's too).
Eigen::MatrixXd OsimCoordinateValues(const OsimModel& osim, const Model& model, const std::vector<State>& states);

// Writes what OpenSim's tool writes into `out_dir` (`motion_file`, plus
// <tool>_ik_marker_errors.sto and, when asked, <tool>_ik_model_marker_locations.sto),
// and summary.json. Returns the paths written.
struct IkToolOutputs {
  std::string tool_name = "kinefit";
  std::filesystem::path motion_file = "ik.mot";  // file name only
  bool report_errors = true, report_marker_locations = true;
};
std::vector<std::filesystem::path> WriteIkToolOutputs(const IkProblem& problem, const IkToolResult& result,
                                                      const IkToolOutputs& outputs, const std::filesystem::path& out_dir);

// The whole tool, as `opensim-cmd run-tool Setup_IK.xml` runs it, into `out_dir`: with a
// setup, its tasks, time range and file names (the overrides replace its fields);
// without one (`setup` empty), the overrides' model and marker file, every marker weight 1.
struct IkToolRun {
  IkProblem problem;
  IkToolResult result;
  std::vector<std::filesystem::path> written;
};
IkToolRun RunIkTool(const std::filesystem::path& setup, const IkToolOverrides& overrides, const std::filesystem::path& out_dir);

}  // namespace kinefit::opensim
