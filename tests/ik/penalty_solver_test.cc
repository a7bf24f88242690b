// Tests of the thesis's penalty solver (issue 4): the equations (7.1–7.14) and their
// Jacobian, the thesis's own examples and results (example 7.2, table 9-1 case I), the
// cases where the method as written fails (thesis 9.2, 9.3 case IV), the robust mode on
// the same cases, and agreement with the default least-squares solver.
#include "kinefit/ik/penalty_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "kinefit/common/error.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/synth/synth.h"

#if __has_include("kinefit/ik/tracking.h")
#include "kinefit/ik/tracking.h"
#define KINEFIT_TEST_HAS_TRACKER 1
#endif
#if __has_include("kinefit/ik/lm_solver.h")
#include "kinefit/ik/lm_solver.h"
#define KINEFIT_TEST_HAS_LM 1
#endif

namespace kinefit {
namespace {

// --- Named tolerances --------------------------------------------------------------

// Table 9-1 case I: mean position error per sensor on consistent data.
constexpr double kTable91Error_m = 1e-6;
// Thesis 9.3: "< 10 Newton steps per frame" on consistent data.
constexpr int kThesisStepsPerFrame = 10;
// Consistent data are reachable exactly; the solution is exact up to the last Newton
// step (‖Δy‖ < εI = 1e-9, error ≈ step²) and rounding of metre-sized sums.
constexpr double kExactAngle_rad = 1e-9;
constexpr double kExactGap_m = 1e-12;
// Central differences with h = 1e-6 on forces of size cG·(gap) ≈ 1e8·1e-2: rounding
// ≈ 1e-16·1e8/h ≈ 1e-2 and truncation ≈ h²·cG ≈ 1e-4 against entries up to ≈ 2e8.
constexpr double kFiniteDiffStep = 1e-6;
constexpr double kFiniteDiffRelative = 1e-9;  // of the largest |J| entry (≈ 2e8 → 0.2)

// --- Helpers -------------------------------------------------------------------------

// One sample per model sensor (quality 0 where the data have none).
std::vector<Sample> FrameSamples(const Model& model, const Measurements& m, std::size_t frame) {
  std::vector<Sample> out(model.sensors().size());
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const int column = m.FindSensor(model.sensors()[s].name);
    if (column < 0) out[s].quality = 0.0;
    else out[s] = m.at(frame, column);
  }
  return out;
}

struct RunSummary {
  int frames = 0;            // frames solved
  int lost = 0;              // frames whose solve did not converge
  int first_lost = -1;       // the first such frame (where the thesis's program aborted)
  Termination first_lost_termination = Termination::kConverged;
  int first_lost_steps = 0;
  int max_steps = 0;
  double mean_steps = 0.0;
  double smallest_lambda = 1.0;
  double max_gap_m = 0.0;
  double max_sensor_mean_error_m = 0.0;  // table 9-1: mean over frames, worst sensor
  double mean_error_LFoot2_m = 0.0;
  double max_angle_error_rad = 0.0;      // against the motion the data were made from
  double total_energy = 0.0;             // Σ over frames of U at the solution (J)
};

enum class OnFailure { kContinue, kStop };

// The frame loop of thesis 7.7 from the exact initial posture (9.2): each frame starts
// from the previous one's solution.
RunSummary Track(const Model& model, const SynthResult& data, const PenaltyOptions& options,
                 OnFailure on_failure = OnFailure::kContinue) {
  PenaltySolver solver(model, options);
  State state = StateFromCurves(model, data.truth, 0);
  std::vector<Pose> X(model.segments().size());
  std::vector<double> sensor_error_sum(model.sensors().size(), 0.0);
  const int foot2 = model.FindSensor("LFoot2");
  RunSummary r;
  long steps = 0;
  for (std::size_t f = 0; f < data.measurements.num_frames(); ++f) {
    const std::vector<Sample> samples = FrameSamples(model, data.measurements, f);
    const FrameReport report = solver.Solve({data.measurements.time_s[f], samples}, state, X);
    ++r.frames;
    steps += report.iterations;
    r.max_steps = std::max(r.max_steps, report.iterations);
    r.smallest_lambda = std::min(r.smallest_lambda, report.smallest_damping);
    r.max_gap_m = std::max(r.max_gap_m, report.max_joint_gap_m);
    r.total_energy += report.cost;
    for (std::size_t s = 0; s < model.sensors().size(); ++s) {
      if (!samples[s].valid()) continue;
      const Sensor& sensor = model.sensors()[s];
      sensor_error_sum[s] += (samples[s].p_world - X[sensor.segment] * sensor.X_segment_sensor.p).norm();
    }
    const State truth = StateFromCurves(model, data.truth, f);
    for (std::size_t j = 0; j < model.joints().size(); ++j) {
      const double e = LogSO3(truth.R_jointP_jointC[j].transpose() * state.R_jointP_jointC[j]).norm();
      r.max_angle_error_rad = std::max(r.max_angle_error_rad, e);
    }
    if (report.termination != Termination::kConverged) {
      ++r.lost;
      if (r.first_lost < 0) {
        r.first_lost = static_cast<int>(f);
        r.first_lost_termination = report.termination;
        r.first_lost_steps = report.iterations;
      }
      if (on_failure == OnFailure::kStop) break;
    }
  }
  r.mean_steps = static_cast<double>(steps) / r.frames;
  for (double sum : sensor_error_sum) r.max_sensor_mean_error_m = std::max(r.max_sensor_mean_error_m, sum / r.frames);
  if (foot2 >= 0) r.mean_error_LFoot2_m = sensor_error_sum[foot2] / r.frames;
  return r;
}

std::ostream& operator<<(std::ostream& os, const RunSummary& r) {
  return os << "frames " << r.frames << ", lost " << r.lost << " (first " << r.first_lost << "), steps max "
            << r.max_steps << " mean " << r.mean_steps << ", smallest λ " << r.smallest_lambda << ", max gap "
            << r.max_gap_m << " m, worst sensor mean error " << r.max_sensor_mean_error_m << " m, first failure "
            << ToString(r.first_lost_termination) << " after " << r.first_lost_steps << " steps";
}

PenaltyOptions Faithful(bool heuristic = true) {
  PenaltyOptions o;
  o.faithful = true;
  o.acceptance_heuristic = heuristic;
  return o;
}

// The thesis's scenario (9.1–9.3): variant 1 markers, "sitting down", 50 Hz.
struct Variant1 {
  Model model = LoadModel("lower-limb", "v1-markers");
  MotionCurves motion = SampleBuiltinMotion("sit-down", model, 50.0);
  SynthResult Data(const SynthOptions& o = {}) const { return Synthesize(model, motion, o); }
};

// Case IV of table 9-1: LFoot2 moved 3 cm on the foot. The thesis does not say in which
// direction. Of the six axis directions, +3 (up, towards the ankle's height) is the one
// that hurts the faithful method (λ halved to 1/16; collapse without the heuristic); the
// others run through in ≤ 7 steps with λ ≥ 1/2 either way.
SynthOptions MisplacedFoot() {
  SynthOptions o;
  o.misplacements.push_back({"LFoot2", Vec3(0.0, 0.0, 0.03), Vec3::Zero()});
  return o;
}

// --- Example 7.2, the planar pendulum ----------------------------------------------------
//
// One body; its joint to the foundation at body point (−1, 0) (origin o), a sensor at
// (1, 0) pulled to t = (√2, −√2) with c1 = 1e2, joint stiffness c2 = 1e8, started at
// x0 = (1, 0), φ = 0 (joint closed). kinefit's one-body model has no foundation joint,
// so the joint is two position springs of c2/2 at (−1, 0, ±1) pulled to (0, 0, ±1): in the
// plane they act exactly as eq. 7.19's F^G and M^G (their out-of-plane parts cancel), and
// they also hold the rotation about the pendulum's axis, which a 3-D body with two
// collinear springs would leave free (J singular). With `frame_at_joint` the segment
// frame sits in the joint instead (the thesis's remedy at the end of 7.2).
struct Pendulum {
  static constexpr double kC1 = 1e2;
  Model model;
  std::vector<Sample> samples;
  double c2;
  bool frame_at_joint;

