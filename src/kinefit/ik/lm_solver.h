// kinefit's default per-frame IK solver: weighted nonlinear least squares over the
// model's generalised coordinates (every joint type: docs/model-format.md), so joints hold
// exactly by construction, solved by Levenberg–Marquardt with an analytic Jacobian.
// Ball rotations are stepped on SO(3) (R ← R·exp(δ)); Bryant angles appear only where a
// lock or a range limit needs an angle.
//
//   cost = Σ_sensors ρ(‖W_p (p_pred − p_meas)‖², ‖W_o log(R_measᵀ R_pred)‖²)
//        + Σ_soft locks w² (value − target)² + Σ_ball limits w² (angle outside [lo, hi])²
//        + [frames with missing sensors] w_prior² ‖q ⊖ q_predicted‖²
// Hard locks and locked coordinates remove their DOF from the step and hold the value
// exactly; coupled coordinates follow their coupler exactly (chain rule in the step); a
// clamped scalar coordinate is a bound (active set: at its bound with the gradient pushing
// out, it is held for that iteration, and every step is projected into the range), so the
// result is the constrained optimum that OpenSim's IK defines, not a penalised one.
#pragma once

#include <Eigen/Core>
#include <Eigen/SVD>
#include <array>
#include <chrono>
#include <optional>
#include <vector>

#include "kinefit/ik/frame_solver.h"
#include "kinefit/ik/tree_step.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/units.h"

namespace kinefit {

enum class RobustLoss { kNone, kHuber, kCauchy };

struct JointLimit {
  int joint = -1;
  int axis = 0;             // 0..2, Bryant angle index
  double lower_rad = -kPi, upper_rad = kPi;
};

struct LmOptions {
  // Residual weights are 1/σ: the measurement noise you expect. Per sensor (model order);
  // empty = the defaults below for every sensor.
  std::vector<double> position_sigma_m;
  std::vector<double> orientation_sigma_rad;
  double default_position_sigma_m = 1e-3;
  double default_orientation_sigma_rad = 1.0 * kRadPerDeg;

  // Robust loss on each sensor's weighted residual norm (IRLS): a single wrong marker
  // cannot drag the posture. Scale in units of σ: residuals below it are not touched.
  RobustLoss robust_loss = RobustLoss::kNone;
  double robust_scale_sigmas = 10.0;
  std::vector<bool> robust_sensors;  // which sensors the loss applies to; empty = all

  // Soft locks: weight = sqrt(stiffness / reference_stiffness) / default_position_sigma_m,
  // so a lock's stiffness reads like the thesis's cGE against its cT (1e6).
  double lock_reference_stiffness = 1e6;

  std::vector<JointLimit> limits;
  double limit_sigma_rad = 0.1 * kRadPerDeg;  // how hard a limit pushes back

  // Constant-velocity prior, active in frames where a sensor is missing: keeps DOF that
  // lost their sensors moving plausibly instead of drifting. σ per unit of tangent (m,
  // rad): weak enough (1e-4 per rad² against ≈ 1e4 from the data) to leave every
  // observed DOF where the sensors put it, and the only term for an unobserved one.
  double prior_sigma = 100.0;
  bool prior_always = false;

  int max_iterations = 50;          // per frame
  // Converged when the accepted step's max |δ| is below step_tolerance (m, rad) or the
  // cost fell by less than cost_tolerance (relative). Gauss–Newton converges quadratically
  // on consistent data (error ≈ step² ≈ 1e-10 after the last step) and linearly with
  // factor ≈ 0.1 on noisy data (error ≈ 1e-6 rad, far below the noise's effect).
  double step_tolerance = 1e-5;
  double cost_tolerance = 1e-12;
  // Also converged when the step's predicted decrease of the cost (Σ (r/σ)², i.e. χ²) is
  // below predicted_tolerance and below 1e-3 of the cost: on noisy data the optimum is
  // then within √1e-3 ≈ 3 % of one standard deviation of the fit, statistically nothing;
  // on consistent data (cost → 0) the relative part never holds, so exactness stays with
  // step_tolerance. 0 disables it.
  double predicted_tolerance = 1e-3;
  bool extrapolate = true;          // warm start from the constant-velocity prediction
  double time_budget_us = 0.0;      // > 0: stop when exceeded (real-time mode)
  double initial_damping = 1e-6;    // μ: the step solves (JᵀJ + μ·diag(JᵀJ)) δ = −Jᵀr
  // Models with at least this many DOF (and no couplers) take the O(n) tree step
  // (ik/tree_step.h) instead of factorising JᵀJ: the same step, cheaper on long chains
  // (bench/RESULTS.md: the break-even). 0: always (tests).
  int tree_step_min_dof = 150;

  // Throws InputError naming the violated rule.
  void Validate(int num_sensors) const;
};

class LmSolver final : public FrameSolver {
 public:
  LmSolver(const Model& model, const LmOptions& options);
  std::string_view name() const override { return "lm"; }
  FrameReport Solve(const FrameTargets& targets, State& state, std::span<Pose> X_world_segment) override;
  void Reset(const State& state) override;
  std::span<const double> SensorRobustWeights() const override { return robust_weight_; }

