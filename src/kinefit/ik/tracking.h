// Tracking a whole trial: measurements → (mapping, resampling, gap filling) → initial
// posture from the sensors → one FrameSolver per frame, warm-started, with failure
// detection and re-initialisation → per-frame results and diagnostics. Never aborts a
// trial and never returns NaN: a frame that cannot be solved keeps the last good posture
// and is flagged.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "kinefit/ik/frame_solver.h"
#include "kinefit/ik/lm_solver.h"
#ifdef KINEFIT_HAS_PENALTY
#include "kinefit/ik/penalty_solver.h"
#endif

namespace kinefit {

enum class DropoutPolicy {
  kRemove,  // a missing sample drops out of that frame's cost (default)
  kHold,    // held at its last good value with weight factor hold_quality (the thesis's policy)
};

enum class SolverKind { kLevenbergMarquardt, kPenalty };

// Bound on the computation rate (the frames resampling may make: math/resample.h).
inline constexpr double kMaxRate_hz = 1e4;

struct TrackingOptions {
  SolverKind solver = SolverKind::kLevenbergMarquardt;
  LmOptions lm;                        // options of the default solver
#ifdef KINEFIT_HAS_PENALTY
  PenaltyOptions penalty;              // options of the thesis's penalty solver
#endif

  double rate_hz = 0.0;                // > 0: resample the measurements to this rate first
  DropoutPolicy dropout_policy = DropoutPolicy::kRemove;
  double hold_quality = 0.1;
  double max_gap_fill_s = 0.0;         // > 0: interpolate gaps up to this long before solving
  double gap_fill_quality = 0.5;       // weight factor of interpolated samples

  bool allow_underdetermined = false;  // run even if the observability check fails
  bool realtime = false;               // bounded iterations and a time budget per frame
  int realtime_max_iterations = 8;
  double realtime_budget_us = 1000.0;

  // Failure detection: re-initialise a frame from the sensors when its solve failed, its
  // largest position error exceeds this, or a joint turned faster than this.
  double reinit_error_m = 0.05;
  double reinit_joint_speed_deg_s = 2000.0;

  // Throws InputError naming the violated rule.
  void Validate() const;
};

struct FrameResult {
  double time_s = 0.0;
  FrameReport report;
  double solve_us = 0.0;
  bool met_budget = true;
  bool reinitialised = false;
  bool failed = false;           // could not be solved; the posture is the last good one
  bool poor = false;             // solved, but still misses the re-initialisation criterion: does not fit its data
  bool underdetermined = false;  // some segment lacked sensors (the prior held it)
  bool gap_filled = false;       // a sample of this frame was interpolated
};

struct TrackingResult {
  std::string solver;
  std::vector<double> time_s;
  std::vector<State> states;                    // per frame
  std::vector<std::vector<Pose>> X_world_segment;  // per frame, per segment
  std::vector<FrameResult> frames;
  // Per frame and model sensor: position error (m) and orientation error (rad); NaN-free:
  // -1 where the sensor had no sample or does not measure that quantity.
  Eigen::MatrixXd position_error_m, orientation_error_rad;
  std::vector<std::vector<bool>> downweighted;  // per frame, per sensor
  std::vector<std::string> warnings;
  // How many of the warnings doubt the whole result (up axis, a solve that never settles,
  // errors far above the sensors' noise; ik/checks.h): the CLI exits with status 4.
  int doubts = 0;
  double compute_s = 0.0;                       // wall time of the frame loop
  int failed_frames = 0, reinitialised_frames = 0, underdetermined_frames = 0, poor_frames = 0;
};

// The measured trial as seen by the model: one column per model sensor (quality 0 where
// the data have none), resampled and gap-filled as the options say. Throws InputError for
// data sensors the model does not know (with close matches) or kind mismatches.
Measurements PrepareMeasurements(const Model& model, const Measurements& data, const TrackingOptions& options,
                                 std::vector<std::string>* warnings, std::vector<bool>* gap_filled_frames);

// A posture computed directly from one frame's sensors (thesis 6.8, and the open problem
// of 10.1): the root from its sensors by a rigid fit, then segment by segment down the
// tree, each from its joint centre and its own sensors; segments without usable sensors
// keep the `fallback` rotation. Joints hold by construction.
State InitialPostureFromSensors(const Model& model, std::span<const Sample> samples, const State& fallback);

// The posture a trial starts from: InitialPostureFromSensors on the first frame, then
// assembled by the LM solver with the iteration cap lifted (a cold start, like Simbody's
// assemble before track). Allocates: once per trial, not per frame.
State AssembleInitialPosture(const Model& model, const TrackingOptions& options, const FrameTargets& first);

// Creates the solver named by options (LM; the penalty solver when it is built in).
std::unique_ptr<FrameSolver> MakeSolver(const Model& model, const TrackingOptions& options);

// Throws InputError before solving when the data cannot be tracked (units that do not
// match the model's size, an unobservable sensor set); see ik/checks.h.
TrackingResult Track(const Model& model, const Measurements& data, const TrackingOptions& options);

}  // namespace kinefit