  explicit Pendulum(double c2_in = 1e8, bool at_joint = false, double target_angle_rad = -M_PI / 4)
      : c2(c2_in), frame_at_joint(at_joint) {
    const double shift = at_joint ? 1.0 : 0.0;
    ModelSpec spec;
    spec.name = "pendulum";
    spec.segments.push_back({"Pendulum", 2.0, {}});
    auto sensor = [](const char* name, const Vec3& p) {
      SensorSpec s;
      s.name = name;
      s.kind = "position";
      s.segment = "Pendulum";
      s.X_segment_sensor.p = p;
      return s;
    };
    spec.sensors = {sensor("Sensor", Vec3(1 + shift, 0, 0)), sensor("JointUp", Vec3(-1 + shift, 0, 1)),
                    sensor("JointDown", Vec3(-1 + shift, 0, -1))};
    model = BuildModel(spec);
    samples.resize(3);
    samples[0].p_world = 2.0 * Vec3(std::cos(target_angle_rad), std::sin(target_angle_rad), 0);  // (√2, −√2)
    samples[1].p_world = Vec3(0, 0, 1);
    samples[2].p_world = Vec3(0, 0, -1);
  }
  PenaltyOptions Options(PenaltyOptions o) const {
    o.position_stiffness = kC1;
    o.sensor_overrides = {{"JointUp", c2 / 2, {}}, {"JointDown", c2 / 2, {}}};
    return o;
  }
  // Solves from x0 = (1, 0), φ = 0 with at most `max_steps` Newton steps.
  FrameReport Solve(PenaltyOptions o, int max_steps, Pose* X_out = nullptr) const {
    o = Options(o);
    o.max_newton_steps = max_steps;
    PenaltySolver solver(model, o);
    State state = State::Reference(model);
    SetRootPose(model, {Mat3::Identity(), Vec3(frame_at_joint ? 0.0 : 1.0, 0, 0)}, state);
    std::vector<Pose> X(1);
    const FrameReport r = solver.Solve({0.0, samples}, state, X);
    if (X_out) *X_out = X[0];
    return r;
  }
};

TEST(ThesisExample72, PlainStepHalvingNeedsLambdaOfTheOrderC1OverC2) {
  // (7.17) alone: the full Newton step opens the joint by O(1) (‖f‖ ~ c2), and ‖f‖ only
  // falls once λ is so small that its linear decrease ≈ λ‖f₀‖ beats the joint's
  // quadratic term ≈ c2 λ²: λ ≈ c1/c2, the thesis's estimate.
  double lambda_by_c2[2];
  int k = 0;
  for (double c2 : {1e8, 1e10}) {
    const Pendulum p(c2);
    const FrameReport first = p.Solve(Faithful(false), 1);
    const double lambda = first.smallest_damping;
    EXPECT_GE(lambda * c2 / Pendulum::kC1, 1.0) << "c2 = " << c2;
    EXPECT_LE(lambda * c2 / Pendulum::kC1, 64.0) << "c2 = " << c2;  // measured: 15.3 (λ = 2⁻¹⁶ at c2 = 1e8)
    lambda_by_c2[k++] = lambda;
  }
  // λ scales like c1/c2: 100 times smaller for a 100 times stiffer joint (to within the
  // factor 2 of the halving).
  EXPECT_GE(lambda_by_c2[0] / lambda_by_c2[1], 50.0);
  EXPECT_LE(lambda_by_c2[0] / lambda_by_c2[1], 200.0);

  // "…benötigt sehr viele Schritte bis zur Lösung": every step is as short, so 20000
  // steps are not enough (measured: it converges after 71167 steps of λ = 2⁻¹⁶ each).
  const FrameReport capped = Pendulum().Solve(Faithful(false), 20000);
  EXPECT_EQ(capped.termination, Termination::kMaxIterations);
  EXPECT_GT(capped.max_position_error_m, 0.1);
}

TEST(ThesisExample72, HeuristicAcceptsALargeFirstStepAndConverges) {
  const Pendulum p;
  const FrameReport plain = p.Solve(Faithful(false), 1);
  const FrameReport first = p.Solve(Faithful(true), 1);
  // The full step itself (λ = 1) is rejected even by the heuristic: there
  // f(y¹)ᵀf(y⁰) = −1.9e9 < 0, so g = 0. λ = 1/4 is accepted (‖f‖ rises from 208 to 2.2e6,
  // g = 6.3e7): 2¹⁴ times the step plain halving takes.
  EXPECT_EQ(first.smallest_damping, 0.25);
  EXPECT_GE(first.smallest_damping / plain.smallest_damping, 1e4);
  const FrameReport full = p.Solve(Faithful(true), 1000);
  EXPECT_EQ(full.termination, Termination::kConverged);
  EXPECT_LE(full.iterations, 50);  // measured: 28
  EXPECT_LT(full.max_position_error_m, 1e-9);
}

TEST(ThesisExample72, SegmentFrameInTheJointTakesFullSteps) {
  // "Wird das Segmentkoordinatensystem im Gelenk positioniert, … tritt nicht auf."
  const Pendulum p(1e8, true);
  for (bool heuristic : {false, true}) {
    const FrameReport r = p.Solve(Faithful(heuristic), 1000);
    EXPECT_EQ(r.termination, Termination::kConverged);
    EXPECT_EQ(r.smallest_damping, 1.0);
    EXPECT_LE(r.iterations, 6);  // measured: 5
    EXPECT_LT(r.max_position_error_m, 1e-9);
  }
}

TEST(ThesisExample72, RobustModeTurnsAboutTheJointAndConverges) {
  // The robust mode turns the body about its centre of stiffness, i.e. the joint: the
  // thesis's remedy without moving the user's segment frame.
  const FrameReport r = Pendulum().Solve({}, 1000);
  EXPECT_EQ(r.termination, Termination::kConverged);
  EXPECT_GT(r.smallest_damping, 1.0 - 1e-9);  // every step an (almost) undamped Newton step: μ ≤ 1e-12
  EXPECT_LE(r.iterations, 6);          // measured: 5
  EXPECT_LT(r.max_position_error_m, 1e-9);
}

TEST(ThesisExample72, NewtonOnFCanConvergeToTheUnstableEquilibrium) {
  // Thesis 7.8: the static equilibrium is not unique. With the target 135° away, Newton
  // on f = 0 (frame in the joint, full steps) lands on the equilibrium with the pendulum
  // pointing away from the target — f = 0 at a maximum of U, the sensor 4 m (the
  // pendulum's length 2 + distance 2) from its target; the kind of "Umklappen" the thesis
  // saw in the foot. The robust mode only accepts steps that lower U and finds the minimum.
  const Pendulum p(1e8, true, -3 * M_PI / 4);
  const FrameReport faithful = p.Solve(Faithful(true), 1000);
  EXPECT_EQ(faithful.termination, Termination::kConverged);
  EXPECT_NEAR(faithful.max_position_error_m, 4.0, 1e-4);  // the joint gives by ≈ 4·c1/c2
  const FrameReport robust = p.Solve({}, 1000);
  EXPECT_EQ(robust.termination, Termination::kConverged);
  EXPECT_LT(robust.max_position_error_m, 1e-9);
}

// --- The equations and their Jacobian ---------------------------------------------------

// A model that exercises every term: combined sensors (positions and orientations, turned
// on their segments), joint frames off the segment origins and turned, two locks (one
// with a prescribed angle).
Model RichModel() {
  ModelSpec spec = ToSpec(LoadModel("lower-limb", "v2-combined"));
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    spec.joints[j].X_child_jointC.p = Vec3(0.01, -0.02, 0.05 + 0.01 * j);
    spec.joints[j].X_child_jointC.R = ExpSO3(Vec3(0.1, -0.2, 0.05 * j));
    spec.joints[j].X_parent_jointP.R = ExpSO3(Vec3(-0.05 * j, 0.1, 0.2));
  }
  LockSpec knee;
  knee.joint = "LKnee";
  knee.axis = 3;
  LockSpec ankle;
  ankle.joint = "RAnkle";
  ankle.axis = 1;
  ankle.stiffness = 3e6;
  ankle.angle_rad = 0.2;
  spec.locks = {knee, ankle};
  return BuildModel(spec);
}

