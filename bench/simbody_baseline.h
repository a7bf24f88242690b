// OpenSim's IK engine as a baseline for kinefit's solvers (issues 8, 11): the same kinefit
// Model built as a Simbody multibody tree and solved frame by frame with
// SimTK::Assembler (Markers + OrientationSensors goals, track() warm-started from the
// previous frame), the way OpenSim's InverseKinematicsSolver uses it.
//
// Only bench/ uses this; the kinefit libraries do not depend on Simbody. Simbody's
// headers stay out of this header (pimpl) so that callers compile without them, and it
// is C++17: Simbody 3.7's headers do not compile as C++20 (its index types' operator==
// become ambiguous with C++20's reversed comparisons), so simbody_baseline.cc is built
// as C++17.
#pragma once

#include <cmath>
#include <memory>
#include <vector>

#include "kinefit/kinematics/state.h"
#include "kinefit/motion/measurements.h"
#include "kinefit/math/units.h"

namespace kinefit::bench {

// The Assembler accuracy that matches kinefit's convergence: the loosest power of ten at
// which the Assembler's segment orientations stay within kinefit's step tolerance
// (1e-5 rad) of the optimum in every frame of the benchmark's four cases, as kinefit's
// do (measured by BM_SimbodyAccuracy in simbody_benchmark; bench/RESULTS.md).
constexpr double kMatchedAccuracy = 1e-9;

struct SimbodyBaselineOptions {
  // Assembler::setAccuracy: the optimiser's (LBFGS) convergence tolerance. OpenSim's
  // InverseKinematicsTool default is 1e-5.
  double accuracy = 1e-5;
  // The same σ as kinefit's LmOptions defaults, so that both minimise the same cost
  // Σ |Δp|²/σp² + Σ angle²/σo² (see simbody_baseline.cc for how the weights get there).
  double position_sigma_m = 1e-3;
  double orientation_sigma_rad = 1.0 * kRadPerDeg;
};

struct SimbodyFrameReport {
  int gradient_evaluations = 0;  // the optimiser's (LBFGS) gradient evaluations; the Assembler exposes no iteration count
  int goal_evaluations = 0;
  double goal = 0.0;             // the Assembler's weighted goal at the solution
};

class SimbodyBaseline {
 public:
  // Builds the multibody system: every joint (the root's included) as a mobilizer with
  // inboard frame X_parent_jointP and outboard X_child_jointC, each turned so that
  // Simbody's axes are the joint's: Weld, Pin (z), Slider (x), Universal (x, y), Gimbal
  // (x-y-z), Ball, Free; planar, custom and any spatial transform that is not exactly one
  // of these as FunctionBased with kinefit's functions. Locked coordinates are locked in
  // the Assembler, clamped ones restricted to their range. Throws std::runtime_error for a
  // model with couplers (not supported). Every position-measuring sensor is a Markers
  // station, each orientation-measuring one an
  // OrientationSensors sensor at X_segment_sensor (a combined sensor is both). Keeps a
  // reference to `model`, which must outlive it.
  SimbodyBaseline(const Model& model, const SimbodyBaselineOptions& options = {});
  ~SimbodyBaseline();
  SimbodyBaseline(SimbodyBaseline&&) noexcept;
  SimbodyBaseline& operator=(SimbodyBaseline&&) noexcept;

  // Sets the posture the next Solve starts from; that Solve then runs a full assemble()
  // (as OpenSim does for the first frame), later ones track().
  void Reset(const State& state);

  // One frame: one sample per model sensor (model order; quality 0 = missing, passed to
  // Simbody as NaN). Fills X_world_segment (one per segment) from the Assembler's
  // solution. Quality in (0, 1] does not scale the weights (all 1 in the benchmarks).
  SimbodyFrameReport Solve(double time_s, const std::vector<Sample>& samples, std::vector<Pose>& X_world_segment);

  // The last Solve's posture as kinefit coordinates: every independent coordinate and
  // ball/free rotation of `state` (sized for the model) is overwritten.
  void SolvedState(State& state) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kinefit::bench
