// Per-frame cost of kinefit's default solver (LmSolver) on the thesis's scenarios.
// Run pinned to one CPU (the two vCPUs differ in speed):
//   taskset -c 0 build/release/bench/ik_benchmark
// Counters: iterations per frame, heap allocations per frame (must be 0), time factor at
// 50 Hz (compute time / motion duration).
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include "bench_scenarios.h"
#include "general_model.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/model/model_file.h"
#include "kinefit/math/units.h"
#include "kinefit/opensim/ik_tool.h"
#include "kinefit/opensim/osim_model.h"
#include "kinefit/synth/synth.h"

// Counts every heap allocation of the process, so a benchmark can assert the frame loop
// does none.
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace kinefit {
namespace {

struct Scenario {
  Model model;
  SynthResult data;
  std::vector<std::vector<Sample>> frames;  // per frame, per model sensor
};

Scenario MakeScenario(const std::string& sensors, double noise_m, double noise_rad, int markers_per_segment = 0,
                      const std::string& model_name = "lower-limb") {
  Model model = LoadModel(model_name, sensors);
  if (markers_per_segment > 0) {
    // Extra markers per segment for the scaling study: spread on a ring around the bone.
    const std::vector<SensorSpec> specs = bench::RingMarkers(model, markers_per_segment);
    model = WithSensors(model, specs);
  }
  SynthOptions o;
  o.noise_position_m = noise_m;
  o.noise_orientation_rad = noise_rad;
  const MotionCurves motion =
      model_name == "lower-limb" ? SampleBuiltinMotion("sit-down", model, 50.0) : bench::GenericMotion(model, 50.0, 6.0);
  Scenario sc{model, Synthesize(model, motion, o), {}};
  for (std::size_t f = 0; f < sc.data.measurements.num_frames(); ++f) {
    std::vector<Sample> x(model.sensors().size());
    for (std::size_t s = 0; s < x.size(); ++s) x[s] = sc.data.measurements.at(f, s);
    sc.frames.push_back(x);
  }
  return sc;
}

// Any scenario with model, data and frames (this file's and bench_scenarios.h's).
template <class AnyScenario>
void RunTrial(benchmark::State& bs, const AnyScenario& sc, const LmOptions& options = {}) {
  LmSolver solver(sc.model, options);
  std::vector<Pose> X(sc.model.segments().size());
  State state = StateFromCurves(sc.model, sc.data.truth, 0);
  const State start = state;
  long frames = 0, iterations = 0, allocations = 0;
  std::size_t f = 0;
  for (auto _ : bs) {
    if (f == sc.frames.size()) {  // restart the trial (outside the timed solve would be cleaner,
      f = 0;                      // but a copy of a same-sized State allocates nothing)
      state = start;
      solver.Reset(state);
    }
    const long before = g_allocations.load(std::memory_order_relaxed);
    const FrameReport r = solver.Solve({sc.data.measurements.time_s[f], sc.frames[f]}, state, X);
    allocations += g_allocations.load(std::memory_order_relaxed) - before;
    iterations += r.iterations;
    ++frames;
    ++f;
  }
  bs.counters["iterations"] = benchmark::Counter(static_cast<double>(iterations) / frames);
  bs.counters["allocs_per_frame"] = benchmark::Counter(static_cast<double>(allocations) / frames);
  bs.counters["sensors"] = static_cast<double>(sc.model.sensors().size());
  bs.counters["time_factor_50Hz"] = benchmark::Counter(50.0 * frames, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_V1Consistent(benchmark::State& s) {
  static const Scenario sc = MakeScenario("v1-markers", 0.0, 0.0);
  RunTrial(s, sc);
}
void BM_V1Noise1mm(benchmark::State& s) {
  static const Scenario sc = MakeScenario("v1-markers", 1e-3, 0.0);
  RunTrial(s, sc);
}
// The same without the χ² stopping rule (LmOptions::predicted_tolerance), i.e. the
// step-size rule alone as before 2026-12-15: the noisy cases' before/after in one run.
LmOptions StepRuleOnly() {
  LmOptions o;
  o.predicted_tolerance = 0.0;
  return o;
}
void BM_V1Noise1mm_StepRuleOnly(benchmark::State& s) {
  static const Scenario sc = MakeScenario("v1-markers", 1e-3, 0.0);
  RunTrial(s, sc, StepRuleOnly());
}
void BM_V2Noise_StepRuleOnly(benchmark::State& s) {
  static const Scenario sc = MakeScenario("v2-combined", 1e-3, 0.5 * kRadPerDeg);
  RunTrial(s, sc, StepRuleOnly());
}
void BM_V2Consistent(benchmark::State& s) {
  static const Scenario sc = MakeScenario("v2-combined", 0.0, 0.0);
  RunTrial(s, sc);
}
void BM_V2Noise(benchmark::State& s) {
  static const Scenario sc = MakeScenario("v2-combined", 1e-3, 0.5 * kRadPerDeg);
  RunTrial(s, sc);
}
// Cost against markers per segment (1 mm noise).
void BM_MarkersPerSegment(benchmark::State& s) {
  const Scenario sc = MakeScenario("v1-markers", 1e-3, 0.0, static_cast<int>(s.range(0)));
  RunTrial(s, sc);
}

// Cost against model size: 3 markers per segment, 1 mm noise, 7 vs 15 segments.
void BM_ModelSize(benchmark::State& s) {
  const Scenario sc = MakeScenario("", 1e-3, 0.0, 3, s.range(0) == 7 ? "lower-limb" : "full-body");
  RunTrial(s, sc);
  s.counters["segments"] = static_cast<double>(sc.model.segments().size());
  s.counters["dof"] = sc.model.num_dof();
}

// Model size (issue 20, defect 6): chains (depth n) and binary trees (depth log2 n) of
// ball joints, two markers per segment (tests/general_model.h), tracked frame by frame
// with the dense step (mode 0) and the O(n) tree step (mode 1, ik/tree_step.h); and the
// observability test that `model show` runs, tree form and the dense reference.
Scenario SizeScenario(bool chain, int n) {
  const Model model = chain ? testing::ChainModel(n) : testing::BinaryTreeModel(n);
  const MotionCurves motion = bench::GenericMotion(model, 50.0, 0.4);
  Scenario out{model, Synthesize(model, motion, {}), {}};
  for (std::size_t f = 0; f < out.data.measurements.num_frames(); ++f) {
    std::vector<Sample> x(model.sensors().size());
    for (std::size_t k = 0; k < x.size(); ++k) x[k] = out.data.measurements.at(f, k);
    out.frames.push_back(x);
  }
  return out;
}
void SizePerFrame(benchmark::State& s, bool chain) {
  const Scenario sc = SizeScenario(chain, static_cast<int>(s.range(0)));
  LmOptions o;
  o.tree_step_min_dof = s.range(1) == 1 ? 0 : std::numeric_limits<int>::max();
  RunTrial(s, sc, o);
  s.counters["dof"] = sc.model.num_dof();
}
void BM_ChainPerFrame(benchmark::State& s) { SizePerFrame(s, true); }
void BM_TreePerFrame(benchmark::State& s) { SizePerFrame(s, false); }
void SizeObservability(benchmark::State& s, bool chain) {
  const int n = static_cast<int>(s.range(0));
  const Model model = chain ? testing::ChainModel(n) : testing::BinaryTreeModel(n);
  for (auto _ : s) {
    benchmark::DoNotOptimize(s.range(1) == 1 ? CheckObservability(model).rank : CheckObservabilityDense(model).rank);
  }
  s.counters["dof"] = model.num_dof();
}
void BM_ChainObservability(benchmark::State& s) { SizeObservability(s, true); }
void BM_TreeObservability(benchmark::State& s) { SizeObservability(s, false); }

// The gait2354 subject from ../shared on OpenSim's own walk (bench_scenarios.h), and the
// gait2354-like model built in code, which runs without ../shared (issues 11, 12).
void BM_Gait2354Consistent(benchmark::State& s) {
  if (!bench::HaveGait2354()) return s.SkipWithError("../shared not found");
  static const bench::Scenario sc = bench::Gait2354Scenario(0.0);
  RunTrial(s, sc);
}
void BM_Gait2354Noise1mm(benchmark::State& s) {
  if (!bench::HaveGait2354()) return s.SkipWithError("../shared not found");
  static const bench::Scenario sc = bench::Gait2354Scenario(1e-3);
  RunTrial(s, sc);
}
void BM_GaitLikeConsistent(benchmark::State& s) {
  static const bench::Scenario sc = bench::GaitLikeScenario(0.0);
  RunTrial(s, sc);
}
void BM_GaitLikeNoise1mm(benchmark::State& s) {
  static const bench::Scenario sc = bench::GaitLikeScenario(1e-3);
  RunTrial(s, sc);
}
// OpenSim's own setup as `kinefit ik --setup` runs it (issue 12: ≤ 28 µs per frame, 100×
// OpenSim's 2.8 ms): the real walk, 31 weighted markers, 4 coordinate tasks, solved to
// an objective tolerance of 10^-arg m² (12: the IK tool's default) or to the step rule
// alone (arg 0, the earlier setting).
// Each benchmark iteration solves the whole 73-frame trial; rates are per frame.
void BM_IkToolGait2354Setup(benchmark::State& s) {
  if (!bench::HaveGait2354()) return s.SkipWithError("../shared not found");
  static const opensim::IkProblem p =
      opensim::BuildIkProblem(opensim::ReadIkSetup((bench::Gait2354Dir() / "subject01_Setup_IK.xml").string()), {});
  opensim::IkSolveOptions o;
  o.objective_tolerance_m2 = s.range(0) == 0 ? 0.0 : std::pow(10.0, -static_cast<double>(s.range(0)));
  double iterations = 0.0, frames = 0.0, objective = 0.0;
  for (auto _ : s) {
    const opensim::IkToolResult r = opensim::SolveIkProblem(p, o);
    for (const FrameReport& f : r.reports) iterations += f.iterations;
    for (double v : r.objective) objective += v;
    frames += static_cast<double>(r.reports.size());
  }
  s.counters["iterations"] = iterations / frames;
  s.counters["objective_nm2"] = 1e9 * (objective / frames - 0.012451241);  // mean objective above 0.012451241 m², nm²
  s.counters["per_frame"] = benchmark::Counter(frames, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// Start-up: reading the gait2354 .osim and building the model (issue 12: ≤ 50 ms).
void BM_StartupGait2354(benchmark::State& s) {
  if (!bench::HaveGait2354()) return s.SkipWithError("../shared not found");
  const std::string path = (bench::Gait2354Dir() / "subject01_simbody.osim").string();
  for (auto _ : s) {
    Model m = BuildModel(opensim::ReadOsim(path).spec);
    benchmark::DoNotOptimize(m);
  }
}

BENCHMARK(BM_V1Consistent)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_V1Noise1mm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_V2Consistent)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_V2Noise)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_V1Noise1mm_StepRuleOnly)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_V2Noise_StepRuleOnly)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MarkersPerSegment)->Arg(3)->Arg(5)->Arg(9)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ModelSize)->Arg(7)->Arg(15)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Gait2354Consistent)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Gait2354Noise1mm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GaitLikeConsistent)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GaitLikeNoise1mm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_IkToolGait2354Setup)->Arg(12)->Arg(10)->Arg(9)->Arg(8)->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StartupGait2354)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChainPerFrame)->ArgsProduct({{25, 50, 100, 200, 400}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TreePerFrame)->ArgsProduct({{25, 50, 100, 200, 400}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChainObservability)->ArgsProduct({{25, 50, 100, 200, 400}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TreeObservability)->ArgsProduct({{25, 50, 100, 200, 400}, {0, 1}})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace kinefit

BENCHMARK_MAIN();
