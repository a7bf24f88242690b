// The interface every per-frame IK solver implements (the default least-squares solver,
// the thesis's penalty solver), so the tracker, the outputs and the diagnostics are the
// same for both and they can be compared frame by frame.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "kinefit/kinematics/state.h"
#include "kinefit/motion/measurements.h"

namespace kinefit {

// Why a frame's iteration stopped.
enum class Termination {
  kConverged,        // step or cost change below tolerance
  kMaxIterations,    // the iteration cap was hit (real-time mode: a bounded cost)
  kBudgetExceeded,   // the time budget ran out
  kStepTooSmall,     // damping could not find a better point (penalty: λ < λmin)
  kFailed,           // numerical failure (singular system, non-finite values)
};
std::string_view ToString(Termination t);

// One frame's targets: one sample per *model* sensor, in model order. A sample with
// quality 0 is absent this frame; quality in (0, 1] scales that sensor's weights.
struct FrameTargets {
  double time_s = 0.0;
  std::span<const Sample> samples;
  // Optional, per model lock: this frame's target (rad or m) in place of the lock's own
  // value, e.g. an OpenSim coordinate task whose value comes from a file. NaN or a
  // shorter span: the lock's own value.
  std::span<const double> lock_targets = {};
};

struct FrameReport {
  int iterations = 0;
  Termination termination = Termination::kConverged;
  double cost = 0.0;                   // the solver's objective at the solution
  double residual_rms_m = 0.0;         // RMS position error over present position sensors
  double max_position_error_m = 0.0;
  double max_orientation_error_rad = 0.0;
  double max_joint_gap_m = 0.0;        // 0 for joint-coordinate solvers
  double smallest_damping = 0.0;       // LM: largest μ used; penalty: smallest λ used
  double final_f_norm = 0.0;           // penalty: ‖f(y)‖ at the end; LM: ‖Jᵀr‖
  int num_downweighted = 0;            // sensors the robust loss down-weighted (see SensorRobustWeights)
};

class FrameSolver {
 public:
  virtual ~FrameSolver() = default;
  virtual std::string_view name() const = 0;

  // Solves one frame. On entry `state` holds the warm start (the previous frame's
  // solution or an initial posture); on exit the solution. `X_world_segment` (one per
  // segment) receives the segment poses the solver found: forward kinematics of `state`
  // for joint-coordinate solvers, the bodies' own poses for the penalty solver (whose
  // joints may gap). Must not allocate.
  virtual FrameReport Solve(const FrameTargets& targets, State& state, std::span<Pose> X_world_segment) = 0;

  // Called when the tracker re-initialises `state` from the sensors (e.g. after a failed
  // frame), so solvers with internal warm-start data can drop it.
  virtual void Reset(const State& state) { (void)state; }

  // After Solve: per model sensor, the factor (0, 1] by which a robust loss scaled its
  // weight in the last frame (1 = not down-weighted). Empty when the solver has none.
  virtual std::span<const double> SensorRobustWeights() const { return {}; }
};

}  // namespace kinefit
