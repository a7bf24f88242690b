// Per-frame cost of OpenSense's IMU IK on kinefit's solver (issue 19): the Rajagopal 2015
// OpenSense model (full body, 8 IMUs) on the tutorial's walk (10.5–17 s, 651 frames),
// IMUs placed from its calibration trial with its setups. Run pinned to one CPU:
//   taskset -c 0 build/release/bench/imu_benchmark
// OpenSense takes 47–59 ms per frame on full-body IMU models; the target is ≤ 50 µs.
// Counter: LM iterations per frame.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include "kinefit/common/files.h"
#include "kinefit/opensim/imu_tool.h"

namespace kinefit {
namespace {

const std::filesystem::path kDir = std::filesystem::path(KINEFIT_SHARED_DIR) / "data/imu/opensense";

struct Walk {
  opensim::ImuIkProblem problem;
};

// The tutorial's placer and IK setups, as `kinefit imu-place` and `kinefit ik --setup` run them.
std::unique_ptr<Walk> LoadWalk() {
  const auto model_file = kDir / "Rajagopal2015_opensense.osim";
  const std::string text = ReadFile(model_file);
  const opensim::ImuPlacerSetup placer = opensim::ReadImuPlacerSetup((kDir / "imuPlacer_Setup.xml").string());
  const opensim::ImuPlacerResult placed = opensim::PlaceImus(
      placer, opensim::ParseOsim(text, model_file.string()), text, io::ReadOpenSenseQuaternions(kDir / "placement_orientations.sto"));
  const opensim::ImuIkSetup ik = opensim::ReadImuIkSetup((kDir / "imuInverseKinematics_Setup.xml").string());
  auto w = std::make_unique<Walk>();
  w->problem = opensim::BuildImuIkProblem(opensim::ParseOsim(placed.placed_osim, "placed.osim"),
                                          io::ReadOpenSenseQuaternions(kDir / "walking_orientations.sto"),
                                          opensim::SensorToOpenSimRotation(ik.sensor_to_opensim_rotations),
                                          ik.orientation_weights, ik.t_begin_s, ik.t_end_s, "walking_orientations.sto");
  return w;
}

// One frame per iteration, in order, warm-started from the previous frame as the tool
// runs; the walk restarts from the tool's first frame (ImuIkStart, not timed). Arg: step tolerance exponent.
void BM_RajagopalImuWalk(benchmark::State& bs) {
  if (!std::filesystem::exists(kDir)) {
    bs.SkipWithError("../shared/data/imu/opensense not found");
    return;
  }
  static const std::unique_ptr<Walk> walk = LoadWalk();
  const opensim::ImuIkProblem& p = walk->problem;
  const double tolerance = std::pow(10.0, -static_cast<double>(bs.range(0)));
  LmSolver solver(p.solver_model, opensim::ImuIkSolverOptions(p, tolerance));
  std::vector<Pose> X(p.solver_model.segments().size());
  const std::size_t nf = p.data.num_frames(), ns = p.data.num_sensors();
  const State start = opensim::ImuIkStart(p, solver);
  State state = start;
  std::size_t f = 0;
  long iterations = 0;
  for (auto _ : bs) {
    if (f == 0) {
      state = start;
      solver.Reset(state);
    }
    const FrameReport r = solver.Solve({p.data.time_s[f], std::span(p.data.samples).subspan(f * ns, ns)}, state, X);
    iterations += r.iterations;
    benchmark::DoNotOptimize(state.q.data());
    f = (f + 1) % nf;
  }
  bs.counters["iterations"] = benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
  bs.counters["dof"] = p.solver_model.num_dof();
  bs.counters["segments"] = static_cast<double>(p.solver_model.segments().size());
  bs.counters["imus"] = static_cast<double>(ns);
}
// 1e-8 rad (5.7e-7°): the tool's tolerance (kinefit ik --setup); 1e-10 and 1e-6 rad: tighter and looser.
BENCHMARK(BM_RajagopalImuWalk)->Arg(10)->Arg(8)->Arg(6)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace kinefit

BENCHMARK_MAIN();
