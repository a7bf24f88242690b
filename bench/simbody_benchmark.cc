// kinefit against Simbody's Assembler, OpenSim's IK engine (issue 8), in one process, on
// the same model and the same virtual measurements. Run pinned to one CPU:
//   taskset -c 0 build/release/bench/simbody_benchmark
//
// Solvers: kinefit's default LmSolver (step tolerance 1e-5 m/rad), kinefit's penalty
// solver (robust mode), and SimbodyBaseline at the matched accuracy (kMatchedAccuracy,
// simbody_baseline.h)
// and at OpenSim's default 1e-5. One benchmark iteration = one whole trial (sit-down,
// 6 s at 50 Hz = 301 frames) from the exact initial posture, warm-started frame to frame;
// the reset between trials is not timed. Counters (per frame unless said):
//   per_frame      CPU time per frame (Google Benchmark rates are per CPU second)
//   iterations     LM: iterations; penalty: Newton steps (rejected trials included);
//                  Simbody: LBFGS gradient evaluations (it reports no iteration count)
//   marker_rms_m   RMS of |p_pred − p_meas| over the trial's position sensors
//   orient_rms_deg RMS orientation residual (variant 2)
//   opt_dev_rad    max over frames and segments of the segment-orientation distance to
//                  the exact optimum (kinefit LM run to step 1e-12): how converged it is
//   x_realtime     seconds of motion per CPU second (≥ 2000 ⇔ ≤ 10 µs/frame at 50 Hz)
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_scenarios.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/ik/penalty_solver.h"
#include "kinefit/math/units.h"
#include "simbody_baseline.h"