  // The total cost at `state` for `targets` (same terms as Solve; for tests).
  double Cost(const FrameTargets& targets, const State& state);
  // Residual vector and dense Jacobian (rows × num_dof) at `state`, for finite-difference
  // tests of the analytic Jacobian. Allocates: not for the frame loop.
  void ResidualAndJacobian(const FrameTargets& targets, const State& state, Eigen::VectorXd& r, Eigen::MatrixXd& J);
  // The step's system at `state` as Solve's first iteration builds it, for finite-difference
  // tests: the allowed directions C (num_dof × m, tangent entries per reduced column), Cᵀ H C
  // and Cᵀ g (H = JᵀJ and g = Jᵀr of every term). Allocates: not for the frame loop.
  void StepSystem(const FrameTargets& targets, const State& state, Eigen::MatrixXd& C, Eigen::MatrixXd& H,
                  Eigen::VectorXd& g);

 private:
  struct ActiveLock {
    int joint, axis, coordinate;
    double target_rad, weight;
    bool hard, ball;  // ball: a Bryant angle of a rotation matrix; else a scalar coordinate
  };
  // A column of the reduced step basis: a combination of up to kMaxEntries tangent columns.
  static constexpr int kMaxEntries = 8;
  struct ReducedColumn {
    int n = 0;
    int block = 0;                       // tangent index of its joint's first column (tree order)
    std::array<int, kMaxEntries> index{};
    std::array<double, kMaxEntries> coef{};
  };
  // Evaluates the cost at `state`; with `jacobian`, also g = Jᵀr and H = JᵀJ (lower
  // triangle mirrored; full num_dof space) into the given buffers.
  double Evaluate(const FrameTargets& targets, const State& state, bool jacobian, Eigen::MatrixXd& H,
                  Eigen::VectorXd& g);
  // After forward kinematics: each tangent column's world axis and the point it turns
  // about (translation columns: the axis only), shared by every sensor's Jacobian.
  void PrepareColumns(const State& state);
  void SetUpFrame(const FrameTargets& targets);
  void ProjectHardLocks(State& state) const;
  void ClampAndHold(State& state) const;  // locked coordinates, clamped ranges, couplers
  // The allowed step directions at `state`: hard locks, locked coordinates and active
  // bounds drop columns, couplers add the dependent's column to the independent's. False
  // when the step is the full tangent (no constraint is active).
  bool BuildReducedColumns(const State& state);
  // The 3 rotation columns (tangent index `first`) of a ball or free joint, without the
  // directions that hard locks on its angles forbid; `block` is the joint's first column.
  void AddRotationColumns(const State& state, int joint, int block, int first);
  void ReducedSystem();
  bool SolveReduced(double mu, double dmax);
  bool TreeSolve(bool reduced, double mu, double dmax);  // the step by tree_ (reduced: over rcols_)
  void Predict();  // q_pred_ from the last two solutions

  const Model& model_;
  LmOptions options_;
  int n_;
  std::vector<double> w_pos_, w_rot_;          // 1/σ per sensor
  std::vector<double> robust_weight_;

  // Per-frame working data, allocated once.
  KinematicsData kd_;
  State trial_, prev_, prev2_, pred_;
  int solved_frames_ = 0;
  bool prior_active_ = false;
  std::vector<ActiveLock> active_locks_;
  bool has_hard_locks_ = false;
  bool has_constraints_ = false;               // hard locks, locked or coupled coordinates, clamped ranges
  std::vector<int> coordinate_col_;            // per coordinate: its tangent column (-1 derived)
  std::vector<char> col_held_;                 // per tangent column: locked or coupled (never a step)
  struct CouplerSlope {
    int coupler, argument, dependent_col;      // the coupler, which of its arguments, the dependent's column
  };
  std::vector<std::vector<CouplerSlope>> col_couplers_;  // per tangent column: the couplers it drives
  std::vector<int> bounded_;                   // clamped scalar coordinates
  std::vector<JointLimit> limits_;             // options' limits and the model's clamped ball angles
  std::vector<ReducedColumn> rcols_;
  int num_rcols_ = 0;
  std::vector<int> col_to_rlast_;              // per tangent column: the last reduced column using it
  std::vector<int> rparent_;                   // elimination tree of the reduced system (-1: none)
  bool reduced_is_tree_ = true;
  std::vector<int> col_dropped_;               // per tangent column: 1 when it is held this iteration
  Eigen::VectorXd prior_e_;
  Jacobian3 Jv_, Jw_;                          // for ResidualAndJacobian (tests)
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  std::vector<Vec6> col_twist_;                // per tangent column: (v at p_ref_, ω)
  std::vector<int> col_segment_, col_parent_;  // the segment a column moves; its parent column
  std::vector<Mat6> M_seg_;                    // per segment, then per subtree: Σ AᵀA
  std::vector<Vec6> f_seg_;                    // per segment, then per subtree: Σ Aᵀr
  Vec3 p_ref_ = Vec3::Zero();
  std::optional<TreeStep> tree_;               // set: the O(n) step, H_ holds only joint blocks
  Eigen::MatrixXd H_, Ht_, Hr_;                     // Ht_/gt_: at the trial point, swapped in on acceptance
  Eigen::VectorXd g_, gt_, gr_, delta_, xi_, Hdelta_;
};

}  // namespace kinefit