// Bodies moved off a consistent posture so that every joint gaps and every spring pulls.
std::vector<Pose> PerturbedBodies(const Model& model, const State& state, uint32_t seed) {
  KinematicsData kd(model);
  CalcForwardKinematics(model, state, kd);
  std::vector<Pose> X = kd.X_world_segment;
  uint32_t x = seed;
  auto u = [&x] {  // a small deterministic LCG in [−1, 1]
    x = 1664525u * x + 1013904223u;
    return 2.0 * (x >> 8) / double(1u << 24) - 1.0;
  };
  for (Pose& p : X) {
    p.p += 0.02 * Vec3(u(), u(), u());
    p.R = ExpSO3(0.2 * Vec3(u(), u(), u())) * p.R;
  }
  return X;
}

TEST(PenaltySolver, ForceJacobianMatchesCentralDifferences) {
  const Model model = RichModel();
  SynthOptions so;
  so.noise_position_m = 0.01;
  so.noise_orientation_rad = 0.1;
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 10.0), so);
  const PenaltySolver solver(model, {});
  for (std::size_t frame : {0, 30}) {
    const auto samples = FrameSamples(model, data.measurements, frame);
    const FrameTargets targets{data.measurements.time_s[frame], samples};
    const std::vector<Pose> X = PerturbedBodies(model, StateFromCurves(model, data.truth, frame), 7 + frame);
    const Eigen::MatrixXd J = solver.CalcForceJacobian(targets, X);
    const Eigen::VectorXd y = PenaltySolver::CoordinatesFromPoses(X);
    std::vector<Pose> Xp(X.size()), Xm(X.size());
    Eigen::MatrixXd fd(J.rows(), J.cols());
    for (Eigen::Index k = 0; k < y.size(); ++k) {
      Eigen::VectorXd yp = y, ym = y;
      yp[k] += kFiniteDiffStep;
      ym[k] -= kFiniteDiffStep;
      PenaltySolver::PosesFromCoordinates(yp, Xp);
      PenaltySolver::PosesFromCoordinates(ym, Xm);
      fd.col(k) = (solver.CalcForces(targets, Xp) - solver.CalcForces(targets, Xm)) / (2 * kFiniteDiffStep);
    }
    const double scale = J.cwiseAbs().maxCoeff();
    EXPECT_LT((fd - J).cwiseAbs().maxCoeff(), kFiniteDiffRelative * scale) << "frame " << frame;
    // Off-diagonal 6×6 blocks only for bodies that share a joint (thesis 7.8).
    for (std::size_t a = 0; a < model.segments().size(); ++a) {
      for (std::size_t b = 0; b < model.segments().size(); ++b) {
        auto parent = [&](std::size_t k) {
          const int j = model.segments()[k].parent_joint;
          return j < 0 ? -1 : model.joints()[j].parent;
        };
        const bool joined = a == b || parent(a) == int(b) || parent(b) == int(a);
        const double block_max = J.block(6 * a, 6 * b, 6, 6).cwiseAbs().maxCoeff();
        if (!joined) {
          EXPECT_EQ(block_max, 0.0) << a << "," << b;
        }
      }
    }
  }
}

