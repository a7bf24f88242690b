// The thesis's own IK solver (Möbius 2010, ch. 7; method.md §5): every body has its own
// world pose (maximal coordinates, 6 unknowns per body); ball joints, tracking components
// and joint restrictions are springs (7.1–7.4); a frame's posture is the static
// equilibrium f(y) = 0 of all forces and moments (7.5, 7.6, 7.14), found by damped Newton
// (7.15–7.18) from the previous frame's posture.
//
// Two modes on the same equations and the same equilibrium (docs/penalty-solver.md):
//  - faithful: the thesis as written — unknowns (x, φ) per segment origin, J Δy = f,
//    y ← y − λΔy with λ halved while ‖f‖ worsens (optionally the acceptance heuristic of
//    thesis 9.2), stop at ‖Δy‖ < εI, fail at λ < λmin.
//  - robust (default): fixes the causes the thesis names (7.8, 9.2). f = −∇U for the
//    springs' potential energy U, so steps are judged by U instead of ‖f‖ (which weighs
//    a joint gap cG/cT times more than a sensor error); the Newton matrix −J, symmetrised,
//    is damped Levenberg–Marquardt style with Marquardt's diagonal scaling until it is
//    positive definite and the step lowers U (a trust region instead of halving); every
//    body turns about its proximal joint (the root about its centre of stiffness) and a
//    step moves each child with its parent's joint, so a joint gap after a step is the
//    linearised one, never the second-order error of a large rotation (example 7.2).
//
// The Jacobian is block-tree sparse (6×6 blocks; off-diagonal blocks only for the two
// bodies of a joint); it is factorised by block elimination over the model tree, leaves
// first, without fill-in. Everything per frame is allocated in the constructor.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "kinefit/ik/frame_solver.h"
#include "kinefit/model/model.h"

namespace kinefit {

// A different cG for one joint (thesis 10.1 asks for stiffness per joint).
struct PenaltyJointStiffness {
  std::string joint;       // a model joint name
  double stiffness = 1e8;  // cG of this joint, N/m (7.1); > 0
};

// A different cT for one sensor, position and orientation separately (the remedy thesis
// 9.4 proposes for variant 2, where one cT for both lets orientation dominate).
struct PenaltySensorStiffness {
  std::string sensor;                 // a model sensor name
  std::optional<double> position;     // cT of its position, N/m (7.2); ≥ 0; empty: the global value
  std::optional<double> orientation;  // cT of its orientation, N·m/rad (7.3); ≥ 0; empty: the global value
};

struct PenaltyOptions {
  // --- algorithm ---
  bool faithful = false;              // true: thesis 7.6 as written; false: the robust mode above
  bool acceptance_heuristic = true;   // faithful only: the thesis 9.2 step test instead of (7.17), as in all of ch. 9

  // --- stiffnesses (thesis 9.2 values) ---
  double joint_stiffness = 1e8;          // cG, N/m, every ball joint (7.1)
  double position_stiffness = 1e6;       // cT, N/m, every position tracking component (7.2)
  double orientation_stiffness = 1e6;    // cT, N·m/rad, every orientation tracking component (7.3)
  std::optional<double> lock_stiffness;  // cGE, N·m, every soft lock (7.4); empty: each lock's own
                                         // JointLock::stiffness (model default 1e7)
  double hard_lock_stiffness = 1e8;      // cGE for LockMode::kHard locks: the penalty method has no hard constraints
  std::vector<PenaltyJointStiffness> joint_overrides;    // per joint cG
  std::vector<PenaltySensorStiffness> sensor_overrides;  // per sensor cT; a sample's quality scales it further

  // --- iteration ---
  double step_tolerance = 1e-9;  // εI (7.18). faithful: ‖Δy‖₂ in y's mixed m/rad; robust: the step's largest
                                 // displacement of a body point (m, rotations times the body's size)
  double min_damping = 1e-8;     // λmin: faithful fails (kStepTooSmall) when λ is halved below it; (0, 1)
  int max_newton_steps = 200;    // per frame; then kMaxIterations. ≥ 1
  double lm_initial_damping = 1e-12;  // robust: μ at the start of a frame, relative to the matrix diagonal; > 0
  double lm_max_damping = 1e10;      // robust: fail (kStepTooSmall) when μ must grow beyond it; > lm_initial_damping

  // Throws InputError naming the first violated rule ("PenaltyOptions.joint_stiffness must be ...").
  // Names in the overrides are checked against the model by the PenaltySolver constructor.
  void Validate() const;
};

class PenaltySolver final : public FrameSolver {
 public:
  // Keeps a copy of `model`. Throws InputError when options.Validate() fails or an
  // override names a joint or sensor the model does not have.
  PenaltySolver(const Model& model, const PenaltyOptions& options = {});
  ~PenaltySolver() override;
  PenaltySolver(PenaltySolver&&) noexcept;
  PenaltySolver& operator=(PenaltySolver&&) noexcept;

  std::string_view name() const override;  // "penalty" or "penalty-faithful"
  const PenaltyOptions& options() const;

  // Solves one frame from the solver's own warm start (the bodies' poses it found last,
  // joint gaps included). When `state` differs from the State it returned last (first
  // call, or the caller re-initialised it) it re-seeds from `state` as Reset() does.
  // On exit: `X_world_segment` (one per segment) = the bodies' own poses; `state` = root
  // pose and each joint's rotation between its two joint frames. The report's
  // `smallest_damping` is the smallest λ used (faithful) or the smallest 1/(1+μ) of an
  // accepted step (robust; 1 = an undamped Newton step); `iterations` counts linear
  // solves (Newton steps, rejected robust trials included); `cost` is U (J).
  // Throws InputError when targets.samples does not hold one sample per model sensor.
  FrameReport Solve(const FrameTargets& targets, State& state, std::span<Pose> X_world_segment) override;

  // Re-seeds the bodies from `state` by forward kinematics (all joints closed).
  void Reset(const State& state) override;

  // --- The thesis's quantities, for tests and diagnostics (these allocate). ---
  // Bodies are given by their segment poses; samples with quality 0 are absent.
  // f(y) (7.14): per body (model order) the total force and the total moment about its
  // segment origin, 6 per body.
  Eigen::VectorXd CalcForces(const FrameTargets& targets, std::span<const Pose> X_world_segment) const;
  // ∂f/∂y (7.16) with y = (x₁, φ₁, …, x_N, φ_N), x the segment origin and φ the rotation
  // vector of R_world_segment (see CoordinatesFromPoses), dense 6N × 6N.
  Eigen::MatrixXd CalcForceJacobian(const FrameTargets& targets, std::span<const Pose> X_world_segment) const;
  // The springs' potential energy U (J): f is −∂U/∂(x, ω) with ω a world-frame rotation.
  double CalcPotentialEnergy(const FrameTargets& targets, std::span<const Pose> X_world_segment) const;

  // y ↔ segment poses (φ = LogSO3(R), |φ| ≤ π).
  static Eigen::VectorXd CoordinatesFromPoses(std::span<const Pose> X_world_segment);
  static void PosesFromCoordinates(const Eigen::Ref<const Eigen::VectorXd>& y, std::span<Pose> X_world_segment);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kinefit
