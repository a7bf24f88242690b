// The thesis's penalty solver (issue 4): µs per frame, Newton steps per frame and frames
// lost, faithful (thesis as written) vs robust (default) mode, on the thesis's scenario:
// variant 1 markers, "sitting down" (6 s), 50 Hz, exact initial posture (9.2, 9.3).
//
// Modes: robust (default), faithful (thesis 7.6 + the 9.2 heuristic), faithful_plain
// ((7.17) alone). Run pinned to one CPU:  taskset -c 0 build-penalty/bench/penalty_benchmark
// One benchmark iteration = the whole trial (301 frames) from the exact initial
// posture. Counters: per_frame (CPU time per frame), steps_per_frame (mean), max_steps,
// frames_lost (frames not converged, continuing from the failed iterate), x_realtime
// (seconds of motion per CPU second: 1 / the thesis's "Zeitfaktor", which was ≈ 0.25 for
// case I, i.e. 4× real time).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "kinefit/ik/penalty_solver.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"

namespace kinefit {
namespace {

struct Trial {
  std::vector<double> time_s;
  std::vector<std::vector<Sample>> samples;  // per frame, per model sensor
  State initial;
  double duration_s = 0.0;
};

enum Case { kConsistent, kNoisy, kMisplacedFoot, kPoorRatio, kNumCases };
const char* const kCaseNames[] = {"consistent", "noisy_1mm", "misplaced_LFoot2_3cm", "cG_cT_1e6"};

const Model& Variant1Model() {
  static const Model model = LoadModel("lower-limb", "v1-markers");
  return model;
}

const Trial& GetTrial(Case c) {
  static std::vector<Trial> trials = [] {
    const Model& model = Variant1Model();
    const MotionCurves motion = SampleBuiltinMotion("sit-down", model, 50.0);
    std::vector<Trial> out;
    for (int k = 0; k < kNumCases; ++k) {
      SynthOptions so;
      if (k == kNoisy) so.noise_position_m = 1e-3;
      // Table 9-1 case IV; along the foot's 3-axis, as in tests/ik/penalty_solver_test.cc.
      if (k == kMisplacedFoot) so.misplacements.push_back({"LFoot2", Vec3(0.0, 0.0, 0.03), Vec3::Zero()});
      const SynthResult r = Synthesize(model, motion, so);
      Trial t;
      t.time_s = r.measurements.time_s;
      t.duration_s = r.measurements.duration_s();
      for (std::size_t f = 0; f < r.measurements.num_frames(); ++f) {
        std::vector<Sample> s(model.sensors().size());
        for (std::size_t i = 0; i < s.size(); ++i) s[i] = r.measurements.at(f, i);  // same order as the model
        t.samples.push_back(std::move(s));
      }
      t.initial = StateFromCurves(model, r.truth, 0);
      out.push_back(std::move(t));
    }
    return out;
  }();
  return trials[c];
}

enum Mode { kRobust, kFaithful, kFaithfulPlain };
const char* const kModeNames[] = {"robust", "faithful", "faithful_plain"};

// Args: {mode, case}. faithful = thesis 7.6 with the 9.2 heuristic (as in all of the
// thesis's results); faithful_plain = (7.17) alone.
void BM_PenaltyTrial(benchmark::State& bench) {
  const Mode mode = static_cast<Mode>(bench.range(0));
  const Case c = static_cast<Case>(bench.range(1));
  const Model& model = Variant1Model();
  const Trial& trial = GetTrial(c);
  PenaltyOptions options;
  options.faithful = mode != kRobust;
  options.acceptance_heuristic = mode != kFaithfulPlain;
  if (c == kPoorRatio) options.position_stiffness = options.joint_stiffness * 1e-6;
  PenaltySolver solver(model, options);
  State state = trial.initial;
  std::vector<Pose> X(model.segments().size());
  long frames = 0, steps = 0;
  int max_steps = 0, lost = 0;
  for (auto _ : bench) {
    state = trial.initial;
    solver.Reset(state);
    lost = 0;
    for (std::size_t f = 0; f < trial.samples.size(); ++f) {
      const FrameReport r = solver.Solve({trial.time_s[f], trial.samples[f]}, state, X);
      steps += r.iterations;
      max_steps = std::max(max_steps, r.iterations);
      if (r.termination != Termination::kConverged) ++lost;
    }
    frames += static_cast<long>(trial.samples.size());
    benchmark::DoNotOptimize(X.data());
  }
  bench.SetLabel(std::string(kModeNames[mode]) + "/" + kCaseNames[c]);
  // Rates are per CPU second (Google Benchmark's default), robust to a loaded machine.
  bench.counters["per_frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  bench.counters["steps_per_frame"] = static_cast<double>(steps) / static_cast<double>(frames);
  bench.counters["max_steps"] = max_steps;
  bench.counters["frames_lost"] = lost;
  // Seconds of motion solved per second of compute: the inverse of the thesis's time factor.
  bench.counters["x_realtime"] =
      benchmark::Counter(static_cast<double>(bench.iterations()) * trial.duration_s, benchmark::Counter::kIsRate);
}

BENCHMARK(BM_PenaltyTrial)
    ->ArgNames({"mode", "case"})
    ->ArgsProduct({{kRobust, kFaithful, kFaithfulPlain}, {kConsistent, kNoisy, kMisplacedFoot, kPoorRatio}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace kinefit

BENCHMARK_MAIN();
