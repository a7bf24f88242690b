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

// The main job on the built-in default: a virtual subject (built-in model
// "virtual-subject": longer legs than the generic model, 21 markers displaced on their
// segments) records the three calibration exercises and a sit-down trial at 50 Hz with
// 1 mm marker noise; the generic lower-limb model is calibrated from the exercises and
// tracks the trial, which is compared with the subject's true joint angles.
void RunDemo(const DemoArgs& a) {
  const Model subject = LoadModel("virtual-subject", "");
  OutputSet set(a.out, "demo");  // data, calibration and tracking: one set
  const std::filesystem::path out = set.staging(), data = out / "data";
  fmt::print("kinefit demo: virtual subject with 21 markers (v3-clusters), 50 Hz, 1 mm noise\n");
  fmt::print("  calibration exercises calib-hips, calib-knees, calib-ankles, then the sit-down trial\n");
  RunArgs run;
  const std::vector<std::string> motions{"calib-hips", "calib-knees", "calib-ankles", "sit-down"};
  for (std::size_t k = 0; k < motions.size(); ++k) {
    SynthOptions o;
    o.noise_position_m = 1e-3;
    o.seed = 1 + k;  // independent noise per recording
    const SynthResult r = Synthesize(subject, SampleBuiltinMotion(motions[k], subject, 50.0), o);
    WriteSynthOutputs(data / motions[k], subject, r);
    fmt::print("  wrote {} ({} sensors x {} frames, {:.1f} s)\n", set.FinalPath(data / motions[k]).string(), r.measurements.num_sensors(),
               r.measurements.num_frames(), r.measurements.duration_s());
    (k + 1 < motions.size() ? run.calibrate.data : run.trials).push_back((data / motions[k]).string());
  }
  fmt::print("\n");
  run.calibrate.model = "lower-limb";
  run.calibrate.sensors = "v3-clusters";
  run.calibrate.name = "virtual-subject-calibrated";
  run.out = set.dir().string();
  run.trial_subdir = "ik";
  run.ik.no_report = a.no_report;
  RunCalibrateAndTrackInto(run, set, out);
  set.Commit();
  fmt::print("wrote run {} to {}\n", set.run_id(), set.dir().string());
}
}  // namespace

void RegisterDemoCommand(CLI::App& app) {
  static DemoArgs a;
  auto* c = app.add_subcommand("demo", "Run the main job on the built-in default: calibrate a virtual subject, then track a trial");
  c->add_option("-o,--out", a.out, "Output directory")->capture_default_str();
  c->add_flag("--no-report", a.no_report, "Do not write OUT/ik/report.html");
  c->callback([] { RunDemo(a); });
}

}  // namespace kinefit::cli
