// Pieces shared by the calibration sources and their tests; not part of the public API
// (calibration.h is).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "kinefit/kinematics/state.h"
#include "kinefit/model/model.h"
#include "kinefit/math/units.h"
#include "kinefit/motion/measurements.h"

namespace kinefit::calib {

// One exercise's samples re-ordered to the model's sensors; a model sensor the data do
// not hold has quality 0 in every frame.
struct ExerciseSamples {
  std::string name;
  std::vector<double> time_s;
  std::size_t num_sensors = 0;       // = model.sensors().size()
  std::vector<Sample> samples;       // frame-major, model sensor order
  std::size_t num_frames() const { return time_s.size(); }
  std::span<const Sample> frame(std::size_t f) const { return {samples.data() + f * num_sensors, num_sensors}; }
};

// `m` in the model's sensor order (MapSensors, motion/map_sensors.h: the rule tracking
// uses too). `unknown` receives data columns the model lacks; `matched` counts the others.
ExerciseSamples MapToModel(const Model& model, const Measurements& m, const std::string& name,
                           std::vector<std::string>* unknown, int* matched);

// How a segment's pose is measured.
enum class SourceKind {
  kNone,                     // nothing usable
  kOrientation,              // an orientation sensor only: rotation, no position
  kSensor,                   // a combined sensor
  kCluster,                  // a virtual combined sensor fitted to ≥ 3 markers (11.3)
  kOrientationPlusPosition,  // rotation of an orientation sensor, position of a marker
};

struct PoseSource {
  SourceKind kind = SourceKind::kNone;
  int sensor = -1;               // the combined or orientation sensor (model index)
  int position_sensor = -1;      // kOrientationPlusPosition: the marker
  std::vector<int> markers;      // kCluster: model sensor indices
  std::vector<Vec3> p_cluster;   // kCluster: the markers in the virtual sensor's frame
  bool HasPosition() const {
    return kind == SourceKind::kSensor || kind == SourceKind::kCluster || kind == SourceKind::kOrientationPlusPosition;
  }
  bool HasOrientation() const { return kind != SourceKind::kNone; }
};

std::string DescribeSource(const Model& model, const PoseSource& source);

// The source's world pose in one frame (model-ordered samples). Returns its quality
// (0: unavailable). For kOrientation only X->R is meaningful.
double CalcSourcePose(const PoseSource& source, std::span<const Sample> frame, Pose* X_world_source);

// Mean pose: positions averaged, rotation the nearest rotation to the mean matrix
// (chordal L2 mean; exact for equal rotations, accurate for the small spread of a
// static interval).
Pose AveragePoses(std::span<const Pose> poses);

// The posture from model-ordered samples (thesis 6.8); see EstimatePosture.
State EstimatePostureFromSamples(const Model& model, std::span<const Sample> frame);

// --- global refinement (refine.cc) ---

// The hinge rule (thesis 6.3) as a constraint of the refinement: in frame 0 (the
// reference posture) the centre of `joint` lies on the plane through the point of the
// line proximal–distal nearest it, normal to the measured axis; with one neighbour, on
// the plane through that neighbour.
struct HingeConstraint {
  int joint = -1;
  int proximal = -1, distal = -1;  // neighbouring joints, −1: none
  Vec3 axis_world = Vec3::UnitX(); // unit, from the data (reference posture)
};

// A centre the protocol fixed (landmarks, regression): in frame 0 (the reference
// posture) the centre of `joint` lies at x_world.
struct PointConstraint {
  int joint = -1;
  Vec3 x_world = Vec3::Zero();
};

// Called once per accepted iteration of the refinement (progress output).
struct RefineProgress {
  int iteration = 0, max_iterations = 0;
  double cost = 0.0;
};

struct RefineProblem {
  std::vector<std::vector<Sample>> frames;  // model-ordered samples per frame; frame 0 = reference posture
  std::vector<State> states;                // start postures, one per frame
  // Per joint: the directions (columns, parent segment frame) in which the joint's
  // position X_parent_jointP.p may move; 3 columns for a free centre, 2 for a hinge
  // (not along its axis, where the data say nothing), 0 for a fixed one.
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> joint_basis;
  std::vector<char> sensor_position_free;   // per sensor
  std::vector<char> sensor_rotation_free;   // per sensor
  double sigma_position_m = 1e-3;
  double sigma_orientation_rad = 0.5 * kRadPerDeg;
  std::vector<HingeConstraint> hinge_constraints;
  double hinge_sigma_m = 1e-4;
  std::vector<PointConstraint> point_constraints;
  double point_sigma_m = 1e-5;
  // A weak prior on every calibration parameter, towards its start value.
  double prior_sigma_position_m = 0.05;
  double prior_sigma_rotation_rad = 10.0 * kRadPerDeg;
  int max_iterations = 50;
  // Converged when no calibration parameter moves by more than this in an iteration (m or rad).
  double step_tolerance = 1e-5;
  std::function<void(const RefineProgress&)> progress;  // optional
};

struct RefineResult {
  Model model;
  std::vector<State> states;
  int iterations = 0;
  int parameters = 0;
  double cost_before = 0.0, cost_after = 0.0;
  std::string termination;
  bool converged = true;  // false: stopped at max_iterations or failed
  double last_step = 0.0;  // largest calibration-parameter change of the last iteration (m or rad)
};

// Levenberg–Marquardt over (calibration parameters, per-frame postures) with the
// arrow-shaped normal equations reduced to the calibration block by the Schur
// complement (each frame's posture couples only to itself and to the calibration).
RefineResult Refine(const Model& model, const RefineProblem& problem);

// The pieces of Refine, for its tests: the number of calibration parameters, one
// frame's whitened residuals and Jacobian [∂r/∂q (num_dof columns, the tangent of
// Integrate) | ∂r/∂θ], and the model moved by a calibration step θ.
int NumCalibrationParameters(const Model& model, const RefineProblem& problem);
double CalcFrameResiduals(const Model& model, const RefineProblem& problem, std::size_t frame, const State& state,
                          Eigen::MatrixXd* J, Eigen::VectorXd* r);
Model ApplyCalibrationStep(const Model& model, const RefineProblem& problem, const Eigen::VectorXd& delta);

// Postures only: the same solver with every calibration parameter fixed (the tracking
// error of a model on given frames).
std::vector<State> FitPostures(const Model& model, const std::vector<std::vector<Sample>>& frames,
                               std::vector<State> states, double sigma_position_m, double sigma_orientation_rad,
                               int max_iterations);

struct ResidualStats {
  double rms_position_m = 0.0;       // RMS distance over valid position samples
  double rms_orientation_rad = 0.0;  // RMS angle over valid orientation samples
  int positions = 0, orientations = 0;
};
ResidualStats CalcResidualStats(const Model& model, const std::vector<std::vector<Sample>>& frames,
                                const std::vector<State>& states);

}  // namespace kinefit::calib
