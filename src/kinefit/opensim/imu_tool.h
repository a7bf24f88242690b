// OpenSense's two tools on kinefit's solver (docs/imu.md):
//   IMUPlacer: each "<body>_imu" column of a calibration trial's first frame registers
//     that IMU on its body, with the model in its default pose, after turning the IMUs'
//     world into ground (sensor_to_opensim_rotations) and, with base_imu_label and
//     base_heading_axis, about the vertical so that the base IMU's heading axis points
//     along its body's X axis. The model is written with the IMU frames added.
//   IMUInverseKinematicsTool: every frame minimises OpenSim's objective
//     Σ_imus w_i θ_i², θ_i the angle between the model's and the measured IMU
//     orientation, over the coordinates the IMUs observe. Coordinates no IMU observes
//     (the pelvis translation, the arms without IMUs, …) are held at their defaults and
//     listed in the result: orientations alone cannot determine them.
//
// The LM solver's cost is Σ (θ_i/σ_i)² with σ_i = σ0/√w_i: OpenSim's objective over σ0².
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "kinefit/ik/lm_solver.h"
#include "kinefit/io/opensense.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/model/model.h"
#include "kinefit/motion/measurements.h"
#include "kinefit/opensim/ik_setup.h"
#include "kinefit/opensim/imu_frames.h"
#include "kinefit/opensim/osim_model.h"

namespace kinefit::opensim {

// OpenSense's sensor_to_opensim_rotations: space-fixed X-Y-Z angles (rad), R = Rz·Ry·Rx,
// taking vectors of the IMUs' world into OpenSim's ground.
Mat3 SensorToOpenSimRotation(const Vec3& xyz_rad);

// The root element of an OpenSim setup file ("InverseKinematicsTool",
// "IMUInverseKinematicsTool", "IMUPlacer", ...): what `kinefit ik --setup` dispatches on.
std::string SetupToolName(const std::filesystem::path& setup);

// ---- IMU placer -------------------------------------------------------------------------

struct ImuPlacerResult {
  std::vector<ImuPlacement> placements;  // one per calibration column with a body
  double heading_correction_rad = 0.0;   // about ground's up axis; 0 without a base IMU
  std::string placed_osim;               // the model file's text with the IMU frames
  std::vector<std::string> warnings;     // columns skipped (no body of that name)
};

// Registers the IMUs of `calibration`'s first frame on `model` (read from `osim_text`,
// named `model_file` in messages). Throws InputError for a base IMU the file lacks, or
// a base IMU label without an axis (or the reverse). No file access.
ImuPlacerResult PlaceImus(const ImuPlacerSetup& setup, const OsimModel& model, const std::string& osim_text,
                          const io::OrientationTable& calibration);

// The placer as OpenSense runs it: reads the setup, its model and calibration file.
// `output_model` receives the file name to write (the setup's output_model_file, else
// "calibrated_<model file name>").
ImuPlacerResult RunImuPlacer(const std::filesystem::path& setup, const ToolOverrides& overrides,
                             std::filesystem::path* output_model);

// ---- IMU inverse kinematics -------------------------------------------------------------

struct ImuIkProblem {
  OsimModel osim;
  Model model;                    // sensors: the IMUs in use (orientation); unobserved coordinates locked
  // What the solver moves: `model` without the segments below which no IMU sits (their
  // coordinates are held, so they cannot change the objective), and where its q entries
  // and joints are in `model`.
  Model solver_model;
  std::vector<int> full_q_index, full_joint;
  std::vector<double> imu_weight; // per model sensor (OrientationWeightSet; default 1)
  Measurements data;              // frames in the time range, R_ground_imu per model sensor
  std::vector<std::string> held;  // coordinates held at their default: no IMU observes them
  std::vector<std::string> warnings;
};

// `model` must carry the IMU frames (a placed model). Columns without a frame are skipped
// with a warning; an IMU weight of 0 drops it. Throws InputError (naming `orientations_file`)
// when no column is an IMU of the model or no frame lies in [t0, t1].
ImuIkProblem BuildImuIkProblem(OsimModel model, const io::OrientationTable& orientations, const Mat3& R_ground_imuworld,
                               const std::vector<OrientationWeight>& weights, double t0_s, double t1_s,
                               const std::string& orientations_file);

struct ImuIkResult {
  std::vector<State> states;           // per frame
  Eigen::MatrixXd orientation_error_rad;  // frames × IMUs: the angle between model and data
  std::vector<double> solve_us;        // per frame
  int not_converged = 0;
};

// The LM options of the tool: σ_i = σ0/√w_i per IMU, no prior, converged on the step
// (rad) alone, so that every frame reaches the optimum.
LmOptions ImuIkSolverOptions(const ImuIkProblem& problem, double step_tolerance);

// The first frame's solution from the default pose with the root turned about the
// vertical to each quarter turn (the walk may head anywhere in ground, and a start half
// a turn off is a saddle); `solver` (on problem.solver_model) is reset to it.
State ImuIkStart(const ImuIkProblem& problem, LmSolver& solver);
// A solver_model state as a state of problem.model (held coordinates at their defaults,
// couplers applied). No allocation.
void ToFullState(const ImuIkProblem& problem, const State& solved, State& full);

// Solves every frame, warm-started from the previous one, the first from ImuIkStart;
// states are of problem.model. `step_tolerance` (rad; 1e-8 rad = 5.7e-7°) is far
// tighter than OpenSim's accuracy 1e-5 and than any IMU's error.
ImuIkResult SolveImuIk(const ImuIkProblem& problem, double step_tolerance = 1e-8);

// The angle (rad) between each IMU's model and measured orientation at `state`, into
// `errors` (one per model sensor); `kd` is scratch for the problem's model. No allocation.
void OrientationErrors(const ImuIkProblem& problem, std::size_t frame, const State& state, KinematicsData& kd,
                       Eigen::Ref<Eigen::VectorXd> errors);

// Writes what OpenSim's IMU IK tool writes into `out_dir`: `motion_file` (the .mot), with
// `report_errors` <tool>_orientationErrors.sto (rad, one column per IMU), and summary.json
// (frames, IMUs, held coordinates, mean error, µs per frame). Returns the paths written.
struct ImuIkOutputs {
  std::string tool_name = "kinefit";
  std::filesystem::path motion_file = "ik.mot";
  bool report_errors = true;
};
std::vector<std::filesystem::path> WriteImuIkOutputs(const ImuIkProblem& problem, const ImuIkResult& result,
                                                     const ImuIkOutputs& outputs, const std::filesystem::path& out_dir);

// The whole tool, as OpenSense runs an IMUInverseKinematicsTool setup, into `out_dir`.
struct ImuIkRun {
  ImuIkProblem problem;
  ImuIkResult result;
  std::vector<std::filesystem::path> written;
};
ImuIkRun RunImuIkTool(const std::filesystem::path& setup, const ToolOverrides& overrides,
                      const std::filesystem::path& out_dir);

}  // namespace kinefit::opensim