TEST(PenaltySolver, ForcesAreMinusTheGradientOfThePotential) {
  // f = −∂U/∂(x, ω) (U = Σ ½c·spring²): the robust mode's merit function U and the
  // thesis's f describe the same equilibrium. With φ coordinates, ∂U/∂φ = −J_l(φ)ᵀ M.
  const Model model = RichModel();
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 10.0), {});
  const PenaltySolver solver(model, {});
  const auto samples = FrameSamples(model, data.measurements, 20);
  const FrameTargets targets{data.measurements.time_s[20], samples};
  const std::vector<Pose> X = PerturbedBodies(model, StateFromCurves(model, data.truth, 20), 3);
  const Eigen::VectorXd f = solver.CalcForces(targets, X);
  const Eigen::VectorXd y = PenaltySolver::CoordinatesFromPoses(X);
  std::vector<Pose> Xp(X.size()), Xm(X.size());
  for (std::size_t b = 0; b < X.size(); ++b) {
    Vec3 dU_dx, dU_dphi;
    for (int k = 0; k < 6; ++k) {
      Eigen::VectorXd yp = y, ym = y;
      yp[6 * b + k] += kFiniteDiffStep;
      ym[6 * b + k] -= kFiniteDiffStep;
      PenaltySolver::PosesFromCoordinates(yp, Xp);
      PenaltySolver::PosesFromCoordinates(ym, Xm);
      const double d = (solver.CalcPotentialEnergy(targets, Xp) - solver.CalcPotentialEnergy(targets, Xm)) /
                       (2 * kFiniteDiffStep);
      (k < 3 ? dU_dx : dU_dphi)[k % 3] = d;
    }
    const Vec3 F = f.segment<3>(6 * b), M = f.segment<3>(6 * b + 3);
    const Mat3 J_left = RightJacobianSO3(-y.segment<3>(6 * b + 3));
    const double scale = f.cwiseAbs().maxCoeff();
    EXPECT_LT((dU_dx + F).norm(), kFiniteDiffRelative * 1e2 * scale) << "body " << b;
    EXPECT_LT((dU_dphi + J_left.transpose() * M).norm(), kFiniteDiffRelative * 1e2 * scale) << "body " << b;
  }
}

TEST(PenaltySolver, ConsistentPostureIsAnEquilibrium) {
  // At forward kinematics of the posture the data were made from, every spring is
  // relaxed: f = 0 (7.12, 7.13) and U = 0.
  const Model model = LoadModel("lower-limb", "v2-combined");
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 10.0), {});
  const PenaltySolver solver(model, {});
  const auto samples = FrameSamples(model, data.measurements, 25);
  const FrameTargets targets{data.measurements.time_s[25], samples};
  KinematicsData kd(model);
  CalcForwardKinematics(model, StateFromCurves(model, data.truth, 25), kd);
  EXPECT_LT(solver.CalcForces(targets, kd.X_world_segment).cwiseAbs().maxCoeff(), 1e-6);  // N, N·m: cT·1e-12
  EXPECT_LT(solver.CalcPotentialEnergy(targets, kd.X_world_segment), 1e-18);
}

TEST(PenaltySolver, LockHoldsItsPrescribedAngle) {
  // A lock of LKnee's axis 1 at −0.5 rad (7.4 with the parent's axes turned by the
  // prescribed angle): relaxed at −0.5, and at −0.4 a moment on the shank that turns it
  // back (negative about the axis), the opposite on the thigh.
  LockSpec lock;
  lock.joint = "LKnee";
  lock.axis = 1;
  lock.angle_rad = -0.5;
  const Model model = WithLocks(LoadModel("lower-limb", "v1-markers"), {lock});
  const PenaltySolver solver(model, {});
  const int knee = model.FindJoint("LKnee");
  const int shank = model.joints()[knee].child, thigh = model.joints()[knee].parent;
  for (double angle : {-0.5, -0.4}) {
    State state = State::Reference(model);
    state.R_jointP_jointC[knee] = AxisRotation(0, angle);
    KinematicsData kd(model);
    CalcForwardKinematics(model, state, kd);
    std::vector<Sample> samples(model.sensors().size());  // sensors where the bodies are: relaxed
    for (std::size_t s = 0; s < samples.size(); ++s) samples[s].p_world = SensorPose(model, kd, s).p;
    const Eigen::VectorXd f = solver.CalcForces({0.0, samples}, kd.X_world_segment);
    const Vec3 axis_world = kd.X_world_segment[thigh].R * model.joints()[knee].X_parent_jointP.R.col(0);
    const double moment = f.segment<3>(6 * shank + 3).dot(axis_world);
    if (angle == -0.5) {
      EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-6);
    } else {
      EXPECT_LT(moment, -1e5);  // ≈ −cGE sin(0.1) cos(0.1) = −9.9e5 N·m
      EXPECT_NEAR(f.segment<3>(6 * thigh + 3).dot(axis_world), -moment, 1e-6 * std::abs(moment));
    }
  }
}

