// Tracking in parallel threads (issue 18 "Scale", issue 16 track_many): whole trials
// through Track() on one shared, immutable model, one solver per thread.
//
//   build/release/bench/thread_benchmark                                  # all of it, unpinned
//   build/release/bench/thread_benchmark --benchmark_filter=Pinned        # one thread on CPU 0, then on CPU 1
//
// The two vCPUs of these machines differ in speed: BM_TrackPinned/<cpu> gives each one's
// single-thread time, from which bench/RESULTS.md computes the ideal two-thread speed-up
// (1 + t_fast / t_slow for a queue of many trials, 2 t_fast / t_slow for two equal trials).
// BM_TrackThreads: every thread tracks its own trial per iteration (real time, so items
// per second is the throughput of all threads). BM_Queue/<threads>: 8 trials handed out
// one by one from a queue, as `kinefit batch` and track_many do.
#include <benchmark/benchmark.h>
#include <sched.h>

#include <atomic>
#include <memory>
#include <thread>

#include "bench_scenarios.h"
#include "kinefit/ik/tracking.h"

namespace kinefit {
namespace {

struct Trial {
  Model model;
  Measurements data;
  TrackingOptions options;
};

const Trial& Scenario(int which) {
  static const std::unique_ptr<Trial> lower = [] {
    const bench::Scenario sc = bench::MakeScenario("lower-limb", "v1-markers", 1e-3, 0.0);
    return std::make_unique<Trial>(Trial{sc.model, sc.data.measurements, {}});
  }();
  static const std::unique_ptr<Trial> gait = [] {
    if (!bench::HaveGait2354()) return std::unique_ptr<Trial>();
    const bench::Scenario sc = bench::Gait2354Scenario(1e-3);
    TrackingOptions o;
    o.allow_underdetermined = true;  // the locked mtp angles carry no marker
    return std::make_unique<Trial>(Trial{sc.model, sc.data.measurements, o});
  }();
  return which == 0 ? *lower : *gait;
}

bool Skip(benchmark::State& state, int which) {
  if (which == 1 && !bench::HaveGait2354()) {
    state.SkipWithError("../shared/data/gait/opensim-gait2354 absent");
    return true;
  }
  return false;
}

void Count(benchmark::State& state, std::size_t frames_per_iteration) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * frames_per_iteration));
}

// One thread pinned to CPU range(0) (0 or 1), lower-limb (range(1) 0) or gait2354 (1).
void BM_TrackPinned(benchmark::State& state) {
  const int which = static_cast<int>(state.range(1));
  if (Skip(state, which)) return;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<int>(state.range(0)), &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    state.SkipWithError("cannot pin to that CPU");
    return;
  }
  const Trial& t = Scenario(which);
  for (auto _ : state) benchmark::DoNotOptimize(Track(t.model, t.data, t.options));
  Count(state, t.data.num_frames());
  CPU_ZERO(&set);
  for (int c = 0; c < CPU_SETSIZE && c < static_cast<int>(std::thread::hardware_concurrency()); ++c) CPU_SET(c, &set);
  sched_setaffinity(0, sizeof set, &set);
}

// Each benchmark thread tracks a trial per iteration.
void BM_TrackThreads(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  if (Skip(state, which)) return;
  const Trial& t = Scenario(which);
  for (auto _ : state) benchmark::DoNotOptimize(Track(t.model, t.data, t.options));
  Count(state, t.data.num_frames());
}

// 8 trials from a queue on range(0) threads (the calling one included).
void BM_Queue(benchmark::State& state) {
  const Trial& t = Scenario(0);
  const unsigned threads = static_cast<unsigned>(state.range(0));
  constexpr std::size_t kTrials = 8;
  for (auto _ : state) {
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (std::size_t k; (k = next++) < kTrials;) benchmark::DoNotOptimize(Track(t.model, t.data, t.options));
    };
    std::vector<std::thread> pool;
    for (unsigned k = 1; k < threads; ++k) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
  }
  Count(state, kTrials * t.data.num_frames());
}

BENCHMARK(BM_TrackPinned)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackThreads)->Arg(0)->Arg(1)->Threads(1)->Threads(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Queue)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace kinefit

BENCHMARK_MAIN();
