#include <fmt/format.h>

#include "commands.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"

namespace kinefit::cli {

namespace {
struct DemoArgs {
  std::string out = "out/demo";
  bool no_report = false;
};

// The main job on the built-in default: the lower-limb model with the thesis's 15
// markers (variant 1), virtual measurements of sitting down at 50 Hz with 1 mm noise.
void RunDemo(const DemoArgs& a) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const MotionCurves motion = SampleBuiltinMotion("sit-down", model, 50.0);
  SynthOptions o;
  o.noise_position_m = 1e-3;
  o.seed = 1;
  const SynthResult r = Synthesize(model, motion, o);
  const auto data_dir = std::filesystem::path(a.out) / "data";
  const auto written = WriteSynthOutputs(data_dir, model, r);
  fmt::print("kinefit demo: lower-limb model, v1-markers (15 position sensors), sit-down, 50 Hz, 1 mm noise\n");
  fmt::print("measurements: {} sensors x {} frames ({:.2f} s)\n", r.measurements.num_sensors(), r.measurements.num_frames(),
             r.measurements.duration_s());
  for (const auto& p : written) fmt::print("  wrote {}\n", p.string());
  fmt::print("\n");
  IkArgs ik;
  ik.model = "lower-limb";
  ik.sensors = "v1-markers";
  ik.data = data_dir.string();
  ik.out = (std::filesystem::path(a.out) / "ik").string();
  ik.no_report = a.no_report;
  RunIk(ik, true);
}
}  // namespace

void RegisterDemoCommand(CLI::App& app) {
  static DemoArgs a;
  auto* c = app.add_subcommand("demo", "Run the main job on the built-in default model, motion and sensors");
  c->add_option("-o,--out", a.out, "Output directory")->capture_default_str();
  c->add_flag("--no-report", a.no_report, "Do not write OUT/ik/report.html");
  c->callback([] { RunDemo(a); });
}

}  // namespace kinefit::cli