TEST(PenaltySolver, FramesOffTheJointsAndCombinedSensors) {
  // Segment frames away from the joints and turned, combined sensors (thesis 9.4): both
  // modes fit consistent data exactly; the robust mode turns each body about its joint.
  ModelSpec spec = ToSpec(RichModel());
  spec.locks.clear();
  const Model model = BuildModel(spec);
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), {});
  for (bool faithful : {true, false}) {
    PenaltyOptions o;
    o.faithful = faithful;
    const RunSummary r = Track(model, data, o);
    SCOPED_TRACE(faithful ? "faithful" : "robust");
    EXPECT_EQ(r.lost, 0) << r;
    EXPECT_LT(r.max_steps, kThesisStepsPerFrame) << r;
    EXPECT_LT(r.max_angle_error_rad, kExactAngle_rad) << r;
    EXPECT_LT(r.max_sensor_mean_error_m, kTable91Error_m) << r;
  }
}

// --- Table 9-1 case I and the failing cases --------------------------------------------

TEST(ThesisVariant1, ConsistentDataEveryFrameConvergesInFewerThanTenSteps) {
  const Variant1 v;
  const SynthResult data = v.Data();
  for (bool faithful : {true, false}) {
    PenaltyOptions o;
    o.faithful = faithful;
    const RunSummary r = Track(v.model, data, o);
    SCOPED_TRACE(faithful ? "faithful" : "robust");
    EXPECT_EQ(r.frames, 301) << r;
    EXPECT_EQ(r.lost, 0) << r;
    EXPECT_LT(r.max_steps, kThesisStepsPerFrame) << r;  // measured: 5 (faithful), 4 (robust)
    EXPECT_LT(r.max_sensor_mean_error_m, kTable91Error_m) << r;  // measured: 6e-17, 3e-16
    EXPECT_LT(r.max_angle_error_rad, kExactAngle_rad) << r;
    EXPECT_LT(r.max_gap_m, kExactGap_m) << r;
  }
}

TEST(ThesisVariant1, NoisyDataConverge) {
  const Variant1 v;
  SynthOptions so;
  so.noise_position_m = 1e-3;
  const SynthResult data = v.Data(so);
  for (bool faithful : {true, false}) {
    PenaltyOptions o;
    o.faithful = faithful;
    const RunSummary r = Track(v.model, data, o);
    SCOPED_TRACE(faithful ? "faithful" : "robust");
    EXPECT_EQ(r.lost, 0) << r;
    EXPECT_LE(r.max_steps, kThesisStepsPerFrame) << r;  // measured: 6 (faithful), 5 (robust)
    // cG/cT = 100: the joints give by ≈ cT/cG times the sensor residual forces.
    EXPECT_LT(r.max_gap_m, 1e-4) << r;                  // measured: 4.0e-5 m
  }
}

TEST(ThesisVariant1, FaithfulMisplacedFootRunsThroughWithTheHeuristic) {
  // Case IV with the thesis's settings (heuristic on, cG/cT = 100, 50 Hz). The thesis lost
  // it at 50 Hz ("Umklappen des Fußes"); with kinefit's synthetic sit-down motion it runs
  // through, but the step is halved down to λ = 1/16 (measured) where the consistent run
  // never halves. Mean error of the misplaced sensor 2.2 mm (thesis: 12 mm).
  const Variant1 v;
  const RunSummary r = Track(v.model, v.Data(MisplacedFoot()), Faithful(true));
  EXPECT_EQ(r.lost, 0) << r;
  EXPECT_LE(r.smallest_lambda, 1.0 / 16) << r;
  EXPECT_LE(r.max_steps, kThesisStepsPerFrame) << r;  // measured: 9
  EXPECT_GT(r.mean_error_LFoot2_m, 1e-3) << r;       // the data cannot be matched: measured 2.2 mm
  EXPECT_LT(r.mean_error_LFoot2_m, 3e-2) << r;
}

TEST(ThesisVariant1, FaithfulPlainHalvingCollapsesOnMisplacedFoot) {
  // The same case judged by (7.17) alone: λ collapses below λmin already in the first
  // frame, which must move from the exact posture to the misfit equilibrium — the
  // thesis's program would abort here. (Continuing from the failed iterate, 63 of 301
  // frames are lost; see docs/penalty-solver.md.)
  const Variant1 v;
  const RunSummary r = Track(v.model, v.Data(MisplacedFoot()), Faithful(false), OnFailure::kStop);
  EXPECT_EQ(r.first_lost, 0) << r;
  EXPECT_LT(r.smallest_lambda, Faithful().min_damping) << r;
}

TEST(ThesisVariant1, FaithfulPoorStiffnessRatio) {
  // cG/cT = 1e6 (cT = 1e2), consistent data. Heuristic: runs through but needs up to
  // 145 steps and λ down to 2⁻⁹ (measured; thesis 9.2: "Ähnliches gilt, wenn die
  // Steifigkeit der Tracking-Komponenten zu gering … gewählt wird"). Plain halving: every
  // step so short that frame 63 exhausts the 200-step cap (abort; continuing from the
  // failed iterate, 238 of 301 frames are lost, λ then falls below λmin too).
  const Variant1 v;
  const SynthResult data = v.Data();
  PenaltyOptions heuristic = Faithful(true);
  heuristic.position_stiffness = 1e2;
  const RunSummary h = Track(v.model, data, heuristic);
  EXPECT_EQ(h.lost, 0) << h;
  EXPECT_GT(h.max_steps, 50) << h;
  EXPECT_LT(h.smallest_lambda, 1e-2) << h;

  PenaltyOptions plain = heuristic;
  plain.acceptance_heuristic = false;
  const RunSummary p = Track(v.model, data, plain, OnFailure::kStop);
  EXPECT_GE(p.first_lost, 30) << p;
  EXPECT_LE(p.first_lost, 100) << p;
  EXPECT_EQ(p.first_lost_termination, Termination::kMaxIterations) << p;
  EXPECT_GT(p.mean_steps, 50) << p;  // measured: 97 over frames 0–63 (5 at cG/cT = 100)
}

