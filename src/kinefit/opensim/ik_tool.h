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

#include <nlohmann/json.hpp>

#include "kinefit/ik/tracking.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"
#include "kinefit/opensim/ik_setup.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::opensim {

// Command-line values that replace the setup's fields (empty: keep the setup's).
struct IkCoordinateTarget {
  int coordinate = -1;  // model coordinate
  int lock = -1;        // the model lock (soft) that carries the task
  double weight = 1.0, value = 0.0;  // OpenSim's weight; target in rad or m
  std::vector<double> values;        // from_file: the target per frame; empty: `value`
  double Target(std::size_t frame) const { return values.empty() ? value : values[frame]; }
};

// One trial's IK problem as OpenSim defines it.
struct IkProblem {
  OsimModel osim;
  Model model;                             // sensors: the markers in use; tasks as soft locks
  std::vector<double> marker_weight;       // per model sensor
  std::vector<IkCoordinateTarget> coordinate_targets;
  Measurements data;                       // frames in the time range, one column per model sensor
  std::string marker_file;                 // where `data` came from
  std::vector<std::string> warnings;
};

// From a setup. Throws InputError naming the setup's element and line for a file that
// does not exist, and naming the coordinate file when a from_file task has no column.
IkProblem BuildIkProblem(const IkSetup& setup, const ToolOverrides& overrides);
// Without a setup: every model marker that has data, weight 1.
IkProblem BuildIkProblem(const std::filesystem::path& model_file, const std::filesystem::path& marker_file,
                         std::optional<std::array<double, 2>> time_range_s);

// OpenSim's objective at `state` for `frame` (m², with weights as written); `kd` is
// scratch for the problem's model. No allocation.
double OpenSimObjective(const IkProblem& problem, std::size_t frame, const State& state, KinematicsData& kd);

struct IkToolResult {
  std::vector<State> states;          // per frame
  std::vector<double> objective;      // OpenSim's objective per frame
  std::vector<double> solve_us;       // per frame
  std::vector<FrameReport> reports;   // per frame: iterations, termination, errors
  int not_converged = 0;              // frames that hit the iteration cap or failed
};

// How far each frame is solved. OpenSim's Assembler stops at its `accuracy` (1e-5 by
// default), which on the gait2354 walk leaves it 3.5e-9 m² or more above the optimum at
// every frame; kinefit stops when one more Gauss–Newton step would lower the objective by
// less than `objective_tolerance_m2`, or the step is below `step_tolerance` (rad, m). At
// 1e-10 m² the mean objective there is within 1.3e-12 m² of the optimum (bench/RESULTS.md:
// 4.6 iterations per frame; the step rule alone needs 9.3).
struct IkSolveOptions {
  double objective_tolerance_m2 = 1e-10;
  double step_tolerance = 1e-9;
  int max_iterations = 100;
};

// Solves every frame, warm-started from the previous one (the first from the markers).
IkToolResult SolveIkProblem(const IkProblem& problem, const IkSolveOptions& options = {});

// Per frame × OpenSim coordinate (CoordinateSet order), SI units: what the .mot holds.
Eigen::MatrixXd OsimCoordinateValues(const IkProblem& problem, const IkToolResult& result);
// The same for any states of `model`, a model built from `osim` (the IMU tool's too).
Eigen::MatrixXd OsimCoordinateValues(const OsimModel& osim, const Model& model, const std::vector<State>& states);

// The run as a kinefit tracking result (segment poses, marker errors, per-frame
// diagnostics), for kinefit's own outputs and report beside OpenSim's files.
TrackingResult ToTrackingResult(const IkProblem& problem, const IkToolResult& result);
// The tool's figures (objective, marker RMS, iterations, time), for summary.json.
nlohmann::json IkToolSummary(const IkProblem& problem, const IkToolResult& result);

// Writes what OpenSim's tool writes into `out_dir` (`motion_file`, plus
// <tool>_ik_marker_errors.sto and, when asked, <tool>_ik_model_marker_locations.sto).
// Returns the paths written.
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
IkToolRun RunIkTool(const std::filesystem::path& setup, const ToolOverrides& overrides, const std::filesystem::path& out_dir);

}  // namespace kinefit::opensim
