// OpenSense's tools: `kinefit imu-place --setup IMUPlacer_Setup.xml` (the IMU placer) and
// `kinefit ik --setup IMU_IK.xml` when the setup is an IMUInverseKinematicsTool.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>

#include "commands.h"
#include "kinefit/common/error.h"
#include "kinefit/common/files.h"
#include "kinefit/common/output_set.h"
#include "kinefit/math/so3.h"
#include "kinefit/opensim/imu_tool.h"

namespace kinefit::cli {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

struct ImuPlaceArgs {
  std::string setup, model, data, out;
};

void RunImuPlace(const ImuPlaceArgs& a) {
  if (opensim::SetupToolName(a.setup) == "IMUInverseKinematicsTool") {
    throw InputError(a.setup + ": an IMUInverseKinematicsTool setup tracks, it places nothing: run it with kinefit ik --setup " + a.setup);
  }
  OutputSet set(a.out, "imu-place");
  set.RequireNotReplaced(a.model, "--model");
  set.RequireNotReplaced(a.data, "--data");
  opensim::ToolOverrides o;
  o.model_file = a.model;
  o.data_file = a.data;
  std::filesystem::path model_name;
  const opensim::ImuPlacerResult r = opensim::RunImuPlacer(a.setup, o, &model_name);
  for (const auto& w : r.warnings) fmt::print("note: {}\n", w);
  WriteFileAtomic(set.staging() / model_name, r.placed_osim);
  nlohmann::json j;
  j["heading_correction_deg"] = r.heading_correction_rad * kDegPerRad;
  for (const auto& p : r.placements) {
    const Vec3 xyz = Bryant123FromMatrix(p.R_body_imu) * kDegPerRad;
    j["imus"][p.imu] = {{"orientation_body_xyz_deg", {xyz.x(), xyz.y(), xyz.z()}}};
  }
  j["model"] = model_name.string();
  j["warnings"] = r.warnings;
  WriteFileAtomic(set.staging() / "placement.json", j.dump(2) + "\n");
  set.Commit();
  fmt::print("placed {} IMUs (heading correction {:.2f}°): wrote {} and placement.json to {}\n", r.placements.size(),
             r.heading_correction_rad * kDegPerRad, model_name.string(), set.dir().string());
}

}  // namespace

void RunImuIk(const IkArgs& a) {
  if (opensim::SetupToolName(a.setup) == "IMUPlacer") {
    throw InputError(a.setup + ": an IMUPlacer setup places IMUs, it tracks nothing: run it with kinefit imu-place --setup " + a.setup);
  }
  OutputSet set(a.out, "ik");
  RequireInputsKept(set, a);
  opensim::ToolOverrides o;
  if (a.model != IkArgs{}.model) o.model_file = a.model;
  o.data_file = a.data;
  if (!a.time_range_s.empty() && !(a.time_range_s[0] <= a.time_range_s[1])) {
    throw InputError("--time-range takes two times in seconds, start ≤ end, e.g. --time-range 10.5 17");
  }
  if (!a.time_range_s.empty()) o.time_range_s = std::array<double, 2>{a.time_range_s[0], a.time_range_s[1]};
  const opensim::ImuIkRun run = opensim::RunImuIkTool(a.setup, o, set.staging());
  for (const auto& w : run.problem.warnings) fmt::print("note: {}\n", w);
  const auto& r = run.result;
  const double n = static_cast<double>(std::max<std::size_t>(1, r.states.size()));
  double us = 0;
  for (double t : r.solve_us) us += t;
  fmt::print("note: held at their defaults (the IMUs do not observe them): {}\n", fmt::join(run.problem.held, ", "));
  fmt::print("{} frames, {} IMUs: mean orientation error {:.3f}°, {:.1f} µs per frame, {} not converged\n", r.states.size(),
             run.problem.data.num_sensors(), r.orientation_error_rad.size() > 0 ? r.orientation_error_rad.mean() * kDegPerRad : 0.0,
             us / n, r.not_converged);
  set.Commit();
  fmt::print("wrote {} files to {}\n", run.written.size(), set.dir().string());
}

void RegisterImuPlaceCommand(CLI::App& app) {
  static ImuPlaceArgs a;
  auto* c = app.add_subcommand("imu-place", "OpenSense's IMU placer: register each <body>_imu on its body from a calibration trial");
  c->add_option("--setup", a.setup, "IMUPlacer setup (e.g. imuPlacer_Setup.xml)")->required();
  c->add_option("--model", a.model, "The .osim to place the IMUs on (replaces the setup's <model_file>)");
  c->add_option("--data", a.data, "Calibration orientations, OpenSense .sto (replaces <orientation_file_for_calibration>)");
  c->add_option("-o,--out", a.out, "Output directory: the placed model and placement.json")->required();
  c->callback([] { RunImuPlace(a); });
}

}  // namespace kinefit::cli