namespace kinefit::bench {
namespace {

constexpr double kOpenSimAccuracy = 1e-5;  // OpenSim's InverseKinematicsTool default

enum Solver { kLm, kPenalty, kSimbodyMatched, kSimbodyOpenSim, kSimbodyCustom };
const char* const kSolverNames[] = {"kinefit_lm", "kinefit_penalty", "simbody_matched", "simbody_1e-5", "simbody"};

struct Prepared {
  Scenario sc;
  std::vector<std::vector<Pose>> optimum;  // per frame, per segment: LM at step tolerance 1e-12
};

// Scenarios by key, built once (the synthesis is not timed).
const Prepared& Get(const std::string& key) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto& slot = cache[key];
  if (slot) return *slot;
  const double mm = 1e-3, half_deg = 0.5 * kRadPerDeg;
  Scenario sc;
  if (key == "v1_consistent") sc = MakeScenario("lower-limb", "v1-markers", 0.0, 0.0);
  else if (key == "v1_noise") sc = MakeScenario("lower-limb", "v1-markers", mm, 0.0);
  else if (key == "v2_consistent") sc = MakeScenario("lower-limb", "v2-combined", 0.0, 0.0);
  else if (key == "v2_noise") sc = MakeScenario("lower-limb", "v2-combined", mm, half_deg);
  else if (key.rfind("ring", 0) == 0) sc = MakeScenario("lower-limb", "", mm, 0.0, std::stoi(key.substr(4)));
  else if (key == "full_body") sc = MakeScenario("full-body", "", mm, 0.0, 3);
  else if (key == "lower_limb") sc = MakeScenario("lower-limb", "", mm, 0.0, 3);
  else if (key == "gait2354_consistent") sc = Gait2354Scenario(0.0);
  else if (key == "gait2354_noise") sc = Gait2354Scenario(mm);
  else if (key == "gaitlike_consistent") sc = GaitLikeScenario(0.0);
  else if (key == "gaitlike_noise") sc = GaitLikeScenario(mm);
  else std::abort();
  slot = std::make_unique<Prepared>();
  slot->sc = std::move(sc);
  const Scenario& s = slot->sc;
  LmOptions tight;
  tight.step_tolerance = 1e-12;
  tight.predicted_tolerance = 0.0;  // the step rule alone, to the optimum
  tight.cost_tolerance = 0.0;
  tight.max_iterations = 100;
  LmSolver lm(s.model, tight);
  State state = s.initial;
  lm.Reset(state);
  std::vector<Pose> X(s.model.segments().size());
  for (std::size_t f = 0; f < s.frames.size(); ++f) {
    lm.Solve({s.data.measurements.time_s[f], s.frames[f]}, state, X);
    slot->optimum.push_back(X);
  }
  return *slot;
}

// Runs whole trials of one solver on one scenario; see the file comment for counters.
void RunTrials(benchmark::State& bs, const Prepared& p, Solver solver, double accuracy) {
  const Scenario& sc = p.sc;
  const std::size_t nseg = sc.model.segments().size();
  std::vector<std::vector<Pose>> poses(sc.frames.size(), std::vector<Pose>(nseg));
  std::unique_ptr<FrameSolver> kinefit;
  std::unique_ptr<SimbodyBaseline> simbody;
  if (solver == kLm) kinefit = std::make_unique<LmSolver>(sc.model, LmOptions{});
  else if (solver == kPenalty) kinefit = std::make_unique<PenaltySolver>(sc.model, PenaltyOptions{});
  else {
    SimbodyBaselineOptions o;
    o.accuracy = accuracy;
    simbody = std::make_unique<SimbodyBaseline>(sc.model, o);
  }
  State state = sc.initial;
  long frames = 0, iterations = 0;
  for (auto _ : bs) {
    bs.PauseTiming();
    state = sc.initial;
    if (kinefit) kinefit->Reset(state);
    else simbody->Reset(state);
    bs.ResumeTiming();
    for (std::size_t f = 0; f < sc.frames.size(); ++f) {
      const double t = sc.data.measurements.time_s[f];
      if (kinefit) iterations += kinefit->Solve({t, sc.frames[f]}, state, poses[f]).iterations;
      else iterations += simbody->Solve(t, sc.frames[f], poses[f]).gradient_evaluations;
    }
    frames += static_cast<long>(sc.frames.size());
    benchmark::DoNotOptimize(poses.data());
  }
  // Scored after the timed loop, from the last trial's segment poses.
  Residuals res;
  double dev = 0.0;
  for (std::size_t f = 0; f < sc.frames.size(); ++f) {
    res.Add(FrameResiduals(sc.model, sc.frames[f], poses[f]));
    for (std::size_t s = 0; s < nseg; ++s)
      dev = std::max(dev, LogSO3(p.optimum[f][s].R.transpose() * poses[f][s].R).norm());
  }
  char acc[32];
  std::snprintf(acc, sizeof acc, " accuracy=%g", accuracy);
  bs.SetLabel(std::string(kSolverNames[solver]) + (solver >= kSimbodyMatched ? acc : ""));
  bs.counters["per_frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  bs.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(frames);
  bs.counters["marker_rms_m"] = res.position_rms_m();
  if (res.orientations) bs.counters["orient_rms_deg"] = res.orientation_rms_rad() * kDegPerRad;
  bs.counters["opt_dev_rad"] = dev;
  bs.counters["sensors"] = static_cast<double>(sc.model.sensors().size());
  bs.counters["x_realtime"] = benchmark::Counter(static_cast<double>(frames) / sc.rate_hz, benchmark::Counter::kIsRate);
}

double AccuracyOf(Solver s) { return s == kSimbodyMatched ? kMatchedAccuracy : kOpenSimAccuracy; }

const char* const kCases[] = {"v1_consistent", "v1_noise", "v2_consistent", "v2_noise"};

// The main table. Args: {case (index into kCases), solver}.
void BM_Compare(benchmark::State& bs) {
  const Solver solver = static_cast<Solver>(bs.range(1));
  RunTrials(bs, Get(kCases[bs.range(0)]), solver, AccuracyOf(solver));
}
BENCHMARK(BM_Compare)
    ->ArgNames({"case", "solver"})
    ->ArgsProduct({{0, 1, 2, 3}, {kLm, kPenalty, kSimbodyMatched, kSimbodyOpenSim}})
    ->Unit(benchmark::kMicrosecond);

// Cost against the number of markers: ring markers only (3, 5, 9 per segment on the 7
// segments = 21, 35, 63; below 3 per segment a segment's pose is not observable),
// 1 mm noise. Args: {markers per segment, solver}.
void BM_Markers(benchmark::State& bs) {
  const Solver solver = static_cast<Solver>(bs.range(1));
  RunTrials(bs, Get("ring" + std::to_string(bs.range(0))), solver, AccuracyOf(solver));
}
BENCHMARK(BM_Markers)
    ->ArgNames({"per_segment", "solver"})
    ->ArgsProduct({{3, 5, 9}, {kLm, kPenalty, kSimbodyMatched, kSimbodyOpenSim}})
    ->Unit(benchmark::kMicrosecond);

// Cost against model size: 3 ring markers per segment, 1 mm noise, a generic smooth
// motion for both (the built-in motions name only lower-limb joints). Args: {segments, solver}.
void BM_ModelSize(benchmark::State& bs) {
  const Solver solver = static_cast<Solver>(bs.range(1));
  const Prepared& p = Get(bs.range(0) == 7 ? "lower_limb" : "full_body");
  RunTrials(bs, p, solver, AccuracyOf(solver));
  bs.counters["segments"] = static_cast<double>(p.sc.model.segments().size());
  bs.counters["dof"] = p.sc.model.num_dof();
}
BENCHMARK(BM_ModelSize)
    ->ArgNames({"segments", "solver"})
    ->ArgsProduct({{7, 15}, {kLm, kPenalty, kSimbodyMatched, kSimbodyOpenSim}})
    ->Unit(benchmark::kMicrosecond);

// The gait2354 subject imported from ../shared (OpenSim's own walk, its 31 weighted IK
// markers; FunctionBased mobilizers for its custom joints) and the gait2354-like model
// built in code (always available), consistent and 1 mm noise (issues 11, 12).
// Args: {case, solver}.
const char* const kGaitCases[] = {"gait2354_consistent", "gait2354_noise", "gaitlike_consistent", "gaitlike_noise"};
void BM_Gait(benchmark::State& bs) {
  if (bs.range(0) < 2 && !HaveGait2354()) {
    bs.SkipWithError(("../shared not found: " + Gait2354Dir().string()).c_str());
    return;
  }
  const Solver solver = static_cast<Solver>(bs.range(1));
  const Prepared& p = Get(kGaitCases[bs.range(0)]);
  RunTrials(bs, p, solver, AccuracyOf(solver));
  bs.counters["dof"] = p.sc.model.num_dof();
}
BENCHMARK(BM_Gait)
    ->ArgNames({"case", "solver"})
    ->ArgsProduct({{0, 1, 2, 3}, {kLm, kSimbodyMatched, kSimbodyOpenSim}})
    ->Unit(benchmark::kMicrosecond);

// Simbody's cost and convergence against its accuracy setting (how kMatchedAccuracy was
// chosen). Args: {case, -log10(accuracy)}.
void BM_SimbodyAccuracy(benchmark::State& bs) {
  RunTrials(bs, Get(kCases[bs.range(0)]), kSimbodyCustom, std::pow(10.0, -static_cast<double>(bs.range(1))));
}
BENCHMARK(BM_SimbodyAccuracy)
    ->ArgNames({"case", "neg_log10_acc"})
    ->ArgsProduct({{0, 1, 2, 3}, {3, 4, 5, 6, 7, 8, 9, 10}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace kinefit::bench

BENCHMARK_MAIN();