TEST(ThesisVariant1, FaithfulPoorRatioAndMisplacedFootDiverges) {
  // Both at once, heuristic on: the heuristic accepts steps that raise ‖f‖ and the
  // bodies fly apart from the first frame on (measured: joint gaps of metres).
  const Variant1 v;
  PenaltyOptions o = Faithful(true);
  o.position_stiffness = 1e2;
  const RunSummary r = Track(v.model, v.Data(MisplacedFoot()), o, OnFailure::kStop);
  EXPECT_EQ(r.first_lost, 0) << r;
  EXPECT_GT(r.max_gap_m, 0.1) << r;
}

TEST(ThesisVariant1, RobustModeRunsThroughEveryFailingCase) {
  // The default mode on the cases above, at 50 Hz, without losing a frame.
  const Variant1 v;
  const SynthResult consistent = v.Data();
  const SynthResult misplaced = v.Data(MisplacedFoot());
  struct Case {
    const char* name;
    const SynthResult* data;
    double position_stiffness;
    int max_steps;  // measured + margin
  };
  for (const Case& c : {Case{"misplaced foot", &misplaced, 1e6, 12}, Case{"cG/cT = 1e6", &consistent, 1e2, 6},
                        Case{"both", &misplaced, 1e2, 12}, Case{"cG/cT = 1e7", &consistent, 1e1, 6}}) {
    PenaltyOptions o;
    o.position_stiffness = c.position_stiffness;
    const RunSummary r = Track(v.model, *c.data, o);
    SCOPED_TRACE(c.name);
    EXPECT_EQ(r.lost, 0) << r;
    EXPECT_LE(r.max_steps, c.max_steps) << r;
    EXPECT_LE(r.mean_steps, 4.0) << r;  // measured: 3.4–3.5
    EXPECT_GT(r.smallest_lambda, 0.5) << r;  // damping barely ever needed
    if (c.data == &consistent) {
      EXPECT_LT(r.max_sensor_mean_error_m, kTable91Error_m) << r;
    } else {
      EXPECT_LT(r.max_gap_m, 1e-4) << r;
    }
  }
}

TEST(ThesisVariant1, MissingShankSensorsCompensatedByAKneeLock) {
  // Thesis 9.3 "Kompensation fehlender Sensoren": both LLowerLeg sensors removed leaves
  // the shank's spin about its long axis free. Without a restriction J is singular
  // (thesis 7.8) and the faithful method fails every frame. Locking the knee's axis 3
  // (cGE = 1e7) determines the spin. (The thesis locked axes 2 and 3 because its motion
  // had no knee rotation about them; kinefit's turns the knee by up to 3° about axis 2
  // and 6.5° about axis 3, so a lock of axis 2 would fight the data.)
  Variant1 v;
  SynthOptions so;
  so.without = {"LLowerLeg1", "LLowerLeg2"};
  const SynthResult data = v.Data(so);
  const RunSummary unlocked = Track(v.model, data, Faithful(), OnFailure::kStop);
  EXPECT_EQ(unlocked.first_lost, 0) << unlocked;
  EXPECT_EQ(unlocked.first_lost_termination, Termination::kFailed) << unlocked;

  LockSpec spin;
  spin.joint = "LKnee";
  spin.axis = 3;
  const Model locked = WithLocks(v.model, {spin});
  // Robust: every frame at 50 Hz; the lock can be met exactly (the shank's spin is free),
  // so all markers fit (U ≈ 0); the knee and ankle angles differ from the truth by the
  // knee spin the lock takes away (measured: 5.2°, 5.0°), every other joint is exact.
  const RunSummary robust = Track(locked, data, {});
  EXPECT_EQ(robust.lost, 0) << robust;
  EXPECT_LE(robust.max_steps, 15) << robust;  // measured: 12
  EXPECT_LT(robust.max_sensor_mean_error_m, kTable91Error_m) << robust;
  EXPECT_LT(robust.total_energy, 1e-12) << robust;
  EXPECT_LT(robust.max_angle_error_rad, 6.5 * kRadPerDeg) << robust;
  // Faithful: converges every frame too, but in some frames to a different equilibrium
  // that does not meet the lock, with U > 0 (measured: Σ U = 33 J, left hip off by 0.5°,
  // ankle by 12.5°): Newton on f = 0 does not tell minima from other equilibria.
  const RunSummary faithful = Track(locked, data, Faithful());
  EXPECT_EQ(faithful.lost, 0) << faithful;
  EXPECT_GT(faithful.total_energy, 1.0) << faithful;
}

// --- Warm start, Reset, state output -------------------------------------------------------

TEST(PenaltySolver, StateHoldsJointRotationsBetweenJointFrames) {
  const Variant1 v;
  SynthOptions so;
  so.noise_position_m = 2e-3;
  const SynthResult data = v.Data(so);
  PenaltySolver solver(v.model, {});
  State state = StateFromCurves(v.model, data.truth, 0);
  std::vector<Pose> X(v.model.segments().size());
  for (std::size_t f = 0; f < 10; ++f) {
    const auto samples = FrameSamples(v.model, data.measurements, f);
    solver.Solve({data.measurements.time_s[f], samples}, state, X);
  }
  EXPECT_LT((RootPose(v.model, state).p - X[0].p).norm(), 1e-15);
  for (std::size_t j = 0; j < v.model.joints().size(); ++j) {
    const Joint& joint = v.model.joints()[j];
    const Mat3 R = (X[joint.parent].R * joint.X_parent_jointP.R).transpose() * X[joint.child].R * joint.X_child_jointC.R;
    EXPECT_LT((R - state.R_jointP_jointC[j]).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(PenaltySolver, ResetAndAForeignStateReseed) {
  const Variant1 v;
  const SynthResult data = v.Data();
  PenaltySolver solver(v.model, {});
  std::vector<Pose> X(v.model.segments().size());
  const auto samples0 = FrameSamples(v.model, data.measurements, 0);
  const auto samples100 = FrameSamples(v.model, data.measurements, 100);
  const FrameTargets frame0{data.measurements.time_s[0], samples0}, frame100{data.measurements.time_s[100], samples100};
  State state = StateFromCurves(v.model, data.truth, 0);
  // From frame 0's posture, frame 100 (2 s later) is far: several steps.
  EXPECT_GT(solver.Solve(frame100, state, X).iterations, 2);
  // Reset to frame 0's exact posture and solve frame 0: one step, below εI. `state` is
  // the State the solver returned, so its own (Reset) warm start is used.
  solver.Reset(StateFromCurves(v.model, data.truth, 0));
  EXPECT_EQ(solver.Solve(frame0, state, X).iterations, 1);
  // Frame 100 again from its own warm start (frame 0): several steps; but handed frame
  // 100's exact posture, which it did not return, the solver re-seeds from it: one step.
  EXPECT_GT(solver.Solve(frame100, state, X).iterations, 2);
  State exact = StateFromCurves(v.model, data.truth, 0);
  EXPECT_EQ(solver.Solve(frame0, exact, X).iterations, 1);
}

// --- Options -------------------------------------------------------------------------------

void ExpectInputError(const PenaltyOptions& o, const std::string& fragment, const Model* model = nullptr) {
  try {
    if (model) PenaltySolver solver(*model, o);
    else o.Validate();
    ADD_FAILURE() << "no error, expected one containing: " << fragment;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(PenaltyOptions, ValidateNamesTheViolatedRule) {
  EXPECT_NO_THROW(PenaltyOptions{}.Validate());
  PenaltyOptions o;
  o.joint_stiffness = 0;
  ExpectInputError(o, "PenaltyOptions.joint_stiffness must be a positive finite joint stiffness (N/m), got 0");
  o = {};
  o.position_stiffness = NAN;
  ExpectInputError(o, "PenaltyOptions.position_stiffness");
  o = {};
  o.lock_stiffness = -1.0;
  ExpectInputError(o, "PenaltyOptions.lock_stiffness");
  o = {};
  o.min_damping = 1.0;
  ExpectInputError(o, "PenaltyOptions.min_damping must be a smallest step fraction in (0, 1), got 1");
  o = {};
  o.max_newton_steps = 0;
  ExpectInputError(o, "PenaltyOptions.max_newton_steps must be at least 1");
  o = {};
  o.lm_max_damping = o.lm_initial_damping;
  ExpectInputError(o, "PenaltyOptions.lm_max_damping");
  o = {};
  o.sensor_overrides = {{"LFoot2", -1.0, {}}};
  ExpectInputError(o, "PenaltyOptions.sensor_overrides[0] ('LFoot2').position must be a finite stiffness ≥ 0");
  o = {};
  o.joint_overrides = {{"LKnee", 1e7}, {"LKnee", 1e6}};
  ExpectInputError(o, "must name each joint once; 'LKnee' is at [0] and [1]");

  const Model model = LoadModel("lower-limb", "v1-markers");
  o = {};
  o.joint_overrides = {{"LKnie", 1e7}};
  ExpectInputError(o, "PenaltyOptions.joint_overrides: the model has no joint 'LKnie' (it has: LHip, LKnee", &model);
  o = {};
  o.sensor_overrides = {{"LFoot9", 1.0, {}}};
  ExpectInputError(o, "PenaltyOptions.sensor_overrides: the model has no sensor 'LFoot9'", &model);
}

TEST(PenaltyOptions, PerJointAndPerSensorStiffness) {
  // A soft left knee (cG 1e4) when the data do not fit (misplaced foot): its gap is much
  // larger than that of the right knee, whose leg the data fit.
  const Variant1 v;
  const SynthResult misplaced_foot = v.Data(MisplacedFoot());
  PenaltyOptions o;
  o.joint_overrides = {{"LKnee", 1e4}};
  PenaltySolver solver(v.model, o);
  State state = StateFromCurves(v.model, misplaced_foot.truth, 0);
  std::vector<Pose> X(v.model.segments().size());
  const auto samples = FrameSamples(v.model, misplaced_foot.measurements, 0);
  EXPECT_EQ(solver.Solve({0.0, samples}, state, X).termination, Termination::kConverged);
  auto gap = [&](const char* name) {
    const Joint& j = v.model.joints()[v.model.FindJoint(name)];
    return (X[j.parent] * j.X_parent_jointP.p - X[j.child] * j.X_child_jointC.p).norm();
  };
  EXPECT_GT(gap("LKnee"), 1e-4);  // cT/cG = 100 times the sensor misfit forces
  EXPECT_GT(gap("LKnee"), 100 * gap("RKnee"));
  // A misplaced redundant marker (the pelvis keeps two markers and both hips) switched
  // off with position stiffness 0: the rest fit exactly.
  SynthOptions so;
  so.misplacements.push_back({"Pelvis3", Vec3(0.03, 0.0, 0.0), Vec3::Zero()});
  const SynthResult misplaced_pelvis = v.Data(so);
  PenaltyOptions off;
  off.sensor_overrides = {{"Pelvis3", 0.0, {}}};
  EXPECT_GT(Track(v.model, misplaced_pelvis, {}).max_angle_error_rad, 1e-3);
  const RunSummary r = Track(v.model, misplaced_pelvis, off);
  EXPECT_EQ(r.lost, 0) << r;
  EXPECT_LT(r.max_angle_error_rad, kExactAngle_rad) << r;
}

TEST(PenaltySolver, WrongNumberOfSamplesIsAnInputError) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  PenaltySolver solver(model, {});
  State state = State::Reference(model);
  std::vector<Pose> X(model.segments().size());
  const std::vector<Sample> samples(3);
  EXPECT_THROW(solver.Solve({0.0, samples}, state, X), InputError);
}

// --- Agreement with the default solver ---------------------------------------------------

#ifdef KINEFIT_TEST_HAS_LM
TEST(PenaltyAgreement, MatchesTheLeastSquaresSolverToWithinItsJointGap) {
  // With cG ≥ 1e4·cT the equilibrium minimises Σ cT|sensor error|² + Σ cG|gap|², which
  // tends to LmSolver's minimum of Σ |sensor error|²/σ² with closed joints as cT/cG → 0;
  // the difference is of the order of the gap the joints leave. Asserted per frame:
  // joint centres (mean of the two joint-frame origins) and body-sensor positions within
  // kGapFactor × that frame's largest gap, plus LmSolver's own accuracy.
  constexpr double kGapFactor = 3.0;      // measured: 1.57 (centres), 1.5 (sensors)
  constexpr double kLmAccuracy_m = 1e-8;  // LmOptions, step rule only: error ≈ 1e-8 on noisy data
  const Variant1 v;
  SynthOptions noisy;
  noisy.noise_position_m = 1e-3;
  for (const SynthOptions& so : {SynthOptions{}, noisy}) {
    const SynthResult data = v.Data(so);
    PenaltyOptions po;
    po.position_stiffness = po.joint_stiffness * 1e-4;
    PenaltySolver penalty(v.model, po);
    // LmSolver run to its optimum: its χ² stopping rule (predicted_tolerance) would stop
    // it ≈ 1e-6 m short on noisy data, statistically nothing but above kLmAccuracy_m.
    LmOptions lo;
    lo.predicted_tolerance = 0.0;
    LmSolver lm(v.model, lo);
    State s_penalty = StateFromCurves(v.model, data.truth, 0), s_lm = s_penalty;
    lm.Reset(s_lm);
    std::vector<Pose> X_penalty(v.model.segments().size()), X_lm(v.model.segments().size());
    KinematicsData kd(v.model);
    double worst_ratio = 0.0;
    for (std::size_t f = 0; f < data.measurements.num_frames(); ++f) {
      const auto samples = FrameSamples(v.model, data.measurements, f);
      const FrameTargets targets{data.measurements.time_s[f], samples};
      const FrameReport rp = penalty.Solve(targets, s_penalty, X_penalty);
      const FrameReport rl = lm.Solve(targets, s_lm, X_lm);
      ASSERT_EQ(rp.termination, Termination::kConverged) << "frame " << f;
      ASSERT_NE(rl.termination, Termination::kFailed) << "frame " << f;
      CalcForwardKinematics(v.model, s_lm, kd);
      const double bound = kGapFactor * rp.max_joint_gap_m + kLmAccuracy_m;
      for (std::size_t j = 0; j < v.model.joints().size(); ++j) {
        const Joint& joint = v.model.joints()[j];
        const Vec3 centre =
            0.5 * (X_penalty[joint.parent] * joint.X_parent_jointP.p + X_penalty[joint.child] * joint.X_child_jointC.p);
        const double d = (centre - JointCentre(kd, static_cast<int>(j))).norm();
        EXPECT_LT(d, bound) << "frame " << f << " joint " << joint.name;
        if (rp.max_joint_gap_m > 1e-12) worst_ratio = std::max(worst_ratio, d / rp.max_joint_gap_m);
      }
      for (std::size_t s = 0; s < v.model.sensors().size(); ++s) {
        const Sensor& sensor = v.model.sensors()[s];
        const double d = (X_penalty[sensor.segment] * sensor.X_segment_sensor.p - SensorPose(v.model, kd, s).p).norm();
        EXPECT_LT(d, bound) << "frame " << f << " sensor " << sensor.name;
      }
    }
    if (so.noise_position_m > 0) {
      EXPECT_GT(worst_ratio, 0.1);  // the bound is not vacuous
    }
  }
}
#endif

#ifdef KINEFIT_TEST_HAS_TRACKER
TEST(PenaltyTracking, WholeTrialThroughTheTracker) {
  // The tracker (initial posture from the sensors, failure detection) drives the penalty
  // solver in both modes through the FrameSolver interface, misplaced foot included.
  const Variant1 v;
  const SynthResult consistent = v.Data(), misplaced = v.Data(MisplacedFoot());
  for (bool faithful : {false, true}) {
    for (const SynthResult* d : {&consistent, &misplaced}) {
      const SynthResult& data = *d;
      TrackingOptions o;
      o.solver = SolverKind::kPenalty;
      o.penalty.faithful = faithful;
      const TrackingResult r = Track(v.model, data.measurements, o);
      SCOPED_TRACE(faithful ? "faithful" : "robust");
      EXPECT_EQ(r.failed_frames, 0);
      EXPECT_EQ(r.reinitialised_frames, 0);
      ASSERT_EQ(r.states.size(), data.measurements.num_frames());
      double worst = 0.0;
      for (std::size_t f = 0; f < r.states.size(); ++f) {
        const State truth = StateFromCurves(v.model, data.truth, f);
        for (std::size_t j = 0; j < v.model.joints().size(); ++j) {
          worst = std::max(worst, LogSO3(truth.R_jointP_jointC[j].transpose() * r.states[f].R_jointP_jointC[j]).norm());
        }
      }
      // Consistent: exact (the initial posture from the sensors is exact too). Misplaced
      // foot: the ankle absorbs the misfit (measured: 0.23 rad in both modes).
      if (d == &consistent) {
        EXPECT_LT(worst, 1e-6);
      } else {
        EXPECT_LT(worst, 0.3);
      }
    }
  }
}
#endif

}  // namespace
}  // namespace kinefit
